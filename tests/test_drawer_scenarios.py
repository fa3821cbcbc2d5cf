"""Scenario distributions: the draw (pure, seeded, inside its ranges, the prior's error from its own
covariance, disturbances in their shares), the feasible workspace's validation, and the scripted
opener's success over the shipped distributions."""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from aicon_lite.drawer import workspace as ws  # noqa: E402
from aicon_lite.drawer.conditions import ABLATION_CONDITIONS, CONDITIONS, WORKSPACE_CONDITIONS  # noqa: E402
from aicon_lite.drawer.conditions import condition_scenario  # noqa: E402
from aicon_lite.drawer.draw import draw  # noqa: E402
from aicon_lite.drawer.feasibility import check_distributions  # noqa: E402
from aicon_lite.drawer.scenario import Prior, Randomization, Scenario, load_scenario, shipped_scenarios  # noqa: E402
from aicon_lite.drawer.summary import wilson  # noqa: E402


def test_draw_is_pure_idempotent_and_inside_its_ranges():
    sc = load_scenario("workspace-disturbed")
    r = sc.randomize
    drawn = [draw(sc, s) for s in range(200)]
    assert draw(sc, 11) == drawn[11] and draw(drawn[11], 99) is drawn[11]
    for d in drawn:
        assert d.concrete and d.name == sc.name
        assert r.cabinet_x[0] <= d.cabinet_pos[0] <= r.cabinet_x[1]
        assert r.cabinet_y[0] <= d.cabinet_pos[1] <= r.cabinet_y[1]
        assert r.cabinet_yaw_deg[0] <= d.cabinet_yaw_deg <= r.cabinet_yaw_deg[1]
        assert r.handle_height[0] <= d.handle_height <= r.handle_height[1]
        assert r.drawer_damping[0] <= d.drawer_damping <= r.drawer_damping[1]
        assert r.drawer_friction[0] <= d.drawer_friction <= r.drawer_friction[1]
        tilt = math.degrees(math.acos(min(1.0, d.drawer_axis[0] / np.linalg.norm(d.drawer_axis))))
        assert tilt <= r.axis_tilt_deg * math.sqrt(2) + 1e-9
        for x in d.disturbances:
            if x.kind == "light":
                assert r.light.t[0] <= x.t <= r.light.t[1]
                assert r.light.shift[0] - 1e-12 <= math.hypot(*x.shift) <= r.light.shift[1] + 1e-12
                assert r.light.rotate_deg[0] <= abs(x.rotate_deg) <= r.light.rotate_deg[1]
            else:
                assert r.heavy.delay[0] <= x.delay <= r.heavy.delay[1]
                assert r.heavy.min_opening[0] <= x.min_opening <= r.heavy.min_opening[1]
                assert r.heavy.push_force[0] <= x.push_force <= r.heavy.push_force[1]
    # ranges are covered, not collapsed to a point
    hs = [d.handle_height for d in drawn]
    span = r.handle_height[1] - r.handle_height[0]
    assert min(hs) < r.handle_height[0] + 0.05 * span and max(hs) > r.handle_height[1] - 0.05 * span


def test_disturbances_come_in_their_shares():
    sc = load_scenario("workspace-disturbed")
    n = 400
    kinds = [{x.kind for x in draw(sc, s).disturbances} for s in range(n)]
    for kind, share in (("light", sc.randomize.light.share), ("heavy", sc.randomize.heavy.share)):
        k = sum(kind in ks for ks in kinds)
        lo, hi = wilson(k, n, z=3.3)              # the share lies inside a 99.9 % interval
        assert lo <= share <= hi, (kind, k)
    both = sum(ks == {"light", "heavy"} for ks in kinds)
    assert 0.2 * n < both < 0.5 * n               # about share_light x share_heavy = 36 %


def test_drawn_prior_error_follows_the_prior_covariance():
    """With ``prior_offset: drawn`` the prior mean's error is a sample of the prior itself: over many
    seeds its sample covariance is the stated one (times the drawn scale squared)."""
    cov = ((0.01, 0.004, 0.0), (0.004, 0.01, 0.0), (0.0, 0.0, 0.0025))
    sc = Scenario(prior=Prior(handle_cov=cov), randomize=Randomization(prior_offset="drawn"))
    offs = np.array([draw(sc, s).prior.handle_offset for s in range(3000)])
    np.testing.assert_allclose(offs.mean(axis=0), 0.0, atol=4 * 0.1 / math.sqrt(3000))
    np.testing.assert_allclose(np.cov(offs.T), cov, atol=0.0012)
    scaled = Scenario(prior=Prior(handle_cov=cov), randomize=Randomization(prior_offset="drawn",
                                                                           prior_scale=(0.5, 0.5)))
    d = draw(scaled, 0)
    np.testing.assert_allclose(d.prior.handle_cov, np.asarray(cov) * 0.25)
    fixed = Scenario(prior=Prior(handle_offset=(0.01, 0.02, 0.03)), randomize=Randomization(noise_scale=(2.0, 2.0)))
    assert draw(fixed, 5).prior == fixed.prior                # 'fixed' keeps the stated offset


def test_noise_scale_multiplies_every_noise_level():
    sc = load_scenario("workspace-uncertain")
    lo, hi = sc.randomize.noise_scale
    for s in range(20):
        d = draw(sc, s)
        ratio = d.noise.ft_force_std / sc.noise.ft_force_std
        assert lo <= ratio <= hi
        np.testing.assert_allclose(d.noise.pixel_std, sc.noise.pixel_std * ratio)


@pytest.mark.parametrize("change, field, bound", [
    (dict(handle_height=0.60), "handle_height", "0.66"),
    (dict(randomize=Randomization(handle_height=(0.66, 0.95))), "randomize.handle_height", "0.9"),
    (dict(cabinet_pos=(0.48, 0.0)), "cabinet_pos", "0.45"),
    (dict(cabinet_pos=(0.75, 0.35)), "cabinet_pos", "20"),
    (dict(cabinet_yaw_deg=30.0), "cabinet_yaw_deg", "25"),
    (dict(cabinet_pos=(0.75, 0.2), cabinet_yaw_deg=-22.0), "cabinet_yaw_deg", "35"),
    (dict(randomize=Randomization(drawer_damping=(1.0, 500.0))), "randomize.drawer_damping", "200"),
    (dict(cabinet_pos=(0.55, 0.0), target=0.30), "cabinet_pos", "0.25"),
])
def test_validation_rejects_what_the_scripted_opener_cannot_do(change, field, bound):
    with pytest.raises(ValueError) as e:
        Scenario(**change)
    msg = str(e.value)
    assert msg.startswith(field) and "feasible" in msg and bound in msg, msg
    with ws.unchecked():                                       # the map's way past the bounds
        Scenario(**change)


def test_every_shipped_file_is_a_named_condition_or_scenario():
    names = set(shipped_scenarios())
    for cond in CONDITIONS + ABLATION_CONDITIONS + WORKSPACE_CONDITIONS:
        sc = condition_scenario(cond)
        assert sc.name in names
    assert condition_scenario("task-close").target == 0.0 and condition_scenario("task-open30").target == 0.30


# ------------------------------------------------------------------ the scripted opener over the distributions
#: draws of the scripted opener per workspace distribution, and per paper condition (the larger
#: sweep: ``python -m aicon_lite.drawer workspace --check ... --draws 300``)
WORKSPACE_DRAWS, CONDITION_DRAWS = 100, 4
#: the workspace distributions that differ in their worlds (see the test below)
WORLDS = ("workspace", "workspace-disturbed")


def test_uncertain_workspace_has_the_same_worlds_as_the_workspace():
    """``workspace-uncertain`` changes only what the robot is told and senses (prior, noise), never the
    world: seed for seed it draws the worlds of ``workspace``, so the ground-truth opener (which reads
    no observation) has the same outcomes there."""
    world = ("cabinet_pos", "cabinet_yaw_deg", "drawer_axis", "handle_height", "drawer_damping",
             "drawer_friction", "drawer_q0", "target", "robot_q0", "disturbances")
    a, b = load_scenario("workspace"), load_scenario("workspace-uncertain")
    for s in range(50):
        da, db = draw(a, s), draw(b, s)
        assert all(getattr(da, f) == getattr(db, f) for f in world)
        assert db.prior != da.prior and db.noise != da.noise


@pytest.fixture(scope="module")
def opener_outcomes():
    """The scripted opener over the workspace distributions and the paper's conditions (one pool)."""
    conds = [condition_scenario(c) for c in CONDITIONS + ABLATION_CONDITIONS]
    return (check_distributions(WORLDS, WORKSPACE_DRAWS, seed=1000, workers=2),
            check_distributions(conds, CONDITION_DRAWS, seed=2000, workers=2))


@pytest.mark.parametrize("k", range(len(WORLDS)))
def test_scripted_opener_succeeds_over_the_workspace(opener_outcomes, k):
    r = opener_outcomes[0][k]
    assert r["scenario"] == WORLDS[k] and r["draws"] == WORKSPACE_DRAWS
    assert r["successes"] >= 0.99 * WORKSPACE_DRAWS, r["failures"]


def test_scripted_opener_succeeds_in_the_paper_conditions(opener_outcomes):
    fails = [(r["scenario"], s, why) for r in opener_outcomes[1] for s, why in r["failures"]]
    assert len(opener_outcomes[1]) == len(CONDITIONS + ABLATION_CONDITIONS)
    assert not fails, fails


def test_a_shipped_name_is_found_beside_a_folder_of_that_name(tmp_path, monkeypatch):
    """``evaluate --out workspace`` creates a folder named like a shipped distribution; the name still loads it."""
    from aicon_lite.drawer.scenario import load_scenario
    monkeypatch.chdir(tmp_path)
    (tmp_path / "workspace").mkdir()
    assert load_scenario("workspace").name == "workspace"

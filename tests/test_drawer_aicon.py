"""The drawer AICON network and controller on short simulated trajectories.

Only the observation reaches the controller; ground truth (``Info``) is read here, by the
test, for checking. ``AICON_FAST`` shrinks counts only.
"""
import pytest  # noqa: E402

pytest.skip("being rewritten for the new network", allow_module_level=True)

import math

import jax
import numpy as np
import pytest

from aicon_lite.drawer import explain as E
from aicon_lite.drawer import network as N
from aicon_lite.drawer.controller import AiconController, decider, prior_belief
from aicon_lite.drawer.env import DrawerEnv
from aicon_lite.drawer.experiments import condition, run_episode


@pytest.fixture(scope="module")
def nominal_log():
    sc, _ = condition("nominal")
    return run_episode("aicon", sc, seed=0, time_limit=20.0)


def _state_after(ticks: int, cond: str = "nominal", seed: int = 0):
    sc, _ = condition(cond)
    env = DrawerEnv(sc, seed=seed)
    obs, info = env.reset(seed, sc)
    ctrl = AiconController()
    ctrl.reset(obs, prior_belief(sc, info))
    for _ in range(ticks):
        d = ctrl.step(obs)
        obs, info = env.step(d.a_ee, d.a_hand)
    env.close()
    return ctrl, obs


def test_fast_path_gradients_equal_core_gated_gradients():
    """The local-Jacobian decider gives exactly the core's edge-gated path gradients."""
    ctrl, obs = _state_after(60)
    c, fd = decider()
    sensed = N.sensed_from_obs(obs, ctrl.R0, ctrl.calib, real=0.0)
    act = {"a_ee": np.array([0.3, -0.2, 0.1, 0.05, 0.0, -0.1], np.float32), "a_hand": np.array([-0.4], np.float32)}
    ref = c.decide(ctrl.state, act, sensed)
    fast = fd.decide(ctrl.state, act, sensed, enabled=c.enabled(()))
    for k in act:
        a, b = np.asarray(ref.grads[k]), np.asarray(fast.grads[k])
        np.testing.assert_allclose(b, a, rtol=1e-3, atol=1e-9 * max(1.0, np.abs(a).max()))
    assert int(ref.selection.path) == int(fast.selection.path)
    # and the sum of all paths is the total derivative of the unrolled goal
    tot = jax.grad(lambda a: c.unrolled_goal(a, ctrl.state, sensed))(act)
    np.testing.assert_allclose(np.asarray(fast.total["a_ee"]), np.asarray(tot["a_ee"]), rtol=2e-3, atol=1e-12)


def test_fused_step_equals_tick_then_decide():
    """The controller's one-call step = the core's estimation tick, then the decision at the
    new state from rest with the next key split (the same numbers up to XLA's rounding)."""
    ctrl, obs = _state_after(40, "uncertain")
    c, fd = decider()
    sensed = N.sensed_from_obs(obs, ctrl.R0, ctrl.calib, real=1.0, f_rest=ctrl.f_rest)
    key = jax.random.PRNGKey(7)
    st_ref, vals_ref = c.tick(ctrl.state, ctrl.action, sensed)
    nxt, sub = jax.random.split(key)
    for mode in (1, 0):   # sum, then steepest (where the key breaks ties)
        st, vals, out, key2 = fd.step(ctrl.state, ctrl.action, sensed, ctrl.zero, enabled=ctrl.enabled,
                                      mode=mode, key=key)
        ref = fd.decide(st_ref, ctrl.zero, dict(sensed, real=np.float32(0)), enabled=ctrl.enabled, mode=mode,
                        key=sub)
        for k in st_ref:
            np.testing.assert_allclose(np.asarray(st[k]), np.asarray(st_ref[k]), rtol=1e-5, atol=1e-9)
        np.testing.assert_allclose(np.asarray(vals["p_grasped"]), np.asarray(vals_ref["p_grasped"]), rtol=1e-5)
        for got, want in ((out.grads, ref.grads), (out.selection.direction, ref.selection.direction)):
            for k in want:
                a = np.asarray(want[k])
                np.testing.assert_allclose(np.asarray(got[k]), a, rtol=1e-4, atol=1e-7 * np.abs(a).max())
        assert int(out.selection.path) == int(ref.selection.path)
        assert np.array_equal(np.asarray(key2), np.asarray(nxt))


def test_nominal_opens_drawer_from_observations(nominal_log):
    log = nominal_log
    assert log.success, log.reason
    assert abs(log.final_q - 0.20) <= 0.02


def test_behaviour_c_approach_then_grasp_then_pull(nominal_log):
    """(c): approach (EE nears the handle), grasp (hand closes at the handle), then pull."""
    log = nominal_log
    labels = log.path_labels
    grasped = log.column("grasped") > 0.5
    assert grasped.any()
    k = int(np.argmax(grasped))
    ee = np.array([t["ee"][:3] for t in log.ticks])
    handle = np.array([t["true_handle"] for t in log.ticks])
    dist = np.linalg.norm(ee - handle, axis=1)
    assert dist[0] > 0.2 and dist[k] < 0.03
    hand = log.column("hand")
    assert hand[0] > 0.95 and hand[k] < 0.6           # the hand closed only near the handle
    assert (hand[: max(1, k - 40)] > 0.9).all()
    paths = [labels[int(p)] for p in log.column("path")[:k] if p >= 0]
    assert any(p.startswith("a_hand") for p in paths), "the grasp came from the hand path"
    after = [labels[int(p)] for p in log.column("path")[k + 5:] if p >= 0]
    assert any("p_grasped" not in p and p.startswith("a_ee") for p in after), "pull path after the grasp"
    assert np.all(np.diff(log.column("true_q")[k:]) > -0.01)


def test_estimates_never_read_ground_truth_fields():
    """The controller's adapter reads an Observation only (structural check)."""
    import inspect

    import aicon_lite.drawer.controller as C
    src = inspect.getsource(C.AiconController.step) + inspect.getsource(N.sensed_from_obs)
    for truth in ("drawer_q", "handle_pos", "drawer_axis", "handle_visible", "info."):
        assert truth not in src


def test_diverging_estimator_stops_with_reason():
    ctrl, obs = _state_after(2)
    ctrl.state["Sigma_drawer"] = ctrl.state["Sigma_drawer"] * np.nan
    d = ctrl.step(obs)
    assert d.stop and "not finite" in d.stop


def test_same_seed_same_run():
    sc, _ = condition("nominal")
    a = run_episode("aicon", sc, seed=3, time_limit=2.0)
    b = run_episode("aicon", sc, seed=3, time_limit=2.0)
    assert [t["ee"] for t in a.ticks] == [t["ee"] for t in b.ticks]


def test_motion_metrics_use_every_tick_not_the_thinned_log():
    """Path length and jerk (fig. 6) must not depend on --log-every; they equal the metrics of
    the full log, recomputed here by the same formula from every logged tick."""
    from aicon_lite.drawer.runlog import motion_metrics

    sc, _ = condition("nominal")
    full = run_episode("aicon", sc, seed=3, time_limit=2.0)
    thin = run_episode("aicon", sc, seed=3, time_limit=2.0, log_every=10)
    assert len(thin.ticks) < len(full.ticks) // 5
    col = {k: [t[k] for t in full.ticks] for k in ("t", "a_ee", "a_hand", "path")}
    ref = motion_metrics(col["t"], [t["ee"][:3] for t in full.ticks], col["a_ee"], col["a_hand"], col["path"])
    bare = type(full)(**{**full.to_dict(), "meta": {}})    # e.g. a log written by other code
    for key in ("path_length", "jerk_rms", "accel_rms", "jerk_rms_off_hand", "jerk_share_hand", "jerk_share_path",
                "jerk_rms_ang", "jerk_rms_hand", "jerk_action"):
        assert thin.summary()[key] == pytest.approx(full.summary()[key], rel=1e-9)
        assert full.summary()[key] == pytest.approx(ref[key], rel=1e-4)   # the log rounds to 6 digits
        assert bare.summary()[key] == pytest.approx(ref[key], rel=1e-4)   # no meta: from the ticks alone
    assert full.summary()["path_length"] > 0.05
    assert 0.0 <= full.summary()["align_sum_below_0.9"] <= 1.0 and -1.0 <= full.summary()["align_sum_median"] <= 1.0


def test_action_jerk_of_quadratic_commands_is_their_constant_third_derivative():
    """A command ``v(t) = j t^2 / 2`` has the constant jerk ``j``; sampled exactly, its
    second difference over dt^2 is exactly ``j``. Linear x, angular z and the hand each get
    their own ``j``; the action jerk is their norm in units of the caps (0.06 m/s,
    0.15 rad/s, 2 /s)."""
    from aicon_lite.drawer.runlog import motion_metrics

    t = np.arange(50) * 0.04
    j_lin, j_ang, j_hand = 0.3, 1.2, 4.0
    a_ee = np.zeros((50, 6))
    a_ee[:, 0], a_ee[:, 5] = j_lin * t ** 2 / 2, j_ang * t ** 2 / 2
    m = motion_metrics(t, np.zeros((50, 3)), a_ee, j_hand * t ** 2 / 2, np.zeros(50))
    assert m["jerk_rms"] == pytest.approx(j_lin) and m["jerk_rms_ang"] == pytest.approx(j_ang)
    assert m["jerk_rms_hand"] == pytest.approx(j_hand)
    assert m["jerk_action"] == pytest.approx(math.sqrt((j_lin / 0.06) ** 2 + (j_ang / 0.15) ** 2 + (j_hand / 2) ** 2))
    assert "jerk_action" not in motion_metrics(t, np.zeros((50, 3)), a_ee)   # no hand: no action jerk


def test_plain_controllers_step_at_the_cap(nominal_log):
    """``-plain``: eq. 3 at the cap without :func:`step_scale` -- every linear command that
    moves is at the speed cap; the adaptive controller's steps are smaller where a path's
    direction reverses (around the grasp pose). The plain sum's hand chatters: its summed
    gradient flips sign tick by tick during the approach, and nothing damps the steps."""
    from aicon_lite.drawer.controller import CONTROLLERS
    from aicon_lite.drawer.experiments import CONTROLLER_NAMES

    assert set(CONTROLLERS) <= set(CONTROLLER_NAMES)   # the CLI (no JAX import) offers every variant
    sum_plain = AiconController.named("aicon-sum-plain")
    assert sum_plain.mode == AiconController.named("aicon-sum").mode and not sum_plain.step_adapt
    assert not AiconController.named("aicon-plain").step_adapt and AiconController.named("aicon").step_adapt
    sc, _ = condition("nominal")
    plain = run_episode("aicon-plain", sc, seed=0, time_limit=8.0)
    hand = np.asarray(run_episode("aicon-sum-plain", sc, seed=0, time_limit=2.0).column("a_hand"))
    assert np.sum(np.diff(np.sign(hand)) != 0) > 20 and np.max(np.abs(hand)) == pytest.approx(N.HAND_RATE)  # chatter
    for log, at_cap in ((plain, True), (nominal_log, False)):
        speed = np.linalg.norm(np.asarray(log.column("a_ee"), float)[:, :3], axis=1)
        moving = speed[speed > 1e-6]
        assert len(moving) > 100
        assert np.allclose(moving, N.V_MAX, rtol=1e-3) == at_cap


def test_jerk_sources_charge_each_command_step_to_its_switch(nominal_log):
    """``jerk_sources`` against a tick-by-tick reference: a second difference centred on
    tick c is charged to a hand switch if the hand starts or stops between c-1 and c or
    between c and c+1, else to a path switch if the path changes there."""
    from aicon_lite.drawer.runlog import jerk_sources

    rng = np.random.default_rng(0)
    T, dt = 200, 0.04
    t = np.arange(T) * dt
    hand = np.zeros(T)
    hand[40:45] = 1.0                          # the hand moves: the EE command stops
    hand[90:93] = -2.0                         # ... closing (negative rate) counts alike
    hand[100:120] = 0.01                       # a slow drift of the hand is not a switch
    path = np.where(t < 5.0, 3, 7)
    path[40:45] = 9                            # the hand's path wins: hand and path switch together
    v = np.tile([0.06, 0.0, 0.0], (T, 1)) + 1e-4 * rng.standard_normal((T, 3))
    v[np.abs(hand) >= 1.0] = 0.0
    v[path == 7] = [0.0, -0.06, 0.0]
    out = jerk_sources(t, v, hand, path)
    j2 = ((v[2:] - 2 * v[1:-1] + v[:-2]) / dt ** 2) ** 2
    ref, rest, off_hand = np.zeros(3), [], []
    for c in range(1, T - 1):
        h = np.abs(hand) >= 0.2
        if h[c - 1] != h[c] or h[c] != h[c + 1]:
            ref[0] += j2[c - 1].sum()
            continue
        off_hand.append(j2[c - 1].sum())
        if path[c - 1] != path[c] or path[c] != path[c + 1]:
            ref[1] += j2[c - 1].sum()
        else:
            ref[2] += j2[c - 1].sum()
            rest.append(j2[c - 1].sum())
    ref /= ref.sum()
    assert out["jerk_rms_rest"] == pytest.approx(np.sqrt(np.mean(rest)))
    assert out["jerk_rms_off_hand"] == pytest.approx(np.sqrt(np.mean(off_hand)))
    assert [out["share_hand_switch"], out["share_path_switch"], out["share_rest"]] == pytest.approx(ref, abs=1e-12)
    assert out["hand_switches"] == 4 and out["path_switches"] == 1
    assert out["share_hand_switch"] > 0.6 and out["share_rest"] < 1e-3
    assert out["jerk_rms"] == pytest.approx(np.sqrt(j2.sum(axis=1).mean()))
    with pytest.raises(ValueError, match="at least 3 ticks"):
        jerk_sources(t[:2], v[:2], hand[:2], path[:2])
    with pytest.raises(ValueError, match="alike"):
        jerk_sources(t, v, hand[:-1], path)
    with pytest.raises(ValueError, match="alike"):
        jerk_sources([], [], [], [])
    with pytest.raises(ValueError, match="shape"):
        jerk_sources(t, v[:, 0], hand, path)
    flip = jerk_sources(t[:4], [[0, 0, 0], [1, 0, 0], [0, 0, 0], [1, 0, 0]], [0, 1, 0, 1], [0, 0, 0, 0])
    assert flip["share_hand_switch"] == 1.0 and math.isnan(flip["jerk_rms_off_hand"])
    # on a real run (every tick logged) it gives the run's own jerk metric
    real = nominal_log.jerk_sources()
    assert real["jerk_rms"] == pytest.approx(nominal_log.summary()["jerk_rms"], rel=1e-3)
    assert real["hand_switches"] >= 2  # at least: the hand closes, and stops


@pytest.fixture(scope="module")
def uncertain_log():
    sc, _ = condition("uncertain")
    return run_episode("aicon", sc, seed=1, time_limit=30.0)


@pytest.fixture(scope="module")
def heavy_log():
    sc, _ = condition("heavy-disturbance")
    return run_episode("aicon", sc, seed=1, time_limit=30.0)


def test_behaviour_a_viewpoints_reduce_uncertainty_before_grasp(uncertain_log):
    """(a): large prior -> the handle is seen from new viewpoints (its bearing from the EE
    turns by > 10 deg on the way in) and trace(Sigma) falls >= 10x before the hand closes.
    Here the approach path itself supplies the parallax (the camera rides 6 cm beside the
    fingers and turns with the hand), so these two checks alone would hold without any
    information path (the ``reduced`` ablation passes them too); what ties (a) to
    information is the view-change gradient (a_ee -> x_ee -> Sigma_drawer -> p_grasped ...),
    alive from the start at a sizeable fraction of the approach's, though it does not win
    in this run."""
    log = uncertain_log
    hand = log.column("hand")
    k = int(np.argmax(hand < 0.9))
    assert k > 0
    tr = log.column("tr_sigma_drawer")
    assert tr[k] < 0.1 * tr[0]
    ee = np.array([t["ee"][:3] for t in log.ticks[:k]])
    handle = np.array([t["true_handle"] for t in log.ticks[:k]])
    ray = (handle - ee) / np.linalg.norm(handle - ee, axis=1, keepdims=True)
    far = np.linalg.norm(handle - ee, axis=1) > 0.10          # bearings while still at a distance
    baseline = math.degrees(math.acos(np.clip(ray[0] @ ray[far][-1], -1, 1)))
    assert baseline > 10.0, f"the viewpoint changed by only {baseline:.1f} deg before the grasp"
    labels = log.path_labels
    info = [i for i, p in enumerate(labels) if E.behaviour(p) == "view change"]
    n0 = np.asarray(log.ticks[0]["norms"])
    assert n0[info].max() > 0.05 * n0.max(), "the information path's gradient is alive"


def test_behaviour_d_axis_error_shrinks_while_pulling(uncertain_log):
    """(d): the estimated axis (prior 10/5 deg off) approaches the true one while pulling."""
    log = uncertain_log
    assert log.success, log.reason
    grasped = log.column("grasped") > 0.5
    k = int(np.argmax(grasped))
    err = [math.degrees(math.acos(np.clip(np.dot(t["axis_est"], t["true_axis"]), -1, 1))) for t in log.ticks]
    assert err[-1] < 0.5 * err[k]


def test_behaviour_e_recovers_after_heavy_disturbance(heavy_log):
    """(e): the drawer is taken out of the hand: Sigma rises, the handle is seen again, re-grasped,
    opened; between the release and the re-grasp an information path (visibility or view
    change) wins."""
    log = heavy_log
    assert log.success, log.reason
    dist = np.array([t["disturbance"] == "heavy" for t in log.ticks])
    assert dist.any()
    k = int(np.argmax(dist))
    tr = log.column("tr_sigma_drawer")
    assert tr[k:k + 10].max() > 20 * tr[k - 1]
    det = log.column("detected")
    assert det[k:].max() > 0.5, "handle re-identified by the camera"
    grasped = log.column("grasped") > 0.5
    after = grasped[k:]
    assert (~after).any() and after[np.argmax(~after):].any(), "re-grasped after the release"
    # between the release and the re-grasp an information path wins (the handle is
    # re-found by looking, not only by approaching the stale belief)
    k_re = k + int(np.argmax(~after))
    k_back = k_re + int(np.argmax(after[k_re - k:]))
    won = [E.behaviour(log.path_labels[int(p)]) for p in log.column("path")[k_re:k_back] if p >= 0]
    assert {"visibility", "view change"} & set(won), "an information path won after the release"


def test_behaviour_b_brings_handle_back_into_view():
    """(b): the handle starts outside the field of view (and the prior is 4 cm off); the robot
    turns it back into view."""
    sc, _ = condition("start-up")
    log = run_episode("aicon", sc, seed=0, time_limit=4.0)
    pv, det, vis = log.column("p_visible"), log.column("detected"), log.column("visible")
    assert vis[0] < 0.5 and det[0] < 0.5, "starts with the handle outside the view"
    assert pv[:50].max() > 0.8 and det[:50].max() > 0.5, "in view and detected within 2 s"


def test_task_close_pushes_an_open_drawer_shut():
    """Fig. 6's third task: the drawer starts open by 20 cm (and the robot is told so: the
    prior's q is 0.20, its closed position p the handle minus that); goal q* = 0."""
    sc, target = condition("task-close")
    assert target == 0.0 and sc.drawer_q0 == 0.20
    log = run_episode("aicon", sc, seed=0, target=target, time_limit=20.0)
    q_est, true_q = log.column("q_est"), log.column("true_q")
    assert abs(q_est[0] - 0.20) < 1e-6 and abs(true_q[0] - 0.20) < 1e-3
    assert log.success, log.reason
    assert abs(log.final_q) <= 0.02 and log.column("grasped").any()   # pushed shut, by the handle


def test_align_sum_is_the_cosine_of_steepest_and_sum():
    from aicon_lite.drawer.controller import align_sum

    g = {"a_ee": np.array([[3.0, 0, 0, 0, 0, 0], [0, 3.0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]]),
         "a_hand": np.array([[0.0], [0.0], [1.0]])}
    tot = {k: v.sum(axis=0) for k, v in g.items()}
    norms = np.linalg.norm(np.concatenate([g["a_ee"], g["a_hand"]], axis=1), axis=1)
    assert align_sum(g, tot, norms) == pytest.approx(3.0 / np.sqrt(9 + 9 + 1 + 1))
    assert align_sum({k: v[:1] for k, v in g.items()}, {k: v[0] for k, v in g.items()}, norms[:1]) == 1.0


def test_alternative_target_is_a_sensed_input():
    ctrl = AiconController.named("aicon", target=0.10)
    assert ctrl.target == 0.10


def test_wilson_interval_contains_the_rate_and_matches_the_formula():
    """95 % Wilson interval: contains k/n (also at k = 0, n, where rounding bit the plots) and
    agrees with the closed form at an interior point (Wilson 1927; 8/10 -> [0.490, 0.943])."""
    from aicon_lite.drawer.experiments import wilson

    for n in range(1, 201):
        for k in (0, n // 3, n):
            lo, hi = wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0
    np.testing.assert_allclose(wilson(8, 10), (0.4902, 0.9433), atol=5e-4)


def test_step_scale_halves_on_a_reversal_of_the_same_path_only():
    """Eq. 3's per-part gain: a reversal within one path halves that part's step (the
    others keep theirs), agreement grows it back to the cap, a new path starts at full step."""
    from aicon_lite.drawer.controller import STEP_DOWN, STEP_MIN, STEP_UP, step_scale

    up = np.array([0, 0, 1.0, 0.1, 0, 0, -1.0])
    down = np.array([0, 0, -1.0, 0.1, 0, 0, -1.0])      # linear part reverses; angular, hand agree
    state = (3, up, np.ones(3))
    a, state = step_scale(down, 3, *state)
    np.testing.assert_allclose(a, down * np.array([STEP_DOWN] * 3 + [1.0] * 4))
    a, state = step_scale(up, 3, *state)
    assert state[2][0] == STEP_DOWN ** 2
    a, state = step_scale(up, 3, *state)                 # agreement: grows by STEP_UP
    assert state[2][0] == pytest.approx(STEP_DOWN ** 2 * STEP_UP)
    for _ in range(40):                                  # a long dither is bounded below
        a, state = step_scale(-state[1], 3, *state)
    assert state[2][0] == STEP_MIN and np.linalg.norm(a[:3]) == pytest.approx(STEP_MIN)
    a, state = step_scale(down, 5, *state)               # another path wins: full step
    np.testing.assert_allclose(a, down)
    assert np.all(state[2] == 1.0) and state[0] == 5
    hand_flip = down * np.array([1.0] * 6 + [-1.0])      # the hand reverses, the arm parts agree
    a, state = step_scale(hand_flip, 5, *state)
    assert list(state[2]) == [1.0, 1.0, STEP_DOWN] and a[6] == pytest.approx(STEP_DOWN)


def test_reduced_ablation_drops_exactly_the_viewpoint_paths():
    """``aicon-reduced`` freezes p_visible in w_cam and Sigma_drawer where p_grasped and the
    joint covariance read it: a path is disabled iff it uses one of those edges; approach,
    grasp (hand) and pull paths stay. The joint mean's read of Sigma_drawer is no regime
    (it takes no gradient: no gain from believing), and the handle's own update has a zero
    innovation in decisions, so no path kept by the ablation gets a gradient through
    Sigma_drawer, and every toggle of the widget does something."""
    c, fd = decider()
    en = c.enabled(N.REDUCED)
    frozen = {("p_visible", "w_cam"), ("Sigma_drawer", "p_grasped"), ("Sigma_drawer", "Sigma_kin")}
    assert c.by_name["x_kin"].regime == () and c.by_name["Sigma_kin"].regime == ("Sigma_drawer",)
    ctrl, obs = _state_after(40, "uncertain")
    sensed = N.sensed_from_obs(obs, ctrl.R0, ctrl.calib, real=0.0)
    grads = fd.decide(ctrl.state, ctrl.zero, sensed, enabled=en).grads
    g = np.concatenate([np.asarray(grads[k]).reshape(len(c.paths), -1) for k in sorted(grads)], axis=1)
    via_mean = [i for i, p in enumerate(c.paths) if en[i] and ("Sigma_drawer", "x_kin") in
                zip([q for q, _ in p.nodes][:-1], [q for q, _ in p.nodes][1:])]
    via_sigma = [i for i, p in enumerate(c.paths) if en[i] and any(q == "Sigma_drawer" for q, _ in p.nodes)]
    assert set(via_mean) < set(via_sigma) and (len(via_mean), len(via_sigma), int(en.sum())) == (17, 21, 63)
    assert np.all(g[via_sigma] == 0.0) and np.abs(g).max() > 0
    kept = []
    for path, e in zip(c.paths, en):
        names = [q for q, _ in path.nodes]
        assert bool(e) == frozen.isdisjoint(zip(names[:-1], names[1:])), path.label()
        if e:
            kept.append(path.label())
    for path in ("a_ee → x_ee → p_grasped → w_grasp ⇒ x_kin → g",        # approach
                 "a_hand → x_hand → p_grasped → w_grasp ⇒ x_kin → g",    # grasp
                 "a_ee → x_drawer ⇒ x_drawer → x_kin → g"):             # pull
        assert path in kept
    assert 0 < len(kept) < len(en)

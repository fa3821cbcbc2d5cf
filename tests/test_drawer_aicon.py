"""The drawer AICON network and its controller: the fused control tick, determinism, no ground
truth, the behaviours of paper §V-B over several seeds, and the controller's own rules.

Only the observation reaches the controller; ground truth (``Info``) is read here, by the
test, for checking. Closed-loop outcomes are asserted as rates over seeds, never on one
seed. The episodes are the cost: one module-level set of runs (nominal and heavy
disturbance, seeds 0-4, one reused world) serves every behaviour test.
"""
from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aicon_lite.core import compile
from aicon_lite.drawer.aicon import adapters as A
from aicon_lite.drawer.aicon import behaviours as B
from aicon_lite.drawer.aicon import network as NW
from aicon_lite.drawer.aicon.controller import (CONTROLLERS, STEP_DOWN, STEP_MIN, STEP_UP, STOPS, AiconController,
                                                StepState, prior_belief, step_scale)
from aicon_lite.drawer.conditions import condition
from aicon_lite.drawer.controllers import CONTROLLER_NAMES
from aicon_lite.drawer.env import DrawerEnv
from aicon_lite.drawer.episode import Stop, run_episode
from aicon_lite.drawer.observation import Info, Observation
from aicon_lite.drawer.runlog import jerk_sources, motion_metrics
from aicon_lite.drawer.summary import wilson

SEEDS = range(5)
ZERO = {"a_ee": jnp.zeros(6), "a_hand": jnp.zeros(1)}


# ------------------------------------------------------------------ shared runs
@pytest.fixture(scope="module")
def runs():
    """(condition, seed) -> run log: nominal and heavy disturbance, seeds 0-4, every tick logged,
    one reused world (a reused world gives the run of a fresh one: see the determinism test)."""
    out = {}
    env = DrawerEnv()
    try:
        for cond in ("nominal", "heavy-disturbance"):
            sc, _ = condition(cond)
            for seed in SEEDS:
                out[cond, seed] = run_episode("aicon", sc, seed, env=env)
    finally:
        env.close()
    return out


@pytest.fixture(scope="module")
def snapshots():
    """A nominal run (seed 1) driven here tick by tick: the controller's inputs to its step at
    tick 40 (on the way in) and 5 ticks after the first true grasp, and the controller."""
    sc, target = condition("nominal")
    env = DrawerEnv(sc, seed=1)
    try:
        obs, info = env.reset(1, sc)
        ctrl = AiconController(target=target)
        ctrl.reset(obs, prior_belief(env.scenario, info))
        out, grasped_at = {}, None
        for k in range(int(round(sc.time_limit / env.dt))):    # bounded by the time limit
            if k == 40 or (grasped_at is not None and k == grasped_at + 5):
                sensed = A.sensed_from_obs(obs, ctrl.R0, ctrl.calib, ctrl.target, ctrl.f_rest)
                out["approach" if k == 40 else "grasped"] = (dict(ctrl.state), dict(ctrl.action), ctrl.key,
                                                             ctrl.steps, sensed, obs)
                if k != 40:
                    break
            d = ctrl.step(obs)
            obs, info = env.step(d.a_ee, d.a_hand)
            if grasped_at is None and info.grasped:
                grasped_at = k
    finally:
        env.close()
    assert set(out) == {"approach", "grasped"}, "the nominal run never grasped the handle"
    return ctrl, out


# ------------------------------------------------------------------ (a) the fused control tick
def _descend_np(g):
    n = np.linalg.norm(g)
    return -g / n if n > 1e-10 else -g * 1e10


def _control_law_np(grad, x_hand, steps, path, adapt=True):
    """Eq. 3 at the cap per part (linear, angular, hand), the hand kept inside [0, 1], then the
    step scaling of the docstring (numpy, written from the rule)."""
    a = np.concatenate([_descend_np(grad["a_ee"][:3]), _descend_np(grad["a_ee"][3:]), _descend_np(grad["a_hand"])])
    if (x_hand >= 1.0 and a[6] > 0) or (x_hand <= 0.0 and a[6] < 0):
        a[6] = 0.0
    if not adapt:
        return a
    parts = (slice(0, 3), slice(3, 6), slice(6, 7))
    scale = np.ones(3)
    if path == int(steps.path):
        for k, p in enumerate(parts):
            dot = a[p] @ np.asarray(steps.direction)[p]
            s = float(steps.scale[k])
            scale[k] = max(STEP_MIN, s * STEP_DOWN) if dot < 0 else (min(1.0, s * STEP_UP) if dot > 0 else s)
    return np.concatenate([a[p] * scale[k] for k, p in enumerate(parts)])


@pytest.fixture(scope="module")
def goal_and_grad(snapshots):
    """``(g, jax.grad g)`` of the unrolled goal as a plain function of the action (one compile)."""
    return jax.jit(jax.value_and_grad(snapshots[0].d.net.unrolled_goal))


@pytest.fixture(scope="module")
def gated(snapshots):
    ctrl, _ = snapshots
    net = ctrl.d.net
    return compile(net.spec, horizon=net.horizon, backend="gated")


def test_fused_step_is_the_cores_tick_then_decide(snapshots, gated, goal_and_grad):
    """The controller's one compiled call = the core's estimation tick with the executed action,
    then the decision from rest at the new state with the next key split, on the core's
    *gated* backend (the reference; the controller runs on the Jacobian one): the same next
    state, every path's gradient norm (path by path; the gradients themselves are compared
    backend against backend in the core's drawer tests), the same winning path, and the action of
    eq. 3 and the step rule computed here from the gated direction. The sum mode descends
    the total, which is ``jax.grad`` of the unrolled goal (the path-sum identity)."""
    ctrl, snaps = snapshots
    net = ctrl.d.net
    assert net.backend == "jacobian" and gated.path_labels() == net.path_labels()
    state, action, key, steps, sensed, _ = snaps["grasped"]
    nxt, _ = gated.tick(state, action, sensed)
    next_key, sub = jax.random.split(key)
    for mode in ("steepest", "sum"):
        toggles = net.toggles((), mode)
        st, act, key2, steps2, rep = ctrl.d.step(state, action, sensed, toggles, True, key, steps)
        for k in nxt:
            np.testing.assert_allclose(np.asarray(st[k]), np.asarray(nxt[k]), rtol=1e-5, atol=1e-9, err_msg=k)
        assert np.array_equal(np.asarray(key2), np.asarray(next_key))
        ref = gated.decide(nxt, ZERO, sensed, mode=mode, key=sub)
        norms = np.asarray(ref.selection.norms).max(axis=1)
        np.testing.assert_allclose(np.asarray(rep["norms"]), norms, rtol=0, atol=2e-3 * norms.max())
        assert np.count_nonzero(norms) > 10 and np.all(np.asarray(rep["norms"])[norms == 0] == 0)
        x_hand = float(np.asarray(st["x_hand"])[0])
        if mode == "steepest":
            top = np.sort(norms)
            assert top[-1] > 1.01 * top[-2]                             # no near-tie at this state
            assert int(rep["path"]) == int(ref.selection.path)
            direction = {a: np.asarray(v, float) for a, v in ref.selection.direction.items()}
            want_a = _control_law_np(direction, x_hand, steps, int(ref.selection.path))
        else:
            total = goal_and_grad(ZERO, nxt, sensed)[1]
            for a in total:
                t = np.asarray(total[a])
                np.testing.assert_allclose(np.asarray(ref.total[a]), t, rtol=0, atol=5e-3 * np.abs(t).max())
            want_a = _control_law_np({a: np.asarray(v, float) for a, v in total.items()}, x_hand, steps, -1)
        np.testing.assert_allclose(np.asarray(rep["a"]), want_a, atol=5e-3, err_msg=mode)
        np.testing.assert_allclose(np.concatenate([np.asarray(act["a_ee"]), np.asarray(act["a_hand"])]),
                                   np.asarray(rep["a"]), atol=1e-7)


def _signature(tree):
    return [(np.shape(x), jnp.result_type(x), getattr(x, "weak_type", False)) for x in jax.tree.leaves(tree)]


def test_the_controller_step_compiles_once_per_input_type(snapshots):
    """The step's inputs after a reset have the types of those after a step (else the first two
    steps of every process compile the step twice), and toggles, target and mode are array
    inputs: switching them does not retrace it."""
    ctrl, snaps = snapshots
    *_, obs = snaps["approach"]
    c = AiconController(target=0.2)
    c.reset(obs, (np.array([0.75, 0.0, 0.7]), 1e-4 * np.eye(3), (math.pi, 0.0), 1e-3 * np.eye(2), 0.0))
    before = (c.state, c.action, c.key, c.steps)
    c.step(obs)
    after = (c.state, c.action, c.key, c.steps)
    assert _signature(before) == _signature(after)
    state, action, key, steps, sensed, _ = snaps["approach"]
    d = ctrl.d
    d.step(state, action, sensed, ctrl.toggles, True, key, steps)
    n = d._step._cache_size()
    for passive, mode, target in (((), "sum", 0.1), (NW.REDUCED, "steepest", 0.3)):
        d.step(state, action, dict(sensed, target=np.float32(target)), d.net.toggles(passive, mode), False, key, steps)
    assert d._step._cache_size() == n


# ------------------------------------------------------------------ (b) determinism
@pytest.fixture(scope="module")
def short_runs():
    """Seed 3 of the nominal condition for 2 s, each in a fresh world: every tick, and every 10th."""
    sc, _ = condition("nominal")
    return run_episode("aicon", sc, seed=3, time_limit=2.0), run_episode("aicon", sc, seed=3, time_limit=2.0,
                                                                          log_every=10)


def test_same_seed_same_run(runs, short_runs):
    """A fresh world, a reused one, and a thinned log: the same ticks, number for number."""
    full, thin = short_runs
    n = len(full.ticks)
    assert n == 50
    assert full.ticks == runs["nominal", 3].ticks[:n]
    assert thin.ticks == full.ticks[::10]
    assert full.ticks[-1]["a_ee"] != runs["nominal", 4].ticks[n - 1]["a_ee"]   # another seed, another run


# ------------------------------------------------------------------ (c) no ground truth
TRUTH = {f.name for f in dataclasses.fields(Info)} - {"t", "joint_pos"}


def test_the_observation_carries_no_ground_truth():
    fields = {f.name for f in dataclasses.fields(Observation)}
    assert not fields & TRUTH, fields & TRUTH
    assert {"drawer_q", "handle_pos", "drawer_axis", "grasped", "handle_visible", "disturbance"} <= TRUTH


class _Recording:
    """An observation that records which of its attributes were read."""

    def __init__(self, obs):
        self._obs, self.read = obs, set()

    def __getattr__(self, name):
        self.read.add(name)
        return getattr(self._obs, name)


def test_the_controller_reads_only_the_observation(snapshots):
    """What a step reads is a field (or method) of the Observation, and the controller holds
    no ``Info``: the step is the same for the observation and for a proxy that logs reads."""
    ctrl, snaps = snapshots
    *_, obs = snaps["approach"]
    c1, c2 = AiconController(target=0.2), AiconController(target=0.2)
    prior = (np.array([0.75, 0.0, 0.7]), 1e-4 * np.eye(3), (math.pi, 0.0), 1e-3 * np.eye(2), 0.0)
    c1.reset(obs, prior)
    c2.reset(obs, prior)
    rec = _Recording(obs)
    d1, d2 = c1.step(obs), c2.step(rec)
    np.testing.assert_array_equal(d1.a_ee, d2.a_ee)
    allowed = {f.name for f in dataclasses.fields(Observation)} | {"camera_pose", "ft_world"}
    assert rec.read and rec.read <= allowed, rec.read - allowed
    for c in (c1, ctrl):
        assert not any(isinstance(v, Info) for v in vars(c).values())


class _ScrambledTruth:
    """A world whose ground truth (``Info``) is wrong after the reset; the observation is the real one."""

    def __init__(self, env):
        self.env = env

    def __getattr__(self, name):
        return getattr(self.env, name)

    def step(self, a_ee, a_hand):
        obs, info = self.env.step(a_ee, a_hand)
        return obs, dataclasses.replace(info, drawer_q=info.drawer_q + 0.5, handle_pos=info.handle_pos + 1.0,
                                        handle_closed_pos=info.handle_closed_pos - 1.0, drawer_axis=-info.drawer_axis,
                                        grasped=not info.grasped, handle_visible=not info.handle_visible,
                                        cabinet_pos=info.cabinet_pos + 1.0, disturbance="heavy")


def test_estimates_do_not_change_when_the_truth_is_scrambled(short_runs):
    """The same episode with every ground-truth field of ``Info`` wrong after the reset (the prior
    is the scenario's, read once at the reset): every estimate and action is the same."""
    full, _ = short_runs
    sc, _ = condition("nominal")
    env = DrawerEnv(sc, seed=3)
    try:
        log = run_episode("aicon", sc, seed=3, time_limit=2.0, env=_ScrambledTruth(env))
    finally:
        env.close()
    truth_keys = {"true_q", "true_handle", "true_axis", "grasped", "visible", "disturbance"}
    assert len(log.ticks) == len(full.ticks)
    for a, b in zip(log.ticks[1:], full.ticks[1:]):
        assert a["true_q"] != b["true_q"]
        mine = {k: v for k, v in a.items() if k not in truth_keys}
        assert mine == {k: v for k, v in b.items() if k not in truth_keys}


# ------------------------------------------------------------------ (d) behaviours over seeds
def _first(mask) -> int | None:
    idx = np.flatnonzero(mask)
    return int(idx[0]) if len(idx) else None


def _phases(log):
    """Per run: the first tick of the approach path, of the grasp path after it, the first true
    grasp, and the share of ticks won by pull paths from 10 ticks after that grasp."""
    beh = np.array(B.tick_behaviours(log), dtype=object)
    grasped = log.column("grasped") > 0.5
    kg = _first(grasped)
    ka = _first(beh == "approach")
    kh = None if ka is None else _first(beh[ka:] == "grasp")
    kh = None if kh is None else ka + kh
    pull = float(np.mean(beh[kg + 10:] == "pull")) if kg is not None and len(beh) > kg + 10 else 0.0
    return ka, kh, kg, pull


def test_nominal_opens_the_drawer_in_most_seeds(runs):
    """Measured: 5 of 5 (and 8 of 8 over seeds 0-7), each settled at the target in ~10.5 s."""
    logs = [runs["nominal", s] for s in SEEDS]
    ok = [log.success and abs(log.final_q - 0.20) <= 0.02 for log in logs]
    assert sum(ok) >= 4, [log.reason for log in logs]
    lo, _ = wilson(sum(ok), len(ok))
    assert lo > 0.3


def test_nominal_approach_then_grasp_then_pull(runs):
    """Paper §V-B (c): the approach path wins first, then the hand's path (it closes the hand
    near the handle: EE within 3 cm of it at the first true grasp, hand still open far from it),
    and after the grasp pull paths win most ticks. Measured: all of it in 5 of 5 seeds (the grasp
    path first wins 16-42 ticks before the grasp; pull wins every tick from 10 after it)."""
    good = []
    for s in SEEDS:
        log = runs["nominal", s]
        ka, kh, kg, pull = _phases(log)
        ee = np.array([t["ee"][:3] for t in log.ticks])
        handle = np.array([t["true_handle"] for t in log.ticks])
        hand = log.column("hand")
        ordered = ka is not None and kh is not None and kg is not None and ka < kh <= kg + 5
        near = kg is not None and np.linalg.norm(ee[kg] - handle[kg]) < 0.03 and hand[kg] < 0.8 and \
            bool((hand[:max(1, kg - 40)] > 0.9).all())
        good.append(ordered and near and pull > 0.5)
        print(f"seed {s}: approach {ka}, grasp path {kh}, grasped {kg}, pull share {pull:.2f}, near {near}")
    assert sum(good) >= 4, good


def test_heavy_disturbance_recovers_by_regrasping(runs):
    """Paper §V-B (e): the drawer is taken out of the hand and pushed shut; the handle belief
    widens, the camera finds the handle again, the hand re-grasps and opens the drawer.
    Measured: re-grasped, seen again first and opened in 5 of 5 seeds (8 of 8 over seeds 0-7)."""
    good = []
    for s in SEEDS:
        log = runs["heavy-disturbance", s]
        m = B.perception_metrics(log)
        assert m.heavy, f"seed {s}: the disturbance never happened"
        dist = np.array([t["disturbance"] == "heavy" for t in log.ticks])
        k = int(np.argmax(dist))
        tr = log.column("tr_sigma_drawer")
        widened = tr[k:k + 50].max() > 20 * tr[k - 1]
        good.append(bool(m.regrasped) and bool(m.seen_before_regrasp) and widened and log.success)
        print(f"seed {s}: {B.describe_run(log)}; widened x{tr[k:k + 50].max() / tr[k - 1]:.0f}")
    assert sum(good) >= 4, good


# ------------------------------------------------------------------ (e) the controller's rules
def test_step_scale_halves_on_a_reversal_of_the_same_path_only():
    """Per action part: a reversal within one path halves that part's step (the others keep
    theirs), agreement grows it back to 1, a long dither stops at the floor, another path
    starts at the full step."""
    def run(a, path, s):
        out, s = step_scale(jnp.asarray(a, jnp.float32), jnp.asarray(path), s)
        return np.asarray(out, float), s

    up = np.array([0, 0, 1.0, 0.1, 0, 0, -1.0])
    down = np.array([0, 0, -1.0, 0.1, 0, 0, -1.0])      # linear part reverses; angular and hand agree
    s = StepState(jnp.asarray(3), jnp.asarray(up, jnp.float32), jnp.ones(3))
    a, s = run(down, 3, s)
    np.testing.assert_allclose(a, down * np.array([STEP_DOWN] * 3 + [1.0] * 4))
    a, s = run(up, 3, s)
    assert float(s.scale[0]) == STEP_DOWN ** 2
    a, s = run(up, 3, s)                                 # agreement: grows by STEP_UP
    assert float(s.scale[0]) == pytest.approx(STEP_DOWN ** 2 * STEP_UP)
    for _ in range(40):                                  # a long dither is bounded below
        a, s = run(-np.asarray(s.direction), 3, s)
    assert float(s.scale[0]) == STEP_MIN and np.linalg.norm(a[:3]) == pytest.approx(STEP_MIN)
    a, s = run(down, 5, s)                               # another path wins: full step
    np.testing.assert_allclose(a, down)
    assert np.all(np.asarray(s.scale) == 1.0) and int(s.path) == 5
    a, s = run(down * np.array([1.0] * 6 + [-1.0]), 5, s)   # the hand reverses, the arm parts agree
    assert list(np.asarray(s.scale)) == [1.0, 1.0, STEP_DOWN] and a[6] == pytest.approx(STEP_DOWN)


def test_reduced_ablation_drops_exactly_the_documented_paths(snapshots):
    """``aicon-reduced`` freezes p_visible where w_cam reads it and Sigma_drawer where p_grasped
    reads it: a path is disabled iff it uses one of those two edges. So every visibility path
    is off and approach, grasp and pull paths stay; the view-change paths it keeps run
    Sigma_drawer into the joint, whose mean takes no gradient from it in decisions, so they
    carry exactly nothing, at states before and after the grasp."""
    ctrl, snaps = snapshots
    net = ctrl.d.net
    en = net.enabled(NW.REDUCED)
    frozen = {("p_visible", "w_cam"), ("Sigma_drawer", "p_grasped")}
    beh = [B.behaviour(p) for p in net.paths]
    for p, e in zip(net.paths, en):
        names = [n for n, _ in p.nodes]
        assert bool(e) == frozen.isdisjoint(zip(names[:-1], names[1:])), p.label()
    for b in ("pull", "approach", "grasp"):
        assert all(e for e, x in zip(en, beh) if x == b), b
    assert not any(e for e, x in zip(en, beh) if x == "visibility")
    assert any(not e for e, x in zip(en, beh) if x == "view change")
    rep = B.representative_paths(net)
    assert all(en[rep[b]] for b in ("pull", "approach", "grasp")) and not en[rep["visibility"]]
    assert np.array_equal(np.asarray(AiconController.named("aicon-reduced").toggles.enabled), en)
    kept_view = np.array([e and x == "view change" for e, x in zip(en, beh)])
    for label, (state, action, key, steps, sensed, _) in snaps.items():
        red = net.toggles(NW.REDUCED, "steepest")
        *_, rep_red = ctrl.d.step(state, action, sensed, red, True, key, steps)
        norms = np.asarray(rep_red["norms"])
        assert norms.max() > 0, label
        assert np.all(norms[~en] == 0) and np.all(norms[kept_view] == 0), label
        assert en[int(rep_red["path"])], label


def test_diverging_estimator_or_nonfinite_state_stops_with_a_reason(snapshots):
    """The controller's own checks, each with its reason and a zero action; and the episode
    ends at once, failed, saying why."""
    ctrl, snaps = snapshots
    state, action, key, steps, sensed, obs = snaps["approach"]
    cases = {"nan": ("Sigma_drawer", lambda S: S * np.nan, 1),
             "wide": ("Sigma_drawer", lambda S: S + 2.0 * jnp.eye(3), 2),
             "q": ("x_kin", lambda k: k.at[2].set(3.0), 3)}
    for name, (key_name, bad, code) in cases.items():
        st = dict(state, **{key_name: bad(state[key_name])})
        *_, rep = ctrl.d.step(st, action, sensed, ctrl.toggles, True, key, steps)
        assert int(rep["stop"]) == code, name
        assert np.all(np.asarray(rep["a"]) == 0.0), name
    assert all(STOPS[1:]) and "not finite" in STOPS[1]

    class Corrupted(AiconController):
        def step(self, obs):
            if self.k == 5:
                self.state = dict(self.state, x_drawer=self.state["x_drawer"] * np.nan)
            self.k += 1
            return super().step(obs)

    c = Corrupted(target=0.2)
    c.k = 0
    sc, _ = condition("nominal")
    log = run_episode(c, sc, seed=0, time_limit=5.0)
    assert log.stop == Stop.CONTROLLER.value and "not finite" in log.reason and not log.success
    assert len(log.ticks) == 5


def test_the_target_is_a_sensed_input_and_at_the_target_the_robot_holds(snapshots, goal_and_grad):
    """``target`` reaches the goal as a sensed value: another target, another goal and other
    gradients, without a retrace; at the target the unrolled tick ends at, every path gradient
    vanishes and the robot holds (before the grasp, where the nominal pull moves nothing). Eq. 3's
    gain (1e10) turns the float32 residue of a vanished gradient (~1e-14) into a command of
    ~1e-4 of the cap (measured 6e-4): that is holding still."""
    ctrl, snaps = snapshots
    state, action, key, steps, sensed, obs = snaps["approach"]
    assert A.sensed_from_obs(obs, ctrl.R0, ctrl.calib, 0.1, ctrl.f_rest)["target"] == np.float32(0.1)
    assert AiconController.named("aicon", target=0.1).target == 0.1
    net = ctrl.d.net
    nxt, *_ = ctrl.d.step(state, action, sensed, ctrl.toggles, True, key, steps)
    g = {t: float(goal_and_grad(ZERO, nxt, dict(sensed, target=np.float32(t)))[0]) for t in (0.0, 0.1, 0.2)}
    q_end = (g[0.0] - g[0.2] + 0.04) / 0.4                 # (q - t)^2 at two targets: the q the ticks end at
    assert g[0.1] == pytest.approx((q_end - 0.1) ** 2, rel=1e-4)
    assert abs(q_end) < 0.01 and g[0.2] > 0.03
    reps = {}
    for t in (0.2, 0.1, q_end):
        *_, reps[t] = ctrl.d.step(state, action, dict(sensed, target=np.float32(t)), ctrl.toggles, True, key, steps)
    n2, n1, n0 = (np.asarray(reps[t]["norms"]) for t in (0.2, 0.1, q_end))
    assert n2.max() > 0 and not np.allclose(n1, n2)
    assert n0.max() < 1e-6 * n2.max()
    assert np.abs(np.asarray(reps[q_end]["a"])).max() < 2e-3 < np.abs(np.asarray(reps[0.2]["a"])).max()


# ------------------------------------------------------------------ motion metrics and statistics
def test_motion_metrics_use_every_tick_not_the_thinned_log(short_runs):
    """Path length and jerk (fig. 6) do not depend on ``log_every``; they equal the metrics of
    the full log, recomputed here from every logged tick by the same formula."""
    full, thin = short_runs
    assert len(thin.ticks) < len(full.ticks) // 5
    col = {k: [t[k] for t in full.ticks] for k in ("t", "a_ee", "a_hand", "path")}
    ref = motion_metrics(col["t"], [t["ee"][:3] for t in full.ticks], col["a_ee"], col["a_hand"], col["path"])
    bare = type(full)(**{**full.to_dict(), "meta": {}})    # e.g. a log written by other code
    keys = ("path_length", "jerk_rms", "accel_rms", "jerk_rms_off_hand", "jerk_share_hand", "jerk_share_path",
            "jerk_rms_ang", "jerk_rms_hand", "jerk_action")
    for key in keys:
        assert thin.summary()[key] == pytest.approx(full.summary()[key], rel=1e-9), key
        assert full.summary()[key] == pytest.approx(ref[key], rel=1e-4, abs=1e-9), key   # the log rounds to 6 digits
        assert bare.summary()[key] == pytest.approx(ref[key], rel=1e-4, abs=1e-9), key   # no meta: from the ticks alone
    assert full.summary()["path_length"] > 0.05


def test_action_jerk_of_quadratic_commands_is_their_constant_third_derivative():
    """A command ``v(t) = j t^2 / 2`` has the constant jerk ``j``; sampled exactly, its second
    difference over dt^2 is ``j``. Linear x, angular z and the hand each get their own ``j``;
    the action jerk is their norm in units of the caps (0.06 m/s, 0.15 rad/s, 2 /s)."""
    t = np.arange(50) * 0.04
    j_lin, j_ang, j_hand = 0.3, 1.2, 4.0
    a_ee = np.zeros((50, 6))
    a_ee[:, 0], a_ee[:, 5] = j_lin * t ** 2 / 2, j_ang * t ** 2 / 2
    m = motion_metrics(t, np.zeros((50, 3)), a_ee, j_hand * t ** 2 / 2, np.zeros(50))
    assert m["jerk_rms"] == pytest.approx(j_lin) and m["jerk_rms_ang"] == pytest.approx(j_ang)
    assert m["jerk_rms_hand"] == pytest.approx(j_hand)
    assert m["jerk_action"] == pytest.approx(math.sqrt((j_lin / 0.06) ** 2 + (j_ang / 0.15) ** 2 + (j_hand / 2) ** 2))
    assert "jerk_action" not in motion_metrics(t, np.zeros((50, 3)), a_ee)   # no hand: no action jerk


def test_jerk_sources_charge_each_command_step_to_its_switch(runs):
    """``jerk_sources`` against a tick-by-tick reference: a second difference centred on tick c
    is charged to a hand switch if the hand starts or stops between c-1 and c or between c and
    c+1, else to a path switch if the path changes there."""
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
    with pytest.raises(ValueError, match="shape"):
        jerk_sources(t, v[:, 0], hand, path)
    flip = jerk_sources(t[:4], [[0, 0, 0], [1, 0, 0], [0, 0, 0], [1, 0, 0]], [0, 1, 0, 1], [0, 0, 0, 0])
    assert flip["share_hand_switch"] == 1.0 and math.isnan(flip["jerk_rms_off_hand"])
    # on a real run (every tick logged) it gives the run's own jerk metric
    real = runs["nominal", 0]
    js = real.jerk_sources()
    assert js["jerk_rms"] == pytest.approx(real.summary()["jerk_rms"], rel=1e-3)
    assert js["hand_switches"] >= 2            # at least: the hand closes, and stops


def test_wilson_interval_contains_the_rate_and_matches_the_formula():
    """95 % Wilson interval: contains k/n (also at k = 0 and n) and agrees with the closed form
    at an interior point (Wilson 1927; 8/10 -> [0.490, 0.943])."""
    for n in range(1, 201):
        for k in (0, n // 3, n):
            lo, hi = wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0
    np.testing.assert_allclose(wilson(8, 10), (0.4902, 0.9433), atol=5e-4)
    assert wilson(0, 0) == (0.0, 1.0)


def test_every_aicon_variant_is_a_named_controller():
    assert set(CONTROLLERS) <= set(CONTROLLER_NAMES)
    assert AiconController.named("aicon-sum-plain").mode == AiconController.named("aicon-sum").mode
    assert not AiconController.named("aicon-plain").step_adapt and AiconController.named("aicon").step_adapt
    with pytest.raises(ValueError, match="unknown AICON controller 'aicon-x'"):
        AiconController.named("aicon-x")
    with pytest.raises(ValueError, match="mode must be one of"):
        AiconController(mode="fastest")

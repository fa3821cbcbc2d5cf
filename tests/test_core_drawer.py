"""The core's two path-gradient backends on the real drawer network, path by path, at states of a real episode.

The controller runs on the Jacobian-product backend (:func:`aicon_lite.drawer.aicon.network.build`);
the gated backend (one gated backward pass per path) is the core's reference, and the sum
over all paths must be ``jax.grad`` of the unrolled goal (the path-sum identity). The gated
backend compiles slowly on this network (tens of seconds), so it is compiled once and
compared at three states only: the start of an episode, on the way in, and just after the
first grasp, from a nominal run of the controller itself.
"""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aicon_lite.core import compile
from aicon_lite.drawer.aicon import adapters as A
from aicon_lite.drawer.aicon.controller import AiconController, prior_belief
from aicon_lite.drawer.aicon.network import REDUCED
from aicon_lite.drawer.conditions import condition
from aicon_lite.drawer.env import DrawerEnv


def _episode_states(after_grasp: int = 5, on_the_way: int = 40):
    """(state, sensed, label) of a nominal AICON run: tick 0, tick ``on_the_way``, ``after_grasp`` ticks after the
    first true grasp. The state is the controller's own after its estimation tick, as its decision sees it."""
    sc, target = condition("nominal")
    env = DrawerEnv(sc, seed=0)
    try:
        obs, info = env.reset(0, sc)
        ctrl = AiconController(target=target)
        ctrl.reset(obs, prior_belief(env.scenario, info))
        out, grasped_at = [], None
        for k in range(int(round(sc.time_limit / env.dt))):  # bounded by the time limit
            d = ctrl.step(obs)
            sensed = A.sensed_from_obs(obs, ctrl.R0, ctrl.calib, ctrl.target, ctrl.f_rest)
            if k in (0, on_the_way):
                out.append((dict(ctrl.state), sensed, f"tick {k}"))
            if grasped_at is not None and k == grasped_at + after_grasp:
                out.append((dict(ctrl.state), sensed, f"tick {k}, grasped"))
                break
            obs, info = env.step(d.a_ee, d.a_hand)
            if grasped_at is None and info.grasped:
                grasped_at = k
    finally:
        env.close()
    assert len(out) == 3, "the nominal run never grasped the handle"
    return ctrl, out


@pytest.fixture(scope="module")
def drawer():
    ctrl, states = _episode_states()
    jac = ctrl.d.net
    gated = compile(jac.spec, horizon=jac.horizon, backend="gated")
    return jac, gated, states


ACTIONS = {"rest": {"a_ee": np.zeros(6, np.float32), "a_hand": np.zeros(1, np.float32)},
           "moving": {"a_ee": np.array([0.3, -0.2, 0.1, 0.05, 0.0, -0.1], np.float32),
                      "a_hand": np.array([-0.4], np.float32)}}


def _close(got, want, rtol=2e-3):
    """Path by path: each path's gradient within ``rtol`` of the largest gradient of that action."""
    for k in want:
        a, b = np.asarray(want[k]), np.asarray(got[k])
        scale = max(np.abs(a).max(), 1e-30)
        np.testing.assert_allclose(b, a, rtol=0, atol=rtol * scale, err_msg=k)


def test_the_states_are_the_ones_of_the_run(drawer):
    jac, _, states = drawer
    assert [s[2] for s in states][:2] == ["tick 0", "tick 40"] and states[2][2].endswith("grasped")
    w = [float(s["w_grasp"]) for s, *_ in states]
    assert w[0] < 0.1 and w[2] > 0.5            # the network believes the grasp at the last state


def test_jacobian_backend_equals_gated_path_by_path(drawer):
    jac, gated, states = drawer
    assert jac.backend == "jacobian" and jac.path_labels() == gated.path_labels()
    for state, sensed, label in states:
        for name, act in ACTIONS.items():
            g = gated.decide(state, act, sensed)
            j = jac.decide(state, act, sensed)
            assert np.abs(np.asarray(g.grads["a_ee"])).max() > 0, (label, name)
            _close(j.grads, g.grads)
            _close(j.total, g.total)
            assert int(j.selection.path) == int(g.selection.path), (label, name)


def test_the_paths_sum_to_the_gradient_of_the_unrolled_goal(drawer):
    """Independent of both backends: ``jax.grad`` of g after the unrolled ticks is the sum over every path."""
    jac, _, states = drawer
    full = jax.jit(jax.grad(jac.unrolled_goal))       # one compile for the three states
    act = {k: jnp.asarray(v) for k, v in ACTIONS["moving"].items()}
    for state, sensed, label in states:
        want = full(act, state, sensed)
        assert np.abs(np.asarray(want["a_ee"])).max() > 0, label
        got = jac.decide(state, act, sensed).total
        _close(got, want, rtol=5e-3)


def test_jacobian_backend_equals_gated_under_the_reduced_ablation(drawer):
    """Frozen regime inputs (``reduced``): disabled paths carry nothing, the rest agree with the gated backend."""
    jac, gated, states = drawer
    en = jac.enabled(REDUCED)
    assert 0 < en.sum() < len(en)
    for state, sensed, label in states[:2]:
        g = gated.decide(state, ACTIONS["rest"], sensed, passive=REDUCED)
        j = jac.decide(state, ACTIONS["rest"], sensed, passive=REDUCED)
        _close(j.grads, g.grads)
        for k in j.grads:
            assert np.all(np.asarray(j.grads[k])[~en] == 0), (label, k)
        assert int(j.selection.path) == int(g.selection.path), label

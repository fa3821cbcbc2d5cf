"""The core's Jacobian backend on the real drawer network: the same path gradients as the gated backend and
as the drawer's own local-Jacobian decider, at states of a real episode start and variations of it.

Kept cheap: one environment reset (no control ticks); the gated and the drawer's
decider are the cached ones of :func:`aicon_lite.drawer.controller.decider`
(the drawer tests compile the same calls), so only the Jacobian backend is new.
"""

import numpy as np
import pytest

from aicon_lite.core import compile
from aicon_lite.drawer import network as N
from aicon_lite.drawer.controller import decider, prior_belief
from aicon_lite.drawer.env import DrawerEnv
from aicon_lite.drawer.experiments import condition


def _states():
    """(state, sensed) at the start of an uncertain episode, then nearer the handle, then grasped."""
    sc, _ = condition("uncertain")
    env = DrawerEnv(sc, seed=0)
    obs, info = env.reset(0, sc)
    env.close()
    mean, cov, axis, axis_cov, q0 = prior_belief(sc, info)
    R0 = np.asarray(obs.ee_rot, float)
    calib = N.calib_vector(R0, obs.camera)
    start = {k: np.asarray(v) for k, v in N.initial_state(obs, mean, cov, axis, axis_cov, q0).items()}
    sensed = N.sensed_from_obs(obs, R0, calib, real=0.0)
    near = dict(start, x_ee=start["x_ee"].copy())
    near["x_ee"][:3] = 0.5 * (start["x_ee"][:3] + np.asarray(mean, np.float32))
    grasped = dict(near, x_hand=np.array([0.3], np.float32), w_grasp=np.float32(0.8),
                   Sigma_drawer=(0.3 * start["Sigma_drawer"]).astype(np.float32))
    grasped["x_ee"] = start["x_ee"].copy()
    grasped["x_ee"][:3] = np.asarray(mean, np.float32) - np.float32(0.01)
    return [({k: np.asarray(v, np.float32) for k, v in st.items()}, dict(sensed, z_grip=np.float32(st["w_grasp"])))
            for st in (start, near, grasped)]


@pytest.fixture(scope="module")
def drawer():
    c, fd = decider()
    return c, fd, compile(c.spec, horizon=c.horizon, backend="jacobian"), _states()


def _close(got, want):
    for k in want:
        a, b = np.asarray(want[k]), np.asarray(got[k])
        np.testing.assert_allclose(b, a, rtol=1e-3, atol=1e-6 * max(np.abs(a).max(), 1e-30))


def test_jacobian_backend_equals_gated_and_the_drawer_decider(drawer):
    c, fd, cj, states = drawer
    assert cj.path_labels() == c.path_labels()
    act = {"a_ee": np.array([0.3, -0.2, 0.1, 0.05, 0.0, -0.1], np.float32), "a_hand": np.array([-0.4], np.float32)}
    for state, sensed in states:
        gated = c.decide(state, act, sensed)
        fast = fd.decide(state, act, sensed, enabled=c.enabled(()))
        jac = cj.decide(state, act, sensed)
        assert np.abs(np.asarray(gated.grads["a_ee"])).max() > 0
        _close(jac.grads, gated.grads)
        _close(jac.grads, fast.grads)
        _close(jac.total, gated.total)
        assert int(jac.selection.path) == int(gated.selection.path) == int(fast.selection.path)


def test_jacobian_backend_equals_gated_under_the_reduced_ablation(drawer):
    """Frozen regime inputs (the drawer's ``reduced`` ablation): disabled paths carry nothing, the rest agree."""
    c, _, cj, states = drawer
    en = c.enabled(N.REDUCED)
    assert 0 < en.sum() < len(en)
    zero = {"a_ee": np.zeros(6, np.float32), "a_hand": np.zeros(1, np.float32)}
    for state, sensed in states[:2]:
        gated = c.decide(state, zero, sensed, passive=N.REDUCED)
        jac = cj.decide(state, zero, sensed, passive=N.REDUCED)
        _close(jac.grads, gated.grads)
        for k in jac.grads:
            assert np.all(np.asarray(jac.grads[k])[~en] == 0)
        assert int(jac.selection.path) == int(gated.selection.path)

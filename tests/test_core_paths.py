"""The core on the toy network: selection is eq. (4), toggles and errors behave.

That the path gradients are exact (both backends) is checked in ``test_core_backends.py``.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from aicon_lite.core import Network, NetworkError, descend, pick_max, prev
from aicon_lite.core.toy import initial_state, run_toy, toy_network


def test_toy_steepest_path_changes_with_regime():
    c = toy_network()
    act = {"v": jnp.asarray(0.5), "push": jnp.asarray(0.0)}
    labels = c.path_labels()
    closed = c.decide(initial_state(0.53, 0.0), act, {}).selection  # pressed against the door
    assert labels[int(closed.path)].startswith("push → door"), labels[int(closed.path)]
    opened = c.decide(initial_state(0.53, 1.0), act, {}).selection
    assert labels[int(opened.path)] == "v → x ⇒ x → g"
    far = c.decide(initial_state(0.0, 0.0), act, {}).selection
    assert labels[int(far.path)] == "v → x ⇒ x → g"


def test_toy_sum_ablation_differs_and_cancels():
    c = toy_network()
    state, act = initial_state(0.47, 0.0), {"v": jnp.asarray(0.5), "push": jnp.asarray(0.0)}
    out = c.decide(state, act, {})
    v_paths = [k for k, p in enumerate(c.paths) if p.action == "v"]
    g = np.asarray(out.grads["v"])[v_paths]
    assert (g > 0).any() and (g < 0).any(), "the walking paths should conflict in sign"
    assert abs(g.sum()) < np.abs(g).max()  # they partly cancel in the sum
    steep, summed = run_toy("steepest"), run_toy("sum")
    assert steep.reason == "goal reached" and summed.reason == "goal reached"
    assert len(steep.x) != len(summed.x) or not np.allclose(steep.x, summed.x)
    assert set(steep.path) >= {1, 2, 3} or len(set(steep.path)) >= 3  # walks, backs off, pushes


def test_toy_passive_interconnection_removes_subgoal():
    c = toy_network()
    en = c.enabled(("passable",))
    assert not all(en) and any(en)
    for k, p in enumerate(c.paths):
        assert en[k] == ("door" not in p.quantities or p.quantities.index("door") > p.quantities.index("passable"))
    log = run_toy("steepest", passive=("passable",), steps=80)
    assert log.reason.startswith("step bound") and log.x[-1] < 0.62 and log.door[-1] == 0.0
    assert run_toy("steepest", steps=80).reason == "goal reached"


def test_decide_compiles_once():
    c = toy_network()
    act = {"v": jnp.asarray(0.0), "push": jnp.asarray(0.0)}
    c.decide(initial_state(), act, {})
    c.tick(initial_state(), act, {})
    n = c.trace_count
    for k in range(6):
        c.decide(initial_state(0.1 * k, 0.1), {"v": jnp.asarray(0.1 * k), "push": jnp.asarray(0.0)}, {},
                 mode=k % 2, key=jax.random.PRNGKey(k), passive=("passable",) if k % 3 else ())
        c.tick(initial_state(0.1 * k), act, {}, passive=("passable",) if k % 2 else ())
    assert c.trace_count == n


def test_tie_breaking_is_seeded():
    scores = jnp.array([1.0, 3.0, 3.0, 0.5, 3.0])
    picks = {int(pick_max(scores, jax.random.PRNGKey(s))) for s in range(40)}
    assert picks == {1, 2, 4}
    assert int(pick_max(scores, jax.random.PRNGKey(7))) == int(pick_max(scores, jax.random.PRNGKey(7)))


def test_descend_is_eq3_with_speed_cap():
    a, g = jnp.array([1.0, 0.0]), jnp.array([0.3, 0.4])
    np.testing.assert_allclose(descend(a, g, 0.1), a - 0.1 * g)
    capped = descend(a, g, 10.0, max_step=0.5)
    np.testing.assert_allclose(np.linalg.norm(np.asarray(a - capped)), 0.5, rtol=1e-6)


def _base():
    net = Network()
    net.action("a", (2,))
    return net


def test_bad_declarations_name_the_culprit():
    net = _base()
    net.component("x", lambda x, a: x + a, inputs=(prev("x"), "b"), shape=(2,))
    net.goal("g", lambda x: jnp.sum(x ** 2), inputs=("x",))
    with pytest.raises(NetworkError, match="unknown quantity 'b'"):
        net.build()
    net = _base()
    net.component("x", lambda x, a: x + a, inputs=(prev("x"), "a"), shape=(3,))
    net.goal("g", lambda x: jnp.sum(x ** 2), inputs=("x",))
    with pytest.raises(NetworkError, match="component 'x' fails on its declared input shapes"):
        net.build()
    net = _base()
    net.connection("y", lambda a: jnp.concatenate([a, a]), inputs=("a",), shape=(2,))
    net.goal("g", lambda y: jnp.sum(y ** 2), inputs=("y",))
    with pytest.raises(NetworkError, match=r"shape mismatch: connection 'y' returns shape \(4,\), declared \(2,\)"):
        net.build()
    net = _base()
    net.connection("u", lambda a, w: a + w, inputs=("a", "w"), shape=(2,))
    net.connection("w", lambda u: u, inputs=("u",), shape=(2,))
    net.goal("g", lambda x: jnp.sum(x ** 2), inputs=("w",))
    with pytest.raises(NetworkError, match="algebraic loop.*u.*w"):
        net.build()
    net = _base()
    net.action("b", (2,))
    net.component("x", lambda x: 0.5 * x, inputs=(prev("x"),), shape=(2,))
    net.connection("y", lambda a: a, inputs=("a",), shape=(2,))
    net.goal("g", lambda x: jnp.sum(x ** 2), inputs=("x",))
    with pytest.raises(NetworkError, match="goal 'g' has no path to any action"):
        net.build()
    net = _base()
    with pytest.raises(NetworkError, match="duplicate name 'a'"):
        net.sensed("a", (1,))
    net = _base()
    net.connection("y", lambda a: a, inputs=("a",), shape=(2,), regime=("z",))
    net.goal("g", lambda y: jnp.sum(y), inputs=("y",))
    with pytest.raises(NetworkError, match="regime input 'z'"):
        net.build()
    c = toy_network()
    with pytest.raises(NetworkError, match="not an active interconnection"):
        c.enabled(("x",))


def test_horizon_too_short_is_an_error():
    net = _base()
    net.component("x", lambda x, a: x + a, inputs=(prev("x"), "a"), shape=(2,))
    net.connection("y", lambda x: 2 * x, inputs=(prev("x"),), shape=(2,))
    net.goal("g", lambda y: jnp.sum(y ** 2), inputs=("y",))
    with pytest.raises(NetworkError, match="horizon=1"):
        net.build(horizon=1)
    assert len(net.build(horizon=2).paths) == 1


def test_decide_options_are_checked():
    c = toy_network()
    st, act = initial_state(), {"v": jnp.asarray(0.0), "push": jnp.asarray(0.0)}
    assert int(c.decide(st, act, {}, mode="sum").selection.path) == -1
    with pytest.raises(ValueError, match="mode"):
        c.decide(st, act, {}, mode=2)
    with pytest.raises(ValueError, match="mode"):
        c.decide(st, act, {}, mode="mean")
    assert not c.enabled("passable").all()  # a bare name is one name, not letters


def test_pick_max_ignores_nan_and_handles_inf():
    assert int(pick_max(jnp.array([1.0, jnp.nan, 2.0]), jax.random.PRNGKey(0))) == 2
    assert int(pick_max(jnp.array([1.0, jnp.inf, 2.0]), jax.random.PRNGKey(0))) == 1

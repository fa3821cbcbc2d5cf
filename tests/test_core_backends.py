"""The two path-gradient backends: exact, equal to each other, honouring passive regimes; the fused step;
functions with several outputs.

References: the gated and the Jacobian backend are two different computations of
the same numbers; the sum over paths must be ``jax.grad`` of the goal after the
unrolled ticks, here evaluated by an independent, demand-driven reference
(:func:`_reference_goal`) that replaces frozen regime inputs outright.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aicon_lite.core import Network, NetworkError, Prev, compile, prev
from aicon_lite.core.random_net import random_inputs, random_network, random_passive
from aicon_lite.core.toy import initial_state, toy_network


def _reference_goal(c, action, state, sensed, frozen=()):
    """g at tick K-1, each unrolled node evaluated on demand; ``frozen``: (function, input) pairs.

    A frozen input is replaced by its declared passive value, else by the live
    value without gradient. A function with several outputs is evaluated once per
    tick and all its outputs are kept.
    """
    by = c.spec.by_name
    frozen = set(frozen)
    memo: dict = {}

    def value(name, t):
        q = by[name]
        if t < 0:
            return state[name]
        if q.kind == "action":
            if t == 0:
                return action[name]
            return q.nominal({**state, **sensed}) if q.nominal else jax.lax.stop_gradient(action[name])
        if q.kind == "sensed":
            return sensed[name]
        fname = q.outputs[0] if q.outputs else q.name
        if (fname, t) not in memo:
            args = []
            for i in q.inputs:
                src = i.name if isinstance(i, Prev) else i
                x = value(src, t - 1 if isinstance(i, Prev) else t)
                if (fname, src) in frozen:
                    v = dict(q.passive).get(src)
                    x = jax.lax.stop_gradient(x) if v is None else jnp.broadcast_to(jnp.asarray(v, x.dtype), x.shape)
                args.append(x)
            if q.outputs:
                memo[(fname, t)] = dict(zip(q.outputs, q.joint(*args)))
            else:
                memo[(fname, t)] = {q.name: q.fn(*args)}
        return memo[(fname, t)][name]

    return value(c.spec.goal.name, c.horizon - 1)


_TWINS: dict = {}


def _both(c):
    """The network compiled with each backend (same spec, same paths in the same order), the twin cached."""
    if c not in _TWINS:
        other = "jacobian" if c.backend == "gated" else "gated"
        _TWINS[c] = compile(c.spec, horizon=c.horizon, max_paths=len(c.paths) + 1, backend=other)
        assert _TWINS[c].path_labels() == c.path_labels()
    d = _TWINS[c]
    return (c, d) if c.backend == "gated" else (d, c)


def _check_backends(c, state, action, sensed, passive=()):
    gated, jac = _both(c)
    out_g = gated.decide(state, action, sensed, passive=passive)
    out_j = jac.decide(state, action, sensed, passive=passive)
    pairs = [r for r, frozen in zip(c.regimes, c.flags(passive)) if frozen]
    ref = jax.grad(lambda a: _reference_goal(c, a, state, sensed, pairs))(action)
    en = c.enabled(passive)
    for name in action:
        g, j = np.asarray(out_g.grads[name]), np.asarray(out_j.grads[name])
        scale = max(1.0, float(np.abs(g).max()))
        np.testing.assert_allclose(j, g, rtol=2e-4, atol=2e-6 * scale)
        # disabled paths carry no gradient, so the sum over all paths is the total derivative
        assert np.all(g[~en] == 0) and np.all(j[~en] == 0)
        np.testing.assert_allclose(g.sum(axis=0), np.asarray(ref[name]), rtol=2e-4, atol=2e-6 * scale)
        np.testing.assert_allclose(np.asarray(out_j.total[name]), np.asarray(ref[name]), rtol=2e-4,
                                   atol=2e-6 * scale)
        for k, p in enumerate(c.paths):
            if p.action != name:
                assert np.all(g[k] == 0) and np.all(j[k] == 0)
    np.testing.assert_allclose(float(c.unrolled_goal(action, state, sensed, passive)),
                               float(_reference_goal(c, action, state, sensed, pairs)), rtol=1e-5)
    np.testing.assert_allclose(np.asarray(out_j.selection.norms), np.asarray(out_g.selection.norms),
                               rtol=2e-4, atol=1e-6)


@pytest.mark.parametrize("x,door,v,push", [(0.0, 0.0, 0.0, 0.0), (0.48, 0.0, 0.5, 0.2), (0.5, 0.7, -0.3, 1.0)])
def test_toy_backends_agree_and_sum_to_the_total_derivative(x, door, v, push):
    c = toy_network()
    act = {"v": jnp.asarray(v), "push": jnp.asarray(push)}
    _check_backends(c, initial_state(x, door), act, {})
    _check_backends(c, initial_state(x, door), act, {}, passive=("passable",))


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(1, 7), horizon=st.integers(1, 3), dim=st.integers(1, 3))
def test_random_networks_backends_agree_with_multi_outputs_and_passive_values(seed, n, horizon, dim):
    try:
        c = random_network(seed, n_quantities=n, dim=dim, horizon=horizon, max_paths=200, p_multi=0.4,
                           p_passive=0.6, n_sensed=seed % 2)
    except NetworkError as e:  # too many paths, or none within the horizon: both are contract errors
        assert "max_paths" in str(e) or "within horizon" in str(e)
        return
    state, action, sensed = random_inputs(c, seed + 1)
    _check_backends(c, state, action, sensed)
    passive = random_passive(c, seed + 2)
    _check_backends(c, state, action, sensed, passive)


def test_random_network_has_several_outputs_and_frozen_values():
    """The generator does make what the property test is meant to cover."""
    c = random_network(5, n_quantities=6, horizon=2, p_multi=0.5, p_passive=1.0, n_sensed=1)
    multi = [q for q in c.spec.quantities if q.outputs]
    assert any(q.kind == "component" and q.regime for q in c.spec.quantities)
    assert multi and any(q.shape == (2, 2) for q in multi)
    assert any(q.passive for q in c.spec.computed)
    assert any(any(n in q.outputs[1:] for n, _ in p.nodes) for p in c.paths for q in multi)


@pytest.mark.parametrize("backend", ["gated", "jacobian"])
def test_fused_step_equals_tick_then_decide(backend):
    c = random_network(11, n_quantities=6, horizon=2, p_multi=0.5, p_passive=0.6, n_sensed=1, backend=backend)
    state, action, sensed = random_inputs(c, 5)
    rest = {k: jnp.zeros_like(v) for k, v in action.items()}
    passive = random_passive(c, 1) or c.regimes[:1]
    key = jax.random.PRNGKey(3)
    st_ref, vals_ref = c.tick(state, action, sensed)
    nxt, sub = jax.random.split(key)
    override = {s.name: jnp.zeros_like(sensed[s.name]) for s in c.sensed}
    assert override and c.regimes, "the network should read a sensed value and have a regime"
    for mode in ("steepest", "sum"):
        ref = c.decide(st_ref, rest, {**sensed, **override}, mode=mode, key=sub, passive=passive)
        st, vals, out, key2 = c.step(state, action, sensed, rest, key=key, decide_sensed=override, mode=mode,
                                     passive=passive)
        assert np.array_equal(np.asarray(key2), np.asarray(nxt))
        for got, want in ((st, st_ref), (vals, vals_ref), (out.grads, ref.grads), (out.total, ref.total),
                          (out.selection.direction, ref.selection.direction)):
            assert set(got) == set(want)
            for k in want:
                np.testing.assert_allclose(np.asarray(got[k]), np.asarray(want[k]), rtol=1e-5, atol=1e-7)
        assert int(out.selection.path) == int(ref.selection.path)
        assert int(out.selection.group) == int(ref.selection.group)


def _counted_network(calls, horizon=2, backend="gated"):
    """x, S = f(prev x, prev S, a): a Gaussian-like update with two outputs; g reads both."""
    def update(x, S, a):
        calls.append(1)
        x = x + 0.1 * a
        return x, S + 0.01 * jnp.outer(a, a) + 0.1 * jnp.outer(x, x)

    net = Network()
    net.action("a", (2,))
    net.component(("x", "S"), update, inputs=(prev("x"), prev("S"), "a"), shape=((2,), (2, 2)),
                  doc=("mean", "covariance"))
    net.goal("g", lambda x, S: jnp.sum(x ** 2) + jnp.trace(S), inputs=("x", "S"))
    return net.build(horizon=horizon, backend=backend)


@pytest.mark.parametrize("backend", ["gated", "jacobian"])
def test_a_function_with_two_outputs_runs_once_per_tick(backend):
    calls: list = []
    c = _counted_network(calls, horizon=2, backend=backend)
    state = {"x": jnp.ones(2), "S": jnp.eye(2)}
    act = {"a": jnp.array([0.3, -0.2])}
    calls.clear()
    c.tick(state, act, {})
    assert len(calls) == 1                      # one estimation tick: one call for x and S
    calls.clear()
    c.decide(state, act, {})
    assert len(calls) == 2                      # two unrolled ticks
    calls.clear()
    c.step(state, act, {}, act, key=jax.random.PRNGKey(0))
    assert len(calls) == 3
    calls.clear()
    for _ in range(3):                          # traced once: later calls run the compiled code
        c.tick(state, act, {})
        c.decide(state, act, {})
    assert len(calls) == 0


def test_two_outputs_are_two_quantities_and_paths_leave_by_one():
    calls: list = []
    c = _counted_network(calls, horizon=1)
    g = c.spec.graph()
    assert {("a", "x"), ("a", "S"), ("x", "x"), ("S", "x"), ("x", "S"), ("S", "S")} <= set(g.edges)
    assert g.nodes["S"]["function"] == "x"
    assert sorted(c.path_labels()) == ["a → S → g", "a → x → g"]
    assert [q.name for q in c.order] == ["x", "S"] and c.state_names == ["x", "S"]
    state = {"x": jnp.ones(2), "S": jnp.eye(2)}
    nxt, vals = c.tick(state, {"a": jnp.array([1.0, 0.0])}, {})
    np.testing.assert_allclose(np.asarray(nxt["x"]), [1.1, 1.0], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(nxt["S"]), np.eye(2) + 0.01 * np.diag([1.0, 0.0])
                               + 0.1 * np.outer([1.1, 1.0], [1.1, 1.0]), rtol=1e-6)
    assert float(vals["g"]) == pytest.approx(1.1 ** 2 + 1.0 + float(np.trace(np.asarray(nxt["S"]))), rel=1e-6)
    assert c.spec.by_name["S"].doc == "covariance"


def test_regime_of_a_function_with_two_outputs_is_named_by_any_output():
    net = Network()
    net.action("a", (2,))
    net.sensed("w", ())
    net.connection("p", lambda a: jnp.tanh(a[0]), inputs=("a",), shape=())
    net.component(("m", "P"), lambda m, P, a, p, w: (m + p * a, P * (1.0 - 0.5 * p * w)),
                  inputs=(prev("m"), prev("P"), "a", "p", "w"), shape=((2,), ()), regime=("p",),
                  passive={"p": 0.25})
    net.goal("g", lambda m, P: jnp.sum(m ** 2) + P, inputs=("m", "P"))
    c = net.build(horizon=2)
    assert c.regimes == [("m", "p")]
    np.testing.assert_array_equal(c.flags("P"), c.flags("m"))
    np.testing.assert_array_equal(c.flags([("P", "p")]), [1.0])
    en = c.enabled("P")
    assert all(("p" in p.quantities) != bool(e) for p, e in zip(c.paths, en))
    state, act, sensed = {"m": jnp.ones(2), "P": jnp.asarray(2.0)}, {"a": jnp.array([0.4, -0.1])}, {"w": 1.0}
    _check_backends(c, state, act, sensed, passive=("P",))
    _, frozen = c.tick(state, act, sensed, passive=("m",))
    np.testing.assert_allclose(np.asarray(frozen["m"]), 1.0 + 0.25 * np.array([0.4, -0.1]), rtol=1e-6)


def test_toggles_never_retrace_either_backend():
    for backend in ("gated", "jacobian"):
        c = random_network(4, n_quantities=5, horizon=2, p_multi=0.5, p_passive=0.6, backend=backend)
        state, action, sensed = random_inputs(c, 0)
        c.tick(state, action, sensed)
        c.decide(state, action, sensed)
        c.step(state, action, sensed, action, key=jax.random.PRNGKey(0))
        n = c.trace_count
        for k in range(4):
            passive = random_passive(c, k)
            mode = ("steepest", "sum")[k % 2]
            c.decide(state, action, sensed, mode=mode, key=jax.random.PRNGKey(k), passive=passive)
            c.step(state, action, sensed, action, key=jax.random.PRNGKey(k), mode=mode, passive=passive)
            c.tick(state, action, sensed, passive=passive)
        assert c.trace_count == n, backend


def _two_output_net():
    net = Network()
    net.action("a", (2,))
    return net


def test_bad_declarations_of_several_outputs_name_the_culprit():
    net = _two_output_net()
    net.component(("x", "S"), lambda x, a: (x + a, jnp.eye(2), x), inputs=(prev("x"), "a"), shape=((2,), (2, 2)))
    net.goal("g", lambda x: jnp.sum(x), inputs=("x",))
    with pytest.raises(NetworkError, match=r"component \('x', 'S'\) returns 3 values, declared 2 outputs"):
        net.build()
    net = _two_output_net()
    net.component(("x", "S"), lambda x, a: (x + a, jnp.eye(3)), inputs=(prev("x"), "a"), shape=((2,), (2, 2)))
    net.goal("g", lambda x: jnp.sum(x), inputs=("x",))
    with pytest.raises(NetworkError, match=r"shape mismatch: output 'S' of component \('x', 'S'\) returns "
                                           r"shape \(3, 3\), declared \(2, 2\)"):
        net.build()
    net = _two_output_net()
    net.component(("x", "S"), lambda x, a: x + a, inputs=(prev("x"), "a"), shape=((2,), (2, 2)))
    net.goal("g", lambda x: jnp.sum(x), inputs=("x",))
    with pytest.raises(NetworkError, match="must return a tuple of 2 values"):
        net.build()
    with pytest.raises(NetworkError, match="output 'x' is listed twice"):
        _two_output_net().component(("x", "x"), lambda a: (a, a), inputs=("a",), shape=((2,), (2,)))
    with pytest.raises(NetworkError, match="duplicate name 'a'"):
        _two_output_net().connection(("y", "a"), lambda a: (a, a), inputs=("a",), shape=((2,), (2,)))
    with pytest.raises(NetworkError, match="one shape per output"):
        _two_output_net().component(("x", "S"), lambda a: (a, a), inputs=("a",), shape=(2, 2))
    with pytest.raises(NetworkError, match="one shape per output"):
        _two_output_net().component(("x", "S"), lambda a: (a, a), inputs=("a",), shape=((2,),))
    with pytest.raises(NetworkError, match="doc must be one string or one per output"):
        _two_output_net().component(("x", "S"), lambda a: (a, a), inputs=("a",), shape=((2,), (2,)), doc=("m",))
    with pytest.raises(NetworkError, match="tuple of output names is empty"):
        _two_output_net().component((), lambda a: (), inputs=("a",), shape=())
    with pytest.raises(NetworkError, match="a goal has one name"):
        _two_output_net().goal(("g", "h"), lambda a: jnp.sum(a), inputs=("a",))
    net = _two_output_net()
    net.connection("y", lambda a: a, inputs=("a",), shape=(2,), regime=("a",), passive={"a": np.ones(3)})
    net.goal("g", lambda y: jnp.sum(y), inputs=("y",))
    with pytest.raises(NetworkError, match=r"passive value for 'a' has shape \(3,\), which does not broadcast"):
        net.build()


def test_bad_backend_and_missing_inputs_are_clear_errors():
    c = toy_network()
    with pytest.raises(NetworkError, match="backend must be one of"):
        compile(c.spec, horizon=2, backend="adjoint")
    with pytest.raises(NetworkError, match=r"missing state values \['door'\]"):
        c.decide({"x": jnp.asarray(0.0)}, {"v": jnp.asarray(0.0), "push": jnp.asarray(0.0)}, {})
    with pytest.raises(NetworkError, match="not sensed quantities"):
        c.step(initial_state(), {"v": jnp.asarray(0.0), "push": jnp.asarray(0.0)}, {},
               {"v": jnp.asarray(0.0), "push": jnp.asarray(0.0)}, key=jax.random.PRNGKey(0),
               decide_sensed={"real": 0.0})

"""Random AICON networks for property tests and benchmarks.

Every function is ``tanh(sum_j W_j vec(x_j) + b)`` of one to ``fan_in`` earlier
quantities (each extra one with probability ``p_extra``); the first functions
read an action each, so the goal always has a path. Some read their own previous
value (components), some connections declare a regime input, and they may
read sensed values (``n_sensed``). Optionally
(``p_multi``) a function has two outputs, a vector and a matrix, both from the
same evaluation (as a Gaussian estimator's mean and covariance); optionally
(``p_passive``) components get regime inputs too and a regime input gets a
frozen value. The goal is the squared norm of the last two quantities.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from .network import Network
from .spec import Prev, _input_name, prev


def _affine_tanh(ws, b, shapes):
    """``tanh(sum_j W_j vec(x_j) + b)`` split into outputs of ``shapes`` (one array if one shape)."""
    ws = [jnp.asarray(w) for w in ws]
    b = jnp.asarray(b)
    sizes = [int(np.prod(s, dtype=int)) for s in shapes]
    cuts = np.cumsum(sizes)[:-1].tolist()

    def f(*xs):
        z = jnp.tanh(sum(w @ jnp.ravel(x) for w, x in zip(ws, xs)) + b)
        if len(shapes) == 1:
            return z.reshape(shapes[0])
        return tuple(p.reshape(s) for p, s in zip(jnp.split(z, cuts), shapes))
    return f


def random_network(seed: int, n_quantities: int = 8, dim: int = 2, fan_in: int = 2, p_extra: float = 0.6,
                   n_actions: int = 2, p_prev: float = 0.3, window: int = 4, horizon: int = 2,
                   max_paths: int = 4096, p_multi: float = 0.0, p_passive: float = 0.0, n_sensed: int = 0,
                   build: bool = True, backend: str = "gated"):
    """A random valid network with ``n_quantities`` functions (compiled with ``backend`` unless ``build=False``).

    p_multi: probability that a function has two outputs ``q{k}`` (dim,) and
    ``q{k}s`` (dim, dim); p_passive: probability that a regime input gets a
    frozen value (and, when > 0, components may have regime inputs too);
    n_sensed: sensed vectors ``s{k}`` that functions may read. With all three 0
    the networks are those of earlier versions of this generator.
    """
    rng = np.random.default_rng(seed)
    net = Network()
    actions = [f"a{k}" for k in range(n_actions)]
    shape = {a: (dim,) for a in actions}
    for a in actions:
        net.action(a, (dim,))
    sensors = [f"s{k}" for k in range(n_sensed)]
    for s in sensors:
        net.sensed(s, (dim,))
        shape[s] = (dim,)
    names: list[str] = []
    for k in range(n_quantities):
        name = f"q{k}"
        pool = actions + sensors + names[-window:]
        n_in = 1 + sum(rng.random() < p_extra for _ in range(fan_in - 1))
        srcs = [actions[k % n_actions]] if k < n_actions else [names[-1] if rng.random() < 0.5 else pool[-1]]
        others = [s for s in pool if s not in srcs]
        srcs += list(rng.choice(others, size=min(n_in - 1, len(others)), replace=False)) if others else []
        multi = bool(p_multi) and rng.random() < p_multi
        outs = [name, f"{name}s"] if multi else [name]
        out_shapes = [(dim,), (dim, dim)] if multi else [(dim,)]
        inputs: list = [str(s) for s in srcs]
        if rng.random() < p_prev:
            inputs.append(prev(name))  # a recursive estimator reads its own previous value
        in_shapes = [shape[_input_name(i)] if _input_name(i) in shape else (dim,) for i in inputs]
        size_out = sum(int(np.prod(s)) for s in out_shapes)
        ws = [rng.normal(0, 0.8 / np.sqrt(max(1, int(np.prod(s)) // dim)), (size_out, int(np.prod(s))))
              .astype(np.float32) for s in in_shapes]
        b = rng.normal(0, 0.3, size_out).astype(np.float32)
        fn = _affine_tanh(ws, b, out_shapes)
        component = any(isinstance(i, Prev) for i in inputs)
        regime: tuple = ()
        if (not component or p_passive) and len(inputs) > 1 and rng.random() < 0.5:
            regime = (_input_name(inputs[-1]),)
        passive = None
        if regime and p_passive and rng.random() < p_passive:
            passive = {regime[0]: rng.normal(0, 1, shape.get(regime[0], (dim,))).astype(np.float32)}
        declare = net.component if component else net.connection
        declare(tuple(outs) if multi else name, fn, inputs, tuple(out_shapes) if multi else (dim,),
                regime=regime, passive=passive)
        for o, s in zip(outs, out_shapes):
            shape[o] = s
        names.extend(outs)
    last = names[-min(2, len(names)):]
    net.goal("g", lambda *xs: sum(jnp.sum(x ** 2) for x in xs), inputs=last)
    return net.build(horizon=horizon, max_paths=max_paths, backend=backend) if build else net


def random_inputs(compiled, seed: int):
    """Random state and action dicts for a compiled network (float32)."""
    rng = np.random.default_rng(seed)
    by = compiled.by_name
    state = {n: jnp.asarray(rng.normal(0, 1, by[n].shape), jnp.float32) for n in compiled.state_names}
    action = {a.name: jnp.asarray(rng.normal(0, 1, a.shape), jnp.float32) for a in compiled.actions}
    sensed = {s.name: jnp.asarray(rng.normal(0, 1, s.shape), jnp.float32) for s in compiled.sensed}
    return state, action, sensed


def random_passive(compiled, seed: int) -> tuple:
    """A random subset of the network's (function, regime input) pairs, each kept with probability 1/2."""
    rng = np.random.default_rng(seed)
    return tuple(r for r in compiled.regimes if rng.random() < 0.5)

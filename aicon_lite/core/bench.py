"""Benchmark of the core: time per tick of both path-gradient backends vs a plain total gradient.

For each network it times one decision (all path gradients + selection, eq. 4)
with the gated and the Jacobian backend, the fused estimate-and-decide step with
each, and the baseline in the same run: ``jax.grad`` of the unrolled tick (one
backward pass, no per-path split), i.e. what summing all paths costs. The ratio
is the price of keeping G(g, a) path by path. Figures are measured, never asserted.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from .paths import compile
from .random_net import random_inputs, random_network
from .toy import initial_state, toy_network


def _time(fn, reps: int) -> tuple[float, float]:
    """(seconds of the first call, including compilation; best ms per call over 3 rounds of ``reps``)."""
    t0 = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(reps):
            out = fn()
        jax.block_until_ready(out)
        best = min(best, (time.perf_counter() - t0) / reps)
    return first, best * 1e3


def _cases():
    toy = toy_network()
    yield "toy (door)", toy, initial_state(0.4), {"v": jnp.asarray(0.3), "push": jnp.asarray(0.0)}, {}
    big = random_network(1, n_quantities=50, fan_in=2, p_extra=0.25, window=3, horizon=2, max_paths=5000)
    s, a, x = random_inputs(big, 0)
    yield "random, 50 quantities", big, s, a, x


def bench_core(reps: int = 200) -> list[dict]:
    """Return and print ms per tick for the toy and a 50-quantity random network (both backends)."""
    rows = []
    for name, gated, state, act, sensed in _cases():
        row = dict(network=name, quantities=len(gated.spec.quantities), paths=len(gated.paths))
        key = jax.random.PRNGKey(0)
        rest = {k: jnp.zeros_like(v) for k, v in act.items()}
        for c in (gated, compile(gated.spec, horizon=gated.horizon, max_paths=len(gated.paths), backend="jacobian")):
            t = c.toggles()
            row[f"{c.backend}_compile_s"], row[f"{c.backend}_ms"] = _time(
                lambda: c.decide(state, act, sensed, key=key, enabled=t.enabled, flags=t.flags), reps)
            row[f"{c.backend}_step_ms"] = _time(lambda: c.step(state, act, sensed, rest, key=key, toggles=t), reps)[1]
        row["tick_ms"] = _time(lambda: gated.tick(state, act, sensed), reps)[1]
        total = jax.jit(jax.grad(lambda a: gated.unrolled_goal(a, state, sensed)))
        row["total_grad_ms"] = _time(lambda: total(act), reps)[1]
        rows.append(row)
    print("ms per call (best of 3 x", reps, "calls); compile: seconds of the first decision")
    print(f"{'network':22s} {'quant':>5s} {'paths':>5s} | {'gated':>8s} {'step':>8s} {'compile':>7s} | "
          f"{'jacobian':>8s} {'step':>8s} {'compile':>7s} | {'tick':>6s} {'jax.grad':>8s}")
    for r in rows:
        print(f"{r['network']:22s} {r['quantities']:5d} {r['paths']:5d} | {r['gated_ms']:8.3f} "
              f"{r['gated_step_ms']:8.3f} {r['gated_compile_s']:7.1f} | {r['jacobian_ms']:8.3f} "
              f"{r['jacobian_step_ms']:8.3f} {r['jacobian_compile_s']:7.1f} | {r['tick_ms']:6.3f} "
              f"{r['total_grad_ms']:8.3f}")
    return rows

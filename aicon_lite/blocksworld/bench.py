"""Blocks World speed: ms per decision at several sizes and the wall time of the paper set.

Decisions are timed inside the compiled solver loop (whole solve / number of
moves, after compilation); the project's own US algorithm is timed in the same
run as the baseline. Figures only; nothing here is a test.
"""

from __future__ import annotations

import time

import numpy as np

from .. import DATA_DIR
from .problems import read_problems


def _time_solve(n: int, seed: int = 0):
    from .generate import random_state
    from .solver import solve

    rng = np.random.default_rng(seed)
    u, g = random_state(n, rng), random_state(n, rng)
    t0 = time.perf_counter()
    plan, reason, sol = solve(u, g)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    plan, reason, sol = solve(u, g)
    wall = time.perf_counter() - t0
    return u, g, plan, reason, first, wall


def bench(sizes=(10, 30, 100, 1000)) -> list[dict]:
    from .baselines import us_plan
    from .solver import solve_batch

    rows = []
    print(f"{'n':>5s} {'moves':>6s} {'ms/decision':>12s} {'solve s':>8s} {'1st call s':>10s} {'US ms':>8s}  reason")
    for n in sizes:
        u, g, plan, reason, first, wall = _time_solve(n)
        moves = len(plan) if plan else 0
        t0 = time.perf_counter()
        us_plan(u, g)
        us = (time.perf_counter() - t0) * 1e3
        rows.append(dict(n=n, moves=moves, ms_per_decision=1e3 * wall / max(moves + 1, 1), solve_s=wall,
                         first_s=first, us_ms=us, reason=reason))
        r = rows[-1]
        print(f"{n:5d} {moves:6d} {r['ms_per_decision']:12.3f} {wall:8.2f} {first:10.2f} {us:8.2f}  {reason}")
    probs = read_problems(DATA_DIR / "blocksworld" / "paper_set.json")
    pairs = [(p["initial"], p["goal"]) for p in probs]
    t0 = time.perf_counter()
    res = solve_batch(pairs)
    wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    for u, g in pairs:
        us_plan(u, g)
    us = time.perf_counter() - t0
    solved = sum(p is not None for p, _ in res)
    print(f"paper set: {len(pairs)} problems, {solved} solved, {wall:.2f} s wall incl. compilation "
          f"(US: {us * 1e3:.1f} ms)")
    return rows

"""Solving Blocks World by steepest gradient descent, with no search (paper §IV).

Each decision: sense the world (``on`` one-hot, perfect sensing), compute the
goal weights, take every path gradient of :func:`model.blocksworld_network`
(one compiled call), and execute the move whose signal the steepest candidate
increases (eq. 3-4: ``a <- a - k grad`` raises a move's signal where its gradient
is negative, so a candidate's score is ``max(0, -dg/da)``). Candidates are
restricted to the moves the world can execute (the actuator's action space).
The strict world simulator applies the move and is the only source of the next
sensed state.

The loop stops with a reason: the goal is reached, no candidate has a score
above ``tol`` (stalled), or the step bound. It is one ``lax.while_loop``, so a
whole benchmark set runs as one compiled program under ``vmap``
(:func:`solve_batch`), padded to a common number of blocks.
"""

from __future__ import annotations

import functools
from functools import lru_cache
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..core.select import pick_max
from .goals import legal_mask, pull_weights
from .model import blocksworld_network, clear_of, on_matrix
from .state import check_problem

RUNNING, REACHED, STALLED, BOUND = 0, 1, 2, 3
REASONS = {REACHED: "goal reached", STALLED: "stalled: no move has a non-negligible gradient",
           BOUND: "step bound reached"}
TOL = 1e-6


class Solution(NamedTuple):
    """A solver run: moves Int[S, 2] (dest -1 table; first ``length`` valid), reason code, per-step winners.

    path: Int[S] winning path index (-1 in sum mode); score: Float[S] the winner's score;
    repeats: how many moves led back to a state seen before (cycling between competing subgoals).
    """

    moves: jax.Array
    length: jax.Array
    reason: jax.Array
    path: jax.Array
    score: jax.Array
    repeats: jax.Array


def default_max_steps(n: int) -> int:
    """Step bound: an optimal plan never needs more than 2n moves; allow generous backtracking."""
    return 4 * n + 10


@lru_cache(maxsize=None)
def network(n: int):
    """The compiled Blocks World network for ``n`` blocks (cached; it is immutable)."""
    return blocksworld_network(n)


_network = network


def _scores(net, under, goal, valid, interconnected, mode, flags, enabled):
    """Move scores Float[2, n, n+1] (stack, unstack; -1 = not executable) and the per-path gradients.

    A candidate (path, move) scores ``max(0, -dg/da)``; steepest takes the best
    path per move, sum the summed gradient (both without materialising [P, 2, n, n+1]).
    """
    n = under.shape[0]
    on = on_matrix(under)
    state = {"on": on, "clear": clear_of(on)}
    zeros = jnp.zeros((n, n + 1), jnp.float32)
    pull = pull_weights(under, goal, valid, interconnected, state["clear"])
    grads = net.gradients_pure(state, {"a_stack": zeros, "a_unstack": zeros}, {"pull": pull}, flags)
    P = len(net.paths)
    # Reductions over the few paths are written out: XLA's CPU reduce over a leading axis of a
    # fused backward pass recomputes it (measured 4x slower at n = 1000).
    steep, summed = [], []
    for a in ("a_stack", "a_unstack"):
        per = [jnp.where(enabled[p], grads[a][p], jnp.inf) for p in range(P)]
        steep.append(jnp.maximum(-functools.reduce(jnp.minimum, per), 0.0))
        tot = functools.reduce(jnp.add, [jnp.where(enabled[p], grads[a][p], 0.0) for p in range(P)])
        summed.append(jnp.maximum(-tot, 0.0))
    steep, summed = jnp.stack(steep), jnp.stack(summed)
    legal = jnp.stack(legal_mask(under, valid))
    score = jnp.where(legal, jnp.where(mode == 1, summed, steep), -1.0)
    return score, grads


def _step(net, goal, valid, interconnected, mode, flags, enabled, max_steps, bound):
    n = goal.shape[0]

    def cond(c):
        return c["reason"] == RUNNING

    def body(c):
        under, k = c["under"], c["k"]
        key, sub = jax.random.split(c["key"])
        done = jnp.all((under == goal) | (goal == -2) | ~valid)
        score, grads = _scores(net, under, goal, valid, interconnected, mode, flags, enabled)
        flat = pick_max(score, sub)
        kind, rest = jnp.divmod(flat, n * (n + 1))
        x, y = jnp.divmod(rest, n + 1)
        best = score.ravel()[flat]
        dest = jnp.where((kind == 1) | (y == n), -1, y)
        reason = jnp.where(done, REACHED, jnp.where(best <= TOL, STALLED, jnp.where(k >= bound, BOUND, RUNNING)))
        go = reason == RUNNING
        under = jnp.where(go, under.at[x].set(dest), under)
        g_move = jnp.where(kind == 0, grads["a_stack"][:, x, y], grads["a_unstack"][:, x, y])
        path = jnp.where(mode == 1, -1, jnp.argmin(jnp.where(enabled, g_move, jnp.inf)))
        rec = jnp.minimum(k, max_steps - 1)
        h = _hash(under)
        seen = jnp.any((c["hist"] == h) & (jnp.arange(max_steps + 1) <= k)) & go
        return dict(under=under, k=k + go, key=key, reason=reason, repeats=c["repeats"] + seen,
                    hist=c["hist"].at[rec + 1].set(jnp.where(go, h, c["hist"][rec + 1])),
                    moves=c["moves"].at[rec].set(jnp.where(go, jnp.stack([x, dest]), c["moves"][rec])),
                    path=c["path"].at[rec].set(jnp.where(go, path, c["path"][rec])),
                    score=c["score"].at[rec].set(jnp.where(go, best, c["score"][rec])))
    return cond, body


def _solve_one(net, under, goal, valid, key, interconnected, mode, flags, enabled, max_steps, bound):
    cond, body = _step(net, goal, valid, interconnected, mode, flags, enabled, max_steps, bound)
    init = dict(under=under, k=jnp.asarray(0), key=key, reason=jnp.asarray(RUNNING), repeats=jnp.asarray(0),
                hist=jnp.zeros((max_steps + 1,), jnp.uint32).at[0].set(_hash(under)),
                moves=jnp.full((max_steps, 2), -9), path=jnp.full((max_steps,), -9),
                score=jnp.zeros((max_steps,), jnp.float32))
    c = jax.lax.while_loop(cond, body, init)
    return Solution(c["moves"], c["k"], c["reason"], c["path"], c["score"], c["repeats"])


def _hash(under: jax.Array) -> jax.Array:
    """A 32-bit fingerprint of a state (for counting revisits; collisions only inflate the count)."""
    n = under.shape[0]
    w = jax.random.bits(jax.random.PRNGKey(12345), (n,), jnp.uint32) | jnp.uint32(1)
    return jnp.sum((under + 2).astype(jnp.uint32) * w * (jnp.arange(n, dtype=jnp.uint32) + jnp.uint32(7)))


@lru_cache(maxsize=None)
def _compiled(n: int, max_steps: int, interconnected: bool, batched: bool):
    net = _network(n)

    def one(under, goal, valid, key, mode, flags, enabled, bound):
        return _solve_one(net, under, goal, valid, key, interconnected, mode, flags, enabled, max_steps,
                          jnp.minimum(bound, max_steps))

    f = jax.vmap(one, in_axes=(0, 0, 0, 0, None, None, None, 0)) if batched else one
    return jax.jit(f)


def _toggles(n: int, passive):
    net = _network(n)
    return jnp.asarray(net.flags(passive)), jnp.asarray(net.enabled(passive))


def solve(initial, goal, *, goal_kind: str = "interconnected", mode: str = "steepest", seed: int = 0,
          passive=(), max_steps: int | None = None) -> tuple[list[tuple[int, int]] | None, str, Solution]:
    """Solve one problem. Returns (plan or None, reason, raw :class:`Solution`).

    Raises ``ValueError`` for an invalid problem, goal kind or mode.
    """
    u, g = (np.asarray(x, np.int32) for x in check_problem(initial, goal))
    _check_kind(goal_kind)
    passive = _as_tuple(passive)
    n = u.shape[0]
    ms = max_steps or default_max_steps(n)
    f = _compiled(n, ms, goal_kind == "interconnected", False)
    flags, enabled = _toggles(n, passive)
    sol = f(jnp.asarray(u), jnp.asarray(g), jnp.ones(n, bool), jax.random.PRNGKey(seed),
            jnp.asarray(_mode(mode)), flags, enabled, jnp.asarray(ms))
    return _plan(sol), describe(sol), sol


def describe(sol) -> str:
    """The stop reason in words, with the number of revisited states when the step bound ended a run."""
    r = REASONS[int(sol.reason)]
    if int(sol.reason) == BOUND:
        r += f" after {int(sol.length)} moves, {int(sol.repeats)} of them back to an earlier state " \
             "(cycling between competing subgoals)"
    return r


def _check_kind(goal_kind: str) -> None:
    if goal_kind not in ("naive", "interconnected"):
        raise ValueError(f"goal_kind must be 'naive' or 'interconnected', got {goal_kind!r}")


def _as_tuple(passive) -> tuple:
    return (passive,) if isinstance(passive, str) else tuple(passive)


def _mode(mode: str) -> int:
    if mode not in ("steepest", "sum"):
        raise ValueError(f"mode must be 'steepest' or 'sum', got {mode!r}")
    return 0 if mode == "steepest" else 1


def _plan(sol) -> list[tuple[int, int]] | None:
    if int(sol.reason) != REACHED:
        return None
    L = int(sol.length)
    return [(int(b), int(d)) for b, d in np.asarray(sol.moves)[:L]]


def pad_problems(problems, n_pad: int | None = None):
    """Stack (initial, goal) pairs of different sizes, padding with free table blocks."""
    sizes = [len(p[0]) for p in problems]
    N = n_pad or max(sizes)
    U = np.full((len(problems), N), -1, np.int32)
    G = np.full((len(problems), N), -2, np.int32)
    V = np.zeros((len(problems), N), bool)
    for k, (u, g) in enumerate(problems):
        U[k, :len(u)], G[k, :len(g)], V[k, :len(u)] = u, g, True
    return U, G, V


def solve_batch(problems, *, goal_kind: str = "interconnected", mode: str = "steepest", seed: int = 0,
                passive=(), max_steps: int | None = None):
    """Solve many problems in one compiled program (vmap over padded problems).

    problems: sequence of (initial, goal) int arrays. Returns a list of
    (plan or None, reason) in order; seeds per problem are ``fold_in(seed, k)``; each problem
    keeps its own step bound (that of its own size), so results do not depend on the batch.
    """
    if len(problems) == 0:
        raise ValueError("solve_batch: empty problem list")
    problems = [check_problem(u, g, str(k)) for k, (u, g) in enumerate(problems)]
    _check_kind(goal_kind)
    passive = _as_tuple(passive)
    U, G, V = pad_problems(problems)
    N = U.shape[1]
    bounds = np.array([max_steps or default_max_steps(len(p[0])) for p in problems], np.int32)
    ms = int(bounds.max())
    f = _compiled(N, ms, goal_kind == "interconnected", True)
    flags, enabled = _toggles(N, passive)
    keys = jax.vmap(lambda k: jax.random.fold_in(jax.random.PRNGKey(seed), k))(jnp.arange(len(problems)))
    sol = f(jnp.asarray(U), jnp.asarray(G), jnp.asarray(V), keys, jnp.asarray(_mode(mode)), flags, enabled,
            jnp.asarray(bounds))
    sol = jax.tree_util.tree_map(np.asarray, sol)
    out = []
    for k in range(len(problems)):
        one = Solution(*(x[k] for x in sol))
        out.append((_plan(one), describe(one)))
    return out

"""Goals for Blocks World: the naive goal and the goal interconnected with the state (paper §IV-B/C).

Both are weights ``pull``: Float[n, n+1] on the goal relations ``o(X, Y)``
(``Y = n`` the table) in ``g = sum(pull * (1 - on))``.

- **naive**: every goal relation pulls (weight 1). Competing subgoals appear
  (fig. 2b): stacking X on Y pays off now even if Y must move later.
- **interconnected**: the goal reads the current state; only relations whose
  lower block is already in its final place (or is the table) pull, and the
  lower the relation sits in its goal tower the harder it pulls ("lowest
  unstacked block first"): weight ``1 + 1/(1 + depth)`` with depth the
  relation's height in the goal towers. Blocks already in their final place
  do not pull (their relation holds and must not be undone). An active
  relation onto a *block* also states its other half, "X leaves its current
  support S" (see below).

**Leaving the support, and the order of fig. 2a.** A block stands on exactly
one thing, so the goal relation ``o(X, Y)`` implies ``o(X, S) -> 0`` for X's
current support S (a block or the table). The interconnected goal gives
``o(X, S)`` the weight ``-LEAVE * w * c(Y)`` (``w`` the relation's weight,
``c(Y)`` the sensed clear likelihood of the destination, eq. 5 as modified in
:mod:`model`; the weight is read from the state, it carries no gradient). Why:
eq. (6), ``o(X,Y) += c(X) c(Y) a_stack(X,Y) - c(X) a_unstack(X,Y)``, is symmetric
in the mover X and the destination Y in its stack term, so the two subgoals of a
relation, "clear X" and "clear Y" (eq. 8 with ``do(X,Y)/dc(X) = c(Y)`` and
``do(X,Y)/dc(Y) = c(X)``), differ only through the clear function: with
``c = (1 + above)^-2`` they score ``w c(Y) |c'(X)|`` and ``w c(X) |c'(Y)|``, ratio
``(1 + above(Y)) / (1 + above(X))``, and the shallower tower is cleared first
(fig. 2a would go C, B, G, R -> O; the paper shows B, G, C, R -> O). Only the
unstack term is gated by ``c(X)`` alone: whether X can leave S depends on the
mover's clear, never on the destination's. The leave-half reaches the goal
through it, along eq. (8) exactly as printed (where only the mover's clear
appears): ``dg/do(X,S) * do(X,S)/dc(X) * dc(X)/do(Z,X) * do(Z,X)/da_unstack(Z,X)``
with ``do(X,S)/dc(X) = -a_unstack(X,S) = -1`` (the nominal second-tick unstack
signal of a stacked pair the goal does not hold, :func:`model.nominal_unstack`).
So "clear X" scores ``(1 + LEAVE) w c(Y) |c'(X)|``: the mover is cleared first
while ``1 + above(X) < (1 + LEAVE)(1 + above(Y))``. In fig. 2a (R under two
blocks, O under one, ``3 < 1.6 * 2``, then ``2 < 1.6 * 2``) this gives the
paper's order B, G, C, R -> O at every seed. (In the paper's own eq. 5 every
covered block has the same clear and slope, so these steps are ties there,
which it breaks at random.)

The weight scales with ``c(Y)`` because leaving S serves the goal only through
the stack onto Y, which eq. (6) gates by ``c(Y)``; so the half never outweighs the
relation: for a clear X the direct path (unstack X off S, to the table) scores
``LEAVE w c(Y)``, less than the stack ``X -> Y``, ``w c(Y)``. ``LEAVE`` lies in
(1/2, 1): above 1/2 a mover carrying at most one block more than its (covered)
destination always goes first (fig. 2a's first step), below 1 the direct unstack
never ties the stack; within that range the paper-set benchmark hardly changes
(0.55-0.75 all 1.016-1.017 x optimal). Table destinations get no leave-half: the
table is always clear, so there is no destination subgoal to order against, and
the stack onto the table is already gated by ``c(X)`` alone. Clearing the
shallower tower first is, on wider random sets, the slightly better heuristic:
on 400 extra problems of 10-30 blocks this term costs 0.15 % of plan length
(1.0169 -> 1.0185 x optimal, seeds 0-5); the order of the figure is the reason
for it.

A block is *in its final place* iff its support is (the table always is) and
it stands where the goal wants it; a "don't care" block (goal -2) is in place
on any final support that no other block's goal claims (the same definition
as :func:`aicon_lite.blocksworld.state.in_final_position`, here in JAX so that
the whole solver loop compiles).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .model import clear_of, on_matrix

FREE = -2
LEAVE = 0.6  # weight of "X leaves its support", relative to w c(Y) (module docstring)


def final_mask(under: jax.Array, goal: jax.Array, valid: jax.Array) -> jax.Array:
    """Bool[n]: blocks in their final place. under, goal: Int[n] (-1 table, goal -2 free); valid: Bool[n]."""
    n = under.shape[0]
    claimant = jnp.full(n + 1, -1).at[jnp.where(goal >= 0, goal, n)].set(jnp.arange(n))
    claimed = claimant[:n] >= 0
    sup = jnp.where(under >= 0, under, n)
    mine = jnp.where(goal == FREE, (under < 0) | ~claimed[jnp.clip(under, 0)] | (claimant[sup] == jnp.arange(n)),
                     goal == under)

    def body(_, f):
        fs = jnp.concatenate([f, jnp.ones(1, bool)])  # the table is final
        return mine & fs[sup]

    f = jax.lax.fori_loop(0, n, body, mine)
    return f | ~valid


def goal_depth(goal: jax.Array) -> jax.Array:
    """Int[n]: height of each block's goal position (0 = on the table, -1 free/unknown support)."""
    n = goal.shape[0]

    def body(_, d):
        below = jnp.where(goal >= 0, d[jnp.clip(goal, 0)], -1)
        return jnp.where(goal == -1, 0, jnp.where(below >= 0, below + 1, -1))

    return jax.lax.fori_loop(0, n, body, jnp.where(goal == -1, 0, -1))


def pull_weights(under: jax.Array, goal: jax.Array, valid: jax.Array, interconnected: bool,
                 clear: jax.Array | None = None) -> jax.Array:
    """Float[n, n+1] goal weights for the naive or the interconnected goal.

    clear: Float[n+1], the sensed ``clear_of(on_matrix(under))`` if the caller has it
    (the interconnected goal reads it; computed here otherwise).
    """
    n = under.shape[0]
    rel = jax.nn.one_hot(jnp.where(goal == -1, n, goal), n + 1, dtype=jnp.float32)
    rel = rel * ((goal != FREE) & valid)[:, None]
    if not interconnected:
        return rel
    final = final_mask(under, goal, valid)
    sup_final = jnp.concatenate([final, jnp.ones(1, bool)])[jnp.where(goal == -1, n, jnp.clip(goal, 0))]
    active = (~final) & sup_final & (goal != FREE)
    depth = goal_depth(goal)
    w = 1.0 + 1.0 / (1.0 + jnp.maximum(depth, 0).astype(jnp.float32))
    # a "don't care" block that the goal needs as a support but that is not in its final place
    # (it stands on a block that must move) is pulled to the table, its only sure final place;
    # without this no relation would ever pull it (its own finality waits on the block it holds up)
    claimed = jnp.zeros(n, bool).at[jnp.where(goal >= 0, goal, n)].set(True, mode="drop")
    free_out = (goal == FREE) & ~final & valid & claimed
    pull = (rel * (active * w)[:, None]).at[:, n].add(free_out.astype(jnp.float32))
    # the other half of an active relation onto a block: X leaves its current support (module docstring)
    if clear is None:
        clear = clear_of(on_matrix(under))
    leave = jnp.where(active & (goal >= 0), LEAVE * w * clear[jnp.clip(goal, 0)], 0.0)
    return pull.at[jnp.arange(n), jnp.where(under >= 0, under, n)].add(-leave)


def legal_mask(under: jax.Array, valid: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Bool[n, n+1] masks of executable stack (X onto Y / table) and unstack (X off Y) moves."""
    n = under.shape[0]
    on = jax.nn.one_hot(jnp.where(under < 0, n, under), n + 1, dtype=bool) & valid[:, None]
    clear = ~jnp.any(on[:, :n], axis=0) & valid
    dest = jnp.concatenate([clear, jnp.ones(1, bool)])
    stack = clear[:, None] & dest[None, :] & ~on & ~jnp.eye(n, n + 1, dtype=bool)
    unstack = clear[:, None] & on & jnp.concatenate([jnp.ones((n, n), bool), jnp.zeros((n, 1), bool)], axis=1)
    return stack, unstack

"""The AICON network for Blocks World (paper §IV-A, eqs. 5-8) on the core.

Quantities (``n`` blocks, column ``n`` of ``on`` is the table):

- ``on``: Float[n, n+1], likelihood that block X is directly on Y (eq. 6);
- ``above``: Float[n], number of blocks anywhere above X (connection of ``on``);
- ``clear``: Float[n+1], likelihood that X is clear (eq. 5, see below); the table is always clear;
- actions ``a_stack``: Float[n, n+1] (put X on Y) and ``a_unstack``: Float[n, n+1]
  (take X off Y, to the table); every element is its own candidate (one move each);
- sensed ``pull``: Float[n, n+1], the goal's weights (naive or interconnected, :mod:`goals`);
- goal ``g = sum(pull * (1 - on))``.

Eq. (6) is used as printed, ``o_t = o_{t-1} + c(X) c(Y) a_stack - c(X) a_unstack``,
with the clear likelihoods of the previous tick. Eq. (5) is changed, for two
known traps: with the printed ``1 - (1/|B|) sum_Y o(Y, X)`` a covered block is
``1 - 1/n`` clear, so infeasible stacks pull almost as hard as feasible ones; and with a hard 0/1 clear the unstack path of eq. (8) dies
whenever anything else is covered. We use ``clear(X) = (1 + above(X))^-2``,
where ``above(X) = sum_Y on(Y, X) (1 + above(Y))`` counts *all* blocks over X
(a linear system, solved along each tower and differentiated implicitly). A clear block is 1, a block
under k others ``1/(1+k)^2``: an infeasible move is scaled down by at least 4,
and the gradient that asks to clear X reaches the top block of X's tower, however
tall (the paper's fig. 2a reads ``dc(R)/do(B, R)`` for a block B two above R).

Eq. (7)'s stack gradient is the path ``a_stack → on ⇒ on → g`` and eq. (8)'s
unstack gradient the path ``a_unstack → on → above → clear ⇒ on → g``, both
from :meth:`aicon_lite.core.paths.Compiled.decide`, unrolled over two ticks. In the
second tick the actions take *nominal* values conditioned on the state (the
stack term only for pairs not yet stacked, the unstack term only for stacked
pairs): at ``a_stack = a_unstack = 1`` the unstack path would vanish (``dc/do``
factor ``c(Y) - 1``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..core import Network, prev


@jax.custom_vjp
def count_above(A: jax.Array) -> jax.Array:
    """Blocks above each block: the solution of ``u = 1 + A^T u`` minus 1, for ``A[Y, X] = on(Y, X)``.

    A valid state is a forest of towers (``A`` is 0/1 with at most one 1 per
    row and per column, and nilpotent), so the linear system is a sum along
    each tower, computed by pointer jumping in O(n log n) after one O(n^2)
    read of ``A``. The backward pass solves the adjoint ``lam = ubar + A lam``
    (a sum down each tower) the same way and returns ``Abar = u lam^T``. Only
    valid for 0/1 towers: the network evaluates it at sensed states only.
    """
    return _chain_sum(_pointer(A, axis=0), jnp.ones(A.shape[0], A.dtype)) - 1.0


def _pointer(A, axis):
    """For each block, the block on it (axis=0: column argmax) or under it (axis=1); n if none."""
    n = A.shape[0]
    has = jnp.any(A > 0.5, axis=axis)
    return jnp.where(has, jnp.argmax(A, axis=axis), n)


def _chain_sum(nxt, b):
    """``v[X] = b[X] + v[nxt[X]]`` along pointer chains (``nxt = n`` ends a chain), by pointer jumping."""
    n = b.shape[0]
    rounds = max(1, int(n).bit_length() + 1)

    def body(_, c):
        v, p = c
        vx = jnp.concatenate([v, jnp.zeros(1, v.dtype)])
        px = jnp.concatenate([p, jnp.full(1, n, p.dtype)])
        return v + vx[p], px[p]

    return jax.lax.fori_loop(0, rounds, body, (b, nxt))[0]


def _count_fwd(A):
    u = _chain_sum(_pointer(A, axis=0), jnp.ones(A.shape[0], A.dtype))
    return u - 1.0, (A, u)


def _count_bwd(res, ubar):
    A, u = res
    lam = _chain_sum(_pointer(A, axis=1), ubar)
    return (jnp.outer(u, lam),)


count_above.defvjp(_count_fwd, _count_bwd)


def clear_from_above(above: jax.Array) -> jax.Array:
    """Eq. (5), as modified above, from the blocks over each block: Float[n] -> Float[n+1] (table last, 1)."""
    return jnp.concatenate([(1.0 + above) ** -2, jnp.ones((1,), above.dtype)])


def clear_of(on: jax.Array) -> jax.Array:
    """Eq. (5), as modified above: Float[n, n+1] -> Float[n+1] (table last, always 1)."""
    n = on.shape[0]
    return clear_from_above(count_above(on[:, :n]))


def on_update(on, clear, a_stack, a_unstack):
    """Eq. (6): ``o_t(X,Y) = o_{t-1}(X,Y) + c(X) c(Y) a_stack(X,Y) - c(X) a_unstack(X,Y)``."""
    cx = clear[:-1, None]
    return on + cx * clear[None, :] * a_stack - cx * a_unstack


def nominal_stack(state):
    """Second-tick stack signal: 1 for pairs not yet stacked (the stack term of eq. 6 is live there)."""
    return jax.lax.stop_gradient(1.0 - state["on"])


def nominal_unstack(known):
    """Second-tick unstack signal: 1 only for stacked pairs that the goal does not hold.

    (Unstacking a pair the goal wants kept is never a live option; leaving it
    in would make "cover X so that X cannot be unstacked" look useful.) The table
    column is included: taking X off the table is the first half of any move of a
    block standing on it, gated by ``c(X)`` alone as in eq. (6); the interconnected
    goal's "X leaves its support" half acts through this term (:mod:`goals`).
    """
    return jax.lax.stop_gradient(known["on"] * (known["pull"] <= 0))


def blocksworld_network(n: int):
    """Declare and compile the Blocks World network for ``n`` blocks (horizon 2: eq. 8 needs two ticks)."""
    if n < 1:
        raise ValueError(f"Blocks World needs at least one block, got n={n}")
    m = (n, n + 1)
    net = Network()
    net.action("a_stack", m, groups="each", nominal=nominal_stack, doc="move X onto Y (Y = n: table)")
    net.action("a_unstack", m, groups="each", nominal=nominal_unstack, doc="take X off Y, to the table")
    net.sensed("pull", m, doc="goal weights (naive or interconnected with the state)")
    net.component("on", on_update, inputs=(prev("on"), prev("clear"), "a_stack", "a_unstack"), shape=m,
                  regime=("clear",), doc="o(X, Y), eq. 6; clear(X) switches how actions act on it")
    net.connection("above", lambda on: count_above(on[:, :n]), inputs=("on",), shape=(n,),
                   doc="blocks over X")
    net.connection("clear", clear_from_above, inputs=("above",), shape=(n + 1,), doc="c(X), eq. 5 (modified)")
    net.goal("g", lambda on, pull: jnp.sum(pull * (1.0 - on)), inputs=("on", "pull"), doc="goal relations")
    return net.build(horizon=2)


def on_matrix(under: jax.Array) -> jax.Array:
    """Int[n] support array (-1 table) -> Float[n, n+1] one-hot ``on`` (perfect sensing of the world)."""
    n = under.shape[0]
    col = jnp.where(under < 0, n, under)
    return jax.nn.one_hot(col, n + 1, dtype=jnp.float32)

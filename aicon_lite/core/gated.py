"""Path gradients by edge gating: one gated backward pass per path, all paths under one ``vmap``.

For a DAG, the total derivative ``dg/da`` is the sum over all paths from ``a`` to
``g`` of the product of the local Jacobians along the path; each element of
``G(g, a)`` (paper eq. 4) is one such product. Here every read of the unrolled
network goes through a gate, ``stop_gradient(x) + m * (x - stop_gradient(x))``:
the forward value never changes, but the gradient flows only through open gates.
Opening exactly the edges of one simple path admits exactly that path's route
(its edge set holds no other route from ``a`` to ``g``), so ``jax.grad`` of the
gated goal is that path's gradient, and ``vmap`` over one gate vector per path
gives all of them in one compiled call.

A function with several outputs reads each input once for all of them, so its
gate opens when the path enters through that input, whatever output it leaves
by. The other outputs receive gradient too, but it goes no further: a simple path
visits one output of a function per tick (two would make an algebraic loop), so
every edge out of the others is closed.

Cost: one full unrolled backward pass per path; it suits any network, also with
large quantities (Blocks World's move matrices), where local Jacobians would be huge.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from .unroll import UnrolledNetwork


def gate(x: jax.Array, m: jax.Array) -> jax.Array:
    """Identity in value; passes gradient times ``m`` (0 closes the edge, 1 opens it)."""
    s = jax.lax.stop_gradient(x)
    return s + m * (x - s)


class GatedGradients:
    """Every path's gradient of a :class:`UnrolledNetwork` by edge gating (see the module docstring).

    ``masks``: Float[P, E], 1 where path p opens gate e; gates are the reads
    (function, tick, input index) that some path uses; every other read is
    cut (``stop_gradient``).
    """

    def __init__(self, net: UnrolledNetwork):
        self.net = net
        gates = set()
        per_path = []
        for p in net.paths:
            keys = {(net.function_of[q].name, t, s) for q, t, s in net.path_slots(p)}
            gates |= keys
            per_path.append(keys)
        self.gate_index = {g: k for k, g in enumerate(sorted(gates))}
        self.masks = np.zeros((len(net.paths), len(gates)), np.float32)
        for k, keys in enumerate(per_path):
            self.masks[k, [self.gate_index[g] for g in keys]] = 1.0

    def __call__(self, state: dict, action: dict, sensed: dict, flags: jax.Array) -> dict:
        """dict action -> Float[P, *shape]: the gradient of each path (zero for other actions' paths)."""
        net = self.net
        goal = net.goal_fn.name

        def goal_of(a, m):
            def gated(f, t, slot, x):
                e = self.gate_index.get((f.name, t, slot))
                return gate(x, m[e]) if e is not None else jax.lax.stop_gradient(x)
            return net.forward(a, state, sensed, flags, gate=gated)[goal]

        return jax.vmap(jax.grad(goal_of), in_axes=(None, 0))(action, jnp.asarray(self.masks))

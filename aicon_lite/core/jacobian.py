"""Path gradients as products of local Jacobians: one forward pass, one ``jacfwd`` per function and tick.

A simple path ``a -> n_1 -> ... -> g`` of the unrolled DAG has the gradient
``J_L ... J_2 J_1``, the product of the local Jacobians ``J_k = d n_k / d n_{k-1}``
of its edges (the chain rule restricted to that path; summed over all paths it is
the total derivative). This backend writes that out:

1. one forward pass of the unrolled ticks (:meth:`UnrolledNetwork.forward`), in
   which every function that some path passes through at tick ``t`` is evaluated
   with ``jax.jacfwd`` (its value comes with it) with respect to the inputs that
   paths enter it by: one Jacobian evaluation per function and tick, covering all
   of its outputs;
2. per path, the row vector ``J_L ... J_k`` from the goal backwards, shared by
   all paths with the same last edges (they all end at the goal): one
   vector-matrix product per distinct path suffix, batched level by level.

Passive regime inputs are honoured as in the forward pass: the function is
evaluated (and differentiated) at the frozen value, and the edge from the frozen
input carries ``(1 - flag)`` times its Jacobian, i.e. nothing when frozen; that is
what gating gives too (:mod:`aicon_lite.core.gated`).

Cost: one Jacobian per function and tick (small dense quantities: an EKF's mean
and covariance), then a few batched products per path length; no backward pass
per path. Quantities of thousands of elements (Blocks World's move matrices) make
the Jacobians huge: use the gated backend there.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from .spec import Function
from .unroll import Slot, UnrolledNetwork


def _size(shape) -> int:
    return int(np.prod(shape, dtype=int))


class JacobianGradients:
    """Every path's gradient of a :class:`UnrolledNetwork` from local Jacobians (see the module docstring).

    ``need``: (function, tick) -> the input indices that paths enter it by.
    The products run level by level over the *suffix trie* of the paths: level
    ``l`` holds the distinct last-``l+1``-edge suffixes; each is its parent's row
    vector times one edge Jacobian. Rows and Jacobians are zero-padded to the
    largest quantity on a path, ``D``, so that one level is one batched product
    (a handful of operations per level, whatever the number of paths).
    """

    def __init__(self, net: UnrolledNetwork):
        self.net = net
        path_edges = [net.path_slots(p) for p in net.paths]
        need: dict[tuple[str, int], set[int]] = {}
        for edges in path_edges:
            for q, t, s in edges:
                need.setdefault((net.function_of[q].name, t), set()).add(s)
        self.need = {k: tuple(sorted(v)) for k, v in need.items()}
        self.edges = sorted({e for edges in path_edges for e in edges})
        edge_index = {e: k for k, e in enumerate(self.edges)}
        by = net.by_name
        self.D = max(_size(by[n].shape) for p in net.paths for n, _ in p.nodes)
        # suffix trie, level by level: node = (edge, parent node index in the level before)
        levels: list[dict[tuple[Slot, ...], int]] = []
        self.level_edges, self.level_parents = [], []
        for edges in path_edges:
            for k in range(len(edges) - 1, -1, -1):
                level = len(edges) - 1 - k
                while len(levels) <= level:
                    levels.append({})
                levels[level].setdefault(edges[k:], len(levels[level]))
        for level, nodes in enumerate(levels):
            order = sorted(nodes, key=nodes.get)
            self.level_edges.append(np.array([edge_index[s[0]] for s in order], np.int32))
            self.level_parents.append(np.array([levels[level - 1][s[1:]] if level else 0 for s in order], np.int32))
        offsets = np.cumsum([0] + [len(n) for n in levels])
        self.leaf_rows = np.array([offsets[len(e) - 1] + levels[len(e) - 1][e] for e in path_edges], np.int32)

    def _value_and_jacobians(self, f: Function, t: int, args: list, flags: jax.Array, jac: dict) -> tuple:
        """Evaluate ``f(*args)`` and store the Jacobian of each output w.r.t. each needed input in ``jac``."""
        slots = self.need.get((f.name, t))
        if slots is None:
            return f(*args)

        def of_needed(*xs):
            full = list(args)
            for s, x in zip(slots, xs):
                full[s] = x
            out = f(*full)
            return out, out

        J, outs = jax.jacfwd(of_needed, argnums=tuple(range(len(slots))), has_aux=True)(*[args[s] for s in slots])
        by = self.net.by_name
        for o, name in enumerate(f.outputs):
            for k, s in enumerate(slots):
                m = jnp.reshape(J[o][k], (_size(by[name].shape), _size(jnp.shape(args[s]))))
                frozen = self.net.frozen.get((f.name, s))
                if frozen is not None:  # no gradient through a frozen regime input
                    m = (1.0 - flags[frozen[0]]) * m
                jac[(name, t, s)] = m
        return outs

    def __call__(self, state: dict, action: dict, sensed: dict, flags: jax.Array) -> dict:
        """dict action -> Float[P, *shape]: the gradient of each path (zero for other actions' paths)."""
        net, D = self.net, self.D
        jac: dict[Slot, jax.Array] = {}
        state = jax.tree.map(jax.lax.stop_gradient, state)
        net.forward(action, state, sensed, flags,
                    apply=lambda f, t, args: self._value_and_jacobians(f, t, args, flags, jac))
        J = jnp.stack([jnp.pad(jac[e], ((0, D - jac[e].shape[0]), (0, D - jac[e].shape[1]))) for e in self.edges])
        rows = [J[self.level_edges[0], 0, :]]  # d g / d (source of the last edge): the goal is a scalar
        for edges, parents in zip(self.level_edges[1:], self.level_parents[1:]):
            rows.append(jnp.einsum("nd,nde->ne", rows[-1][parents], J[edges]))
        per_path = jnp.concatenate(rows)[self.leaf_rows]  # [P, D]
        owner = np.array([p.action for p in net.paths])
        grads = {}
        for a in net.actions:
            n = _size(a.shape)
            mine = jnp.asarray(owner == a.name)[:, None]
            grads[a.name] = jnp.where(mine, per_path[:, :n], 0.0).reshape((len(net.paths),) + a.shape)
        return grads

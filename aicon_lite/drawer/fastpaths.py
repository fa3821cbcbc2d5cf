"""All path gradients of a compiled network from local Jacobians (a faster ``decide``).

The core's :meth:`Compiled.decide` computes each path's gradient by edge gating: one
full unrolled evaluation per path under ``vmap``. That is exact and simple, but its cost
grows with (paths x network): the drawer network has ~430 paths and takes ~70 ms.

Here the same numbers come from the chain rule written out: one forward pass of the
unrolled ticks, then the local Jacobian ``d v / d u`` of every unrolled edge used by some
path (``jax.jacfwd`` of each quantity's function w.r.t. that input), then for each path
the product of its Jacobians, from the goal backwards. Jacobians are padded to one
square size and the products run as a batched scan, all inside one ``jit``. For a DAG
this equals the gated gradient exactly (a simple path's gradient *is* the product of its
local Jacobians; the core's own tests use that identity), and
``tests/test_drawer_aicon_net.py`` checks it against :meth:`Compiled.decide`.

Selection (eq. 4 / sum ablation) is the core's :meth:`Compiled.select_from_gradients`.
This lives here, not in the core, because the core is owned elsewhere; it only reads
the core's public structure (``paths``, ``unrolled`` edge slots, ``spec``).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..core.network import Prev


def _size(shape) -> int:
    return int(np.prod(shape, dtype=int))


class FastDecider:
    """``decide(state, action, sensed, enabled, mode, key)`` for a :class:`Compiled` network.

    Every path is split at its last tick-crossing edge (for ``horizon == 1``: its last
    edge) into a *prefix* (action -> ...), the crossing edge and a *suffix* (... -> goal).
    Prefix products (forward, ``|node| x |action|`` matrices) and suffix products
    (backward, row vectors) are shared between paths with exact shapes; each crossing
    edge then combines its prefixes and suffixes with one einsum.
    """

    def __init__(self, c):
        self.c = c
        self.K = c.horizon
        slot = lambda u, v: c.unrolled.edges[u, v]["slot"]  # noqa: E731
        self.need: dict[tuple[str, int], list[int]] = {}
        self.splits = []  # per path: (prefix edges, cross edge, suffix edges) as slot tuples
        for p in c.paths:
            es = [slot(u, v) for u, v in zip(p.nodes[:-1], p.nodes[1:])]
            for (q, t, s) in es:
                self.need.setdefault((q, t), [])
                if s not in self.need[(q, t)]:
                    self.need[(q, t)].append(s)
            cross = [i for i, (u, v) in enumerate(zip(p.nodes[:-1], p.nodes[1:])) if u[1] != v[1]]
            k = cross[-1] if cross else len(es) - 1
            self.splits.append((tuple(es[:k]), es[k], tuple(es[k + 1:])))
        self.groups: dict = {}
        for i, (pre, cr, suf) in enumerate(self.splits):
            g = self.groups.setdefault(cr, {"pre": [], "suf": [], "paths": []})
            if pre not in g["pre"]:
                g["pre"].append(pre)
            if suf not in g["suf"]:
                g["suf"].append(suf)
            g["paths"].append((i, g["suf"].index(suf), g["pre"].index(pre)))
        self._jit = jax.jit(self._impl)
        self._step_jit = jax.jit(self._step_impl)

    def _forward(self, action, state, sensed):
        c = self.c
        K = self.K
        known = {**state, **sensed}
        nominal = {a.name: (a.nominal(known) if a.nominal else jax.lax.stop_gradient(action[a.name]))
                   for a in c.actions}
        prev_vals = dict(state)
        args_at = {}
        for t in range(K):
            cur = {a.name: (action[a.name] if t == 0 else nominal[a.name]) for a in c.actions}
            cur.update({s.name: sensed[s.name] for s in c.sensed})
            for q in c.order + ([c.spec.goal] if t == K - 1 else []):
                args = [prev_vals[i.name] if isinstance(i, Prev) else cur[i] for i in q.inputs]
                args_at[(q.name, t)] = args
                cur[q.name] = q.fn(*args)
            prev_vals = cur
        return args_at

    def _impl(self, state, action, sensed, enabled, mode, key):
        c = self.c
        by = c.by_name
        state = jax.tree.map(jax.lax.stop_gradient, state)
        args_at = self._forward(action, state, sensed)
        J = {}
        for (name, t), slots in self.need.items():
            q = by[name]
            jac = jax.jacfwd(q.fn, argnums=tuple(slots))(*args_at[(name, t)])
            for s, Jm in zip(slots, jac):
                J[(name, t, s)] = jnp.reshape(Jm, (_size(q.shape), -1))
        owner = [p.action for p in c.paths]
        pre_cache: dict = {}

        def prefix(edges, a):
            if not edges:
                return jnp.eye(_size(by[a].shape))
            if (edges, a) not in pre_cache:
                pre_cache[(edges, a)] = J[edges[-1]] @ prefix(edges[:-1], a)
            return pre_cache[(edges, a)]

        suf_cache: dict = {}

        def suffix(edges):
            if not edges:
                return jnp.ones((1, 1))
            if edges not in suf_cache:
                suf_cache[edges] = suffix(edges[1:]) @ J[edges[0]]
            return suf_cache[edges]

        A = max(_size(a.shape) for a in c.actions)
        out = [None] * len(c.paths)
        for cr, g in self.groups.items():
            acts = {owner[i] for i, _, _ in g["paths"]}
            for a in acts:
                sel = [(i, js, jp) for i, js, jp in g["paths"] if owner[i] == a]
                pres = sorted({jp for _, _, jp in sel})
                sufs = sorted({js for _, js, _ in sel})
                P = jnp.stack([prefix(g["pre"][jp], a) for jp in pres])           # [np, u, n_a]
                S = jnp.stack([suffix(g["suf"][js])[0] for js in sufs])            # [ns, v]
                M = jnp.einsum("sv,vu,pua->spa", S, J[cr], P)
                for i, js, jp in sel:
                    r = M[sufs.index(js), pres.index(jp)]
                    out[i] = jnp.pad(r, (0, A - r.shape[0]))
        v = jnp.stack(out)
        grads = {}
        own = np.array(owner)
        for a in c.actions:
            n = _size(a.shape)
            m = jnp.asarray((own == a.name).astype(np.float32))
            grads[a.name] = (v[:, :n] * m[:, None]).reshape((len(c.paths),) + a.shape)
        return c.select_from_gradients(grads, enabled, mode, key)

    def decide(self, state, action, sensed, *, enabled, mode=0, key=None):
        key = jax.random.PRNGKey(0) if key is None else key
        return self._jit(state, action, sensed, jnp.asarray(enabled), jnp.asarray(mode, jnp.int32), key)

    def _step_impl(self, state, action, sensed, zero, enabled, mode, key):
        state, values = self.c.tick(state, action, sensed)
        key, sub = jax.random.split(key)
        # the decision sees predicted measurements (``real = 0``) at the new state, from rest
        out = self._impl(state, zero, dict(sensed, real=jnp.zeros((), jnp.float32)), enabled, mode, sub)
        return state, values, out, key

    def step(self, state, action, sensed, zero, *, enabled, mode=0, key):
        """One control tick in one compiled call: the estimation tick with the executed
        ``action`` and the world's measurements (``sensed['real'] = 1``), then :meth:`decide`
        at the new state from the actions ``zero``, with the next of ``key``'s splits.
        Returns ``(state, values of the estimation tick, decision, next key)``. Same numbers
        as ``Compiled.tick`` then :meth:`decide`, up to rounding (XLA fuses the two), in one
        dispatch instead of two and with no host round trip in between."""
        return self._step_jit(state, action, sensed, zero, jnp.asarray(enabled), jnp.asarray(mode, jnp.int32), key)

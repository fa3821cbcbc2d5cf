"""Unrolling a network over ticks and computing one exact gradient per path.

For a DAG, the total derivative ``dg/da`` is the sum over all paths from ``a``
to ``g`` of the product of the local Jacobians along the path. Each element of
``G(g, a)`` (paper eq. 4) is one such product. We compute all of them in one
compiled call by *edge gating* (the project design notes (``shared/DESIGN.md``) §1): every edge of the unrolled
graph reads ``stop_gradient(x) + m_e * (x - stop_gradient(x))``. The forward
values never change, but the gradient flows only through open gates, and the
edges of one path admit exactly that path's route. ``vmap`` over one gate vector
per path gives the whole set in the *same* tick — no hop-per-tick propagation and
no stale paths.

Ticks: tick 0 reads the current state (``prev``) and the candidate action; ticks
1..K-1 read the previous tick and *nominal* actions (not differentiated). The
goal is evaluated at tick K-1. Paths run from ``(action, 0)`` to ``(goal, K-1)``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import networkx as nx
import numpy as np

from .network import NetworkError, Prev, Spec
from .select import MODES, Selection, group_norms, select

Node = tuple[str, int]  # (quantity, tick); tick -1 is the incoming state


def _gate(x: jax.Array, m: jax.Array) -> jax.Array:
    """Identity in value; passes gradient times ``m`` (0 closes the edge, 1 opens it)."""
    s = jax.lax.stop_gradient(x)
    return s + m * (x - s)


class PathInfo(NamedTuple):
    """One path of G(g, a): its unrolled nodes and the quantities it visits."""

    nodes: tuple[Node, ...]
    action: str

    @property
    def quantities(self) -> tuple[str, ...]:
        """Quantity names along the path with consecutive repeats (x@t -> x@t+1) merged."""
        out: list[str] = []
        for n, _ in self.nodes:
            if not out or out[-1] != n:
                out.append(n)
        return tuple(out)

    def label(self) -> str:
        """Compact label: quantities joined by ``→`` within a tick and ``⇒`` into the next tick."""
        out = self.nodes[0][0]
        for (_, t0), (n1, t1) in zip(self.nodes[:-1], self.nodes[1:]):
            out += (" ⇒ " if t1 != t0 else " → ") + n1
        return out


class PathGradients(NamedTuple):
    """Every path's gradient (dict action -> ``Float[P, *shape]``) and the tick's selection."""

    grads: dict
    total: dict
    selection: Selection


class Compiled:
    """A validated network unrolled over ``horizon`` ticks, with compiled tick and gradient functions.

    The jitted functions take all toggles (which paths are enabled, which regime
    inputs are frozen, steepest vs sum, the PRNG key) as *array inputs*, so
    switching an interconnection to passive or the mode to ``sum`` never
    retraces. ``trace_count`` counts traces (for the no-retrace test).
    """

    def __init__(self, spec: Spec, horizon: int = 1, max_paths: int = 4096):
        if horizon < 1:
            raise NetworkError(f"horizon must be >= 1, got {horizon}")
        self.spec, self.horizon = spec, int(horizon)
        self.by_name = spec.by_name
        self.order = spec.topo_order()
        self.actions = spec.of_kind("action")
        self.sensed = spec.of_kind("sensed")
        self.state_names = spec.state_names
        self.graph = spec.graph()
        self.regimes = [(q.name, r) for q in spec.computed for r in q.regime]
        self.unrolled = self._unroll()
        self.paths = self._enumerate(max_paths)
        self._build_masks()
        self._build_groups()
        self.trace_count = 0
        self._tick = jax.jit(self._tick_impl)
        self._decide = jax.jit(self._decide_impl)
        #: the pure, un-jitted decision function, for use inside a caller's own jit/vmap/while_loop
        self.decide_pure = self._decide_impl

    # -- structure ------------------------------------------------------------
    def _unroll(self) -> nx.DiGraph:
        """The unrolled DAG: nodes (quantity, tick), edges attr ``slot`` = (reader, tick, input index)."""
        g = nx.DiGraph()
        K = self.horizon
        for q in self.order + [self.spec.goal]:
            ticks = [K - 1] if q.kind == "goal" else range(K)
            for t in ticks:
                for slot, i in enumerate(q.inputs):
                    src = (i.name, t - 1) if isinstance(i, Prev) else (i, t)
                    g.add_edge(src, (q.name, t), slot=(q.name, t, slot))
        return g

    def _enumerate(self, max_paths: int) -> list[PathInfo]:
        goal = (self.spec.goal.name, self.horizon - 1)
        paths: list[PathInfo] = []
        for a in self.actions:
            src = (a.name, 0)
            if src not in self.unrolled or goal not in self.unrolled:
                continue
            for p in nx.all_simple_paths(self.unrolled, src, goal):
                paths.append(PathInfo(tuple(p), a.name))
                if len(paths) > max_paths:
                    raise NetworkError(f"more than max_paths={max_paths} paths from actions to the goal; "
                                       "raise max_paths or shorten the horizon")
        if not paths:
            raise NetworkError(f"goal {self.spec.goal.name!r} has no path to any action within "
                               f"horizon={self.horizon} ticks; increase the horizon")
        return paths

    def _build_masks(self) -> None:
        edges = sorted({self.unrolled.edges[u, v]["slot"] for p in self.paths
                        for u, v in zip(p.nodes[:-1], p.nodes[1:])})
        self.edge_index = {e: k for k, e in enumerate(edges)}
        reg_index = {r: k for k, r in enumerate(self.regimes)}
        self.regime_index = reg_index
        self.masks = np.zeros((len(self.paths), len(edges)), np.float32)
        self.path_regimes = np.zeros((len(self.paths), len(self.regimes)), bool)
        for k, p in enumerate(self.paths):
            for u, v in zip(p.nodes[:-1], p.nodes[1:]):
                self.masks[k, self.edge_index[self.unrolled.edges[u, v]["slot"]]] = 1.0
                r = (v[0], u[0])
                if r in reg_index:
                    self.path_regimes[k, reg_index[r]] = True

    def _build_groups(self) -> None:
        self.group_ids, self.group_offset, self.n_groups = {}, {}, {}
        off = 0
        for a in self.actions:
            size = int(np.prod(a.shape, dtype=int))
            if isinstance(a.groups, str):
                ids = np.zeros(size, np.int32) if a.groups == "whole" else np.arange(size, dtype=np.int32)
            else:
                ids = np.asarray(a.groups, np.int32).ravel()
            self.group_ids[a.name] = ids
            self.n_groups[a.name] = int(ids.max()) + 1 if size else 0
            self.group_offset[a.name] = off
            off += self.n_groups[a.name]
        self.total_groups = off

    def group_of(self, group: int) -> tuple[str, int]:
        """Map a global candidate group index to (action name, group id within that action)."""
        for a in self.actions:
            o = self.group_offset[a.name]
            if o <= group < o + self.n_groups[a.name]:
                return a.name, group - o
        raise IndexError(group)

    # -- toggles --------------------------------------------------------------
    def flags(self, passive: frozenset | set | tuple = ()) -> np.ndarray:
        """Float[R] regime flags: 1 where a regime input is frozen.

        ``passive`` holds connection names (all their regime inputs) or
        ``(connection, input)`` pairs.
        """
        f = np.zeros(len(self.regimes), np.float32)
        known = {c for c, _ in self.regimes}
        if isinstance(passive, str):
            passive = (passive,)
        for item in passive:
            if isinstance(item, str):
                if item not in known:
                    raise NetworkError(f"{item!r} is not an active interconnection; "
                                       f"active ones: {sorted(known)}")
                for k, (c, _) in enumerate(self.regimes):
                    f[k] = 1.0 if c == item else f[k]
            else:
                if tuple(item) not in self.regime_index:
                    raise NetworkError(f"{item!r} is not a (connection, regime input) pair")
                f[self.regime_index[tuple(item)]] = 1.0
        return f

    def enabled(self, passive=()) -> np.ndarray:
        """Bool[P]: paths that avoid every frozen regime input."""
        f = self.flags(passive).astype(bool)
        return ~np.any(self.path_regimes & f[None, :], axis=1)

    # -- evaluation -----------------------------------------------------------
    def _read(self, q, t, slot, x, gates, flags):
        e = self.edge_index.get((q.name, t, slot))
        if gates is not None:
            x = _gate(x, gates[e]) if e is not None else jax.lax.stop_gradient(x)
        name = q.inputs[slot].name if isinstance(q.inputs[slot], Prev) else q.inputs[slot]
        r = self.regime_index.get((q.name, name))
        if r is not None:
            frozen = dict(q.passive).get(name)
            frozen = jax.lax.stop_gradient(x) if frozen is None else jnp.broadcast_to(jnp.asarray(frozen, x.dtype), x.shape)
            x = flags[r] * frozen + (1.0 - flags[r]) * x
        return x

    def _eval(self, action, state, sensed, flags, gates=None, horizon=None):
        """Unroll ``horizon`` ticks; return (goal value, values of the last tick)."""
        K = self.horizon if horizon is None else horizon
        prev_vals = dict(state)
        known = {**state, **sensed}
        nominal = {a.name: (a.nominal(known) if a.nominal else jax.lax.stop_gradient(action[a.name]))
                   for a in self.actions}
        cur: dict = {}
        for t in range(K):
            cur = {a.name: (action[a.name] if t == 0 else nominal[a.name]) for a in self.actions}
            cur.update({s.name: sensed[s.name] for s in self.sensed})
            for q in self.order + ([self.spec.goal] if t == K - 1 else []):
                args = [self._read(q, t, k, prev_vals[i.name] if isinstance(i, Prev) else cur[i], gates, flags)
                        for k, i in enumerate(q.inputs)]
                cur[q.name] = q.fn(*args)
            prev_vals = cur
        return cur[self.spec.goal.name], cur

    def unrolled_goal(self, action, state, sensed, passive=()):
        """g after ``horizon`` ticks as a plain function of the action (the reference for tests)."""
        return self._eval(action, state, sensed, jnp.asarray(self.flags(passive)))[0]

    def _tick_impl(self, state, action, sensed, flags):
        self.trace_count += 1
        g, cur = self._eval(action, state, sensed, flags, horizon=1)
        return {n: cur[n] for n in self.state_names}, cur

    def tick(self, state, action, sensed, passive=()):
        """One estimation tick (eq. 1-2) with the executed action: (next state, all values)."""
        return self._tick(state, action, sensed, jnp.asarray(self.flags(passive)))

    def gradients_pure(self, state, action, sensed, flags):
        """Every path's gradient, dict action -> ``Float[P, *shape]`` (pure; for use inside a caller's jit)."""
        masks = jnp.asarray(self.masks)

        def goal_of(a, m):
            return self._eval(a, state, sensed, flags, gates=m)[0]

        return jax.vmap(jax.grad(goal_of), in_axes=(None, 0))(action, masks)

    def _decide_impl(self, state, action, sensed, enabled, flags, mode, key):
        self.trace_count += 1
        grads = self.gradients_pure(state, action, sensed, flags)
        return self.select_from_gradients(grads, enabled, mode, key)

    def select_from_gradients(self, grads, enabled, mode, key) -> PathGradients:
        """Sum, candidate norms and the selection of eq. (4) (or the sum ablation) from per-path gradients.

        Pure; shared by :meth:`decide` and by any other exact way of computing the
        per-path gradients (e.g. products of local Jacobians for small dense networks).
        """
        en = enabled.astype(jnp.float32)
        total = {k: jnp.tensordot(en, v, axes=1) for k, v in grads.items()}
        norms, sums = [], []
        for a in self.actions:
            ids, G = jnp.asarray(self.group_ids[a.name]), self.n_groups[a.name]
            flat = grads[a.name].reshape(len(self.paths), -1)
            if isinstance(a.groups, str) and a.groups == "each":  # one element per group: |g|, no scatter
                norms.append(jnp.abs(flat))
                sums.append(jnp.abs(total[a.name].ravel()))
            else:
                norms.append(jax.vmap(lambda f: group_norms(f, ids, G))(flat))
                sums.append(group_norms(total[a.name].ravel(), ids, G))
        norms = jnp.concatenate(norms, axis=1) * en[:, None]
        sum_norms = jnp.concatenate(sums)
        path, group, norm = select(norms, sum_norms, enabled, mode, key)
        direction = {}
        for a in self.actions:
            ids = jnp.asarray(self.group_ids[a.name]) + self.group_offset[a.name]
            chosen = jnp.where(path >= 0, grads[a.name][jnp.maximum(path, 0)], total[a.name])
            direction[a.name] = jnp.where((ids == group).reshape(a.shape), chosen, 0.0)
        sel = Selection(path, group, norm, norms, sum_norms, direction)
        return PathGradients(grads, total, sel)

    def decide(self, state, action, sensed, *, mode=0, key=None, passive=(), enabled=None, flags=None):
        """All path gradients of this tick and the selected candidate (eq. 4 or the sum ablation).

        ``enabled``/``flags`` may be passed precomputed (from :meth:`enabled` /
        :meth:`flags`) to avoid re-deriving them every tick in tight loops.
        """
        key = jax.random.PRNGKey(0) if key is None else key
        if isinstance(mode, str):
            if mode not in MODES:
                raise ValueError(f"mode must be one of {sorted(MODES)}, got {mode!r}")
            mode = MODES[mode]
        if mode not in (0, 1):
            raise ValueError(f"mode must be 0 (steepest) or 1 (sum), got {mode!r}")
        en = self.enabled(passive) if enabled is None else enabled
        fl = self.flags(passive) if flags is None else flags
        return self._decide(state, action, sensed, jnp.asarray(en), jnp.asarray(fl),
                            jnp.asarray(mode, jnp.int32), key)

    def path_labels(self) -> list[str]:
        return [p.label() for p in self.paths]

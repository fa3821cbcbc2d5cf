"""A network unrolled over ticks: the unrolled DAG, its paths from actions to the goal, and the forward pass.

Ticks: tick 0 reads the current state (``prev``) and the candidate action; ticks
1..K-1 read the previous tick and *nominal* actions (not differentiated); sensed
values are held fixed. The goal is evaluated at tick K-1. The unrolled graph has
nodes ``(quantity, tick)`` (tick -1: the incoming state); the paths of G(g, a)
(paper eq. 4) are its simple paths from ``(action, 0)`` to ``(goal, K-1)``.

:meth:`UnrolledNetwork.forward` is the one forward pass of the package: the
estimation tick, the gated backend and the Jacobian backend all run it, each with
its own hooks (a gate on every read, or "evaluate this function with its local
Jacobians"). Passive regime inputs are frozen there, on the read: the function
sees the frozen value (``passive[input]``, else the live value without gradient)
and no gradient flows through it.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import networkx as nx
import numpy as np

from .spec import Function, NetworkError, Prev, Spec, _input_name

Node = tuple[str, int]  # (quantity, tick); tick -1 is the incoming state
Slot = tuple[str, int, int]  # (reading quantity, tick, input index): one edge of the unrolled graph

#: ``gate(function, tick, input index, value) -> value`` applied to every read before freezing
Gate = Callable[[Function, int, int, jax.Array], jax.Array]
#: ``apply(function, tick, args) -> outputs`` replaces the plain call ``function(*args)``
Apply = Callable[[Function, int, list], tuple]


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


class UnrolledNetwork:
    """The structure of a validated network unrolled over ``horizon`` ticks, and its forward pass.

    Attributes: ``functions`` (computed functions in within-tick order), ``goal_fn``,
    ``order`` (the computed quantities in that order), ``actions``, ``sensed``,
    ``state_names``, ``graph`` (quantities, :meth:`Spec.graph`), ``unrolled`` (the
    unrolled DAG; edge attribute ``slot`` = (reading quantity, tick, input index)),
    ``paths`` (list of :class:`PathInfo`), ``regimes`` (the (function, regime
    input) pairs that can be frozen, in order) and ``path_regimes`` (Bool[P, R]:
    path uses that regime input), ``frozen`` ((function, input index) -> (regime
    index, frozen value or None) for every regime read).
    """

    def __init__(self, spec: Spec, horizon: int = 1, max_paths: int = 4096):
        if int(horizon) < 1:
            raise NetworkError(f"horizon must be >= 1, got {horizon}")
        self.spec, self.horizon = spec, int(horizon)
        self.by_name = spec.by_name
        self.functions = spec.function_order()
        self.goal_fn = next(f for f in spec.functions() if f.kind == "goal")
        self.function_of = {o: f for f in self.functions + [self.goal_fn] for o in f.outputs}
        self.order = [self.by_name[o] for f in self.functions for o in f.outputs]
        self.actions = spec.of_kind("action")
        self.sensed = spec.of_kind("sensed")
        self.state_names = spec.state_names
        self.graph = spec.graph()
        self.regimes = [(f.name, r) for f in self.functions for r in f.regime]
        self.regime_index = {}
        for k, (name, r) in enumerate(self.regimes):
            for o in self.function_of[name].outputs:  # any output names the function
                self.regime_index[(o, r)] = k
        self.frozen = {}  # (function, input index) -> (regime index, frozen value or None)
        for f in self.functions:
            passive = dict(f.passive)
            for s, i in enumerate(f.inputs):
                r = self.regime_index.get((f.name, _input_name(i)))
                if r is not None:
                    v = passive.get(_input_name(i))
                    self.frozen[(f.name, s)] = (r, None if v is None else np.asarray(v, np.float32))
        self.unrolled = self._unroll()
        self.paths = self._enumerate(max_paths)
        self.path_regimes = np.zeros((len(self.paths), len(self.regimes)), bool)
        for k, p in enumerate(self.paths):
            for u, v in zip(p.nodes[:-1], p.nodes[1:]):
                r = self.regime_index.get((v[0], u[0]))
                if r is not None:
                    self.path_regimes[k, r] = True

    # -- structure ------------------------------------------------------------
    def _unroll(self) -> nx.DiGraph:
        """Nodes (quantity, tick); an edge from every input to every output of each function and tick."""
        g = nx.DiGraph()
        K = self.horizon
        for f in self.functions + [self.goal_fn]:
            for t in ([K - 1] if f.kind == "goal" else range(K)):
                for o in f.outputs:
                    for slot, i in enumerate(f.inputs):
                        src = (i.name, t - 1) if isinstance(i, Prev) else (i, t)
                        g.add_edge(src, (o, t), slot=(o, t, slot))
        return g

    def _enumerate(self, max_paths: int) -> list[PathInfo]:
        goal = (self.goal_fn.name, self.horizon - 1)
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
            raise NetworkError(f"goal {self.goal_fn.name!r} has no path to any action within "
                               f"horizon={self.horizon} ticks; increase the horizon")
        return paths

    def path_slots(self, path: PathInfo) -> tuple[Slot, ...]:
        """The unrolled edges of ``path`` as (reading quantity, tick, input index), from the action on."""
        return tuple(self.unrolled.edges[u, v]["slot"] for u, v in zip(path.nodes[:-1], path.nodes[1:]))

    def path_labels(self) -> list[str]:
        return [p.label() for p in self.paths]

    # -- toggles --------------------------------------------------------------
    def flags(self, passive: frozenset | set | tuple | str = ()) -> np.ndarray:
        """Float[R] regime flags: 1 where a regime input is frozen.

        ``passive`` holds connection (or component) names, meaning all their
        regime inputs, or ``(name, input)`` pairs; for a function with several
        outputs any output names it.
        """
        f = np.zeros(len(self.regimes), np.float32)
        if isinstance(passive, str):
            passive = (passive,)
        for item in passive:
            if isinstance(item, str):
                ks = [k for (o, _), k in self.regime_index.items() if o == item]
                if not ks:
                    known = sorted({o for o, _ in self.regime_index})
                    raise NetworkError(f"{item!r} is not an active interconnection; active ones: {known}")
                f[ks] = 1.0
            else:
                k = self.regime_index.get(tuple(item))
                if k is None:
                    raise NetworkError(f"{item!r} is not a (connection, regime input) pair; "
                                       f"pairs: {self.regimes}")
                f[k] = 1.0
        return f

    def enabled(self, passive=()) -> np.ndarray:
        """Bool[P]: paths that avoid every frozen regime input."""
        f = self.flags(passive).astype(bool)
        return ~np.any(self.path_regimes & f[None, :], axis=1)

    # -- the forward pass -----------------------------------------------------
    def check_inputs(self, state: dict, action: dict, sensed: dict) -> None:
        """Raise :class:`NetworkError` naming missing state, action or sensed values (run at trace time)."""
        needs = (("state", state, self.state_names), ("action", action, [a.name for a in self.actions]),
                 ("sensed", sensed, [s.name for s in self.sensed]))
        for what, given, need in needs:
            missing = [n for n in need if n not in given]
            if missing:
                raise NetworkError(f"missing {what} values {missing} (given: {sorted(given)})")

    def read(self, f: Function, t: int, slot: int, x: jax.Array, flags: jax.Array, gate: Gate | None = None):
        """Input ``slot`` of ``f`` at tick ``t`` as ``f`` sees it: gated, then frozen where passive."""
        if gate is not None:
            x = gate(f, t, slot, x)
        frozen = self.frozen.get((f.name, slot))
        if frozen is None:
            return x
        r, value = frozen
        value = jax.lax.stop_gradient(x) if value is None else jnp.broadcast_to(jnp.asarray(value, x.dtype), x.shape)
        return flags[r] * value + (1.0 - flags[r]) * x

    def forward(self, action: dict, state: dict, sensed: dict, flags: jax.Array, *, horizon: int | None = None,
                gate: Gate | None = None, apply: Apply | None = None) -> dict:
        """Evaluate ticks 0..K-1 (eq. 1-2 in each); return every value of the last tick, the goal included.

        Every function runs once per tick (``apply(f, t, args)`` instead of
        ``f(*args)`` where given). ``flags``: Float[R] regime flags (1 frozen).
        """
        K = self.horizon if horizon is None else horizon
        known = {**state, **sensed}
        nominal = {a.name: (a.nominal(known) if a.nominal else jax.lax.stop_gradient(action[a.name]))
                   for a in self.actions}
        prev_vals = dict(state)
        cur: dict = {}
        for t in range(K):
            cur = {a.name: (action[a.name] if t == 0 else nominal[a.name]) for a in self.actions}
            cur.update({s.name: sensed[s.name] for s in self.sensed})
            for f in self.functions + ([self.goal_fn] if t == K - 1 else []):
                args = [self.read(f, t, k, prev_vals[i.name] if isinstance(i, Prev) else cur[i], flags, gate)
                        for k, i in enumerate(f.inputs)]
                cur.update(zip(f.outputs, f(*args) if apply is None else apply(f, t, args)))
            prev_vals = cur
        return cur

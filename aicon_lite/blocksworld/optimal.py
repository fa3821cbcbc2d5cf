"""Exact optimal Blocks World plans via deadlocks (Gupta & Nau 1992).

Background.  Gupta & Nau (1992, "On the complexity of blocks-world
planning", AIJ 56) showed that some optimal plan moves every block that is
not in final position either once, straight into its final position, or
twice, first to the table; the only hard choice is *which* blocks take the
detour.  Slaney & Thiebaux (2001) phrase this as: optimal length = number of
misplaced blocks + size of a minimum feedback vertex set of the deadlock
graph.  This module derives that graph explicitly from move preconditions
and solves the feedback vertex set exactly (small graphs in practice).

Events and precedences.  Each misplaced block ``x`` has a target ``t(x)``
(its goal support; the table for a misplaced don't-care block, which can
always rest there).  In the normal form, a once-moved block has one event
``E_x`` (move to ``t(x)``); a detouring block has ``T_x`` (to the table)
before ``F_x`` (to ``t(x)``).  Writing first/final for its first/last event:

* (A) ``a`` directly on ``x`` initially:         first(a) < first(x);
* (C) ``w`` directly on block ``t(x)`` initially: first(w) < final(x);
* (B) ``t(x)`` is a misplaced block:             final(t(x)) < final(x).

A set ``D`` of detouring blocks is feasible iff these events are acyclic;
any topological order is then a legal plan (checked in the tests).

The deadlock graph.  Splitting ``x`` (putting it in ``D``) cuts exactly the
paths that enter ``x`` by a (B)/(C) edge and leave by an (A)/(C) edge.  Only
blocks that are off the table and whose target is a block can usefully be
split.  For such ``b, c`` draw ``b -> c`` when some path leaves ``b`` by an
(A)/(C) edge and enters ``c`` by a (B)/(C) edge without crossing another
cut point.  Every cycle of the event graph crosses a cut point, so ``D`` is
feasible iff it is a feedback vertex set of this graph (self-loops force a
block into ``D``; e.g. a block sitting on its goal support that must move).

Partial goals are supported: misplaced don't-care blocks go to the table
once.  Optimality is verified against breadth-first search on all small
problems in ``tests/test_bw_optimal.py``.
"""
from __future__ import annotations

import heapq
from collections import deque
from itertools import count

import numpy as np

from .state import FREE, TABLE, apply_plan, in_final_position, is_goal, legal_moves

__all__ = ["targets", "deadlock_graph", "min_feedback_vertex_set",
           "strongly_connected_components", "optimal_plan", "optimal_length",
           "bfs_plan", "bfs_length"]


def targets(under, goal) -> tuple[np.ndarray, np.ndarray]:
    """Misplaced mask and final destination ``t(x)`` of each misplaced block."""
    u, g = np.asarray(under), np.asarray(goal)
    mis = ~in_final_position(u, g)
    tgt = np.where(g == FREE, TABLE, g)
    return mis, np.where(mis, tgt, u)


def _precedences(u, mis, tgt):
    """The (A), (B), (C) edges as (kind, src, dst) over misplaced blocks."""
    n = u.shape[0]
    on = np.full(n, -1)
    on[u[u >= 0]] = np.flatnonzero(u >= 0)  # on[y] = block directly on y
    edges = []
    for x in np.flatnonzero(mis):
        x = int(x)
        if on[x] >= 0:
            edges.append(("A", int(on[x]), x))
        y = int(tgt[x])
        if y >= 0:
            if on[y] >= 0:
                edges.append(("C", int(on[y]), x))
            if mis[y]:
                edges.append(("B", y, x))
    return edges


def deadlock_graph(under, goal) -> dict[int, set[int]]:
    """Adjacency ``{b: {c, ...}}`` of the deadlock graph (module docstring)."""
    u = np.asarray(under)
    mis, tgt = targets(u, goal)
    split = {int(x) for x in np.flatnonzero(mis) if u[x] != TABLE and tgt[x] != TABLE}
    # node ids: (x, 'inA'), (x, 'inBC'), (x, 'outAC'), (x, 'outB')
    succ: dict[tuple, list[tuple]] = {}
    for x in np.flatnonzero(mis):
        x = int(x)
        succ[(x, "inA")] = [(x, "outAC"), (x, "outB")]
        succ[(x, "inBC")] = [(x, "outB")] + ([] if x in split else [(x, "outAC")])
        succ[(x, "outAC")] = []
        succ[(x, "outB")] = []
    for kind, a, b in _precedences(u, mis, tgt):
        src = (a, "outB") if kind == "B" else (a, "outAC")
        dst = (b, "inA") if kind == "A" else (b, "inBC")
        succ[src].append(dst)
    graph: dict[int, set[int]] = {}
    for b in sorted(split):
        seen = {(b, "outAC")}
        dq = deque(seen)
        hits = set()
        while dq:
            v = dq.popleft()
            if v[1] == "inBC" and v[0] in split:
                hits.add(v[0])
            for w in succ[v]:
                if w not in seen:
                    seen.add(w)
                    dq.append(w)
        graph[b] = hits
    return graph


def strongly_connected_components(nodes, adj):
    """Strongly connected components (iterative Tarjan)."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = count()
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(adj[root]))]
        index[root] = low[root] = next(counter)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = next(counter)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(adj[w])))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    out.append(comp)
    return out


def _delete(adj, v):
    adj.pop(v)
    for s in adj.values():
        s.discard(v)


def _bypass(adj, v):
    """Remove ``v`` but keep its paths: predecessors inherit its successors."""
    succs = adj.pop(v) - {v}
    for x, s in adj.items():
        if v in s:
            s.discard(v)
            s |= succs


def _reduce(adj):
    """Classic safe FVS reductions, in place; returns the forced nodes.

    Self-loop -> in every FVS.  In- or out-degree 0 -> on no cycle, drop.
    In- or out-degree 1 -> some minimum FVS avoids it (swap it for its only
    neighbour), so bypass it.
    """
    forced = []
    changed = True
    while changed:
        changed = False
        indeg = {v: 0 for v in adj}
        for s in adj.values():
            for w in s:
                indeg[w] += 1
        for v in sorted(adj):
            if v not in adj:
                continue
            if v in adj[v]:
                forced.append(v)
                _delete(adj, v)
            elif not adj[v] or indeg[v] == 0:
                _delete(adj, v)
            elif len(adj[v]) == 1 or indeg[v] == 1:
                _bypass(adj, v)
            else:
                continue
            changed = True
            break
    return forced


def _two_cycle_packing(adj) -> int:
    """Lower bound: greedily count vertex-disjoint 2-cycles (each needs a node)."""
    used, k = set(), 0
    for v in sorted(adj):
        if v in used:
            continue
        for w in sorted(adj[v]):
            if w not in used and w != v and v in adj.get(w, ()):
                used |= {v, w}
                k += 1
                break
    return k


def _solve(adj, ub):
    """Minimum FVS of ``adj`` if one has fewer than ``ub`` nodes, else None.

    Branch and bound on a max-degree node (delete it / keep and bypass it),
    after reductions and splitting into strongly connected components.
    """
    adj = {v: set(s) for v, s in adj.items()}
    out = _reduce(adj)
    if len(out) >= ub:
        return None
    comps = [c for c in strongly_connected_components(sorted(adj), adj) if len(c) > 1]
    if len(comps) > 1:
        for comp in comps:
            sub = {v: adj[v] & set(comp) for v in comp}
            r = _solve(sub, ub - len(out))
            if r is None:
                return None
            out += r
        return out
    if not comps:
        return out
    sub = {v: adj[v] & set(comps[0]) for v in comps[0]}
    if len(out) + _two_cycle_packing(sub) >= ub:
        return None
    indeg = {v: 0 for v in sub}
    for s_ in sub.values():
        for w in s_:
            indeg[w] += 1
    v = max(sorted(sub), key=lambda x: len(sub[x]) * indeg[x])
    budget = ub - len(out)
    best = None
    a1 = {x: set(s_) for x, s_ in sub.items()}
    _delete(a1, v)
    r = _solve(a1, budget - 1)
    if r is not None:
        best = [v] + r
        budget = len(best)
    a2 = {x: set(s_) for x, s_ in sub.items()}
    _bypass(a2, v)
    r = _solve(a2, budget)
    if r is not None:
        best = r
    return None if best is None else out + best


def min_feedback_vertex_set(adj: dict[int, set[int]]) -> list[int]:
    """Exact minimum feedback vertex set of a small directed graph."""
    return sorted(_solve(adj, len(adj) + 1))


def optimal_plan(under, goal) -> list[tuple[int, int]]:
    """An optimal plan (list of ``(block, dest)``), complete or partial goals.

    Deterministic: ties in the topological order go to the lower block index.
    """
    u = np.asarray(under, dtype=np.int64)
    mis, tgt = targets(u, goal)
    detour = set(min_feedback_vertex_set(deadlock_graph(u, goal)))
    # events: (block, 0) = first move, (block, 1) = final move (same if not detour)
    def first(x):
        return (x, 0)

    def final(x):
        return (x, 1) if x in detour else (x, 0)

    succ: dict[tuple, list[tuple]] = {}
    indeg: dict[tuple, int] = {}
    for x in np.flatnonzero(mis):
        x = int(x)
        for e in {first(x), final(x)}:
            succ[e], indeg[e] = [], 0
    def add(a, b):
        succ[a].append(b)
        indeg[b] += 1
    for x in detour:
        add((x, 0), (x, 1))
    for kind, a, b in _precedences(u, mis, tgt):
        if kind == "A":
            add(first(a), first(b))
        elif kind == "C":
            add(first(a), final(b))
        else:
            add(final(a), final(b))
    heap = [e for e, d in indeg.items() if d == 0]
    heapq.heapify(heap)
    plan = []
    while heap:
        e = heapq.heappop(heap)
        x = e[0]
        plan.append((x, TABLE) if (x in detour and e[1] == 0) else (x, int(tgt[x])))
        for w in succ[e]:
            indeg[w] -= 1
            if indeg[w] == 0:
                heapq.heappush(heap, w)
    if len(plan) != len(indeg):  # pragma: no cover - would be a bug in the FVS
        raise RuntimeError("optimal_plan: event graph still cyclic")
    if not is_goal(apply_plan(u, plan), goal):  # pragma: no cover
        raise RuntimeError("optimal_plan: plan does not reach the goal")
    return plan


def optimal_length(under, goal) -> int:
    """Optimal plan length = #misplaced + the size of a minimum FVS of the deadlock graph."""
    mis, _ = targets(under, goal)
    return int(mis.sum()) + len(min_feedback_vertex_set(deadlock_graph(under, goal)))


def bfs_plan(under, goal, max_states: int = 200_000) -> list[tuple[int, int]]:
    """Shortest plan by breadth-first search over the real state space.

    Independent reference for small ``n`` (4051 states at n = 6); raises
    ``ValueError`` if more than ``max_states`` states would be expanded.
    """
    start = tuple(int(v) for v in under)
    parent = {start: None}
    dq = deque([start])
    while dq:
        s = dq.popleft()
        if is_goal(np.array(s), goal):
            plan = []
            while parent[s] is not None:
                s, mv = parent[s]
                plan.append(mv)
            return plan[::-1]
        for b, d in legal_moves(np.array(s)):
            t = list(s)
            t[b] = d
            t = tuple(t)
            if t not in parent:
                parent[t] = (s, (b, d))
                if len(parent) > max_states:
                    raise ValueError("bfs_plan: state space too large")
                dq.append(t)
    raise ValueError("bfs_plan: goal unreachable")  # pragma: no cover


def bfs_length(under, goal, max_states: int = 200_000) -> int:
    """Length of :func:`bfs_plan`."""
    return len(bfs_plan(under, goal, max_states))

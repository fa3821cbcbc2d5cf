"""Drawing an AICON network (in the style of the paper's fig. 4) with the winning path highlighted."""

from __future__ import annotations

import matplotlib.pyplot as plt
import networkx as nx

from .network import Spec

KIND_STYLE = {  # face colour and shape per kind
    "action": ("#f5b800", "s"),
    "sensed": ("#a3b4a2", "D"),
    "component": ("#4281a4", "o"),
    "connection": ("#dc68cf", "h"),
    "goal": ("#E03131", "*"),
}


def layered_layout(g: nx.DiGraph) -> dict:
    """Left-to-right layout by same-tick depth, the goal rightmost.

    Actions and sensed inputs sit one layer before their first same-tick reader (so
    an action read late in the tick does not stretch an edge across the picture);
    nodes that only read previous ticks start at layer 0.
    """
    same = nx.DiGraph([(u, v) for u, v, d in g.edges(data=True) if d.get("lag", 0) == 0])
    same.add_nodes_from(g.nodes)
    depth = {n: 0 for n in g.nodes}
    for n in nx.topological_sort(same):
        for m in same.successors(n):
            depth[m] = max(depth[m], depth[n] + 1)
    for n, d in g.nodes(data=True):
        readers = [depth[m] for m in same.successors(n)]
        if d["kind"] in ("action", "sensed") and readers:
            depth[n] = max(0, min(readers) - 1)
    goal = [n for n, d in g.nodes(data=True) if d["kind"] == "goal"]
    for n in goal:
        depth[n] = max(depth[m] for m in g.nodes if m not in goal) + 1
    layers: dict[int, list] = {}
    for n in g.nodes:
        layers.setdefault(depth[n], []).append(n)
    pos = {}
    for x, names in layers.items():
        for k, n in enumerate(names):
            pos[n] = (x, (len(names) - 1) / 2 - k)
    return pos


def draw_network(spec_or_compiled, path=None, passive=(), ax=None, title: str | None = None,
                 color: str = "#E03131", pos: dict | None = None, hide: tuple[str, ...] = ()):
    """Draw quantities as nodes and reads as edges; ``path`` (quantity names) is drawn thick in ``color``.

    Edges into a passive connection's regime input are dashed grey; previous-tick
    reads (``lag`` 1) and edges that skip a layer are drawn curved; labels sit under
    their nodes; ``hide`` drops nodes of these kinds (e.g. ``("sensed",)`` for a
    fig. 4-like picture of a large network). Returns the Axes.
    """
    spec: Spec = getattr(spec_or_compiled, "spec", spec_or_compiled)
    g = spec.graph()
    g.remove_nodes_from([n for n, d in list(g.nodes(data=True)) if d["kind"] in hide])
    pos = pos or layered_layout(g)
    if ax is None:
        _, ax = plt.subplots(figsize=(1.6 * (max(x for x, _ in pos.values()) + 2), 4.5))
    frozen = set()  # (regime input, reader) edges; a function with several outputs is named by any of them
    for item in passive:
        for q in spec.computed:
            names = q.outputs or (q.name,)
            for r in q.regime:
                if item in names or (not isinstance(item, str) and tuple(item) in [(n, r) for n in names]):
                    frozen.add((r, q.name))
    on_path = set(zip(path[:-1], path[1:])) if path else set()
    for kind, (fc, shape) in KIND_STYLE.items():
        nodes = [n for n, d in g.nodes(data=True) if d["kind"] == kind]
        nx.draw_networkx_nodes(g, pos, nodelist=nodes, node_color=fc, node_shape=shape, node_size=900,
                               edgecolors=["k" if n not in (path or ()) else color for n in nodes],
                               linewidths=[1.0 if n not in (path or ()) else 3.0 for n in nodes], ax=ax)
    for u, v, d in g.edges(data=True):
        style = "dashed" if (u, v) in frozen else ("solid" if not d.get("regime") else "dashdot")
        hl = (u, v) in on_path
        long = abs(pos[v][0] - pos[u][0]) > 1 and abs(pos[v][1] - pos[u][1]) < 1e-9  # would cross nodes
        nx.draw_networkx_edges(g, pos, edgelist=[(u, v)], ax=ax, width=3.0 if hl else 1.0,
                               edge_color=color if hl else ("#bbbbbb" if (u, v) in frozen else "#444444"),
                               style=style, arrowsize=14, node_size=900,
                               connectionstyle="arc3,rad=0.25" if d.get("lag") or long else "arc3,rad=0.0")
    for n, (x, y) in pos.items():
        if n in g:
            ax.annotate(n, (x, y), xytext=(0, -17), textcoords="offset points", ha="center", va="top",
                        fontsize=9, bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))
    ax.margins(x=0.08, y=0.22)  # room for the labels under the nodes and for the title
    ax.set_axis_off()
    if title:
        ax.set_title(title)
    return ax

"""Drawing an AICON network (paper fig. 3 style) with the winning path highlighted."""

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
    """Left-to-right layout: actions and sensors left, the goal right, by same-tick depth."""
    same = nx.DiGraph([(u, v) for u, v, d in g.edges(data=True) if d.get("lag", 0) == 0])
    same.add_nodes_from(g.nodes)
    depth = {n: 0 for n in g.nodes}
    for n in nx.topological_sort(same):
        for m in same.successors(n):
            depth[m] = max(depth[m], depth[n] + 1)
    goal = [n for n, d in g.nodes(data=True) if d["kind"] == "goal"]
    for n in goal:
        depth[n] = max(depth.values()) + 1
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
    reads (``lag`` 1) are drawn curved; ``hide`` drops nodes of these kinds (e.g.
    ``("sensed",)`` for a fig. 3-like picture of a large network). Returns the Axes.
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
        nx.draw_networkx_edges(g, pos, edgelist=[(u, v)], ax=ax, width=3.0 if hl else 1.0,
                               edge_color=color if hl else ("#bbbbbb" if (u, v) in frozen else "#444444"),
                               style=style, arrowsize=14, node_size=900,
                               connectionstyle="arc3,rad=0.25" if d.get("lag") else "arc3,rad=0.0")
    nx.draw_networkx_labels(g, pos, font_size=8, ax=ax)
    ax.set_axis_off()
    if title:
        ax.set_title(title)
    return ax

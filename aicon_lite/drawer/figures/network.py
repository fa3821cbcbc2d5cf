"""Fig. 4: the drawer network, drawn readably, with its sub-behaviours' paths in colour.

The network of :mod:`aicon_lite.drawer.aicon.network` reads eleven sensed inputs; drawn one
node each they would crowd the picture. As in the paper's fig. 4 they are grouped by
sensor (:data:`SENSOR_GROUPS`): ``z_ee`` (proprioception), ``z_hand`` (the hand's command,
its measured opening and the grasp evidence read from it), ``z_ft`` (contact evidence of
the wrist force-torque sensor) and ``z_rgb`` (the in-hand camera's detection). ``calib``
and ``target`` (the robot's calibration and the task's ``q*``, fixed per episode) are not
drawn. Node positions are fixed (:data:`LAYOUT`): hand on top, EE in the middle, the camera
below; the handle and the joint to the right, the goal last.

:func:`draw_drawer_network` draws one path in its behaviour's colour, or one representative
path per behaviour at once (nested bands where paths share an edge); :func:`draw_paths`
draws several paths, one panel each.
"""
from __future__ import annotations

import matplotlib.pyplot as plt
import networkx as nx

from ...core import Quantity, Spec
from ...core.draw import draw_network, layered_layout
from ...core.spec import Prev
from ..aicon import behaviours as B
from ..aicon import network as NW

#: drawn sensor node -> the network's sensed inputs it stands for
SENSOR_GROUPS = {
    "z_ee": ("z_ee",),
    "z_hand": ("z_hand", "z_open", "z_grip"),
    "z_ft": ("z_block",),
    "z_rgb": ("z_cam", "w_det", "z_end", "end_side"),
}
SENSOR_DOC = {"z_ee": "proprioception: TCP pose", "z_hand": "hand: command, finger opening, grasp evidence",
              "z_ft": "wrist force-torque: contact evidence", "z_rgb": "in-hand camera: the handle's detection"}
#: sensed inputs left out of the drawing (fixed per episode, read by many nodes)
HIDDEN = ("calib", "target")
#: node positions of the drawing (x to the right, y up; data units)
LAYOUT = {
    "z_hand": (0.0, 4.6), "a_hand": (0.0, 3.3), "z_ft": (0.0, 2.0), "a_ee": (0.0, 0.7), "z_ee": (0.0, -0.6),
    "z_rgb": (0.0, -2.6),
    "x_hand": (1.6, 3.2), "x_ee": (1.6, -0.6),
    "p_grasped": (3.3, 2.5), "w_grasp": (5.0, 3.6), "p_visible": (3.0, -1.6), "w_cam": (4.3, -2.6),
    "x_drawer": (5.1, 1.0), "Sigma_drawer": (6.3, -1.2),
    "x_kin": (7.5, 3.0), "Sigma_kin": (7.5, 1.5), "g": (9.0, 3.0),
}


def _group_of(name: str) -> str | None:
    """The drawn node of a sensed input (``None``: hidden); an ungrouped input is drawn as itself."""
    if name in HIDDEN:
        return None
    for group, members in SENSOR_GROUPS.items():
        if name in members:
            return group
    return name


def display_spec(net=None) -> Spec:
    """The network's declaration as drawn: sensed inputs grouped by sensor, ``calib`` and ``target`` left out.

    Only for drawing: the functions are kept, but the grouped inputs no longer match them.
    """
    spec = (NW.build() if net is None else net).spec
    sensed = {q.name for q in spec.of_kind("sensed")}
    groups: list[str] = []
    qs = []
    for q in spec.quantities:
        if q.kind == "sensed":
            g = _group_of(q.name)
            if g is not None and g not in groups:
                groups.append(g)
            continue
        inputs: list = []
        for i in q.inputs:
            name = i.name if isinstance(i, Prev) else i
            new = _group_of(name) if name in sensed else i
            if new is not None and new not in inputs:
                inputs.append(new)
        qs.append(q._replace(inputs=tuple(inputs)))
    sensors = [Quantity(g, "sensed", (), doc=SENSOR_DOC.get(g, "")) for g in groups]
    return Spec(tuple(sensors + qs))


def layout(spec: Spec) -> dict:
    """:data:`LAYOUT` for the drawn nodes; the generic layered layout if a node is missing from it."""
    names = [q.name for q in spec.quantities]
    if all(n in LAYOUT for n in names):
        return {n: LAYOUT[n] for n in names}
    return layered_layout(spec.graph())


def _edge_style(g: nx.DiGraph, pos: dict, u: str, v: str) -> str:
    """The connection style :func:`aicon_lite.core.draw.draw_network` gives the edge (overlays must match it)."""
    lag = g.edges[u, v].get("lag", 0)
    long = abs(pos[v][0] - pos[u][0]) > 1 and abs(pos[v][1] - pos[u][1]) < 1e-9
    return "arc3,rad=0.25" if lag or long else "arc3,rad=0.0"


def _overlay(ax, g: nx.DiGraph, pos: dict, quantities, color: str, width: float) -> None:
    edges = [(u, v) for u, v in zip(quantities[:-1], quantities[1:]) if g.has_edge(u, v)]
    for u, v in edges:
        nx.draw_networkx_edges(g, pos, edgelist=[(u, v)], ax=ax, width=width, edge_color=color,
                               arrows=True, arrowstyle="-", node_size=900, connectionstyle=_edge_style(g, pos, u, v))


#: the smallest axes (inches) in which the drawing stays readable (nodes have a fixed size in points)
PANEL_SIZE = (10.0, 6.0)


def draw_paths(paths, net=None, titles=None, ncols: int = 2, passive=()):
    """One panel per path index (``-1``: the sum ablation, drawn without a path), each :data:`PANEL_SIZE`; the figure."""
    paths = list(paths)
    if not paths:
        raise ValueError("draw_paths needs at least one path")
    titles = list(titles) if titles is not None else [None] * len(paths)
    if len(titles) != len(paths):
        raise ValueError(f"{len(titles)} titles for {len(paths)} paths")
    net = NW.build() if net is None else net
    ncols = max(1, min(ncols, len(paths)))
    nrows = -(-len(paths) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(PANEL_SIZE[0] * ncols, PANEL_SIZE[1] * nrows), squeeze=False)
    for ax, p, t in zip(axes.ravel(), paths, titles):
        if p is None or p < 0:
            draw_drawer_network(net=net, ax=ax, title=t or "sum of all paths", passive=passive, legend=False,
                                overlay=False)
        else:
            draw_drawer_network(path=p, net=net, ax=ax, title=t, passive=passive)
    for ax in axes.ravel()[len(paths):]:
        ax.set_axis_off()
    fig.tight_layout()
    return fig


def draw_drawer_network(path: int | None = None, net=None, passive=(), ax=None, title: str | None = None,
                        legend: bool = True, overlay: bool = True):
    """Fig. 4: the drawer network with ``path`` (an index of ``net.paths``) drawn thick in its behaviour's colour.

    ``path=None``: one representative path per behaviour (:func:`~aicon_lite.drawer.aicon.behaviours.representative_paths`),
    each a band of its colour, the bands nested where paths share an edge (``overlay=False``:
    none). ``passive``: interconnections drawn passive (their regime edges dashed grey).
    Below :data:`PANEL_SIZE` nodes crowd each other. Returns the Axes.
    """
    net = NW.build() if net is None else net
    spec = display_spec(net)
    pos = layout(spec)
    if ax is None:
        _, ax = plt.subplots(figsize=(13, 6.5))
    if path is not None:
        if not 0 <= int(path) < len(net.paths):
            raise ValueError(f"path must be an index in [0, {len(net.paths)}), got {path}")
        p = net.paths[int(path)]
        b = B.behaviour(p)
        draw_network(spec, path=list(p.quantities), passive=passive, ax=ax, pos=pos, color=B.BEHAVIOUR_COLORS[b],
                     title=title if title is not None else f"{b}: {p.label()}")
        return ax
    draw_network(spec, passive=passive, ax=ax, pos=pos, title=title)
    if not overlay:
        return ax
    g = spec.graph()
    reps = B.representative_paths(net)
    for k, (b, idx) in enumerate(reps.items()):  # widest first: every colour stays visible where paths overlap
        _overlay(ax, g, pos, net.paths[idx].quantities, B.BEHAVIOUR_COLORS[b], 2.5 + 2.6 * (len(reps) - 1 - k))
        ax.plot([], [], color=B.BEHAVIOUR_COLORS[b], lw=3, label=f"{b}: path {idx}")
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False,
                  title="sub-behaviour (one path each)", title_fontsize=8)
    return ax

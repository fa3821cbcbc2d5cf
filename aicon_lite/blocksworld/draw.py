"""Matplotlib drawings of Blocks World states and plans (for notebooks).

Functions return the Figure / Axes they drew on and never call
``plt.show()``, so notebooks decide how to display them.  A block keeps its
colour across the frames of a plan strip: when every label names a colour
(``"R"``, ``"G"``, ``"B"``, ... as in the paper's fig. 2, where the letter is
the colour), the block is drawn in that colour; otherwise the colour comes from
the block index (a qualitative colour map).
"""
from __future__ import annotations

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from .state import FREE, apply_move, towers

__all__ = ["LETTER_COLORS", "block_color", "colors_for", "draw_state", "draw_problem", "draw_plan"]

#: Block labels that name a colour (the paper's fig. 2 letters) and the colour drawn for them.
LETTER_COLORS = {
    "R": "#e03131",   # red
    "G": "#2f9e44",   # green
    "B": "#1c7ed6",   # blue
    "O": "#fd7e14",   # orange
    "Or": "#c2410c",  # orange-red (a second orange block, darker)
    "C": "#22b8cf",   # cyan
    "M": "#d61fc4",   # magenta
    "T": "#0b7285",   # teal
    "Y": "#fcc419",   # yellow
    "P": "#7048e8",   # purple
    "K": "#343a40",   # black
    "W": "#f8f9fa",   # white
}


def block_color(b: int, n: int, label: str | None = None):
    """Colour of block ``b``: ``LETTER_COLORS[label]`` if given and known, else by index
    (tab20 for <= 20 blocks, a hue wheel beyond)."""
    if label is not None and str(label) in LETTER_COLORS:
        return LETTER_COLORS[str(label)]
    cmap = plt.get_cmap("tab20") if n <= 20 else plt.get_cmap("hsv")
    return cmap(b % 20) if n <= 20 else cmap(b / max(n, 1))


def colors_for(labels, n: int) -> list:
    """One colour per block: by label if *every* label names a colour, else by index.

    (Mixing the two would let an unnamed block share a named block's colour, e.g.
    block 0 of tab20 and ``"B"`` are both blue.)
    """
    named = labels is not None and all(str(lab) in LETTER_COLORS for lab in list(labels)[:n])
    return [block_color(b, n, labels[b] if named else None) for b in range(n)]


def _text_color(color) -> str:
    """Black or white, whichever reads better on ``color`` (relative luminance)."""
    r, g, b = matplotlib.colors.to_rgb(color)
    return "black" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.45 else "white"


def draw_state(under, ax=None, title: str | None = None, labels=None,
               highlight=None, max_height: int | None = None,
               max_width: int | None = None):
    """Draw a state as towers of labelled squares on a table line.

    ``labels`` maps block index to text (default: the index); ``highlight``
    is a set of blocks drawn with a thick black edge (e.g. the block a move
    just relocated).  ``max_height`` / ``max_width`` fix the axes extent in
    blocks so that several panels share one scale.  Returns the Axes.
    """
    u = np.asarray(under)
    n = u.shape[0]
    if ax is None:
        _, ax = plt.subplots(figsize=(max(2.0, 0.6 * max(1, int(np.sum(u == -1)))), 2.5))
    tws = towers(u)
    hmax = max_height or max((len(t) for t in tws), default=1)
    highlight = set(highlight or ())
    colors = colors_for(labels, n)
    for x, t in enumerate(tws):
        for y, b in enumerate(t):
            ax.add_patch(Rectangle((x + 0.05, y), 0.9, 0.95, facecolor=colors[b],
                                   edgecolor="black", linewidth=2.5 if b in highlight else 0.5))
            txt = str(b) if labels is None else str(labels[b])
            ax.text(x + 0.5, y + 0.47, txt, ha="center", va="center", fontsize=8, color=_text_color(colors[b]),
                    fontweight="bold")
    ax.plot([-0.2, len(tws) + 0.2], [0, 0], color="saddlebrown", linewidth=3)
    ax.set_xlim(-0.3, max(max_width or 0, len(tws), 1) + 0.3)
    ax.set_ylim(-0.3, hmax + 0.3)
    ax.set_aspect("equal")
    ax.axis("off")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def _goal_as_state(goal) -> np.ndarray:
    """Goal chains drawn as towers; don't-care supports drawn on the table."""
    g = np.asarray(goal).copy()
    g[g == FREE] = -1
    return g


def draw_problem(initial, goal, fig=None, labels=None):
    """Initial state and goal side by side; returns ``(fig, (ax0, ax1))``.

    For a partial goal, don't-care supports are drawn on the table and the
    panel title says so.
    """
    if fig is None:
        fig = plt.figure(figsize=(8, 3))
    ax0, ax1 = fig.subplots(1, 2)
    partial = bool(np.any(np.asarray(goal) == FREE))
    draw_state(initial, ax0, "initial", labels)
    draw_state(_goal_as_state(goal), ax1, "goal (partial)" if partial else "goal", labels)
    return fig, (ax0, ax1)


def draw_plan(initial, plan, goal=None, max_frames: int = 12, labels=None):
    """A strip of states along ``plan`` (moved block highlighted).

    Long plans are subsampled to ``max_frames`` states (first and last
    always shown).  With ``goal`` given, it is appended as a last panel.
    Returns the Figure.
    """
    states = [np.asarray(initial)]
    moved = [None]
    for mv in plan:
        states.append(apply_move(states[-1], mv))
        moved.append(int(mv[0]))
    idx = list(range(len(states)))
    if len(idx) > max_frames:
        idx = sorted(set(np.linspace(0, len(states) - 1, max_frames).round().astype(int)))
    extra = 1 if goal is not None else 0
    hmax = max(max(len(t) for t in towers(s)) for s in states)
    if goal is not None:
        hmax = max(hmax, max(len(t) for t in towers(_goal_as_state(goal))))
    wmax = max(len(towers(s)) for s in states)
    if goal is not None:
        wmax = max(wmax, len(towers(_goal_as_state(goal))))
    fig, axes = plt.subplots(1, len(idx) + extra,
                             figsize=(0.25 * wmax * (len(idx) + extra) + 1, 0.25 * hmax + 1),
                             squeeze=False)
    for ax, i in zip(axes[0], idx):
        mv = plan[i - 1] if i > 0 else None
        title = "start" if mv is None else f"{i}: {mv[0]}\u2192{'table' if mv[1] == -1 else mv[1]}"
        draw_state(states[i], ax, title, labels, {moved[i]} if moved[i] is not None else None, hmax, wmax)
    if goal is not None:
        draw_state(_goal_as_state(goal), axes[0][-1], "goal", labels, max_height=hmax,
                   max_width=wmax)
    fig.tight_layout()
    return fig

"""One drawer run log over time: which path was steepest, and what the estimators believed (paper §V-B).

:func:`plot_run` stacks four rows: the winning path's behaviour per tick (eq. 4), the
true opening ``q`` against its estimate (the target band shaded), ``trace Sigma_drawer``
(the handle's uncertainty) and the two likelihoods that switch the paths,
``p_visible`` and ``p_grasped`` (shaded: the hand truly holds the handle, a disturbance
is on; ground truth, for the reader only).
"""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..aicon import behaviours as B
from ..runlog import SUCCESS_TOL


def _has(log, key: str) -> bool:
    return bool(log.ticks) and key in log.ticks[0]


def plot_path_timeline(log, ax, rows: str = "behaviour", net=None):
    """Steepest path per tick: one row per behaviour (``rows="behaviour"``) or per path that won (``"path"``)."""
    if rows not in ("behaviour", "path"):
        raise ValueError(f"rows must be 'behaviour' or 'path', got {rows!r}")
    t = log.column("t")
    beh = B.tick_behaviours(log, net)
    if rows == "path":
        ps = np.array([-1 if x.get("path") is None else int(x["path"]) for x in log.ticks], int)
        used = sorted(set(ps.tolist()))
        names = [("sum of all paths" if p < 0 else f"{p}: {log.path_labels[p]}") for p in used]
        ax.scatter(t, [used.index(p) for p in ps], s=6, c=[B.BEHAVIOUR_COLORS.get(b, "k") for b in beh])
        ax.set_yticks(range(len(used)), names, fontsize=6)
        ax.set_ylim(-0.5, len(used) - 0.5)
    else:
        order = [b for b in (*B.BEHAVIOURS, "sum") if b in beh]
        for b in order:
            m = np.array([x == b for x in beh])
            ax.scatter(t[m], np.full(m.sum(), order.index(b)), s=6, c=B.BEHAVIOUR_COLORS[b])
        ax.set_yticks(range(len(order)), order, fontsize=8)
        ax.set_ylim(-0.5, len(order) - 0.5)
    ax.set_title("steepest path (eq. 4) per tick", fontsize=9)
    return ax


def _shade(ax, log, key: str, color: str, label: str) -> None:
    t = log.column("t")
    v = np.array([bool(x.get(key)) for x in log.ticks])
    if v.any():
        ax.fill_between(t, 0, 1, where=v, transform=ax.get_xaxis_transform(), color=color, alpha=0.12,
                        step="mid", label=label)


def plot_run(log, axes=None, title: str | None = None, rows: str = "behaviour", net=None):
    """The four rows of the module docstring for one run log; returns the figure."""
    if not log.ticks:
        raise ValueError("plot_run: the run log has no ticks")
    if axes is None:
        fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharex=True, gridspec_kw={"height_ratios": [1.3, 1.2, 1, 1]})
    fig = axes[0].figure
    t = log.column("t")
    plot_path_timeline(log, axes[0], rows=rows, net=net)
    ax = axes[1]
    target = log.meta.get("target", 0.20)
    ax.plot(t, log.column("true_q"), "k", lw=2, label="true q (truth)")
    if _has(log, "q_est"):
        ax.plot(t, log.column("q_est"), "C1--", label="q estimate")
    ax.axhspan(target - SUCCESS_TOL, target + SUCCESS_TOL, color="g", alpha=0.12, label="success band")
    ax.set_ylabel("q (m)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    ax = axes[2]
    if _has(log, "tr_sigma_drawer"):
        ax.semilogy(t, log.column("tr_sigma_drawer"), "C4")
    ax.set_ylabel("trace Σ_drawer (m²)")
    ax = axes[3]
    if _has(log, "p_visible"):
        ax.plot(t, log.column("p_visible"), color=B.BEHAVIOUR_COLORS["visibility"], label="p_visible")
        ax.plot(t, log.column("p_grasped"), color=B.BEHAVIOUR_COLORS["approach"], label="p_grasped")
    _shade(ax, log, "grasped", "C0", "truly grasped")
    _shade(ax, log, "disturbance", "k", "disturbance")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    axes[0].set_title(title if title is not None else B.describe_run(log, net), fontsize=9)
    fig.tight_layout()
    return fig

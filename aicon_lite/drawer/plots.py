"""Plots of evaluation results: fig. 5c/5d (success and time per condition and controller) and
fig. 6 (the AICON ablations: success, EE jerk, action jerk).

Every success bar carries its 95 % Wilson interval (:func:`wilson_bars`, the one helper
for it); a success rate of 0 is drawn as a line at 0, so that an empty cell and a failed
one look different. Every controller has one colour (:func:`controller_color`) in every
figure. matplotlib's backend is the caller's choice (the CLI, a notebook).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .summary import mean_metric, wilson

#: one colour per controller, in every results figure
CONTROLLER_COLORS = {"aicon": "#1971C2", "aicon-sum": "#F08C00", "aicon-reduced": "#AE3EC9",
                     "aicon-plain": "#74C0FC", "aicon-sum-plain": "#FFC078", "state-space": "#868E96",
                     "belief-space": "#2F9E44"}
_MORE = ("#E03131", "#0CA678", "#F783AC", "#495057")


def controller_color(name: str) -> str:
    """The colour of a controller: :data:`CONTROLLER_COLORS`, else one of a few more, fixed per name."""
    if name in CONTROLLER_COLORS:
        return CONTROLLER_COLORS[name]
    return _MORE[sum(map(ord, name)) % len(_MORE)]


def _groups(rows) -> dict:
    g: dict = {}
    for r in rows:
        g.setdefault(r["condition"], {}).setdefault(r["controller"], []).append(r)
    return g


def wilson_bars(ax, conds, ctrls, groups, w: float) -> None:
    """Grouped success-rate bars (one per controller in each condition) with 95 % Wilson error bars."""
    for i, c in enumerate(ctrls):
        ks = [sum(x["success"] for x in groups[cd].get(c, [])) for cd in conds]
        ns = [len(groups[cd].get(c, [])) for cd in conds]
        p = np.array([k / n if n else np.nan for k, n in zip(ks, ns)])
        ci = np.array([wilson(k, n) if n else (np.nan, np.nan) for k, n in zip(ks, ns)])
        err = np.vstack([p - ci[:, 0], ci[:, 1] - p])
        x = np.arange(len(conds)) + i * w
        ax.bar(x, p, w, yerr=err, label=c, capsize=2, color=controller_color(c))
        zero = (np.array(ks) == 0) & (np.array(ns) > 0)
        ax.hlines(np.zeros(zero.sum()), x[zero] - 0.45 * w, x[zero] + 0.45 * w, colors=controller_color(c), lw=3)


def metric_bars(ax, conds, ctrls, groups, w: float, key: str, successes_only: bool = False) -> None:
    """Grouped bars of a per-trial metric's mean (:func:`~aicon_lite.drawer.summary.mean_metric`)."""
    for i, c in enumerate(ctrls):
        vals = []
        for cd in conds:
            rs = [x for x in groups[cd].get(c, []) if x["success"] or not successes_only]
            vals.append(mean_metric(rs, key))
        ax.bar(np.arange(len(conds)) + i * w, vals, w, label=c, color=controller_color(c))


def _label_bars(axes, conds, w, ylabels) -> None:
    """Condition tick labels under grouped bars of width ``w``, y labels, the legend right of the last axes."""
    for ax, yl in zip(axes, ylabels):
        ax.set_xticks(np.arange(len(conds)) + 0.4 - w / 2)
        ax.set_xticklabels(conds, rotation=20)
        ax.set_ylabel(yl)
    axes[-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)


def plot_results(rows, out: Path) -> None:
    """Write ``fig5cd.png`` (every controller) and, if AICON variants ran, ``fig6.png`` into ``out``."""
    out = Path(out)
    groups = _groups(rows)
    conds = sorted(groups)
    ctrls = sorted({r["controller"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    w = 0.8 / max(1, len(ctrls))
    wilson_bars(axes[0], conds, ctrls, groups, w)
    metric_bars(axes[1], conds, ctrls, groups, w, "t_end", successes_only=True)
    _label_bars(axes, conds, w, ["success rate (95% Wilson CI)", "time to success (s)"])
    axes[0].set_title("fig. 5c: success per condition")
    axes[1].set_title("fig. 5d: time to open")
    fig.tight_layout()
    fig.savefig(out / "fig5cd.png", dpi=110)
    plt.close(fig)
    av = [c for c in ctrls if c.startswith("aicon")]
    if av:
        fig, axes = plt.subplots(1, 3, figsize=(16, 4))
        w = 0.8 / len(av)
        wilson_bars(axes[0], conds, av, groups, w)
        for ax, key in zip(axes[1:], ("jerk_rms", "jerk_action")):
            metric_bars(ax, conds, av, groups, w, key)
        _label_bars(axes, conds, w, ["success rate (95% Wilson CI)", "EE jerk rms (m/s^3)",
                                     "action jerk rms (caps/s^2)"])
        axes[0].set_title("fig. 6: ablations")
        fig.tight_layout()
        fig.savefig(out / "fig6.png", dpi=110)
        plt.close(fig)

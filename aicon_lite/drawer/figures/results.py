"""Results of an evaluation as a notebook shows them (paper §V-C/D, figs. 5c/5d and 6).

``rows`` are the per-trial summaries of :func:`aicon_lite.drawer.evaluate.evaluate` (or a
committed ``results.json``). :func:`plot_success` draws success rates with their 95 %
Wilson intervals by :func:`aicon_lite.drawer.plots.wilson_bars` (the one helper for them:
0 % drawn as a line at 0), :func:`plot_metric` the mean of a per-trial metric with the
trials as dots; both in the controllers' fixed colours
(:func:`aicon_lite.drawer.plots.controller_color`) and with the legend outside the bars.
:func:`run_evaluation` runs an evaluation from a notebook, :func:`load_results` reads a finished one.
"""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..evaluate import evaluate
from ..plots import controller_color, wilson_bars


def load_results(path) -> list[dict]:
    """Rows of a finished evaluation (its ``results.json``, or the folder that holds it)."""
    p = Path(path)
    f = p / "results.json" if p.is_dir() else p
    if not f.exists():
        raise FileNotFoundError(f"{f}: no results.json there (run an evaluation with --out {p})")
    return json.loads(f.read_text())


def run_evaluation(controllers, conditions, trials: int, seed: int = 0, out=None, workers: int | None = None,
                   log_every: int = 5):
    """:func:`~aicon_lite.drawer.evaluate.evaluate` for a notebook: quietly (no progress bar, no table),
    into a temporary folder unless ``out`` is given. Returns ``(rows, out_dir)``."""
    out = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="aicon_eval_"))
    rows = evaluate(list(controllers), list(conditions), trials, seed, out, workers, log_every, quiet=True)
    return rows, out


def success_counts(rows) -> dict[tuple[str, str], tuple[int, int]]:
    """(controller, condition) -> (successes, trials)."""
    out: dict = {}
    for r in rows:
        k, n = out.get((r["controller"], r["condition"]), (0, 0))
        out[(r["controller"], r["condition"])] = (k + bool(r["success"]), n + 1)
    return out


def _cells(rows, conditions, controllers):
    conds = list(conditions or dict.fromkeys(r["condition"] for r in rows))
    ctrls = list(controllers or dict.fromkeys(r["controller"] for r in rows))
    if not conds or not ctrls:
        raise ValueError("no rows to plot (no conditions or no controllers)")
    groups = {cd: {c: [r for r in rows if r["controller"] == c and r["condition"] == cd] for c in ctrls}
              for cd in conds}
    return conds, ctrls, groups, 0.8 / len(ctrls)


def _axes(ax, conds):
    if ax is None:
        _, ax = plt.subplots(figsize=(2.6 + 1.6 * len(conds), 3.4))
    return ax


def _finish(ax, conds, w, ylabel, title, legend) -> None:
    ax.set_xticks(np.arange(len(conds)) + 0.4 - w / 2, conds, rotation=15, fontsize=8)
    ax.set_ylabel(ylabel)
    if legend:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    if title:
        ax.set_title(title, fontsize=9)


def plot_success(rows, ax=None, conditions=None, controllers=None, title: str = "", legend: bool = True):
    """Success rate per condition and controller with 95 % Wilson intervals, the counts ``k/n`` above the bars."""
    conds, ctrls, groups, w = _cells(rows, conditions, controllers)
    ax = _axes(ax, conds)
    wilson_bars(ax, conds, ctrls, groups, w)
    for i, c in enumerate(ctrls):
        for j, cd in enumerate(conds):
            rs = groups[cd][c]
            if rs:
                ax.text(j + i * w, 1.02, f"{sum(bool(r['success']) for r in rs)}/{len(rs)}", ha="center",
                        va="bottom", fontsize=6, rotation=90 if len(ctrls) > 2 else 0)
    ax.set_ylim(0, 1.25)
    ax.set_yticks(np.linspace(0, 1, 6))
    _finish(ax, conds, w, "success rate (95% Wilson CI)", title, legend)
    return ax


def plot_metric(rows, key: str, ax=None, conditions=None, controllers=None, ylabel: str | None = None,
                title: str = "", only_success: bool = False, legend: bool = True):
    """Mean of a per-trial metric (``t_end``, ``path_length``, ``jerk_rms``, ...) per condition and controller,
    the trials as dots (``only_success``: successful trials only)."""
    conds, ctrls, groups, w = _cells(rows, conditions, controllers)
    ax = _axes(ax, conds)
    for i, c in enumerate(ctrls):
        xs = np.arange(len(conds)) + i * w
        vals = [[r.get(key) for r in groups[cd][c] if (r["success"] or not only_success) and r.get(key) is not None]
                for cd in conds]
        means = [float(np.mean(v)) if v else np.nan for v in vals]
        ax.bar(xs, means, w, alpha=0.75, label=c, color=controller_color(c))
        for x, v in zip(xs, vals):
            ax.plot(np.full(len(v), x), v, "k.", ms=3)
    top = ax.get_ylim()[1]
    ax.set_ylim(0, top * 1.05 if np.isfinite(top) and top > 0 else 1.0)
    _finish(ax, conds, w, ylabel or key, title, legend)
    return ax

"""Statistics of evaluation results: Wilson intervals and the summary table (paper §V-C).

``rows`` are the per-trial summaries that :func:`aicon_lite.drawer.evaluate.evaluate`
returns (one dict per trial: controller, condition, seed, success, reason, time, motion
metrics). A success rate over N trials comes with its 95 % Wilson score interval, which
stays inside [0, 1] and is honest at 0 and N successes, where the normal approximation
collapses to a point.
"""
from __future__ import annotations

import math

import numpy as np


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # clamped to contain p: at k = n (or 0) rounding can put the bound a hair inside p
    return (max(0.0, min(p, c - h)), min(1.0, max(p, c + h)))


def mean_metric(rows, key: str) -> float:
    """Mean of a per-trial metric over the rows that have it (None and NaN left out); NaN if none."""
    x = [r[key] for r in rows if r.get(key) is not None and np.isfinite(r[key])]
    return float(np.mean(x)) if x else float("nan")


def cell(rows, key: str, fmt: str) -> str:
    """:func:`mean_metric`, formatted; '-' if no row has the metric."""
    m = mean_metric(rows, key)
    return fmt.format(m) if np.isfinite(m) else "-"


def summary_table(rows) -> str:
    """Markdown table per (controller, condition): N, success with its Wilson interval, time, path
    length and the jerk metrics (:func:`aicon_lite.drawer.runlog.motion_metrics`); failures listed below."""
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["controller"], r["condition"]), []).append(r)
    # the alignment of steepest and sum is a column only where a controller logged it
    align = any("align_sum_below_0.9" in r for r in rows)
    head = ["controller", "condition", "N", "success", "95% CI (Wilson)", "mean time s", "path m", "jerk rms",
            "jerk² at hand starts/stops", "jerk² at path switches", "jerk rms off hand starts/stops",
            "rotation jerk rms", "hand jerk rms", "action jerk rms (caps/s²)"] + \
        (["cos(steepest, sum) < 0.9"] if align else [])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for (c, cond), rs in sorted(groups.items()):
        k = sum(r["success"] for r in rs)
        lo, hi = wilson(k, len(rs))
        t = np.mean([r["t_end"] for r in rs])
        pl = np.mean([r.get("path_length", np.nan) for r in rs])
        j = np.mean([r.get("jerk_rms", np.nan) for r in rs])
        jh = cell(rs, "jerk_share_hand", "{:.0%}")
        jp, jr = cell(rs, "jerk_share_path", "{:.0%}"), cell(rs, "jerk_rms_off_hand", "{:.2f}")
        jw, jg, ja = (cell(rs, key, "{:.1f}") for key in ("jerk_rms_ang", "jerk_rms_hand", "jerk_action"))
        al = cell(rs, "align_sum_below_0.9", "{:.1%} of ticks")
        lines.append(f"| {c} | {cond} | {len(rs)} | {k / len(rs):.0%} | [{lo:.2f}, {hi:.2f}] | {t:.1f} | {pl:.2f} "
                     f"| {j:.2f} | {jh} | {jp} | {jr} | {jw} | {jg} | {ja} |" + (f" {al} |" if align else ""))
    lines += perception_lines(groups)
    fails = [r for r in rows if not r["success"]]
    if fails:
        lines.append("")
        lines.append("Failures:")
        for r in fails:
            lines.append(f"- {r['controller']} / {r['condition']} / seed {r['seed']}: {r['reason']}")
    return "\n".join(lines)


def _median(xs) -> float:
    """Median over the defined values (NaN where none is: a share with no pre-grasp tick, no grasp)."""
    a = np.asarray(xs, float)
    a = a[~np.isnan(a)]
    return float(np.median(a)) if a.size else float("nan")


def perception_lines(groups: dict) -> list[str]:
    """A second table, for the (controller, condition) cells whose rows carry the pre-grasp
    metrics of :func:`aicon_lite.drawer.aicon.behaviours.perception_row`: in how many trials a
    view-change path won before the first grasp, and medians of its share of those ticks, of the
    triangulation baseline and of the fall of ``tr Sigma_drawer`` by the grasp."""
    cells = {key: rs for key, rs in sorted(groups.items()) if any("ip_baseline_deg" in r for r in rs)}
    if not cells:
        return []
    out = ["", "Before the first grasp (`behaviours.perception_metrics` of each trial's log):", "",
           "| controller | condition | view change won | median share of pre-grasp ticks | median baseline ° "
           "| median tr Σ fall |", "|---|---|---|---|---|---|"]
    for (c, cond), rs in cells.items():
        rs = [r for r in rs if "ip_baseline_deg" in r]
        vc = np.array([r["ip_view_change_share"] for r in rs], float)
        med = {k: _median([r[k] for r in rs]) for k in ("ip_baseline_deg", "ip_trace_fall")}
        won = int(np.sum(vc > 0))
        out.append(f"| {c} | {cond} | {won}/{len(rs)} trials | {_median(vc):.0%} | {med['ip_baseline_deg']:.0f} "
                   f"| {med['ip_trace_fall']:.1f}x |")
    return out


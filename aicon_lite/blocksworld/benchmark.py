"""The Blocks World benchmark (paper §IV-C, fig. 2c): AICON vs US, GN1 and optimal on the paper set.

Runs the naive and the interconnected goal at several seeds (each a single
compiled batch), plus US, GN1 and the exact optimum, validates every plan
independently, and writes ``table.md``, ``results.json`` and ``fig2c.png``
(plan length against optimal length).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from .. import DATA_DIR, fast_mode
from .problems import read_problems


def load_set(name: str = "paper_set") -> list[dict]:
    return read_problems(DATA_DIR / "blocksworld" / f"{name}.json")


def evaluate(problems: list[dict], seeds=(0, 1, 2)) -> dict:
    """Plan lengths per method (None = not solved) and reasons, all plans validated."""
    from .baselines import gn1_plan, us_plan
    from .optimal import optimal_length
    from .solver import solve_batch
    from .validate import validate_plan

    pairs = [(p["initial"], p["goal"]) for p in problems]
    out = {"id": [p["id"] for p in problems], "n": [len(p["initial"]) for p in problems],
           "optimal": [optimal_length(u, g) for u, g in pairs], "timing_s": {}}
    for name, fn in (("US", us_plan), ("GN1", gn1_plan)):
        t0 = time.perf_counter()
        plans = [fn(u, g) for u, g in pairs]
        out["timing_s"][name] = time.perf_counter() - t0
        for (u, g), plan in zip(pairs, plans):
            ok, why = validate_plan(u, g, plan)
            assert ok, f"{name} produced an invalid plan: {why}"
        out[name] = [len(pl) for pl in plans]
    for goal in ("interconnected", "naive"):
        for seed in seeds:
            key = f"{goal}/seed{seed}"
            t0 = time.perf_counter()
            res = solve_batch(pairs, goal_kind=goal, seed=seed)
            out["timing_s"][key] = time.perf_counter() - t0
            lengths, reasons = [], []
            for (u, g), (plan, reason) in zip(pairs, res):
                if plan is not None:
                    ok, why = validate_plan(u, g, plan)
                    if not ok:
                        plan, reason = None, f"invalid plan: {why}"
                lengths.append(None if plan is None else len(plan))
                reasons.append(reason)
            out[key], out[key + "/reasons"] = lengths, reasons
    return out


def summary_rows(res: dict) -> list[tuple[str, float, float, str]]:
    """(method, solved fraction, mean length / optimal over solved, note) per method."""
    opt = np.asarray(res["optimal"], float)
    rows = []
    for key in [k for k in res if k in ("US", "GN1") or (k.count("/") == 1 and k != "timing_s")]:
        L = res[key]
        ok = np.array([x is not None for x in L])
        ratio = np.mean([x / max(o, 1) for x, o in zip(L, opt) if x is not None]) if ok.any() else float("nan")
        rows.append((key, ok.mean(), ratio, ""))
    return rows


def plot_fig2c(res: dict, path: Path):
    import matplotlib.pyplot as plt

    opt = np.asarray(res["optimal"])
    fig, ax = plt.subplots(figsize=(5.5, 5))
    for key, style in (("US", dict(marker="s", color="#a3b4a2")), ("GN1", dict(marker="^", color="#4281a4")),
                       ("naive/seed0", dict(marker="x", color="#f5b800")),
                       ("interconnected/seed0", dict(marker="o", color="#E03131", mfc="none"))):
        L = res.get(key)
        if L is None:
            continue
        pts = [(o, x) for o, x in zip(opt, L) if x is not None]
        if pts:
            o, x = np.array(pts).T
            ax.plot(o, x, ls="none", alpha=0.7, label=key.replace("/seed0", ""), **style)
    m = max(opt.max(), 1)
    ax.plot([0, m], [0, m], "k--", lw=1, label="optimal")
    ax.set_xlabel("optimal plan length")
    ax.set_ylabel("plan length")
    ax.set_title("Blocks World: plan length vs optimal (fig. 2c)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def run_benchmark(out: Path, seeds: int = 3, set_name: str = "paper_set") -> dict:
    out.mkdir(parents=True, exist_ok=True)
    problems = load_set(set_name)
    if fast_mode():
        problems = problems[:20]
    res = evaluate(problems, seeds=tuple(range(seeds)))
    (out / "results.json").write_text(json.dumps(res))
    lines = ["| method | solved | mean length / optimal |", "|---|---|---|"]
    for key, solved, ratio, _ in summary_rows(res):
        lines.append(f"| {key} | {100 * solved:.1f}% | {ratio:.4f} |")
    lines.append("")
    lines.append(f"{len(problems)} problems, {min(res['n'])}-{max(res['n'])} blocks; wall times (s): "
                 + ", ".join(f"{k} {v:.2f}" for k, v in res["timing_s"].items()))
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot_fig2c(res, out / "fig2c.png")
    print(f"wrote {out / 'table.md'}, {out / 'results.json'}, {out / 'fig2c.png'}")
    return res

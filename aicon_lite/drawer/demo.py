"""Drawer AICON demo (``python -m aicon_lite demo`` calls :func:`demo`).

One short AICON episode in the MuJoCo drawer world, writes

* ``drawer_aicon.mp4``: the overview camera next to the in-hand camera, captioned with the steepest
  path's sub-behaviour (every 3rd tick,
  every 6th in fast mode);
* ``drawer_network.png``: the fig. 4 network with the path that won most often in the
  episode drawn thick (and a second panel with the path that won last);

and prints the path timeline (which steepest path won, from when to when) and success.
"""
from __future__ import annotations

import time
from pathlib import Path


def timeline(log, min_ticks: int = 3) -> list[tuple[float, float, str]]:
    """(t_start, t_end, winning path label) segments; runs shorter than ``min_ticks`` merged away."""
    segs: list = []
    for t in log.ticks:
        p = int(t["path"]) if t.get("path") is not None else -1
        lab = log.path_labels[p] if 0 <= p < len(log.path_labels) else "sum of all paths"
        if segs and segs[-1][2] == lab:
            segs[-1][1] = t["t"]
        else:
            segs.append([t["t"], t["t"], lab])
    out: list = []
    for s in segs:
        n = round((s[1] - s[0]) / 0.04) + 1
        if out and (n < min_ticks or out[-1][2] == s[2]):
            out[-1][1] = s[1]
        else:
            out.append(list(s))
    return [tuple(s) for s in out]


def demo(out_dir: Path, condition: str = "nominal", seed: int = 0, time_limit: float = 20.0) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from .. import fast_mode
    from ..core.draw import draw_network
    from .aicon.network import build
    from .experiments import condition as get_condition, run_episode

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sc, target = get_condition(condition)
    t0 = time.perf_counter()
    log = run_episode("aicon", sc, seed, video=str(out / "drawer_aicon.mp4"), time_limit=time_limit,
                      target=target, render_every=6 if fast_mode() else 3)
    wall = time.perf_counter() - t0
    c = build()
    paths = [int(t["path"]) for t in log.ticks if t.get("path") is not None and t["path"] >= 0]
    counts = np.bincount(paths, minlength=len(c.paths)) if paths else np.zeros(len(c.paths), int)

    def names(i):
        seq = [n for n, _ in c.paths[i].nodes]
        return [n for k, n in enumerate(seq) if k == 0 or seq[k - 1] != n]

    fig, axes = plt.subplots(1, 2, figsize=(22, 5))
    best = int(np.argmax(counts))
    draw_network(c, path=names(best), ax=axes[0], title=f"most frequent steepest path ({counts[best]} ticks): "
                 f"{c.path_labels()[best]}")
    if paths:
        draw_network(c, path=names(paths[-1]), ax=axes[1], color="#1971C2",
                     title=f"steepest path at the end: {c.path_labels()[paths[-1]]}")
    fig.tight_layout()
    fig.savefig(out / "drawer_network.png", dpi=90)
    plt.close(fig)
    print(f"drawer AICON demo ({condition}, seed {seed}): {'SUCCESS' if log.success else 'FAILURE'} -- {log.reason}")
    print(f"  simulated {log.t_end:.1f} s in {wall:.1f} s wall; final opening {log.final_q:.3f} m (target {target:.2f})")
    print("  path timeline (steepest gradient):")
    for a, b, lab in timeline(log):
        print(f"    {a:5.2f}-{b:5.2f} s  {lab}")
    print(f"  wrote {out / 'drawer_aicon.mp4'} and {out / 'drawer_network.png'}")
    return {"success": log.success, "reason": log.reason, "wall_s": wall, "timeline": timeline(log)}


if __name__ == "__main__":
    import sys

    demo(Path(sys.argv[1] if len(sys.argv) > 1 else "out/demo"))

"""Command line: ``python -m aicon_lite demo`` (the main job) and ``python -m aicon_lite bench core``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def demo_core(out: Path) -> None:
    """The toy network: its paths, their gradients, the chosen one, and a figure of the network."""
    import jax.numpy as jnp
    import matplotlib.pyplot as plt

    from .core.draw import draw_network
    from .core.toy import initial_state, run_toy, toy_network

    net = toy_network()
    print("== Core: reach a target behind a door (aicon_lite.core.toy) ==")
    print(f"{len(net.spec.quantities)} quantities, {len(net.paths)} paths from actions to the goal over "
          f"{net.horizon} ticks")
    act = {"v": jnp.asarray(0.5), "push": jnp.asarray(0.0)}
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    for ax, (label, door) in zip(axes, [("door closed", 0.0), ("door open", 1.0)]):
        res = net.decide(initial_state(0.53, door), act, {})
        sel = res.selection
        print(f"-- agent at the door, {label}:")
        for k, p in enumerate(net.paths):
            g = float(res.grads[p.action][k])
            mark = "  <= steepest" if k == int(sel.path) else ""
            print(f"   d g/d {p.action:4s} = {g:+.5f}  via {p.label()}{mark}")
        draw_network(net, path=net.paths[int(sel.path)].quantities, ax=ax, title=f"{label}: steepest path")
    fig.tight_layout()
    fig.savefig(out / "toy_network.png", dpi=120)
    plt.close(fig)
    for mode in ("steepest", "sum"):
        log = run_toy(mode)
        print(f"-- run, {mode:8s}: {log.reason} after {len(log.x)} ticks, x = {log.x[-1]:.3f}")
    log = run_toy("steepest", passive=("passable",), steps=100)
    print(f"-- run, steepest with 'passable' passive: {log.reason}, x = {log.x[-1]:.3f} (stuck at the door)")
    print(f"figure: {out / 'toy_network.png'}")


def demo_drawer_world(out: Path) -> None:
    """Fallback drawer part of the demo while the AICON drawer controller is not installed:
    the MuJoCo world with the scripted (ground-truth) opener, written to a video."""
    from .drawer.env import DrawerEnv
    from .drawer.scenario import load_scenario
    from .drawer.scripted import run_scripted

    print("== Drawer world (paper §V): scripted ground-truth opener (reference, not AICON) ==")
    sc = load_scenario("default")
    env = DrawerEnv(sc)
    res = run_scripted(env, 0, sc, video=str(out / "drawer_scripted.mp4"), frame_every=2)
    env.close()
    print(f"   success={res.success} ({res.reason}), q = {res.drawer_q:.3f} m after {res.t:.1f} s")
    print(f"video: {out / 'drawer_scripted.mp4'}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m aicon_lite", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("demo", help="demo of the core and both showcases on the embedded defaults")
    d.add_argument("--out", type=Path, default=Path("out/demo"))
    d.add_argument("--only", choices=["core", "blocksworld", "drawer"], action="append")
    d.add_argument("--fast", action="store_true",
                   help="fast mode (as AICON_FAST=1): the drawer video keeps every 6th tick instead of every 3rd")
    b = sub.add_parser("bench", help="benchmarks that print figures")
    b.add_argument("what", choices=["core"])
    args = p.parse_args(argv)
    os.environ.setdefault("MPLBACKEND", "Agg")
    if args.cmd == "demo":
        if args.fast:
            os.environ["AICON_FAST"] = "1"
        args.out.mkdir(parents=True, exist_ok=True)
        parts = args.only or ["core", "blocksworld", "drawer"]
        for part in parts:
            if part == "core":
                demo_core(args.out)
            else:
                try:
                    mod = __import__(f"aicon_lite.{part}.demo", fromlist=["demo"])
                except ModuleNotFoundError as e:
                    if e.name != f"aicon_lite.{part}.demo" or part != "drawer":
                        raise
                    demo_drawer_world(args.out)
                    continue
                mod.demo(args.out)
        return 0
    if args.cmd == "bench":
        from .core.bench import bench_core

        bench_core()
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())

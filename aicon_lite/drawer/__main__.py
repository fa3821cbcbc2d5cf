"""Command line of the drawer world: ``python -m aicon_lite.drawer <subcommand>``.

Subcommands live in a registry so that other modules (issue 5: ``run``,
``evaluate``) can add theirs without editing this file: define
``register(subparsers)`` in a module listed in ``PLUGIN_MODULES`` or call
:func:`subcommand` at import time.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
from typing import Callable

#: name -> (help, add_arguments(parser), run(args) -> exit code)
SUBCOMMANDS: dict[str, tuple[str, Callable, Callable]] = {}
#: optional modules imported for their subcommands (missing ones are skipped)
PLUGIN_MODULES = ("aicon_lite.drawer.experiments",)


def subcommand(name: str, help: str, add_arguments: Callable, run: Callable) -> None:
    """Register a subcommand (later registrations with the same name win)."""
    SUBCOMMANDS[name] = (help, add_arguments, run)


# ------------------------------------------------------------------ scripted
def _scripted_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="default",
                   help="scenario JSON file, or the name of a shipped scenario (default: default)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--seeds", type=int, default=1, help="run seeds S .. S+N-1 (default 1)")
    p.add_argument("--video", default=None, help="write an mp4 (or .gif) of the first seed")
    p.add_argument("--max-time", type=float, default=25.0, help="simulated seconds per episode")


def _scripted_run(a: argparse.Namespace) -> int:
    from .env import DrawerEnv
    from .scenario import load_scenario
    from .scripted import run_scripted

    sc = load_scenario(a.scenario)
    env = DrawerEnv(sc)
    ok = 0
    for i, seed in enumerate(range(a.seed, a.seed + a.seeds)):
        r = run_scripted(env, seed, sc, video=a.video if i == 0 else None, max_time=a.max_time)
        ok += r.success
        status = "success" if r.success else f"FAILED: {r.reason}"
        print(f"scenario={sc.name} seed={seed} q={r.drawer_q:.3f} m t={r.t:.2f} s "
              f"phases={' '.join(f'{p}@{t:.2f}' for p, t in r.phases)}  {status}")
    if a.video:
        print(f"video written to {a.video} (or .gif fallback)")
    if a.seeds > 1:
        print(f"{ok}/{a.seeds} succeeded")
    env.close()
    return 0 if ok == a.seeds else 1


# ------------------------------------------------------------------ bench
def _bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=250, help="control steps to time")
    p.add_argument("--scenario", default="default")
    p.add_argument("--json", action="store_true", help="print the raw numbers as JSON")


def _bench_run(a: argparse.Namespace) -> int:
    from .bench import bench, format_bench
    from .scenario import load_scenario

    r = bench(n_control=a.steps, scenario=load_scenario(a.scenario))
    print(json.dumps(r, indent=2) if a.json else format_bench(r))
    return 0


subcommand("scripted", "ground-truth scripted opener (approach, grasp, pull 20 cm)",
           _scripted_args, _scripted_run)
subcommand("bench", "speed: physics steps/s, control steps/s with camera, real-time factor",
           _bench_args, _bench_run)


def _load_plugins() -> None:
    for name in PLUGIN_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name != name:
                raise
            continue
        if hasattr(mod, "register"):
            mod.register(subcommand)


def main(argv: list[str] | None = None) -> int:
    _load_plugins()
    ap = argparse.ArgumentParser(prog="python -m aicon_lite.drawer", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name, (hlp, add_args, _) in SUBCOMMANDS.items():
        add_args(sub.add_parser(name, help=hlp, description=hlp))
    a = ap.parse_args(argv)
    return SUBCOMMANDS[a.cmd][2](a)


if __name__ == "__main__":
    sys.exit(main())

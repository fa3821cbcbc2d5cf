"""Command line of the drawer world: ``python -m aicon_lite.drawer <subcommand>``.

* ``scripted`` -- the ground-truth scripted opener on a scenario (a test of the world);
* ``run`` -- one controller, one scenario, one seed: the per-tick JSON log (``--rerun LOG``
  repeats a logged trial on its recorded concrete scenario);
* ``evaluate`` -- controllers x conditions x trials, locally or on a Dask cluster: logs,
  ``results.json``, ``summary.md``, plots;
* ``bench`` -- ms per AICON tick and the world's own speed;
* ``workspace`` -- the feasible workspace: a map of where the scripted opener succeeds, or
  its success rate over a distribution's draws.

Exit status: 0 done (``run`` / ``scripted``: and succeeded), 1 a run or trial failed, 2 bad
input (a scenario file that is missing, malformed, has an unknown key, a NaN, or lies
outside the feasible workspace; an unknown name): one line on stderr names the problem.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .bench import bench, bench_aicon, format_bench
from .conditions import ABLATION_CONDITIONS, CONDITIONS, WORKSPACE_CONDITIONS, condition_scenario
from .controllers import CONTROLLER_NAMES
from .env import DrawerEnv
from .episode import run_episode
from .evaluate import evaluate, jobs_of
from .feasibility import MAPS, Point, check_distributions, format_check, format_grid, grid
from .scenario import Scenario, shipped_scenarios
from .scripted import run_scripted

USAGE_ERROR = 2


class InputError(Exception):
    """A user's mistake on the command line: reported in one line, exit status 2."""


def _scenario(name: str) -> Scenario:
    try:
        return condition_scenario(name)
    except ValueError as e:
        raise InputError(f"scenario {name!r}: {e}") from None


# ------------------------------------------------------------------ scripted
def _scripted_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="default",
                   help="scenario JSON file, or the name of a shipped scenario or condition (default: default)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--seeds", type=int, default=1, help="run seeds S .. S+N-1 (default 1)")
    p.add_argument("--video", default=None, help="write an mp4 (or .gif) of the first seed")
    p.add_argument("--max-time", type=float, default=25.0, help="simulated seconds per episode")


def _scripted_run(a: argparse.Namespace) -> int:
    sc = _scenario(a.scenario)
    env = DrawerEnv(sc, render=bool(a.video))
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


# ------------------------------------------------------------------ run
def _run_args(p) -> None:
    p.add_argument("--controller", choices=CONTROLLER_NAMES, default=None, help="default: aicon")
    p.add_argument("--scenario", default="default", help="scenario JSON file, a shipped scenario or a condition name")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rerun", default=None, metavar="LOG.json",
                   help="repeat a logged trial: its controller, seed, time limit and concrete scenario")
    p.add_argument("--out", default="run.json")
    p.add_argument("--video", default=None)
    p.add_argument("--time-limit", type=float, default=None)


def _from_log(path: str) -> tuple[str, Scenario, int, float | None]:
    """(controller, concrete scenario, seed, time limit) recorded in a run log."""
    try:
        d = json.loads(Path(path).read_text())
        meta = d["meta"]
        return d["controller"], Scenario.from_dict(meta["scenario"]), int(d["seed"]), meta.get("time_limit")
    except OSError as e:
        raise InputError(f"{path}: cannot read the run log: {e.strerror}") from None
    except (ValueError, KeyError, TypeError) as e:
        raise InputError(f"{path}: not a run log with a recorded scenario ({type(e).__name__}: {e})") from None


def _run_cmd(a) -> int:
    if a.rerun:
        ctrl, sc, seed, limit = _from_log(a.rerun)
        ctrl = a.controller or ctrl
        limit = a.time_limit if a.time_limit is not None else limit
    else:
        ctrl, sc, seed, limit = a.controller or "aicon", _scenario(a.scenario), a.seed, a.time_limit
    if ctrl not in CONTROLLER_NAMES:
        raise InputError(f"controller {ctrl!r}: unknown; choose from {', '.join(CONTROLLER_NAMES)}")
    log = run_episode(ctrl, sc, seed, video=a.video, time_limit=limit)
    log.save(a.out)
    print(f"{ctrl} on {sc.name} seed {seed}: {'success' if log.success else 'FAILURE'} -- {log.reason}; "
          f"t = {log.t_end:.1f} s, wall {log.meta['wall_s']:.1f} s -> {a.out}")
    return 0 if log.success else 1


# ------------------------------------------------------------------ evaluate
def _eval_args(p) -> None:
    p.add_argument("--controllers", nargs="+", default=["aicon"], choices=CONTROLLER_NAMES)
    p.add_argument("--conditions", nargs="+", default=list(CONDITIONS),
                   help=f"condition names ({', '.join(CONDITIONS + ABLATION_CONDITIONS + WORKSPACE_CONDITIONS)}), "
                        "shipped scenario names or scenario files")
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/eval")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: one per CPU)")
    p.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="run the trials on the Dask cluster whose scheduler is at ADDRESS (tcp://host:port)")
    p.add_argument("--log-every", type=int, default=1, help="keep every n-th tick in the per-trial JSON")


def _eval_cmd(a) -> int:
    try:
        jobs_of(a.controllers, a.conditions, a.trials, a.seed, a.out, a.log_every)
    except ValueError as e:
        raise InputError(str(e)) from None
    evaluate(a.controllers, a.conditions, a.trials, a.seed, a.out, a.workers, a.log_every, dask=a.dask)
    return 0


# ------------------------------------------------------------------ bench
def _bench_args(p) -> None:
    p.add_argument("--ticks", type=int, default=200, help="AICON ticks to time (0: the world only)")
    p.add_argument("--steps", type=int, default=250, help="world control steps to time")
    p.add_argument("--scenario", default="default", help="scenario of the world benchmark")
    p.add_argument("--json", action="store_true", help="print one JSON object (world keys + 'aicon')")


def _bench_cmd(a) -> int:
    sc = _scenario(a.scenario)
    world = bench(n_control=a.steps, scenario=sc)
    r = bench_aicon(a.ticks) if a.ticks > 0 else None
    if a.json:
        print(json.dumps({**world, "aicon": r}, indent=2))
        return 0
    if r is not None:
        print(f"AICON drawer network: {r['paths']} paths, horizon 2")
        print(f"  network tick (estimation + all path gradients + selection): {r['ms_network_tick']:.2f} ms"
              f" (median of 5 x {r['ticks']}; best {r['ms_network_tick_min']:.2f} ms)")
        print(f"  baseline: one plain jax.grad of the unrolled goal:          {r['ms_total_gradient']:.2f} ms")
        print(f"  controller step incl. observation adapter:                  {r['ms_controller_step']:.2f} ms"
              f" ({r['ms_controller_step'] / r['ms_network_tick']:.2f}x the network tick)")
        print(f"  world step incl. physics, camera render, detector:          {r['ms_world_step_with_camera']:.2f} ms")
        print(f"  closed loop real-time factor:                               {r['real_time_factor']:.1f}x")
    print(format_bench(world))
    return 0


# ------------------------------------------------------------------ workspace
def _ws_args(p) -> None:
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--map", choices=tuple(MAPS), help="print where the scripted opener succeeds over a grid")
    g.add_argument("--check", metavar="SCENARIO", nargs="+",
                   help="the scripted opener's success rate over draws of these scenarios")
    p.add_argument("--rows", type=float, nargs="+", default=None, help="--map: the row parameter's values")
    p.add_argument("--cols", type=float, nargs="+", default=None, help="--map: the column parameter's values")
    p.add_argument("--at", nargs="+", default=(), metavar="NAME=VALUE",
                   help="--map: the other parameters (distance, bearing, height, approach, damping, friction, target)")
    p.add_argument("--draws", type=int, default=100, help="draws per scenario for --check (default 100)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1)


def _ws_cmd(a) -> int:
    if a.map:
        fields = Point.__dataclass_fields__
        at = {}
        for kv in a.at:
            k, _, v = kv.partition("=")
            if k not in fields:
                raise InputError(f"--at {kv}: unknown parameter {k!r} (known: {', '.join(fields)})")
            try:
                at[k] = float(v)
            except ValueError:
                raise InputError(f"--at {kv}: {v!r} is not a number") from None
        base = Point(**at)
        print(f"map at {base}")
        print(format_grid(a.map, *grid(a.map, a.rows, a.cols, base, workers=a.workers, seed=a.seed)))
        return 0
    scenarios = [_scenario(n) for n in a.check]
    if a.draws < 1:
        raise InputError(f"--draws: must be >= 1 (got {a.draws})")
    results = check_distributions(scenarios, a.draws, a.seed, a.workers)
    for r in results:
        print(format_check(r))
    return 0 if all(r["rate"] >= 0.99 for r in results) else 1


#: subcommand -> (help, add_arguments, run)
SUBCOMMANDS = {
    "scripted": ("ground-truth scripted opener (approach, grasp, move the drawer to the target)",
                 _scripted_args, _scripted_run),
    "run": ("run one controller on one scenario, write the per-tick JSON log", _run_args, _run_cmd),
    "evaluate": ("controllers x conditions x trials in parallel: JSON, summary table, plots", _eval_args, _eval_cmd),
    "bench": ("ms per AICON tick with and without the world, and the world's own speed", _bench_args, _bench_cmd),
    "workspace": ("the feasible workspace: a map of the scripted opener's success, or its rate over draws",
                  _ws_args, _ws_cmd),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aicon_lite.drawer", description=__doc__.splitlines()[0],
                                 epilog=f"shipped scenarios: {', '.join(shipped_scenarios())}")
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name, (hlp, add_args, _) in SUBCOMMANDS.items():
        add_args(sub.add_parser(name, help=hlp, description=hlp))
    a = ap.parse_args(argv)
    try:
        return SUBCOMMANDS[a.cmd][2](a)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return USAGE_ERROR


if __name__ == "__main__":
    sys.exit(main())

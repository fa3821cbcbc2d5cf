"""Command line for Blocks World (a contract, see README).

python -m aicon_lite.blocksworld solve PROBLEMS.json --goal {naive,interconnected} [--mode {steepest,sum}]
                                      [--seed S] [--passive on] --out PLANS.json [--report REPORT.json]
python -m aicon_lite.blocksworld benchmark [--out DIR] [--seeds K]
python -m aicon_lite.blocksworld bench
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .problems import read_problems


def cmd_solve(args) -> int:
    from .solver import solve_batch
    from .validate import validate_plan

    try:
        problems = read_problems(args.problems)
        for out in (args.out, args.report):
            if out is not None and not Path(out).resolve().parent.is_dir():
                raise ValueError(f"{out}: the folder {Path(out).resolve().parent} does not exist")
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    res = solve_batch([(p["initial"], p["goal"]) for p in problems], goal_kind=args.goal, mode=args.mode,
                      seed=args.seed, passive=tuple(args.passive or ()))
    plans, report = {}, {}
    for p, (plan, reason) in zip(problems, res):
        if plan is not None:
            ok, why = validate_plan(p["initial"], p["goal"], plan)
            if not ok:  # never hand out an invalid plan
                plan, reason = None, f"internal error: plan failed validation: {why}"
        plans[p["id"]] = None if plan is None else [list(m) for m in plan]
        report[p["id"]] = {"reason": reason, "length": None if plan is None else len(plan)}
        if plan is None:
            print(f"{p['id']}: not solved: {reason}", file=sys.stderr)
    Path(args.out).write_text(json.dumps(plans))
    if args.report:
        Path(args.report).write_text(json.dumps(report, indent=1))
    solved = sum(v is not None for v in plans.values())
    print(f"solved {solved}/{len(plans)} ({args.goal}, {args.mode}, seed {args.seed}) -> {args.out}", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m aicon_lite.blocksworld", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("solve", help="solve problems from JSON with steepest gradient descent")
    s.add_argument("problems", type=Path)
    s.add_argument("--goal", choices=["naive", "interconnected"], required=True)
    s.add_argument("--mode", choices=["steepest", "sum"], default="steepest")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--passive", action="append", choices=["on"], help="make an interconnection passive")
    s.add_argument("--out", type=Path, required=True)
    s.add_argument("--report", type=Path)
    b = sub.add_parser("benchmark", help="the paper set vs US, GN1, optimal; table + fig. 2c")
    b.add_argument("--out", type=Path, default=Path("out/blocksworld"))
    b.add_argument("--seeds", type=int, default=3)
    sub.add_parser("bench", help="ms per decision at n = 10, 30, 100, 1000 and the paper set's wall time")
    args = p.parse_args(argv)
    if args.cmd == "solve":
        return cmd_solve(args)
    if args.cmd == "benchmark":
        from .benchmark import run_benchmark

        run_benchmark(args.out, seeds=args.seeds)
        return 0
    from .bench import bench

    bench()
    return 0


if __name__ == "__main__":
    np.set_printoptions(linewidth=120)
    sys.exit(main())

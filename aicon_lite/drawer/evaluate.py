"""Trials of controllers x conditions x seeds, over processes or a Dask cluster (paper §V-C).

``evaluate`` runs every (controller, condition, seed) episode (:func:`.episode.run_episode`),
here, on a local pool of spawned processes (the default) or on a Dask cluster
(:mod:`.parallel`); every trial is a pure function of its arguments, so where it runs does
not change its row. It writes one JSON log per trial (``trials/CONTROLLER__CONDITION__SEED.json``,
the condition named as given, or by its scenario's name when given as a path; the log
holds the concrete scenario), ``results.json`` (one summary row per trial),
``summary.md`` (:func:`.summary.summary_table`) and the plots (:func:`.plots.plot_results`).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from tqdm import tqdm

from .aicon.behaviours import perception_row
from .conditions import condition_label, condition_scenario
from .controllers import CONTROLLER_NAMES
from .env import DrawerEnv
from .episode import run_episode
from .parallel import run_parallel
from .plots import plot_results
from .runlog import RunLog
from .summary import summary_table

_ENV: DrawerEnv | None = None


def _world() -> DrawerEnv:
    """This process's world, made once and reset for every trial (a new one costs a GL context)."""
    global _ENV
    if _ENV is None:
        _ENV = DrawerEnv()
    return _ENV


def trial(job: tuple) -> dict:
    """One trial ``(controller, condition, seed, out_dir, log_every)`` -> its summary row."""
    controller, cond, seed, out_dir, log_every = job
    sc = condition_scenario(cond)
    label = condition_label(cond, sc)
    try:
        log = run_episode(controller, sc, seed, log_every=log_every, env=_world())
    except Exception as e:  # noqa: BLE001 - a crash is a logged failure, not a lost trial
        log = RunLog(controller, sc.name, seed, success=False, reason=f"failed: exception {type(e).__name__}: {e}")
    s = log.summary()
    s.update(perception_row(log))
    s["condition"] = label
    if out_dir:
        log.meta["condition"] = label
        log.save(Path(out_dir) / "trials" / f"{controller}__{label}__{seed}.json")
    return s


def jobs_of(controllers, conditions, trials: int, seed: int = 0, out: str | Path | None = None,
            log_every: int = 1) -> list[tuple]:
    """The trial jobs, after checking every controller name and condition (a ``ValueError`` names the bad one)."""
    for c in controllers:
        if c not in CONTROLLER_NAMES:
            raise ValueError(f"unknown controller {c!r}; choose from {', '.join(CONTROLLER_NAMES)}")
    labels = {}
    for cond in conditions:
        try:
            sc = condition_scenario(cond)
        except ValueError as e:
            raise ValueError(f"condition {str(cond)!r}: {e}") from None
        label = condition_label(cond, sc)
        if label in labels:
            raise ValueError(f"conditions {labels[label]!r} and {str(cond)!r} are both named {label!r}")
        labels[label] = str(cond)
    if trials < 1:
        raise ValueError(f"trials: must be >= 1 (got {trials})")
    return [(c, str(cond), seed + i, None if out is None else str(out), log_every)
            for c in controllers for cond in conditions for i in range(trials)]


def evaluate(controllers, conditions, trials: int, seed: int = 0, out: str | Path = "out/eval",
             workers: int | None = None, log_every: int = 1, dask=None, quiet: bool = False) -> list[dict]:
    """All (controller, condition, trial) runs; writes the trial logs, ``results.json``, the table and the plots.

    ``workers``: local processes (default: one per CPU); ``dask``: a Dask scheduler address
    (``tcp://HOST:PORT``) or ``distributed.Client`` to run the trials on instead.
    Returns the summary rows sorted by (controller, condition, seed).
    """
    out = Path(out)
    jobs = jobs_of(controllers, conditions, trials, seed, out, log_every)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    # quiet: no bar; otherwise tqdm's own default, so that TQDM_DISABLE=1 (a recorded notebook run) applies
    with tqdm(total=len(jobs), desc="trials", **({"disable": True} if quiet else {})) as bar:
        rows = run_parallel(trial, jobs, workers, dask=dask, progress=lambda n: bar.update(n - bar.n))
    rows.sort(key=lambda r: (r["controller"], r["condition"], r["seed"]))
    (out / "results.json").write_text(json.dumps(rows, indent=1))
    table = summary_table(rows)
    (out / "summary.md").write_text(table + "\n")
    if not quiet:
        print(table)
    try:
        plot_results(rows, out)
    except Exception as e:  # noqa: BLE001 - plots are a courtesy; the table is the result
        print(f"plots failed: {e}")
    return rows

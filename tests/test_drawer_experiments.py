"""The drawer's experiment layer: episodes and their stop reasons, the controller registry, trials
over processes and on a Dask cluster, rerunning a logged trial, and the command line's answers to
bad input (through the real CLI)."""
from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from aicon_lite.drawer import __main__ as cli  # noqa: E402
from aicon_lite.drawer.controllers import CONTROLLER_NAMES, REGISTRY, Controller, make_controller  # noqa: E402
from aicon_lite.drawer.env import DrawerEnv  # noqa: E402
from aicon_lite.drawer.episode import Stop, run_episode  # noqa: E402
from aicon_lite.drawer.evaluate import evaluate  # noqa: E402
from aicon_lite.drawer.scenario import Scenario, load_scenario  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


@dataclass
class _Decision:
    a_ee: np.ndarray
    a_hand: float = 0.0
    path: int = -1
    norms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    values: dict = field(default_factory=dict)
    stop: str = ""
    extra: dict = field(default_factory=dict)


class Still:
    """A controller that holds still, and gives up after ``give_up`` ticks if asked to."""

    name = "still"

    def __init__(self, give_up: int | None = None):
        self.give_up, self.k = give_up, 0

    def reset(self, obs, prior) -> None:
        self.k = 0

    def step(self, obs) -> _Decision:
        self.k += 1
        stop = "gave up" if self.give_up is not None and self.k > self.give_up else ""
        return _Decision(np.zeros(6), stop=stop)

    def path_labels(self) -> list[str]:
        return []


def _cli(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "aicon_lite.drawer", *args], capture_output=True, text=True,
                          cwd=cwd or REPO, timeout=300)


# ------------------------------------------------------------------ episodes
def test_stop_reasons_and_the_success_rule_read_the_scenario():
    """Holding still succeeds exactly when the task's target is where the drawer already is."""
    here = Scenario(target=0.0)
    log = run_episode(Still(), here, seed=0, time_limit=3.0)
    assert log.success and log.stop == Stop.SETTLED.value and log.t_end < 1.5
    log = run_episode(Still(), Scenario(), seed=0, time_limit=1.0)       # target 0.20: not there
    assert not log.success and log.stop == Stop.TIME_LIMIT.value and log.reason.startswith("failed: time limit")
    log = run_episode(Still(give_up=5), Scenario(), seed=0, time_limit=3.0)
    assert not log.success and log.stop == Stop.CONTROLLER.value and "gave up" in log.reason
    assert len(log.ticks) == 5


def test_a_logged_trial_reruns_identically_from_its_recorded_scenario():
    sc = load_scenario("workspace-disturbed")
    a = run_episode("state-space", sc, seed=7, time_limit=4.0)
    drawn = Scenario.from_dict(a.meta["scenario"])
    assert drawn.concrete and drawn.name == sc.name and drawn != sc
    b = run_episode("state-space", drawn, seed=7, time_limit=4.0)
    assert a.ticks == b.ticks and a.final_q == b.final_q
    env = DrawerEnv(load_scenario("heavy"), seed=3)        # a reused world gives the same run
    env.reset(3)
    c = run_episode("state-space", sc, seed=7, time_limit=4.0, env=env)
    env.close()
    assert c.ticks == a.ticks


# ------------------------------------------------------------------ controllers
def test_one_registry_of_controllers_behind_the_cli():
    assert set(CONTROLLER_NAMES) == set(REGISTRY) >= {"aicon", "aicon-sum", "state-space", "belief-space"}
    parser_choices = None
    import argparse

    ap = argparse.ArgumentParser()
    cli._run_args(ap)
    for act in ap._actions:
        if act.dest == "controller":
            parser_choices = tuple(act.choices)
    assert parser_choices == CONTROLLER_NAMES
    for name in ("state-space", "belief-space", "aicon"):
        assert isinstance(make_controller(name, 0, 0.2), Controller)
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        make_controller("nope")


# ------------------------------------------------------------------ trials
def test_dask_cluster_gives_the_local_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    sc = load_scenario("nominal").replace(name="short", time_limit=3.0)
    path = tmp_path / "short.json"
    sc.to_json(path)
    local = evaluate(["state-space"], [str(path)], 3, seed=4, out=tmp_path / "local", workers=1, quiet=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        with distributed.Client(lc) as client:
            remote = evaluate(["state-space"], [str(path)], 3, seed=4, out=tmp_path / "dask", dask=client,
                              quiet=True)
    assert local == remote and len(local) == 3
    assert {r["condition"] for r in local} == {"short"}
    assert len({r["final_q"] for r in local}) == 3          # three different draws


# ------------------------------------------------------------------ command line
BAD = {
    "nan": ('{"name": "x", "drawer_damping": NaN}', "NaN"),
    "unknown-key": ('{"name": "x", "colour": "red"}', "colour: unknown key"),
    "malformed": ('{"name": "x", "handle_height": 0.7,', "malformed JSON"),
    "unreachable": ('{"name": "x", "cabinet_pos": [1.4, 0.0]}', "cabinet_pos"),
    "too-low": ('{"name": "x", "handle_height": 0.5}', "handle_height"),
}


@pytest.mark.parametrize("case", [*BAD, "missing"])
def test_cli_bad_scenario_exits_2_with_one_line(tmp_path, case):
    path = tmp_path / f"{case}.json"
    if case != "missing":
        path.write_text(BAD[case][0])
    r = _cli("scripted", "--scenario", str(path))
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = [x for x in r.stderr.splitlines() if x.strip() and "Warning" not in x and "warn(" not in x]
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith("error: ") and str(path) in lines[0]
    assert (BAD[case][1] if case != "missing" else "cannot read") in lines[0]


def test_cli_evaluate_names_trial_files_by_scenario_and_forks_nothing(tmp_path):
    sc = load_scenario("nominal").replace(name="two-seconds", time_limit=2.0)
    (tmp_path / "deep" / "er").mkdir(parents=True)
    path = tmp_path / "deep" / "er" / "my_file.json"
    sc.to_json(path)
    r = _cli("evaluate", "--controllers", "state-space", "--conditions", str(path), "--trials", "2",
             "--workers", "2", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert "os.fork()" not in r.stderr
    trials = sorted(p.relative_to(tmp_path / "out") for p in (tmp_path / "out").rglob("*.json"))
    assert [str(p) for p in trials] == ["results.json", "trials/state-space__two-seconds__0.json",
                                        "trials/state-space__two-seconds__1.json"]
    log = json.loads((tmp_path / "out" / "trials" / "state-space__two-seconds__1.json").read_text())
    assert Scenario.from_dict(log["meta"]["scenario"]).concrete
    # a bad condition is a usage error too, before any trial runs
    r = _cli("evaluate", "--controllers", "state-space", "--conditions", "no-such-condition", "--out",
             str(tmp_path / "x"))
    assert r.returncode == 2 and "no-such-condition" in r.stderr and not (tmp_path / "x").exists()

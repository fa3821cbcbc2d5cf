"""Measuring the feasible workspace with the ground-truth scripted opener.

:mod:`.workspace` states where scenarios may lie; this module measures it. Two tools:

* :func:`grid` -- the opener's outcome over a 2-D grid of world parameters (handle height x
  distance, bearing x approach angle, damping x friction, target x distance), outside the
  stated bounds too (:func:`aicon_lite.drawer.workspace.unchecked`): the map the bounds
  were read from;
* :func:`check_distribution` -- the opener's success rate over many draws of a scenario
  (a shipped distribution such as ``workspace-disturbed``), with its Wilson interval.

``python -m aicon_lite.drawer workspace --map height-distance`` prints a map and
``python -m aicon_lite.drawer workspace --check workspace --draws 1000`` a rate. The opener
needs no images, so every run is rendered off (about 0.3 s of CPU per episode).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import workspace as ws
from .env import DrawerEnv
from .parallel import run_parallel
from .scenario import Scenario, load_scenario
from .scripted import ScriptedResult, run_scripted
from .summary import wilson

#: the maps :func:`grid` draws: (row parameter, column parameter) and their default values
MAPS = {
    "height-distance": ("distance", "height", np.round(np.arange(0.40, 0.951, 0.05), 3),
                        np.round(np.arange(0.50, 1.001, 0.05), 3)),
    "bearing-approach": ("bearing", "approach", np.arange(-40.0, 40.1, 10.0), np.arange(-50.0, 50.1, 10.0)),
    "slide": ("damping", "friction", np.array([0.0, 10.0, 50.0, 100.0, 200.0, 400.0]),
              np.array([0.0, 2.5, 10.0, 20.0, 40.0, 80.0])),
    "target-distance": ("distance", "target", np.round(np.arange(0.40, 0.851, 0.05), 3),
                        np.array([0.0, 0.10, 0.20, 0.30])),
}


@dataclass(frozen=True)
class Point:
    """One world of a map: handle distance (m) and bearing (deg) from the base, height (m),
    the drawer's approach angle (deg: its front normal against the line to the robot),
    damping, friction, target opening; ``target = 0`` starts the drawer open by 20 cm."""

    distance: float = 0.70
    bearing: float = 0.0
    height: float = 0.70
    approach: float = 0.0
    damping: float = 10.0
    friction: float = 2.5
    target: float = 0.20

    def scenario(self) -> Scenario:
        b = math.radians(self.bearing)
        yaw = self.bearing + self.approach
        hx, hy = self.distance * math.cos(b), self.distance * math.sin(b)
        c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
        with ws.unchecked():
            return Scenario(name="map", cabinet_pos=(hx + ws.HANDLE_STANDOFF * c, hy + ws.HANDLE_STANDOFF * s),
                            cabinet_yaw_deg=yaw, handle_height=float(self.height), drawer_damping=float(self.damping),
                            drawer_friction=float(self.friction), target=float(self.target),
                            drawer_q0=0.20 if self.target == 0.0 else 0.0)


_ENV: DrawerEnv | None = None


def _env() -> DrawerEnv:
    """One world without rendering per process (the opener reads ground truth only)."""
    global _ENV
    if _ENV is None:
        _ENV = DrawerEnv(Scenario(), render=False)
    return _ENV


def _run(job) -> tuple:
    """(index, success, reason) of the opener on one scenario (dict) and seed."""
    i, sc_dict, seed = job
    with ws.unchecked():
        sc = Scenario.from_dict(sc_dict)
    r: ScriptedResult = run_scripted(_env(), seed, sc)
    return i, bool(r.success), r.reason


def outcome_code(success: bool, reason: str) -> str:
    """Two letters for a map cell: ``ok``, or the phase the opener failed in (``pr``egrasp,
    ``ap``proach, ``gr``asp, ``pu``ll, ``ho``ld; ``lo``st the grasp, ``--`` other)."""
    if success:
        return "ok"
    if "lost the grasp" in reason:
        return "lo"
    if "'" in reason:
        return reason.split("'")[1][:2]
    return "--"


def grid(name: str, rows=None, cols=None, base: Point = Point(), workers: int = 1, seed: int = 0):
    """The opener's outcome codes over the map ``name`` (:data:`MAPS`): (row values, column
    values, codes[row][col])."""
    rp, cp, r0, c0 = MAPS[name]
    rows = r0 if rows is None else rows
    cols = c0 if cols is None else cols
    pts = [base.__class__(**{**base.__dict__, rp: float(r), cp: float(c)}) for r in rows for c in cols]
    jobs = [(i, p.scenario().to_dict(), seed) for i, p in enumerate(pts)]
    res = run_parallel(_run, jobs, workers)
    codes = [[outcome_code(ok, why) for _, ok, why in res[k * len(cols):(k + 1) * len(cols)]]
             for k in range(len(rows))]
    return list(rows), list(cols), codes


def format_grid(name: str, rows, cols, codes) -> str:
    rp, cp = MAPS[name][:2]
    lines = [f"{rp} (rows) x {cp} (columns): ok = the scripted opener succeeded, else the phase it failed in"]
    lines.append(f"{'':>8} " + " ".join(f"{c:>6g}" for c in cols))
    for r, row in zip(rows, codes):
        lines.append(f"{r:>8g} " + " ".join(f"{x:>6}" for x in row))
    return "\n".join(lines)


def check_distributions(scenarios, draws: int = 100, seed: int = 0, workers: int = 1) -> list[dict]:
    """The opener on ``draws`` draws (seeds ``seed`` ..) of each scenario (a name or a
    :class:`~aicon_lite.drawer.scenario.Scenario`), all in one pool: per scenario its
    successes, rate, Wilson interval and failures (seed, reason)."""
    scs = [load_scenario(s) if isinstance(s, str) else s for s in scenarios]
    jobs = [((j, k), sc.to_dict(), seed + k) for j, sc in enumerate(scs) for k in range(draws)]
    res = run_parallel(_run, jobs, workers)
    out = []
    for j, sc in enumerate(scs):
        fails = [(seed + k, why) for (jj, k), ok, why in res if jj == j and not ok]
        n_ok = draws - len(fails)
        out.append({"scenario": sc.name, "draws": draws, "successes": n_ok,
                    "rate": n_ok / draws if draws else float("nan"), "wilson95": wilson(n_ok, draws),
                    "failures": fails})
    return out


def check_distribution(scenario, draws: int = 100, seed: int = 0, workers: int = 1) -> dict:
    """:func:`check_distributions` of one scenario."""
    return check_distributions([scenario], draws, seed, workers)[0]


def format_check(r: dict) -> str:
    lo, hi = r["wilson95"]
    lines = [f"{r['scenario']}: scripted opener succeeded in {r['successes']}/{r['draws']} draws "
             f"({r['rate']:.1%}, 95% Wilson interval [{lo:.3f}, {hi:.3f}])"]
    lines += [f"  seed {s}: {why}" for s, why in r["failures"]]
    return "\n".join(lines)

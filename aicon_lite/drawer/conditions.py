"""The named conditions of the paper's drawer experiments (§V-C, figs. 5 and 6), as scenario files.

Each condition is a scenario file in ``aicon_lite/data/drawer/`` (a distribution: the
cabinet pose, at least, is drawn per seed, so that trials differ):

* fig. 5 (:data:`CONDITIONS`): ``nominal``; ``uncertain`` (a prior 10 cm off with a
  matching covariance, sensor noise); ``light-disturbance`` (file ``light``: the cabinet
  pushed by (2, 3) cm and 6 deg at t = 2 s); ``heavy-disturbance`` (file ``heavy``: the
  drawer taken out of the hand 0.5 s after the grasp and pushed shut);
* fig. 6 (:data:`ABLATION_CONDITIONS`): three starts with the handle out of view and a
  prior 4 cm off (``start-left``, ``start-right``, ``start-up``) and three tasks
  (``task-open10``, ``task-open30``: other target openings; ``task-close``: the drawer
  starts 20 cm open, target 0).

Any other scenario file (by shipped name or path) is a condition too.
"""
from __future__ import annotations

from pathlib import Path

from .scenario import Scenario, load_scenario

CONDITIONS = ("nominal", "uncertain", "light-disturbance", "heavy-disturbance")
ABLATION_CONDITIONS = ("start-left", "start-right", "start-up", "task-open10", "task-open30", "task-close")
#: the distributions over the feasible workspace (:mod:`.workspace`)
WORKSPACE_CONDITIONS = ("workspace", "workspace-uncertain", "workspace-disturbed")
#: condition names whose scenario file has a shorter name
ALIASES = {"light-disturbance": "light", "heavy-disturbance": "heavy"}


def condition_scenario(name: str | Path) -> Scenario:
    """The scenario (usually a distribution) of a condition name, shipped scenario name or file path."""
    return load_scenario(ALIASES.get(str(name), name))


def condition(name: str | Path) -> tuple[Scenario, float]:
    """``(scenario, its target opening)`` of a condition (the pair notebooks unpack)."""
    sc = condition_scenario(name)
    return sc, sc.target


def condition_label(name: str | Path, scenario: Scenario) -> str:
    """How results name a condition: the name given, or the scenario's own name when a path was given."""
    s = str(name)
    return scenario.name if (Path(s).suffix or "/" in s or "\\" in s) else s

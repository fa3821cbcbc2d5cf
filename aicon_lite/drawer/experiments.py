"""The drawer experiments of paper §V-C in one import (for notebooks and scripts).

The pieces live in their own modules; this one gathers what a notebook needs:

* conditions (:mod:`.conditions`): :func:`condition`, :data:`CONDITIONS` (fig. 5),
  :data:`ABLATION_CONDITIONS` (fig. 6), :data:`WORKSPACE_CONDITIONS`;
* controllers (:mod:`.controllers`): :data:`CONTROLLER_NAMES`, :func:`make_controller`,
  the :class:`Controller` protocol;
* one episode (:mod:`.episode`): :func:`run_episode`, :class:`Stop`;
* many trials (:mod:`.evaluate`): :func:`evaluate`, locally or on a Dask cluster;
* statistics and plots (:mod:`.summary`, :mod:`.plots`): :func:`wilson`,
  :func:`summary_table`, :func:`plot_results`;
* the AICON tick benchmark (:mod:`.bench`): :func:`bench_aicon`.
"""
from __future__ import annotations

from .bench import bench_aicon
from .conditions import (ABLATION_CONDITIONS, CONDITIONS, WORKSPACE_CONDITIONS, condition, condition_label,
                         condition_scenario)
from .controllers import CONTROLLER_NAMES, Controller, make_controller
from .episode import Stop, run_episode
from .evaluate import evaluate
from .plots import plot_results
from .runlog import SETTLE, SUCCESS_TOL, TARGET
from .summary import summary_table, wilson

__all__ = ["ABLATION_CONDITIONS", "CONDITIONS", "WORKSPACE_CONDITIONS", "CONTROLLER_NAMES", "Controller", "SETTLE",
           "SUCCESS_TOL", "TARGET", "Stop", "bench_aicon", "condition", "condition_label", "condition_scenario",
           "evaluate", "make_controller", "plot_results", "run_episode", "summary_table", "wilson"]

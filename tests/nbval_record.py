"""A pytest plugin for the nbval run: write each notebook as nbval executed it.

nbval runs every code cell of a notebook in one kernel and keeps what the kernel
sent back (``IPyNbCell.test_outputs``), but it writes nothing. With this plugin
(``-p nbval_record`` and ``AICON_NBVAL_RECORD=DIR``) the session writes
``DIR/<notebook>.ipynb`` at its end: the notebook with every cell's outputs from
this run. ``metadata.aicon_record`` lists the cells that did not run (``unrun``:
they keep no outputs) and the cells' run time (``seconds``). The test suite thus
executes every notebook once and uses the same outputs for nbval, for the check
that no cell writes to stderr or fails, and for the HTML book (built with
execution off).
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

import nbformat

ENV = "AICON_NBVAL_RECORD"
_ITEMS: list = []
_SECONDS: dict = {}


def pytest_collection_modifyitems(session, config, items):
    _ITEMS[:] = [i for i in items if hasattr(i, "test_outputs") and hasattr(i, "cell")]


def pytest_runtest_logreport(report):
    if report.when == "call":
        _SECONDS[report.nodeid] = _SECONDS.get(report.nodeid, 0.0) + report.duration


def pytest_sessionfinish(session, exitstatus):
    out = os.environ.get(ENV)
    if not out or not _ITEMS:
        return
    by_file: dict = {}
    for item in _ITEMS:
        by_file.setdefault(item.parent, []).append(item)
    Path(out).mkdir(parents=True, exist_ok=True)
    for parent, items in by_file.items():
        nb = copy.deepcopy(parent.nb)
        nb.metadata.pop("widgets", None)
        ran = {id(i.cell): i for i in items}
        unrun, count = [], 0
        for n, cell in enumerate(nb.cells):
            if cell.cell_type != "code":
                continue
            item = ran.get(id(parent.nb.cells[n]))
            outputs = None if item is None else item.test_outputs
            if outputs is None:
                cell.outputs, cell.execution_count = [], None
                unrun.append(n)
                continue
            count += 1
            cell.execution_count = count
            cell.outputs = [_output(o, count) for o in outputs]
        seconds = sum(_SECONDS.get(i.nodeid, 0.0) for i in items)
        nb.metadata["aicon_record"] = {"executor": "nbval", "unrun": unrun, "seconds": round(seconds, 1)}
        nbformat.write(nb, Path(out) / Path(str(parent.fspath)).name)


def _output(o, count: int):
    """An nbformat v4 output from nbval's record of one iopub message."""
    kind = o["output_type"]
    if kind == "stream":
        return nbformat.v4.new_output("stream", name=o["name"], text=o["text"])
    if kind == "error":
        return nbformat.v4.new_output("error", ename=o["ename"], evalue=o["evalue"], traceback=list(o["traceback"]))
    if kind == "execute_result":
        return nbformat.v4.new_output("execute_result", data=dict(o["data"]), metadata=dict(o.get("metadata", {})),
                                      execution_count=count)
    return nbformat.v4.new_output("display_data", data=dict(o["data"]), metadata=dict(o.get("metadata", {})))

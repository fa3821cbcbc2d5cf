"""Fixtures shared by the test modules: the notebook series runs through nbval once per session.

``notebook_runs.run(nb)`` runs ``pytest --nbval-lax`` on one notebook in a subprocess
(a fresh kernel of this environment, :func:`notebooks/build.py unattended_env`) with the
:mod:`nbval_record` plugin, which writes the notebook as nbval executed it. The result is
kept for the session: the nbval test of a notebook, the check that no cell writes to
stderr or fails, and the HTML book all use the same run, whichever asks first.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parents[1]
NB = ROOT / "notebooks"


def load_build():
    """``notebooks/build.py`` as a module."""
    spec = importlib.util.spec_from_file_location("notebooks_build", NB / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class NbvalRun(NamedTuple):
    """One notebook's nbval run: exit code, output, seconds, and the executed copy (None if nbval wrote none)."""
    notebook: Path
    returncode: int
    stdout: str
    stderr: str
    seconds: float
    executed: Path | None


class NotebookRuns:
    """Each notebook through nbval at most once, ``AICON_NB_WORKERS`` (default 2) at a time;
    executed copies in ``out``. A run that is asked for again waits for the first one."""

    def __init__(self, out: Path, env: dict):
        self.out, self.env, self.futures = out, env, {}
        self.lock = threading.Lock()
        self.pool = ThreadPoolExecutor(max_workers=max(1, int(os.environ.get("AICON_NB_WORKERS", "2"))))

    def command(self, nb: Path) -> list[str]:
        return [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "nbval_record", "--nbval-lax",
                "--nbval-current-env", "--nbval-sanitize-with", str(NB / "nbval_sanitize.cfg"),
                "--nbval-cell-timeout=300", "--rootdir", str(ROOT), str(nb)]

    def _execute(self, nb: Path) -> NbvalRun:
        env = dict(self.env, AICON_NBVAL_RECORD=str(self.out))
        env["PYTHONPATH"] = str(Path(__file__).parent) + os.pathsep + env.get("PYTHONPATH", "")
        copy = self.out / nb.name
        copy.unlink(missing_ok=True)
        t = time.perf_counter()
        r = subprocess.run(self.command(nb), cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
        dt = time.perf_counter() - t
        print(f"{nb.name}: nbval {dt:.1f} s (AICON_FAST={env['AICON_FAST']})")
        return NbvalRun(nb, r.returncode, r.stdout, r.stderr, dt, copy if copy.exists() else None)

    def start(self, notebooks) -> None:
        """Queue the runs of ``notebooks`` (each once), in this order, without waiting for them."""
        with self.lock:
            for nb in notebooks:
                if nb not in self.futures:
                    self.futures[nb] = self.pool.submit(self._execute, nb)

    def run(self, nb: Path) -> NbvalRun:
        self.start([nb])
        return self.futures[nb].result()

    def all(self, notebooks) -> Path:
        """Run every notebook not run yet; the folder of executed copies."""
        self.start(notebooks)
        for nb in notebooks:
            self.run(nb)
        return self.out


_RUNS: NotebookRuns | None = None


def _runs(tmp_root: Path) -> NotebookRuns:
    global _RUNS
    if _RUNS is None:
        out = tmp_root / "executed"
        out.mkdir(parents=True, exist_ok=True)
        _RUNS = NotebookRuns(out, load_build().unattended_env())
    return _RUNS


def pytest_collection_finish(session) -> None:
    """Start the notebook runs that the selected tests need (a test parametrised by ``nb`` needs
    that notebook, any other user of ``notebook_runs`` the whole series), the heaviest (last of
    the series) first: they run in their own processes while the tests before them run."""
    series = [p.with_suffix(".ipynb") for p in load_build().series()]
    wanted: set = set()
    for item in session.items:
        if "notebook_runs" in getattr(item, "fixturenames", ()):
            nb = getattr(getattr(item, "callspec", None), "params", {}).get("nb")
            wanted.update([nb] if nb is not None else series)
    if wanted:
        _runs(session.config._tmp_path_factory.getbasetemp()).start([nb for nb in series[::-1] if nb in wanted])


def pytest_sessionfinish(session, exitstatus) -> None:
    if _RUNS is not None:
        _RUNS.pool.shutdown(wait=True, cancel_futures=True)


@pytest.fixture(scope="session")
def notebook_runs(tmp_path_factory) -> NotebookRuns:
    return _runs(tmp_path_factory.getbasetemp())

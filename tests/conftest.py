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
    """Each notebook through nbval at most once; executed copies in ``out``."""

    def __init__(self, out: Path, env: dict):
        self.out, self.env, self.runs = out, env, {}

    def command(self, nb: Path) -> list[str]:
        return [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "nbval_record", "--nbval-lax",
                "--nbval-current-env", "--nbval-sanitize-with", str(NB / "nbval_sanitize.cfg"),
                "--nbval-cell-timeout=300", "--rootdir", str(ROOT), str(nb)]

    def run(self, nb: Path) -> NbvalRun:
        if nb not in self.runs:
            env = dict(self.env, AICON_NBVAL_RECORD=str(self.out))
            env["PYTHONPATH"] = str(Path(__file__).parent) + os.pathsep + env.get("PYTHONPATH", "")
            copy = self.out / nb.name
            copy.unlink(missing_ok=True)
            t = time.perf_counter()
            r = subprocess.run(self.command(nb), cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
            dt = time.perf_counter() - t
            print(f"{nb.name}: nbval {dt:.1f} s (AICON_FAST={env['AICON_FAST']})")
            self.runs[nb] = NbvalRun(nb, r.returncode, r.stdout, r.stderr, dt, copy if copy.exists() else None)
        return self.runs[nb]

    def all(self, notebooks) -> Path:
        """Run every notebook not run yet, ``AICON_NB_WORKERS`` (default 2) at a time, the
        later (heavier) ones of the series first; the folder of executed copies."""
        pending = [nb for nb in notebooks if nb not in self.runs][::-1]
        workers = max(1, int(os.environ.get("AICON_NB_WORKERS", "2")))
        with ThreadPoolExecutor(max_workers=workers) as pool:   # each run is a subprocess
            list(pool.map(self.run, pending))
        return self.out


@pytest.fixture(scope="session")
def notebook_runs(tmp_path_factory) -> NotebookRuns:
    return NotebookRuns(tmp_path_factory.mktemp("executed"), load_build().unattended_env())

"""Regenerate the paired .ipynb of a notebook from its jupytext .py source, or check that they agree.

    python notebooks/build.py                 # every NN_*.py that already has an .ipynb
    python notebooks/build.py 01_gradients_on_a_graph 06_recursive_estimators
    python notebooks/build.py --check         # sources of every pair agree (used by the tests)

Building executes the notebook from a fresh kernel in fast mode (``AICON_FAST=1``)
and keeps only the outputs of cells tagged ``nbval-check-output``: those are the
reference outputs that ``pytest --nbval-lax`` compares; all other outputs are
stripped so the committed .ipynb stays reviewable. A ``NN_*.py`` without an
.ipynb is a placeholder and is not part of the nbval run until it is built.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time
from pathlib import Path

import jupytext
import nbformat

HERE = Path(__file__).resolve().parent
CHECK = "nbval-check-output"


def series(root: Path = HERE) -> list[Path]:
    """The numbered notebooks that are built (have an .ipynb), in order."""
    return sorted(p for p in root.glob("[0-9][0-9]_*.py") if p.with_suffix(".ipynb").exists())


def placeholders(root: Path = HERE) -> list[Path]:
    return sorted(p for p in root.glob("[0-9][0-9]_*.py") if not p.with_suffix(".ipynb").exists())


def _sources(nb) -> list[tuple[str, str]]:
    return [(c.cell_type, c.source.strip()) for c in nb.cells]


def strip(nb):
    """Drop outputs and execution counts except in checked cells, and volatile metadata."""
    nb.metadata.pop("widgets", None)
    for k in list(nb.metadata):
        if k not in ("kernelspec", "jupytext", "language_info"):
            nb.metadata.pop(k)
    nb.metadata.get("language_info", {}).pop("version", None)
    for c in nb.cells:
        c.metadata.pop("execution", None)
        if c.cell_type != "code":
            continue
        if CHECK in c.metadata.get("tags", []):  # nbval treats a cell without a count as unrun
            for o in c.outputs:
                o.get("metadata", {}).clear()
            c.outputs = merge_streams(c.outputs)
        else:
            c.execution_count = None
            c.outputs = []
    return nb


def merge_streams(outputs) -> list:
    """One stream output per name (stdout, stderr), at its first place, with the texts joined.

    How a kernel splits printed text into stream messages depends on timing, so without
    this a rebuild can rewrite an unchanged output; nbval joins streams the same way
    before it compares, so the merged form is what it checks against."""
    out, streams = [], {}
    for o in outputs:
        if o.get("output_type") == "stream" and o.get("name") in streams:
            streams[o["name"]]["text"] += o["text"]
            continue
        if o.get("output_type") == "stream":
            streams[o["name"]] = o
        out.append(o)
    return out


def stable_ids(nb, old=None):
    """Give every cell an id that survives a rebuild, so that diffs show only real changes.

    A cell whose (type, source) is in the committed notebook ``old`` keeps that cell's id
    (first unused match, in order); a new or edited cell gets the first 8 hex digits of the
    SHA-1 of its type and source (jupytext would draw a random id on every read).
    """
    pool: dict = {}
    for c in (old.cells if old is not None else []):
        pool.setdefault((c.cell_type, c.source.strip()), []).append(c.get("id"))
    used: set = set()
    for c in nb.cells:
        key = (c.cell_type, c.source.strip())
        ids = [i for i in pool.get(key, []) if i and i not in used]
        cid = ids[0] if ids else hashlib.sha1(f"{key[0]}\n{key[1]}".encode()).hexdigest()[:8]
        n = 1
        while cid in used:  # identical new cells: a suffix
            cid, n = f"{cid[:8]}-{n}", n + 1
        c["id"] = cid
        used.add(cid)
    return nb


def unattended_env(base: dict | None = None) -> dict:
    """The environment of a notebook kernel that nobody watches (the build, nbval, the book).

    Fast mode unless ``AICON_FAST`` says otherwise; no ``MPLBACKEND`` (the inline backend must
    draw figures into the outputs); this checkout first on ``PYTHONPATH``; and tqdm's progress
    bars off (``TQDM_DISABLE``): they are written to stderr, and in a recorded run they are
    noise, not progress."""
    env = dict(os.environ if base is None else base)
    env.setdefault("AICON_FAST", "1")
    env.pop("MPLBACKEND", None)
    env["PYTHONPATH"] = str(HERE.parent) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("TQDM_DISABLE", "1")
    return env


def execute(nb, cwd: Path = HERE, timeout: int = 600, env: dict | None = None) -> float:
    """Run every cell of ``nb`` in place from a fresh ``python3`` kernel started in ``cwd``
    with :func:`unattended_env` (or ``env``); returns the seconds it took. A cell error raises
    ``nbclient.exceptions.CellExecutionError`` naming the cell."""
    from nbclient import NotebookClient

    nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
    t = time.perf_counter()
    NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}).execute(
        env=unattended_env() if env is None else env)
    return time.perf_counter() - t


def build(py: Path, timeout: int = 600) -> float:
    nb = jupytext.read(py)
    env = unattended_env()
    env["AICON_FAST"] = "1"
    dt = execute(nb, py.parent, timeout, env)
    out = py.with_suffix(".ipynb")
    old = nbformat.read(out, as_version=4) if out.exists() else None
    nbformat.write(stable_ids(strip(nb), old), out)
    return dt


def check(root: Path = HERE) -> list[str]:
    """Problems with the pairs: differing sources, or unchecked outputs committed."""
    problems = []
    for py in series(root):
        a, b = jupytext.read(py), nbformat.read(py.with_suffix(".ipynb"), as_version=4)
        if _sources(a) != _sources(b):
            problems.append(f"{py.name}: .py and .ipynb sources differ (run python notebooks/build.py {py.stem})")
        for c in b.cells:
            if c.cell_type == "code" and c.outputs and CHECK not in c.metadata.get("tags", []):
                problems.append(f"{py.stem}.ipynb: committed outputs in an unchecked cell: {c.source[:40]!r}")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    if args.check:
        problems = check()
        print("\n".join(problems) or f"{len(series())} notebook pairs agree")
        return 1 if problems else 0
    pys = [HERE / (n.removesuffix(".py").removesuffix(".ipynb") + ".py") for n in args.names] or series()
    for py in pys:
        print(f"{py.stem}: executed in {build(py):.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

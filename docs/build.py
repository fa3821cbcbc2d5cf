"""Build the HTML book of aicon-lite into ``out/book/`` (``bash scripts/docs.sh`` runs this).

    python docs/build.py                  # execute the notebooks (fast mode) or reuse the cache, then Sphinx
    python docs/build.py --executed DIR   # take the executed notebooks from DIR (e.g. the test suite's nbval run)
    python docs/build.py --out out/book --jobs 2

Steps, each timed:

1. Stage a Sphinx source folder (``out/book-src/``): the pages of ``docs/``, and every
   notebook of the series (``notebooks/build.py series()``, so a new notebook joins by
   itself), executed in fast mode (``AICON_FAST=1``) from a fresh kernel. Executed
   notebooks are cached in ``out/book-cache/`` under a key of the notebook, the package's
   sources and data, and ``environment.txt``: a rebuild after editing prose only re-renders.
   An executed notebook with an output that only a widget manager could show (the book
   loads none) is an error.
2. Run the Blocks World benchmark (``python -m aicon_lite.blocksworld benchmark``) for the
   reproduction report: the full paper set unless ``AICON_FAST`` is set (cached as well).
3. ``sphinx-build -W --keep-going -b html`` with ``docs/`` as the configuration folder:
   every warning fails the build, after all of them have been reported.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import nbformat

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
NOTEBOOKS = ROOT / "notebooks"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
#: what a page can show without a widget manager
STATIC_VIEWS = ("image/png", "image/jpeg", "image/svg+xml", "text/html", "text/markdown", "text/latex")
#: folders of the staged source that the build writes itself (pages from docs/ are copied beside them)
GENERATED = ("notebooks", "api", "_generated", "_nbfigures", "_results", "_files")


def notebook_tools():
    """``notebooks/build.py`` as a module (series, execute, unattended_env)."""
    spec = importlib.util.spec_from_file_location("notebooks_build", NOTEBOOKS / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _digest(paths, extra: str = "") -> str:
    h = hashlib.sha256(extra.encode())
    for p in sorted(paths):
        h.update(str(p.relative_to(ROOT)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def package_files(*parts: str) -> list[Path]:
    base = ROOT.joinpath("aicon_lite", *parts)
    return [p for p in base.rglob("*") if p.is_file() and p.suffix in (".py", ".json")]


def write_if_changed(path: Path, data: bytes) -> bool:
    """Write only changed files, so that Sphinx re-reads only what changed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists() and path.read_bytes() == data:
        return False
    path.write_bytes(data)
    return True


def widget_only_outputs(nb) -> list[str]:
    """Outputs of ``nb`` that only a widget manager can show: the book would render them empty."""
    bad = []
    for k, cell in enumerate(c for c in nb.cells if c.cell_type == "code"):
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if WIDGET_VIEW in data and not any(m in data for m in STATIC_VIEWS):
                bad.append(f"code cell {k + 1} ({cell.source.strip().splitlines()[-1][:60]!r})")
    return bad


def executed(py: Path, tools, executed_dir: Path | None, cache: Path) -> tuple[object, str]:
    """The executed notebook of ``py`` and where it came from."""
    name = py.stem
    if executed_dir is not None:
        path = executed_dir / f"{name}.ipynb"
        if not path.exists():
            raise SystemExit(f"{path} is missing: {executed_dir} has no executed copy of {name}")
        return nbformat.read(path, as_version=4), f"from {executed_dir}"
    src = py.with_suffix(".ipynb")
    key = _digest([src, ROOT / "environment.txt", *package_files()], "AICON_FAST=1")
    out, stamp = cache / f"{name}.ipynb", cache / f"{name}.key"
    if out.exists() and stamp.exists() and stamp.read_text() == key:
        return nbformat.read(out, as_version=4), "cached"
    nb = nbformat.read(src, as_version=4)
    for c in nb.cells:
        if c.cell_type == "code":
            c.outputs, c.execution_count = [], None
    env = tools.unattended_env()
    env["AICON_FAST"] = "1"
    dt = tools.execute(nb, NOTEBOOKS, timeout=900, env=env)
    nb.metadata["aicon_record"] = {"executor": "nbclient", "unrun": [], "seconds": round(dt, 1)}
    cache.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, out)
    stamp.write_text(key)
    return nb, f"executed in {dt:.1f} s"


def stage_pages(src: Path) -> None:
    """Copy the pages of docs/ (everything but the configuration, the extension and this script)."""
    keep = set()
    for p in DOCS.rglob("*"):
        rel = p.relative_to(DOCS)
        if p.is_dir() or rel.parts[0] in ("_ext", "__pycache__") or rel.name in ("conf.py", "build.py"):
            continue
        if rel.suffix == ".toml":  # configuration read from docs/ itself
            continue
        write_if_changed(src / rel, p.read_bytes())
        keep.add(rel)
    for p in src.rglob("*"):
        rel = p.relative_to(src)
        if p.is_file() and rel.parts[0] not in GENERATED and rel not in keep:
            p.unlink()


def stage_notebooks(src: Path, tools, executed_dir: Path | None, cache: Path) -> None:
    names = []
    for py in tools.series():
        t = time.perf_counter()
        nb, how = executed(py, tools, executed_dir, cache)
        bad = widget_only_outputs(nb)
        if bad:
            raise SystemExit(f"{py.stem}: outputs that only a widget manager can show (the book loads none; give "
                             f"the widget a static view, as InterconnectionPanel.show does): {'; '.join(bad)}")
        nb.metadata.pop("widgets", None)
        write_if_changed(src / "notebooks" / f"{py.stem}.ipynb", nbformat.writes(nb).encode())
        names.append(py.stem)
        print(f"  {py.stem}: {how} ({time.perf_counter() - t:.1f} s)", flush=True)
    for p in (src / "notebooks").glob("*.ipynb"):
        if p.stem not in names:
            p.unlink()


def stage_benchmark(src: Path, cache: Path) -> str:
    fast = os.environ.get("AICON_FAST", "0").lower() not in ("", "0", "false", "no")
    key = _digest(package_files("blocksworld") + package_files("core") + package_files("data", "blocksworld"),
                  f"fast={fast}")
    done = cache / f"blocksworld-{key}"
    if not (done / "table.md").exists():
        tmp = cache / "blocksworld-tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        env = dict(os.environ, AICON_FAST="1" if fast else "0")
        env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
        r = subprocess.run([sys.executable, "-m", "aicon_lite.blocksworld", "benchmark", "--out", str(tmp)],
                           cwd=ROOT, env=env, capture_output=True, text=True, timeout=1800)
        if r.returncode != 0:
            raise SystemExit(f"the Blocks World benchmark failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
        shutil.rmtree(done, ignore_errors=True)
        tmp.rename(done)
        how = "ran"
    else:
        how = "cached"
    for name in ("table.md", "fig2c.png"):
        write_if_changed(src / "_generated" / "blocksworld" / name, (done / name).read_bytes())
    return f"{how} ({'fast mode: 20 problems' if fast else 'full paper set'})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "book", help="HTML output folder")
    ap.add_argument("--src", type=Path, default=None, help="staged source folder (default: OUT-src)")
    ap.add_argument("--cache", type=Path, default=ROOT / "out" / "book-cache", help="executed notebooks, benchmark")
    ap.add_argument("--executed", type=Path, default=None, help="folder of executed notebooks to use as they are")
    ap.add_argument("--jobs", default="1", help="sphinx-build -j (default 1)")
    args = ap.parse_args(argv)
    out = args.out.resolve()
    src = (args.src or out.with_name(out.name + "-src")).resolve()
    t0 = time.perf_counter()
    tools = notebook_tools()

    print(f"staging {src}", flush=True)
    stage_pages(src)
    stage_notebooks(src, tools, args.executed.resolve() if args.executed else None, args.cache.resolve())
    t1 = time.perf_counter()
    print(f"Blocks World benchmark: {stage_benchmark(src, args.cache.resolve())} ({time.perf_counter() - t1:.1f} s)",
          flush=True)
    t2 = time.perf_counter()
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-j", str(args.jobs), "-b", "html",
           "-c", str(DOCS), "-d", str(out.with_name(out.name + "-doctrees")), str(src), str(out)]
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    r = subprocess.run(cmd, cwd=ROOT, env=env)
    t3 = time.perf_counter()
    print(f"sphinx-build: {t3 - t2:.1f} s; total {t3 - t0:.1f} s (staging {t1 - t0:.1f} s)", flush=True)
    if r.returncode != 0:
        print(f"the book did not build (sphinx-build exit {r.returncode}); the warnings above say why", file=sys.stderr)
        return r.returncode
    print(f"wrote {out / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Turn the jupytext assignment sources into an nbgrader course directory.

    python notebooks/assignments/build_course.py COURSE_DIR     # all a*_*.py
    cd COURSE_DIR && /path/to/aicon-lite/.venv/bin/nbgrader generate_assignment a1_steepest_selection

Each ``aN_name.py`` (jupytext percent, nbgrader metadata in the cell headers)
becomes ``COURSE_DIR/source/aN_name/aN_name.ipynb``; ``nbgrader_config.py`` is
written next to it. Then use nbgrader's own commands: ``generate_assignment``
(release without solutions and hidden tests), ``autograde``, ``export``.

nbgrader calls the ``alembic`` command of its environment when it creates its
database; without the virtual environment's ``bin`` on ``PATH`` that fails with
``FileNotFoundError: 'alembic'``. The ``nbgrader_config.py`` written here puts the
running interpreter's ``bin`` folder on ``PATH`` first, so the venv's ``nbgrader``
works from any shell.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import jupytext
import nbformat

HERE = Path(__file__).resolve().parent

CONFIG = '''import os
import sys

# nbgrader runs the `alembic` command of its own environment to set up its database;
# put that environment's bin folder on PATH, so that calling .venv/bin/nbgrader works
# without activating the virtual environment.
os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", "")

c = get_config()  # noqa: F821 - provided by nbgrader
c.CourseDirectory.course_id = "aicon-lite"
c.CourseDirectory.root = {root!r}
c.Execute.timeout = 300
c.ClearSolutions.code_stub = {{"python": "# YOUR CODE HERE\\nraise NotImplementedError()"}}
'''


def assignments() -> list[Path]:
    return sorted(HERE.glob("a[0-9]*_*.py"))


def build(course: Path, names=None) -> list[str]:
    course = Path(course).resolve()
    course.mkdir(parents=True, exist_ok=True)
    (course / "nbgrader_config.py").write_text(CONFIG.format(root=str(course)))
    out = []
    for py in assignments():
        if names and py.stem not in names:
            continue
        nb = jupytext.read(py)
        nb.metadata.pop("jupytext", None)
        nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
        dest = course / "source" / py.stem
        dest.mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, dest / f"{py.stem}.ipynb")
        out.append(py.stem)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("course")
    ap.add_argument("names", nargs="*")
    a = ap.parse_args(argv)
    for n in build(Path(a.course), a.names):
        print("source/" + n)
    nbgrader = Path(sys.executable).parent / "nbgrader"
    print(f"next: cd {Path(a.course).resolve()} && {nbgrader} generate_assignment NAME")
    return 0


if __name__ == "__main__":
    sys.exit(main())

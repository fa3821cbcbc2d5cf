"""Course assignments: with nbgrader's own CLI, headless, in a temporary course directory.

For every ``notebooks/assignments/aN_*.py``: ``nbgrader generate_assignment`` releases it
without solutions and without hidden tests; ``nbgrader autograde`` gives the
instructor's solution full marks and the released stub zero; ``nbgrader export``
reports the scores. nbgrader runs without the venv's ``bin`` on ``PATH`` (as from a shell
that did not activate it): the course's ``nbgrader_config.py`` must make that work.

Each assignment also has plausible wrong solutions in ``tests/assignment_wrong/aN_*.py``
(the instructor's solution with one function replaced, see that folder's README); each
must score below full marks, and exactly the score its file states. They are graded by
:func:`grade`, which runs the source notebook's cells (hidden tests included) in one
namespace and scores a grade cell like nbgrader does: its points if it raises nothing
and writes nothing to stderr, else 0. That this matches nbgrader is checked on the
solution, the stub and one wrong solution, which also go through ``nbgrader autograde``.
"""

import contextlib
import csv
import importlib.util
import io
import linecache
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
ASSIGN = ROOT / "notebooks" / "assignments"
WRONG = Path(__file__).resolve().parent / "assignment_wrong"
BIN = Path(sys.executable).parent
#: wrong solutions that nbgrader itself also autogrades (to check :func:`grade` against it)
CROSS_CHECK = {"a1_steepest_selection": "a1_exact_ties"}


def _builder():
    spec = importlib.util.spec_from_file_location("build_course", ASSIGN / "build_course.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


builder = _builder()
NAMES = [p.stem for p in builder.assignments()]


def wrong_solutions(name: str) -> list[Path]:
    return sorted(WRONG.glob(f"{name.split('_')[0]}_*.py"))


def parse_wrong(path: Path) -> tuple[float, dict]:
    """(expected score, {solution cell grade_id: code appended to that cell}) of a wrong-solution file."""
    text = path.read_text()
    m = re.search(r"^EXPECTED_SCORE = ([0-9.]+)$", text, re.M)
    assert m, f"{path.name}: no EXPECTED_SCORE line"
    parts = re.split(r"^# %% (\S+)\n", text, flags=re.M)
    overrides = dict(zip(parts[1::2], parts[2::2]))
    assert overrides, f"{path.name}: no '# %% <grade_id>' section"
    return float(m.group(1)), overrides


def _meta(cell) -> dict:
    return cell.metadata.get("nbgrader", {})


def source_notebook(name: str):
    return jupytext.read(ASSIGN / f"{name}.py")


def submission(name: str, overrides: dict):
    """The source notebook with code appended to solution cells (what a student's wrong answer runs as)."""
    nb = source_notebook(name)
    ids = {_meta(c).get("grade_id") for c in nb.cells if _meta(c).get("solution")}
    unknown = set(overrides) - ids
    assert not unknown, f"{name}: no solution cells {sorted(unknown)} (solution cells: {sorted(ids)})"
    for c in nb.cells:
        gid = _meta(c).get("grade_id")
        if gid in overrides:
            c.source = c.source + "\n\n" + overrides[gid]
    return nb


def grade(nb) -> tuple[float, float, dict]:
    """Run every code cell in one fresh namespace; (score, max score, {grade_id: points}) as nbgrader scores them."""
    ns: dict = {"__name__": "__main__"}
    points, got = 0.0, {}
    for k, c in enumerate(nb.cells):
        if c.cell_type != "code":
            continue
        out, err = io.StringIO(), io.StringIO()
        ok = True
        fname = f"<assignment-cell-{id(nb)}-{k}>"  # in linecache, so that inspect.getsource works as in a kernel
        linecache.cache[fname] = (len(c.source), None, c.source.splitlines(True), fname)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                exec(compile(c.source, fname, "exec"), ns)
            except Exception:  # noqa: BLE001 - a failing cell scores 0, like nbgrader's error output
                ok = False
        if _meta(c).get("grade") and not _meta(c).get("solution"):
            pts = float(_meta(c)["points"])
            points += pts
            got[_meta(c)["grade_id"]] = pts if ok and not err.getvalue() else 0.0
    return sum(got.values()), points, got


def _nbgrader(course, env, *args):
    r = subprocess.run([str(BIN / "nbgrader"), *args], cwd=course, env=env, capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, f"nbgrader {' '.join(args)} failed:\n{r.stdout[-3000:]}\n{r.stderr[-5000:]}"
    return r


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """A built course: released, submissions autograded, grades exported; returns (dir, grades)."""
    tmp = tmp_path_factory.mktemp("course")
    course, home = tmp / "course", tmp / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("JUPYTER", "MPLBACKEND"))}
    env.update(HOME=str(home), JUPYTER_CONFIG_DIR=str(home / ".jupyter"), JUPYTER_DATA_DIR=str(home / "data"),
               JUPYTER_RUNTIME_DIR=str(home / "runtime"),
               PATH=os.pathsep.join(d for d in env.get("PATH", "").split(os.pathsep) if Path(d) != BIN),
               PYTHONPATH=str(ROOT) + os.pathsep + env.get("PYTHONPATH", ""))
    assert builder.build(course) == NAMES
    _nbgrader(course, env, "generate_assignment", "*", "--force")  # one call for all: each start costs seconds
    for name in NAMES:
        for student, src in (("solution", course / "source"), ("stub", course / "release")):
            dest = course / "submitted" / student / name
            dest.mkdir(parents=True)
            shutil.copy(src / name / f"{name}.ipynb", dest / f"{name}.ipynb")
        if name in CROSS_CHECK:  # the release with the wrong answer filled in, as a student would submit it
            _, overrides = parse_wrong(WRONG / f"{CROSS_CHECK[name]}.py")
            wrong = submission(name, overrides)
            nb = nbformat.read(course / "release" / name / f"{name}.ipynb", as_version=4)
            by_id = {_meta(c).get("grade_id"): c.source for c in wrong.cells}
            for c in nb.cells:
                if _meta(c).get("solution"):
                    c.source = by_id[_meta(c)["grade_id"]]
            dest = course / "submitted" / "wrong" / name
            dest.mkdir(parents=True)
            nbformat.write(nb, dest / f"{name}.ipynb")
    _nbgrader(course, env, "autograde", "*", "--force")
    _nbgrader(course, env, "export", "--to", str(tmp / "grades.csv"))
    with open(tmp / "grades.csv") as f:
        grades = {(r["assignment"], r["student_id"]): r for r in csv.DictReader(f)}
    return course, grades


def test_at_least_five_assignments():
    assert len(NAMES) >= 5, NAMES


@pytest.mark.parametrize("name", NAMES)
def test_hidden_tests_and_solutions_are_absent_from_release(course, name):
    course_dir, _ = course
    src = (course_dir / "source" / name / f"{name}.ipynb").read_text()
    rel_nb = nbformat.read(course_dir / "release" / name / f"{name}.ipynb", as_version=4)
    rel = "\n".join(c.source for c in rel_nb.cells)
    assert "BEGIN HIDDEN TESTS" in src and "BEGIN SOLUTION" in src, "the source must have hidden tests and solutions"
    for marker in ("HIDDEN TESTS", "BEGIN SOLUTION", "END SOLUTION"):
        assert marker not in rel, f"{marker!r} leaked into the release of {name}"
    hidden_lines = []
    for c in nbformat.reads(src, as_version=4).cells:
        s = c.source
        while "### BEGIN HIDDEN TESTS" in s:
            block = s.split("### BEGIN HIDDEN TESTS", 1)[1].split("### END HIDDEN TESTS", 1)[0]
            hidden_lines += [ln.strip() for ln in block.splitlines() if ln.strip() and not ln.strip().startswith("#")]
            s = s.split("### END HIDDEN TESTS", 1)[1]
    assert hidden_lines
    leaked = [ln for ln in hidden_lines if ln in rel.splitlines() or f"    {ln}" in rel]
    assert not [ln for ln in leaked if ln not in {"pass"}], f"hidden test lines in the release: {leaked[:3]}"
    assert "raise NotImplementedError()" in rel


@pytest.mark.parametrize("name", NAMES)
def test_solution_full_marks_stub_zero(course, name):
    _, grades = course
    sol, stub = grades[(name, "solution")], grades[(name, "stub")]
    assert float(sol["max_score"]) > 0
    assert float(sol["score"]) == float(sol["max_score"]), f"solution of {name}: {sol['score']}/{sol['max_score']}"
    assert float(stub["score"]) == 0.0, f"released stub of {name} scored {stub['score']}"


@pytest.mark.parametrize("name", NAMES)
def test_in_process_grading_matches_nbgrader(course, name):
    """:func:`grade` gives the solution and the released stub the scores nbgrader gave them."""
    course_dir, grades = course
    score, top, _ = grade(source_notebook(name))
    assert (score, top) == (float(grades[(name, "solution")]["score"]), float(grades[(name, "solution")]["max_score"]))
    stub = source_notebook(name)
    rel = nbformat.read(course_dir / "release" / name / f"{name}.ipynb", as_version=4)
    rel_src = {_meta(c).get("grade_id"): c.source for c in rel.cells if _meta(c).get("solution")}
    for c in stub.cells:
        if _meta(c).get("solution"):
            c.source = rel_src[_meta(c)["grade_id"]]
    assert grade(stub)[0] == float(grades[(name, "stub")]["score"]) == 0.0
    if name in CROSS_CHECK:
        expected, overrides = parse_wrong(WRONG / f"{CROSS_CHECK[name]}.py")
        assert float(grades[(name, "wrong")]["score"]) == grade(submission(name, overrides))[0] == expected


def _wrong_cases():
    return [pytest.param(name, path, id=path.stem) for name in NAMES for path in wrong_solutions(name)]


def test_every_assignment_has_wrong_solutions():
    for name in NAMES:
        assert len(wrong_solutions(name)) >= 3, f"{name}: fewer than 3 wrong solutions in {WRONG}"


@pytest.mark.parametrize("name, path", _wrong_cases())
def test_wrong_solution_scores_below_full(name, path):
    expected, overrides = parse_wrong(path)
    score, top, per_cell = grade(submission(name, overrides))
    assert score < top, f"{path.name} got full marks {score}/{top}: the tests do not catch it"
    assert score == expected, f"{path.name}: {score}/{top} (expected {expected}); per cell {per_cell}"

"""The notebook series: every built notebook passes nbval (lax mode, checked cells), pairs agree,
and no cell of an executed notebook writes to stderr or fails.

Each ``notebooks/NN_*.ipynb`` runs in its own ``python -m pytest --nbval-lax`` subprocess
from a fresh kernel of this environment, in fast mode unless ``AICON_FAST`` says
otherwise, with the sanitizer ``notebooks/nbval_sanitize.cfg``. Cells tagged
``nbval-check-output`` are compared with the outputs committed in the .ipynb. The run
is the session's ``notebook_runs`` fixture (``tests/conftest.py``): its executed copy
is what the stderr check reads and what the HTML book renders.
"""

import pytest
from conftest import NB, load_build

build = load_build()
SERIES = [p.with_suffix(".ipynb") for p in build.series()]


#: Notebooks known to write to stderr today, with the cause; each is an expected failure
#: (strict: once the notebook is clean, the test fails until its entry is removed here).
#: (None today: the episode video's ffmpeg used to be started with a preexec_fn, which ran JAX's
#: at-fork warning; aicon_lite.drawer.render now starts it without one.)
KNOWN_STDERR: dict[str, str] = {}


def nbval_env():
    """The environment of the nbval kernels (``notebooks/build.py unattended_env``)."""
    return build.unattended_env()


def test_series_is_not_empty_and_pairs_agree():
    assert [p.stem for p in SERIES][:2] == ["00_overview", "01_gradients_on_a_graph"]
    assert build.check() == []


def test_rebuild_keeps_cell_ids():
    """A rebuild reuses the committed ids of unchanged cells; new cells get content ids."""
    import jupytext
    import nbformat

    py = NB / "00_overview.py"
    old = nbformat.read(py.with_suffix(".ipynb"), as_version=4)
    fresh = jupytext.read(py)  # random ids
    ids = [c["id"] for c in build.stable_ids(fresh, old).cells]
    assert ids == [c["id"] for c in old.cells]
    fresh.cells.insert(1, nbformat.v4.new_markdown_cell("a new cell"))
    fresh.cells.append(nbformat.v4.new_markdown_cell("a new cell"))
    again = [c["id"] for c in build.stable_ids(fresh, old).cells]
    assert again[0] == ids[0] and again[2:-1] == ids[1:]
    assert again[1] != again[-1] and len(set(again)) == len(again)
    assert build.stable_ids(jupytext.read(py), None).cells[0]["id"] == build.stable_ids(jupytext.read(py)).cells[0]["id"]
    nbformat.validate(build.stable_ids(fresh, old))


def test_checked_outputs_keep_one_stream_per_name():
    """A checked cell's stdout split over several messages is stored as one, where it first
    appeared, like nbval's own comparison; other outputs keep their order."""
    import nbformat

    v4 = nbformat.v4
    cell = v4.new_code_cell("print(1); display(2); print(3)", metadata={"tags": [build.CHECK]})
    cell.outputs = [v4.new_output("stream", name="stdout", text="1\n"),
                    v4.new_output("display_data", data={"text/plain": "2"}),
                    v4.new_output("stream", name="stderr", text="w\n"),
                    v4.new_output("stream", name="stdout", text="3\n")]
    nb = build.strip(v4.new_notebook(cells=[cell]))
    outs = nb.cells[0].outputs
    assert [(o.output_type, o.get("name"), o.get("text")) for o in outs] == [
        ("stream", "stdout", "1\n3\n"), ("display_data", None, None), ("stream", "stderr", "w\n")]
    nbformat.validate(nb)


def test_placeholders_are_marked():
    for py in build.placeholders():
        assert "PLACEHOLDER" in py.read_text(), f"{py.name} has no .ipynb and is not marked as a placeholder"


@pytest.mark.parametrize("nb", SERIES, ids=[p.stem for p in SERIES])
def test_notebook_nbval(nb, notebook_runs):
    r = notebook_runs.run(nb)
    assert r.returncode == 0, f"nbval failed for {nb.name}:\n{r.stdout[-6000:]}\n{r.stderr[-3000:]}"
    assert " passed" in r.stdout and "failed" not in r.stdout, r.stdout[-3000:]


def stderr_and_errors(nb) -> list[str]:
    """Every output of an executed notebook that is a stderr stream or an error, as 'cell k: text'."""
    found, k = [], 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        k += 1
        for o in cell.get("outputs", []):
            if o.get("output_type") == "error":
                found.append(f"cell {k}: {o['ename']}: {o['evalue']}")
            elif o.get("output_type") == "stream" and o.get("name") == "stderr":
                found.append(f"cell {k}: stderr: {o['text'].strip()[:500]}")
    return found


def _stderr_params():
    for p in SERIES:
        marks = [pytest.mark.xfail(strict=True, reason=KNOWN_STDERR[p.stem])] if p.stem in KNOWN_STDERR else []
        yield pytest.param(p, id=p.stem, marks=marks)


@pytest.mark.parametrize("nb", list(_stderr_params()))
def test_notebook_writes_no_warnings_or_errors(nb, notebook_runs):
    """No cell of the nbval-executed notebook wrote to stderr (a warning, a progress bar) or failed."""
    import nbformat

    r = notebook_runs.run(nb)
    assert r.executed is not None, f"nbval wrote no executed copy of {nb.name}:\n{r.stdout[-3000:]}"
    executed = nbformat.read(r.executed, as_version=4)
    assert not executed.metadata["aicon_record"]["unrun"], f"cells that did not run: {executed.metadata}"
    found = stderr_and_errors(executed)
    assert not found, f"{nb.name} writes to stderr or fails:\n" + "\n".join(found)


def test_stderr_check_finds_warnings_and_errors():
    """The check above against hand-made outputs: stderr and errors are found, stdout and figures are not."""
    import nbformat

    v4 = nbformat.v4
    cells = [v4.new_markdown_cell("# t"), v4.new_code_cell("print(1)"), v4.new_code_cell("warn"),
             v4.new_code_cell("1/0")]
    cells[1].outputs = [v4.new_output("stream", name="stdout", text="1\n"),
                        v4.new_output("display_data", data={"image/png": "iVBORw0KGgo=", "text/plain": "<Figure>"})]
    cells[2].outputs = [v4.new_output("stream", name="stderr", text="x.py:3: RuntimeWarning: careful\n")]
    cells[3].outputs = [v4.new_output("error", ename="ZeroDivisionError", evalue="division by zero", traceback=[])]
    assert stderr_and_errors(v4.new_notebook(cells=cells)) == [
        "cell 2: stderr: x.py:3: RuntimeWarning: careful", "cell 3: ZeroDivisionError: division by zero"]


def test_toy_panel_reruns_on_every_toggle():
    """The widget panel without a front end: each toggle re-runs and changes the result line."""
    from aicon_lite.widgets import active_interconnections, toy_panel

    panel = toy_panel(steps=80)
    assert active_interconnections(panel.compiled) == ["passable"] and list(panel.toggles) == ["passable"]
    panel.show()
    assert "steepest, passive=[]: goal reached" in panel.text
    panel.toggles["passable"].value = False
    assert "passive=['passable']: step bound 80 reached" in panel.text
    assert panel.toggles["passable"].description == "passable: passive"
    panel.toggles["passable"].value = True
    panel.mode.value = "sum"
    assert "sum, passive=[]: goal reached" in panel.text
    assert panel.last[2].path.tolist() == [-1] * len(panel.last[2].path)

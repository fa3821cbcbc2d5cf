"""The HTML book: built from this session's executed notebooks, then read in a real browser.

The book (``docs/build.py``, what ``bash scripts/docs.sh`` runs) is built with Sphinx
``-W --keep-going`` from the notebooks that the nbval tests executed in this session
(``notebook_runs`` in ``conftest.py``: each notebook runs once for both), so the
notebooks are not executed a second time. The built site is served on 127.0.0.1 and
opened in headless Debian Chromium (PyPI ``playwright``): every notebook page and the
pages around the course must show all their images (``naturalWidth > 0``), the episode
video must load its metadata, the widget panels must show their first run as an image,
equations must be typeset, no script may fail, and no page may request anything from
outside localhost. Every wait is bounded. Screenshots go to ``$AICON_SCREENSHOTS/book``
(default: the test's temp dir). Skips only when ``/usr/bin/chromium`` is missing outside
CI; with ``CI=true`` a missing browser fails.

The tests without a browser check the book's own tools: names in the pages exist in the
package, cell references find exactly one cell, and outputs that only a widget manager
could show are refused.
"""

from __future__ import annotations

import functools
import http.server
import importlib.util
import os
import pkgutil
import re
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace
from urllib.parse import urlparse

import nbformat
import pytest
from conftest import load_build
from test_browser_widgets import ARGS, CHROMIUM, IN_CI

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = ["index", "paper_map", "gallery", "reproduction", "instructor", "api"]
LOCAL_HOSTS = {"127.0.0.1", "localhost", "::1", "[::1]"}


def _module(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def book(notebook_runs, tmp_path_factory):
    """The book built from this session's nbval runs: its HTML folder, the series, the build log."""
    series = [p.with_suffix(".ipynb") for p in load_build().series()]
    executed = notebook_runs.all(series)
    tmp = tmp_path_factory.mktemp("book")
    env = dict(os.environ)
    env.setdefault("AICON_FAST", "1")
    cmd = [sys.executable, str(DOCS / "build.py"), "--executed", str(executed), "--out", str(tmp / "html"),
           "--cache", str(tmp / "cache")]
    t = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=1800)
    print(f"book build: {time.perf_counter() - t:.1f} s\n{r.stdout[-2000:]}")
    assert r.returncode == 0, f"the book did not build:\n{r.stdout[-4000:]}\n{r.stderr[-8000:]}"
    return SimpleNamespace(html=tmp / "html", series=[p.stem for p in series], log=r.stdout)


def documented_modules() -> list[str]:
    conf = _module("book_conf", DOCS / "conf.py")
    mods = []
    for pkg in conf.API_PACKAGES:
        path = ROOT.joinpath(*pkg.split("."))
        mods += [f"{pkg}.{m.name}" for m in pkgutil.iter_modules([str(path)])
                 if m.name != "__main__" and f"{pkg}.{m.name}" not in conf.API_EXCLUDE]
    return mods


@pytest.mark.slow
def test_book_has_every_page(book):
    expected = PAGES + [f"notebooks/{n}" for n in book.series] + [f"api/{m}" for m in documented_modules()]
    missing = [p for p in expected if not (book.html / f"{p}.html").exists()]
    assert not missing, f"pages missing from the book: {missing}"
    repro = (book.html / "reproduction.html").read_text()
    folders = sorted(p.parent.name for p in (ROOT / "data" / "drawer" / "eval").glob("*/results.json"))
    assert folders and all(f"data/drawer/eval/{f}/" in repro for f in folders), folders
    assert repro.count("<table") >= len(folders) + 1  # one per result folder, plus Blocks World
    # every cell reference points at an existing page and section
    links = set()
    for page in book.html.glob("*.html"):
        links |= set(re.findall(r'class="aicon-nbcell[^"]*" href="([^"]+)"', page.read_text()))
    assert len(links) > 15, links
    for href in sorted(links):
        doc, _, anchor = href.partition("#")
        target = book.html / doc
        assert target.exists() and f'id="{anchor}"' in target.read_text(), f"cell reference to nowhere: {href}"
    print(f"{len(expected)} pages: " + ", ".join(expected))


def _serve(folder: Path):
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    class Server(http.server.ThreadingHTTPServer):
        def handle_error(self, request, client_address):
            if not isinstance(sys.exc_info()[1], ConnectionError):  # the browser left a page mid-transfer
                super().handle_error(request, client_address)

    server = Server(("127.0.0.1", 0), functools.partial(Quiet, directory=str(folder)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


IMAGES_DONE = """() => Promise.all([...document.images].map(i => i.complete ? null :
    new Promise(r => { i.addEventListener('load', r); i.addEventListener('error', r); })))"""
BROKEN_IMAGES = "() => [...document.images].filter(i => !(i.naturalWidth > 0)).map(i => i.currentSrc || i.src)"


@pytest.mark.browser
@pytest.mark.slow
def test_book_reads_offline_in_a_browser(book, tmp_path):
    if not CHROMIUM.exists():
        if IN_CI:
            pytest.fail(f"{CHROMIUM} is missing in CI (install Debian's chromium: .ci/run does)")
        pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium); the test runs in CI")
    from playwright.sync_api import sync_playwright

    shots = Path(os.environ.get("AICON_SCREENSHOTS", tmp_path)) / "book"
    shots.mkdir(parents=True, exist_ok=True)
    server = _serve(book.html)
    base = f"http://127.0.0.1:{server.server_address[1]}"
    pages = [f"notebooks/{n}" for n in book.series] + PAGES
    outside, errors, images, videos = [], [], {}, 0
    t0 = time.monotonic()
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=ARGS)
            try:
                page = browser.new_page(viewport={"width": 1300, "height": 1000})
                page.set_default_timeout(30_000)
                current = {"page": ""}

                def on_request(req):
                    url = urlparse(req.url)
                    if url.scheme in ("http", "https", "ws", "wss") and url.hostname not in LOCAL_HOSTS:
                        outside.append(f"{current['page']}: {req.url}")

                page.on("request", on_request)
                page.on("pageerror", lambda e: errors.append(f"{current['page']}: {e}"))
                for name in pages:
                    current["page"] = name
                    page.goto(f"{base}/{name}.html", wait_until="load", timeout=60_000)
                    page.wait_for_function(IMAGES_DONE, timeout=60_000)
                    broken = page.evaluate(BROKEN_IMAGES)
                    assert not broken, f"{name}: images that did not load: {broken}"
                    images[name] = page.evaluate("() => document.images.length")
                    for k in range(page.locator("video").count()):
                        page.wait_for_function(f"() => document.querySelectorAll('video')[{k}].readyState >= 1 "
                                               f"|| document.querySelectorAll('video')[{k}].error", timeout=60_000)
                        state = page.evaluate(f"() => {{ const v = document.querySelectorAll('video')[{k}]; "
                                              "return [v.readyState, v.error && v.error.code, v.duration]; }")
                        assert state[0] >= 1 and state[1] is None and state[2] > 0, f"{name}: video {k}: {state}"
                        videos += 1
                    assert page.locator('script[type="application/vnd.jupyter.widget-view+json"]').count() == 0, \
                        f"{name}: a widget view that needs a widget manager"
                    panels = page.locator("div.cell", has=page.locator("div.cell_input", has_text="panel.show()"))
                    for k in range(panels.count()):
                        assert panels.nth(k).locator("div.cell_output img").count() >= 1, \
                            f"{name}: a widget panel without its first-run figure"
                    if page.locator("span.math, div.math").count():
                        page.wait_for_function("() => document.querySelectorAll('.MathJax, .MathJax_Display, "
                                               "mjx-container').length > 0", timeout=30_000)
                    page.screenshot(path=str(shots / f"{name.replace('/', '_')}.png"))
            finally:
                browser.close()
    finally:
        server.shutdown()
    print(f"book in the browser: {time.monotonic() - t0:.1f} s, {sum(images.values())} images on {len(pages)} "
          f"pages, {videos} video(s); screenshots in {shots}")
    assert not outside, "requests outside localhost:\n" + "\n".join(outside[:20])
    assert not errors, "script errors:\n" + "\n".join(errors[:20])
    assert videos >= 1, "no video in the book (notebook 08 shows an episode)"
    notebook_images = sum(images[f"notebooks/{n}"] for n in book.series)
    assert notebook_images >= len(book.series), images


# -- the book's tools, without a browser ----------------------------------------------------------------
def _book_tools():
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        import aicon_book
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    return aicon_book


NAME = re.compile(r"(?<![\w.])aicon_lite(?:\.\w+)+")


def test_every_name_in_the_pages_exists():
    """Every dotted ``aicon_lite.`` name in the book's pages and configuration resolves in the package,
    so that a renamed function fails here as well as in the build (where each role is checked)."""
    resolves = _book_tools()._resolves
    names = {}
    for f in [*DOCS.glob("*.md"), *DOCS.glob("*.toml")]:
        for m in NAME.finditer(f.read_text()):
            names.setdefault(m.group(0), f.name)
    assert len(names) > 40, names  # the paper map alone names dozens
    missing = [f"{n} ({f})" for n, f in sorted(names.items()) if not _resolves_or_module(resolves, n)]
    assert not missing, f"names in docs/ that the package does not have: {missing}"
    assert not resolves("aicon_lite.core.select.no_such_function")


def _resolves_or_module(resolves, name: str) -> bool:
    return resolves(name) or importlib.util.find_spec(name) is not None


def _tiny_notebook(tmp_path: Path) -> SimpleNamespace:
    v4 = nbformat.v4
    nb = v4.new_notebook(cells=[
        v4.new_markdown_cell("# Title\n\ntext"), v4.new_code_cell("x = 1\nprint(x)"),
        v4.new_markdown_cell("## The `second` part"), v4.new_code_cell("y = x + 1"), v4.new_code_cell("y * 2  # x")])
    (tmp_path / "notebooks").mkdir()
    nbformat.write(nb, tmp_path / "notebooks" / "00_tiny.ipynb")
    return SimpleNamespace(srcdir=str(tmp_path), note_dependency=lambda p: None)


def test_cell_references_find_exactly_one_cell(tmp_path):
    tools = _book_tools()
    env = _tiny_notebook(tmp_path)
    hit = tools.find_cell(env, "00_tiny", "y = x + 1")
    assert hit["number"] == 2 and tools.plain_heading(hit["heading"]) == "The second part"
    assert tools.find_cell(env, "00_tiny", "print(x)")["heading"] == "Title"
    with pytest.raises(ValueError, match="in 0 code cells"):
        tools.find_cell(env, "00_tiny", "z = 3")
    with pytest.raises(ValueError, match=r"in 2 code cells \(cell 2, cell 3\)"):
        tools.find_cell(env, "00_tiny", "y")
    with pytest.raises(ValueError, match="no notebook '01_other'"):
        tools.find_cell(env, "01_other", "x")
    assert tools._same_title("The ‘second’ part — here", "The 'second' part - here")


def test_widget_only_outputs_are_refused_and_panels_pass():
    """An output that only a widget manager can render is refused; a panel's output (widget + PNG) is not."""
    from aicon_lite.widgets import toy_panel

    build = _module("docs_build", DOCS / "build.py")
    v4 = nbformat.v4
    view = {"application/vnd.jupyter.widget-view+json": {"model_id": "abc", "version_major": 2, "version_minor": 0}}
    bare = v4.new_code_cell("slider")
    bare.outputs = [v4.new_output("execute_result", data={**view, "text/plain": "IntSlider(value=0)"},
                                  execution_count=1)]
    panel = toy_panel(steps=20)
    bundle = panel.show()._repr_mimebundle_()
    assert {"application/vnd.jupyter.widget-view+json", "image/png", "text/plain"} <= set(bundle)
    assert bundle["text/plain"] == panel.text and panel.png.startswith(b"\x89PNG")
    shown = v4.new_code_cell("panel.show()")
    shown.outputs = [v4.new_output("execute_result", data=bundle, execution_count=2)]
    nb = v4.new_notebook(cells=[bare, shown])
    assert build.widget_only_outputs(nb) == ["code cell 1 ('slider')"]
    # the live widget's output area holds the same figure as data, not as display messages
    assert panel.out.outputs[0]["data"]["image/png"] == bundle["image/png"]


def test_relative_references_read_as_python_reads_them():
    """``:mod:`.network``` in a drawer docstring means the drawer's network module, not the core's."""
    tools = _book_tools()
    lines = ["one tick of the network (:mod:`.network`), see :func:`.step_scale` and :class:`.Nowhere`,",
             ":func:`aicon_lite.core.select.descend` stays."]
    tools.relative_references(None, "module", "aicon_lite.drawer.aicon.controller", None, {}, lines)
    assert lines == ["one tick of the network (:mod:`~aicon_lite.drawer.aicon.network`), see "
                     ":func:`~aicon_lite.drawer.aicon.controller.step_scale` and :class:`.Nowhere`,",
                     ":func:`aicon_lite.core.select.descend` stays."]
    field = ["Alias for field number 3"]
    tools.relative_references(None, "attribute", "aicon_lite.core.select.Selection.norm", None, {}, field)
    assert field == []

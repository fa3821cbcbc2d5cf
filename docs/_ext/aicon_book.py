"""Sphinx extension of the aicon-lite book: references into the executed notebooks and generated pages.

Roles and directives (MyST syntax in the pages of ``docs/``):

``{nbcell}`NN_name:needle```
    A link to the code cell of notebook ``NN_name`` whose source contains ``needle``
    (exactly one cell must): "NN, cell k", pointing at the notebook section the cell
    sits in. A needle that matches no cell, or several, fails the build, so a
    reference cannot silently outlive the cell it names.

``{notebook-figure}``
    An image output of such a cell (``:notebook:``, ``:cell:``, ``:image:`` 1-based
    among the cell's PNGs, ``:width:``), or a committed file (``:file:``, relative to
    the repository), with the directive's content as caption.

``{drawer-results}``
    The reproduction report of the drawer: every ``data/drawer/eval/*/results.json``
    folder, with the title and paragraph that ``docs/reproduction.toml`` gives it,
    its success table generated from ``results.json``, its plots and the
    ``summary.md`` that ``evaluate`` wrote.

``{blocksworld-benchmark}``
    The table and plot that ``python -m aicon_lite.blocksworld benchmark`` wrote
    for this build (``docs/build.py`` runs it into ``_generated/blocksworld``).

``{course-notebooks}``
    A table of the notebook series in the book (title from each notebook's first
    heading); notebooks that the page's text does not mention are listed as
    lacking notes.

``{api-modules}``
    A table of the modules of the API reference; their pages (``api/<module>.rst``,
    one ``automodule`` each, in reStructuredText) are written when the builder starts, from
    ``API_PACKAGES`` and ``API_EXCLUDE`` in ``conf.py``.

MathJax is copied from the ``jupyter-server-mathjax`` wheel into the book's
``_static/mathjax`` so that no page loads it from elsewhere.
"""

from __future__ import annotations

import base64
import hashlib
import html
import importlib
import json
import pkgutil
import re
import shutil
import tomllib
from pathlib import Path

import nbformat
from docutils import nodes
from docutils.parsers.rst import Directive, directives
from docutils.statemachine import StringList
from sphinx.util import logging

ROOT = Path(__file__).resolve().parents[2]
logger = logging.getLogger(__name__)
_NB_CACHE: dict = {}


# -- the executed notebooks -------------------------------------------------------------
def _notebook(env, name: str):
    """The executed notebook ``name`` staged for this build, or a clear error."""
    path = Path(env.srcdir) / "notebooks" / f"{name}.ipynb"
    if not path.exists():
        have = sorted(p.stem for p in (Path(env.srcdir) / "notebooks").glob("*.ipynb"))
        raise ValueError(f"no notebook {name!r} in the book (have: {', '.join(have)})")
    key = (str(path), path.stat().st_mtime_ns)
    if key not in _NB_CACHE:
        _NB_CACHE[key] = nbformat.read(path, as_version=4)
    env.note_dependency(str(path))
    return _NB_CACHE[key]


def _heading(source: str) -> str | None:
    for line in source.splitlines():
        m = re.match(r"#{1,6}\s+(.*\S)", line)
        if m:
            return m.group(1)
    return None


def plain_heading(md: str) -> str:
    """The text of a Markdown heading as the rendered title reads (no code ticks, emphasis, link targets)."""
    md = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", md)
    md = re.sub(r"\$([^$]*)\$", r"\1", md)
    return re.sub(r"[`*_]{1,2}(?=\S)|(?<=\S)[`*_]{1,2}", "", md).strip()


def find_cell(env, name: str, needle: str) -> dict:
    """The one code cell of notebook ``name`` whose source contains ``needle``.

    Returns its 1-based number among the code cells, the cell and the heading of the
    section it is in."""
    nb = _notebook(env, name)
    heading, hits, k = None, [], 0
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            heading = _heading(cell.source) or heading
        elif cell.cell_type == "code":
            k += 1
            if needle in cell.source:
                hits.append({"number": k, "cell": cell, "heading": heading})
    if len(hits) != 1:
        where = ", ".join(f"cell {h['number']}" for h in hits)
        raise ValueError(f"{name}: {needle!r} is in {len(hits)} code cells{' (' + where + ')' if hits else ''}; "
                         "a cell reference must match exactly one (give a longer piece of its source)")
    return hits[0]


def _split_ref(text: str) -> tuple[str, str]:
    name, sep, needle = text.partition(":")
    if not sep or not needle.strip():
        raise ValueError(f"{text!r}: write NN_notebook:piece of the cell's source")
    return name.strip(), needle.strip()


def nbcell_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    env = inliner.document.settings.env
    try:
        nb, needle = _split_ref(text)
        hit = find_cell(env, nb, needle)
    except ValueError as e:
        msg = inliner.reporter.error(f"nbcell: {e}", line=lineno)
        return [inliner.problematic(rawtext, rawtext, msg)], [msg]
    label = f"{nb[:2]}, cell {hit['number']}"
    ref = nodes.reference(rawtext, label, internal=True, refuri="#")
    ref["aicon_target"] = (f"notebooks/{nb}", plain_heading(hit["heading"]) if hit["heading"] else "")
    ref["classes"].append("aicon-nbcell")
    return [ref], []


def _same_title(rendered: str, heading: str) -> bool:
    """Titles equal up to punctuation, spacing and typography (smart quotes, dashes)."""
    def key(t):
        return re.sub(r"[\W_]+", " ", t).strip().lower()
    return key(rendered) == key(heading)


def resolve_nbcell_links(app, doctree, docname) -> None:
    """Point each ``nbcell`` link at its notebook page and the section its cell is in."""
    for ref in doctree.findall(nodes.reference):
        target = ref.get("aicon_target")
        if not target:
            continue
        doc, title = target
        uri = app.builder.get_relative_uri(docname, doc)
        anchor = ""
        if title:
            for sec in app.env.get_doctree(doc).findall(nodes.section):
                if sec.children and _same_title(sec[0].astext(), title):
                    anchor = "#" + sec["ids"][0]
                    break
            else:
                logger.warning(f"nbcell: no section {title!r} in {doc}", location=(docname, ref.line))
        ref["refuri"] = uri + anchor


# -- directives that write Markdown ---------------------------------------------------------
class _MarkdownDirective(Directive):
    """A directive whose output is generated Markdown, parsed in place (``headings``: it may open sections)."""

    headings = False

    def markdown(self) -> list[str]:
        raise NotImplementedError

    def run(self):
        try:
            lines = self.markdown()
        except (ValueError, FileNotFoundError, KeyError) as e:
            raise self.error(f"{self.name}: {e}") from e
        box = nodes.container(classes=[f"aicon-{self.name}"])
        self.state.nested_parse(StringList(lines, source=f"<{self.name}>"), self.content_offset, box,
                                match_titles=self.headings)
        return box.children


def _write_if_changed(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_bytes() != data:
        path.write_bytes(data)


class NotebookFigure(Directive):
    has_content = True
    option_spec = {"notebook": directives.unchanged, "cell": directives.unchanged,
                   "image": directives.positive_int, "file": directives.unchanged,
                   "width": directives.unchanged, "alt": directives.unchanged}

    def run(self):
        env = self.state.document.settings.env
        o = self.options
        try:
            if "file" in o:
                src = ROOT / o["file"]
                if not src.exists():
                    raise ValueError(f"{o['file']} does not exist in the repository")
                env.note_dependency(str(src))
                rel = Path("_files") / o["file"]
                _write_if_changed(Path(env.srcdir) / rel, src.read_bytes())
                link = None
            else:
                if "notebook" not in o or "cell" not in o:
                    raise ValueError("give :notebook: and :cell: (or :file:)")
                hit = find_cell(env, o["notebook"], o["cell"])
                pngs = [out["data"]["image/png"] for out in hit["cell"].outputs
                        if out.get("output_type") in ("display_data", "execute_result")
                        and "image/png" in out.get("data", {})]
                k = o.get("image", 1)
                if len(pngs) < k:
                    raise ValueError(f"{o['notebook']} cell {hit['number']} has {len(pngs)} images, not {k}")
                rel = Path("_nbfigures") / f"{o['notebook']}-cell{hit['number']}-{k}.png"
                _write_if_changed(Path(env.srcdir) / rel, base64.b64decode(pngs[k - 1]))
                link = f"{{nbcell}}`{o['notebook']}:{o['cell']}`"
        except ValueError as e:
            raise self.error(f"notebook-figure: {e}") from e
        fig = nodes.figure(classes=["aicon-figure"])
        img = nodes.image(uri="/" + rel.as_posix(), alt=o.get("alt", " ".join(self.content)[:120] or rel.stem))
        if "width" in o:
            img["width"] = o["width"]
        fig += img
        caption_lines = list(self.content) + ([f"(from {link})"] if link else [])
        if caption_lines:
            box = nodes.container()
            self.state.nested_parse(StringList(caption_lines), self.content_offset, box)
            cap = nodes.caption()
            for par in box.children:
                cap.extend(par.children if isinstance(par, nodes.paragraph) else [par])
                cap += nodes.Text(" ")
            fig += cap
        return [fig]


# -- reproduction report: drawer ---------------------------------------------------------------
def _rows(folder: Path) -> list[dict]:
    rows = json.loads((folder / "results.json").read_text())
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise ValueError(f"{folder / 'results.json'}: expected a list of trial rows")
    for k in ("controller", "condition", "success"):
        if any(k not in r for r in rows):
            raise ValueError(f"{folder / 'results.json'}: a row without {k!r}")
    return rows


def success_table(rows: list[dict]) -> list[str]:
    """Markdown: one row per condition, one column per controller, success k/N, % and 95% Wilson interval."""
    from aicon_lite.drawer.experiments import ABLATION_CONDITIONS, CONDITIONS, wilson

    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    known = [*CONDITIONS, *ABLATION_CONDITIONS]
    conditions = sorted(dict.fromkeys(r["condition"] for r in rows),
                        key=lambda c: (known.index(c) if c in known else len(known), c))
    out = ["| condition | " + " | ".join(f"`{c}`" for c in controllers) + " |",
           "|---|" + "---|" * len(controllers)]
    for cond in conditions:
        cells = []
        for c in controllers:
            cell = [r for r in rows if r["controller"] == c and r["condition"] == cond]
            if not cell:
                cells.append("–")
                continue
            k, n = sum(bool(r["success"]) for r in cell), len(cell)
            lo, hi = wilson(k, n)
            cells.append(f"{k}/{n} = {100 * k / n:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]")
        out.append(f"| {cond} | " + " | ".join(cells) + " |")
    return out


def _md_escape(text: str) -> str:
    return text.replace("<", "&lt;")


class DrawerResults(_MarkdownDirective):
    """Every committed drawer result folder, described by ``docs/reproduction.toml``: one section each."""

    headings = True

    def markdown(self) -> list[str]:
        env = self.state.document.settings.env
        cfg_path = Path(env.app.confdir) / "reproduction.toml"
        env.note_dependency(str(cfg_path))
        cfg = tomllib.loads(cfg_path.read_text())
        base = ROOT / cfg.get("results", "data/drawer/eval")
        described = {f["folder"]: f for f in cfg.get("folder", [])}
        present = sorted(p.parent.name for p in base.glob("*/results.json"))
        missing = [f for f in described if f not in present]
        if missing:
            raise ValueError(f"docs/reproduction.toml describes {', '.join(missing)}, which {base} does not have "
                             f"(folders with results.json: {', '.join(present) or 'none'})")
        order = [f for f in described if f in present] + [f for f in present if f not in described]
        lines: list[str] = []
        for name in order:
            folder = base / name
            entry = described.get(name, {})
            env.note_dependency(str(folder / "results.json"))
            rows = _rows(folder)
            lines += [f"### {entry.get('title', name)}", ""]
            if entry.get("text"):
                lines += [entry["text"].strip(), ""]
            else:
                lines += [":::{admonition} To be written by the drawer developer", ":class: warning",
                          f"No description of `{name}` yet: add a `[[folder]]` entry with `folder = \"{name}\"`, "
                          "a title and a paragraph to `docs/reproduction.toml`.", ":::", ""]
            lines += [f"`{folder.relative_to(ROOT)}/`: {len(rows)} trials. Success per condition "
                      "(k/N, %, 95% Wilson interval), generated from `results.json`:", ""]
            lines += success_table(rows) + [""]
            for png in sorted(folder.glob("*.png")):
                rel = Path("_results") / name / png.name
                _write_if_changed(Path(env.srcdir) / rel, png.read_bytes())
                env.note_dependency(str(png))
                lines += [f"![{name}: {png.stem}](/{rel.as_posix()})", ""]
            summary = folder / "summary.md"
            if summary.exists():
                env.note_dependency(str(summary))
                lines += ["<details><summary>The full table that <code>evaluate</code> wrote "
                          f"(<code>{summary.relative_to(ROOT)}</code>)</summary>", "",
                          *_md_escape(summary.read_text()).splitlines(), "", "</details>", ""]
        return lines


# -- reproduction report: Blocks World -----------------------------------------------------------
class BlocksWorldBenchmark(_MarkdownDirective):
    def markdown(self) -> list[str]:
        env = self.state.document.settings.env
        out = Path(env.srcdir) / "_generated" / "blocksworld"
        table, plot = out / "table.md", out / "fig2c.png"
        for p in (table, plot):
            if not p.exists():
                raise FileNotFoundError(f"{p} is missing: docs/build.py runs the benchmark before Sphinx")
            env.note_dependency(str(p))
        return [*table.read_text().splitlines(), "",
                "![Plan length against the optimal length, per problem](/_generated/blocksworld/fig2c.png)", ""]


# -- instructor guide: the series -----------------------------------------------------------------
class CourseNotebooks(_MarkdownDirective):
    def markdown(self) -> list[str]:
        env = self.state.document.settings.env
        page = Path(env.doc2path(env.docname)).read_text()
        lines = ["| notebook | title | run time in this build (fast mode) |", "|---|---|---|"]
        lacking = []
        for path in sorted((Path(env.srcdir) / "notebooks").glob("*.ipynb")):
            nb = _notebook(env, path.stem)
            title = next((_heading(c.source) for c in nb.cells if c.cell_type == "markdown" and _heading(c.source)),
                         path.stem)
            secs = nb.metadata.get("aicon_record", {}).get("seconds")
            took = f"{secs:.0f} s" if isinstance(secs, (int, float)) else "–"
            lines.append(f"| {{doc}}`{path.stem} <notebooks/{path.stem}>` | {plain_heading(title)} | {took} |")
            if path.stem not in page:
                lacking.append(path.stem)
        if lacking:
            lines += ["", ":::{admonition} No instructor notes yet", ":class: warning",
                      "These notebooks joined the series after this guide was written: "
                      + ", ".join(f"`{n}`" for n in lacking) + ".", ":::"]
        return lines


# -- API reference ----------------------------------------------------------------------------------
def api_modules(config) -> list[str]:
    """The documented modules: every module of ``API_PACKAGES`` but ``__main__`` and ``API_EXCLUDE``."""
    exclude = dict(config.aicon_api_exclude)
    mods = []
    for pkg in config.aicon_api_packages:
        p = importlib.import_module(pkg)
        for m in pkgutil.iter_modules(p.__path__):
            full = f"{pkg}.{m.name}"
            if m.name != "__main__" and full not in exclude:
                mods.append(full)
    unknown = [m for m in exclude if not any(m.startswith(pkg + ".") for pkg in config.aicon_api_packages)]
    if unknown:
        raise ValueError(f"API_EXCLUDE names modules outside API_PACKAGES: {unknown}")
    return mods


def write_api_pages(app) -> None:
    api = Path(app.srcdir) / "api"
    mods = api_modules(app.config)
    for m in mods:
        text = f"{m}\n{'=' * len(m)}\n\n.. automodule:: {m}\n   :members:\n"
        _write_if_changed(api / f"{m}.rst", text.encode())
    for old in api.glob("*"):
        if old.suffix != ".rst" or old.stem not in mods:
            old.unlink()


class ApiModules(_MarkdownDirective):
    def markdown(self) -> list[str]:
        config = self.state.document.settings.env.config
        lines = ["| module | what it holds |", "|---|---|"]
        for m in api_modules(config):
            doc = (importlib.import_module(m).__doc__ or "").strip().splitlines()
            first = _md_escape(doc[0]) if doc else ""
            lines.append(f"| {{py:mod}}`{m}` | {first.replace('|', '&#124;')} |")
        lines += ["", "```{toctree}", ":hidden:", "", *(f"api/{m}" for m in api_modules(config)), "```"]
        excluded = dict(config.aicon_api_exclude)
        if excluded:
            lines += ["", "Not documented here:", ""]
            lines += [f"- `{m}`: {html.escape(why)}" for m, why in excluded.items()]
        return lines


# -- docstrings: relative references ---------------------------------------------------------------
_RELATIVE = re.compile(r":(mod|func|class|meth|attr|data|obj|exc):`(~?)\.([A-Za-z_][\w.]*)`")


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


def relative_references(app, what, name, obj, options, lines) -> None:
    """Read ``:mod:`.network``` in a docstring of ``pkg.mod`` as Python reads ``from .network``.

    Sphinx resolves a leading dot by suffix search over every documented object, so a
    sibling module whose name another package also uses (``aicon_lite.core.network``,
    ``aicon_lite.drawer.network``) is ambiguous. The target is rewritten to the first of
    ``<module>.<name>`` and ``<package>.<name>`` that exists; others stay as written."""
    module = name if what == "module" else getattr(obj, "__module__", None) or name.rpartition(".")[0]
    package = module.rpartition(".")[0]

    def fix(m):
        for base in (module, package):
            if base and _resolves(f"{base}.{m.group(3)}"):
                return f":{m.group(1)}:`{m.group(2) or '~'}{base}.{m.group(3)}`"
        return m.group(0)

    lines[:] = [_RELATIVE.sub(fix, line) for line in lines]
    if len(lines) <= 2 and re.fullmatch(r"Alias for field number \d+", "".join(lines).strip()):
        lines[:] = []  # a NamedTuple field: its name and type say it all


# -- offline MathJax ------------------------------------------------------------------------------------
def copy_mathjax(app, exception) -> None:
    if exception is not None or app.builder.format != "html":
        return
    import jupyter_server_mathjax

    src = Path(jupyter_server_mathjax.__file__).parent / "static"
    dst = Path(app.outdir) / "_static" / "mathjax"
    if not (dst / "MathJax.js").exists():
        shutil.copytree(src, dst, dirs_exist_ok=True)


def setup(app):
    app.add_config_value("aicon_api_packages", [], "env")
    app.add_config_value("aicon_api_exclude", {}, "env")
    app.add_role("nbcell", nbcell_role)
    app.add_directive("notebook-figure", NotebookFigure)
    app.add_directive("drawer-results", DrawerResults)
    app.add_directive("blocksworld-benchmark", BlocksWorldBenchmark)
    app.add_directive("course-notebooks", CourseNotebooks)
    app.add_directive("api-modules", ApiModules)
    app.connect("builder-inited", write_api_pages)
    app.connect("autodoc-process-docstring", relative_references)
    app.connect("doctree-resolved", resolve_nbcell_links)
    app.connect("build-finished", copy_mathjax)
    # any change to this file re-reads every page (Sphinx otherwise keeps the pages it parsed before)
    env_version = int(hashlib.sha1(Path(__file__).read_bytes()).hexdigest()[:8], 16)
    return {"version": "1", "env_version": env_version, "parallel_read_safe": True, "parallel_write_safe": True}

"""Sphinx configuration of the aicon-lite book (Sphinx + MyST-NB + sphinx-book-theme).

Build it with ``bash scripts/docs.sh`` (or ``python docs/build.py``): that script
stages the pages of this folder and the executed notebook series into a source
folder under ``out/`` and runs ``sphinx-build -W --keep-going`` with this folder
as the configuration directory. The notebooks are never executed by Sphinx
(``nb_execution_mode = "off"``): ``docs/build.py`` hands them over executed.

The book is read offline: MathJax is served from the book's own ``_static``
folder (the ``jupyter-server-mathjax`` wheel ships it), the ipywidgets HTML
manager is not loaded at all (``nb_ipywidgets_js = {}``; every widget panel's
output carries a PNG of its first run, which is what the book shows), and the
theme bundles its fonts and icons.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(ROOT))

project = "aicon-lite"
author = "the aicon-lite authors"
copyright = "2026, the aicon-lite authors"  # noqa: A001 - Sphinx's name
html_title = "aicon-lite: no plan, steepest gradients"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "aicon_book",
]

#: Modules left out of the API reference, with the reason. Every module of
#: ``aicon_lite.core``, ``aicon_lite.blocksworld`` and ``aicon_lite.drawer`` that is not
#: listed here is documented (and must import cleanly and have valid docstring markup).
#: Command-line entry points (``__main__``) are left out everywhere: their options are
#: in the README.
API_PACKAGES = ["aicon_lite.core", "aicon_lite.blocksworld", "aicon_lite.drawer", "aicon_lite.drawer.aicon",
                "aicon_lite.drawer.figures"]
API_EXCLUDE: dict[str, str] = {}
aicon_api_packages, aicon_api_exclude = API_PACKAGES, API_EXCLUDE

exclude_patterns = ["_build", "**.ipynb_checkpoints", "jupyter_execute", "_generated", "_nbfigures", "_results",
                    "_files"]

# -- MyST and notebooks ------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
myst_update_mathjax = False   # MathJax 2 (below) takes its configuration from mathjax2_config
nb_execution_mode = "off"          # docs/build.py stages executed notebooks
nb_merge_streams = True
nb_ipywidgets_js: dict = {}        # no widget manager from a CDN: panels show their first run as a PNG
# A widget view cannot render without the widget manager: the next richest view of the
# same output (the panel's PNG) is shown instead.
nb_mime_priority_overrides = [("html", "application/vnd.jupyter.widget-view+json", None)]

# -- API reference -----------------------------------------------------------------
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": True, "member-order": "bysource"}
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = True
# Every reference into aicon_lite must resolve (the paper map's function names among them);
# references to other projects' objects (jax.Array, numpy, ...) are not checked offline.
nitpicky = True
nitpick_ignore_regex = [(r"py:.*", r"(?!aicon_lite\.).*")]
#: Broken references in docstrings of drawer modules that the book does not edit (the drawer
#: network is being rewritten; the planners belong to the drawer as well): each is ignored by
#: name, not the module. Remove an entry when its docstring or target is fixed.
DRAWER_BROKEN_REFERENCES = [
    ("py:func", "aicon_lite.core.ekf_update"),  # drawer/network.py: ekf_update lives in aicon_lite.core.estimators
    # drawer/controllers.py names drawer/baselines.py's BASELINES, a constant without a doc comment
    # (so the API reference has no entry for it)
    ("py:data", "aicon_lite.drawer.baselines.BASELINES"),
]
nitpick_ignore = list(DRAWER_BROKEN_REFERENCES)

# -- MathJax from the book itself ----------------------------------------------------
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"
# the wheel ships the STIX-Web fonts only
mathjax2_config = {"HTML-CSS": {"availableFonts": [], "preferredFont": None, "webFont": "STIX-Web", "imageFont": None},
                   "SVG": {"font": "STIX-Web"}}

# -- HTML ----------------------------------------------------------------------------
html_theme = "sphinx_book_theme"
html_theme_options = {
    "home_page_in_toc": True,
    "show_toc_level": 2,
    "use_download_button": True,
    "use_fullscreen_button": False,
}
html_last_updated_fmt = None  # no build date: the same sources give the same pages
html_show_sourcelink = False

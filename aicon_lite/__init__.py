"""aicon-lite: steepest-path gradient descent through networks of recursive estimators.

A teaching implementation of AICON (Active InterCONnect) after Mengers & Brock,
"No Plan but Everything Under Control", ICRA 2025.
"""

import os as _os
from importlib import resources as _resources
from pathlib import Path as _Path

__version__ = "0.1.0"

#: Package data shipped inside the package (drawer scenarios, Blocks World problem sets),
#: found through ``importlib.resources`` so that an installed wheel has it too.
DATA_DIR = _Path(str(_resources.files(__name__).joinpath("data")))
#: The repository's results folder (committed experiment results); only in a source checkout.
RESULTS_DIR = _Path(__file__).resolve().parents[1] / "data"


def results_dir(*parts: str) -> _Path:
    """A folder of committed results in the repository checkout; a clear error in an installed package."""
    p = RESULTS_DIR.joinpath(*parts)
    if not p.exists():
        raise FileNotFoundError(f"{p}: committed results live in the repository's data/ folder; "
                                "run from a checkout of aicon-lite (an installed package does not ship them)")
    return p


def fast_mode() -> bool:
    """True when ``AICON_FAST`` is set to a true value: heavy runs shrink (sizes, counts), code paths stay the same."""
    return _os.environ.get("AICON_FAST", "0").lower() not in ("", "0", "false", "no")

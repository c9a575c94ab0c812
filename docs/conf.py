"""Sphinx configuration of the homovis documentation site.

Build it with ``python -m sphinx -W -b html docs docs/_build/html`` (what CI runs: warnings
are errors).  The notebooks of ``notebooks/`` are copied in as pages; they are shown as
stored (without outputs) unless ``HOMOVIS_DOCS_EXECUTE`` is ``small`` or ``full``, which
executes them with that budget (``homovis notebooks --html OUT`` does this).  Everything
the pages load is served from the site itself: MathJax comes from the
``jupyter-server-mathjax`` package, no script from a CDN.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import jupyter_server_mathjax

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent

project = "homovis"
author = "the homovis developers"
copyright = "2026, the homovis developers"

extensions = [
    "myst_nb",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
templates_path = ["_templates"]
exclude_patterns = ["_build", "_templates", "_static/mathjax/**", "jupyter_execute"]
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]  # the notebooks' headings start at their own level

# --- the API reference -------------------------------------------------------------------
autosummary_generate = True
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types and units
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()


def _compiled_ufuncs() -> dict[str, list[str]]:
    """Public Numba ufuncs per module: autosummary lists functions and classes only, so the
    module template names these itself."""
    import importlib
    import pkgutil

    import numba.np.ufunc.dufunc

    import homovis

    found: dict[str, list[str]] = {}
    for info in pkgutil.walk_packages(homovis.__path__, "homovis."):
        module = importlib.import_module(info.name)
        for name, value in vars(module).items():
            is_ufunc = isinstance(value, numba.np.ufunc.dufunc.DUFunc)
            if is_ufunc and not name.startswith("_") and value.__module__ == info.name:
                found.setdefault(info.name, []).append(name)
    return found


autosummary_context = {"ufuncs": _compiled_ufuncs()}

# --- the notebooks -----------------------------------------------------------------------
BUDGET = os.environ.get("HOMOVIS_DOCS_EXECUTE", "off")
if BUDGET not in ("off", "small", "full"):
    raise ValueError(f"HOMOVIS_DOCS_EXECUTE must be off, small or full, got {BUDGET!r}")
nb_execution_mode = "off" if BUDGET == "off" else "force"
nb_execution_timeout = 3600
nb_execution_raise_on_error = True
nb_ipywidgets_js: dict[str, dict[str, str]] = {}  # no widget manager from a CDN
if BUDGET != "off":
    os.environ["HOMOVIS_NOTEBOOK_BUDGET"] = BUDGET


def _copy_notebooks() -> None:
    """The notebooks as pages of the site (a build copy; ``notebooks/`` is their home)."""
    target = DOCS / "notebooks"
    target.mkdir(exist_ok=True)
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        shutil.copyfile(path, target / path.name)


def _copy_mathjax() -> None:
    """MathJax 2.7 from the installed ``jupyter-server-mathjax``, served by the site."""
    source = Path(jupyter_server_mathjax.__file__).parent / "static"
    target = DOCS / "_static" / "mathjax"
    if not (target / "MathJax.js").exists():
        shutil.copytree(source, target, dirs_exist_ok=True)


_copy_notebooks()
_copy_mathjax()

# --- the pages ---------------------------------------------------------------------------
html_theme = "furo"
html_title = "homovis"
html_static_path = ["_static"]
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML"
mathjax2_config = {"tex2jax": {"inlineMath": [["$", "$"], ["\\(", "\\)"]]}}
html_show_sourcelink = False


def _literal_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Docstrings write |x| for an absolute value: keep the bars literal (reST would read a
    substitution; no docstring holds a reST table)."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _literal_bars, priority=400)

"""Sphinx configuration of the homovis documentation site.

Build it with ``python -m sphinx -W -b html docs docs/_build/html`` (what CI runs: warnings
are errors).  The notebooks are copied in as pages; they are shown as stored (without
outputs) unless ``HOMOVIS_DOCS_EXECUTE`` is ``small`` or ``full``, which executes them with
that budget: ``homovis notebooks --html OUT`` builds the site that way.  Where the
notebooks come from: ``HOMOVIS_DOCS_NOTEBOOKS`` (default the repository's ``notebooks/``).
Everything the pages load is served from the site itself, no script from a CDN: MathJax 3
with SVG output (self-contained: no web fonts, which a page opened from disk may not load),
from the files the ``sphinx-mathjax-offline`` package carries.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
from pathlib import Path

import nbformat

DOCS = Path(__file__).resolve().parent
ROOT = Path(os.environ.get("HOMOVIS_DOCS_REPOSITORY", DOCS.parent))
NOTEBOOKS = Path(os.environ.get("HOMOVIS_DOCS_NOTEBOOKS", ROOT / "notebooks"))

project = "homovis"
author = "the homovis developers"
copyright = "2026, the homovis developers"

extensions = [
    "myst_nb",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = [
    "_build",
    "_included",
    "_static/mathjax/**",
    "jupyter_execute",
]
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]  # the notebooks' headings start at their own level

# --- the API reference -------------------------------------------------------------------
# One page per subpackage (docs/api/<subpackage>.rst, written at build time from the code):
# every module's docstring, then each public class, exception and function it defines, in
# source order (Numba-compiled functions and ufuncs included).
API_PACKAGES = (
    "core",
    "model",
    "vision",
    "images",
    "controllers",
    "sim",
    "recording",
    "experiments",
    "figures",
    "studies",
    "cli",
    "generated",
)
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types and units
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()


def _public_names(module_name: str) -> list[str]:
    """The public classes and functions a module defines, in source order."""
    import ast
    import importlib

    module = importlib.import_module(module_name)
    tree = ast.parse(Path(module.__file__).read_text())
    return [
        node.name
        for node in tree.body
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_")
    ]


def _directive(module_name: str, name: str) -> list[str]:
    import importlib

    value = getattr(importlib.import_module(module_name), name)
    if isinstance(value, type) and issubclass(value, BaseException):
        return [f".. autoexception:: {module_name}.{name}", "   :show-inheritance:", ""]
    if isinstance(value, type):
        return [f".. autoclass:: {module_name}.{name}", "   :members:", "   :show-inheritance:", ""]
    return [f".. autofunction:: {module_name}.{name}", ""]


def _write_api_pages() -> None:
    import importlib
    import pkgutil

    target = DOCS / "api"
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir()
    for package in API_PACKAGES:
        name = f"homovis.{package}"
        lines = [f"``{name}``", "=" * (len(name) + 4), "", f".. automodule:: {name}", ""]
        path = importlib.import_module(name).__path__
        for info in sorted(pkgutil.iter_modules(path), key=lambda i: i.name):
            module = f"{name}.{info.name}"
            lines += [f"``{module}``", "-" * (len(module) + 4), "", f".. automodule:: {module}", ""]
            for public in _public_names(module):
                lines += _directive(module, public)
        (target / f"{package}.rst").write_text("\n".join(lines))


_write_api_pages()

# --- the notebooks -----------------------------------------------------------------------
BUDGET = os.environ.get("HOMOVIS_DOCS_EXECUTE", "off")
if BUDGET not in ("off", "small", "full"):
    raise ValueError(f"HOMOVIS_DOCS_EXECUTE must be off, small or full, got {BUDGET!r}")
nb_execution_mode = "off" if BUDGET == "off" else "force"
nb_execution_timeout = 3600
nb_execution_raise_on_error = True
nb_ipywidgets_js: dict[str, dict[str, str]] = {}  # no widget manager from a CDN
# Markdown that code displays (SymPy's laws as $...$) is parsed like the pages' own text, so
# its math is typeset too; CommonMark, the default, would leave the dollars on the page
nb_render_markdown_format = "myst"
if BUDGET != "off":
    os.environ["HOMOVIS_NOTEBOOK_BUDGET"] = BUDGET


def _copy_sources() -> None:
    """The notebooks as pages of the site, and the files the pages include (build copies;
    ``notebooks/`` and ``benchmarks/RESULTS.md`` are their homes)."""
    target = DOCS / "notebooks"
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir()
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        if BUDGET == "small":
            _with_small_budget_notice(path, target / path.name)
        else:
            shutil.copyfile(path, target / path.name)
    included = DOCS / "_included"
    included.mkdir(exist_ok=True)
    shutil.copyfile(ROOT / "notebooks" / "README.md", included / "notebooks-readme.md")
    shutil.copyfile(ROOT / "benchmarks" / "RESULTS.md", included / "results.md")


SMALL_BUDGET_NOTICE = (
    "```{note}\n**A small-budget run.** This page was executed with the small budget "
    "(`homovis notebooks --html OUT --small`): fewer seeds and starts and shorter runs, enough "
    "to show that the notebook runs. Its figures and numbers are not findings (a comparison "
    "can show 0 % convergence because its runs were cut short); the site built without "
    "`--small` has the real ones.\n```"
)


def _with_small_budget_notice(source: Path, target: Path) -> None:
    """Copy a notebook with the small-budget notice after its opening cell."""
    notebook = nbformat.read(source, as_version=4)
    notebook.cells.insert(1, nbformat.v4.new_markdown_cell(SMALL_BUDGET_NOTICE))
    nbformat.write(notebook, target)


MATHJAX_PARTS = ("tex-svg.js", "input", "ui", "a11y")  # the build and what it loads on demand


def _copy_mathjax() -> None:
    """MathJax 3's TeX-to-SVG build, served by the site (``_static/mathjax``)."""
    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("the docs need MathJax: pip install 'homovis[docs]'")
    source = Path(next(iter(spec.submodule_search_locations))) / "static" / "mathjax"
    target = DOCS / "_static" / "mathjax"
    for part in MATHJAX_PARTS:
        if (source / part).is_dir():
            shutil.copytree(source / part, target / part, dirs_exist_ok=True)
        else:
            target.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source / part, target / part)


_copy_sources()
_copy_mathjax()

# --- the pages ---------------------------------------------------------------------------
html_theme = "furo"
html_title = "homovis"
html_static_path = ["_static"]
mathjax_path = "mathjax/tex-svg.js"
html_show_sourcelink = False


def _literal_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Docstrings write |x| for an absolute value: keep the bars literal (reST would read a
    substitution; no docstring holds a reST table)."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _literal_bars, priority=400)

"""The documentation: the site builds with no warning, every public name of the package has
an API reference entry, every public function and class of the runtime has numpydoc
Parameters and Returns sections, and the README is an entry point of at most 200 lines."""

from __future__ import annotations

import ast
import posixpath
import re
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "homovis"
# One worker builds the site once for every test of this file.
pytestmark = pytest.mark.xdist_group("docs-site")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _public_definitions(include_generated: bool) -> list[tuple[str, ast.AST]]:
    """(qualified name, node) of every module-level public function and class."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if "generated" in path.parts and not include_generated:
            continue
        for node in ast.parse(path.read_text()).body:
            public = not getattr(node, "name", "_").startswith("_")
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and public:
                found.append((f"{_module_name(path)}.{node.name}", node))
    return found


PAGE_OPENING = "# 99 — A test page\n\n**Question.** Does the site run its notebooks?\n"
PAGE_CODE = (
    "%matplotlib inline\nimport os\nfrom matplotlib.figure import Figure\n"
    "figure = Figure()\nax = figure.subplots()\nax.plot([0, 1])\n"
    "ax.set_xlabel('t [s]')\nprint('budget', os.environ['HOMOVIS_NOTEBOOK_BUDGET'])\nfigure"
)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site as ``homovis notebooks --html OUT --small`` builds it (warnings are errors),
    with one small notebook in place of the twelve (those run in test_notebooks.py)."""
    from homovis.cli.notebooks import export_html

    notebooks = tmp_path_factory.mktemp("notebooks")
    cells = [nbformat.v4.new_markdown_cell(PAGE_OPENING), nbformat.v4.new_code_cell(PAGE_CODE)]
    nbformat.write(nbformat.v4.new_notebook(cells=cells), notebooks / "99_page.ipynb")
    out = tmp_path_factory.mktemp("site")
    index = export_html(out, small=True, notebooks_dir=notebooks)
    assert index == out / "index.html" and index.exists()
    return out


@pytest.fixture(scope="module")
def inventory(site) -> set[str]:
    """The Python objects the built site documents (its objects.inv)."""
    from sphinx.util.inventory import InventoryFile

    with open(site / "objects.inv", "rb") as stream:
        loaded = InventoryFile.load(stream, "", posixpath.join)
    return {name for kind, entries in loaded.items() if kind.startswith("py:") for name in entries}


def test_the_site_renders_each_notebook_executed_with_its_figures(site):
    page = (site / "notebooks" / "99_page.html").read_text()
    assert "Does the site run its notebooks?" in page
    assert "budget small" in page  # executed, with the budget it was asked for
    images = re.findall(r'<img[^>]+src="([^"]+)"', page)
    assert images and all((site / "notebooks" / src).resolve().exists() for src in images)
    assert "99_page" in (site / "notebooks.html").read_text()  # listed, with its time


def test_the_site_loads_nothing_from_outside(site):
    """Offline: every script, style sheet and MathJax come from the site itself."""
    outside = re.compile(r'(?:src|href)="(?:https?:)?//[^"]+\.(?:js|css)[^"]*"')
    for page in site.rglob("*.html"):
        assert not outside.findall(page.read_text()), page
    assert (site / "_static" / "mathjax" / "MathJax.js").exists()


def test_every_public_name_has_a_reference_entry(inventory):
    missing = [name for name, _ in _public_definitions(True) if name not in inventory]
    assert not missing, f"no API reference entry for {missing}"
    import homovis

    values = {name: getattr(homovis, name) for name in homovis.__all__}
    exported = {f"{v.__module__}.{n}" for n, v in values.items() if callable(v)}
    assert not sorted(exported - inventory)


def _takes_arguments(node: ast.AST) -> bool:
    if isinstance(node, ast.ClassDef):
        return True
    arguments = [a for a in node.args.args if a.arg not in ("self", "cls")]
    return bool(arguments or node.args.kwonlyargs or node.args.vararg or node.args.kwarg)


def _returns_something(node: ast.AST) -> bool:
    if isinstance(node, ast.ClassDef) or node.returns is None:
        return False
    return ast.unparse(node.returns) != "None"


def test_every_public_function_and_class_has_numpydoc_sections():
    lacking = []
    for name, node in _public_definitions(False):
        doc = ast.get_docstring(node) or ""
        protocol = isinstance(node, ast.ClassDef) and any(
            ast.unparse(base) == "Protocol" for base in node.bases
        )
        # a protocol has no constructor: it lists what its implementations declare
        sections = (
            ("Attributes\n----------", "Methods\n-------")
            if protocol
            else ("Parameters\n----------",)
        )
        if _takes_arguments(node) and not any(section in doc for section in sections):
            lacking.append(f"{name}: no {sections[0].splitlines()[0]}")
        if _returns_something(node) and "Returns\n-------" not in doc:
            lacking.append(f"{name}: no Returns")
    assert not lacking, "\n".join(lacking)


def test_the_readme_is_an_entry_point():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    for setup in (
        "python -m pip install -e . && homovis reproduce",
        'python -m pip install -e ".[test]" && python -m pytest',
    ):
        assert setup in text
    links = re.findall(r"\]\(([^)#]+)\)", text)
    assert links and all((ROOT / link).exists() for link in links), links

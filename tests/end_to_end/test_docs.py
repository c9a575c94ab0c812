"""The documentation: the site builds with no warning, every public name of the package has
an API reference entry, every public function and class of the runtime has numpydoc
Parameters and Returns sections, and the README is an entry point of at most 200 lines."""

from __future__ import annotations

import ast
import os
import posixpath
import re
import shutil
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


PAGE_OPENING = (
    "# 99 — A test page\n\n**Question.** Does the site run its notebooks?\n\n"
    "The outputs $h_{13}$ and $h_{33}$ of eq. (3).\n"
)
PAGE_CODE = (
    "%matplotlib inline\nimport os\nfrom matplotlib.figure import Figure\n"
    "from IPython.display import Markdown, display\n"
    "display(Markdown('$v = k_\\\\rho \\\\rho$ from SymPy'))\n"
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
    log = out.parent / "build-log.txt"
    with open(log, "w") as sink:  # what the build and its kernels print (file descriptor 2)
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            index = export_html(out, small=True, notebooks_dir=notebooks)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
    assert index == out / "index.html" and index.exists()
    return out


def test_the_build_prints_no_kernel_warning(site):
    # each kernel used to warn that TCP is unencrypted: 12 lines for 12 notebooks
    assert "without encryption" not in (site.parent / "build-log.txt").read_text()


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
    assert (site / "_static" / "mathjax" / "tex-svg.js").exists()


def test_a_small_budget_page_says_so(site):
    page = (site / "notebooks" / "99_page.html").read_text()
    assert "A small-budget run." in page and "not findings" in page
    assert "A small-budget run." not in (site / "index.html").read_text()


@pytest.fixture(scope="module")
def offline_browser(tmp_path_factory):
    """Debian's Chromium through Playwright, in a network namespace of its own (no network)."""
    chromium = shutil.which("chromium")
    if chromium is None:
        message = "the browser test needs Debian's chromium (apt install chromium)"
        if os.environ.get("HOMOVIS_REQUIRE_BROWSER"):  # .ci/run: a missing browser fails
            pytest.fail(message)
        pytest.skip(message)
    launcher = tmp_path_factory.mktemp("browser") / "chromium-offline"
    launcher.write_text(f'#!/bin/sh\nexec unshare -n {chromium} "$@"\n')
    launcher.chmod(0o755)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(launcher), args=["--no-sandbox"])
        yield browser
        browser.close()


@pytest.mark.parametrize("page", ["notebooks/99_page.html", "index.html", "reliability.html"])
def test_pages_render_offline_in_a_real_browser(site, offline_browser, page):
    tab = offline_browser.new_page()
    outside, failed = [], []
    tab.on("request", lambda r: r.url.startswith("file://") or outside.append(r.url))
    tab.on("requestfailed", lambda r: failed.append(r.url))
    tab.goto((site / page).as_uri())
    if tab.locator("script[src*='mathjax']").count():  # Sphinx loads MathJax where there is math
        tab.wait_for_function("window.MathJax && MathJax.startup && MathJax.startup.promise")
        tab.evaluate("MathJax.startup.promise")  # typesetting done
    images = tab.evaluate("Array.from(document.images).map(i => i.complete && i.naturalWidth)")
    styled = tab.evaluate("getComputedStyle(document.body).fontFamily")
    if page.startswith("notebooks/"):
        # the two outputs of the text and the law a cell displayed, typeset: no TeX left
        assert tab.locator("mjx-container").count() >= 3
        shown = "Array.from(document.querySelectorAll('.cell_output')).map(o => o.innerText)"
        assert not any("$" in text for text in tab.evaluate(shown))
        assert images and all(images)  # every figure drawn
    assert not outside and not failed, (outside, failed)
    assert "serif" in styled or "sans" in styled or "system-ui" in styled  # the theme's CSS
    tab.close()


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

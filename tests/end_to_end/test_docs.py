"""The documentation: the site builds with no warning, every public name of the package has
an API reference entry, every public function and class of the runtime has numpydoc
Parameters and Returns sections, and the README is an entry point of at most 200 lines."""

from __future__ import annotations

import ast
import posixpath
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "homovis"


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


@pytest.fixture(scope="module")
def inventory(tmp_path_factory) -> set[str]:
    """The Python objects the built site documents (its objects.inv)."""
    from sphinx.util.inventory import InventoryFile

    out = tmp_path_factory.mktemp("site")
    done = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
        + ["-d", str(out / "doctrees"), str(ROOT / "docs"), str(out / "html")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    with open(out / "html" / "objects.inv", "rb") as stream:
        loaded = InventoryFile.load(stream, "", posixpath.join)
    return {name for kind, entries in loaded.items() if kind.startswith("py:") for name in entries}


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

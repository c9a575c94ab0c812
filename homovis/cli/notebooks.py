"""Run every notebook and write them as a static HTML site: ``homovis notebooks --html OUT``.

For readers who will not run Jupyter: each notebook of ``notebooks/`` is executed (full budget
unless ``small``), converted with nbconvert, and listed on ``index.html`` with its opening
question and the time it took.  Needs the ``notebooks`` extra (nbclient, nbconvert) and a
source checkout (the notebooks are not part of the installed package).
"""

from __future__ import annotations

import html
import os
import time
from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

from homovis.core.validation import InputError

NOTEBOOKS_DIR = Path(__file__).resolve().parent.parent / "notebooks"
BUDGET_VARIABLE = "HOMOVIS_NOTEBOOK_BUDGET"


@dataclass(frozen=True)
class Page:
    """One exported notebook.

    Parameters
    ----------
    stem : str
        Its file name without suffix.
    title : str
        Its first heading.
    question : str
        The question its first cell states.
    seconds : float
        How long it took to execute [s].
    """

    stem: str
    title: str
    question: str
    seconds: float


def export_html(out: Path, small: bool = False, notebooks_dir: Path = NOTEBOOKS_DIR) -> Path:
    """Execute every notebook and write it as a static HTML page, with an index.

    Parameters
    ----------
    out : pathlib.Path
        The site's folder.
    small : bool
        The notebooks' small budget (a quick check, not the full experiments).
    notebooks_dir : pathlib.Path
        Where the notebooks are (a source checkout's ``notebooks/``).

    Returns
    -------
    pathlib.Path
        ``out/index.html``.

    Raises
    ------
    InputError
        Without the ``notebooks`` extra or without notebooks.
    """
    try:
        import nbformat
        from nbclient import NotebookClient
        from nbconvert import HTMLExporter
    except ImportError:
        raise InputError("exporting notebooks needs: pip install 'homovis[notebooks]'") from None
    paths = sorted(Path(notebooks_dir).glob("*.ipynb"))
    if not paths:
        raise InputError(f"no notebooks in {str(notebooks_dir)!r} (a source checkout has them)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    pages = []
    previous = os.environ.get(BUDGET_VARIABLE)
    os.environ[BUDGET_VARIABLE] = "small" if small else "full"
    try:
        for path in tqdm(paths, desc="notebooks"):
            notebook = nbformat.read(path, as_version=4)
            began = time.perf_counter()
            metadata = {"metadata": {"path": str(path.parent)}}
            NotebookClient(notebook, timeout=3600, resources=metadata).execute()
            seconds = time.perf_counter() - began
            body, _ = HTMLExporter().from_notebook_node(notebook)
            (out / f"{path.stem}.html").write_text(body, encoding="utf-8")
            pages.append(Page(path.stem, *_opening(notebook), seconds))
    finally:
        if previous is None:
            os.environ.pop(BUDGET_VARIABLE, None)
        else:
            os.environ[BUDGET_VARIABLE] = previous
    index = out / "index.html"
    index.write_text(_index(pages, small), encoding="utf-8")
    return index


def _opening(notebook) -> tuple[str, str]:
    """(title, question) from the notebook's first cell."""
    lines = notebook.cells[0].source.splitlines() if notebook.cells else []
    title = next((line.lstrip("# ") for line in lines if line.startswith("#")), "")
    text = " ".join(lines)
    question = (
        text.split("**Question.**", 1)[1].split("**", 1)[0].strip()
        if "**Question.**" in text
        else ""
    )
    return title, question


def _index(pages: list[Page], small: bool) -> str:
    """The site's index: one entry per notebook, in reading order."""
    items = "\n".join(
        f'<li><a href="{p.stem}.html">{html.escape(p.title or p.stem)}</a>'
        f"<p>{html.escape(p.question)}</p><p><small>executed in {p.seconds:.0f} s</small></p></li>"
        for p in pages
    )
    budget = "small budget (a quick check, not the full experiments)" if small else "full budget"
    return (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>homovis notebooks</title>"
        "</head><body><h1>homovis notebooks</h1>"
        f"<p>Executed with the {budget} by <code>homovis notebooks --html</code>.</p>"
        f"<ol>\n{items}\n</ol></body></html>\n"
    )

"""The documentation site with every notebook executed: ``homovis notebooks --html OUT``.

For readers who will not run Jupyter: the site of ``docs/`` (the topic pages, the API
reference and the notebooks) is built by Sphinx with each notebook of ``notebooks/``
executed (full budget unless ``small``) and rendered as a page, with a table of how long
each took.  One site: the same pages CI builds, with the outputs.  Needs the ``docs`` and
``notebooks`` extras and a source checkout (the docs and notebooks are not part of the
installed package).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from homovis.core.validation import InputError

REPOSITORY = Path(__file__).resolve().parents[2]
NOTEBOOKS_DIR = REPOSITORY / "notebooks"
DOCS_DIR = REPOSITORY / "docs"
# What conf.py reads (docs/conf.py): the budget and where the notebooks come from.
EXECUTE_VARIABLE = "HOMOVIS_DOCS_EXECUTE"
NOTEBOOKS_VARIABLE = "HOMOVIS_DOCS_NOTEBOOKS"
REPOSITORY_VARIABLE = "HOMOVIS_DOCS_REPOSITORY"
BUILD_LEFTOVERS = ("_build", "api", "notebooks", "_included", "jupyter_execute")


def export_html(out: Path, small: bool = False, notebooks_dir: Path = NOTEBOOKS_DIR) -> Path:
    """Build the documentation site with every notebook executed.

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
        Without a source checkout's ``docs/``, without notebooks, or without Sphinx.
    RuntimeError
        When the build fails (a notebook's error is a bug; Sphinx's messages say which).
    """
    if not (DOCS_DIR / "conf.py").exists():
        raise InputError(f"no documentation sources in {str(DOCS_DIR)!r} (a checkout has them)")
    if not sorted(Path(notebooks_dir).glob("*.ipynb")):
        raise InputError(f"no notebooks in {str(notebooks_dir)!r} (a source checkout has them)")
    try:
        import myst_nb  # noqa: F401
        import sphinx  # noqa: F401
    except ImportError:
        raise InputError("building the site needs: pip install 'homovis[docs,notebooks]'") from None
    out = Path(out).resolve()
    with tempfile.TemporaryDirectory() as scratch:
        # a copy of the sources, so that a build never writes into the checkout's docs/
        source = Path(scratch) / "docs"
        shutil.copytree(DOCS_DIR, source, ignore=shutil.ignore_patterns(*BUILD_LEFTOVERS))
        # The kernels talk to the build over this machine's loopback; their one warning, that
        # TCP is unencrypted, would print once a notebook and bury Sphinx's own messages.
        profile = Path(scratch) / "ipython" / "profile_default"
        profile.mkdir(parents=True)
        (profile / "ipython_kernel_config.py").write_text('c.IPKernelApp.log_level = "ERROR"\n')
        environment = {
            **os.environ,
            "IPYTHONDIR": str(profile.parent),
            EXECUTE_VARIABLE: "small" if small else "full",
            NOTEBOOKS_VARIABLE: str(Path(notebooks_dir).resolve()),
            REPOSITORY_VARIABLE: str(REPOSITORY),
        }
        command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html"]
        command += ["-d", str(Path(scratch) / "doctrees"), str(source), str(out)]
        done = subprocess.run(command, env=environment)  # Sphinx shows its progress
    if done.returncode != 0:
        raise RuntimeError(f"the site did not build (exit code {done.returncode}; see above)")
    return out / "index.html"

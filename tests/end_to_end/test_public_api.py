"""The top-level API, the README's Python example and the controller example of the docs."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import homovis

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
ADDING_A_CONTROLLER = ROOT / "docs" / "adding-a-controller.md"


def test_every_exported_name_resolves():
    for name in homovis.__all__:
        assert getattr(homovis, name) is not None, name
    assert "simulate" in dir(homovis)


def test_the_readme_example_runs_as_written(tmp_path):
    section = README.read_text().split("## Using homovis from Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    done = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert re.fullmatch(r"0\.0\d\d m, converged\n", done.stdout), done.stdout
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_the_docs_controller_example_runs_as_written():
    section = ADDING_A_CONTROLLER.read_text()
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    code += "\nassert (result.final_pose[0] == [-5.0, -15.0, 0.0]).all()\nprint('ok')\n"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and done.stdout == "ok\n", done.stderr

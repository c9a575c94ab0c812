"""The runtime package must import and compute with SymPy unavailable."""

from __future__ import annotations

import subprocess
import sys

from derivation.__main__ import REPOSITORY_ROOT

PROGRAM = """
import sys
sys.modules["sympy"] = None  # any `import sympy` now raises ImportError
import pkgutil, importlib, homovis
for info in pkgutil.walk_packages(homovis.__path__, "homovis."):
    if info.name.endswith("__main__"):
        continue
    importlib.import_module(info.name)
from homovis import generated
from homovis.core.backends import casadi_function
print(generated.rigid.control_law_parts(100.0, 1.1, 0.1, 1.0, 0.2, 600.0, -0.69, 15.0))
print(casadi_function(generated.printed.decoupling_matrix))
assert "sympy" not in {m.split(".")[0] for m in sys.modules if sys.modules[m] is not None}
"""


def test_runtime_imports_and_runs_without_sympy():
    result = subprocess.run(
        [sys.executable, "-c", PROGRAM],
        cwd=REPOSITORY_ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert "decoupling_matrix" in result.stdout

"""Compile a timing program in ``benchmarks/c`` against the generated C library and run it."""

from __future__ import annotations

import shutil
import statistics
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GENERATED_C = ROOT / "homovis/generated/c"


def ns_per_call(program: str, *arguments: str, repeats: int = 5) -> float:
    """The median over ``repeats`` runs of what ``benchmarks/c/PROGRAM.c`` prints first (its
    ns per call), built with the system C compiler (-O2).

    Parameters
    ----------
    program : str
        The file's stem, e.g. ``bench_command``.
    *arguments : str
        Its command-line arguments.
    repeats : int

    Returns
    -------
    float
        [ns].
    """
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise SystemExit("no C compiler on PATH")
    sources = [ROOT / "benchmarks/c" / f"{program}.c", GENERATED_C / "homovis_controller.c"]
    with tempfile.TemporaryDirectory() as folder:
        binary = Path(folder) / program
        build = [compiler, "-std=c99", "-O2", "-I", str(GENERATED_C), *map(str, sources)]
        subprocess.run([*build, "-lm", "-o", str(binary)], check=True)
        runs = [
            float(
                subprocess.run(
                    [str(binary), *arguments], check=True, capture_output=True, text=True
                ).stdout.split()[0]
            )
            for _ in range(repeats)
        ]
    return statistics.median(runs)

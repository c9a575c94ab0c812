"""Run every benchmark and write ``benchmarks/RESULTS.md``.

Run: ``python benchmarks/run_all.py [--skip-full]`` (about 12 minutes; ``--skip-full``
leaves out the full ``homovis reproduce``).  Each benchmark measures both sides of its
comparison in the same run; this script only collects their tables, adds the machine and
the wall time of ``homovis reproduce --quick`` and of the full run.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import importlib
import io
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHMARKS = [
    "bench_control_law",
    "bench_closed_loop_integrators",
    "bench_vision_frame",
    "bench_sweep",
    "bench_c_controller",
]
PROFILE_NOTES = """## Profiling (cProfile) and what it removed

Measured while optimizing, each step against the one before, same machine:

| change | what dominated | one frame (H + epipoles + angles) | 20-run image loop |
|---|---|---|---|
| first version | pairwise distinct-point check, `np.cross` with axis moves, MSAC residual via cross products | 1.68 ms | 9.4 s |
| distinct check by sorting x + iy | | 1.11 ms | — |
| MSAC residual as one matrix product, direct pair sampling, 3x3 `eigh` refit | `np.cross`, `np.linalg.norm` | 1.01 ms | 4.45 s |
| no `np.cross`/`nanmedian` (masked arrays) in the epipoles, 50 hypotheses | NumPy call overhead | 0.75 ms | 3.6 s |
| 2 refit iterations instead of 3 (same accuracy to 3 digits), one CVODES call per phase | NumPy call overhead | the vision table above | the sweep table above |
"""


def capture(module_name: str) -> str:
    sys.argv = [module_name]
    module = importlib.import_module(module_name)
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        module.main()
    return buffer.getvalue().replace("# ", "## ", 1)


def reproduce_wall_time(quick: bool) -> float:
    with tempfile.TemporaryDirectory() as out:
        began = time.perf_counter()
        command = [sys.executable, "-m", "homovis.cli", "reproduce", "--out", out]
        subprocess.run(command + (["--quick"] if quick else []), check=True, capture_output=True)
        return time.perf_counter() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-full", action="store_true", help="skip the full homovis reproduce")
    arguments = parser.parse_args()
    sys.path.insert(0, str(HERE))
    sections = [capture(name) for name in BENCHMARKS]
    quick = reproduce_wall_time(quick=True)
    full = None if arguments.skip_full else reproduce_wall_time(quick=False)
    cpu = platform.processor() or platform.machine()
    lines = [
        "# Benchmark results",
        "",
        f"Run of {datetime.date.today().isoformat()}. Machine: {cpu}, {os.cpu_count()} cores, "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}.",
        "",
        "Rerun: `python benchmarks/run_all.py` (writes this file). Benchmarks are scripts, not "
        "tests; every ratio compares two things measured in the same run.",
        "",
        *sections,
        "## homovis reproduce, wall time",
        "",
        "| command | wall time |",
        "|---|---|",
        f"| `homovis reproduce --quick` | {quick:.0f} s |",
        f"| `homovis reproduce` | {'not run (--skip-full)' if full is None else f'{full:.0f} s'} |",
        "",
        PROFILE_NOTES,
    ]
    (HERE / "RESULTS.md").write_text("\n".join(lines) + "\n")
    print((HERE / "RESULTS.md").read_text())


if __name__ == "__main__":
    main()

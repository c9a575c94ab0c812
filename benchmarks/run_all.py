"""Run every benchmark and write ``benchmarks/RESULTS.md``.

Run: ``python benchmarks/run_all.py [--skip-full] [--skip-scale]`` (about 35 minutes, most of
them the scale benchmark; ``--skip-full`` leaves out the full ``homovis reproduce``).  Each
benchmark measures both sides of its comparison in the same run; this script collects their
tables, adds the machine, the wall time of ``homovis reproduce --quick`` and of the full run
and the first call's compile time, and marks each performance target met or missed with this
run's figure.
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
    "bench_c_controller",
    "bench_rendered_frame",
    "bench_tracking",
    "bench_recording",
    "bench_observer",
    "bench_decomposition",
]
# benchmarks whose numbers the targets below use: results() then report(results)
MEASURED = ["bench_vision_frame", "bench_sweep", "bench_controller_step", "bench_scale"]
# Before the compiled kernels (run of 2026-12-14, benchmarks/RESULTS.md at commit b276b87):
BATCHED_FRAME_BEFORE_MS = 0.130
PROFILE_NOTES = """## Profiling (cProfile) and what it removed

Measured while optimizing, each step against the one before, same machine:

| change | what dominated | one frame (H + epipoles + angles) | 20-run image loop |
|---|---|---|---|
| first version | pairwise distinct-point check, `np.cross` with axis moves, MSAC residual via cross products | 1.68 ms | 9.4 s |
| distinct check by sorting x + iy | | 1.11 ms | — |
| MSAC residual as one matrix product, direct pair sampling, 3x3 `eigh` refit | `np.cross`, `np.linalg.norm` | 1.01 ms | 4.45 s |
| no `np.cross`/`nanmedian` (masked arrays) in the epipoles, 50 hypotheses | NumPy call overhead | 0.75 ms | 3.6 s |
| 2 refit iterations instead of 3 (same accuracy to 3 digits), one CVODES call per phase | NumPy call overhead | 0.78 ms | 28.4 s (1 at a time), 4.0 s (batched) |
| the frame compiled with Numba (`homovis/vision/kernels.py`), results equal to the NumPy version's to 7e-13 relative on 1800 frames | the DLT's SVD (25 us), the epipoles' MSAC loop | 0.13 ms | 0.56 s per run, 1.9 s batched |
| DLT null vector from eigh(A^T A) when well conditioned (2e-12 relative), projection compiled, one shared target image, cached default draws | Python per frame: controller (0.18 ms), measurement wrappers (0.1 ms) | the vision table above | the sweep table above |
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
        command = [sys.executable, "-m", "homovis.cli.main", "reproduce", "--out", out]
        subprocess.run(command + (["--quick"] if quick else []), check=True, capture_output=True)
        return time.perf_counter() - began


def compile_seconds() -> float:
    """The first call's compile time [s]: ``warm_kernels.py`` (what CI warms) with an empty
    Numba cache (NUMBA_CACHE_DIR a fresh directory) minus the same again with it filled."""
    with tempfile.TemporaryDirectory() as cache:
        environment = {**os.environ, "NUMBA_CACHE_DIR": cache}
        walls = []
        for _ in range(2):
            began = time.perf_counter()
            warm = [sys.executable, str(HERE / "warm_kernels.py")]
            subprocess.run(warm, check=True, env=environment)
            walls.append(time.perf_counter() - began)
    return walls[0] - walls[1]


def step_rows(step: dict) -> list[tuple[str, float, float, str]]:
    """The compiled controller steps' targets (issue 33): medians per run and frame [us]."""
    import numpy as np
    from bench_controller_step import BATCH, CONTROLLERS

    rows = []
    for name in CONTROLLERS:
        batched = 3.0 if name == "decomposition" else 1.0
        for runs, bound, what in ((BATCH, batched, f"batch of {BATCH}"), (1, 20.0, "single run")):
            median = float(np.median(step[(name, runs, True)])) * 1e6
            rows.append(
                (f"{name} step per run, {what} <= {bound:g} us (median)", median, bound, " us")
            )
    return rows


def targets(measured: dict, quick: float, full: float | None, compile_s: float) -> list[str]:
    """The performance targets (issues 19 and 33) with this run's figures, met or missed."""
    from bench_scale import largest_exact_grid, worst_peak_gib
    from bench_vision_frame import BATCHED_ROW, frame_row

    frame = measured["bench_vision_frame"]["timings"]
    least_squares = frame["cv2.findHomography, least squares (method 0)"]
    usac = frame["cv2.findHomography, USAC_MAGSAC"]
    sweep = measured["bench_sweep"]
    step = measured["bench_controller_step"]
    single = sweep["single_s"] / sweep["runs"]
    ekf_single = sweep["ekf_single_s"] / sweep["runs"]
    scale = measured.get("bench_scale")
    rows = [
        (
            "dlt frame <= 1.5x cv2.findHomography (method 0)",
            frame[frame_row("dlt")] / least_squares,
            1.5,
            "x",
        ),
        (
            "planar frame <= 1.5x cv2.findHomography (method 0)",
            frame[frame_row("planar")] / least_squares,
            1.5,
            "x",
        ),
        (
            "robust frame <= 1.5x cv2.findHomography (USAC_MAGSAC)",
            frame[frame_row("robust")] / usac,
            1.5,
            "x",
        ),
        (
            f"batched dlt frame not slower than before ({BATCHED_FRAME_BEFORE_MS} ms)",
            frame[BATCHED_ROW] * 1e3,
            BATCHED_FRAME_BEFORE_MS,
            " ms",
        ),
        *step_rows(step),
        ("one 1000-frame image run <= 0.2 s", single, 0.2, " s"),
        ("one 1000-frame image run, `--observer ekf`, <= 0.2 s", ekf_single, 0.2, " s"),
        ("20-run batch <= 0.8 s", sweep["batched_s"], 0.8, " s"),
        ("20-run batch, `--observer ekf`, <= 0.8 s", sweep["ekf_batched_s"], 0.8, " s"),
        ("`homovis reproduce --quick` <= 30 s", quick, 30.0, " s"),
        ("first-call compile of the kernels (empty cache) <= 40 s", compile_s, 40.0, " s"),
    ]
    if full is not None:
        rows.append(("`homovis reproduce` <= 120 s", full, 120.0, " s"))
    if scale is not None:
        rows.append(("scale: peak memory of a worker <= 2 GiB", worst_peak_gib(scale), 2.0, " GiB"))
        largest = largest_exact_grid(scale, workers=2)
        rows.append(
            (
                f"attraction: {largest['starts']:,} exact starts, 2 Dask workers <= 20 s",
                largest["wall_s"],
                20.0,
                " s",
            )
        )
    lines = ["## Targets", "", "| target | this run | |", "|---|---|---|"]
    for name, value, bound, unit in rows:
        lines.append(f"| {name} | {value:.3g}{unit} | {'met' if value <= bound else 'missed'} |")
    return lines


def measure_all(skip_scale: bool) -> tuple[list[str], dict]:
    """Every benchmark's section; the numbers of those the targets use."""
    sections = [capture(name) for name in BENCHMARKS]
    measured = {}
    for name in MEASURED:
        if name == "bench_scale" and skip_scale:
            continue
        module = importlib.import_module(name)
        measured[name] = module.results()
        sections.append(module.report(measured[name]).replace("# ", "## ", 1) + "\n")
    return sections, measured


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-full", action="store_true", help="skip the full homovis reproduce")
    parser.add_argument("--skip-scale", action="store_true", help="skip the scale benchmark")
    arguments = parser.parse_args()
    sys.path.insert(0, str(HERE))
    sections, measured = measure_all(arguments.skip_scale)
    quick = reproduce_wall_time(quick=True)
    full = None if arguments.skip_full else reproduce_wall_time(quick=False)
    compile_s = compile_seconds()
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
        *targets(measured, quick, full, compile_s),
        "",
        *sections,
        "## homovis reproduce, wall time",
        "",
        "| command | wall time |",
        "|---|---|",
        f"| `homovis reproduce --quick` | {quick:.0f} s |",
        f"| `homovis reproduce` | {'not run (--skip-full)' if full is None else f'{full:.0f} s'} |",
        f"| first call's compile (empty Numba cache, what CI warms) | {compile_s:.0f} s |",
        "",
        PROFILE_NOTES,
    ]
    (HERE / "RESULTS.md").write_text("\n".join(lines) + "\n")
    print((HERE / "RESULTS.md").read_text())


if __name__ == "__main__":
    main()

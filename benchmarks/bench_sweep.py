"""A sweep point's runs batched (one vectorized closed loop) against the same runs one at a time.

Run: ``python benchmarks/bench_sweep.py [--runs 20]``.  Image measurements, sigma = 0.3 px,
the paper's start, 100 s at 10 frames/s, without an observer and with ``observer="ekf"``; both
sides in the same process, same run.
"""

from __future__ import annotations

import argparse
import platform
import time
from dataclasses import replace

import numpy as np

from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.simulation import SimulationSettings, simulate

OBSERVERS = ("none", "ekf")


def results(runs: int = 20) -> dict:
    """Wall times [s] of the runs batched and one at a time, measured in this run, without an
    observer (``batched_s``, ``single_s``) and with the filter (``ekf_batched_s``, ...)."""
    measured: dict = {"runs": runs}
    starts = np.broadcast_to(np.asarray(FIG4_START), (runs, 3))
    for observer in OBSERVERS:
        settings = SimulationSettings(measurement="image", sigma_px=0.3, observer=observer)
        simulate(starts, replace(settings, duration_s=1.0))  # compiled kernels loaded
        prefix = "" if observer == "none" else f"{observer}_"

        began = time.perf_counter()
        simulate(starts, settings)
        measured[f"{prefix}batched_s"] = time.perf_counter() - began

        began = time.perf_counter()
        for run in range(runs):
            simulate(starts[run], replace(settings, seed=run))
        measured[f"{prefix}single_s"] = time.perf_counter() - began
    return measured


def report(measured: dict) -> str:
    runs = measured["runs"]
    lines = [
        "# Sweep benchmark",
        "",
        f"{platform.machine()}, Python {platform.python_version()}, NumPy {np.__version__}; "
        f"{runs} runs of 1000 frames each",
        "",
        "| observer | how | wall time | per run | ratio |",
        "|---|---|---|---|---|",
    ]
    for observer in OBSERVERS:
        prefix = "" if observer == "none" else f"{observer}_"
        single, batched = measured[f"{prefix}single_s"], measured[f"{prefix}batched_s"]
        lines += [
            f"| {observer} | one run at a time | {single:.2f} s | {single / runs:.3f} s | 1.0 |",
            f"| {observer} | batched (one vectorized loop) | {batched:.2f} s | "
            f"{batched / runs:.3f} s | {single / batched:.1f}x faster |",
        ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    print(report(results(parser.parse_args().runs)))


if __name__ == "__main__":
    main()

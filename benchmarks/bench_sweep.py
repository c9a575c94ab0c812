"""A sweep point's runs batched (one vectorized closed loop) against the same runs one at a time.

Run: ``python benchmarks/bench_sweep.py [--runs 20]``.  Image measurements, sigma = 0.3 px,
the paper's start, 100 s at 10 frames/s; both sides in the same process, same run.
"""

from __future__ import annotations

import argparse
import platform
import time
from dataclasses import replace

import numpy as np

from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.simulation import SimulationSettings, simulate


def results(runs: int = 20) -> dict:
    """Wall times [s] of the runs batched and one at a time, measured in this run."""
    settings = SimulationSettings(measurement="image", sigma_px=0.3)
    starts = np.broadcast_to(np.asarray(FIG4_START), (runs, 3))
    simulate(starts[0], replace(settings, duration_s=1.0))  # compiled kernels loaded

    began = time.perf_counter()
    simulate(starts, settings)
    batched = time.perf_counter() - began

    began = time.perf_counter()
    for run in range(runs):
        simulate(starts[run], replace(settings, seed=run))
    single = time.perf_counter() - began
    return {"runs": runs, "batched_s": batched, "single_s": single}


def report(measured: dict) -> str:
    runs, single, batched = measured["runs"], measured["single_s"], measured["batched_s"]
    return "\n".join(
        [
            "# Sweep benchmark",
            "",
            f"{platform.machine()}, Python {platform.python_version()}, NumPy {np.__version__}; "
            f"{runs} runs of 1000 frames each",
            "",
            "| how | wall time | per run | ratio |",
            "|---|---|---|---|",
            f"| one run at a time | {single:.2f} s | {single / runs:.3f} s | 1.0 |",
            f"| batched (one vectorized loop) | {batched:.2f} s | {batched / runs:.3f} s | "
            f"{single / batched:.1f}x faster |",
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    print(report(results(parser.parse_args().runs)))


if __name__ == "__main__":
    main()

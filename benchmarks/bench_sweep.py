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
    observer (``batched_s``, ``single_s``) and with the filter (``ekf_batched_s``, ...).

    The two observers are timed in turn, their order swapped from one measurement to the
    next (this host's speed drifts within a run: timed one after the other, the filter's
    loops once came out cheaper than the loops without it); batched: the better of two.
    """
    starts = np.broadcast_to(np.asarray(FIG4_START), (runs, 3))
    settings = {
        observer: SimulationSettings(measurement="image", sigma_px=0.3, observer=observer)
        for observer in OBSERVERS
    }
    for chosen in settings.values():
        simulate(starts, replace(chosen, duration_s=1.0))  # compiled kernels loaded
    batched = {observer: np.inf for observer in OBSERVERS}
    single = dict.fromkeys(OBSERVERS, 0.0)
    for turn in range(2):
        for observer in OBSERVERS[:: 1 - 2 * (turn % 2)]:
            batched[observer] = min(batched[observer], _timed(simulate, starts, settings[observer]))
    for run in range(runs):
        for observer in OBSERVERS[:: 1 - 2 * (run % 2)]:
            chosen = replace(settings[observer], seed=run)
            single[observer] += _timed(simulate, starts[run], chosen)
    measured: dict = {"runs": runs}
    for observer in OBSERVERS:
        prefix = "" if observer == "none" else f"{observer}_"
        measured[f"{prefix}batched_s"] = batched[observer]
        measured[f"{prefix}single_s"] = single[observer]
    return measured


def _timed(call, *arguments) -> float:
    """Wall time of one call [s]."""
    began = time.perf_counter()
    call(*arguments)
    return time.perf_counter() - began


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

"""The observer's cost per frame (``homovis.sim.observer``), measured in one run.

Run: ``python benchmarks/bench_observer.py``.  The filter's ``step``, compiled
(``homovis.sim.observer_kernel``, the default) and the NumPy reference, on a recorded sequence
of image frames (the first 300 frames of ``extended`` from Fig. 4's start at 0.3 px), for one
run and for a batch of 100, against the measurement of the same frames (the front end's cost,
the obvious thing to compare with); and the emitted C model (prediction with F and measurement
with M, ``benchmarks/c/bench_observer.c``, -O2), the part of a step the C library holds.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import numpy as np
from c_timing import ns_per_call

from homovis.controllers.registry import make_controller
from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.observer import MeasurementFilter
from homovis.sim.simulation import (
    SimulationSettings,
    assumed_inverse_depth,
    measurement_source,
    simulate,
)

ROOT = Path(__file__).resolve().parent.parent
FRAMES = 300
C_CALLS = 5_000_000


def _recorded(runs: int):
    """The frames and applied commands of ``runs`` identical-start runs."""
    controller = make_controller("extended")
    settings = SimulationSettings(controller=controller, sigma_px=0.3, duration_s=FRAMES * 0.1)
    result = simulate(np.tile(np.asarray(FIG4_START), (runs, 1)), settings)
    source = measurement_source(settings, result.scene, result.seeds)
    began = time.perf_counter()
    frames = [source(result.pose[k], k) for k in range(FRAMES)]
    measuring = (time.perf_counter() - began) / FRAMES
    return settings, frames, result, measuring


def step_us_per_run(recorded, compiled: bool) -> tuple[float, float]:
    """(median, p99) of the filter's step per run and frame [us] on ``_recorded``'s frames."""
    settings, frames, result, _ = recorded
    controller, runs = settings.controller, len(result.seeds)
    observer = MeasurementFilter(
        runs,
        controller.alpha_x,
        assumed_inverse_depth(controller),
        settings.period_s,
        compiled=compiled,
    )
    spent = []
    for k, frame in enumerate(frames):
        command = (result.v[k - 1], result.omega[k - 1]) if k else (np.zeros(runs),) * 2
        began = time.perf_counter()
        observer.step(frame, *command)
        spent.append(time.perf_counter() - began)
    per_run = np.array(spent[1:]) / runs * 1e6
    return float(np.median(per_run)), float(np.percentile(per_run, 99))


def c_ns_per_call() -> float:
    return ns_per_call("bench_observer", str(C_CALLS))


def main() -> None:
    """Print the table (module docstring)."""
    rows = [
        "# The observer's cost per frame",
        "",
        f"machine: {platform.machine()}, {platform.processor() or 'cpu'}",
        "| per run and frame | median | p99 | the same frames' measurement (filter / it) |",
        "|---|---|---|---|",
    ]
    for runs in (1, 100):
        recorded = _recorded(runs)
        measuring = recorded[-1] / runs * 1e6
        for compiled, name in ((True, "compiled"), (False, "NumPy")):
            median, p99 = step_us_per_run(recorded, compiled)
            rows.append(
                f"| {name} filter step, batch of {runs} | {median:.1f} us | {p99:.1f} us | "
                f"{measuring:.0f} us ({median / measuring:.2f}) |"
            )
    c = c_ns_per_call()
    rows.append(
        f"| emitted C model (F and M) | {c:.0f} ns | | |" if c else "| C: no compiler | | | |"
    )
    print("\n".join(rows))


if __name__ == "__main__":
    main()

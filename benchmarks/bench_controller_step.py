"""The compiled controller steps (``homovis.controllers.paper_law_kernel``, ``extended_kernel``,
``epipolar_kernel``, ``pose_regulation_kernel``, ``extended_car_kernel``) against the NumPy
references they replaced, and what that does to a whole image run.

Run: ``python benchmarks/bench_controller_step.py``.  Both sides replay the same recorded
frames (noisy image runs from the Fig. 4 start, 100 s at 10 frames/s; ``extended-car`` drives
a car of 2 m turning radius) in the same process;
per frame and run, medians and 99th percentiles over the frames of a batch of 100 runs and of
a single run.  Then one 1000-frame image run with each path, timed end to end.
"""

from __future__ import annotations

import platform
import time
from dataclasses import replace

import numpy as np

from homovis.controllers.registry import make_controller
from homovis.experiments.closed_loop import FIG4_START
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import SimulationSettings, frames_given, simulate

CONTROLLERS = ("published", "extended", "epipolar", "decomposition", "extended-car")
BATCH = 100
CAR = Vehicle("car", wheelbase_m=1.0)  # a 2 m turning radius, for the car's controller


def settings_of(name: str) -> SimulationSettings:
    """Noisy image runs (sigma 0.3 px, 100 s) of the registered controller ``name``."""
    controller = make_controller(name)
    vehicle = CAR if "car" in getattr(controller, "VEHICLES", ()) else Vehicle()
    return SimulationSettings(
        controller=controller, vehicle=vehicle, measurement="image", sigma_px=0.3, duration_s=100.0
    )


def recorded_frames(settings: SimulationSettings, runs: int) -> list:
    """What the law was given on every frame of ``runs`` runs from the Fig. 4 start."""
    return frames_given(np.broadcast_to(np.asarray(FIG4_START), (runs, 3)), settings)


def step_times(settings: SimulationSettings, frames: list, compiled: bool) -> np.ndarray:
    """Wall time of each frame's step [s] on a fresh law."""
    law = settings.controller.start(len(frames[0].h13), settings.control_context())
    law.compiled = compiled
    times = np.empty(len(frames))
    for k, frame in enumerate(frames):
        began = time.perf_counter()
        law.step(frame)
        times[k] = time.perf_counter() - began
    return times


def run_time(settings: SimulationSettings, compiled: bool) -> float:
    """Wall time of one 1000-frame image run with the chosen path [s]."""
    kind = type(settings.controller)
    original = kind.start

    def chosen(self, runs, context):
        state = original(self, runs, context)
        state.compiled = compiled
        return state

    kind.start = chosen  # type: ignore[method-assign]
    try:
        began = time.perf_counter()
        simulate(np.asarray(FIG4_START), settings)
        return time.perf_counter() - began
    finally:
        kind.start = original  # type: ignore[method-assign]


def results() -> dict:
    """Per controller: per-frame step times [s] of both paths, batched and single, and the
    run times."""
    measured: dict = {}
    for name in CONTROLLERS:
        settings = settings_of(name)
        simulate(np.asarray(FIG4_START), replace(settings, duration_s=1.0))  # kernels loaded
        for runs in (BATCH, 1):
            frames = recorded_frames(settings, runs)
            for compiled in (True, False):
                step_times(settings, frames[:5], compiled)  # warm
                measured[(name, runs, compiled)] = step_times(settings, frames, compiled) / runs
        for compiled in (True, False):
            run_time(settings, compiled)  # warm
            times = [run_time(settings, compiled) for _ in range(3)]
            measured[(name, "run", compiled)] = min(times)
    return measured


def report(measured: dict) -> str:
    lines = [
        "# Controller steps: compiled against their NumPy references",
        "",
        f"{platform.machine()}, Python {platform.python_version()}, NumPy {np.__version__}; "
        "recorded frames of noisy image runs (sigma 0.3 px) from the Fig. 4 start, 1001 frames",
        "",
        "| controller | runs in the batch | path | median per run and frame | p99 | ratio |",
        "|---|---|---|---|---|---|",
    ]
    for name in CONTROLLERS:
        for runs in (BATCH, 1):
            reference = np.median(measured[(name, runs, False)])
            for compiled in (False, True):
                times = measured[(name, runs, compiled)]
                lines.append(
                    f"| {name} | {runs} | {'compiled' if compiled else 'NumPy reference'} | "
                    f"{np.median(times) * 1e6:.2f} us | "
                    f"{np.percentile(times, 99) * 1e6:.2f} us | "
                    f"{reference / np.median(times):.1f}x |"
                )
    lines += ["", "| one 1000-frame image run (best of 3) | NumPy reference | compiled |"]
    lines.append("|---|---|---|")
    for name in CONTROLLERS:
        slow, fast = measured[(name, "run", False)], measured[(name, "run", True)]
        lines.append(f"| {name} | {slow:.3f} s | {fast:.3f} s ({slow / fast:.2f}x) |")
    return "\n".join(lines)


def main() -> None:
    print(report(results()))


if __name__ == "__main__":
    main()

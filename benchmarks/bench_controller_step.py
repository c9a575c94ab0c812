"""The paper's law per frame: the compiled step (``homovis.controllers.paper_law_kernel``)
against the NumPy reference it replaced, and what that does to a whole image run.

Run: ``python benchmarks/bench_controller_step.py``.  Both sides replay the same recorded
frames (noisy image runs from the Fig. 4 start, 100 s at 10 frames/s) in the same process;
per frame and run, medians and 99th percentiles over the frames of a batch of 100 runs and of
a single run.  Then one 1000-frame image run with each path, timed end to end.
"""

from __future__ import annotations

import platform
import time
from dataclasses import replace

import numpy as np

from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.simulation import SimulationSettings, simulate

SETTINGS = SimulationSettings(measurement="image", sigma_px=0.3)
BATCH = 100


def recorded_frames(runs: int) -> list:
    """What the law was given on every frame of ``runs`` runs from the Fig. 4 start."""
    frames: list = []
    simulate(
        np.broadcast_to(np.asarray(FIG4_START), (runs, 3)),
        SETTINGS,
        on_frame=lambda sample: frames.extend([] if sample.given is None else [sample.given]),
    )
    return frames


def step_times(frames: list, compiled: bool) -> np.ndarray:
    """Wall time of each frame's step [s] on a fresh law."""
    law = SETTINGS.controller.start(len(frames[0].h13), SETTINGS.control_context())
    law.compiled = compiled
    times = np.empty(len(frames))
    for k, frame in enumerate(frames):
        began = time.perf_counter()
        law.step(frame)
        times[k] = time.perf_counter() - began
    return times


def run_time(compiled: bool) -> float:
    """Wall time of one 1000-frame image run with the chosen path [s]."""
    import homovis.controllers.paper_law as paper_law

    original = paper_law.HomographyTracking.__init__

    def chosen(self, *arguments, **options):
        original(self, *arguments, **{**options, "compiled": compiled})

    paper_law.HomographyTracking.__init__ = chosen  # type: ignore[method-assign]
    try:
        began = time.perf_counter()
        simulate(np.asarray(FIG4_START), SETTINGS)
        return time.perf_counter() - began
    finally:
        paper_law.HomographyTracking.__init__ = original  # type: ignore[method-assign]


def results() -> dict:
    """Per-frame step times [s] of both paths, batched and single, and the run times."""
    simulate(np.asarray(FIG4_START), replace(SETTINGS, duration_s=1.0))  # kernels loaded
    measured: dict = {}
    for runs in (BATCH, 1):
        frames = recorded_frames(runs)
        for compiled in (True, False):
            step_times(frames[:5], compiled)  # warm
            measured[(runs, compiled)] = step_times(frames, compiled) / runs
    for compiled in (True, False):
        run_time(compiled)  # warm
        measured[("run", compiled)] = min(run_time(compiled) for _ in range(3))
    return measured


def report(measured: dict) -> str:
    lines = [
        "# The paper's law per frame: compiled against its NumPy reference",
        "",
        f"{platform.machine()}, Python {platform.python_version()}, NumPy {np.__version__}; "
        "recorded frames of noisy image runs (sigma 0.3 px) from the Fig. 4 start, 1001 frames",
        "",
        "| runs in the batch | path | median per run and frame | p99 | ratio of medians |",
        "|---|---|---|---|---|",
    ]
    for runs in (BATCH, 1):
        reference = np.median(measured[(runs, False)])
        for compiled in (False, True):
            times = measured[(runs, compiled)]
            lines.append(
                f"| {runs} | {'compiled' if compiled else 'NumPy reference'} | "
                f"{np.median(times) * 1e6:.2f} us | {np.percentile(times, 99) * 1e6:.2f} us | "
                f"{reference / np.median(times):.1f}x |"
            )
    slow, fast = measured[("run", False)], measured[("run", True)]
    lines += [
        "",
        "| one 1000-frame image run (best of 3) | wall time |",
        "|---|---|",
        f"| NumPy reference law | {slow:.3f} s |",
        f"| compiled law | {fast:.3f} s ({slow / fast:.2f}x) |",
    ]
    return "\n".join(lines)


def main() -> None:
    print(report(results()))


if __name__ == "__main__":
    main()

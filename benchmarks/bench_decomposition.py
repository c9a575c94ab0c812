"""The decomposition controller's step: compiled for the batch against OpenCV run by run.

Run: ``python benchmarks/bench_decomposition.py [--runs 100]``.  Records the frames of a
batch of noisy image runs (sigma = 0.5 px, 10 % wrong matches, robust path) from random
in-view starts, then replays them through (a) ``cv2.decomposeHomographyMat`` and
``cv2.filterHomographyDecompByVisibleRefpoints`` for each run (``decompose``, the reference)
and (b) one compiled call for the batch (``decompose_runs``), and through the whole
controller step both ways.  Times per run per frame, medians and 99th percentiles over the
frames, both sides in the same run.
"""

from __future__ import annotations

import argparse
import platform
import time
from dataclasses import fields, replace

import numpy as np

from homovis.controllers.registry import make_controller
from homovis.experiments.tracking import random_starts
from homovis.sim.simulation import SimulationSettings, frames_given
from homovis.vision.decomposition import decompose, decompose_runs


def recorded_frames(runs: int) -> list:
    """What the decomposition controller was given on every frame of ``runs`` noisy image runs
    of 20 s."""
    settings = SimulationSettings(
        controller=make_controller("decomposition"),
        measurement="image",
        sigma_px=0.5,
        outlier_fraction=0.1,
        estimator="robust",
        duration_s=20.0,
    )
    return frames_given(random_starts(runs, seed=3), settings)


def per_run_loop(frame, law) -> None:
    """The reference: OpenCV's decomposition and filter, one run at a time."""
    for run in np.flatnonzero(np.isfinite(frame.H).all((1, 2))):
        used = frame.plane_inliers[run]
        decompose(
            frame.H[run],
            law.alpha_x,
            law.plane_normal,
            law.d,
            frame.target_plane_px[run][used],
            frame.current_plane_px[run][used],
        )


def batched(frame, law) -> None:
    runs = np.isfinite(frame.H).all((1, 2))
    matches = (frame.target_plane_px, frame.current_plane_px, frame.plane_inliers)
    decompose_runs(frame.H, law.alpha_x, law.plane_normal, law.d, runs, matches)


def per_frame_times(function, frames, *arguments) -> np.ndarray:
    """Seconds per frame of ``function(frame, *arguments)``."""
    times = []
    for frame in frames:
        began = time.perf_counter()
        function(frame, *arguments)
        times.append(time.perf_counter() - began)
    return np.array(times)


def results(runs: int = 100) -> dict:
    frames = recorded_frames(runs)
    law = make_controller("decomposition")
    batched(frames[0], law)  # compiled kernels loaded
    context = SimulationSettings(controller=law).control_context()
    step = law.start(runs, context).step
    single = law.start(1, context).step
    return {
        "runs": runs,
        "frames": len(frames),
        "opencv_per_run": per_frame_times(per_run_loop, frames, law) / runs,
        "compiled_per_run": per_frame_times(batched, frames, law) / runs,
        "step_per_run": per_frame_times(lambda f: step(f), frames) / runs,
        "single_step": per_frame_times(single, [_first_run(frame) for frame in frames]),
    }


def _first_run(frame):
    """The frame of run 0 alone."""
    changes = {}
    for field in fields(frame):
        value = getattr(frame, field.name)
        if isinstance(value, np.ndarray) and value.ndim >= 1 and len(value) == len(frame.h13):
            changes[field.name] = value[:1]
    return replace(frame, **changes)


def report(measured: dict) -> str:
    def cell(times: np.ndarray) -> str:
        return f"{np.median(times) * 1e6:.2f} µs (p99 {np.percentile(times, 99) * 1e6:.2f})"

    opencv, compiled = measured["opencv_per_run"], measured["compiled_per_run"]
    return "\n".join(
        [
            "# Decomposition benchmark",
            "",
            f"{platform.machine()}, Python {platform.python_version()}, NumPy {np.__version__}; "
            f"{measured['frames']} recorded frames of {measured['runs']} runs",
            "",
            "| what | per run and frame | ratio (median) |",
            "|---|---|---|",
            f"| OpenCV decomposition + filter, run by run | {cell(opencv)} | 1.0 |",
            f"| compiled, one call for the batch | {cell(compiled)} | "
            f"{np.median(opencv) / np.median(compiled):.1f}x faster |",
            f"| the controller's whole step, batch of {measured['runs']} | "
            f"{cell(measured['step_per_run'])} | |",
            f"| the controller's whole step, one run | {cell(measured['single_step'])} | |",
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    print(report(results(parser.parse_args().runs)))


if __name__ == "__main__":
    main()

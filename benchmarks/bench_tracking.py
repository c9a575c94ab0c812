"""The tracking front end against detecting every frame and against one Lucas-Kanade call.

Run: ``python benchmarks/bench_tracking.py``.  The frames of the paper's law's exact 100 s
loop from the start of Fig. 4 (1000 frames, 640 x 480), rendered in grey with the closed
loop's blur and noise; per frame, the tracker's wall time (rendering excluded) and, right
after it, one 200-point ``cv2.calcOpticalFlowPyrLK`` call (21 px window, 3 levels) between
two of the frames (the medians compared: timed apart, the reference call's median varied
from 1.4 to 2.2 ms between runs of this machine); the detection path (``measure_images``)
on every 50th frame.  All in this run, on this machine.

The tracker is told the frames come at 30 frames/s (the p99 target is one such period), so a
re-detection it runs in the background has ``adopt_after_s`` (0.3 s: 9 frames) before it is
adopted.  Here the frames come back to back, faster than a camera's, so the adopting frame
waits for the worker; its cost is taken as a robot would see it, what it waited replaced by the
detection's cost beyond those 9 periods (``homovis.sim.rendered_source.background_charge_s``).
"""

from __future__ import annotations

import platform
import time

import cv2
import numpy as np

from homovis.experiments.closed_loop import FIG4_START
from homovis.images.pair import detect, measure_images
from homovis.images.rendering import default_world, render
from homovis.images.tracking import PlaneTracker
from homovis.model.camera import Camera
from homovis.sim.rendered_source import background_charge_s
from homovis.sim.simulation import SimulationSettings, simulate

CAMERA_PERIOD_S = 1 / 30


def results() -> dict:
    camera, world = Camera.from_focal_length(), default_world()
    poses = simulate(np.asarray(FIG4_START), SimulationSettings(measurement="exact")).pose[:, 0]
    rng = np.random.default_rng(0)
    frames = [render(world, camera, p, 0.5, 1.0, rng=rng, grayscale=True) for p in poses]
    target = detect(render(world, camera, np.zeros(3), 0.5, 1.0, rng=rng, grayscale=True))
    corners = cv2.goodFeaturesToTrack(frames[100], 200, 0.01, 10).astype(np.float32)
    tracker = PlaneTracker(target, camera.alpha_x, period_s=CAMERA_PERIOD_S)
    tracked, lk, background = [], [], []
    for frame in frames:  # the reference call interleaved: both under the same conditions
        began = time.perf_counter()
        record = tracker.measure(frame, np.random.default_rng(0)).track
        spent = time.perf_counter() - began
        if record.adopted:
            spent += background_charge_s(record, tracker.adopt_frames, CAMERA_PERIOD_S)
            background.append(record.detection_ms)
        tracked.append(spent)
        began = time.perf_counter()
        cv2.calcOpticalFlowPyrLK(
            frames[100], frames[101], corners, None, winSize=(21, 21), maxLevel=3
        )
        lk.append(time.perf_counter() - began)
    detected = []
    for frame in frames[::50]:
        began = time.perf_counter()
        measure_images(target, frame)
        detected.append(time.perf_counter() - began)
    return {
        "tracked_ms": np.array(tracked) * 1e3,
        "detect_ms": float(np.median(detected) * 1e3),
        "lk_ms": float(np.median(lk) * 1e3),
        "redetections": tracker.redetections,
        "background_ms": background,
        "budget_ms": tracker.adopt_frames * CAMERA_PERIOD_S * 1e3,
    }


def report(measured: dict) -> str:
    tracked = measured["tracked_ms"][1:]  # the first frame is a detection
    median, p99 = float(np.median(tracked)), float(np.percentile(tracked, 99))
    return "\n".join(
        [
            "# The tracking front end, detection every frame and one Lucas-Kanade call",
            "",
            f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
            f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads",
            "| per frame (rendering excluded) | ms | ratio |",
            "|---|---|---|",
            f"| tracker, median over 1000 frames | {median:.2f} | "
            f"{median / measured['lk_ms']:.1f}x one LK call |",
            f"| tracker, p99 (re-detections: {measured['redetections']}, "
            f"{len(measured['background_ms'])} of them in the background) | {p99:.2f} | |",
            "| background re-detection, on its worker, most | "
            f"{max(measured['background_ms'], default=float('nan')):.0f} | "
            f"of {measured['budget_ms']:.0f} ms before adoption |",
            "| one calcOpticalFlowPyrLK, 200 points, 21 px, 3 levels, median of 1000 | "
            f"{measured['lk_ms']:.2f} | 1 |",
            "| detection path (measure_images), median of 21 frames | "
            f"{measured['detect_ms']:.0f} | {measured['detect_ms'] / median:.0f}x the tracker |",
        ]
    )


def main() -> None:
    """Print the table (module docstring)."""
    print(report(results()))


if __name__ == "__main__":
    main()

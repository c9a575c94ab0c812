"""One frame of the vision front end (H + epipoles + angles) against cv2.findHomography alone.

Run: ``python benchmarks/bench_vision_frame.py``.  Same run, same points (100 plane
+ 40 off-plane matches at the paper's start, sigma = 0.3 px); medians of repeats.
"""

from __future__ import annotations

import platform
import statistics
import timeit

import cv2
import numpy as np

from homovis.experiments.estimation import PAPER_START
from homovis.model.camera import Camera
from homovis.model.scene import make_scene
from homovis.model.views import take_view, target_view
from homovis.vision.frame import ESTIMATORS, FrontEndOptions, measure_views


def median_time(function, number: int, repeat: int = 7) -> float:
    return statistics.median(timeit.repeat(function, number=number, repeat=repeat)) / number


def results() -> dict:
    """Median time per frame [s] of each row, measured in this run, and the match counts."""
    camera = Camera.from_focal_length()
    scene = make_scene(camera, seed=0)
    rng = np.random.default_rng(0)
    target = target_view(camera, scene, 0.3, rng)
    current = take_view(camera, scene, np.asarray(PAPER_START), 0.3, rng)
    seen = current.plane_visible
    p1, p2 = target.plane_px[seen], current.plane_px[seen]
    batch = take_view(camera, scene, np.broadcast_to(PAPER_START, (200, 3)), 0.3, rng)
    rows = {
        "cv2.findHomography, least squares (method 0)": lambda: cv2.findHomography(p1, p2, 0),
        "cv2.findHomography, USAC_MAGSAC": lambda: cv2.findHomography(p1, p2, cv2.USAC_MAGSAC, 2.0),
    }
    for estimator in ESTIMATORS:
        rows[frame_row(estimator)] = lambda e=estimator: measure_views(
            target, current, camera.alpha_x, FrontEndOptions(e)
        )
    timings = {name: median_time(function, 200) for name, function in rows.items()}
    timings[BATCHED_ROW] = median_time(lambda: measure_views(target, batch, camera.alpha_x), 5)
    timings[BATCHED_ROW] /= 200
    return {"timings": timings, "plane": int(seen.sum()), "offplane": len(scene.offplane_points)}


def frame_row(estimator: str) -> str:
    return f"homovis frame: H ({estimator}) + epipoles + angles"


BATCHED_ROW = "homovis frame (dlt), 200 frames batched, per frame"
LEAST_SQUARES_ROW = "cv2.findHomography, least squares (method 0)"


def report(measured: dict) -> str:
    timings = measured["timings"]
    reference = timings[LEAST_SQUARES_ROW]
    lines = [
        "# Vision frame benchmark",
        "",
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"NumPy {np.__version__}, OpenCV {cv2.__version__}",
        "",
        f"{measured['plane']} plane + {measured['offplane']} off-plane matches, sigma = 0.3 px",
        "",
        "| what | median per frame | ratio to cv2.findHomography (least squares) |",
        "|---|---|---|",
    ]
    lines += [
        f"| {name} | {seconds * 1e3:.3f} ms | {seconds / reference:.1f} |"
        for name, seconds in timings.items()
    ]
    return "\n".join(lines)


def main() -> None:
    print(report(results()))


if __name__ == "__main__":
    main()

"""One frame of the closed loop on rendered images, step by step, against a simulated frame.

Run: ``python benchmarks/bench_rendered_frame.py``.  The current image from the start of
Fig. 4 (640 x 480), the target's features detected once (as the closed loop does); medians
of repeats, all in this run.  The simulated frame is the image front end on projected points
(``homovis.vision.frame.measure_views``, 100 plane + 40 off-plane points) — what a rendered frame
replaces.  The frame measured from the matches alone (``align=False``) is the obvious
alternative to aligning the plane on the images.
"""

from __future__ import annotations

import platform
import statistics
import time

import cv2
import numpy as np

from homovis.experiments.closed_loop import FIG4_START
from homovis.images.pair import DEFAULT_MAX_FEATURES, detect, match, measure_images, measure_matches
from homovis.images.rendering import default_world, render
from homovis.model.camera import Camera
from homovis.model.scene import make_scene
from homovis.model.views import take_view, target_view
from homovis.vision.frame import measure_views

REPEATS = 15


def median_time(function, repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        function()
        times.append(time.perf_counter() - began)
    return statistics.median(times)


def results() -> dict:
    camera, world = Camera.from_focal_length(), default_world()
    pose = np.asarray(FIG4_START)
    target = detect(render(world, camera, np.zeros(3)))
    image = render(world, camera, pose)
    current = detect(image)
    matches = match(target, current)
    centre = np.array([(camera.width - 1) / 2, (camera.height - 1) / 2])
    scene = make_scene(camera, seed=0)
    rng = np.random.default_rng(0)
    simulated_target = target_view(camera, scene, 0.3, rng)
    simulated = take_view(camera, scene, pose, 0.3, rng)
    steps = {
        "render (warpPerspective per face)": lambda: render(world, camera, pose),
        f"detect: SIFT, at most {DEFAULT_MAX_FEATURES} features": lambda: detect(image),
        "match: ratio test + cross-check": lambda: match(target, current),
        "estimate from the matches alone: USAC plane, DLT, epipoles, angles": lambda: (
            measure_matches(matches, 600.0, centre)
        ),
        "estimate with the plane aligned on the images (the default)": lambda: measure_matches(
            matches, 600.0, centre, views=(target, current)
        ),
        "whole frame, matches alone (align=False)": lambda: measure_images(
            target, render(world, camera, pose), align=False
        ),
        "whole frame (render + measure_images)": lambda: measure_images(
            target, render(world, camera, pose)
        ),
        "simulated frame (measure_views on points)": lambda: measure_views(
            simulated_target, simulated, camera.alpha_x
        ),
    }
    return {
        "timings": {name: median_time(f) for name, f in steps.items()},
        "features": (len(target.points), len(current.points)),
        "matches": len(matches.target_px),
        "threads": cv2.getNumThreads(),
    }


def report(measured: dict) -> str:
    timings = measured["timings"]
    whole = timings["whole frame (render + measure_images)"]
    simulated = timings["simulated frame (measure_views on points)"]
    lines = [
        "# Rendered frame benchmark",
        "",
        f"{platform.machine()}, Python {platform.python_version()}, OpenCV {cv2.__version__} "
        f"({measured['threads']} threads); {measured['features'][0]} target and "
        f"{measured['features'][1]} current features, {measured['matches']} matches",
        "",
        "| step | median | share of the whole frame |",
        "|---|---|---|",
    ]
    lines += [
        f"| {name} | {seconds * 1e3:.1f} ms | {seconds / whole:.0%} |"
        for name, seconds in timings.items()
    ]
    alone = timings["whole frame, matches alone (align=False)"]
    lines += [
        "",
        f"A rendered frame costs {whole / simulated:.0f}x a simulated one; a 100 s loop at 10 "
        f"frames/s about {1000 * whole:.0f} s. Aligning the plane on the images costs "
        f"{whole / alone:.2f}x the frame measured from the matches alone.",
    ]
    return "\n".join(lines)


def main() -> None:
    print(report(results()))


if __name__ == "__main__":
    main()

"""The two images of the method: target and current view, H-mapped points, parallax, epipole."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.model.camera import Camera
from homovis.model.views import View
from homovis.vision.frame import Measurement
from homovis.vision.homography import apply


def views_figure(camera: Camera, target: View, current: View, estimate: Measurement) -> Figure:
    """Left: the target image; right: the current image with H p1 and the parallax lines.

    ``estimate`` is ``measure_views(target, current, ...)`` for one frame (no batch axis).

    Parameters
    ----------
    camera : Camera
    target, current : View
        One frame each.
    estimate : Measurement
        ``measure_views(target, current, ...)`` for that frame (no batch axis).

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(12, 4.8), layout="constrained")
    left, right = figure.subplots(1, 2)
    seen = target.plane_visible & current.plane_visible
    off = target.offplane_visible & current.offplane_visible
    left.plot(*target.plane_px[seen].T, "o", ms=3, label="plane points")
    left.plot(*target.offplane_px[off].T, "^", ms=4, label="off-plane points")
    right.plot(*current.plane_px[seen].T, "o", ms=3, label="plane points")
    mapped = apply(estimate.H, target.offplane_px[off])
    right.plot(*current.offplane_px[off].T, "^", ms=4, label="off-plane points $p_2$")
    right.plot(*mapped.T, "x", ms=4, color="k", label="$H p_1$ of off-plane points")
    epipole = estimate.epipoles.current
    if abs(epipole[2]) > 1e-12:
        e = epipole[:2] / epipole[2]
        for start, end in zip(mapped, current.offplane_px[off], strict=True):
            far = e if np.linalg.norm(e) < 5 * camera.width else end
            right.plot([start[0], far[0]], [start[1], far[1]], color="tab:gray", lw=0.5)
        right.plot(*e, "r*", ms=12, label="current epipole $e_c$")
    for ax, title in ((left, "target image"), (right, "current image")):
        ax.set_xlim(-camera.width / 2, camera.width / 2)
        ax.set_ylim(camera.height / 2, -camera.height / 2)
        ax.set_aspect("equal")
        ax.set_xlabel("u [px] (from the image centre)")
        ax.set_ylabel("v [px]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    figure.suptitle(
        f"h13 = {estimate.h13:.2f} px, h33 = {estimate.h33:.4f}, "
        f"φ = {np.rad2deg(estimate.phi):.3f}°, "
        f"φ_t = {np.rad2deg(estimate.phi_t):.3f}°, median parallax {estimate.parallax_px:.1f} px"
    )
    return figure


def image_tracks_figure(camera: Camera, scene, runs: list[tuple[str, np.ndarray]]) -> Figure:
    """Where the scene points travel in the current image along runs, against the image border.

    ``runs`` holds (label, poses (K, 3)); a point's track is drawn while it is in front of
    the camera, and the fraction of points inside the border is given per run.

    Parameters
    ----------
    camera : Camera
    scene : Scene
    runs : list of tuple
        (label, poses (K, 3): x [m], z [m], phi [rad]).

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(5.6 * len(runs), 4.6), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(runs)))
    points = np.vstack([scene.plane_points, scene.offplane_points])
    for ax, (label, poses) in zip(axes, runs, strict=True):
        pixels, visible = camera.project(points, poses)
        for track in np.swapaxes(pixels, 0, 1):
            ax.plot(track[:, 0], track[:, 1], lw=0.5, alpha=0.6)
        ax.plot(*pixels[0].T, "k.", ms=2, label="start")
        w, h = camera.width / 2, camera.height / 2
        ax.plot([-w, w, w, -w, -w], [-h, -h, h, h, -h], "r-", lw=1.5, label="image border")
        ax.set_xlim(-2.2 * w, 2.2 * w)
        ax.set_ylim(2.2 * h, -2.2 * h)
        ax.set_aspect("equal")
        ax.set_xlabel("u [px]")
        ax.set_ylabel("v [px]")
        inside = visible.mean(axis=1)
        ax.set_title(
            f"{label}: in view {inside.min():.0%}–{inside.max():.0%} of the points", fontsize=9
        )
        ax.legend(fontsize=7, loc="lower left")
        ax.grid(True, alpha=0.3)
    figure.suptitle("Image trajectories of the scene points along the runs")
    return figure

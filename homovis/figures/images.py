"""The two images of the method: target and current view, H-mapped points, parallax, epipole."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.camera import Camera
from homovis.homography import apply
from homovis.imaging import View
from homovis.vision import Measurement


def views_figure(camera: Camera, target: View, current: View, estimate: Measurement) -> Figure:
    """Left: the target image; right: the current image with H p1 and the parallax lines.

    ``estimate`` is ``measure_views(target, current, ...)`` for one frame (no batch axis).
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

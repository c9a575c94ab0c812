"""Two camera images side by side with their matches in three classes and both epipoles."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.images.pair import PairMeasurement
from homovis.vision.homography import apply

CLASSES = (("plane", "tab:green", "on the plane"), ("parallax", "tab:orange", "parallax"))


def matches_figure(
    target_image: np.ndarray, current_image: np.ndarray, result: PairMeasurement
) -> Figure:
    """Left the target image, right the current one; plane matches, parallax matches and
    rejected matches in three colours, the parallax vectors H p1 -> p2 in the current image,
    and the epipole in each image where it lies near it.

    Parameters
    ----------
    target_image, current_image : numpy.ndarray
        The pair.
    result : PairMeasurement
        ``measure_images`` of the pair.

    Returns
    -------
    matplotlib.figure.Figure
    """
    height, width = np.asarray(target_image).shape[:2]
    figure = Figure(figsize=(13, 5.2), layout="constrained")
    axes = figure.subplots(1, 2)
    m = result.matches
    for ax, image, points, title in (
        (axes[0], target_image, m.target_px, "target image"),
        (axes[1], current_image, m.current_px, "current image"),
    ):
        ax.imshow(image, cmap="gray" if np.ndim(image) == 2 else None)
        for name, colour, label in CLASSES:
            chosen = getattr(m, name)
            ax.plot(
                *points[chosen].T,
                "o",
                ms=3,
                mfc="none",
                color=colour,
                label=f"{label} ({int(chosen.sum())})",
            )
        ax.plot(
            *points[m.rejected].T,
            "x",
            ms=3,
            color="tab:red",
            label=f"rejected ({int(m.rejected.sum())})",
        )
        ax.set_title(title)
        ax.set_xlabel("column [px]")
        ax.set_ylabel("row [px]")
    centre = np.asarray(result.principal_point)
    if m.parallax.any():  # parallax vectors H p1 -> p2: their lines meet at e_c
        mapped = apply(result.H, m.target_px[m.parallax] - centre) + centre
        for start, end in zip(mapped, m.current_px[m.parallax], strict=True):
            axes[1].plot([start[0], end[0]], [start[1], end[1]], color="tab:orange", lw=0.8)
    for ax, epipole, name in (
        (axes[0], result.epipole_target, "$e_t$"),
        (axes[1], result.epipole_current, "$e_c$"),
    ):
        if epipole is not None and abs(epipole[2]) > 1e-12:
            e = epipole[:2] / epipole[2] + centre
            if -width <= e[0] <= 2 * width and -height <= e[1] <= 2 * height:
                ax.plot(*e, "*", ms=14, color="tab:blue", label=f"epipole {name}")
        ax.set_xlim(-0.5, width - 0.5)
        ax.set_ylim(height - 0.5, -0.5)
        ax.legend(loc="lower left", fontsize=8)
    figure.suptitle(
        f"status {result.status.name.lower()}: h13 = {result.h13:.2f} px, h33 = {result.h33:.4f}, "
        f"phi = {np.degrees(result.phi):.2f} deg, phi_t = {np.degrees(result.phi_t):.2f} deg"
    )
    return figure

"""Maps of det L and of condition (11) over (x, z) for several headings (Section IV-B)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis import generated

FIELD_OF_WORK_DEG = 40.0  # |phi_t| limit of the paper's field of work


def determinant_maps_figure(
    headings_deg: tuple[float, ...] = (-30.0, 0.0, 30.0),
    n_z: float = -0.69,
    d: float = 15.0,
    alpha_x: float = 600.0,
    x_range_m: tuple[float, float] = (-20.0, 20.0),
    z_range_m: tuple[float, float] = (-30.0, 20.0),
    samples: int = 241,
) -> Figure:
    """det L / det L(target) (rows: printed, rigid model), its zero line and the field of work.

    The zero line of det L is where condition (11) fails (with x = -z tan phi_t); the
    dashed wedge is |phi_t| <= 40 deg with the target ahead, the dotted line the plane's
    depth on the target's axis.

    Parameters
    ----------
    headings_deg : tuple of float
        One column per heading [deg].
    n_z : float
        [-].
    d : float
        [m].
    alpha_x : float
        [px].
    x_range_m, z_range_m : tuple of float
        [m].
    samples : int
        Grid points per axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    x, z = np.meshgrid(np.linspace(*x_range_m, samples), np.linspace(*z_range_m, samples))
    figure = Figure(figsize=(4.2 * len(headings_deg), 7.6), layout="constrained")
    axes = figure.subplots(2, len(headings_deg), squeeze=False)
    at_target = -alpha_x * n_z / d
    for row, model in enumerate(("printed", "rigid")):
        for column, heading in enumerate(headings_deg):
            ax = axes[row, column]
            det = (
                generated.MODELS[model].decoupling_determinant_pose(
                    x, z, np.deg2rad(heading), alpha_x, n_z, d
                )
                / at_target
            )
            image = ax.pcolormesh(
                x, z, np.clip(det, -2, 2), cmap="RdBu", vmin=-2, vmax=2, shading="auto"
            )
            ax.contour(x, z, det, levels=[0.0], colors="k", linewidths=1.5)
            wedge = np.tan(np.deg2rad(FIELD_OF_WORK_DEG)) * np.abs(z_range_m[0])
            ax.plot([0, -wedge], [0, z_range_m[0]], "k--", lw=1)
            ax.plot([0, wedge], [0, z_range_m[0]], "k--", lw=1)
            ax.axhline(d / abs(n_z), color="k", ls=":", lw=1)
            ax.plot(0, 0, "k*", ms=9)
            ax.set_title(f"{model} model, φ = {heading:g}°", fontsize=10)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("z [m]")
            ax.set_aspect("equal")
    figure.colorbar(image, ax=axes, label="det L / det L(target)  (black: det L = 0)", shrink=0.8)
    figure.suptitle(
        f"Where L is invertible: n_z = {n_z}, d = {d} m; dashed: field of work |φ_t| ≤ 40°"
    )
    return figure

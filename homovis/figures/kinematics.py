"""Drawing of the printed-vs-rigid discrepancy: optical axis vs heading.

Section III of the paper; docs/design-notes.md §2.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis import generated
from homovis.model.truth import target_bearing


def optical_axis_figure(pose: tuple[float, float, float] | None = None) -> Figure:
    """Top view (x right, z up) of the robot at ``pose``: where each model moves it.

    The default pose is (-5 m, -15 m) with the heading phi = phi_t that the desired
    trajectories aim for: the rigid robot then drives straight at the target, the
    printed one 2 phi_t off the line.

    Arrows: the current camera's optical axis R^T e3 = (-sin phi, cos phi), which is the
    rigid model's velocity, and the printed model's velocity (+sin phi, cos phi); the line
    to the target and the bearing phi_t = -atan(x / z).

    Parameters
    ----------
    pose : tuple of float, optional
        x [m], z [m], phi [rad].

    Returns
    -------
    matplotlib.figure.Figure
    """
    if pose is None:
        pose = (-5.0, -15.0, float(target_bearing(np.array([-5.0, -15.0, 0.0]))))
    x, z, phi = pose
    figure = Figure(figsize=(6.5, 6.5), layout="constrained")
    ax = figure.subplots()
    length = 0.35 * np.hypot(x, z)
    for model, color, label in (
        ("rigid", "tab:green", "rigid: x' = -v sin φ (along the optical axis)"),
        ("printed", "tab:red", "printed eq. (4): x' = +v sin φ"),
    ):
        x_dot, z_dot, _ = generated.MODELS[model].state_derivative(phi, 1.0, 0.0)
        ax.annotate(
            "",
            (x + length * x_dot, z + length * z_dot),
            (x, z),
            arrowprops={"arrowstyle": "-|>", "color": color, "lw": 2.5},
        )
        ax.plot([], [], color=color, lw=2.5, label=label)
    ax.plot([x, 0], [z, 0], "k--", lw=1, label="line to the target")
    bearing = float(target_bearing(np.array(pose)))
    ax.plot(0, 0, "k*", ms=14, label="target (0, 0, 0°)")
    ax.plot(x, z, "ko", ms=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center right", fontsize=8)
    ax.set_title(
        f"Where the robot goes with v > 0, ω = 0\n(x, z) = ({x:g}, {z:g}) m, "
        f"φ = {np.rad2deg(phi):.1f}°, φ_t = {np.rad2deg(bearing):.1f}°"
    )
    ax.set_xlim(min(x, 0) - 0.5 * length, max(x, 0) + 1.6 * length)
    ax.set_ylim(z - 0.3 * length, 0.3 * length + 1)
    return figure

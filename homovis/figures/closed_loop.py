"""Figures of closed-loop runs: Fig. 3 (desired trajectories, paths), Fig. 4 a-g (time series)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.core.validation import InputError
from homovis.sim.simulation import SimulationResult

# (label, result, run index within the result's batch)
Run = tuple[str, SimulationResult, int]

FIG4_PANELS = (
    ("(a)", "x [m]", lambda r, i: r.pose[:, i, 0]),
    ("(b)", "z [m]", lambda r, i: r.pose[:, i, 1]),
    ("(c)", r"$\phi$ [deg]", lambda r, i: np.rad2deg(r.pose[:, i, 2])),
    ("(d)", "v [m/s]", lambda r, i: r.v[:, i]),
    ("(e)", r"$\omega$ [deg/s]", lambda r, i: np.rad2deg(r.omega[:, i])),
    ("(f)", "$h_{13}$ [px]", lambda r, i: r.h13[:, i]),
    ("(g)", "$h_{33}$ [-]", lambda r, i: r.h33[:, i]),
)
LINE_STYLES = ("-", "--", "-.", ":")


def run_panels_figure(runs: list[Run], thick_first: bool = True) -> Figure:
    """Fig. 4 (a)-(g): x, z, phi, v, omega, h13, h33 against time, one line per run.

    The first run is drawn thick and the others thin, as in the paper (noise-free
    thick, noisy thin); desired h13 and h33 of the first run are dashed.

    Parameters
    ----------
    runs : list of tuple
        (label, SimulationResult, run index).
    thick_first : bool
        Draw the first run thick.

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(12, 8), layout="constrained")
    axes = figure.subplots(3, 3).ravel()
    for ax, (tag, label, series) in zip(axes, FIG4_PANELS, strict=False):
        for k, (name, result, index) in enumerate(runs):
            width = 2.4 if (k == 0 and thick_first) else 0.9
            ax.plot(result.t, series(result, index), lw=width, label=name)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.set_title(tag, loc="left")
        ax.grid(True, alpha=0.3)
    _, first, index = runs[0]
    axes[5].plot(first.t, first.h13_d[:, index], "k:", lw=1.2, label="desired")
    axes[6].plot(first.t, first.h33_d[:, index], "k:", lw=1.2, label="desired")
    axes[0].legend(fontsize=8)
    axes[5].legend(fontsize=8)
    name, result, index = runs[0]
    axes[7].plot(result.pose[:, index, 0], result.pose[:, index, 1], lw=2.0)
    for _, other, j in runs[1:]:
        axes[7].plot(other.pose[:, j, 0], other.pose[:, j, 1], lw=0.9)
    axes[7].plot(0, 0, "k*", ms=10)
    axes[7].set_xlabel("x [m]")
    axes[7].set_ylabel("z [m]")
    axes[7].set_title("path", loc="left")
    axes[7].set_aspect("equal", adjustable="datalim")
    axes[7].grid(True, alpha=0.3)
    axes[8].plot(result.t, result.fraction_in_view[:, index], lw=2.0)
    for _, other, j in runs[1:]:
        axes[8].plot(other.t, other.fraction_in_view[:, j], lw=0.9)
    axes[8].set_xlabel("t [s]")
    axes[8].set_ylabel("scene points in view [-]")
    axes[8].set_ylim(0, 1.05)
    axes[8].grid(True, alpha=0.3)
    settings = runs[0][1].settings
    figure.suptitle(
        f"Closed loop: {settings.controller.name} controller, {settings.world} world, "
        f"{settings.measurement} measurements, period {settings.period_s:g} s"
    )
    return figure


def fig3_figure(result: SimulationResult, labels: list[str]) -> Figure:
    """Fig. 3: (a) desired h13, (b) desired h33 against time, (c) the paths to the target.

    Parameters
    ----------
    result : SimulationResult
        The three starts' runs.
    labels : list of str
        One per run.

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(13, 4.2), layout="constrained")
    axes = figure.subplots(1, 3)
    for i, label in enumerate(labels):
        style = LINE_STYLES[i % len(LINE_STYLES)]
        axes[0].plot(result.t, result.h13_d[:, i], style, label=label)
        axes[1].plot(result.t, result.h33_d[:, i], style, label=label)
        axes[2].plot(result.pose[:, i, 0], result.pose[:, i, 1], style, label=label)
    axes[2].plot(0, 0, "k*", ms=10, label="target")
    for ax, tag, ylabel in zip(
        axes, ("(a)", "(b)", "(c)"), ("$h_{13}^d$ [px]", "$h_{33}^d$ [-]", "z [m]"), strict=True
    ):
        ax.set_title(tag, loc="left")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axes[0].set_xlabel("t [s]")
    axes[1].set_xlabel("t [s]")
    axes[2].set_xlabel("x [m]")
    axes[2].set_aspect("equal", adjustable="datalim")
    axes[2].legend(fontsize=8)
    settings = result.settings
    figure.suptitle(
        f"Desired trajectories and paths ({settings.controller.name} controller, "
        f"{settings.world} world, "
        f"{settings.measurement} measurements)"
    )
    return figure


def plot_run(result: SimulationResult, run: int = 0) -> Figure:
    """Fig. 4-style panels (states, commands, h13, h33 and the path) of one run of ``result``.

    Parameters
    ----------
    result : SimulationResult
    run : int
        Which run of the batch.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(result, SimulationResult):
        raise InputError(f"result must be a SimulationResult, got {type(result).__name__}")
    runs = result.pose.shape[1]
    if isinstance(run, bool) or not isinstance(run, (int, np.integer)) or not 0 <= run < runs:
        raise InputError(f"run must be an integer in [0, {runs - 1}], got {run!r}")
    return run_panels_figure([(f"run {run} (seed {result.seeds[run]})", result, run)])

"""The car's figures: its paths beside the Reeds-Shepp paths, and its basins."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.experiments.attraction import Attraction
from homovis.experiments.car import CarRuns
from homovis.figures.attraction import add_colorbar, draw_attraction


def car_paths_figure(pairs: dict[str, tuple[CarRuns, CarRuns]]) -> Figure:
    """One panel per car: each start's path under ``extended-car`` (solid) and the
    Reeds-Shepp shortest path the oracle drives (dashed), in the target's frame.

    Parameters
    ----------
    pairs : dict
        Panel title -> (``extended-car``'s runs, ``reeds-shepp``'s runs on the same starts).

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(5.2 * len(pairs), 5.6), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(pairs), squeeze=False)).ravel()
    for ax, (title, (ours, oracle)) in zip(axes, pairs.items(), strict=True):
        colours = [f"C{k}" for k in range(len(ours.starts))]
        for run, colour in enumerate(colours):
            ax.plot(ours.paths[:, run, 0], ours.paths[:, run, 1], color=colour, lw=1.2)
            ax.plot(oracle.paths[:, run, 0], oracle.paths[:, run, 1], "--", color=colour, lw=1)
            x, z, _ = ours.starts[run]
            label = f"{ours.path_length_m[run]:.0f} m vs {oracle.path_length_m[run]:.0f} m"
            ax.plot(x, z, "o", color=colour, ms=5, label=label)
        ax.plot(0, 0, "k*", ms=12)
        ax.set_title(f"{title}\nsolid extended-car, dashed Reeds-Shepp", fontsize=9)
        ax.set_xlabel("x [m] (rear axle)")
        ax.set_ylabel("z [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, title="path lengths", title_fontsize=7, loc="lower right")
    return figure


def car_basin_figure(panels: dict[str, CarRuns], tolerance: str) -> Figure:
    """One map per car and grid: each start position coloured by the share of its in-view
    headings from which ``extended-car`` converged.

    Parameters
    ----------
    panels : dict
        Title -> runs.
    tolerance : str
        What converged means, for the title (e.g. "2 cm and 0.5°").

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(4.6 * len(panels), 5.4), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(panels), squeeze=False)).ravel()
    image = None
    for ax, (title, runs) in zip(axes, panels.items(), strict=True):
        fraction = runs.converged.mean()
        image = draw_attraction(ax, _as_attraction(runs), f"{title}: {fraction:.0%} converge")
    if image is not None:
        headings = float(
            np.degrees(np.abs(np.concatenate([r.starts[:, 2] for r in panels.values()])).max())
        )
        add_colorbar(figure, image, axes, round(headings))
    figure.suptitle(f"extended-car from the in-view grid starts (within {tolerance})")
    return figure


def _as_attraction(runs: CarRuns) -> Attraction:
    every = np.ones(len(runs.starts), bool)
    final = runs.paths[-1, :, :2]
    statuses = ["converged" if c else "not_converged" for c in runs.converged]
    return Attraction(
        runs.controller, "exact", 0.0, runs.starts, every, runs.converged, final, statuses, True
    )

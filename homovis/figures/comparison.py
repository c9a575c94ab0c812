"""The controllers compared: a region-of-attraction map per controller and case, and the noise
sweep with every controller."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.experiments.attraction import Attraction
from homovis.figures.attraction import add_colorbar, draw_attraction

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def comparison_figure(
    maps: dict[str, list[Attraction]], noise: list[tuple[float, Attraction]]
) -> Figure:
    """Top rows: one map per controller for each case in ``maps`` (keyed by a short label;
    same colour scale);
    bottom: final position and orientation error against sigma (median, band to p90).

    Parameters
    ----------
    maps : dict
        Short case label -> one Attraction per controller.
    noise : list of tuple
        (sigma [px], Attraction) of the noise sweep.

    Returns
    -------
    matplotlib.figure.Figure
    """
    controllers = [a.controller for a in next(iter(maps.values()))]
    columns = len(controllers)
    figure = Figure(figsize=(3.6 * columns, 3.5 * (len(maps) + 1)), layout="constrained")
    grid = figure.add_gridspec(len(maps) + 1, columns)
    images, map_axes = [], []
    for row, (case, results) in enumerate(maps.items()):
        for column, result in enumerate(results):
            ax = figure.add_subplot(grid[row, column])
            converged = result.converged[result.in_view].mean() if result.in_view.any() else 0
            title = f"{result.controller}, {case}\n{converged:.0%} of in-view starts converge"
            images.append(draw_attraction(ax, result, title))
            ax.legend().set_visible(False)
            map_axes.append(ax)
    add_colorbar(figure, images[-1], map_axes)
    bottom = grid[len(maps), :].subgridspec(1, 2)
    position_ax, orientation_ax = (figure.add_subplot(bottom[0, k]) for k in range(2))
    for colour, controller in zip(COLOURS, controllers, strict=False):
        points = sorted((s, a) for s, a in noise if a.controller == controller)
        if not points:
            continue
        sigmas = [s for s, _ in points]
        for ax, key in (
            (position_ax, "final_position_error_m"),
            (orientation_ax, "final_orientation_error_deg"),
        ):
            values = [np.array([run[key] for run in a.runs]) for _, a in points]
            median = [np.median(v) for v in values]
            p90 = [np.percentile(v, 90) for v in values]
            ax.plot(sigmas, median, "o-", color=colour, label=controller)
            ax.fill_between(sigmas, median, p90, color=colour, alpha=0.15)
    for ax, label in (
        (position_ax, "final position error [m]"),
        (orientation_ax, "final orientation error [deg]"),
    ):
        ax.set_xlabel("image noise sigma [px]")
        ax.set_ylabel(label)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(
            "Fig. 4(h) start (-5, -15, 5°): median, band to the 90th percentile", fontsize=9
        )
    position_ax.legend(fontsize=8)
    duration = maps[next(iter(maps))][0].duration_s
    figure.suptitle(
        f"Controllers compared, {duration:g} s runs (converged: within 0.1 m and 1° at the end)"
    )
    return figure

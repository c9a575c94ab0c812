"""Map of the region of attraction: converged fraction over the headings, per start position."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from homovis.experiments.attraction import Attraction


def attraction_figure(results: list[Attraction]) -> Figure:
    """One panel per result: each (x, z) of the grid coloured by the fraction of its headings
    that converged; crosses where the scene is not in view for some heading.

    Parameters
    ----------
    results : list of Attraction
        One panel each.

    Returns
    -------
    matplotlib.figure.Figure
    """
    columns = min(len(results), 2)
    rows = int(np.ceil(len(results) / columns))
    figure = Figure(figsize=(6.2 * columns, 5.2 * rows), layout="constrained")
    axes = np.atleast_1d(figure.subplots(rows, columns, squeeze=False)).ravel()
    images = [draw_attraction(ax, result) for ax, result in zip(axes, results, strict=False)]
    for ax in axes[len(results) :]:
        ax.set_visible(False)
    if images:
        add_colorbar(figure, images[-1], axes[: len(results)])
    duration = results[0].duration_s if results else 0.0
    figure.suptitle(f"Region of attraction (converged: within 0.1 m and 1° at t = {duration:g} s)")
    return figure


def add_colorbar(figure: Figure, image: Any, axes: Any, headings_deg: float = 30.0) -> None:
    """The colour scale every attraction panel shares (starts with headings up to
    ``headings_deg`` either way).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    image : matplotlib image
        A panel's image (its colour map).
    axes : matplotlib axes
        The panels the bar serves.
    headings_deg : float
        The grid's largest |heading| [deg] (for the label).
    """
    label = f"converged fraction over start headings φ ∈ [-{headings_deg:g}°, {headings_deg:g}°]"
    figure.colorbar(image, ax=axes, label=label, shrink=0.8)


def draw_attraction(ax: Axes, result: Attraction, title: str | None = None) -> Any:
    """One map on ``ax``: each start position coloured by its converged fraction (0 to 1).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    result : Attraction
    title : str, optional

    Returns
    -------
    matplotlib image
        The map (for ``add_colorbar``).
    """
    positions = np.unique(result.starts[:, :2], axis=0)
    fraction_list, blind_list = [], []
    for x, z in positions:
        here = (result.starts[:, 0] == x) & (result.starts[:, 1] == z)
        seen = here & result.in_view
        fraction_list.append(result.converged[seen].mean() if seen.any() else np.nan)
        blind_list.append(bool((here & ~result.in_view).any()))
    fractions, blind = np.array(fraction_list), np.array(blind_list)
    image = ax.scatter(
        positions[:, 0],
        positions[:, 1],
        c=fractions,
        cmap="RdYlGn",
        vmin=0,
        vmax=1,
        s=70,
        marker="s",
        edgecolors="k",
        linewidths=0.3,
    )
    ax.scatter(
        positions[blind, 0],
        positions[blind, 1],
        marker="x",
        color="k",
        s=25,
        label="scene not in view for some heading",
    )
    ax.plot(0, 0, "k*", ms=12, label="target")
    summary = result.summary()
    ax.set_title(
        title
        or f"{result.controller}, {summary['measurement']}: "
        f"{summary['converged_fraction_in_view']:.0%} of in-view starts converge",
        fontsize=9,
    )
    ax.set_xlabel("start x [m]")
    ax.set_ylabel("start z [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="center right")
    return image

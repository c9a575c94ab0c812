"""The wide-basin controller's region of attraction beside the paper's law's."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.experiments.attraction import Attraction
from homovis.figures.attraction import add_colorbar, draw_attraction


def basin_maps_figure(panels: dict[str, Attraction]) -> Figure:
    """One map per titled panel (e.g. the paper's law, then ``extended`` exact and under
    noise), side by side with one colour scale.

    Parameters
    ----------
    panels : dict
        Title -> Attraction.

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(5.0 * len(panels), 5.4), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(panels), squeeze=False)).ravel()
    image = None
    for ax, (title, result) in zip(axes, panels.items(), strict=True):
        summary = result.summary()
        fraction = summary["converged_fraction_in_view"]
        image = draw_attraction(ax, result, f"{title}: {fraction:.0%} of in-view starts")
    headings = max(float(np.degrees(np.abs(r.starts[:, 2]).max())) for r in panels.values())
    if image is not None:
        add_colorbar(figure, image, axes, round(headings))
    figure.suptitle("Region of attraction before and after (within 0.1 m and 1° at t = 150 s)")
    return figure

"""The observer's consistency along closed loops (``homovis.experiments.observer``)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from scipy.stats import chi2


def consistency_figure(found: dict) -> Figure:
    """The Monte-Carlo-averaged NIS per value against its 95 % bounds, frame by frame, and
    each run's estimate of n_z / d against the truth.

    Parameters
    ----------
    found : dict
        ``homovis.experiments.observer.consistency``'s result.

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(11.0, 4.0), layout="constrained")
    nis_ax, depth_ax = figure.subplots(1, 2)
    t, nis, values = found["t"], found["nis"], found["nis_values"]
    every = (values > 0).all(axis=1)
    dof = values[every].sum(axis=1)
    nis_ax.semilogy(t[every], np.nansum(nis[every], axis=1) / dof, lw=0.8, label="NIS per value")
    for q, style in ((0.025, "--"), (0.975, "--")):
        nis_ax.plot(t[every], chi2.ppf(q, dof) / dof, "k" + style, lw=0.8)
    nis_ax.plot([], [], "k--", lw=0.8, label="95 % bounds")
    nis_ax.set(xlabel="t [s]", ylabel="NIS per measured value [-]", title="Innovations")
    nis_ax.legend(loc="upper right")
    depth_ax.plot(t, found["c_s"], lw=0.8, alpha=0.7)
    depth_ax.axhline(found["true_c_s"], color="k", ls="--", lw=1.0, label="true n_z / d")
    depth_ax.set(
        xlabel="t [s]", ylabel="estimated n_z / d [1/m]", title="The plane's inverse depth"
    )
    depth_ax.legend(loc="lower right")
    return figure

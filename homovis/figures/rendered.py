"""The real-image front end's errors on rendered pairs: one panel per measured quantity."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.experiments.rendered import QUANTITIES, TARGETS, PairError

STYLES = ("-", "--", ":", "-.")  # identical configurations (colour and grey) stay visible
UNITS = {
    "h13_px": "|Δh13| [px]",
    "h33": "|Δh33|",
    "phi_deg": "|Δφ| [deg]",
    "phi_t_deg": "|Δφ_t| [deg]",
}


def accuracy_figure(configurations: dict[str, list[PairError]]) -> Figure:
    """Cumulative distribution of each absolute error over the pairs in the field of work,
    one line per configuration (detector, colour or grey; each its own line style, so that
    configurations with equal errors both show), with the target median marked.

    Parameters
    ----------
    configurations : dict
        Label -> list of PairError.

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(13, 3.6), layout="constrained")
    for ax, name in zip(figure.subplots(1, len(QUANTITIES)), QUANTITIES, strict=True):
        for (label, rows), style in zip(configurations.items(), STYLES, strict=False):
            values = np.sort(
                [r.errors[name] for r in rows if r.in_field_of_work and np.isfinite(r.errors[name])]
            )
            if values.size:
                fraction = np.arange(1, values.size + 1) / values.size
                ax.step(values, fraction, where="post", ls=style, label=label)
        ax.axvline(TARGETS[name], color="k", lw=0.8, label="target at the median")
        ax.axhline(0.5, color="tab:gray", lw=0.5)
        ax.set_xscale("log")
        ax.set_xlabel(UNITS[name])
        ax.set_ylabel("fraction of pairs")
    figure.axes[0].legend(fontsize=8, loc="lower right")
    figure.suptitle("Rendered pairs in the field of work: error distributions")
    return figure

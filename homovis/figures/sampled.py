"""Figures of the sampled-data analysis: stability map and step responses of the error loop."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from homovis.controllers.sampled_design import PAPER_GAINS, largest_stable_gain, step_response


def stability_map_figure(
    frame_rates_hz: np.ndarray | None = None, latencies: tuple[int, ...] = (0, 1, 2, 3)
) -> Figure:
    """Largest stable gain of e' = -k e sampled at each frame rate, one line per latency.

    Parameters
    ----------
    frame_rates_hz : numpy.ndarray, optional
        [Hz].
    latencies : tuple of int
        [frames].

    Returns
    -------
    matplotlib.figure.Figure
    """
    rates = np.geomspace(2.0, 60.0, 40) if frame_rates_hz is None else np.asarray(frame_rates_hz)
    figure = Figure(figsize=(7, 4.8), layout="constrained")
    ax = figure.subplots()
    for n in latencies:
        bound = [largest_stable_gain(1.0 / rate, n) for rate in rates]
        ax.loglog(rates, bound, label=f"{n} frame{'s' if n != 1 else ''} of latency")
    for name, gain in PAPER_GAINS.items():
        ax.axhline(gain, color="k", ls=":", lw=1)
        ax.text(rates[0], gain * 1.08, f"paper's {name} = {gain:g} 1/s", fontsize=8)
    for rate in (10.0, 15.0, 30.0):
        ax.axvline(rate, color="tab:gray", lw=0.6, alpha=0.6)
    ax.set_xticks([2, 5, 10, 15, 30, 60])
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("camera frame rate [frames/s]")
    ax.set_ylabel("largest stable gain k [1/s]")
    ax.set_title("Stable below each line: first-order loop with ZOH and latency")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return figure


def step_responses_figure(cases: list[tuple[float, float, int]], duration_s: float = 3.0) -> Figure:
    """Step responses of the sampled error loop for (gain [1/s], period [s], latency) cases.

    Parameters
    ----------
    cases : list of tuple
        (gain [1/s], period [s], latency [frames]).
    duration_s : float
        [s].

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(7, 4.2), layout="constrained")
    ax = figure.subplots()
    for gain, period, latency in cases:
        time, output = step_response(gain, period, latency, duration_s)
        ax.step(
            time,
            output,
            where="post",
            label=f"k = {gain:.3g} 1/s, T = {period:.3g} s, n = {latency}",
        )
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("output / reference [-]")
    ax.set_title("python-control step responses of the sampled tracking loop")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return figure

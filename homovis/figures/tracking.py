"""The tracking front end along a run: its cost per frame, its errors against the truth, and
what it did with each frame."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from homovis.generated.statuses import TrackState
from homovis.images.tracking import started_in_background


def tracking_figure(
    t_s: np.ndarray,
    cost_ms: np.ndarray,
    h13_error_px: np.ndarray,
    states: np.ndarray,
    detected: tuple[np.ndarray, np.ndarray] | None = None,
    causes: np.ndarray | None = None,
) -> Figure:
    """Three panels over time: the front end's cost per frame, |h13 - true h13|, the track
    state (with the tracked frames that started a re-detection in the background marked).

    Parameters
    ----------
    t_s : numpy.ndarray
        (K,) frame times [s].
    cost_ms : numpy.ndarray
        (K,) the front end's wall time per frame [ms] (NaN: dropped).
    h13_error_px : numpy.ndarray
        (K,) the tracker's |h13 error| [px].
    states : numpy.ndarray of int
        (K,) ``TrackState`` codes (-1: dropped).
    detected : tuple of numpy.ndarray, optional
        (times [s], |h13 error| [px]) of the detection path on some of the same frames.
    causes : numpy.ndarray of int, optional
        (K,) ``RedetectCause`` codes: a tracked frame with one started a background
        re-detection.

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(12, 3.4), layout="constrained")
    cost, error, state = figure.subplots(1, 3)
    cost.semilogy(t_s, cost_ms, ".", markersize=2)
    cost.set(xlabel="t [s]", ylabel="front-end cost per frame [ms]", title="cost")
    error.semilogy(t_s, np.maximum(h13_error_px, 1e-4), ".", markersize=2, label="tracker")
    if detected is not None:
        error.semilogy(*detected, "o", markersize=4, label="detection, same frames")
    error.set(xlabel="t [s]", ylabel="|h13 - true h13| [px]", title="error against the truth")
    error.legend(loc="lower right")
    state.plot(t_s, states, drawstyle="steps-post")
    if causes is not None:
        started = started_in_background(states, causes)
        label = f"re-detection started in the background ({started.sum()})"
        state.plot(t_s[started], states[started], "v", color="C3", label=label)
        state.legend(loc="lower right", fontsize="small")
    codes = [-1, *[int(code) for code in TrackState]]
    state.set_yticks(codes, ["dropped", *[code.name.lower() for code in TrackState]])
    state.set(xlabel="t [s]", title="what the tracker did")
    return figure

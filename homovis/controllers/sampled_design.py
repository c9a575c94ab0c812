"""Sampled-data design of the tracking loop (eq. 10) with python-control: rate, latency, gains.

Under exact input-output linearization each output obeys y' = nu, and eq. (10)
closes it as e' = -k e (e = y - y_d): a first-order loop per output.  A camera
samples it: the plant is the integrator 1/s under a zero-order hold at the period
T, ``T / (z - 1)``, and image processing adds n frames of latency, ``z^-n``:

    e[k+1] = e[k] - k T e[k-n],   characteristic polynomial z^(n+1) - z^n + k T.

That loop is stable iff 0 < k T < 2 sin(pi / (2 (2n + 1))) (``closed_form_bound``),
2 for n = 0, 1 for n = 1, 0.618 for n = 2.  ``largest_stable_gain`` finds the
bound from python-control's poles instead, so the two can be checked against each
other; ``stability_map`` tabulates it; ``gain_for_time_constant`` and
``design_gains`` pick gains whose dominant discrete pole matches a continuous time
constant (pole placement on the error dynamics).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq, minimize_scalar

from homovis.core.validation import InputError, require_count, require_positive

PAPER_GAINS = {"k13": 1.0, "k33": 0.2}  # [1/s], Section V
# Searches start at k T = 1e-6: smaller k T makes python-control's transfer-function
# numerator fall under SciPy's coefficient threshold.
SMALLEST_GAIN_T = 1e-6


def sampled_error_loop(
    gain: float, period_s: float, latency_frames: int = 0
) -> ct.TransferFunction:
    """The tracking-error loop e' = -k e (k/s with unit feedback), sampled with a zero-order hold.

    Parameters
    ----------
    gain : float
        The tracking gain k [1/s] (k13 or k33 of eq. 10).
    period_s : float
        Control period T [s].
    latency_frames : int
        Frames between taking an image and applying its command.

    Returns
    -------
    control.TransferFunction
        The discrete closed loop from reference to output.
    """
    gain = require_positive("gain", gain)
    period = require_positive("period_s", period_s)
    n = require_count("latency_frames", latency_frames, 0)
    plant = ct.c2d(ct.tf([1.0], [1.0, 0.0]), period, method="zoh")
    delay = ct.tf([1.0], [1.0] + [0.0] * n, period)
    return ct.feedback(gain * plant * delay, 1)


def spectral_radius(gain: float, period_s: float, latency_frames: int = 0) -> float:
    """The largest |pole| of the sampled tracking loop: below 1 it is stable.

    Parameters
    ----------
    gain : float
        k [1/s].
    period_s : float
        Control period T [s].
    latency_frames : int
        Frames of latency n.

    Returns
    -------
    float
    """
    return float(np.max(np.abs(ct.poles(sampled_error_loop(gain, period_s, latency_frames)))))


def closed_form_bound(period_s: float, latency_frames: int = 0) -> float:
    """The largest stable k of z^(n+1) - z^n + k T, in closed form: 2 sin(pi / (2 (2n + 1))) / T.

    Parameters
    ----------
    period_s : float
        T [s].
    latency_frames : int
        n.

    Returns
    -------
    float
        [1/s].
    """
    n = require_count("latency_frames", latency_frames, 0)
    return 2.0 * math.sin(math.pi / (2 * (2 * n + 1))) / require_positive("period_s", period_s)


def largest_stable_gain(period_s: float, latency_frames: int = 0, rtol: float = 1e-10) -> float:
    """The stability bound from python-control's poles: the k where the spectral radius
    reaches 1.

    Parameters
    ----------
    period_s : float
        T [s].
    latency_frames : int
        n.
    rtol : float
        Relative tolerance of the bisection.

    Returns
    -------
    float
        [1/s].
    """
    upper = 2.0 / period_s  # the n = 0 bound; latency only lowers it
    return brentq(
        lambda k: spectral_radius(k, period_s, latency_frames) - 1.0,
        SMALLEST_GAIN_T / period_s,
        upper * (1 + 1e-9),
        rtol=rtol,
    )


def fastest_gain(period_s: float, latency_frames: int = 0) -> tuple[float, float]:
    """The gain that makes the sampled loop decay fastest.

    Parameters
    ----------
    period_s : float
        T [s].
    latency_frames : int
        n.

    Returns
    -------
    gain : float
        [1/s].
    radius : float
        Its spectral radius [-].
    """
    bound = largest_stable_gain(period_s, latency_frames)
    best = minimize_scalar(
        lambda k: spectral_radius(k, period_s, latency_frames),
        bounds=(SMALLEST_GAIN_T / period_s, bound),
        method="bounded",
        options={"xatol": 1e-9 * bound},
    )
    return float(best.x), float(best.fun)


def gain_for_time_constant(
    time_constant_s: float, period_s: float, latency_frames: int = 0
) -> float:
    """The k whose dominant discrete pole is exp(-T / tau): the sampled loop decays like
    e' = -e / tau.

    Parameters
    ----------
    time_constant_s : float
        tau [s].
    period_s : float
        T [s].
    latency_frames : int
        n.

    Returns
    -------
    float
        [1/s].

    Raises
    ------
    InputError
        If that is faster than the period and latency allow.
    """
    tau = require_positive("time_constant_s", time_constant_s)
    target = math.exp(-period_s / tau)
    k_fast, fastest = fastest_gain(period_s, latency_frames)
    if target < fastest:
        raise InputError(
            f"time_constant_s = {tau} s is faster than period {period_s} s with {latency_frames} "
            f"frames of latency allow (fastest: {-period_s / math.log(fastest):.3g} s "
            f"at k = {k_fast:.3g})"
        )
    return brentq(
        lambda k: spectral_radius(k, period_s, latency_frames) - target,
        SMALLEST_GAIN_T / period_s,
        k_fast,
    )


@dataclass(frozen=True)
class GainDesign:
    """Gains for one (period, latency) and what they achieve.

    Parameters
    ----------
    period_s : float
        T [s].
    latency_frames : int
        n.
    k13, k33 : float
        The gains [1/s].
    bound : float
        The largest stable gain [1/s].
    radius13, radius33 : float
        The dominant |pole| of each loop [-].
    """

    period_s: float
    latency_frames: int
    k13: float
    k33: float
    bound: float  # largest stable gain [1/s]
    radius13: float  # dominant |pole| of each loop
    radius33: float


def design_gains(
    period_s: float, latency_frames: int = 0, time_constants_s: tuple[float, float] = (1.0, 5.0)
) -> GainDesign:
    """k13, k33 whose sampled loops decay with the given continuous time constants.

    The defaults (1 s, 5 s) are the paper's k13 = 1, k33 = 0.2 read as time constants: at a
    high frame rate with no latency the design returns the paper's gains.

    Parameters
    ----------
    period_s : float
        T [s].
    latency_frames : int
        n.
    time_constants_s : tuple of float
        (tau13, tau33) [s].

    Returns
    -------
    GainDesign
    """
    k13 = gain_for_time_constant(time_constants_s[0], period_s, latency_frames)
    k33 = gain_for_time_constant(time_constants_s[1], period_s, latency_frames)
    return GainDesign(
        period_s,
        latency_frames,
        k13,
        k33,
        largest_stable_gain(period_s, latency_frames),
        spectral_radius(k13, period_s, latency_frames),
        spectral_radius(k33, period_s, latency_frames),
    )


def stability_map(
    frame_rates_hz: tuple[float, ...] = (10.0, 15.0, 30.0), latencies: tuple[int, ...] = (0, 1, 2)
) -> list[dict[str, float]]:
    """The largest stable gain per (frame rate, latency), with the paper's gains' margins.

    Parameters
    ----------
    frame_rates_hz : tuple of float
        [Hz].
    latencies : tuple of int
        [frames].

    Returns
    -------
    list of dict
        One row per pair.
    """
    rows = []
    for rate in frame_rates_hz:
        for n in latencies:
            bound = largest_stable_gain(1.0 / rate, n)
            rows.append(
                {
                    "frame_rate_hz": rate,
                    "latency_frames": n,
                    "largest_stable_gain_per_s": bound,
                    "closed_form_per_s": closed_form_bound(1.0 / rate, n),
                    "k13_margin": bound / PAPER_GAINS["k13"],
                    "k33_margin": bound / PAPER_GAINS["k33"],
                }
            )
    return rows


def step_response(gain: float, period_s: float, latency_frames: int, duration_s: float):
    """python-control's step response of the sampled loop.

    Parameters
    ----------
    gain : float
        k [1/s].
    period_s : float
        T [s].
    latency_frames : int
        n.
    duration_s : float
        [s].

    Returns
    -------
    time : numpy.ndarray
        [s].
    output : numpy.ndarray
        The loop's output [-].
    """
    response = ct.step_response(
        sampled_error_loop(gain, period_s, latency_frames),
        T=np.arange(0.0, duration_s + period_s / 2, period_s),
    )
    return response.time, np.squeeze(response.outputs)

"""The desired trajectories of h13 and h33 (Section IV-C), for a batch of runs advancing together.

The formulas come from ``homovis.generated.trajectories`` (derived in
``derivation/trajectories.py``).  This module holds what the paper leaves open
(docs/design-notes.md §3) as explicit options:

* ``g_t_source``: ``"initial"`` (default) evaluates g_t = alpha_x sin(k_t phi_t) once,
  with phi_t(0); ``"current"`` re-evaluates it with the current phi_t;
* ``phi_t_rate``: how the part of dh13_d/dt that comes from phi_t(t) (phase 2, and
  phase 1 with a current g_t) is obtained.  No image measures the rate of phi_t.
  ``"none"`` (default) leaves it out: the feedback k13 (h13 - h13_d) tracks it;
  ``"filtered"`` differentiates the measured phi_t through a first-order filter
  s / (tau s + 1); ``"finite_difference"`` takes the raw backward difference.
  The closing note of the controller issue and ``homovis.experiments`` show the effect.

If |phi_t(T1)| is below ``phi_t_min_rad`` the phase-2 formula h13(T1) phi_t / phi_t(T1)
is ill-conditioned (the robot is already on the target's axis); h13_d then decays
from h13(T1) to 0 with the same zero-slope parabola as h33_d, and the run is flagged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from homovis.core.backends import argument_names, call_named
from homovis.core.validation import InputError, require_bounds, require_choice, require_positive
from homovis.generated import trajectories as formulas
from homovis.generated.phase_logic import PHASES

G_T_SOURCES = ("initial", "current")
PHI_T_RATES = ("none", "filtered", "finite_difference")


@dataclass(frozen=True)
class TrajectoryOptions:
    """The Section IV-C settings; the defaults are the paper's.

    Parameters
    ----------
    T1, T2 : float
        Phase switch times [s], 0 < T1 < T2 (paper: 40 and 80).
    k_t : float
        Path curvature of g_t = alpha_x sin(k_t phi_t) [-] (paper: 1.5).
    g_t_source : str
        ``initial`` (g_t from phi_t(0)) or ``current`` (re-evaluated each frame).
    phi_t_rate : str
        How the phi_t-driven part of dh13_d/dt is obtained: ``none``, ``filtered`` or
        ``finite_difference`` (module docstring).
    rate_filter_time_s : float
        Time constant of the ``filtered`` rate [s].
    phi_t_min_rad : float
        Below this |phi_t(T1)| phase 2 decays h13_d instead [rad].
    """

    T1: float = 40.0
    T2: float = 80.0
    k_t: float = 1.5
    g_t_source: str = "initial"
    phi_t_rate: str = "none"
    rate_filter_time_s: float = 2.0
    phi_t_min_rad: float = 1e-3
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "T1": (1e-3, 1e5),
        "T2": (1e-3, 1e5),
        "k_t": (1e-3, 100.0),
        "rate_filter_time_s": (1e-3, 1e5),
        "phi_t_min_rad": (1e-9, 1.5),
    }

    def __post_init__(self) -> None:
        require_bounds(self, self.BOUNDS)
        if not self.T2 > self.T1:
            raise InputError(f"T2 must be > T1 = {self.T1}, got {self.T2!r}")
        require_choice("g_t_source", self.g_t_source, G_T_SOURCES)
        require_choice("phi_t_rate", self.phi_t_rate, PHI_T_RATES)


@dataclass(frozen=True)
class Desired:
    """Desired outputs and their rates at one instant, one entry per run.

    Parameters
    ----------
    h13, h33 : numpy.ndarray
        (R,) [px], [-].
    h13_dot, h33_dot : numpy.ndarray
        (R,) [px/s], [1/s].
    phase : numpy.ndarray of int
        (R,) 0 not started, 1 (t <= T1), 2 (T1 < t <= T2), 3 (t > T2).
    """

    h13: np.ndarray
    h33: np.ndarray
    h13_dot: np.ndarray
    h33_dot: np.ndarray
    phase: np.ndarray  # per run: 0 not started, 1 (t <= T1), 2 (T1 < t <= T2), 3 (t > T2)


WAITING = 0  # a run that has not started
AFTER_T2 = PHASES[-1].number  # holding H = I


class DesiredTrajectories:
    """Stateful generator of (h13_d, h33_d) and their rates for runs that share the clock.

    When each phase runs, what it captures on entering and which generated formulas it
    follows come from ``homovis.generated.phase_logic`` (the one description,
    ``derivation/phases.py``); this class adds the options of ``TrajectoryOptions``.

    Parameters
    ----------
    options : TrajectoryOptions
        The options.
    alpha_x : float
        The focal length of g_t [px].
    """

    def __init__(self, options: TrajectoryOptions, alpha_x: float) -> None:
        self.options = options
        self.alpha_x = require_positive("alpha_x", alpha_x)
        self._captured: dict[str, np.ndarray] = {}
        self.fallback_active: dict[int, np.ndarray] = {}  # per phase with a fallback, per run

    def update(
        self, t: np.ndarray | float, h13: np.ndarray, h33: np.ndarray, phi_t: np.ndarray, dt: float
    ) -> Desired:
        """The desired outputs for this period; call once per control period.

        Parameters
        ----------
        t : numpy.ndarray
            (R,) each run's time since its first valid frame [s] (negative for a run that has not
            started: it gets phase 0 and its measured values as the goal).
        h13, h33, phi_t : numpy.ndarray
            (R,) the measured values [px], [-], [rad].
        dt : float
            The control period [s].

        Returns
        -------
        Desired
        """
        h13, h33, phi_t = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (h13, h33, phi_t))
        t = np.broadcast_to(np.asarray(t, dtype=float), h13.shape)
        c = self._captured or self._empty(h13.shape)
        started = t >= 0
        new = started & ~c["captured_1"]
        c["filter"] = np.where(new, phi_t, c["filter"])
        c["previous_phi_t"] = np.where(new, phi_t, c["previous_phi_t"])
        self._capture(t, started, {"h13": h13, "h33": h33, "phi_t": phi_t})
        phi_t_rate = self._phi_t_rate(phi_t, dt, started & ~new)
        conditions, numbers = [~started], [WAITING]
        for spec in PHASES:
            if spec.until is not None:
                conditions.append(t <= getattr(self.options, spec.until))
                numbers.append(spec.number)
        phase = np.select(conditions, numbers, PHASES[-1].number)
        zeros = np.zeros_like(h13)
        values = [h13, h33, zeros, zeros]  # waiting: the measured values, nothing to track
        for spec in PHASES:
            inside = phase == spec.number
            if inside.any():  # evaluate only the phases some run is in
                chosen = self._phase(spec, t, phi_t, phi_t_rate)
                values = [
                    np.where(inside, new, old) for new, old in zip(chosen, values, strict=True)
                ]
        h13_d, h33_d, h13_dot, h33_dot = values
        return Desired(h13_d, h33_d, h13_dot, h33_dot, phase)

    def _empty(self, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
        zeros = np.zeros(shape)
        names = ["filter", "previous_phi_t"] + [n for s in PHASES for n, _ in s.captures]
        self._captured = {name: zeros.copy() for name in names}
        for spec in PHASES:
            self._captured[f"captured_{spec.number}"] = zeros.astype(bool)
        return self._captured

    def _capture(self, t: np.ndarray, started: np.ndarray, measured: dict) -> None:
        """Each phase's captures, at a run's first frame at or past the phase's beginning."""
        c, begins = self._captured, 0.0
        for spec in PHASES:
            flag = f"captured_{spec.number}"
            entering = started & (t >= begins) & ~c[flag]
            for name, source in spec.captures:
                c[name] = np.where(entering, measured[source], c[name])
            c[flag] = entering | c[flag]
            if spec.fallback is not None:
                limit = getattr(self.options, spec.fallback.below)
                small = np.abs(c[spec.fallback.captured]) < limit
                self.fallback_active[spec.number] = c[flag] & small
            if spec.until is not None:
                begins = getattr(self.options, spec.until)

    def _phase(self, spec, t: np.ndarray, phi_t: np.ndarray, phi_t_rate: np.ndarray) -> list:
        """(h13_d, h33_d, h13_d rate, h33_d rate) of one phase for every run."""
        if spec.function is None:  # hold H = I
            zeros = np.zeros_like(t)
            return [zeros, zeros + 1.0, zeros, zeros]
        namespace: dict[str, Any] = {**self._captured, "t": t, "phi_t": phi_t}
        namespace.update(alpha_x=self.alpha_x, T1=self.options.T1, T2=self.options.T2)
        if spec.fallback is None:
            return self._evaluate(spec.function, namespace, phi_t_rate)
        active = self.fallback_active[spec.number]
        captured = spec.fallback.captured
        # where the fallback holds (or nothing is captured yet), keep the primary formula finite
        safe = np.where(
            active | ~self._captured[f"captured_{spec.number}"], 1.0, namespace[captured]
        )
        primary = self._evaluate(spec.function, {**namespace, captured: safe}, phi_t_rate)
        fallback = self._evaluate(spec.fallback.function, namespace, phi_t_rate)
        for name in spec.fallback.replaces:
            i = OUTPUT_SLOTS[name]
            primary[i] = np.where(active, fallback[i], primary[i])
        return primary

    def _evaluate(self, function_name: str, namespace: dict, phi_t_rate: np.ndarray) -> list:
        """Call one generated trajectory function; its rates with the options' phi_t rate."""
        o = self.options
        function = getattr(formulas, function_name)
        if "g_t" in argument_names(function):
            bearing = namespace["phi_t_0"] if o.g_t_source == "initial" else namespace["phi_t"]
            namespace["g_t"], g_t_dphi_t = formulas.path_gain(bearing, self.alpha_x, o.k_t)
        out = call_named(function, namespace)
        if "h13_d_dt" in out:
            h13_rate = out["h13_d_dt"]
            if "h13_d_dg_t" in out and o.g_t_source == "current":
                h13_rate = h13_rate + out["h13_d_dg_t"] * g_t_dphi_t * phi_t_rate
        else:  # h13_d depends on t only through phi_t
            h13_rate = out["h13_d_dphi_t"] * phi_t_rate
        shape = np.shape(namespace["t"])
        return [
            np.broadcast_to(out["h13_d"], shape),
            np.broadcast_to(out["h33_d"], shape),
            h13_rate,
            np.broadcast_to(out["h33_d_dt"], shape),
        ]

    def _phi_t_rate(self, phi_t: np.ndarray, dt: float, running: np.ndarray) -> np.ndarray:
        """The estimate of d phi_t / dt that the chosen option allows (0 for "none"), for the
        runs ``running`` (started before this frame); 0 elsewhere."""
        o, c = self.options, self._captured
        if o.phi_t_rate == "none" or dt <= 0:
            return np.zeros_like(phi_t)
        if o.phi_t_rate == "finite_difference":
            rate = (phi_t - c["previous_phi_t"]) / dt
            c["previous_phi_t"] = np.where(running, phi_t, c["previous_phi_t"])
            return np.where(running, rate, 0.0)
        rate = (phi_t - c["filter"]) / o.rate_filter_time_s
        step = (1.0 - np.exp(-dt / o.rate_filter_time_s)) * (phi_t - c["filter"])
        c["filter"] = np.where(running, c["filter"] + step, c["filter"])
        return np.where(running, rate, 0.0)


OUTPUT_SLOTS = {"h13_d": 0, "h33_d": 1, "h13_d_dt": 2, "h33_d_dt": 3}

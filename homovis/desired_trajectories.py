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

import numpy as np

from homovis.generated import trajectories as formulas
from homovis.validation import InputError, require_positive

G_T_SOURCES = ("initial", "current")
PHI_T_RATES = ("none", "filtered", "finite_difference")


@dataclass(frozen=True)
class TrajectoryOptions:
    """Section IV-C settings; defaults are the paper's (T1 = 40 s, T2 = 80 s, k_t = 1.5)."""

    T1: float = 40.0
    T2: float = 80.0
    k_t: float = 1.5
    g_t_source: str = "initial"
    phi_t_rate: str = "none"
    rate_filter_time_s: float = 2.0
    phi_t_min_rad: float = 1e-3

    def __post_init__(self) -> None:
        require_positive("T1", self.T1)
        require_positive("T2", self.T2)
        if not self.T2 > self.T1:
            raise InputError(f"T2 must be > T1 = {self.T1}, got {self.T2!r}")
        require_positive("k_t", self.k_t)
        require_positive("rate_filter_time_s", self.rate_filter_time_s)
        require_positive("phi_t_min_rad", self.phi_t_min_rad)
        if self.g_t_source not in G_T_SOURCES:
            raise InputError(f"g_t_source must be one of {G_T_SOURCES}, got {self.g_t_source!r}")
        if self.phi_t_rate not in PHI_T_RATES:
            raise InputError(f"phi_t_rate must be one of {PHI_T_RATES}, got {self.phi_t_rate!r}")


@dataclass(frozen=True)
class Desired:
    """Desired outputs and their rates at one instant, one entry per run."""

    h13: np.ndarray
    h33: np.ndarray
    h13_dot: np.ndarray
    h33_dot: np.ndarray
    phase: np.ndarray  # per run: 0 not started, 1 (t <= T1), 2 (T1 < t <= T2), 3 (t > T2)


WAITING, PHASE_1, PHASE_2, AFTER_T2 = 0, 1, 2, 3


class DesiredTrajectories:
    """Stateful generator of (h13_d, h33_d) and their rates for runs that share the clock.

    Call ``update(t, h13, h33, phi_t, dt)`` once per control period with the measured
    values and each run's own time ``t`` since its first valid frame (negative for a run
    that has not started: it gets phase 0 and its measured values as the goal).  A run's
    first call with t >= 0 captures h13(0), h33(0), phi_t(0); its first call with t >= T1
    captures h13(T1), phi_t(T1).  Runs may start at different frames.
    """

    def __init__(self, options: TrajectoryOptions, alpha_x: float) -> None:
        self.options = options
        self.alpha_x = require_positive("alpha_x", alpha_x)
        self._captured: dict[str, np.ndarray] = {}
        self.phi_t_fallback = np.zeros(0, bool)  # per run, once switched: |phi_t(T1)| too small

    def update(
        self, t: np.ndarray | float, h13: np.ndarray, h33: np.ndarray, phi_t: np.ndarray, dt: float
    ) -> Desired:
        o = self.options
        h13, h33, phi_t = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (h13, h33, phi_t))
        t = np.broadcast_to(np.asarray(t, dtype=float), h13.shape)
        c = self._captured or self._empty(h13.shape)
        started = t >= 0
        new = started & ~c["started"]
        for name, value in (("h13_0", h13), ("h33_0", h33), ("phi_t_0", phi_t)):
            c[name] = np.where(new, value, c[name])
        c["filter"] = np.where(new, phi_t, c["filter"])
        c["previous_phi_t"] = np.where(new, phi_t, c["previous_phi_t"])
        c["started"] = started | c["started"]
        phi_t_rate = self._phi_t_rate(phi_t, dt, started & ~new)
        switching = started & (t >= o.T1) & ~c["switched"]
        c["h13_T1"] = np.where(switching, h13, c["h13_T1"])
        c["phi_t_T1"] = np.where(switching, phi_t, c["phi_t_T1"])
        c["switched"] = switching | c["switched"]
        self.phi_t_fallback = c["switched"] & (np.abs(c["phi_t_T1"]) < o.phi_t_min_rad)
        phase = np.select([~started, t <= o.T1, t <= o.T2], [WAITING, PHASE_1, PHASE_2], AFTER_T2)
        zeros = np.zeros_like(h13)
        values = [zeros, zeros + 1.0, zeros, zeros]  # after T2: H = I, at rest
        phases = {
            WAITING: lambda: (h13, h33, zeros, zeros),  # the measured values: nothing to track
            PHASE_1: lambda: self._phase_1(t, phi_t, phi_t_rate),
            PHASE_2: lambda: self._phase_2(t, phi_t, phi_t_rate),
        }
        for number, formulas_of_phase in phases.items():
            inside = phase == number
            if inside.any():  # evaluate only the phases some run is in
                chosen = formulas_of_phase()
                values = [
                    np.where(inside, new, old) for new, old in zip(chosen, values, strict=True)
                ]
        h13_d, h33_d, h13_dot, h33_dot = values
        return Desired(h13_d, h33_d, h13_dot, h33_dot, phase)

    def _empty(self, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
        zeros = np.zeros(shape)
        names = ("h13_0", "h33_0", "phi_t_0", "filter", "previous_phi_t", "h13_T1", "phi_t_T1")
        self._captured = {name: zeros.copy() for name in names}
        self._captured.update(started=zeros.astype(bool), switched=zeros.astype(bool))
        return self._captured

    def _phase_1(self, t: np.ndarray, phi_t: np.ndarray, phi_t_rate: np.ndarray) -> tuple:
        """(h13_d, h33_d, rates) of 0 <= t <= T1 for every run."""
        o, c = self.options, self._captured
        bearing = c["phi_t_0"] if o.g_t_source == "initial" else phi_t
        g_t, g_t_dphi_t = formulas.path_gain(bearing, self.alpha_x, o.k_t)
        h13_d, h33_d, h13_dt, h33_dt, h13_dg = formulas.phase_1(
            t, c["h13_0"], c["h33_0"], g_t, o.T1
        )
        if o.g_t_source == "current":
            h13_dt = h13_dt + h13_dg * g_t_dphi_t * phi_t_rate
        return h13_d, h33_d, h13_dt, h33_dt

    def _phase_2(self, t: np.ndarray, phi_t: np.ndarray, phi_t_rate: np.ndarray) -> tuple:
        """(h13_d, h33_d, rates) of T1 < t <= T2 for every run (meaningful where switched)."""
        o, c = self.options, self._captured
        fallback = self.phi_t_fallback
        safe_phi_t_T1 = np.where(fallback | ~c["switched"], 1.0, c["phi_t_T1"])
        h13_d, h33_d, h13_dphi_t, h33_dt = formulas.phase_2(
            t, c["h13_T1"], phi_t, safe_phi_t_T1, c["h33_0"], o.T1, o.T2
        )
        decay, _, decay_dt, _ = formulas.phase_2_fallback(t, c["h13_T1"], c["h33_0"], o.T1, o.T2)
        h13_d = np.where(fallback, decay, h13_d)
        h13_dt = np.where(fallback, decay_dt, h13_dphi_t * phi_t_rate)
        return h13_d, h33_d, h13_dt, h33_dt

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

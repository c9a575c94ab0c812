"""The paper's law compiled for a batch (Numba): one call per frame gives every run's desired
trajectories (Section IV-C), auxiliary inputs (eq. 10) and guarded command (eq. 9).

The expressions are the generated ones (``homovis.generated.trajectories`` and the law's
``control_law_parts``), compiled as they are (``homovis.core.compiled``).  What this module
adds is the loop over runs and the bookkeeping of the phases: the three phases of
``homovis.generated.phase_logic.PHASES`` (what each captures on entering, when it ends, the
fallback of phase 2), the options of ``TrajectoryOptions`` and the guard of
``Controller.command``.  ``HomographyTracking`` keeps the NumPy path
(``DesiredTrajectories`` and ``Controller.command``) as the reference;
``tests/controllers/test_paper_law_kernel.py`` holds the two to 1e-12 on recorded frames, and
``check_phases`` refuses a phase table other than the one this loop implements.

A run's state between frames is one row of ``state`` (columns ``STATE_COLUMNS``), the
settings one vector (entries ``SETTINGS``).
"""

from __future__ import annotations

import math

import numpy as np

from homovis.core.compiled import jit
from homovis.generated import offset, printed, rigid, trajectories
from homovis.generated.phase_logic import PHASES
from homovis.generated.statuses import Status

STATE_COLUMNS = (
    "h13_0",
    "h33_0",
    "phi_t_0",
    "h13_T1",
    "phi_t_T1",
    "captured_1",
    "captured_2",
    "filter",
    "previous_phi_t",
)
H13_0, H33_0, PHI_T_0, H13_T1, PHI_T_T1, CAPTURED_1, CAPTURED_2, FILTER, PREVIOUS = range(
    len(STATE_COLUMNS)
)
SETTINGS = (
    "law",  # 0 published, 1 rederived, 2 rederived with the camera offset (l_x, l_z)
    "alpha_x",
    "n_z",
    "d",
    "l_x",
    "l_z",
    "k13",
    "k33",
    "det_threshold",  # |det L| at or below which the law is singular
    "v_max",
    "omega_max",
    "T1",
    "T2",
    "k_t",
    "g_t_current",  # 1: g_t from the current phi_t, 0: from phi_t(0)
    "rate",  # 0 none, 1 filtered, 2 finite difference
    "rate_filter_time_s",
    "phi_t_min_rad",
    "tolerance_h13",  # TARGET_REACHED after T2 within these (NaN: no tolerance)
    "tolerance_h33",
)
PUBLISHED, REDERIVED, OFFSET = range(3)
LAWS = {"published": PUBLISHED, "rederived": REDERIVED}  # the laws of ``paper_law.CONTROL_LAWS``
RATES = {"none": 0, "filtered": 1, "finite_difference": 2}
# The phase table this loop implements: (number, until, captures, function, fallback).
IMPLEMENTED_PHASES = (
    (1, "T1", (("h13_0", "h13"), ("h33_0", "h33"), ("phi_t_0", "phi_t")), "phase_1", None),
    (
        2,
        "T2",
        (("h13_T1", "h13"), ("phi_t_T1", "phi_t")),
        "phase_2",
        ("phi_t_T1", "phi_t_min_rad", "phase_2_fallback", ("h13_d", "h13_d_dt")),
    ),
    (3, None, (), None, None),
)

_path_gain = jit(trajectories.path_gain)
_phase_1 = jit(trajectories.phase_1)
_phase_2 = jit(trajectories.phase_2)
_phase_2_fallback = jit(trajectories.phase_2_fallback)
_published_parts = jit(printed.control_law_parts)
_rederived_parts = jit(rigid.control_law_parts)
_offset_parts = jit(offset.control_law_parts)
_OK, _SINGULAR, _NON_FINITE, _TARGET_REACHED = (
    int(Status.OK),
    int(Status.SINGULAR),
    int(Status.NON_FINITE),
    int(Status.TARGET_REACHED),
)


def check_phases() -> None:
    """Refuse a phase table (``derivation/phases.py``) other than the one compiled here.

    Returns
    -------
    None

    Raises
    ------
    RuntimeError
        When ``PHASES`` differs from ``IMPLEMENTED_PHASES``.
    """
    table = tuple(
        (
            p.number,
            p.until,
            tuple(p.captures),
            p.function,
            None if p.fallback is None else tuple(p.fallback),
        )
        for p in PHASES
    )
    if table != IMPLEMENTED_PHASES:
        raise RuntimeError(
            "derivation/phases.py changed: homovis.controllers.paper_law_kernel implements "
            f"{IMPLEMENTED_PHASES}, the generated table is {table}"
        )


def new_state(runs: int) -> np.ndarray:
    """The state of runs that have not started.

    Parameters
    ----------
    runs : int

    Returns
    -------
    numpy.ndarray
        (runs, len(STATE_COLUMNS)) zeros.
    """
    return np.zeros((runs, len(STATE_COLUMNS)))


@jit
def _phi_t_rate(
    row: np.ndarray, phi_t: float, dt: float, rate: int, tau: float, new: bool
) -> float:
    """d phi_t / dt as the option allows: 0 for ``none`` and at a run's first frame."""
    if rate == 0 or dt <= 0.0:
        return 0.0
    if rate == 2:
        estimate = (phi_t - row[PREVIOUS]) / dt
        if not new:
            row[PREVIOUS] = phi_t
        return 0.0 if new else estimate
    estimate = (phi_t - row[FILTER]) / tau
    if not new:
        row[FILTER] += (1.0 - math.exp(-dt / tau)) * (phi_t - row[FILTER])
    return 0.0 if new else estimate


@jit
def _desired(
    row: np.ndarray,
    s: np.ndarray,
    phase: int,
    t: float,
    h13: float,
    h33: float,
    phi_t: float,
    phi_t_rate: float,
) -> tuple[float, float, float, float]:
    """(h13_d, h33_d, their rates) of one run in ``phase`` (0 waiting: the measured values)."""
    alpha_x, T1, T2 = s[1], s[11], s[12]
    if phase == 0:
        return h13, h33, 0.0, 0.0
    if phase == 1:
        bearing = phi_t if s[14] == 1.0 else row[PHI_T_0]
        g_t, g_t_dphi_t = _path_gain(bearing, alpha_x, s[13])
        h13_d, h33_d, h13_d_dt, h33_d_dt, h13_d_dg_t = _phase_1(t, row[H13_0], row[H33_0], g_t, T1)
        if s[14] == 1.0:
            h13_d_dt = h13_d_dt + h13_d_dg_t * g_t_dphi_t * phi_t_rate
        return h13_d, h33_d, h13_d_dt, h33_d_dt
    if phase == 2:
        captured = row[CAPTURED_2] == 1.0
        fallback = captured and abs(row[PHI_T_T1]) < s[17]
        safe = 1.0 if fallback or not captured else row[PHI_T_T1]
        h13_d, h33_d, h13_d_dphi_t, h33_d_dt = _phase_2(
            t, row[H13_T1], phi_t, safe, row[H33_0], T1, T2
        )
        h13_d_dt = h13_d_dphi_t * phi_t_rate
        if fallback:
            h13_d, _, h13_d_dt, _ = _phase_2_fallback(t, row[H13_T1], row[H33_0], T1, T2)
        return h13_d, h33_d, h13_d_dt, h33_d_dt
    return 0.0, 1.0, 0.0, 0.0


@jit
def _law_parts(
    s: np.ndarray, h13: float, h33: float, phi: float, nu13: float, nu33: float
) -> tuple[float, float, float]:
    """(det L, v det L, omega det L) of the law ``s[0]`` (eq. 9)."""
    law = int(s[0])
    if law == 0:
        return _published_parts(h13, h33, phi, nu13, nu33, s[1], s[2], s[3])
    if law == 1:
        return _rederived_parts(h13, h33, phi, nu13, nu33, s[1], s[2], s[3])
    return _offset_parts(h13, h33, phi, nu13, nu33, s[1], s[2], s[3], s[4], s[5])


@jit
def _command(
    s: np.ndarray, h13: float, h33: float, phi: float, nu13: float, nu33: float
) -> tuple[float, float, int]:
    """The guarded, saturated law of ``Controller.command`` for one run: (v, omega, status)."""
    finite = (
        math.isfinite(h13)
        and math.isfinite(h33)
        and math.isfinite(phi)
        and math.isfinite(nu13)
        and math.isfinite(nu33)
    )
    if not finite:
        h13 = h33 = phi = nu13 = nu33 = 0.0
    det_l, v_scaled, omega_scaled = _law_parts(s, h13, h33, phi, nu13, nu33)
    finite = finite and math.isfinite(det_l)
    regular = finite and abs(det_l) > s[8]
    divisor = det_l if regular else 1.0
    v, omega = v_scaled / divisor, omega_scaled / divisor
    if regular and not (math.isfinite(v) and math.isfinite(omega)):  # overflow
        finite = regular = False
    if not regular:
        v = omega = 0.0
    scale = max(1.0, max(abs(v) / s[9], abs(omega) / s[10]))
    status = _NON_FINITE if not finite else _OK if regular else _SINGULAR
    return v / scale, omega / scale, status


@jit
def tracking_step(
    state: np.ndarray,
    s: np.ndarray,
    t: np.ndarray,
    h13: np.ndarray,
    h33: np.ndarray,
    phi: np.ndarray,
    phi_t: np.ndarray,
    dt: float,
    out: np.ndarray,
    status: np.ndarray,
    phase: np.ndarray,
) -> None:
    """One frame of the paper's law for every run, in place.

    Parameters
    ----------
    state : numpy.ndarray
        (R, len(STATE_COLUMNS)) each run's captures and filters; updated.
    s : numpy.ndarray
        The settings, in the order of ``SETTINGS``.
    t : numpy.ndarray
        (R,) time since each run's first valid frame [s] (negative: not started).
    h13, h33, phi, phi_t : numpy.ndarray
        (R,) measured [px], [-], [rad], [rad]; phi_t is the bearing the trajectories steer by.
    dt : float
        The control period [s].
    out : numpy.ndarray
        (4, R) written: v [m/s], omega [rad/s], h13_d [px], h33_d [-].
    status, phase : numpy.ndarray of int64
        (R,) written: the command's status, the phase (0 waiting, then 1, 2, 3).
    """
    T1, T2, rate, tau = s[11], s[12], int(s[15]), s[16]
    for r in range(len(t)):
        row = state[r]
        started = t[r] >= 0.0
        rate_value = 0.0
        if started:
            new = row[CAPTURED_1] == 0.0
            if new:
                row[H13_0], row[H33_0], row[PHI_T_0] = h13[r], h33[r], phi_t[r]
                row[FILTER] = row[PREVIOUS] = phi_t[r]
                row[CAPTURED_1] = 1.0
            if t[r] >= T1 and row[CAPTURED_2] == 0.0:
                row[H13_T1], row[PHI_T_T1], row[CAPTURED_2] = h13[r], phi_t[r], 1.0
            rate_value = _phi_t_rate(row, phi_t[r], dt, rate, tau, new)
        number = 0 if not started else 1 if t[r] <= T1 else 2 if t[r] <= T2 else 3
        h13_d, h33_d, h13_d_dt, h33_d_dt = _desired(
            row, s, number, t[r], h13[r], h33[r], phi_t[r], rate_value
        )
        nu13 = h13_d_dt - s[6] * (h13[r] - h13_d)
        nu33 = h33_d_dt - s[7] * (h33[r] - h33_d)
        v, omega, code = _command(s, h13[r], h33[r], phi[r], nu13, nu33)
        reached = (
            number == 3 and abs(h13[r]) < s[18] and abs(h33[r] - 1.0) < s[19]
        )  # false for NaN tolerances
        if reached:
            v, omega, code = 0.0, 0.0, _TARGET_REACHED
        out[0, r], out[1, r], out[2, r], out[3, r] = v, omega, h13_d, h33_d
        status[r], phase[r] = code, number

"""The epipolar baseline compiled for a batch (Numba): one call per frame gives every run's
phase (turn, drive, rotate) and its bounded command.

The three laws are the generated ones (``homovis.generated.baselines``), compiled as they are
(``homovis.core.compiled``); this module adds the loop over runs, the phase switches of
``EpipolarSteering.step`` (turned when |a_c| < ``turn_tolerance``, arrived when
|h33 - 1| < ``h33_tolerance``), the bound on the drive's speed and the finite-command guard.
``EpipolarSteering`` keeps its NumPy path as the reference;
``tests/controllers/test_epipolar_kernel.py`` holds the two to 1e-12 on recorded frames.
"""

from __future__ import annotations

import math

import numpy as np

from homovis.core.angles import wrap_half_turn
from homovis.core.compiled import jit
from homovis.generated import baselines
from homovis.generated.statuses import Status

SETTINGS = ("k_c", "k_s", "lambda_t", "k_v", "k_phi", "v_max", "turn_tolerance", "h33_tolerance")
K_C, K_S, LAMBDA_T, K_V, K_PHI, V_MAX, TURN_TOLERANCE, H33_TOLERANCE = range(len(SETTINGS))
TURN, DRIVE, ROTATE = 1, 2, 3

_turn = jit(baselines.epipolar_turn)
_drive = jit(baselines.epipolar_drive)
_rotate = jit(baselines.epipolar_rotate)
_OK, _NON_FINITE = int(Status.OK), int(Status.NON_FINITE)


@jit
def _law(s: np.ndarray, phase: int, a_c: float, a_t: float, h33: float,
         phi: float) -> tuple[float, float]:  # fmt: skip
    """(v, omega) of the phase's law; the drive's speed bounded by v_max."""
    if phase == TURN:
        return _turn(a_c, s[K_C])
    if phase == DRIVE:
        v, omega = _drive(a_c, a_t, h33, s[K_S], s[LAMBDA_T], s[K_V])
        if v > s[V_MAX]:
            v = s[V_MAX]
        elif v < -s[V_MAX]:
            v = -s[V_MAX]
        return v, omega  # NaN stays NaN, as with np.clip
    return _rotate(phi, s[K_PHI])


@jit
def epipolar_step(
    phase: np.ndarray,
    s: np.ndarray,
    started: np.ndarray,
    h33: np.ndarray,
    phi: np.ndarray,
    phi_t: np.ndarray,
    out: np.ndarray,
    status: np.ndarray,
    shown_phase: np.ndarray,
) -> None:
    """One frame of the epipolar scheme for every run, in place.

    Parameters
    ----------
    phase : numpy.ndarray of int64
        (R,) each run's phase (1 turn, 2 drive, 3 rotate); updated.
    s : numpy.ndarray
        The settings, in the order of ``SETTINGS``.
    started : numpy.ndarray of bool
        (R,) whether each run has had its first valid frame.
    h33, phi, phi_t : numpy.ndarray
        (R,) measured [-], [rad], [rad].
    out : numpy.ndarray
        (2, R) written: v [m/s], omega [rad/s].
    status, shown_phase : numpy.ndarray of int64
        (R,) written: ``OK`` or ``NON_FINITE`` (command (0, 0)); the phase, 0 if not started.
    """
    for r in range(len(phase)):
        a_t = -phi_t[r]
        a_c = wrap_half_turn(phi[r] - phi_t[r])
        if started[r] and phase[r] == TURN and abs(a_c) < s[TURN_TOLERANCE]:
            phase[r] = DRIVE
        if started[r] and phase[r] == DRIVE and abs(h33[r] - 1.0) < s[H33_TOLERANCE]:
            phase[r] = ROTATE
        v, omega = _law(s, phase[r], a_c, a_t, h33[r], phi[r])
        code = _OK
        if not (math.isfinite(v) and math.isfinite(omega)):
            v, omega, code = 0.0, 0.0, _NON_FINITE
        out[0, r], out[1, r] = v, omega
        status[r] = code
        shown_phase[r] = phase[r] if started[r] else 0

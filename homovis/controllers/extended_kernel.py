"""The wide-basin controller ``extended`` compiled for a batch (Numba): one call per frame gives
every run's phase switches and its phase's bounded command.

The switching rules, the four laws and the bearing read from H are the generated functions
(``homovis.generated.extended_phases.next_phase_one_run``, ``homovis.generated.extended``),
compiled as they are (``homovis.core.compiled``); this module adds the loop over runs, the
choice of the phase's law (the offset-aware ones when the settings hold a camera offset), the
held axle bearing, the one finite-command guard and the saturation of
``ExtendedSteering.step``, which keeps its NumPy path as the reference.
``tests/controllers/test_compiled_steps.py`` holds the two to 1e-12 on recorded frames. The
settings are one vector (``SETTINGS``, the fields of ``ExtendedControl`` in that order,
``omega_f``, ``omega_c``, ``curvature_max``, ``l_x`` and ``l_z`` included).
"""

from __future__ import annotations

import math

import numpy as np

from homovis.core.compiled import jit
from homovis.generated import extended, extended_phases, offset
from homovis.generated.statuses import Status

SETTINGS = (
    "alpha_x",
    "n_z",
    "d",
    "v_max",
    "omega_max",
    "ell",
    "phi_max",
    "phi_ahead",
    "phi_behind",
    "k_h",
    "k_z",
    "kappa",
    "k_13",
    "k_33",
    "ell_align",
    "phi_align",
    "bearing_home_ahead",
    "bearing_home_behind",
    "bearing_abort",
    "z_final",
    "h13_final",
    "z_cap",
    "z_room",
    "x_align",
    "z_settle",
    "bearing_from_h_m",
    "omega_f",
    "omega_c",
    "curvature_max",
    "k_e_align",
    "k_psi_align",
    "l_x",
    "l_z",
)
(
    ALPHA_X, N_Z, D, V_MAX, OMEGA_MAX, ELL, PHI_MAX, PHI_AHEAD, PHI_BEHIND, K_H, K_Z, KAPPA,
    K_13, K_33, ELL_ALIGN, PHI_ALIGN, HOME_AHEAD, HOME_BEHIND, ABORT, Z_FINAL, H13_FINAL,
    Z_CAP, Z_ROOM, X_ALIGN, Z_SETTLE, FROM_H_M, OMEGA_F, OMEGA_C, CURVATURE_MAX, K_E_ALIGN,
    K_PSI_ALIGN, L_X, L_Z,
) = range(len(SETTINGS))  # fmt: skip
SATURATED = 1.0 + 1e-12  # a scale above this counts as saturated (as ``ExtendedSteering``)

_offsets = jit(extended.offsets_from_entries)
_bearing_from_h = jit(extended.bearing_from_entries)
_next_phase = jit(extended_phases.next_phase_one_run)
_cross = jit(extended.extended_cross)
_home = jit(extended.extended_home)
_final = jit(extended.extended_final)
_align = jit(extended.extended_align)
_axle = jit(offset.state_from_outputs)
_axle_bearing = jit(extended.axle_bearing_from_entries)
_cross_offset = jit(extended.extended_cross_offset)
_home_offset = jit(extended.extended_home_offset)
_final_offset = jit(extended.extended_final_offset)
_align_offset = jit(extended.extended_align_offset)
_CROSS, _HOME, _FINAL = extended_phases.CROSS, extended_phases.HOME, extended_phases.FINAL
_ALIGN = extended_phases.ALIGN
_OK, _NON_FINITE = int(Status.OK), int(Status.NON_FINITE)


@jit
def _phase_after(s: np.ndarray, phase: int, h13: float, phi_t: float, z_hat: float,
                 x_hat: float) -> int:  # fmt: skip
    """The generated switching rules for one run."""
    return _next_phase(
        phase, h13, phi_t, z_hat, x_hat, s[HOME_AHEAD], s[HOME_BEHIND], s[ABORT], s[Z_FINAL],
        s[H13_FINAL], s[Z_CAP], s[Z_ROOM], s[X_ALIGN], s[Z_SETTLE],
    )  # fmt: skip


@jit
def _align_direction(s: np.ndarray, z_hat: float) -> tuple[float, float]:
    """(direction, view margin) of the align phase: forward with the home phase's forward
    heading bound when the target is ahead (z_hat < 0), else in reverse with its other one."""
    if z_hat < 0:
        return 1.0, s[PHI_AHEAD]
    return -1.0, s[PHI_BEHIND]


@jit
def _offset_law(s: np.ndarray, phase: int, h13: float, h33: float, phi: float, phi_t: float,
                z_hat: float) -> tuple[float, float, float]:  # fmt: skip
    """``_law`` of the offset-aware variant (phi_t the axle's bearing)."""
    if phase == _CROSS:
        return _cross_offset(
            h13, h33, phi, s[ALPHA_X], s[N_Z], s[D], s[L_X], s[L_Z], s[V_MAX], s[ELL],
            s[PHI_MAX], s[OMEGA_C], s[K_H],
        )  # fmt: skip
    if phase == _HOME:
        bound = s[PHI_AHEAD] if z_hat < 0 else s[PHI_BEHIND]
        return _home_offset(
            h13, h33, phi, phi_t, s[ALPHA_X], s[N_Z], s[D], s[L_X], s[L_Z], s[V_MAX],
            s[OMEGA_F], s[OMEGA_C], s[K_H], s[K_Z], s[KAPPA], bound,
        )  # fmt: skip
    if phase == _ALIGN:
        direction, margin = _align_direction(s, z_hat)
        return _align_offset(
            h13, h33, phi, s[ALPHA_X], s[N_Z], s[D], s[L_X], s[L_Z], direction, s[V_MAX],
            s[K_Z], s[K_E_ALIGN], s[K_PSI_ALIGN], s[PHI_ALIGN], margin, s[CURVATURE_MAX],
        )  # fmt: skip
    if phase == _FINAL:
        v, omega = _final_offset(
            h13, h33, s[ALPHA_X], s[N_Z], s[D], s[L_X], s[L_Z], s[K_13], s[K_33]
        )
        return v, omega, math.nan
    return 0.0, 0.0, math.nan


@jit
def _law(s: np.ndarray, phase: int, h13: float, h33: float, phi: float, phi_t: float,
         z_hat: float) -> tuple[float, float, float]:  # fmt: skip
    """(v, omega, phi_d) of the phase's law; (0, 0, NaN) while waiting, phi_d NaN when final."""
    if s[L_X] != 0.0 or s[L_Z] != 0.0:
        return _offset_law(s, phase, h13, h33, phi, phi_t, z_hat)
    if phase == _CROSS:
        return _cross(
            h13, h33, phi, s[ALPHA_X], s[N_Z], s[D], s[V_MAX], s[ELL], s[PHI_MAX], s[OMEGA_C],
            s[K_H],
        )  # fmt: skip
    if phase == _HOME:
        bound = s[PHI_AHEAD] if z_hat < 0 else s[PHI_BEHIND]
        return _home(
            h13, h33, phi, phi_t, s[ALPHA_X], s[N_Z], s[D], s[V_MAX], s[OMEGA_F], s[OMEGA_C],
            s[K_H], s[K_Z], s[KAPPA], bound,
        )  # fmt: skip
    if phase == _ALIGN:
        direction, margin = _align_direction(s, z_hat)
        return _align(
            h13, h33, phi, s[ALPHA_X], s[N_Z], s[D], direction, s[V_MAX], s[K_Z],
            s[K_E_ALIGN], s[K_PSI_ALIGN], s[PHI_ALIGN], margin, s[CURVATURE_MAX],
        )  # fmt: skip
    if phase == _FINAL:
        v, omega = _final(h13, h33, s[ALPHA_X], s[N_Z], s[D], s[K_13], s[K_33])
        return v, omega, math.nan
    return 0.0, 0.0, math.nan


@jit
def _axle_view(s: np.ndarray, h13: float, h33: float, phi: float, last: float,
               has_last: bool) -> tuple[float, float, bool, float]:  # fmt: skip
    """(x_hat, z_hat, read from H, bearing) of the axle: the bearing read from H, or the last
    one within ``bearing_from_h_m`` of the target once there is one."""
    x_hat, z_hat = _axle(h13, h33, phi, s[ALPHA_X], s[N_Z], s[D], s[L_X], s[L_Z])
    if has_last and math.hypot(x_hat, z_hat) < s[FROM_H_M]:
        return x_hat, z_hat, False, last
    bearing = _axle_bearing(h13, h33, phi, s[ALPHA_X], s[N_Z], s[D], s[L_X], s[L_Z])
    return x_hat, z_hat, True, bearing


@jit
def extended_step(
    phase: np.ndarray,
    s: np.ndarray,
    started: np.ndarray,
    h13: np.ndarray,
    h33: np.ndarray,
    phi: np.ndarray,
    phi_t: np.ndarray,
    held: np.ndarray,
    axle_bearing: np.ndarray,
    has_axle_bearing: bool,
    out: np.ndarray,
    status: np.ndarray,
) -> None:
    """One frame of the extended controller for every run, in place.

    Parameters
    ----------
    phase : numpy.ndarray of int64
        (R,) each run's phase (0 waiting, 1 cross, 2 home, 3 final, 4 align); updated.
    s : numpy.ndarray
        The settings, in the order of ``SETTINGS``.
    started : numpy.ndarray of bool
        (R,) whether each run has had its first valid frame.
    h13, h33, phi, phi_t : numpy.ndarray
        (R,) measured [px], [-], [rad], [rad].
    held : numpy.ndarray of bool
        (R,) whether the front end held phi_t on this frame (``PHI_T_HELD``).
    axle_bearing : numpy.ndarray
        (R,) with a camera offset, the axle's bearing of the last frame [rad]; updated.
    has_axle_bearing : bool
        Whether ``axle_bearing`` holds a frame's (False on the first frame).
    out : numpy.ndarray
        (5, R) written: v [m/s], omega [rad/s], phi_d [rad] (NaN: none), saturated (0 or 1),
        whether the bearing was read from H (0 or 1).
    status : numpy.ndarray of int64
        (R,) written: ``OK``, or ``NON_FINITE`` with the command (0, 0).
    """
    for r in range(len(phase)):
        if s[L_X] != 0.0 or s[L_Z] != 0.0:
            x_hat, z_hat, from_h, bearing = _axle_view(
                s, h13[r], h33[r], phi[r], axle_bearing[r], has_axle_bearing
            )
            axle_bearing[r] = bearing
        else:
            x_hat, z_hat = _offsets(h13[r], h33[r], phi[r], s[ALPHA_X], s[N_Z], s[D])
            from_h = held[r] and math.hypot(x_hat, z_hat) > s[FROM_H_M]
            bearing = _bearing_from_h(h13[r], h33[r], phi[r], s[ALPHA_X]) if from_h else phi_t[r]
        phase[r] = _phase_after(s, phase[r], h13[r], bearing, z_hat, x_hat) if started[r] else 0
        v, omega, heading = _law(s, phase[r], h13[r], h33[r], phi[r], bearing, z_hat)
        code = _OK
        if not (math.isfinite(v) and math.isfinite(omega)):
            v, omega, code = 0.0, 0.0, _NON_FINITE
        scale = max(1.0, max(abs(v) / s[V_MAX], abs(omega) / s[OMEGA_MAX]))
        out[0, r], out[1, r], out[2, r] = v / scale, omega / scale, heading
        out[3, r] = 1.0 if scale > SATURATED else 0.0
        out[4, r] = 1.0 if from_h else 0.0
        status[r] = code

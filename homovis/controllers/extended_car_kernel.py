"""The car controller ``extended-car`` compiled for a batch (Numba): one call per frame gives
every run's averages, phase switches, manoeuvre count and steering.

The axle's offsets, the switching rules, the line pursuit and the approach speed are the
generated functions (``homovis.generated.offset.state_from_outputs``,
``homovis.generated.extended_car_phases.next_phase_one_run``,
``homovis.generated.extended_car``), compiled as they are (``homovis.core.compiled``); this
module adds the loop over runs and the bookkeeping of ``ExtendedCarSteering.step`` (the
averages, the goal's side with its dead band, the halved gain, the creep and the finite-command
guard), which keeps its NumPy path as the reference.
``tests/controllers/test_compiled_steps.py`` holds the two to 1e-12 on recorded frames. The
settings are one vector (``SETTINGS``: the fields of ``ExtendedCarControl``, then the car's and
the loop's).
"""

from __future__ import annotations

import math

import numpy as np

from homovis.core.compiled import jit
from homovis.generated import extended_car, extended_car_phases, offset
from homovis.generated.statuses import Status

SETTINGS = (
    "alpha_x",
    "n_z",
    "d",
    "v_max",
    "lateral_gain",
    "heading_ratio",
    "k_z",
    "phi_ahead",
    "phi_behind",
    "view_margin",
    "z_check",
    "x_ok",
    "phi_ok",
    "room_lengths",
    "halvings",
    "room_doublings",
    "max_manoeuvres",
    "flip_m",
    "z_cap",
    "curvature_max",  # the car's [1/m]
    "wheelbase_m",
    "l_x",  # the camera offset it assumes [m]
    "l_z",
    "weight",  # of a frame in the averages: period / check_time_s, at most 1
)
(
    ALPHA_X, N_Z, D, V_MAX, LATERAL_GAIN, HEADING_RATIO, K_Z, PHI_AHEAD, PHI_BEHIND,
    VIEW_MARGIN, Z_CHECK, X_OK, PHI_OK, ROOM_LENGTHS, HALVINGS, ROOM_DOUBLINGS, MAX_MANOEUVRES,
    FLIP_M, Z_CAP, CURVATURE_MAX, WHEELBASE, L_X, L_Z, WEIGHT,
) = range(len(SETTINGS))  # fmt: skip
WAITING, APPROACH, BACKOFF = (
    extended_car_phases.WAITING,
    extended_car_phases.APPROACH,
    extended_car_phases.BACKOFF,
)
_OK, _NON_FINITE = int(Status.OK), int(Status.NON_FINITE)

_state = jit(offset.state_from_outputs)
_next_phase = jit(extended_car_phases.next_phase_one_run)
_steering = jit(extended_car.extended_car_steering)
_approach_speed = jit(extended_car.extended_car_approach_speed)


@jit
def _k_e(s: np.ndarray, manoeuvres: int) -> float:
    """The pursuit's lateral gain after ``manoeuvres`` (``ExtendedCarControl.k_e``) [1/m]."""
    return s[LATERAL_GAIN] * s[CURVATURE_MAX] * 0.5 ** min(manoeuvres, int(s[HALVINGS]))


@jit
def _phase_after(s, phase, averages, z_hat, manoeuvres) -> int:
    """The generated switching rules for one run."""
    z_room = s[ROOM_LENGTHS] / _k_e(s, min(manoeuvres, int(s[ROOM_DOUBLINGS])))
    tries = int(s[MAX_MANOEUVRES]) - manoeuvres
    return _next_phase(
        phase, averages[0], z_hat, averages[2], z_room, tries, s[Z_CHECK], s[X_OK], s[PHI_OK],
        s[Z_CAP],
    )  # fmt: skip


@jit
def extended_car_step(state, s, started, h13, h33, phi, out, status) -> None:
    """One frame of ``extended-car`` for every run, in place.

    Parameters
    ----------
    state : tuple
        The runs' state, updated: phase (R,) int64 (0 waiting, 1 approach, 2 back-off),
        manoeuvres (R,) int64, toward (R,) (+1 the goal ahead, -1 behind, 0 not yet) and the
        averages (3, R) of x_hat [m], z_hat [m], phi [rad].
    s : numpy.ndarray
        The settings, in the order of ``SETTINGS``.
    started : numpy.ndarray of bool
        (R,) whether each run has had its first valid frame.
    h13, h33, phi : numpy.ndarray
        (R,) measured [px], [-], [rad].
    out : numpy.ndarray
        (6, R) written: v [m/s], omega [rad/s], steer [rad], phi_d [rad], x_hat, z_hat [m].
    status : numpy.ndarray of int64
        (R,) written: ``OK``, or ``NON_FINITE`` with the command (0, 0) and steer 0.
    """
    phase, manoeuvres, toward, averages = state
    for r in range(len(phase)):
        measured = (h13[r], h33[r], phi[r], s[ALPHA_X], s[N_Z], s[D], s[L_X], s[L_Z])
        x_hat, z_hat = _state(*measured)
        for k, value in enumerate((x_hat, z_hat, phi[r])):  # the averages the check reads
            updated = averages[k, r] + s[WEIGHT] * (value - averages[k, r])
            averages[k, r] = value if phase[r] == WAITING else updated
        following = _phase_after(s, phase[r], averages[:, r], z_hat, manoeuvres[r])
        following = following if started[r] else WAITING
        if phase[r] == APPROACH and following == BACKOFF:
            manoeuvres[r] += 1
        phase[r] = following
        k_e = _k_e(s, manoeuvres[r])
        deadband = abs(z_hat) <= s[FLIP_M] and toward[r] != 0
        approach_depth = averages[1, r] if deadband else z_hat
        if not deadband:
            toward[r] = -1.0 if z_hat > 0 else 1.0  # the goal's depth: forwards or reverse
        direction = -toward[r] if phase[r] == BACKOFF else toward[r]
        bound = s[PHI_AHEAD] if direction > 0 else s[PHI_BEHIND]
        curvature, steer, heading = _steering(
            *measured, direction, k_e, s[HEADING_RATIO] * k_e, bound, s[VIEW_MARGIN],
            s[CURVATURE_MAX], s[WHEELBASE],
        )  # fmt: skip
        approach = _approach_speed(approach_depth, s[V_MAX], s[K_Z])
        ahead = toward[r] * approach
        creep = toward[r] * (ahead if ahead != ahead else max(0.0, ahead))  # NaN stays NaN
        v = direction * s[V_MAX] if phase[r] == BACKOFF else creep
        omega = v * curvature
        if math.isfinite(steer) and math.isfinite(v) and math.isfinite(omega):
            out[0, r], out[1, r], out[2, r], status[r] = v, omega, steer, _OK
        else:
            out[0, r], out[1, r], status[r] = 0.0, 0.0, _NON_FINITE
            out[2, r] = steer if math.isfinite(steer) else 0.0
        out[3, r], out[4, r], out[5, r] = heading, x_hat, z_hat

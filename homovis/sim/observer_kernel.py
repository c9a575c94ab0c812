"""The measurement filter's frame compiled for a batch (Numba): every run's predict, start,
update, gate, restart and output in one call.

The model's expressions are the generated ones (``homovis.generated.observer`` and the
de-rotated entries of ``homovis.generated.extended``), compiled as they are
(``homovis.core.compiled``); this module adds the filter's algebra for one run at a time.
``MeasurementFilter.step`` with ``compiled=False`` stays the NumPy reference (its module
docstring states the filter), and ``tests/sim/test_observer_kernel.py`` holds the two to
1e-12 on recorded frames with lost, wrong and gated measurements.

The constants of ``homovis.sim.observer`` reach the kernel in one settings vector, in the order
of ``SETTINGS``, and the sensitivity table as its log distances and per-pixel errors.
"""

from __future__ import annotations

import numpy as np
from numba import literal_unroll

from homovis.core.compiled import copy_into, jit
from homovis.generated import extended as derived_extended
from homovis.generated import observer as derived
from homovis.generated.statuses import Status

SETTINGS = (
    "alpha_x",
    "c_s0",
    "period_s",
    "noise_scale",
    "position_m",
    "heading_rad",
    "slip",
    "inverse_depth",
    "rescale",
    "gate_3",
    "gate_4",
    "rescale_from",
    "rescale_by",
    "restart_after_gated",
    "nearest_m",
    "farthest_m",
)
(
    ALPHA_X,
    C_S0,
    PERIOD_S,
    NOISE_SCALE,
    POSITION_M,
    HEADING_RAD,
    SLIP,
    INVERSE_DEPTH,
    RESCALE,
    GATE_3,
    GATE_4,
    RESCALE_FROM,
    RESCALE_BY,
    RESTART_AFTER_GATED,
    NEAREST_M,
    FARTHEST_M,
) = range(len(SETTINGS))
OK, PHI_T_HELD = int(Status.OK), int(Status.PHI_T_HELD)
LARGEST = float(np.finfo(float).max)  # numpy.nan_to_num's value for +inf

_prediction = jit(derived.observer_prediction)
_measurement = jit(derived.observer_measurement)
_derotated = jit(derived_extended.derotated_entries)


@jit
def _split(values, vector: np.ndarray, matrix: np.ndarray) -> None:
    """A generated (4 values, 16 row-major entries) tuple into a 4-vector and a 4 x 4 matrix."""
    k = 0
    for value in literal_unroll(values):
        if k < 4:
            vector[k] = value
        else:
            matrix[(k - 4) // 4, (k - 4) % 4] = value
        k += 1


@jit
def _finite_or(value: float, nan: float) -> float:
    """numpy.nan_to_num(value, nan=nan) of a scalar."""
    if value != value:
        return nan
    return min(max(value, -LARGEST), LARGEST)


@jit
def _multiply(a: np.ndarray, b: np.ndarray, out: np.ndarray, b_transposed: bool = False) -> None:
    """out = a b (or a b^T) of 4 x 4 matrices by loops, in place (out is neither a nor b)."""
    for i in range(4):
        for j in range(4):
            total = 0.0
            for k in range(4):
                total += a[i, k] * (b[j, k] if b_transposed else b[k, j])
            out[i, j] = total


@jit
def _invert(a: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:
    """out = a^-1 of a symmetric positive definite 4 x 4 matrix (Gauss-Jordan elimination,
    which needs no pivoting there), in place."""
    copy_into(work, a)
    out[:] = 0.0
    for i in range(4):
        out[i, i] = 1.0
    for column in range(4):
        scale = 1.0 / work[column, column]
        for j in range(4):
            work[column, j] *= scale
            out[column, j] *= scale
        for i in range(4):
            if i != column:
                factor = work[i, column]
                for j in range(4):
                    work[i, j] -= factor * work[column, j]
                    out[i, j] -= factor * out[column, j]


@jit
def _noise(
    state: np.ndarray,
    sigma: float,
    plane_block: np.ndarray,
    with_phi_t: bool,
    constants: tuple,
    R: np.ndarray,  # noqa: N803
) -> None:
    """The measurement covariance at ``state`` into ``R`` (``observer.measurement_covariance``;
    without phi_t its row and column carry nothing)."""
    s, table, per_px = constants
    distance = np.hypot(state[0], state[1]) / abs(state[3])
    where = np.log(min(max(_finite_or(distance, 1.0), s[NEAREST_M]), s[FARTHEST_M]))
    R[:] = 0.0
    for i in range(4):
        R[i, i] = (sigma * np.interp(where, table, per_px[i])) ** 2
    if not with_phi_t:
        R[3, 3] = 1e12
    if np.isfinite(plane_block).all():  # upper triangle of (h13, h33, phi from H)
        R[0, 0], R[1, 1] = plane_block[0], plane_block[3]
        R[0, 1] = R[1, 0] = plane_block[1]
        if not with_phi_t:
            R[0, 2] = R[2, 0] = plane_block[2]
            R[1, 2] = R[2, 1] = plane_block[4]
            R[2, 2] = plane_block[5]


@jit
def _predict(
    state: np.ndarray,
    P: np.ndarray,  # noqa: N803
    v: float,
    omega: float,
    s: np.ndarray,
    work: np.ndarray,
    vectors: np.ndarray,
) -> None:
    """Eq. of ``observer_prediction`` over one period, and P+ = F P F^T + Q, in place."""
    turn = omega * s[PERIOD_S]
    x = np.pi * (turn / 2 / np.pi)
    x = 1.0e-20 if x == 0.0 else x  # numpy.sinc's limit at 0
    chord = v * s[PERIOD_S] * (np.sin(x) / x)
    predicted, F, FP = vectors[0], work[0], work[1]  # noqa: N806
    _split(_prediction(state[0], state[1], state[2], state[3], chord, turn), predicted, F)
    _multiply(F, P, FP)
    _multiply(FP, F, P, True)
    position = abs(state[3]) * (s[POSITION_M] + s[SLIP] * abs(chord))
    heading = s[HEADING_RAD] + s[SLIP] * abs(turn)
    P[0, 0] += position**2
    P[1, 1] += position**2
    P[2, 2] += heading**2
    P[3, 3] += (s[INVERSE_DEPTH] * abs(state[3])) ** 2
    copy_into(state, predicted)


@jit
def _start(
    state: np.ndarray,
    P: np.ndarray,  # noqa: N803
    measured: np.ndarray,
    noise: tuple,
    constants: tuple,
    R: np.ndarray,  # noqa: N803
) -> None:
    """A run's state from its frame's de-rotated entries (``MeasurementFilter._start``)."""
    s = constants[0]
    g13, g33 = _derotated(measured[0], measured[1], measured[2], s[ALPHA_X])
    c_s = state[3] if np.isfinite(state[3]) else s[C_S0]  # a restart keeps its n_z / d
    state[0], state[1], state[2], state[3] = g13 / s[ALPHA_X], g33 - 1.0, measured[2], c_s
    _noise(state, noise[0], noise[1], False, constants, R)
    P[:] = 0.0
    P[0, 0] = (3 * np.sqrt(R[0, 0]) / s[ALPHA_X] + 1e-3) ** 2
    P[1, 1] = (3 * np.sqrt(R[1, 1]) + 1e-3) ** 2
    P[2, 2] = (3 * np.sqrt(R[2, 2]) + 1e-3) ** 2
    P[3, 3] = c_s**2


@jit
def _update(
    state: np.ndarray,
    P: np.ndarray,  # noqa: N803
    measured: np.ndarray,
    with_phi_t: bool,
    noise: tuple,
    constants: tuple,
    work: np.ndarray,
    vectors: np.ndarray,
) -> tuple[float, bool]:
    """The gated update (``MeasurementFilter._update``): (NIS, accepted)."""
    s = constants[0]
    y_hat, innovation = vectors[0], vectors[1]
    M, MP, S, S_inv, PMt, K, R = work[0], work[1], work[2], work[3], work[4], work[5], work[6]  # noqa: N806
    _split(_measurement(state[0], state[1], state[2], s[ALPHA_X]), y_hat, M)
    for i in range(len(innovation)):
        innovation[i] = measured[i] - y_hat[i]
    innovation[3] = (innovation[3] + np.pi / 2) % np.pi - np.pi / 2  # phi_t: mod pi
    _noise(state, noise[0], noise[1], with_phi_t, constants, R)
    _multiply(M, P, MP)
    _multiply(MP, M, S, True)
    if not with_phi_t:  # no phi_t this frame: its row carries no information
        innovation[3] = 0.0
    for i in range(4):
        for j in range(4):
            S[i, j] += R[i, j]
    _invert(S, work[1], S_inv)
    nis = 0.0
    for i in range(4):
        for j in range(4):
            nis += innovation[i] * S_inv[i, j] * innovation[j]
    if not nis <= (s[GATE_4] if with_phi_t else s[GATE_3]):
        return nis, False
    _multiply(P, M, PMt, True)
    _multiply(PMt, S_inv, K)
    for i in range(4):
        for j in range(4):
            state[i] += K[i, j] * innovation[j]
    _multiply(K, M, work[1])
    work[1] *= -1.0
    for i in range(4):
        work[1][i, i] += 1.0  # I - K M
    # Joseph form, (I - K M) P (I - K M)^T + K R K^T: a precise measurement after a vague
    # prior leaves P by cancellation in (I - K M) P, which this form does not amplify
    _multiply(work[1], P, work[2])
    _multiply(work[2], work[1], work[3], True)
    _multiply(K, R, work[4])
    _multiply(work[4], K, work[0], True)
    for i in range(4):
        for j in range(4):
            P[i, j] = (work[3][i, j] + work[3][j, i] + work[0][i, j] + work[0][j, i]) / 2
    return nis, True


@jit
def _output(state: np.ndarray, P: np.ndarray, s: np.ndarray, work: np.ndarray, y) -> None:  # noqa: N803
    """y(s) into ``y``, in the controller's plane units with ``rescale``
    (``MeasurementFilter._outputs``)."""
    x_s, z_s = state[0], state[1]
    if s[RESCALE] != 0.0:
        relative = np.sqrt(abs(P[3, 3])) / abs(state[3])
        blend = (s[RESCALE_FROM] - relative) / (s[RESCALE_FROM] - s[RESCALE_BY])
        weight = min(max(blend, 0.0), 1.0)
        factor = 1.0 + _finite_or(weight * (s[C_S0] / state[3] - 1.0), 0.0)
        x_s, z_s = x_s * factor, z_s * factor
    _split(_measurement(x_s, z_s, state[2], s[ALPHA_X]), y, work[0])


@jit
def filter_step(
    filtered: tuple,
    seen: tuple,
    v: np.ndarray,
    omega: np.ndarray,
    s: np.ndarray,
    table: np.ndarray,
    per_px: np.ndarray,
    out: np.ndarray,
) -> None:
    """One frame of the filter for every run, in place (``MeasurementFilter.step``).

    Parameters
    ----------
    filtered : tuple
        The filter's arrays, updated: state (R, 4), P (R, 4, 4), started (R,) bool, nis (R,),
        measured_count (R,) int, gated (R,) bool, gated_in_a_row (R,) int, restarts (R,) int.
    seen : tuple
        The frame: measured (R, 4) h13 [px], h33, phi, phi_t [rad]; status (R,) int;
        epipoles_reliable (R,) bool; sigma_px (R,) [px] and plane_block (R, 6) as in
        ``observer.FrameNoise``.
    v, omega : numpy.ndarray
        (R,) the command applied over the last period [m/s], [rad/s].
    s : numpy.ndarray
        The constants, in the order of ``SETTINGS``.
    table, per_px : numpy.ndarray
        (n,) log distances [log m] and (4, n) the errors per pixel there.
    out : numpy.ndarray
        (R, 4) written: h13, h33, phi, phi_t handed on (the filter's where it runs).
    """
    state, P, started, nis, count, gated, in_a_row, restarts = filtered  # noqa: N806
    measured, status, reliable, sigma, plane_block = seen
    constants = (s, table, per_px)
    work, vectors = np.empty((7, 4, 4)), np.empty((2, 4))  # scratch, reused run after run
    fresh = (status == OK) | (status == PHI_T_HELD)
    any_fresh = fresh.any()
    for r in range(len(status)):
        with_phi_t = reliable[r] and status[r] == OK
        if started[r]:
            _predict(state[r], P[r], v[r], omega[r], s, work, vectors)
        if fresh[r] and not started[r]:
            _start(state[r], P[r], measured[r], (sigma[r], plane_block[r]), constants, work[6])
            started[r] = True
        gated[r], nis[r] = False, np.nan
        if any_fresh:
            count[r] = 4 if with_phi_t else 3
        if fresh[r]:
            noise = (sigma[r], plane_block[r])
            nis[r], accepted = _update(
                state[r], P[r], measured[r], with_phi_t, noise, constants, work, vectors
            )
            gated[r] = not accepted
        in_a_row[r] = in_a_row[r] + 1 if gated[r] else 0
        if in_a_row[r] >= s[RESTART_AFTER_GATED]:  # the filter has lost the robot
            restarts[r] += 1
            in_a_row[r] = 0
            _start(state[r], P[r], measured[r], (sigma[r], plane_block[r]), constants, work[6])
        if started[r]:
            _output(state[r], P[r], s, work, out[r])
        else:
            copy_into(out[r], measured[r])

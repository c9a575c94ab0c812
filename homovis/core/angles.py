"""The angles the controller needs: phi (Section IV-B) and phi_t (Section IV-C).

From the epipoles, with pixel coordinates centred on the assumed principal point,
``phi = arctan(e_cx / alpha_x) - arctan(e_tx / alpha_x)`` and
``phi_t = -arctan(e_tx / alpha_x)``, where ``e_x`` is the inhomogeneous x
coordinate of an epipole (``e_t = K c`` gives ``phi_t = -arctan(x / z)``).  Near
the target the parallax vanishes and the epipoles are ill-conditioned; then phi
comes from ``trace(H) = 1 + 2 cos phi`` (exact for a pure rotation), with the sign
of h13 (``h13 = alpha_x sin phi`` for a pure rotation, eq. 3 with x = z = 0).
"""

from __future__ import annotations

import numba
import numpy as np

# The scalar laws, compiled as ufuncs: NumPy broadcasts them over arrays, and the frame
# kernels (``homovis.vision.kernels``) call the same functions on scalars.
_ufunc = numba.vectorize(["float64(float64, float64, float64)"], cache=True)


@_ufunc
def epipole_x_angle(e_x: float, e_z: float, alpha_x: float) -> float:
    """arctan(e_x / e_z / alpha_x) of a homogeneous epipole, also at infinity (e_z = 0)."""
    sign = -1.0 if e_z < 0 else 1.0
    return np.arctan2(sign * e_x, alpha_x * abs(e_z))


@numba.vectorize(["float64(float64)"], cache=True)
def wrap_half_turn(angle: float) -> float:
    """``angle`` [rad] modulo pi, in [-pi/2, pi/2): the angle of a line, which has no direction."""
    return (angle + np.pi / 2) % np.pi - np.pi / 2


@numba.vectorize(["float64(float64, float64)"], cache=True)
def phi_from_trace_and_h13(trace: float, h13: float) -> float:
    """phi from trace(H) = 1 + 2 cos phi (clipped to [-1, 1]), with the sign of h13."""
    cos_phi = min(max((trace - 1.0) / 2.0, -1.0), 1.0)
    return (-1.0 if h13 < 0 else 1.0) * np.arccos(cos_phi)


def epipole_angle(epipole: np.ndarray, alpha_x: float) -> np.ndarray:
    """arctan(e_x / alpha_x) for homogeneous epipoles (..., 3), also at infinity (e_3 = 0)."""
    e = np.asarray(epipole, dtype=float)
    return epipole_x_angle(e[..., 0], e[..., 2], float(alpha_x))


def angles_from_epipoles(
    current: np.ndarray, target: np.ndarray, alpha_x: float
) -> tuple[np.ndarray, np.ndarray]:
    """(phi, phi_t) from e_c and e_t; phi is wrapped to [-pi/2, pi/2) (a line has no direction)."""
    phi_t = -epipole_angle(target, alpha_x)
    phi = epipole_angle(current, alpha_x) + phi_t
    return wrap_half_turn(phi), phi_t


def phi_from_trace(H: np.ndarray) -> np.ndarray:
    """phi from trace(H) = 1 + 2 cos phi, sign from h13; H (..., 3, 3) normalized by h22."""
    H = np.asarray(H, dtype=float)
    return phi_from_trace_and_h13(np.trace(H, axis1=-2, axis2=-1), H[..., 0, 2])


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """``angle`` [rad] wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)

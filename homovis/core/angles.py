"""The angles the controller needs: phi (Section IV-B) and phi_t (Section IV-C).

From the epipoles, with pixel coordinates centred on the assumed principal point,
``phi = arctan(e_cx / alpha_x) - arctan(e_tx / alpha_x)`` and
``phi_t = -arctan(e_tx / alpha_x)``, where ``e_x`` is the inhomogeneous x
coordinate of an epipole (``e_t = K c`` gives ``phi_t = -arctan(x / z)``).  Near
the target the parallax vanishes and the epipoles are ill-conditioned; then phi
comes from H's first column, (h11, h31) = (cos phi, -sin phi / alpha_x), which no
translation enters (``phi_from_first_column``).  The trace identity
trace(H) = 1 + 2 cos phi used before holds only for a pure rotation: 0.1 m to the side
and 0.2 m short of the target at phi = -2 deg it gave phi = 0 (2 deg off, exactly), and at
the target with 0.3 px of noise its spread was 0.93 deg against 0.035 deg from the column.
"""

from __future__ import annotations

import numba
import numpy as np

# The scalar laws, compiled as ufuncs: NumPy broadcasts them over arrays, and the frame
# kernels (``homovis.vision.kernels``) call the same functions on scalars.
_ufunc = numba.vectorize(["float64(float64, float64, float64)"], cache=True)


@_ufunc
def epipole_x_angle(e_x: float, e_z: float, alpha_x: float) -> float:
    """arctan(e_x / e_z / alpha_x) of a homogeneous epipole, also at infinity (e_z = 0).

    A NumPy ufunc compiled with Numba (it broadcasts).

    Parameters
    ----------
    e_x, e_z : float
        The epipole's first and third homogeneous coordinates [px, -].
    alpha_x : float
        Focal length [px].

    Returns
    -------
    float
        The angle [rad], in (-pi/2, pi/2].
    """
    sign = -1.0 if e_z < 0 else 1.0
    return np.arctan2(sign * e_x, alpha_x * abs(e_z))


@numba.vectorize(["float64(float64)"], cache=True)
def wrap_half_turn(angle: float) -> float:
    """An angle modulo pi: the angle of a line, which has no direction.

    A NumPy ufunc compiled with Numba (it broadcasts).

    Parameters
    ----------
    angle : float
        [rad].

    Returns
    -------
    float
        ``angle`` modulo pi, in [-pi/2, pi/2) [rad]; NaN for NaN or an infinite angle
        (without the floating-point warning that the modulo of one would raise).
    """
    finite = abs(angle) < np.inf  # not np.isfinite: compiled, it raises the flag for inf
    safe = angle if finite else 0.0  # the modulo is evaluated on both branches once compiled
    wrapped = (safe + np.pi / 2) % np.pi - np.pi / 2
    return wrapped if finite else np.nan


@numba.vectorize(["float64(float64, float64, float64)"], cache=True)
def phi_from_first_column(h11: float, h31: float, alpha_x: float) -> float:
    """phi from H's first column, (h11, h31) = (cos phi, -sin phi / alpha_x).

    With the principal point at the origin and a plane normal without an x component (the
    model of eq. 3, in which h13 and h33 depend on n_z / d only), the first column of
    H = K R (I + c n^T / d) K^-1 is K R e_1 / alpha_x whatever the camera's position c:
    the translation does not enter it.  A NumPy ufunc compiled with Numba (it broadcasts).

    Parameters
    ----------
    h11 : float
        H's entry (1, 1) of H normalized by h22 [-].
    h31 : float
        H's entry (3, 1) [1/px].
    alpha_x : float
        Focal length [px].

    Returns
    -------
    float
        phi [rad], in (-pi, pi].
    """
    return np.arctan2(-alpha_x * h31, h11)


def epipole_angle(epipole: np.ndarray, alpha_x: float) -> np.ndarray:
    """arctan(e_x / alpha_x) of homogeneous epipoles, also at infinity (e_3 = 0).

    Parameters
    ----------
    epipole : numpy.ndarray
        (..., 3) homogeneous epipoles [px, px, -] (any scale and sign).
    alpha_x : float
        Focal length [px].

    Returns
    -------
    numpy.ndarray
        (...) the angles [rad].
    """
    e = np.asarray(epipole, dtype=float)
    return epipole_x_angle(e[..., 0], e[..., 2], float(alpha_x))


def angles_from_epipoles(
    current: np.ndarray, target: np.ndarray, alpha_x: float
) -> tuple[np.ndarray, np.ndarray]:
    """(phi, phi_t) from the current and target epipoles (Appendix A).

    Parameters
    ----------
    current, target : numpy.ndarray
        (..., 3) homogeneous epipoles e_c and e_t, principal point at the origin.
    alpha_x : float
        Focal length [px].

    Returns
    -------
    phi : numpy.ndarray
        (...) the heading [rad], wrapped to [-pi/2, pi/2) (a line has no direction).
    phi_t : numpy.ndarray
        (...) the bearing of the target seen from the robot [rad].
    """
    phi_t = -epipole_angle(target, alpha_x)
    phi = epipole_angle(current, alpha_x) + phi_t
    return wrap_half_turn(phi), phi_t


def phi_from_homography(H: np.ndarray, alpha_x: float) -> np.ndarray:
    """phi from the first column of H (``phi_from_first_column``), for any translation.

    Parameters
    ----------
    H : numpy.ndarray
        (..., 3, 3) homographies normalized by h22, principal point at the origin.
    alpha_x : float
        Focal length [px].

    Returns
    -------
    numpy.ndarray
        (...) phi [rad].
    """
    H = np.asarray(H, dtype=float)
    return phi_from_first_column(H[..., 0, 0], H[..., 2, 0], float(alpha_x))


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """An angle wrapped to (-pi, pi].

    Parameters
    ----------
    angle : float or numpy.ndarray
        [rad].

    Returns
    -------
    numpy.ndarray
        The wrapped angle [rad], same shape.
    """
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)

"""The camera's motion from the essential matrix of all the matches: no plane assumed.

The paper's measurements come from the homography of a dominant plane and the epipoles of
the points off it.  A scene without a dominant plane (a cluttered room) gives no such H: the
best one is a compromise between surfaces at different depths, and the epipoles found
through its "parallax" lean with it.  The essential matrix relates every match whatever its
depth: for centred pixels p_t (target) and p_c (current) of one point,
``(K^-1 p_c)^T E (K^-1 p_t) = 0`` with ``E = [t]_x R``, where a target-frame point X is
``R X + t`` in the current camera's frame.  OpenCV's five-point solver inside USAC/MAGSAC++
(``cv2.findEssentialMat``) fits E and separates the mismatches; ``cv2.recoverPose`` picks the
(R, t) that puts the inliers in front of both cameras.

For the robot's planar motion (eq. 1), R is the rotation by phi about the vertical axis, so
``phi = atan2(R[0, 2], R[0, 0])``, and the current camera's centre in the target frame is
``c = -R^T t`` (up to scale), whose bearing is phi_t = -arctan(c_x / c_z) (Section IV-C;
``homovis.model.truth.target_bearing``).  The epipoles are the projections of the other
camera's centre: ``K c`` in the target image and ``K t`` in the current one.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

THRESHOLD_PX = 1.0  # within this of its epipolar line a match is an inlier (OpenCV's default)
CONFIDENCE = 0.999
MIN_INLIERS = 15  # fewer inliers in front of both cameras: no estimate


@dataclass(frozen=True)
class EssentialMotion:
    """The motion between the target and the current camera (module docstring).

    Parameters
    ----------
    phi : float
        Rotation about the vertical axis [rad].
    phi_t : float
        Bearing of the target, -arctan(c_x / c_z) [rad].
    epipole_current, epipole_target : numpy.ndarray
        (3,) homogeneous, centred pixels, unit norm.
    inliers : numpy.ndarray of bool
        (k,) the matches E and the cheirality kept.
    """

    phi: float
    phi_t: float
    epipole_current: np.ndarray
    epipole_target: np.ndarray
    inliers: np.ndarray


def essential_motion(
    target_px: np.ndarray, current_px: np.ndarray, alpha_x: float
) -> EssentialMotion | None:
    """phi, phi_t and the epipoles from the essential matrix of the pairs (module docstring).

    Parameters
    ----------
    target_px, current_px : numpy.ndarray
        (k, 2) the same points in the target and the current image, pixels centred on the
        principal point [px].
    alpha_x : float
        The focal length [px] (square pixels).

    Returns
    -------
    EssentialMotion or None
        None with fewer than ``MIN_INLIERS`` pairs, no E, or fewer than ``MIN_INLIERS``
        inliers in front of both cameras.
    """
    target_px = np.asarray(target_px, np.float64).reshape(-1, 2)
    current_px = np.asarray(current_px, np.float64).reshape(-1, 2)
    if len(target_px) < MIN_INLIERS:
        return None
    E, fitted = cv2.findEssentialMat(
        target_px,
        current_px,
        focal=float(alpha_x),
        pp=(0.0, 0.0),
        method=cv2.USAC_MAGSAC,
        prob=CONFIDENCE,
        threshold=THRESHOLD_PX,
    )
    if E is None or E.shape != (3, 3) or fitted is None:
        return None
    count, R, t, in_front = cv2.recoverPose(
        E, target_px, current_px, focal=float(alpha_x), pp=(0.0, 0.0), mask=fitted.copy()
    )
    if count < MIN_INLIERS:
        return None
    t = t.ravel()
    centre = -R.T @ t
    K = np.diag([float(alpha_x), float(alpha_x), 1.0])
    with np.errstate(divide="ignore"):  # sideways exactly: +-90 deg
        bearing = -np.arctan(centre[0] / centre[2])
    return EssentialMotion(
        float(np.arctan2(R[0, 2], R[0, 0])),
        float(bearing),
        _unit(K @ t),
        _unit(K @ centre),
        in_front.ravel() > 0,
    )


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / np.linalg.norm(vector)

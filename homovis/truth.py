"""Exact values of what the vision front end estimates, from the generated eq. (3) and the pose."""

from __future__ import annotations

import numpy as np

from homovis.backends import evaluate
from homovis.camera import Camera
from homovis.generated import homography
from homovis.scene import Plane


def homography_of_pose(pose: np.ndarray, camera: Camera, plane: Plane) -> np.ndarray:
    """H(x, z, phi) of eq. (1), normalized by h22, for a general K: shape (..., 3, 3)."""
    pose = np.asarray(pose, dtype=float)
    entries = evaluate(
        homography.homography_matrix,
        pose[..., 0],
        pose[..., 1],
        pose[..., 2],
        camera.alpha_x,
        camera.alpha_y,
        camera.x0,
        camera.y0,
        camera.skew,
        *plane.normal,
        plane.d,
    )
    return entries.reshape(entries.shape[:-1] + (3, 3))


def target_bearing(pose: np.ndarray) -> np.ndarray:
    """phi_t = -arctan(x / z): the heading at which the robot faces the target (Section IV-C)."""
    pose = np.asarray(pose, dtype=float)
    return -np.arctan(pose[..., 0] / pose[..., 1])

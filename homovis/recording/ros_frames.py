"""homovis's poses in the frames of ROS (REP 103 axes, REP 105 frame names).

homovis works with the target camera's axes: x to the right, y down, z along the optical
axis, the robot moving in the x-z plane with heading phi, x' = -v sin(phi), z' = v cos(phi)
(a positive phi turns the robot to its left); the state (x, z) is the axle's position from
its goal (where the camera took the target image; with a camera offset the camera is then at
the target camera's place, ``homovis.model.truth.camera_pose``).  ROS wants x forward, y left,
z up.  A recording therefore uses

- ``odom``: the axle's goal pose on the ground, ROS axes (x along the target camera's optical
  axis, y to its left, z up); the run converges to base_link = odom;
- ``base_link``: the axle's mid-point, ``(X, Y) = (z, -x)`` in ``odom`` and ``yaw = phi``
  (both turn anticlockwise seen from above);
- ``camera_optical_frame``: the camera, ``(l_z, -l_x, 0)`` from ``base_link`` (the camera
  offset: forward l_z, lateral l_x to the right), with the optical axes of REP 103 (z
  forward, x right, y down).  homovis's model has no camera height: the camera's origin lies
  in the ground plane of ``odom``.
"""

from __future__ import annotations

import numpy as np

ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
CAMERA_FRAME = "camera_optical_frame"
# base_link -> camera_optical_frame rotation, (x, y, z, w): optical z = base x, optical x =
# -base y, optical y = -base z (REP 103's "_optical" suffix).
OPTICAL_ROTATION = (-0.5, 0.5, -0.5, 0.5)


def ros_planar_pose(pose: np.ndarray) -> np.ndarray:
    """A homovis pose as the ROS planar pose of base_link in odom.

    Parameters
    ----------
    pose : numpy.ndarray
        (..., 3) x [m], z [m], phi [rad] in the target camera's frame.

    Returns
    -------
    numpy.ndarray
        (..., 3) X [m] (forward), Y [m] (left), yaw [rad] (anticlockwise from above).
    """
    pose = np.asarray(pose, dtype=float)
    return np.stack([pose[..., 1], -pose[..., 0], pose[..., 2]], -1)


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """The rotation by yaw about z (up), as ROS's (x, y, z, w).

    Parameters
    ----------
    yaw : float
        [rad].

    Returns
    -------
    tuple of float
    """
    return (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))


def camera_mount(camera_offset: tuple[float, float]) -> tuple[tuple[float, float, float], tuple]:
    """The camera's transform from base_link.

    Parameters
    ----------
    camera_offset : tuple of float
        (forward l_z, lateral l_x to the right) of the camera from the axle [m].

    Returns
    -------
    translation : tuple of float
        (x, y, z) [m] in base_link.
    rotation : tuple of float
        ``OPTICAL_ROTATION``, (x, y, z, w).
    """
    forward, lateral = camera_offset
    return (float(forward), float(-lateral), 0.0), OPTICAL_ROTATION

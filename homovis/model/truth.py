"""Exact values of what the vision front end estimates, from the generated eq. (3) and the pose."""

from __future__ import annotations

from typing import Any

import numpy as np

from homovis.generated import homography, offset
from homovis.model.camera import Camera
from homovis.model.scene import Plane


def camera_pose(pose: np.ndarray, camera_offset: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """The camera's pose for the robot's axle pose (generated ``offset.camera_centre``).

    Parameters
    ----------
    pose : numpy.ndarray
        (..., 3) axle poses (x [m], z [m], phi [rad]) in the target camera's frame.
    camera_offset : tuple of float
        (forward l_z, lateral l_x) of the camera from the axle [m].

    Returns
    -------
    numpy.ndarray
        (..., 3) camera poses (c_x [m], c_z [m], phi [rad]); ``pose`` itself when the camera
        is on the axle.
    """
    forward, lateral = camera_offset
    if forward == 0 and lateral == 0:
        return np.asarray(pose, dtype=float)
    pose = np.asarray(pose, dtype=float)
    c_x, c_z = offset.camera_centre(pose[..., 0], pose[..., 1], pose[..., 2], lateral, forward)
    return np.stack([c_x, c_z, pose[..., 2]], -1)


def homography_of_pose(pose: np.ndarray, camera: Camera, plane: Plane) -> np.ndarray:
    """H(x, z, phi) of eq. (1), normalized by h22, for a general K.

    Parameters
    ----------
    pose : numpy.ndarray
        (..., 3) camera poses (x [m], z [m], phi [rad]).
    camera : Camera
        Its intrinsics.
    plane : Plane
        The scene plane.

    Returns
    -------
    numpy.ndarray
        (..., 3, 3); h13 in [px], h33 [-].
    """
    pose = np.asarray(pose, dtype=float)
    entries = np.stack(
        np.broadcast_arrays(
            *homography_entries(pose[..., 0], pose[..., 1], pose[..., 2], camera, plane)
        ),
        -1,
    )
    return entries.reshape(entries.shape[:-1] + (3, 3))


def homography_entries(
    x: Any, z: Any, phi: Any, camera: Camera, plane: Plane, xp: Any = np
) -> tuple:
    """The nine entries of H (eq. 1, h22 = 1) for this camera and plane.

    Parameters
    ----------
    x, z, phi : array_like or casadi.SX
        Camera pose [m, m, rad].
    camera : Camera
        Its intrinsics.
    plane : Plane
        The scene plane.
    xp : module
        ``numpy`` (arrays) or ``casadi`` (symbols), as in generated code.

    Returns
    -------
    tuple
        (h11, h12, ..., h33), row by row.
    """
    return homography.homography_matrix(
        x,
        z,
        phi,
        camera.alpha_x,
        camera.alpha_y,
        camera.x0,
        camera.y0,
        camera.skew,
        *plane.normal,
        plane.d,
        xp=xp,
    )


def epipoles_of_pose(pose: np.ndarray, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The true epipoles of a pose.

    Parameters
    ----------
    pose : numpy.ndarray
        (..., 3) camera poses (x [m], z [m], phi [rad]).
    camera : Camera
        Its intrinsics.

    Returns
    -------
    current : numpy.ndarray
        (..., 3) e_c, unit homogeneous: the target centre seen from the pose, K t = -K R c.
    target : numpy.ndarray
        (..., 3) e_t: the pose's centre seen from the target, K c (NaN at the target itself).
    """
    pose = np.asarray(pose, dtype=float)
    x, z, phi = pose[..., 0], pose[..., 1], pose[..., 2]
    c, s = np.cos(phi), np.sin(phi)
    zero = np.zeros_like(x)
    centre = np.stack([x, zero, z], -1)
    current = -np.stack([c * x + s * z, zero, c * z - s * x], -1)  # -R c
    return _unit(current @ camera.K.T), _unit(centre @ camera.K.T)


def _unit(vectors: np.ndarray) -> np.ndarray:
    """(..., 3) vectors scaled to unit norm; NaN where the norm is zero (at the target, or a
    pose so near it that the norm underflows while the entries do not)."""
    norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 0, vectors / norm, np.nan)


def target_bearing(pose: np.ndarray) -> np.ndarray:
    """phi_t = -arctan(x / z): the heading at which the robot faces the target (Section IV-C).

    Parameters
    ----------
    pose : numpy.ndarray
        (..., 3) poses (x [m], z [m], phi [rad]).

    Returns
    -------
    numpy.ndarray
        (...) phi_t [rad].
    """
    pose = np.asarray(pose, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):  # beside the target: +-pi/2; at it: NaN
        return -np.arctan(pose[..., 0] / pose[..., 1])

"""Pinhole camera on the robot: intrinsics K, pose (x, z, phi), projection with visibility.

Conventions (Section II, eq. 1): the target camera is ``K[I|0]``; the current
camera at pose ``(x, z, phi)`` is ``K[R|t]`` with ``t = -R c``, ``c = (x, 0, z)``
and ``R`` the rotation by ``phi`` about the y axis.  Pixel coordinates are
measured from the image centre (u to the right, v down), so the principal point
``(x0, y0)`` of K is its offset from the centre; eq. (3) assumes ``x0 = y0 = 0``.

The paper gives f = 6 mm and a 640 x 480 image but not the pixel pitch; the
defaults below (10 um pixels, so alpha_x = 600 px) are the one place where that
choice is made.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from homovis.core.compiled import jit
from homovis.core.validation import InputError, require_bounds, require_finite, require_in_range

DEFAULT_FOCAL_LENGTH_MM = 6.0
DEFAULT_PIXEL_PITCH_UM = 10.0
DEFAULT_IMAGE_SIZE_PX = (640, 480)
# The focal length in pixels a controller assumes by default: f / pitch of the defaults above
# (the camera's own alpha_x is that quotient in floating point, 600 px to 1e-15).
DEFAULT_ALPHA_X_PX = 600.0
# Focal lengths the front end works with [px] (1e5 px: a 100 mm lens on 1 um pixels)
ALPHA_X_BOUND_PX = (1.0, 1e5)


def rotation(phi: np.ndarray | float) -> np.ndarray:
    """R(phi) of eq. (1): a rotation by phi about the camera's y axis.

    Parameters
    ----------
    phi : float or numpy.ndarray
        Heading [rad], any shape.

    Returns
    -------
    numpy.ndarray
        Shape ``phi.shape + (3, 3)``.
    """
    phi = np.asarray(phi, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    zero, one = np.zeros_like(phi), np.ones_like(phi)
    return np.stack(
        [np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)],
        -2,
    )


@jit
def project_points(
    points: np.ndarray, poses: np.ndarray, K: np.ndarray, width: float, height: float
) -> tuple[np.ndarray, np.ndarray]:
    """The projection of ``Camera.project``, compiled, without the checks: the point in the
    camera frame is R(phi) (P - (x, 0, z)) (eq. 1), its pixel K times it over its depth; NaN and
    not visible behind the camera (depth <= 1e-9 m).

    Parameters
    ----------
    points : numpy.ndarray
        (n, 3) points in the target camera's frame [m].
    poses : numpy.ndarray
        (F, 3) camera poses x [m], z [m], phi [rad], C-contiguous.
    K : numpy.ndarray
        (3, 3) the calibration matrix [px].
    width, height : float
        The image size [px].

    Returns
    -------
    pixels : numpy.ndarray
        (F, n, 2) [px], centred on the principal point.
    visible : numpy.ndarray of bool
        (F, n): in front of the camera and inside the image.
    """
    pixels = np.full((poses.shape[0], points.shape[0], 2), np.nan)
    visible = np.zeros((poses.shape[0], points.shape[0]), np.bool_)
    for f in range(poses.shape[0]):
        c, s = np.cos(poses[f, 2]), np.sin(poses[f, 2])
        for k in range(points.shape[0]):
            rx, ry, rz = points[k, 0] - poses[f, 0], points[k, 1], points[k, 2] - poses[f, 1]
            x, z = c * rx + s * rz, -s * rx + c * rz
            if not z > 1e-9:
                continue
            u = (K[0, 0] * x + K[0, 1] * ry + K[0, 2] * z) / z
            v = (K[1, 1] * ry + K[1, 2] * z) / z
            pixels[f, k, 0], pixels[f, k, 1] = u, v
            visible[f, k] = abs(u) <= width / 2 and abs(v) <= height / 2
    return pixels, visible


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: intrinsics in pixels and the image size; the same camera takes the
    target and the current images.

    Parameters
    ----------
    alpha_x, alpha_y : float
        Focal lengths in pixels along the image's x and y axes [px].
    x0, y0 : float
        Principal point relative to the image centre [px] (eq. 3 has x0 = y0 = 0).
    skew : float
        Skew of the pixel axes [px].
    width, height : int
        Image size [px].
    """

    alpha_x: float
    alpha_y: float
    x0: float = 0.0
    y0: float = 0.0
    skew: float = 0.0
    width: int = DEFAULT_IMAGE_SIZE_PX[0]
    height: int = DEFAULT_IMAGE_SIZE_PX[1]
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "alpha_x": ALPHA_X_BOUND_PX,
        "alpha_y": ALPHA_X_BOUND_PX,
        "x0": (-1e4, 1e4),
        "y0": (-1e4, 1e4),
        "skew": (-1e4, 1e4),
        "width": (8, 20_000),
        "height": (8, 20_000),
    }

    def __post_init__(self) -> None:
        require_bounds(self, self.BOUNDS)

    @classmethod
    def from_focal_length(
        cls,
        focal_length_mm: float = DEFAULT_FOCAL_LENGTH_MM,
        pixel_pitch_um: float = DEFAULT_PIXEL_PITCH_UM,
        image_size_px: tuple[int, int] = DEFAULT_IMAGE_SIZE_PX,
        x0: float = 0.0,
        y0: float = 0.0,
    ) -> Camera:
        """A camera with square pixels: alpha_x = alpha_y = focal length / pixel pitch.

        Parameters
        ----------
        focal_length_mm : float
            Focal length [mm] (default: the paper's 6 mm).
        pixel_pitch_um : float
            Pixel size [µm].
        image_size_px : tuple of int
            (width, height) [px].
        x0, y0 : float
            Principal point relative to the image centre [px].

        Returns
        -------
        Camera
        """
        f = require_in_range("focal_length_mm", focal_length_mm, 0.1, 1e4)
        pitch = require_in_range("pixel_pitch_um", pixel_pitch_um, 0.1, 100.0)
        alpha = f * 1e-3 / (pitch * 1e-6)
        return cls(alpha, alpha, x0, y0, 0.0, int(image_size_px[0]), int(image_size_px[1]))

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the calibration matrix is K everywhere
        """The calibration matrix K [px], principal point at the image centre plus (x0, y0).

        Returns
        -------
        numpy.ndarray
            (3, 3).
        """
        return np.array(
            [[self.alpha_x, self.skew, self.x0], [0.0, self.alpha_y, self.y0], [0.0, 0.0, 1.0]]
        )

    def project(
        self, points: np.ndarray, pose: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0)
    ) -> tuple[np.ndarray, np.ndarray]:
        """Pixels of 3-D target-frame points seen from ``pose``, and which are visible.

        Points behind the camera get NaN pixels and False in the mask, so they can never pass
        for measurements.

        Parameters
        ----------
        points : numpy.ndarray
            (n, 3) points in the target camera's frame [m].
        pose : array_like
            (..., 3) camera poses (x [m], z [m], phi [rad]).

        Returns
        -------
        pixels : numpy.ndarray
            (..., n, 2) [px], centred on the principal point.
        visible : numpy.ndarray of bool
            (..., n): in front of the camera and inside the image.
        """
        points = require_finite("points", points)
        pose = require_finite("pose", pose)
        if points.ndim != 2 or points.shape[1] != 3:
            raise InputError(f"points must have shape (n, 3), got {points.shape}")
        if pose.shape[-1:] != (3,):
            raise InputError(f"pose must have shape (..., 3) = (x, z, phi), got {pose.shape}")
        flat = np.ascontiguousarray(pose.reshape(-1, 3))
        pixels, visible = project_points(
            points, flat, self.K, float(self.width), float(self.height)
        )
        return pixels.reshape(pose.shape[:-1] + pixels.shape[1:]), visible.reshape(
            pose.shape[:-1] + visible.shape[1:]
        )

    def back_project(self, pixels: np.ndarray) -> np.ndarray:
        """Rays K^-1 (u, v, 1) of the target camera.

        Parameters
        ----------
        pixels : numpy.ndarray
            (..., 2) pixels [px], centred on the principal point.

        Returns
        -------
        numpy.ndarray
            (..., 3) rays, third component 1.
        """
        pixels = require_finite("pixels", pixels)
        homogeneous = np.concatenate([pixels, np.ones(pixels.shape[:-1] + (1,))], -1)
        return np.linalg.solve(self.K, homogeneous[..., None])[..., 0]

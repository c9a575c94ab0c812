"""The virtual scene of Section V: random points on the plane nᵀX + d = 0, plus points off it.

Only d = 15 m and n_z = -0.69 are given by the paper.  The default normal is
``(0, -sqrt(1 - n_z^2), n_z)``: with n_x = 0 the plane's trace on the robot's
plane of motion is perpendicular to the target's optical axis, so starts to
the left and to the right of the target (the paper's (-10, -25, -5 deg) and
(10, -20, 15 deg)) see the same scene; n_y then follows from |n| = 1, and its
sign only mirrors the image vertically (the motion is in the x-z plane), so it
does not change what stays in view.  With n_y < 0 the plane slopes like a floor:
depth 15.3 m at the bottom row of the target image, 21.7 m on the optical axis,
37.5 m at the top row.

Plane points are drawn by back-projecting uniformly random target-image pixels
onto the plane, so all of them are in the target view.  Off-plane points lie on
the rays of other random target pixels at a depth ``factor`` times the plane's
depth on that ray, ``factor`` uniform in ``offplane_depth_factor`` but at least
``offplane_min_gap`` away from 1 (a point on the plane gives no parallax).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from homovis.core.validation import InputError, require_count, require_finite, require_within
from homovis.model.camera import Camera

DEFAULT_PLANE_DISTANCE_M = 15.0
DEFAULT_PLANE_NORMAL_Z = -0.69
DEFAULT_PLANE_POINTS = 100
DEFAULT_OFFPLANE_POINTS = 40


def default_normal(n_z: float = DEFAULT_PLANE_NORMAL_Z) -> tuple[float, float, float]:
    """The default plane normal (0, -sqrt(1 - n_z^2), n_z) (module docstring).

    Parameters
    ----------
    n_z : float
        The normal's z component [-] (the paper's -0.69).

    Returns
    -------
    tuple of float
        The unit normal (n_x, n_y, n_z).
    """
    if not -1.0 <= n_z < 0.0:
        raise InputError(f"n_z must be in [-1, 0) for a plane in front of the target, got {n_z!r}")
    return (0.0, -math.sqrt(1.0 - n_z * n_z), float(n_z))


@dataclass(frozen=True)
class Plane:
    """The plane nᵀX + d = 0 in the target frame (in front of the target camera for n_z < 0).

    Parameters
    ----------
    normal : tuple of float
        The unit normal (n_x, n_y, n_z).
    d : float
        Distance of the plane from the target camera [m] (the paper's 15 m).
    """

    normal: tuple[float, float, float] = field(default_factory=default_normal)
    d: float = DEFAULT_PLANE_DISTANCE_M

    def __post_init__(self) -> None:
        n = require_finite("normal", self.normal)
        if n.shape != (3,):
            raise InputError(f"normal must have 3 components, got shape {n.shape}")
        if abs(np.linalg.norm(n) - 1.0) > 1e-9:
            raise InputError(
                "normal must be a unit vector (|n| = 1 +- 1e-9), "
                f"got |n| = {float(np.linalg.norm(n))!r}"
            )
        if not n[2] < 0:
            raise InputError(f"normal n_z must be < 0 (plane in front of the target), got {n[2]!r}")
        require_within("d", self.d, (1e-3, 1e4))

    @property
    def n_x(self) -> float:
        """The normal's x component [-]."""
        return float(self.normal[0])

    @property
    def n_y(self) -> float:
        """The normal's y component [-]."""
        return float(self.normal[1])

    @property
    def n_z(self) -> float:
        """The normal's z component [-] (eq. 3 uses n_z / d)."""
        return float(self.normal[2])


@dataclass(frozen=True)
class Scene:
    """3-D points in the target frame and their exact pixels in the target image.

    Parameters
    ----------
    plane : Plane
        The plane the ``plane_points`` lie on.
    plane_points : numpy.ndarray
        (n, 3) points on the plane [m].
    offplane_points : numpy.ndarray
        (m, 3) points off it [m] (their parallax gives the epipoles).
    target_plane_px, target_offplane_px : numpy.ndarray
        (n, 2) and (m, 2): their exact pixels in the target image [px].
    """

    plane: Plane
    plane_points: np.ndarray  # (n, 3)
    offplane_points: np.ndarray  # (m, 3)
    target_plane_px: np.ndarray  # (n, 2)
    target_offplane_px: np.ndarray  # (m, 2)


def make_scene(
    camera: Camera,
    plane: Plane | None = None,
    plane_points: int = DEFAULT_PLANE_POINTS,
    offplane_points: int = DEFAULT_OFFPLANE_POINTS,
    seed: int = 0,
    offplane_depth_factor: tuple[float, float] = (0.5, 1.5),
    offplane_min_gap: float = 0.1,
) -> Scene:
    """A reproducible random scene (module docstring).

    Parameters
    ----------
    camera : Camera
        The camera whose target image the points are drawn in.
    plane : Plane, optional
        The plane; the default plane when None.
    plane_points, offplane_points : int
        How many points on and off the plane.
    seed : int
        The scene's seed: the same seed gives the same points.
    offplane_depth_factor : tuple of float
        Off-plane points lie at this factor times the plane's depth on their ray [-] ...
    offplane_min_gap : float
        ... at least this far from 1 [-].

    Returns
    -------
    Scene
    """
    plane = plane or Plane()
    n_plane = require_count("plane_points", plane_points, 4)
    n_off = require_count("offplane_points", offplane_points, 4)
    low, high = (float(f) for f in offplane_depth_factor)
    if not 0 < low < high:
        raise InputError(
            f"offplane_depth_factor must satisfy 0 < low < high, got {offplane_depth_factor!r}"
        )
    if not 0 <= offplane_min_gap < max(1 - low, high - 1):
        raise InputError(
            f"offplane_min_gap must be in [0, {max(1 - low, high - 1)}), got {offplane_min_gap!r}"
        )
    rng = np.random.default_rng(seed)
    half = np.array([camera.width / 2, camera.height / 2])

    def rays_to_plane(count: int) -> tuple[np.ndarray, np.ndarray]:
        pixels = rng.uniform(-half, half, size=(count, 2))
        rays = camera.back_project(pixels)
        along = rays @ np.asarray(plane.normal)
        if np.any(along >= 0):
            raise InputError("the plane is not in front of the target camera over the whole image")
        return pixels, rays * (-plane.d / along)[:, None]

    target_plane_px, on_plane = rays_to_plane(n_plane)
    target_off_px, on_plane_rays = rays_to_plane(n_off)
    factor = rng.uniform(low, high, size=n_off)
    while np.any(close := np.abs(factor - 1) < offplane_min_gap):
        factor[close] = rng.uniform(low, high, size=int(close.sum()))
    return Scene(plane, on_plane, on_plane_rays * factor[:, None], target_plane_px, target_off_px)

"""Simulated images of a scene: matched pixels with noise and wrong matches, ready for ``measure``.

The target image is taken once (its noise is frozen for a run); every current
frame is a new image with fresh noise.  A wrong match (outlier) replaces the
current pixel of a visible match by a uniformly random pixel of the image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.core.validation import InputError, require_in_range, require_nonnegative
from homovis.model.camera import Camera
from homovis.model.scene import Scene


@dataclass(frozen=True)
class View:
    """Pixels of the plane and off-plane points in one image (batch shape ``...`` first).

    Parameters
    ----------
    plane_px : numpy.ndarray
        (..., n, 2) [px], NaN where not visible.
    offplane_px : numpy.ndarray
        (..., m, 2) [px].
    plane_visible, offplane_visible : numpy.ndarray of bool
        (..., n) and (..., m): inside the image and in front of the camera.
    """

    plane_px: np.ndarray  # (..., n, 2), NaN where not visible
    offplane_px: np.ndarray  # (..., m, 2)
    plane_visible: np.ndarray  # (..., n) bool
    offplane_visible: np.ndarray  # (..., m) bool

    @property
    def fraction_in_view(self) -> np.ndarray:
        """The fraction of all scene points inside the image.

        Returns
        -------
        numpy.ndarray
            (...) per frame, in [0, 1].
        """
        count = self.plane_visible.shape[-1] + self.offplane_visible.shape[-1]
        return (self.plane_visible.sum(-1) + self.offplane_visible.sum(-1)) / count


@dataclass(frozen=True)
class ViewDraws:
    """The random numbers one image consumes, per scene point (plane points first, then
    off-plane); drawn for every point, in view or not, so that an image always consumes the
    same amount.

    Parameters
    ----------
    noise : numpy.ndarray, optional
        (..., n + m, 2) standard normals (times sigma: the noise).
    wrong : numpy.ndarray, optional
        (..., n + m) uniforms in [0, 1): a match is wrong where below the wrong fraction.
    replacement : numpy.ndarray, optional
        (..., n + m, 2) uniforms: where in the image a wrong match lands.
    """

    noise: np.ndarray | None = None  # (..., n + m, 2) standard normals (times sigma: the noise)
    wrong: np.ndarray | None = None  # (..., n + m) uniforms in [0, 1): wrong where < the fraction
    replacement: np.ndarray | None = None  # (..., n + m, 2) uniforms: where a wrong match lands

    @classmethod
    def from_rng(
        cls, rng: np.random.Generator, shape: tuple[int, ...], noise: bool, outliers: bool
    ) -> ViewDraws:
        """Draws for one image from one shared generator.

        Parameters
        ----------
        rng : numpy.random.Generator
            The generator.
        shape : tuple of int
            (..., n + m): the batch and the points.
        noise, outliers : bool
            Whether the image has noise, wrong matches.

        Returns
        -------
        ViewDraws
        """
        return cls(
            rng.standard_normal(shape + (2,)) if noise else None,
            rng.random(shape) if outliers else None,
            rng.random(shape + (2,)) if outliers else None,
        )


def take_view(
    camera: Camera,
    scene: Scene,
    pose: np.ndarray,
    sigma_px: float = 0.0,
    rng: np.random.Generator | None = None,
    outlier_fraction: float = 0.0,
    draws: ViewDraws | None = None,
) -> View:
    """The image of ``scene`` from ``pose``: exact projection, noise, wrong matches.

    Parameters
    ----------
    camera : Camera
        The true camera.
    scene : Scene
        The 3-D points.
    pose : numpy.ndarray
        (..., 3) camera poses (x [m], z [m], phi [rad]).
    sigma_px : float
        Standard deviation of the pixel noise [px].
    rng : numpy.random.Generator, optional
        Where the random numbers come from, unless ``draws`` gives them.
    outlier_fraction : float
        Share of the matches that are wrong [-].
    draws : ViewDraws, optional
        The random numbers (the simulation's per-run streams).

    Returns
    -------
    View
    """
    sigma = require_nonnegative("sigma_px", sigma_px)
    outliers = require_in_range("outlier_fraction", outlier_fraction, 0.0, 1.0)
    points = np.concatenate([scene.plane_points, scene.offplane_points])
    px, visible = camera.project(points, pose)
    if sigma > 0 or outliers > 0:
        if draws is None:
            if rng is None:
                raise InputError(
                    "rng (a numpy.random.Generator) is required when sigma_px or "
                    "outlier_fraction > 0"
                )
            draws = ViewDraws.from_rng(rng, visible.shape, sigma > 0, outliers > 0)
        px = _perturbed(px, visible, draws, sigma, outliers, camera)
    px = np.where(visible[..., None], px, np.nan)
    n = len(scene.plane_points)
    return View(px[..., :n, :], px[..., n:, :], visible[..., :n], visible[..., n:])


def _perturbed(
    px: np.ndarray,
    visible: np.ndarray,
    draws: ViewDraws,
    sigma: float,
    outliers: float,
    camera: Camera,
) -> np.ndarray:
    """Pixels with noise sigma and a fraction ``outliers`` of the visible matches made wrong."""
    if sigma > 0:
        if draws.noise is None:
            raise InputError("draws.noise is required when sigma_px > 0")
        px = px + sigma * draws.noise
    if outliers > 0:
        if draws.wrong is None or draws.replacement is None:
            raise InputError("draws.wrong and draws.replacement are required for wrong matches")
        half = np.array([camera.width / 2, camera.height / 2])
        wrong = visible & (draws.wrong < outliers)
        px = np.where(wrong[..., None], half * (2.0 * draws.replacement - 1.0), px)
    return px


def target_view(
    camera: Camera, scene: Scene, sigma_px: float = 0.0, rng: np.random.Generator | None = None
) -> View:
    """The target image, from pose (0, 0, 0), with its own noise.

    Parameters
    ----------
    camera, scene, sigma_px, rng
        As for ``take_view``.

    Returns
    -------
    View
    """
    return take_view(camera, scene, np.zeros(3), sigma_px, rng)

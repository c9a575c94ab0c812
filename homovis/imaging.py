"""Simulated images of a scene: matched pixels with noise and wrong matches, ready for ``measure``.

The target image is taken once (its noise is frozen for a run); every current
frame is a new image with fresh noise.  A wrong match (outlier) replaces the
current pixel of a visible match by a uniformly random pixel of the image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.camera import Camera, add_pixel_noise
from homovis.scene import Scene
from homovis.validation import require_in_range, require_nonnegative


@dataclass(frozen=True)
class View:
    """Pixels of the plane and off-plane points in one image (batch shape ``...`` first)."""

    plane_px: np.ndarray  # (..., n, 2), NaN where not visible
    offplane_px: np.ndarray  # (..., m, 2)
    plane_visible: np.ndarray  # (..., n) bool
    offplane_visible: np.ndarray  # (..., m) bool

    @property
    def fraction_in_view(self) -> np.ndarray:
        """Fraction of all scene points inside the image, per frame."""
        count = self.plane_visible.shape[-1] + self.offplane_visible.shape[-1]
        return (self.plane_visible.sum(-1) + self.offplane_visible.sum(-1)) / count


def take_view(
    camera: Camera,
    scene: Scene,
    pose: np.ndarray,
    sigma_px: float = 0.0,
    rng: np.random.Generator | None = None,
    outlier_fraction: float = 0.0,
) -> View:
    """The image of ``scene`` from ``pose`` (..., 3): exact projection, noise, wrong matches."""
    sigma = require_nonnegative("sigma_px", sigma_px)
    outliers = require_in_range("outlier_fraction", outlier_fraction, 0.0, 1.0)
    if (sigma > 0 or outliers > 0) and rng is None:
        raise ValueError(
            "rng (a numpy.random.Generator) is required when sigma_px or outlier_fraction > 0"
        )
    plane_px, plane_visible = camera.project(scene.plane_points, pose)
    off_px, off_visible = camera.project(scene.offplane_points, pose)
    half = np.array([camera.width / 2, camera.height / 2])
    views = []
    for px, visible in ((plane_px, plane_visible), (off_px, off_visible)):
        px = add_pixel_noise(px, sigma, rng) if sigma > 0 else px
        if outliers > 0:
            wrong = visible & (rng.random(visible.shape) < outliers)
            px = np.where(wrong[..., None], rng.uniform(-half, half, size=px.shape), px)
        views.append((np.where(visible[..., None], px, np.nan), visible))
    (plane_px, plane_visible), (off_px, off_visible) = views
    return View(plane_px, off_px, plane_visible, off_visible)


def target_view(
    camera: Camera, scene: Scene, sigma_px: float = 0.0, rng: np.random.Generator | None = None
) -> View:
    """The target image, from pose (0, 0, 0), with its own noise."""
    return take_view(camera, scene, np.zeros(3), sigma_px, rng)

"""What the controller is told each frame: (h13, h33, phi, phi_t), exact or from simulated images.

* ``ExactMeasurement``: h13, h33 from eq. (3) (generated) with the true camera and
  plane, phi and phi_t from the pose: the loop without vision.
* ``ImageMeasurement``: the true camera images the scene (noise sigma, optional
  wrong matches), the vision front end estimates everything with the focal length
  the controller assumes.  The target image is taken once per run, with its own
  noise.  When the epipoles are unreliable (too little parallax, near the target)
  phi comes from trace(H) and phi_t is held at its last reliable value; a run
  whose frame has fewer than 4 plane or 2 off-plane matches in view gets the
  status TOO_FEW_POINTS and its previous values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.camera import Camera
from homovis.controller import Status
from homovis.imaging import take_view
from homovis.scene import Plane, Scene
from homovis.truth import homography_of_pose, target_bearing
from homovis.vision import DEFAULT_PARALLAX_FLOOR_PX, measure_views

MIN_PLANE_MATCHES = 4
MIN_OFFPLANE_MATCHES = 2
# A frame whose H fits its plane matches worse than this (RMS, px) is rejected as
# BAD_HOMOGRAPHY (a normal frame: about 1.4 sigma).
MAX_PLANE_RMS_PX = 5.0


@dataclass(frozen=True)
class Outputs:
    """One frame's measurements for a batch of runs."""

    h13: np.ndarray
    h33: np.ndarray
    phi: np.ndarray
    phi_t: np.ndarray
    status: np.ndarray  # Status codes (OK or TOO_FEW_POINTS)
    epipoles_reliable: np.ndarray
    fraction_in_view: np.ndarray


class ExactMeasurement:
    """Noise-free outputs computed from the pose (no camera image)."""

    def __init__(self, camera: Camera, plane: Plane) -> None:
        self.camera, self.plane = camera, plane

    def __call__(self, pose: np.ndarray) -> Outputs:
        H = homography_of_pose(pose, self.camera, self.plane)
        ones = np.ones(pose.shape[:-1])
        return Outputs(
            H[..., 0, 2],
            H[..., 2, 2],
            pose[..., 2].copy(),
            target_bearing(pose),
            np.full(pose.shape[:-1], Status.OK, int),
            ones.astype(bool),
            ones,
        )


class ImageMeasurement:
    """Outputs estimated from simulated images of ``scene`` (see the module docstring)."""

    def __init__(
        self,
        camera: Camera,
        scene: Scene,
        runs: int,
        alpha_x_assumed: float,
        sigma_px: float = 0.0,
        rng: np.random.Generator | None = None,
        estimator: str = "dlt",
        outlier_fraction: float = 0.0,
        parallax_floor_px: float = DEFAULT_PARALLAX_FLOOR_PX,
        bad_frames: tuple[int, ...] = (),
    ) -> None:
        self.camera, self.scene, self.alpha_x = camera, scene, alpha_x_assumed
        self.sigma, self.estimator, self.outliers = sigma_px, estimator, outlier_fraction
        self.parallax_floor_px = parallax_floor_px
        self.bad_frames = frozenset(bad_frames)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.target = take_view(camera, scene, np.zeros((runs, 3)), sigma_px, self.rng)
        self._last: Outputs | None = None
        self._frame = 0

    def __call__(self, pose: np.ndarray) -> Outputs:
        wrong = 1.0 if self._frame in self.bad_frames else self.outliers  # fault injection
        self._frame += 1
        view = take_view(self.camera, self.scene, pose, self.sigma, self.rng, wrong)
        plane_ok = (view.plane_visible & self.target.plane_visible).sum(-1) >= MIN_PLANE_MATCHES
        off_seen = (view.offplane_visible & self.target.offplane_visible).sum(-1)
        usable = plane_ok & (off_seen >= MIN_OFFPLANE_MATCHES)
        runs = pose.shape[0]
        previous = self._last
        h13 = np.zeros(runs) if previous is None else previous.h13.copy()
        h33 = np.ones(runs) if previous is None else previous.h33.copy()
        phi = np.zeros(runs) if previous is None else previous.phi.copy()
        phi_t = np.zeros(runs) if previous is None else previous.phi_t.copy()
        reliable = np.zeros(runs, bool)
        status = np.where(usable, Status.OK, Status.TOO_FEW_POINTS).astype(int)
        for chosen, estimate in self._estimates(np.flatnonzero(usable), view):
            if estimate is None:
                status[chosen] = Status.BAD_HOMOGRAPHY
                continue
            good = (
                np.isfinite(estimate.H).all(axis=(-2, -1))
                & (estimate.plane_rms_px <= MAX_PLANE_RMS_PX)
                & np.isfinite(estimate.phi)
                & np.isfinite(estimate.phi_t)
            )
            status[chosen[~good]] = Status.BAD_HOMOGRAPHY
            keep, fits = chosen[good], good
            h13[keep], h33[keep], phi[keep] = (
                estimate.h13[fits],
                estimate.h33[fits],
                estimate.phi[fits],
            )
            fresh = estimate.epipoles_reliable[fits]
            reliable[keep] = fresh
            phi_t[keep[fresh]] = estimate.phi_t[fits][fresh]
            if previous is None:  # nothing to hold yet: the epipole's value is the best there is
                phi_t[keep[~fresh]] = estimate.phi_t[fits][~fresh]
            else:
                status[keep[~fresh]] = Status.PHI_T_HELD
        self._last = Outputs(h13, h33, phi, phi_t, status, reliable, view.fraction_in_view)
        return self._last

    def _estimates(self, chosen: np.ndarray, view):
        """(runs, Measurement or None) for the usable runs: all at once, or one by one if a
        frame of the batch cannot be estimated (so one bad run does not stop the others)."""
        if not chosen.size:
            return
        options = {
            "estimator": self.estimator,
            "rng": self.rng,
            "parallax_floor_px": self.parallax_floor_px,
        }
        try:
            yield (
                chosen,
                measure_views(
                    _subset(self.target, chosen), _subset(view, chosen), self.alpha_x, **options
                ),
            )
            return
        except ValueError:
            pass
        for run in chosen:
            single = np.array([run])
            try:
                yield (
                    single,
                    measure_views(
                        _subset(self.target, single), _subset(view, single), self.alpha_x, **options
                    ),
                )
            except ValueError:
                yield single, None


def _subset(view, index: np.ndarray):
    """The runs ``index`` of a batched View."""
    return type(view)(
        view.plane_px[index],
        view.offplane_px[index],
        view.plane_visible[index],
        view.offplane_visible[index],
    )

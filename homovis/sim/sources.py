"""What the controller is told each frame: (h13, h33, phi, phi_t), exact or from simulated images.

* ``ExactMeasurement``: h13, h33 from eq. (3) (generated) with the true camera and
  plane, phi and phi_t from the pose: the loop without vision.
* ``ImageMeasurement``: the true camera images the scene (noise sigma, optional
  wrong matches), the vision front end estimates everything with the focal length
  the controller assumes.  The target image is taken once per run, with its own
  noise.  When the epipoles are unreliable (too little parallax, near the target)
  phi comes from H's first column and phi_t is held at its last reliable value; a run
  whose frame has fewer than 4 plane or 2 off-plane matches in view gets the
  status TOO_FEW_POINTS and its previous values.

``ImageMeasurement`` measures a frame of every run in one compiled call
(``homovis.sim.image_kernel``, split among the cores for a batch) unless the estimator is the
robust one; its NumPy path (``compiled=False``) is the reference the kernel is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.core.compiled import kernel_array, over_runs
from homovis.core.streams import RunStreams
from homovis.generated.statuses import Status
from homovis.model.camera import Camera
from homovis.model.scene import Plane, Scene
from homovis.model.truth import camera_pose, epipoles_of_pose, homography_of_pose, target_bearing
from homovis.model.views import View, ViewDraws, take_view
from homovis.sim import exact_kernel, image_kernel
from homovis.sim.frame_outputs import Outputs, hold_last_values, initial_outputs
from homovis.vision.epipoles import DEFAULT_HYPOTHESES
from homovis.vision.frame import (
    DEFAULT_OPTIONS,
    EPIPOLE_REFINEMENT_ITERATIONS,
    FrontEndOptions,
    Measurement,
    measure_views,
)
from homovis.vision.limits import MAX_PLANE_RMS_PX, MIN_OFFPLANE_MATCHES, MIN_PLANE_MATCHES


class ExactMeasurement:
    """Noise-free outputs computed from the pose (no camera image): h13, h33 from eq. (3) with
    the true camera and plane, phi and phi_t from the pose.

    Parameters
    ----------
    camera : Camera
        The true camera.
    plane : Plane
        The scene plane.
    camera_offset : tuple of float
        The camera's (forward l_z, lateral l_x) from the axle [m].
    compiled : bool
        A batch's frame in one compiled call (``homovis.sim.exact_kernel``); False: the NumPy
        reference (``homovis.model.truth``).
    """

    def __init__(
        self,
        camera: Camera,
        plane: Plane,
        camera_offset: tuple[float, float] = (0.0, 0.0),
        compiled: bool = True,
    ) -> None:
        self.camera, self.plane, self.camera_offset = camera, plane, camera_offset
        self.compiled = compiled
        self._plane_vector = np.array([*plane.normal, plane.d], dtype=float)

    def __call__(self, axle_pose: np.ndarray, frame: int | None = None) -> Outputs:
        pose = camera_pose(axle_pose, self.camera_offset)  # what the camera sees from
        ones = np.ones(pose.shape[:-1])
        H, e_c, e_t = self._compiled(pose) if self.compiled else self._reference(pose)
        return Outputs(
            H[..., 0, 2],
            H[..., 2, 2],
            pose[..., 2].copy(),
            target_bearing(pose),
            np.full(pose.shape[:-1], Status.OK, int),
            ones.astype(bool),
            ones,
            H,
            e_c,
            e_t,
        )

    def _reference(self, pose: np.ndarray) -> tuple[np.ndarray, ...]:
        """(H, e_c, e_t) of the poses, in NumPy."""
        H = homography_of_pose(pose, self.camera, self.plane)
        return (H, *epipoles_of_pose(pose, self.camera))

    def _compiled(self, pose: np.ndarray) -> tuple[np.ndarray, ...]:
        """``_reference`` in one call of ``exact_kernel.exact_frame`` over the runs."""
        batch = pose.shape[:-1]
        flat = kernel_array(np.asarray(pose, dtype=float).reshape(-1, 3))
        runs = len(flat)
        out = (np.empty((runs, 3, 3)), np.empty((runs, 3)), np.empty((runs, 3)))
        exact_kernel.exact_frame((0, runs), flat, self.camera.K, self._plane_vector, out)
        return tuple(a.reshape(batch + a.shape[1:]) for a in out)


@dataclass(frozen=True)
class SimulatedImaging:
    """How the simulated camera images the scene, and how its frames are measured.

    Parameters
    ----------
    camera : Camera
        The true camera.
    alpha_x_assumed : float
        The focal length the front end assumes [px] (the controller's).
    sigma_px : float
        Pixel noise of every image point, target image included [px].
    outlier_fraction : float
        Share of the matches that are wrong, landing anywhere in the image [-].
    bad_frames : tuple of int
        Frames whose matches are all wrong (fault injection).
    camera_offset : tuple of float
        The camera's true (forward l_z, lateral l_x) position from the axle [m].
    options : FrontEndOptions
        The estimator and thresholds of each frame's measurement.
    """

    camera: Camera
    alpha_x_assumed: float
    sigma_px: float = 0.0
    outlier_fraction: float = 0.0
    bad_frames: tuple[int, ...] = ()
    camera_offset: tuple[float, float] = (0.0, 0.0)
    options: FrontEndOptions = DEFAULT_OPTIONS


class ImageMeasurement:
    """Outputs estimated from simulated images of ``scene`` (module docstring).

    Every run draws its noise, wrong matches and epipole hypotheses from its own streams
    (``homovis.core.streams``), in the same amount every frame.  Called with the axle poses
    (R, 3), it returns that frame's ``Outputs``.

    Parameters
    ----------
    imaging : SimulatedImaging
        The camera, the noise, the wrong matches and the front end's options.
    scene : Scene
        The 3-D points.
    streams : RunStreams
        The runs' random streams.
    compiled : bool
        Measure each frame in one compiled call (``homovis.sim.image_kernel``; not for the
        robust estimator, which runs OpenCV per frame); False: the NumPy reference below.
    """

    def __init__(
        self, imaging: SimulatedImaging, scene: Scene, streams: RunStreams, compiled: bool = True
    ) -> None:
        self.imaging, self.scene = imaging, scene
        self.compiled = compiled and imaging.options.estimator != "robust"
        self._bad_frames = frozenset(imaging.bad_frames)
        points = len(scene.plane_points) + len(scene.offplane_points)
        runs = len(streams.seeds)
        noisy = imaging.sigma_px > 0
        target_noise = streams.once("target", "normal", (points, 2)) if noisy else None
        self.target = take_view(
            imaging.camera,
            scene,
            np.zeros((runs, 3)),
            imaging.sigma_px,
            draws=ViewDraws(target_noise),
        )
        self._noise = streams.frame_draws("frames", "normal", (points, 2))
        self._wrong = streams.frame_draws("outliers", "uniform", (points, 3))
        self._hypotheses = streams.frame_draws("epipoles", "uniform", (DEFAULT_HYPOTHESES, 2))
        self._last = initial_outputs(runs)
        self._has_phi_t = np.zeros(runs, bool)  # a run has had a phi_t from its epipoles
        self._frame = 0
        self._kernel_constants = _kernel_constants(imaging, scene, self.target, runs)

    def __call__(self, axle_pose: np.ndarray, frame: int | None = None) -> Outputs:
        if frame is not None:  # the loop's frame number (a real-time run drops frames)
            self._frame = frame
        pose = camera_pose(axle_pose, self.imaging.camera_offset)
        if self.compiled:
            return self._compiled_frame(pose)
        view, hypotheses = self._view(pose)
        plane_ok = (view.plane_visible & self.target.plane_visible).sum(-1) >= MIN_PLANE_MATCHES
        off_seen = (view.offplane_visible & self.target.offplane_visible).sum(-1)
        usable = plane_ok & (off_seen >= MIN_OFFPLANE_MATCHES)
        last = self._last
        h13, h33, phi, phi_t = (a.copy() for a in (last.h13, last.h33, last.phi, last.phi_t))
        H, e_c, e_t = last.H.copy(), last.epipole_current.copy(), last.epipole_target.copy()
        inliers = np.zeros(view.plane_visible.shape, bool)
        rms = np.full(len(usable), np.nan)
        reliable = np.zeros(len(usable), bool)
        measured = np.zeros(len(usable), bool)
        status = np.where(usable, Status.OK, Status.TOO_FEW_POINTS).astype(int)
        for chosen, estimate in self._estimates(np.flatnonzero(usable), view, hypotheses):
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
            keep = chosen[good]
            measured[keep] = True
            h13[keep], h33[keep] = estimate.h13[good], estimate.h33[good]
            phi[keep], phi_t[keep] = estimate.phi[good], estimate.phi_t[good]
            H[keep], inliers[keep] = estimate.H[good], estimate.plane_inliers[good]
            rms[keep] = estimate.plane_rms_px[good]
            e_c[keep] = estimate.epipoles.current[good]
            e_t[keep] = estimate.epipoles.target[good]
            reliable[keep] = estimate.epipoles_reliable[good]
        fraction = view.fraction_in_view
        fresh = Outputs(h13, h33, phi, phi_t, status, reliable, fraction, H, e_c, e_t)
        held = hold_last_values(last, fresh, measured, self._has_phi_t)
        status[held.phi_t_held] = Status.PHI_T_HELD
        self._last = held.outputs(
            status,
            reliable,
            fraction,
            plane_inliers=inliers,
            target_plane_px=self.target.plane_px,
            current_plane_px=view.plane_px,
            plane_rms_px=rms,
        )
        return self._last

    def _compiled_frame(self, pose: np.ndarray) -> Outputs:
        """``__call__`` as one call of ``image_kernel.image_frame`` (per core for a batch)."""
        wrong, draws, hypotheses = self._draws()
        imaging, scene, target, front_end, absent = self._kernel_constants
        runs, n = len(pose), len(self.scene.plane_points)
        kernel_draws = (
            absent[0] if draws.noise is None else np.ascontiguousarray(draws.noise),
            absent[1] if draws.wrong is None else np.ascontiguousarray(draws.wrong),
            absent[2] if draws.replacement is None else np.ascontiguousarray(draws.replacement),
            np.ascontiguousarray(hypotheses),
        )
        last = self._last
        previous = (
            last.h13,
            last.h33,
            last.phi,
            last.phi_t,
            last.H,
            last.epipole_current,
            last.epipole_target,
        )
        values, reliable = np.empty((4, runs)), np.empty(runs, bool)
        status, fraction, rms = np.empty(runs, int), np.empty(runs), np.empty(runs)
        H, epipoles = np.empty((runs, 3, 3)), np.empty((2, runs, 3))
        inliers, current = np.empty((runs, n), bool), np.empty((runs, n, 2))
        out = (*values, status, reliable, fraction, H, *epipoles, inliers, rms, current)
        over_runs(
            image_kernel.image_frame,
            runs,
            np.ascontiguousarray(pose, float).reshape(-1, 3),
            (*imaging, wrong),
            scene,
            kernel_draws,
            target,
            front_end,
            previous,
            self._has_phi_t,
            out,
        )
        h13, h33, phi, phi_t = values
        self._last = Outputs(
            h13,
            h33,
            phi,
            phi_t,
            status,
            reliable,
            fraction,
            H,
            epipoles[0],
            epipoles[1],
            plane_inliers=inliers,
            target_plane_px=self.target.plane_px,
            current_plane_px=current,
            plane_rms_px=rms,
        )
        return self._last

    def _draws(self) -> tuple[float, ViewDraws, np.ndarray]:
        """This frame's share of wrong matches, its image's draws and its epipole hypotheses'
        draws (the same amount every frame)."""
        imaging = self.imaging
        wrong = 1.0 if self._frame in self._bad_frames else imaging.outlier_fraction  # faults
        self._frame += 1
        noise = self._noise.next() if imaging.sigma_px > 0 else None
        draw_wrong = imaging.outlier_fraction > 0 or self._bad_frames
        uniforms = self._wrong.next() if draw_wrong else None
        draws = ViewDraws(noise, *((None, None) if uniforms is None else _split(uniforms)))
        return wrong, draws, self._hypotheses.next()

    def _view(self, pose: np.ndarray) -> tuple[View, np.ndarray]:
        """This frame's image from every run's pose, and its epipole hypotheses' draws."""
        wrong, draws, hypotheses = self._draws()
        imaging = self.imaging
        view = take_view(
            imaging.camera, self.scene, pose, imaging.sigma_px, draws=draws, outlier_fraction=wrong
        )
        return view, hypotheses

    def _estimates(self, chosen: np.ndarray, view: View, hypotheses: np.ndarray):
        """(runs, Measurement or None) for the usable runs: all at once, or one by one if a
        frame of the batch cannot be estimated (so one bad run does not stop the others)."""
        if not chosen.size:
            return
        try:
            yield chosen, self._measure(chosen, view, hypotheses)
            return
        except ValueError:
            pass
        for run in chosen:
            single = np.array([run])
            try:
                yield single, self._measure(single, view, hypotheses)
            except ValueError:
                yield single, None

    def _measure(self, runs: np.ndarray, view: View, hypotheses: np.ndarray) -> Measurement:
        return measure_views(
            _subset(self.target, runs),
            _subset(view, runs),
            self.imaging.alpha_x_assumed,
            self.imaging.options,
            hypothesis_draws=hypotheses[runs],
        )


def _kernel_constants(imaging: SimulatedImaging, scene: Scene, target: View, runs: int) -> tuple:
    """What ``image_kernel.image_frame`` reads every frame that does not change: the camera
    (K, half the image size, sigma), the scene, the target view, the front end, and zero draws
    for a run without noise or wrong matches."""
    camera = imaging.camera
    half = np.array([camera.width / 2, camera.height / 2])
    points = np.ascontiguousarray(np.concatenate([scene.plane_points, scene.offplane_points]))
    target_px = np.ascontiguousarray(np.concatenate([target.plane_px, target.offplane_px], 1))
    target_visible = np.concatenate([target.plane_visible, target.offplane_visible], 1)
    front_end = (
        imaging.options.estimator == "planar",
        float(imaging.alpha_x_assumed),
        tuple(float(t) for t in imaging.options.kernel_thresholds()),
        EPIPOLE_REFINEMENT_ITERATIONS,
    )
    total = len(points)
    absent = (np.zeros((runs, total, 2)), np.zeros((runs, total)), np.zeros((runs, total, 2)))
    return (
        (camera.K, half, float(imaging.sigma_px)),
        (points, len(scene.plane_points)),
        (target_px, target_visible),
        front_end,
        absent,
    )


def _split(uniforms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(which match is wrong, where it lands) from (..., points, 3) uniforms."""
    return uniforms[..., 0], uniforms[..., 1:]


def _subset(view, index: np.ndarray):
    """The runs ``index`` of a batched View."""
    return type(view)(
        view.plane_px[index],
        view.offplane_px[index],
        view.plane_visible[index],
        view.offplane_visible[index],
    )

"""The closed loop on rendered camera images: ``homovis simulate --measurement rendered``.

Each frame renders the world (``homovis.images.rendering.default_world`` of the scene's plane) from
every run's camera pose, in grey, with mild blur and sensor noise from the run's own stream,
applies the settings' image faults (``homovis.images.faults``), and measures it against the
run's target image: by default through the tracking front end
(``homovis.images.tracking.PlaneTracker``, one per run: it detects on the first frame and
tracks after), or with ``front_end="detect"`` through ``homovis.images.pair.measure_images``
on every frame, the function ``homovis measure`` uses.  Images in, nothing else (no labels,
no true pose).  The target image is rendered once per run at the target pose, its features
detected once.  As with simulated images, a frame without a usable H keeps the previous
values with its status, and phi_t is held while the epipoles are not measured.

Through a calibrated lens (``lens``, ``homovis simulate --camera FILE``) each image is
rendered as the lens takes it (``render`` through ``Lens.distort_map``: each pixel shows what
the lens's ideal camera, square pixels f_x and its principal point, sees along its ray; the
blur and the sensor noise are the lens image's), faulted, and rectified (``Lens.rectify``,
what ``homovis measure --camera`` does to a real image) before the front end, which measures
centred on the principal point.  The
images kept for a recording (``images``, ``target_images``) are the rectified ones, what the
front end measured.

Each call also leaves the front end's cost per run (``costs_s``, wall time of the
measurement alone, rendering excluded) and, for the tracker, its per-frame record
(``front_end``: ``FRONT_END_SERIES``).  A re-detection the tracker ran in the background
(``TrackerOptions.adopt_after_s``) had that many camera periods on its worker: the frame
that adopts it is charged what it would wait on a robot, the detection's cost beyond those
periods (``background_charge_s``), not what it waited here, where frames are simulated faster
than they would arrive.
"""

from __future__ import annotations

import time

import numpy as np

from homovis.core.streams import FrameDraws, RunStreams
from homovis.images.calibration import Lens
from homovis.images.faults import Fault, faulty_image
from homovis.images.pair import Features, detect, measure_images
from homovis.images.rendering import default_world, render
from homovis.images.tracking import PlaneTracker, TrackerOptions, TrackRecord
from homovis.model.camera import Camera
from homovis.model.scene import Plane
from homovis.model.truth import camera_pose
from homovis.sim.frame_outputs import Outputs, PairOutputs

EPIPOLE_PURPOSE = "rendered_epipoles"  # the stream of the epipole fits' seeds
BLUR_SIGMA_PX = 0.5
NOISE_GREY_LEVELS = 1.0
# The tracker's per-frame record, as (K, R) series of a run: TrackRecord field -> series name.
FRONT_END_SERIES = {
    "state": "track_state",
    "cause": "redetect_cause",
    "tracked": "points_tracked",
    "replenished": "points_replenished",
    "inliers": "inliers",
    "offplane": "offplane_points",
    "residual_px": "residual_px",
    "redetections": "redetections",
    "adopted": "adopted_detection",
}


def background_charge_s(record: TrackRecord, adopt_frames: int, period_s: float) -> float:
    """What a frame adopting a background re-detection costs the control path on a robot,
    less what it waited for it here (module docstring).

    Parameters
    ----------
    record : TrackRecord
        The adopting frame's record (its ``detection_ms`` and ``waited_ms``).
    adopt_frames : int
        Frame periods the detection had (``PlaneTracker.adopt_frames``).
    period_s : float
        The camera period [s].

    Returns
    -------
    float
        The correction to the frame's measured cost [s].
    """
    late_s = max(0.0, record.detection_ms * 1e-3 - adopt_frames * period_s)
    return late_s - record.waited_ms * 1e-3


def epipole_draws(seed: int) -> FrameDraws:
    """The per-frame draws behind ``epipole_generator`` for a run with this noise seed (the
    stream a rendered run uses; ``homovis track --seed`` uses it too, so that a recorded run
    replays).

    Parameters
    ----------
    seed : int

    Returns
    -------
    FrameDraws
        ``next()`` gives (1, 1): the frame's draw for ``epipole_generator``.
    """
    return RunStreams((seed,)).frame_draws(EPIPOLE_PURPOSE, "uniform", (1,))


def epipole_generator(draw: np.ndarray) -> np.random.Generator:
    """The random generator of a frame's epipole fit (its RANSAC hypotheses) from its draw.

    Parameters
    ----------
    draw : numpy.ndarray
        (1,) a uniform draw in [0, 1).

    Returns
    -------
    numpy.random.Generator
    """
    return np.random.default_rng(int(draw[0] * 2**32))


class RenderedMeasurement:
    """Outputs measured on rendered images (module docstring), one run after the other; called
    with the axle poses (R, 3), it returns that frame's ``Outputs``.

    Parameters
    ----------
    camera : Camera
        The true camera.
    plane : Plane
        The scene plane (the rendered world is ``default_world(plane)``).
    alpha_x_assumed : float
        The focal length the front end assumes [px].
    streams : RunStreams
        The runs' random streams (sensor noise, epipole seeds).
    camera_offset : tuple of float
        The camera's (forward l_z, lateral l_x) from the axle [m].
    front_end : str
        ``track`` (``PlaneTracker``) or ``detect`` (``measure_images`` every frame).
    tracker : TrackerOptions, optional
        The tracker's options.
    faults : tuple of Fault
        Image faults (``homovis.images.faults``).
    period_s : float
        The control period, for the faults' times [s].
    lens : Lens, optional
        The calibrated lens the images are taken through (module docstring).
    """

    def __init__(
        self,
        camera: Camera,
        plane: Plane,
        alpha_x_assumed: float,
        streams: RunStreams,
        camera_offset: tuple[float, float] = (0.0, 0.0),
        front_end: str = "track",
        tracker: TrackerOptions | None = None,
        faults: tuple[Fault, ...] = (),
        period_s: float = 0.1,
        lens: Lens | None = None,
    ) -> None:
        self.camera, self.alpha_x, self.camera_offset = camera, alpha_x_assumed, camera_offset
        self.front_end, self.faults, self.period_s = front_end, faults, period_s
        self.lens = lens
        self._pinhole = camera if lens is None else lens.ideal_camera()
        self._through = None if lens is None else lens.distort_map
        self.principal_point = None if lens is None else lens.principal_point
        self.world = default_world(plane)
        shape = (camera.height, camera.width)
        targets = streams.once("rendered_target", "normal32", shape)
        self.target_images = [self._rectified(self._image(np.zeros(3), n)) for n in targets]
        self.targets: list[Features] = [detect(image) for image in self.target_images]
        self.trackers = [
            PlaneTracker(
                t, alpha_x_assumed, self.principal_point, options=tracker, period_s=period_s
            )
            for t in self.targets
        ]
        self._noise = streams.frame_draws("rendered_frames", "normal32", shape)
        self._hypotheses = streams.frame_draws(EPIPOLE_PURPOSE, "uniform", (1,))
        self._outputs = PairOutputs(len(streams.seeds))
        self._frame = 0
        self.costs_s = np.zeros(len(streams.seeds))
        self.front_end_record: dict[str, np.ndarray] = {}
        self.images: list[np.ndarray] = []  # the last frame's images, one per run
        self.images_frame = -1  # and their frame number

    def _image(self, pose: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """The camera's image from ``pose``: through the lens when there is one."""
        return render(
            self.world,
            self._pinhole,
            pose,
            BLUR_SIGMA_PX,
            NOISE_GREY_LEVELS,
            grayscale=True,
            noise_draws=noise,
            pixel_map=self._through,
        )

    def _rectified(self, image: np.ndarray) -> np.ndarray:
        """What the front end measures: the image rectified with the lens, if any."""
        return image if self.lens is None else self.lens.rectify(image)

    def _measured(self, run: int, image: np.ndarray, rng: np.random.Generator):
        """One run's frame through the chosen front end, its cost and its track record."""
        began = time.perf_counter()
        if self.front_end == "detect":
            found = measure_images(
                self.targets[run], image, self.alpha_x, self.principal_point, rng=rng
            )
            result, record = found, None
        else:
            tracked = self.trackers[run].measure(image, rng)
            result, record = tracked.measurement, tracked.track
        self.costs_s[run] = time.perf_counter() - began
        if record is not None:
            if record.adopted:
                frames = self.trackers[run].adopt_frames
                self.costs_s[run] += background_charge_s(record, frames, self.period_s)
            for name, series in FRONT_END_SERIES.items():
                self.front_end_record[series][run] = getattr(record, name)
        return result

    def skip_frames(self, count: int) -> None:
        """Draw ``count`` frames' noise without rendering or measuring them: the next call is
        frame ``count`` of the run, with the images the run had there.  Only the detection
        path measures each frame on its own; the tracker's frames depend on those before.

        Parameters
        ----------
        count : int
            Frames to pass over.

        Raises
        ------
        ValueError
            With the tracking front end, or after frames were measured.
        """
        if self.front_end == "track" or self._frame:
            raise ValueError("only a fresh detection-path source can start past frame 0")
        for _ in range(count):
            self._noise.next()
            self._hypotheses.next()
        self._frame = count

    def __call__(self, axle_pose: np.ndarray, frame: int | None = None) -> Outputs:
        poses = camera_pose(axle_pose, self.camera_offset)
        frame = self._frame if frame is None else frame
        self._frame = frame + 1
        noise, seeds = self._noise.next(), self._hypotheses.next()
        if self.front_end == "track":
            self.front_end_record = {
                name: np.zeros(len(poses), float if name == "residual_px" else int)
                for name in FRONT_END_SERIES.values()
            }
        results, self.images, self.images_frame = [], [], frame
        for run, pose in enumerate(poses):
            taken = faulty_image(self._image(pose, noise[run]), frame * self.period_s, self.faults)
            image = self._rectified(taken)
            self.images.append(image)
            results.append(self._measured(run, image, epipole_generator(seeds[run])))
        return self._outputs.update(results, [len(target.points) for target in self.targets])

"""The sampled closed loop of Fig. 2: image -> measurements -> trajectories -> (v, omega) -> robot.

``simulate`` runs a batch of runs that share the clock (one start pose each) and
returns their time series.  Each control period (default 0.1 s: a 10 frames/s
camera) the world is imaged, the controller computes (v, omega) from eqs. (9)-(10)
and the robot moves by the chosen world model with the command held (exact
zero-order hold).  A run whose command is not OK stops for that period and
continues from the next frame.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from homovis.controllers.interface import (
    Command,
    ControlContext,
    ControllerSettings,
    FrameRecord,
    no_desired,
    require_supported_vehicle,
)
from homovis.controllers.paper_law import STOPPING, Controller, Status
from homovis.controllers.registry import controller_names, controller_record, is_registered
from homovis.controllers.trajectories import TrajectoryOptions
from homovis.core.angles import wrap_angle
from homovis.core.streams import RunStreams, require_seeds
from homovis.core.validation import (
    InputError,
    require_bounds,
    require_choice,
    require_finite,
    require_in_range,
    require_offset,
)
from homovis.images.calibration import Lens
from homovis.images.faults import IMAGE_FAULTS, faults_from, yaw_jump_rad
from homovis.images.tracking import TrackerOptions
from homovis.model.camera import Camera
from homovis.model.scene import (
    DEFAULT_OFFPLANE_POINTS,
    DEFAULT_PLANE_DISTANCE_M,
    DEFAULT_PLANE_NORMAL_Z,
    DEFAULT_PLANE_POINTS,
    Plane,
    Scene,
    make_scene,
)
from homovis.model.vehicle import Vehicle
from homovis.model.world import WORLDS, step
from homovis.sim.frame_outputs import Outputs
from homovis.sim.observer import MeasurementFilter, require_observer_settings
from homovis.sim.samples import FrameSample
from homovis.sim.sources import ExactMeasurement, ImageMeasurement, SimulatedImaging
from homovis.vision.frame import DEFAULT_PARALLAX_FLOOR_PX, ESTIMATORS, FrontEndOptions

DEFAULT_PERIOD_S = 0.1  # 10 frames per second
# STOPS[code] is True for the statuses that come with (0, 0)
STOPS = np.isin(np.arange(max(Status) + 1), sorted(int(s) for s in STOPPING))
MEASUREMENTS = ("exact", "image", "rendered")
FRONT_ENDS = ("track", "detect")  # of rendered images
# What one run can be asked for in bounded time and memory (docs/reliability.md lists them):
# field -> (smallest, largest), in the field's unit.
BOUNDS: dict[str, tuple[float, float]] = {
    "sigma_px": (0.0, 100.0),  # beyond it no frame gives an H
    "duration_s": (1e-3, 1e5),
    "period_s": (1e-4, 10.0),
    "outlier_fraction": (0.0, 0.9),
    "parallax_floor_px": (0.0, 1e3),
    "seed": (0, 2**32 - 1),
    "scene_seed": (0, 2**32 - 1),
    "latency_frames": (0, 1000),
    "plane_points": (4, 10_000),
    "offplane_points": (4, 10_000),
    "frame_cost_s": (0.0, 10.0),
}
MAY_BE_NONE = ("frame_cost_s",)  # bounded fields that may also be None
MAX_FRAMES = 1_000_000  # duration_s / period_s: the time series of one run stay below 1 GB
MAX_START_M = 1000.0  # |x|, |z| of a start: the scene spans tens of metres
# A run has converged when it ends this close to the target.
CONVERGED_POSITION_M = 0.1
CONVERGED_ORIENTATION_DEG = 1.0


@dataclass(frozen=True)
class SimulationSettings:
    """Everything a closed-loop run depends on besides the start pose.

    Parameters
    ----------
    controller : ControllerSettings
        A registered controller's settings (default: the paper's published law).
    trajectory : TrajectoryOptions
        The Section IV-C trajectory options.
    world : str
        The kinematics the robot moves by: ``rigid`` (derived from the camera) or
        ``printed`` (eq. 4 as printed).
    camera_offset : tuple of float
        The camera's true (forward l_z, lateral l_x) position from the axle [m].
    measurement : str
        ``exact`` (no vision), ``image`` (simulated point matches) or ``rendered`` (rendered
        images through the image front end).
    sigma_px : float
        Pixel noise [px].
    seed : int
        Run i's noise seed is ``seed + i``.
    duration_s : float
        Run length [s].
    period_s : float
        Control period [s] (default 0.1 s: a 10 frames/s camera).
    estimator : str
        ``dlt``, ``planar`` or ``robust`` (``homovis.vision.frame.FrontEndOptions``).
    outlier_fraction : float
        Share of wrong matches [-], in [0, 0.9].
    parallax_floor_px : float
        Below this parallax phi comes from H's first column [px].
    latency_frames : int
        Frames between taking an image and applying its command.
    bad_frames : tuple of int
        Frames whose matches are all wrong (fault injection).
    front_end : str
        For rendered images: ``track`` (the tracking front end,
        ``homovis.images.tracking``) or ``detect`` (detection on every frame).
    tracker : TrackerOptions
        The tracking front end's options.
    faults : tuple
        ``(kind, start_s, duration_s)`` entries (``homovis.images.faults``): image faults of
        rendered images, and ``yaw_jump`` for any measurement.
    realtime : bool
        Run as a robot would (``simulate``): each run's front end takes ``frame_cost_s`` (or
        its measured cost) per frame, its command is applied ceil(cost / period) frames
        after the image was taken, and frames that arrive while it is busy are dropped.
    frame_cost_s : float or None
        The front end's cost per frame in real-time runs [s]; None: measured (wall time).
    target_tolerance : tuple of float or None
        (|h13| [px], |h33 - 1|) below which the robot stops after T2; None: never.
    camera : Camera
        The true camera.
    plane : Plane
        The scene plane.
    scene_seed : int
        The scene's seed.
    plane_points, offplane_points : int
        Scene points on and off the plane.
    observer : str
        ``none`` (the controller acts on each frame's measurement), ``ekf`` (on the extended
        Kalman filter's, ``homovis.sim.observer``) or ``ekf-depth`` (the filter's, in the units
        of the controller's assumed n_z / d).
    vehicle : Vehicle
        What the robot is (``homovis.model.vehicle``): a unicycle (default) or a car, which
        only controllers that declare it (``VEHICLES``) may drive.
    lens : Lens or None
        Rendered images only: the calibrated camera (``homovis.images.calibration.Lens``, read
        by ``--camera FILE``) the images are taken through; each frame is rendered by its
        pinhole, distorted by it, and rectified with it before the front end, which measures
        centred on its principal point.  ``camera`` is then the lens's rectified camera (set
        from the lens when left at its default).
    """

    controller: ControllerSettings = field(default_factory=Controller)
    trajectory: TrajectoryOptions = field(default_factory=TrajectoryOptions)
    world: str = "rigid"
    camera_offset: tuple[float, float] = (0.0, 0.0)  # (forward l_z, lateral l_x) [m], true
    measurement: str = "image"
    sigma_px: float = 0.0
    seed: int = 0
    duration_s: float = 100.0
    period_s: float = DEFAULT_PERIOD_S
    estimator: str = "dlt"
    outlier_fraction: float = 0.0
    parallax_floor_px: float = DEFAULT_PARALLAX_FLOOR_PX  # below it, phi from H's column 1
    latency_frames: int = 0  # frames between taking an image and applying its command
    bad_frames: tuple[int, ...] = ()  # frames whose matches are all wrong (fault injection)
    front_end: str = "track"  # rendered images: "track" or "detect"
    tracker: TrackerOptions = field(default_factory=TrackerOptions)
    faults: tuple = ()  # (kind, start_s, duration_s): homovis.images.faults
    realtime: bool = False  # commands applied after the front end's cost; busy frames dropped
    frame_cost_s: float | None = None  # the front end's cost in real time [s]; None: measured
    # (|h13| [px], |h33 - 1|) below which the robot stops after T2 (None: never)
    target_tolerance: tuple[float, float] | None = None
    camera: Camera = field(default_factory=Camera.from_focal_length)
    plane: Plane = field(default_factory=Plane)
    scene_seed: int = 0
    plane_points: int = DEFAULT_PLANE_POINTS
    offplane_points: int = DEFAULT_OFFPLANE_POINTS
    observer: str = "none"  # "ekf": the controller acts on the filter's estimate
    vehicle: Vehicle = field(default_factory=Vehicle)
    lens: Lens | None = None  # rendered images through a calibrated lens (--camera FILE)

    def __post_init__(self) -> None:
        self._check_lens()
        if not is_registered(self.controller):
            raise InputError(
                f"controller must be a registered controller's settings ({controller_names()}), "
                f"got {self.controller!r}"
            )
        require_choice("world", self.world, WORLDS)
        require_choice("measurement", self.measurement, MEASUREMENTS)
        require_choice("front_end", self.front_end, FRONT_ENDS)
        if not isinstance(self.realtime, bool):
            raise InputError(f"realtime must be True or False, got {self.realtime!r}")
        if self.realtime and self.latency_frames:
            raise InputError("latency_frames must be 0 with realtime (the cost sets the latency)")
        faults = faults_from(self.faults)
        if self.measurement != "rendered" and any(f.kind in IMAGE_FAULTS for f in faults):
            raise InputError(
                f"image faults {IMAGE_FAULTS} need measurement='rendered' (use bad_frames "
                "for simulated images)"
            )
        object.__setattr__(self, "faults", tuple((f.kind, f.start_s, f.duration_s) for f in faults))
        require_bounds(self, BOUNDS, optional=MAY_BE_NONE)
        offset = require_offset("camera_offset", self.camera_offset)
        object.__setattr__(self, "camera_offset", offset)  # a tuple of floats
        require_in_range("period_s", self.period_s, BOUNDS["period_s"][0], self.duration_s)
        if self.duration_s / self.period_s > MAX_FRAMES:
            raise InputError(
                f"duration_s / period_s gives {self.duration_s / self.period_s:.0f} frames, "
                f"more than {MAX_FRAMES}"
            )
        if self.target_tolerance is not None:
            tolerance = require_finite("target_tolerance", self.target_tolerance)
            if tolerance.shape != (2,) or not (tolerance > 0).all():
                raise InputError(
                    "target_tolerance must be None or two numbers > 0 (|h13| [px], |h33 - 1|), "
                    f"got {self.target_tolerance!r}"
                )
        self._check_parts()
        require_observer_settings(
            self.observer, self.world, self.camera_offset, self.latency_frames, self.realtime
        )

    def _check_parts(self) -> None:
        """The nested settings' types, the estimator and the injected bad frames."""
        nested = (("trajectory", TrajectoryOptions), ("camera", Camera), ("plane", Plane))
        for name, kind in (*nested, ("tracker", TrackerOptions), ("vehicle", Vehicle)):
            if not isinstance(getattr(self, name), kind):
                raise InputError(
                    f"{name} must be a {kind.__name__}, got {type(getattr(self, name)).__name__}"
                )
        if self.vehicle.kind == "car" and self.world != "rigid":
            raise InputError("a car moves by the rigid model: world must be 'rigid'")
        require_supported_vehicle(self.controller, self.vehicle)
        require_choice("estimator", self.estimator, ESTIMATORS)
        frames = self.bad_frames
        if not isinstance(frames, tuple) or not all(
            isinstance(k, (int, np.integer)) and not isinstance(k, bool) and k >= 0 for k in frames
        ):
            raise InputError(f"bad_frames must be a tuple of frame numbers >= 0, got {frames!r}")

    def scene(self) -> Scene:
        """The scene's 3-D points, drawn from ``scene_seed`` through the package's default camera
        whatever camera images them (a calibration sweep changes only the camera).

        Returns
        -------
        Scene
        """
        return make_scene(
            Camera.from_focal_length(),
            self.plane,
            self.plane_points,
            self.offplane_points,
            seed=self.scene_seed,
        )

    def control_context(self) -> ControlContext:
        """What the controller is told of these settings when it starts.

        Returns
        -------
        ControlContext
        """
        return ControlContext(
            self.period_s, self.trajectory, self.target_tolerance, self.camera_offset, self.vehicle
        )

    def _check_lens(self) -> None:
        """A lens needs rendered images, and the camera is its rectified camera."""
        if self.lens is None:
            return
        if not isinstance(self.lens, Lens):
            raise InputError(f"lens must be a Lens or None, got {self.lens!r}")
        if self.measurement != "rendered":
            raise InputError(
                f"lens (a calibration file) needs measurement='rendered', got {self.measurement!r}"
            )
        rectified = self.lens.rectified_camera()
        if self.camera == Camera.from_focal_length():
            object.__setattr__(self, "camera", rectified)
        elif self.camera != rectified:
            raise InputError(
                "camera and lens disagree: with a lens the camera is the lens's rectified camera "
                f"({rectified!r}), got {self.camera!r}"
            )

    def describe(self) -> dict:
        """The settings as plain data, for JSON and reports; the controller with its name.

        Returns
        -------
        dict
        """
        return {**asdict(self), "controller": controller_record(self.controller)}


@dataclass(frozen=True)
class SimulationResult:
    """Time series of a batch of R runs over K = steps + 1 frames; arrays have time first.

    Parameters
    ----------
    settings : SimulationSettings
        What the runs were run with.
    seeds : tuple of int
        Run i's noise seed.
    scene : Scene
        The 3-D points every run imaged.
    start_frame : numpy.ndarray
        (R,) the frame at which each run's trajectories started (-1: never).
    t : numpy.ndarray
        (K,) time [s].
    pose : numpy.ndarray
        (K, R, 3) x [m], z [m], phi [rad] of the axle.
    v, omega : numpy.ndarray
        (K, R) the command held over [t_k, t_k+1) [m/s], [rad/s].
    steer : numpy.ndarray
        (K, R) a car's steering angle as commanded [rad] (NaN for a unicycle).
    h13, h33 : numpy.ndarray
        (K, R) measured [px], [-].
    h13_d, h33_d : numpy.ndarray
        (K, R) desired (NaN for a controller that tracks none).
    phi_measured, phi_t_measured : numpy.ndarray
        (K, R) [rad].
    status : numpy.ndarray of int
        (K, R) ``Status`` codes.
    epipoles_reliable : numpy.ndarray of bool
        (K, R).
    fraction_in_view : numpy.ndarray
        (K, R) share of the scene points in the image.
    diagnostics : dict
        The controller's own per-frame records (``Command.diagnostics``), (K, R) each.
    front_end : dict
        The front end's per-frame record, (K, R) each: ``cost_ms`` (the measurement's wall
        time [ms], NaN where a real-time run dropped the frame) and, on rendered images with
        the tracker, ``homovis.sim.rendered_source.FRONT_END_SERIES`` (-1 where dropped).
    """

    settings: SimulationSettings
    seeds: tuple[int, ...]  # run i's noise seed
    scene: Scene  # the 3-D points every run imaged
    start_frame: np.ndarray  # (R,) frame at which each run's trajectories started (-1: never)
    t: np.ndarray  # (K,)
    pose: np.ndarray  # (K, R, 3): x [m], z [m], phi [rad]
    v: np.ndarray  # (K, R) [m/s], the command held over [t_k, t_k+1)
    omega: np.ndarray  # (K, R) [rad/s]
    steer: np.ndarray  # (K, R) a car's steering angle as commanded [rad]; NaN: a unicycle
    h13: np.ndarray  # measured
    h33: np.ndarray
    h13_d: np.ndarray
    h33_d: np.ndarray
    phi_measured: np.ndarray
    phi_t_measured: np.ndarray
    status: np.ndarray  # (K, R) Status codes
    epipoles_reliable: np.ndarray
    fraction_in_view: np.ndarray
    # the controller's own per-frame records (Command.diagnostics), (K, R) each
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)
    # the front end's per-frame record: cost [ms] and, for the tracker, its TrackRecord
    front_end: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def final_pose(self) -> np.ndarray:
        """(R, 3) the last pose of every run: x [m], z [m], phi [rad]."""
        return self.pose[-1]

    @property
    def final_position_error_m(self) -> np.ndarray:
        """(R,) distance of the last pose from the target [m]."""
        return np.hypot(self.pose[-1, :, 0], self.pose[-1, :, 1])

    @property
    def final_orientation_error_deg(self) -> np.ndarray:
        """(R,) |phi| at the end, wrapped to [0, 180] [deg] (a full turn is no error)."""
        return np.rad2deg(np.abs(wrap_angle(self.pose[-1, :, 2])))

    @property
    def converged(self) -> np.ndarray:
        """(R,) bool: within CONVERGED_POSITION_M and CONVERGED_ORIENTATION_DEG at the end."""
        return (self.final_position_error_m <= CONVERGED_POSITION_M) & (
            self.final_orientation_error_deg <= CONVERGED_ORIENTATION_DEG
        )

    @property
    def final_status(self) -> list[str]:
        """Each run's outcome.

        Returns
        -------
        list of str
            ``converged``, ``not_converged``, or the most frequent fault of a run that did not
            converge (a ``Status`` name in lower case).
        """
        names, converged = [], self.converged  # the property computes every run's at once
        for run in range(self.pose.shape[1]):
            faults = self.status[:, run][self.status[:, run] != Status.OK]
            if converged[run]:
                names.append("converged")
            elif faults.size:
                names.append(Status(int(np.bincount(faults).argmax())).name.lower())
            else:
                names.append("not_converged")
        return names

    def tracking_error(self) -> tuple[np.ndarray, np.ndarray]:
        """The largest tracking errors of each run.

        Returns
        -------
        h13 : numpy.ndarray
            (R,) max |h13 - h13_d| [px].
        h33 : numpy.ndarray
            (R,) max |h33 - h33_d| [-].
        """
        return np.abs(self.h13 - self.h13_d).max(0), np.abs(self.h33 - self.h33_d).max(0)


def simulate(
    starts: np.ndarray | tuple[float, float, float],
    settings: SimulationSettings | None = None,
    *,
    seeds: Sequence[int] | None = None,
    scene: Scene | None = None,
    progress: bool = False,
    on_frame: Callable[[FrameSample], None] | None = None,
) -> SimulationResult:
    """Run the sampled closed loop (Fig. 2) from each start pose.

    Run i draws its noise from its own seed, so it is the same run alone or in any batch.
    Each run's trajectories start at its first valid frame (until then it stands still with
    that frame's status); T1 and T2 count from there.

    Parameters
    ----------
    starts : array_like
        (3,) or (R, 3) start poses: x [m], z [m], phi [rad].
    settings : SimulationSettings, optional
        Default ``SimulationSettings()``.
    seeds : sequence of int, optional
        Run i's noise seed (default ``settings.seed + i``).
    scene : Scene, optional
        The 3-D points (default ``settings.scene()``).
    progress : bool
        Show a progress bar over the frames.
    on_frame : callable, optional
        Called with every frame's ``FrameSample`` once its command is set (e.g. a recorder,
        ``homovis.recording``); in real time, runs are simulated one after the other and it
        sees each run's frames in turn.

    Returns
    -------
    SimulationResult
    """
    if settings is None:
        settings = SimulationSettings()
    elif not isinstance(settings, SimulationSettings):
        raise InputError(
            "settings must be a SimulationSettings (hv.SimulationSettings(**fields), or "
            f"hv.load_settings(path) for a file), got {type(settings).__name__}"
        )
    pose = start_poses(starts)
    runs = pose.shape[0]
    seeds = require_seeds(
        range(settings.seed, settings.seed + runs) if seeds is None else seeds, runs
    )
    scene = scene or settings.scene()
    if not settings.realtime:
        return _run(pose, settings, seeds, scene, progress, on_frame)
    alone = [
        _run(pose[i : i + 1], settings, seeds[i : i + 1], scene, progress, on_frame)
        for i in range(runs)
    ]
    return _joined(alone, settings, seeds, scene)


def frames_given(
    starts: np.ndarray | tuple[float, float, float], settings: SimulationSettings
) -> list[FrameRecord]:
    """What the controller's step was given on every frame of a simulation, in order (frames
    whose command was held are left out): replayed through a fresh controller they give the
    run's commands again, so another implementation of a step can be compared on them.

    Parameters
    ----------
    starts : array_like
        (3,) or (R, 3) start poses: x [m], z [m], phi [rad].
    settings : SimulationSettings
        The run's settings (its seeds are ``settings.seed + i``).

    Returns
    -------
    list of FrameRecord
        One per frame the controller stepped on, every run of the batch in each.
    """
    frames: list[FrameRecord] = []
    simulate(
        starts,
        settings,
        on_frame=lambda sample: frames.extend([] if sample.given is None else [sample.given]),
    )
    return frames


def _run(
    pose: np.ndarray,
    settings: SimulationSettings,
    seeds: tuple[int, ...],
    scene: Scene,
    progress: bool,
    on_frame: Callable[[FrameSample], None] | None = None,
) -> SimulationResult:
    """The loop of ``simulate`` for a batch (one run in real time: its own schedule)."""
    runs = pose.shape[0]
    measure = measurement_source(settings, scene, seeds)
    steps = int(round(settings.duration_s / settings.period_s))
    dt = settings.duration_s / steps
    control = ControlStep(settings, runs, dt)
    pipeline = (_RealTime if settings.realtime else _Latency)(measure, settings, dt)
    recorder = _Recorder(steps, runs)
    faults = faults_from(settings.faults)
    for k in tqdm(range(steps + 1), desc="closed loop", disable=not progress):
        recorder.poses[k] = pose
        arrived = pipeline.tick(k, pose)
        recorder.front_end(k, pipeline)
        seen = None
        if arrived is None:  # real time, the front end busy: the last command is held
            recorder.hold(k)
        else:
            seen, processed = arrived
            command, applied = control(seen, processed, recorder.poses[max(processed, 0)])
            recorder.write(k, seen, command, applied)
        if on_frame is not None:
            given = None if seen is None else control.given
            on_frame(recorder.sample(k, dt, seen, _images_of(measure, k), given))
        if k < steps:
            v, omega = recorder.series["v"][k], recorder.series["omega"][k]
            pose = step(settings.world, pose, v, omega, dt)
            pose[:, 2] += yaw_jump_rad(k * dt, dt, faults)
    return recorder.result(settings, seeds, scene, control.start_frame, dt)


def _images_of(measure, frame: int) -> dict:
    """The images a rendered source took at this frame, and on frame 0 its target images
    (nothing for other sources, and for a frame a real-time run dropped)."""
    if getattr(measure, "images_frame", None) != frame:
        return {}
    targets = tuple(measure.target_images) if frame == 0 else None
    return {"images": tuple(measure.images), "target_images": targets}


class _Latency:
    """The front end of the ordinary loop: every frame measured when taken, the frame taken
    ``latency_frames`` periods ago processed now."""

    def __init__(self, measure, settings: SimulationSettings, dt: float) -> None:
        self.measure, self.latency = measure, settings.latency_frames
        self.frames: list = []
        self.cost_s = np.zeros(0)

    def tick(self, k: int, pose: np.ndarray) -> tuple[Outputs, int]:
        self.cost_s, outputs = _timed(self.measure, pose, k)
        self.frames.append(outputs)
        processed = k - self.latency
        seen = self.frames[max(processed, 0)]
        if processed >= 0:
            self.frames[processed] = None  # processed: keep only the frames still in the pipeline
        return seen, processed


class _RealTime:
    """One run's front end in real time: it takes a frame when it is free, its result is due
    max(1, ceil(cost / period)) frames later, and the frames in between are dropped."""

    def __init__(self, measure, settings: SimulationSettings, dt: float) -> None:
        self.measure, self.fixed_cost, self.dt = measure, settings.frame_cost_s, dt
        self.pending: tuple[Outputs, int] | None = None
        self.due = 0
        self.cost_s = np.zeros(0)

    def tick(self, k: int, pose: np.ndarray) -> tuple[Outputs, int] | None:
        arrived = self.pending if k == self.due and k > 0 else None
        self.cost_s = np.zeros(0)  # nothing measured on a dropped frame
        if k == self.due:
            measured, outputs = _timed(self.measure, pose, k)
            self.cost_s = measured if self.fixed_cost is None else np.full(1, self.fixed_cost)
            periods = int(np.ceil(float(self.cost_s[0]) / self.dt - 1e-9))
            self.pending, self.due = (outputs, k), k + max(1, periods)
        if k == 0:  # nothing processed yet: the first frame's values, no command
            return self.pending[0], -1  # type: ignore[index]
        return arrived


def _timed(measure, pose: np.ndarray, frame: int) -> tuple[np.ndarray, Outputs]:
    """A source's outputs for this frame and its front end's cost per run [s]: the source's
    own (``costs_s``: the measurement without the rendering) or the call's wall time."""
    began = time.perf_counter()
    outputs = measure(pose, frame)
    spent = time.perf_counter() - began
    costs = getattr(measure, "costs_s", None)
    return (np.full(len(pose), spent) if costs is None else costs.copy()), outputs


class _Recorder:
    """The time series of a batch, written frame by frame."""

    def __init__(self, steps: int, runs: int) -> None:
        self.series = {name: np.zeros((steps + 1, runs)) for name in SERIES}
        self.poses = np.zeros((steps + 1, runs, 3))
        self.diagnostics: dict[str, np.ndarray] = {}
        self.front_end_series: dict[str, np.ndarray] = {}
        self.shape = (steps + 1, runs)

    def write(self, k: int, seen: Outputs, command: Command, applied: tuple) -> None:
        v, omega, status, desired, steer = applied
        for name, value in command.diagnostics.items():
            self.diagnostics.setdefault(name, np.zeros(self.shape, np.asarray(value).dtype))
            self.diagnostics[name][k] = value
        values: tuple[Any, ...] = (v, omega, steer, seen.h13, seen.h33, *desired)
        values += (seen.phi, seen.phi_t)
        values += (status, seen.epipoles_reliable, seen.fraction_in_view)
        for name, value in zip(SERIES, values, strict=True):
            self.series[name][k] = value

    def sample(
        self, k: int, dt: float, seen: Outputs | None, images: dict, given: FrameRecord | None
    ) -> FrameSample:
        """Frame k as written: its pose, the command set, what it was computed from (the
        outputs, and the record the controller was given), and the images of a rendered run
        (``_images_of``)."""
        series = {name: self.series[name][k].copy() for name in ("v", "omega", "h13_d", "h33_d")}
        status = self.series["status"][k].astype(int)
        taken = {"images": None, **images}
        return FrameSample(
            k,
            k * dt,
            self.poses[k].copy(),
            status=status,
            outputs=seen,
            given=given,
            **series,
            **taken,
        )

    def hold(self, k: int) -> None:
        for table in (self.series, self.diagnostics):
            for values in table.values():
                values[k] = values[k - 1]

    def front_end(self, k: int, pipeline) -> None:
        """The front end's cost [ms] and the tracker's record of the frame taken at k (NaN,
        or -1 for counts, where it was dropped)."""
        record = {"cost_ms": pipeline.cost_s * 1e3} if len(pipeline.cost_s) else {}
        source = getattr(pipeline.measure, "front_end_record", {})
        if len(pipeline.cost_s):
            record.update(source)
        for name in ("cost_ms", *source):
            if name not in self.front_end_series:
                dtype = float if name in ("cost_ms", "residual_px") else int
                self.front_end_series[name] = np.full(
                    self.shape, np.nan if dtype is float else -1, dtype
                )
            if name in record:
                self.front_end_series[name][k] = record[name]

    def result(self, settings, seeds, scene, start_frame, dt: float) -> SimulationResult:
        series = dict(self.series)
        series["status"] = series["status"].astype(int)
        series["epipoles_reliable"] = series["epipoles_reliable"].astype(bool)
        times = np.arange(self.shape[0]) * dt
        return SimulationResult(
            settings,
            seeds,
            scene,
            start_frame,
            times,
            self.poses,
            **series,
            diagnostics=self.diagnostics,
            front_end=self.front_end_series,
        )


def _joined(
    parts: list[SimulationResult], settings: SimulationSettings, seeds: tuple, scene: Scene
) -> SimulationResult:
    """Runs simulated one by one as one batch (their series side by side)."""
    first = parts[0]

    def side_by_side(name: str, table: str | None = None) -> np.ndarray:
        pick = (
            (lambda r: getattr(r, name)) if table is None else (lambda r: getattr(r, table)[name])
        )
        return np.concatenate([pick(r) for r in parts], axis=1)

    series = {name: side_by_side(name) for name in SERIES}
    return SimulationResult(
        settings,
        seeds,
        scene,
        np.concatenate([r.start_frame for r in parts]),
        first.t,
        side_by_side("pose"),
        **series,
        diagnostics={name: side_by_side(name, "diagnostics") for name in first.diagnostics},
        front_end={name: side_by_side(name, "front_end") for name in first.front_end},
    )


class ControlStep:
    """The controller's side of the loop for a batch of runs: a processed frame's outputs in,
    the command and what is applied out. A run's trajectories start at its first valid frame
    (its time counts from there); before it, and on a frame with a stopping status, the
    applied command is (0, 0).

    Parameters
    ----------
    settings : SimulationSettings
        Its controller and control context.
    runs : int
    period_s : float
        Time between frames [s].
    """

    def __init__(self, settings: SimulationSettings, runs: int, period_s: float) -> None:
        self.controller = settings.controller.start(runs, settings.control_context())
        self.period_s = period_s
        self.start_frame = np.full(runs, -1)
        self.vehicle = settings.vehicle
        self.observer = _observer(settings, runs, period_s)
        self._applied = (np.zeros(runs), np.zeros(runs))  # (v, omega) over the last period
        self.given: FrameRecord | None = None  # what the last step was given

    def __call__(
        self, seen: Outputs, processed: int, true_pose: np.ndarray | None
    ) -> tuple[Command, tuple]:
        """One processed frame.

        Parameters
        ----------
        seen : Outputs
            The frame's measurements.
        processed : int
            Its frame number (-1: nothing processed yet).
        true_pose : numpy.ndarray or None
            (R, 3) the pose it was taken at; None off simulation (only oracles read it).

        Returns
        -------
        command : Command
            What the controller returned.
        applied : tuple
            (v [m/s], omega [rad/s], status, (h13_d, h33_d), steer [rad]), each (R,), as
            applied (a car's omega is v tan(steer) / wheelbase).
        """
        if self.observer is not None:
            seen = self.observer.step(seen, *self._applied)
        valid = ~STOPS[seen.status] & (processed >= 0)
        self.start_frame = np.where((self.start_frame < 0) & valid, processed, self.start_frame)
        t = np.where(self.start_frame >= 0, (processed - self.start_frame) * self.period_s, -1.0)
        record = self.given = _frame_record(seen, processed, t, self.period_s, true_pose)
        command = self.controller.step(record)
        applied = _applied(command, record, self.vehicle)
        self._applied = applied[:2]
        if self.observer is not None:
            command = replace(
                command, diagnostics={**command.diagnostics, **self.observer.diagnostics()}
            )
        return command, applied


def assumed_inverse_depth(controller: ControllerSettings) -> float:
    """The n_z / d a controller assumes (the scene's default for one that assumes none).

    Parameters
    ----------
    controller : ControllerSettings

    Returns
    -------
    float
        [1/m].
    """
    n_z = getattr(controller, "n_z", DEFAULT_PLANE_NORMAL_Z)
    return n_z / getattr(controller, "d", DEFAULT_PLANE_DISTANCE_M)


def _observer(settings: SimulationSettings, runs: int, period_s: float):
    """The settings' filter (None without one), told the controller's alpha_x and n_z / d."""
    if settings.observer == "none":
        return None
    c_s = assumed_inverse_depth(settings.controller)
    rescale = settings.observer == "ekf-depth"
    return MeasurementFilter(runs, settings.controller.alpha_x, c_s, period_s, rescale=rescale)


def _frame_record(
    seen: Outputs, frame: int, t: np.ndarray, period_s: float, true_pose: np.ndarray | None
) -> FrameRecord:
    """What the controller is given: the frame's measurements, its time, the true pose."""
    measured = {name: getattr(seen, name) for name in FRAME_FIELDS}
    pose = None if true_pose is None else true_pose.copy()
    return FrameRecord(max(frame, 0), t, period_s, **measured, true_pose=pose)


# The measurement fields a frame record carries (all of Outputs but the fraction in view and
# the residual, which only the observer reads).
FRAME_FIELDS = tuple(
    f.name for f in fields(Outputs) if f.name not in ("fraction_in_view", "plane_rms_px")
)


def _applied(command: Command, frame: FrameRecord, vehicle: Vehicle) -> tuple:
    """(v, omega, status, (h13_d, h33_d), steer) as applied: a run that has not started or
    whose frame has a stopping status gets (0, 0) and the frame's status; otherwise the
    command's status if it is not OK (then its command is (0, 0)), else the frame's (e.g.
    PHI_T_HELD).  A car turns at v tan(steer) / wheelbase, its steering held within its
    limit; a unicycle's steer is NaN."""
    blocked = STOPS[frame.status] | ~frame.started
    status = np.where(command.status != Status.OK, command.status, frame.status)
    status = np.where(blocked, frame.status, status)
    v = np.where(blocked, 0.0, command.v)
    runs = len(frame.h13)
    if vehicle.turns_in_place:
        omega, steer = np.where(blocked, 0.0, command.omega), np.full(runs, np.nan)
    elif command.steer is None:
        raise TypeError("a controller that drives a car must return Command.steer")
    else:
        steer = np.where(blocked, 0.0, command.steer)
        omega = vehicle.turn_rate(v, steer)
    desired = command.desired or no_desired(runs)
    return v, omega, status, (desired["h13_d"], desired["h33_d"]), steer


SERIES = (
    "v",
    "omega",
    "steer",
    "h13",
    "h33",
    "h13_d",
    "h33_d",
    "phi_measured",
    "phi_t_measured",
    "status",
    "epipoles_reliable",
    "fraction_in_view",
)


def start_poses(starts: np.ndarray | tuple[float, float, float]) -> np.ndarray:
    """Start poses as an (R, 3) float array, validated as ``simulate`` does.

    Parameters
    ----------
    starts : array_like
        (3,) or (R, 3): x [m], z [m], phi [rad].

    Returns
    -------
    numpy.ndarray
        (R, 3).

    Raises
    ------
    InputError
        For a non-finite pose, a wrong shape, or a start farther than ``MAX_START_M``.
    """
    array = require_finite("starts", starts)
    if array.shape[-1:] != (3,) or array.ndim > 2:
        raise InputError(
            f"starts must have shape (3,) or (runs, 3) = (x, z, phi), got {array.shape}"
        )
    if np.abs(array[..., :2]).max() > MAX_START_M:
        raise InputError(
            f"starts must lie within {MAX_START_M:g} m of the target in x and z, got "
            f"{np.abs(array[..., :2]).max():.4g} m"
        )
    return np.atleast_2d(array).astype(float)


def measurement_source(settings: SimulationSettings, scene: Scene, seeds: tuple[int, ...]):
    """The measurement of the settings, as the loop calls it: exact, or images with every
    run's own streams.

    Parameters
    ----------
    settings : SimulationSettings
    scene : Scene
        The 3-D points the runs image.
    seeds : tuple of int
        One noise seed per run.

    Returns
    -------
    callable
        Called with the axle poses (R, 3) [m, m, rad] and the frame number, it returns that
        frame's ``Outputs`` (``homovis.sim.frame_outputs``).
    """
    if settings.measurement == "exact":
        return ExactMeasurement(settings.camera, scene.plane, settings.camera_offset)
    if settings.measurement == "rendered":
        from homovis.sim.rendered_source import RenderedMeasurement

        return RenderedMeasurement(
            settings.camera,
            scene.plane,
            settings.controller.alpha_x,
            RunStreams(seeds),
            settings.camera_offset,
            settings.front_end,
            settings.tracker,
            faults_from(settings.faults),
            settings.period_s,
            settings.lens,
        )
    imaging = SimulatedImaging(
        settings.camera,
        settings.controller.alpha_x,  # the focal length the controller assumes
        settings.sigma_px,
        settings.outlier_fraction,
        settings.bad_frames,
        settings.camera_offset,
        FrontEndOptions(settings.estimator, parallax_floor_px=settings.parallax_floor_px),
    )
    return ImageMeasurement(imaging, scene, RunStreams(seeds))

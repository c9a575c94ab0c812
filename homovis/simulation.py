"""The sampled closed loop of Fig. 2: image -> measurements -> trajectories -> (v, omega) -> robot.

``simulate`` runs a batch of runs that share the clock (one start pose each) and
returns their time series.  Each control period (default 0.1 s: a 10 frames/s
camera) the world is imaged, the controller computes (v, omega) from eqs. (9)-(10)
and the robot moves by the chosen world model with the command held (exact
zero-order hold).  A run whose command is not OK stops for that period and
continues from the next frame.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from tqdm.auto import tqdm

from homovis.camera import Camera
from homovis.controller import STOPPING, Controller, Status
from homovis.desired_trajectories import Desired, DesiredTrajectories, TrajectoryOptions
from homovis.measurements import ExactMeasurement, ImageMeasurement
from homovis.scene import DEFAULT_OFFPLANE_POINTS, DEFAULT_PLANE_POINTS, Plane, Scene, make_scene
from homovis.validation import (
    require_count,
    require_finite,
    require_in_range,
    require_nonnegative,
    require_positive,
)
from homovis.vision import DEFAULT_PARALLAX_FLOOR_PX
from homovis.world import WORLDS, step

DEFAULT_PERIOD_S = 0.1  # 10 frames per second
STOPPING_CODES = np.array(sorted(int(s) for s in STOPPING))
MEASUREMENTS = ("exact", "image")
# A run has converged when it ends this close to the target.
CONVERGED_POSITION_M = 0.1
CONVERGED_ORIENTATION_DEG = 1.0


@dataclass(frozen=True)
class SimulationSettings:
    """Everything a closed-loop run depends on besides the start pose."""

    controller: Controller = field(default_factory=Controller)
    trajectory: TrajectoryOptions = field(default_factory=TrajectoryOptions)
    world: str = "rigid"
    measurement: str = "image"
    sigma_px: float = 0.0
    seed: int = 0
    duration_s: float = 100.0
    period_s: float = DEFAULT_PERIOD_S
    estimator: str = "dlt"
    outlier_fraction: float = 0.0
    parallax_floor_px: float = DEFAULT_PARALLAX_FLOOR_PX  # below it, phi from trace(H)
    latency_frames: int = 0  # frames between taking an image and applying its command
    bad_frames: tuple[int, ...] = ()  # frames whose matches are all wrong (fault injection)
    # (|h13| [px], |h33 - 1|) below which the robot stops after T2 (None: never)
    target_tolerance: tuple[float, float] | None = None
    camera: Camera = field(default_factory=Camera.from_focal_length)
    plane: Plane = field(default_factory=Plane)
    scene_seed: int = 0
    plane_points: int = DEFAULT_PLANE_POINTS
    offplane_points: int = DEFAULT_OFFPLANE_POINTS

    def __post_init__(self) -> None:
        if self.world not in WORLDS:
            raise ValueError(f"world must be one of {WORLDS}, got {self.world!r}")
        if self.measurement not in MEASUREMENTS:
            raise ValueError(f"measurement must be one of {MEASUREMENTS}, got {self.measurement!r}")
        require_nonnegative("sigma_px", self.sigma_px)
        require_positive("duration_s", self.duration_s)
        require_in_range("period_s", self.period_s, 1e-4, self.duration_s)
        require_in_range("outlier_fraction", self.outlier_fraction, 0.0, 0.9)
        require_nonnegative("parallax_floor_px", self.parallax_floor_px)
        require_count("latency_frames", self.latency_frames, 0)
        require_count("plane_points", self.plane_points, 4)
        require_count("offplane_points", self.offplane_points, 4)
        if self.target_tolerance is not None:
            for name, value in zip(("h13", "h33"), self.target_tolerance, strict=True):
                require_positive(f"target_tolerance ({name})", value)

    def describe(self) -> dict:
        """The settings as plain data (for JSON and reports)."""
        return asdict(self)


@dataclass(frozen=True)
class SimulationResult:
    """Time series of a batch of runs: arrays are (steps + 1, runs, ...) with time first."""

    settings: SimulationSettings
    t: np.ndarray  # (K,)
    pose: np.ndarray  # (K, R, 3): x [m], z [m], phi [rad]
    v: np.ndarray  # (K, R) [m/s], the command held over [t_k, t_k+1)
    omega: np.ndarray  # (K, R) [rad/s]
    h13: np.ndarray  # measured
    h33: np.ndarray
    h13_d: np.ndarray
    h33_d: np.ndarray
    phi_measured: np.ndarray
    phi_t_measured: np.ndarray
    status: np.ndarray  # (K, R) Status codes
    epipoles_reliable: np.ndarray
    fraction_in_view: np.ndarray

    @property
    def final_pose(self) -> np.ndarray:
        return self.pose[-1]

    @property
    def final_position_error_m(self) -> np.ndarray:
        return np.hypot(self.pose[-1, :, 0], self.pose[-1, :, 1])

    @property
    def final_orientation_error_deg(self) -> np.ndarray:
        return np.rad2deg(np.abs(self.pose[-1, :, 2]))

    @property
    def converged(self) -> np.ndarray:
        return (self.final_position_error_m <= CONVERGED_POSITION_M) & (
            self.final_orientation_error_deg <= CONVERGED_ORIENTATION_DEG
        )

    @property
    def final_status(self) -> list[str]:
        """'converged', 'not_converged', or the most frequent fault of a run that did not."""
        names = []
        for run in range(self.pose.shape[1]):
            faults = self.status[:, run][self.status[:, run] != Status.OK]
            if self.converged[run]:
                names.append("converged")
            elif faults.size:
                names.append(Status(np.bincount(faults).argmax()).name.lower())
            else:
                names.append("not_converged")
        return names

    def tracking_error(self) -> tuple[np.ndarray, np.ndarray]:
        """Largest |h13 - h13_d| [px] and |h33 - h33_d| per run."""
        return np.abs(self.h13 - self.h13_d).max(0), np.abs(self.h33 - self.h33_d).max(0)


def _hold(seen) -> Desired:
    """Before the first frame is processed: the robot waits, with nothing to track."""
    zeros = np.zeros_like(seen.h13)
    return Desired(seen.h13, seen.h33, zeros, zeros, 0)


def simulate(
    starts: np.ndarray | tuple[float, float, float],
    settings: SimulationSettings | None = None,
    scene: Scene | None = None,
    progress: bool = False,
) -> SimulationResult:
    """Run the closed loop from each start pose (x [m], z [m], phi [rad]); shape (3,) or (R, 3)."""
    settings = settings or SimulationSettings()
    starts = require_finite("starts", starts)
    if starts.shape[-1:] != (3,) or starts.ndim > 2:
        raise ValueError(
            f"starts must have shape (3,) or (runs, 3) = (x, z, phi), got {starts.shape}"
        )
    pose = np.atleast_2d(starts).astype(float)
    runs = pose.shape[0]
    camera, controller = settings.camera, settings.controller
    scene = scene or make_scene(
        camera,
        settings.plane,
        settings.plane_points,
        settings.offplane_points,
        seed=settings.scene_seed,
    )
    if settings.measurement == "exact":
        measure = ExactMeasurement(camera, scene.plane)
    else:
        measure = ImageMeasurement(
            camera,
            scene,
            runs,
            controller.alpha_x,
            settings.sigma_px,
            np.random.default_rng(settings.seed),
            settings.estimator,
            settings.outlier_fraction,
            settings.parallax_floor_px,
            settings.bad_frames,
        )
    desired = DesiredTrajectories(settings.trajectory, controller.alpha_x)
    steps = int(round(settings.duration_s / settings.period_s))
    dt = settings.duration_s / steps
    names = (
        "v",
        "omega",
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
    series = {name: np.zeros((steps + 1, runs)) for name in names}
    poses = np.zeros((steps + 1, runs, 3))
    latency = settings.latency_frames
    frames: list = []
    for k in tqdm(range(steps + 1), desc="closed loop", disable=not progress):
        poses[k] = pose
        frames.append(measure(pose))
        # The frame taken ``latency`` periods ago is the one processed now; the trajectories
        # run on the frames' own clock, so the first processed frame is the t = 0 image.
        waiting = k < latency
        seen = frames[0] if waiting else frames[k - latency]
        t = 0.0 if waiting else (k - latency) * dt
        if waiting:
            goal = _hold(seen)
        else:
            goal = desired.update(t, seen.h13, seen.h33, seen.phi_t, dt if k > latency else 0.0)
        nu13, nu33 = controller.auxiliary_inputs(
            seen.h13, seen.h33, goal.h13, goal.h33, goal.h13_dot, goal.h33_dot
        )
        v, omega, status = controller.command(seen.h13, seen.h33, seen.phi, nu13, nu33)
        if settings.target_tolerance is not None and goal.phase == 3:
            h13_tolerance, h33_tolerance = settings.target_tolerance
            reached = (np.abs(seen.h13) < h13_tolerance) & (np.abs(seen.h33 - 1.0) < h33_tolerance)
            seen_status = np.where(reached, Status.TARGET_REACHED, seen.status)
        else:
            seen_status = seen.status
        blocked = np.isin(seen_status, STOPPING_CODES) | waiting
        status = np.where(blocked, seen_status, np.where(status != Status.OK, status, seen_status))
        v, omega = np.where(blocked, 0.0, v), np.where(blocked, 0.0, omega)
        values = (
            v,
            omega,
            seen.h13,
            seen.h33,
            goal.h13,
            goal.h33,
            seen.phi,
            seen.phi_t,
            status,
            seen.epipoles_reliable,
            seen.fraction_in_view,
        )
        for name, value in zip(names, values, strict=True):
            series[name][k] = value
        if k < steps:
            pose = step(settings.world, pose, v, omega, dt)
        if len(frames) > latency:
            frames[k - latency] = None  # processed: keep only the frames still in the pipeline
    series["status"] = series["status"].astype(int)
    series["epipoles_reliable"] = series["epipoles_reliable"].astype(bool)
    return SimulationResult(settings, np.arange(steps + 1) * dt, poses, **series)

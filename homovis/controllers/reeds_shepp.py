"""The car's pose oracle ``reeds-shepp``: the shortest path of a car, driven on the true pose.

Reeds and Shepp (1990) showed that the shortest path of a car that drives forwards and in
reverse on arcs of radius at least R is one of 48 words of at most five segments (arcs of
radius R and straight lines, at most two cusps).  The planner is ``rsplan`` (PyPI, pure
Python, MIT), called with no length tolerance so that it returns the shortest word and not
a longer one with fewer segments; ``tests/controllers/test_reeds_shepp.py`` checks it on
closed-form cases (a straight segment, single arcs, mirror-image and reversed starts) and
that every path it returns, driven by homovis's own exact kinematics, ends at the goal.

Frames (``homovis.recording.ros_frames`` uses the same map): rsplan's (X, Y, yaw) are
homovis's (z, -x, phi), so X' = v cos(yaw) and Y' = v sin(yaw) are the rigid model's
z' = v cos(phi) and x' = -v sin(phi); a ``left`` arc turns yaw, hence phi, up: curvature
+1/R, steering +delta_max, whichever the direction.

The oracle plans from the true pose at a run's first valid frame and drives the segments at
``v_max`` (the last frame of a segment shortened so that it ends on the segment's end).  Each
frame it compares the true pose with the plan's; more than ``replan_m`` or ``replan_rad``
apart (never, in an exact simulation, where arcs are integrated exactly), it plans again
from where the car is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from rsplan import planner

from homovis.controllers.interface import (
    Command,
    ControlContext,
    FrameRecord,
    no_desired,
    require_supported_vehicle,
)
from homovis.core.validation import InputError, require_bounds
from homovis.generated.statuses import Status
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX
from homovis.model.world import step as world_step

TURN_SIGN = {"left": 1.0, "right": -1.0, "straight": 0.0}
MIN_SEGMENT_M = 1e-9  # segments shorter than this are left out


@dataclass(frozen=True)
class Segments:
    """A path as segments driven one after the other.

    Parameters
    ----------
    direction : numpy.ndarray
        (S,) +1 forwards, -1 in reverse.
    turn : numpy.ndarray
        (S,) +1 left arc, -1 right arc, 0 straight.
    length_m : numpy.ndarray
        (S,) each segment's length along the path [m], > 0.
    """

    direction: np.ndarray
    turn: np.ndarray
    length_m: np.ndarray

    @property
    def total_length_m(self) -> float:
        """The path's length [m]."""
        return float(self.length_m.sum())

    @property
    def cusps(self) -> int:
        """Its direction changes."""
        return int(np.count_nonzero(np.diff(self.direction)))


def shortest_path(start: np.ndarray, radius_m: float) -> Segments:
    """The Reeds-Shepp shortest path from ``start`` to the goal (the origin, heading 0).

    Parameters
    ----------
    start : numpy.ndarray
        (3,) x [m], z [m], phi [rad] of the rear axle.
    radius_m : float
        The car's smallest turning radius [m].

    Returns
    -------
    Segments
    """
    x, z, phi = (float(value) for value in start)
    path = planner.path((z, -x, phi), (0.0, 0.0, 0.0), radius_m, 0.0, 0.1, length_tolerance=0.0)
    kept = [s for s in path.segments if abs(s.length) > MIN_SEGMENT_M]
    return Segments(
        np.array([float(s.direction) for s in kept]),
        np.array([TURN_SIGN[s.type] for s in kept]),
        np.array([abs(float(s.length)) for s in kept]),
    )


def drive(start: np.ndarray, segments: Segments, radius_m: float) -> np.ndarray:
    """The pose at the end of ``segments`` driven from ``start`` by the world's exact arcs.

    Parameters
    ----------
    start : numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    segments : Segments
    radius_m : float
        The arcs' radius [m].

    Returns
    -------
    numpy.ndarray
        (3,) the end pose.
    """
    pose = np.asarray(start, float)
    for direction, turn, length in zip(
        segments.direction, segments.turn, segments.length_m, strict=True
    ):
        pose = world_step(
            "rigid", pose, direction * length, direction * turn * length / radius_m, 1
        )
    return pose


@dataclass(frozen=True)
class ReedsSheppOracle:
    """The car's pose oracle (module docstring).

    Parameters
    ----------
    alpha_x : float
        The focal length the image front end measures with [px] (the oracle reads none of
        it).
    v_max : float
        Its speed along the path [m/s].
    replan_m, replan_rad : float
        How far the true pose may be from the plan's before it plans again [m], [rad].
    default_duration_s : float
        Run length unless told [s].
    """

    alpha_x: float = DEFAULT_ALPHA_X_PX
    v_max: float = 0.5  # [m/s]
    replan_m: float = 1e-3
    replan_rad: float = math.radians(0.05)
    default_duration_s: float = 300.0

    VEHICLES: ClassVar[tuple[str, ...]] = ("car",)
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "alpha_x": ALPHA_X_BOUND_PX,
        "v_max": (1e-6, 100.0),
        "replan_m": (1e-9, 1e3),
        "replan_rad": (1e-9, math.pi),
        "default_duration_s": (1e-3, 1e5),
    }

    def __post_init__(self) -> None:
        require_bounds(self, self.BOUNDS)

    @property
    def name(self) -> str:
        """The registry name."""
        return "reeds-shepp"

    @property
    def n_z_over_d(self) -> None:
        """It assumes no plane (it reads the true pose)."""
        return None

    def start(self, runs: int, context: ControlContext) -> ReedsSheppDriving:
        """The oracle's state for a batch of runs (the controller contract).

        Parameters
        ----------
        runs : int
        context : ControlContext
            Its vehicle (a car) and the control period.

        Returns
        -------
        ReedsSheppDriving
        """
        require_supported_vehicle(self, context.vehicle)
        return ReedsSheppDriving(self, runs, context)


class ReedsSheppDriving:
    """Each run's plan and how far along it the car is.

    Parameters
    ----------
    oracle : ReedsSheppOracle
    runs : int
    context : ControlContext
    """

    def __init__(self, oracle: ReedsSheppOracle, runs: int, context: ControlContext) -> None:
        self.oracle = oracle
        self.vehicle = context.vehicle
        self.radius_m = context.vehicle.turning_radius_m
        self.plans: list[Segments | None] = [None] * runs
        self.expected: list[np.ndarray | None] = [None] * runs  # the plan's pose this frame
        self.planned_length_m = np.full(runs, np.nan)  # the first plan's, per run
        self.planned_cusps = np.full(runs, -1)

    def step(self, frame: FrameRecord) -> Command:
        """One frame's command from each run's plan.

        Parameters
        ----------
        frame : FrameRecord
            Must carry ``true_pose`` (simulation only).

        Returns
        -------
        Command
            ``steer``; diagnostics ``planned_length_m`` and ``planned_cusps`` (the first
            plan's).
        """
        if frame.true_pose is None:
            raise InputError("reeds-shepp reads the true pose: it runs in simulation only")
        runs = len(frame.t)
        v, steer = np.zeros(runs), np.zeros(runs)
        for run in np.flatnonzero(frame.started):
            v[run], steer[run] = self._run_command(int(run), frame.true_pose[run], frame.period_s)
        omega = self.vehicle.turn_rate(v, steer)
        diagnostics = {
            "planned_length_m": self.planned_length_m.copy(),
            "planned_cusps": self.planned_cusps.copy(),
        }
        status = np.full(runs, Status.OK)
        phase = frame.started.astype(int)
        return Command(v, omega, status, phase, no_desired(runs), diagnostics, steer=steer)

    def _run_command(self, run: int, pose: np.ndarray, period_s: float) -> tuple[float, float]:
        """(v, steer) of one run this frame, planning when it has no plan or left it."""
        expected = self.expected[run]
        off_plan = expected is not None and (
            math.hypot(*(pose[:2] - expected[:2])) > self.oracle.replan_m
            or abs(pose[2] - expected[2]) > self.oracle.replan_rad
        )
        plan = self.plans[run]
        if plan is None:
            plan = shortest_path(pose, self.radius_m)
            self.planned_length_m[run], self.planned_cusps[run] = plan.total_length_m, plan.cusps
        elif off_plan:
            plan = shortest_path(pose, self.radius_m)
        if not len(plan.length_m):
            self.expected[run] = pose
            return 0.0, 0.0
        direction, turn, remaining = plan.direction[0], plan.turn[0], plan.length_m[0]
        travel = min(self.oracle.v_max * period_s, remaining)
        left = plan.length_m.copy()
        left[0] -= travel
        keep = left > MIN_SEGMENT_M
        self.plans[run] = Segments(plan.direction[keep], plan.turn[keep], left[keep])
        turn_rate = direction * turn * travel / (self.radius_m * period_s)
        self.expected[run] = world_step(
            "rigid", pose, direction * travel / period_s, turn_rate, period_s
        )
        return direction * travel / period_s, turn * self.vehicle.max_steer_rad

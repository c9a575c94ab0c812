"""The car controller ``extended-car``: pursue the target's axis, back off when misaligned.

A car cannot turn in place (``homovis.model.vehicle``), so ``extended``'s phases that turn on
the spot cannot drive it.  This law keeps ``extended``'s principle -- commands from
homography entries through derived identities, n_z / d its one scene constant, no
decomposition of H -- and drives arcs only.  Its expressions and their Lyapunov argument are
derived in ``derivation/extended_car.py`` (whose docstring has the argument) and emitted to
``homovis.generated.extended_car`` and the C library (``homovis_extended_car_control``).

Each frame:

1. the rear axle's offsets (x_hat, z_hat) from (h13, h33, phi), the offset camera's
   identities (7) with the assumed n_z / d and the world's camera offset;
2. the phase (``derivation/extended_car_phases.py``, emitted to Python and C):
   ``approach`` drives towards the goal's depth (forwards when the target is ahead, in
   reverse when it is behind) and slows to a stop there; a car that arrives within
   ``z_check`` with |x_hat| >= ``x_ok`` or |phi| >= ``phi_ok`` (both averaged over about
   ``check_time_s``) switches to ``backoff``, which
   drives away at ``v_max`` until |z_hat| > ``z_room`` (or z_hat > ``z_cap``, the scene close),
   then approaches again;
3. in both phases the same line pursuit of the target's axis in the direction of motion,
   heading bound ``phi_ahead`` forwards and ``phi_behind`` in reverse, and within
   ``view_margin`` of the bearing that faces the scene (a reversing car that turns far
   loses it); the curvature is below tan(delta_max) / wheelbase and |v|
   below ``v_max`` by construction (tanh saturations), so the steering angle
   delta = atan(wheelbase curvature) never leaves +-delta_max.

The gains scale with the car: k_e = ``lateral_gain`` curvature_max, k_psi = ``heading_ratio``
k_e and z_room = ``room_lengths`` / k_e, so a car with a five times larger turning radius
pursues the axis over a five times longer distance. A high gain gives short paths, but its
saturated heading loop can cycle about the axis instead of settling, and it turns the noise of
x_hat near the axis into heading (docs/cars.md: how the gains were chosen); so each manoeuvre
halves k_e (``halvings`` times at most). A lower gain pursues the axis over a longer distance,
so each back-off doubles too, ``room_doublings`` times at most (a car whose measurements are
biased beyond ``x_ok`` would otherwise back off further every time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from homovis.controllers import extended_car_kernel
from homovis.controllers.interface import (
    Command,
    ControlContext,
    FrameRecord,
    guarded_commands,
    no_desired,
    require_supported_vehicle,
)
from homovis.core.validation import require_bounds, require_in_range
from homovis.generated import extended_car as laws
from homovis.generated import extended_car_phases as switching
from homovis.generated import offset
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX
from homovis.model.scene import DEFAULT_PLANE_DISTANCE_M, DEFAULT_PLANE_NORMAL_Z
from homovis.model.vehicle import Vehicle

WAITING, APPROACH, BACKOFF = switching.WAITING, switching.APPROACH, switching.BACKOFF
DEFAULT_DURATION_S = 600.0


@dataclass(frozen=True)
class ExtendedCarControl:
    """Bounds, gains and switching thresholds of the car law (module docstring).

    Parameters
    ----------
    alpha_x : float
        The focal length it assumes [px].
    n_z, d : float
        Its estimate of the plane (only n_z / d is used) [-], [m].
    v_max : float
        Speed bound [m/s].
    lateral_gain : float
        k_e = lateral_gain curvature_max [-].
    heading_ratio : float
        k_psi = heading_ratio k_e [-].
    k_z : float
        The approach's depth gain [1/s].
    phi_ahead, phi_behind : float
        Heading bound driving forwards, and in reverse [rad].
    view_margin : float
        Largest angle between the heading reference and the scene's bearing [rad].
    z_check : float
        |z_hat| within which the car checks its alignment [m].
    x_ok : float
        |x_hat| below which it may finish [m].
    phi_ok : float
        |phi| below which it may finish [rad].
    room_lengths : float
        z_room = room_lengths / k_e: how far a backing-off car goes [-].
    room_doublings : int
        How many manoeuvres lengthen the next back-off (z_room follows k_e's halvings this
        many times, then stays).
    halvings : int
        How many times k_e is halved, once per manoeuvre (back off and approach again).
    max_manoeuvres : int
        How many times at most a car backs off; after the last it finishes where its
        approach ends (with noise below the thresholds' scale it would back off for ever).
    check_time_s : float
        The alignment check reads x_hat and phi averaged over about this time [s]
        (exponentially, weight period / check_time_s): one noisy frame does not start a
        manoeuvre.
    flip_m : float
        The goal's side (ahead or behind) changes only when |z_hat| exceeds this [m].
        Within it the car approaches on the averaged z_hat and only in its direction: it
        stops where the average says it has arrived instead of shuffling back and forth on
        the frames' noise, and its steering does not flip.
    z_cap : float
        z_hat beyond which backing off stops (the scene is close) [m].
    default_duration_s : float
        Run length unless told [s].
    """

    alpha_x: float = DEFAULT_ALPHA_X_PX
    n_z: float = DEFAULT_PLANE_NORMAL_Z
    d: float = DEFAULT_PLANE_DISTANCE_M
    v_max: float = 0.5  # [m/s]
    lateral_gain: float = 5.0  # k_e = lateral_gain curvature_max
    heading_ratio: float = 4.0  # k_psi = heading_ratio k_e
    k_z: float = 0.3  # [1/s]
    phi_ahead: float = math.radians(50.0)
    phi_behind: float = math.radians(25.0)
    view_margin: float = math.radians(35.0)
    z_check: float = 0.3  # [m]
    x_ok: float = 0.008  # [m]
    phi_ok: float = math.radians(0.08)
    room_lengths: float = 8.0  # z_room = room_lengths / k_e: 1.6 / curvature_max
    halvings: int = 3  # k_e halves at each manoeuvre, this many times at most
    room_doublings: int = 2  # and z_room doubles, this many times at most
    # 6 until 2026-12-18: every run of the larger car behind the target that failed had used
    # all six and was still closing in (docs: cars); with 10 they park, within the 600 s
    max_manoeuvres: int = 10
    check_time_s: float = 1.0  # [s]
    flip_m: float = 0.3  # [m]
    z_cap: float = 14.0  # [m]
    default_duration_s: float = DEFAULT_DURATION_S

    VEHICLES: ClassVar[tuple[str, ...]] = ("car",)
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "alpha_x": ALPHA_X_BOUND_PX,
        "n_z": (-1.0, -1e-6),
        "d": (1e-3, 1e4),
        "v_max": (1e-6, 100.0),
        "lateral_gain": (1e-3, 1e2),
        "heading_ratio": (1e-3, 1e2),
        "k_z": (1e-6, 1e3),
        "phi_ahead": (1e-3, math.radians(80.0)),
        "phi_behind": (1e-3, math.radians(80.0)),
        "view_margin": (1e-3, math.radians(80.0)),
        "z_check": (1e-6, 1e3),
        "x_ok": (1e-6, 1e2),
        "phi_ok": (1e-6, math.radians(45.0)),
        "room_lengths": (1e-3, 1e3),
        "halvings": (0, 20),
        "room_doublings": (0, 20),
        "max_manoeuvres": (0, 1000),
        "check_time_s": (1e-6, 1e3),
        "flip_m": (0.0, 1e2),
        "z_cap": (1e-6, 1e4),
        "default_duration_s": (1e-3, 1e5),
    }

    def __post_init__(self) -> None:
        require_bounds(self, self.BOUNDS)

    @property
    def name(self) -> str:
        """The registry name."""
        return "extended-car"

    @property
    def n_z_over_d(self) -> float:
        """The plane constant it assumes [1/m] (its one scene constant)."""
        return self.n_z / self.d

    def k_e(self, vehicle: Vehicle, manoeuvres: np.ndarray | int = 0) -> np.ndarray:
        """The heading reference's lateral gain for this car after ``manoeuvres`` [1/m]."""
        halved = np.minimum(manoeuvres, self.halvings)
        return self.lateral_gain * vehicle.curvature_max * 0.5**halved

    def start(self, runs: int, context: ControlContext) -> ExtendedCarSteering:
        """The law's state for a batch of runs (the controller contract).

        Parameters
        ----------
        runs : int
            Runs that share the clock.
        context : ControlContext
            Its vehicle (a car) and the camera offset it assumes (the world's).

        Returns
        -------
        ExtendedCarSteering
        """
        require_supported_vehicle(self, context.vehicle)
        z_room = self.room_lengths / float(self.k_e(context.vehicle))
        require_in_range("z_room (room_lengths / k_e)", z_room, self.z_check, math.inf)
        return ExtendedCarSteering(self, runs, context)


class ExtendedCarSteering:
    """Each run's phase, advanced by the generated rules, and the car's commands.

    Parameters
    ----------
    control : ExtendedCarControl
        The gains and thresholds.
    runs : int
        Runs that share the clock.
    context : ControlContext
        The car and the camera offset.
    compiled : bool
        One compiled call per frame (``homovis.controllers.extended_car_kernel``); False: the
        NumPy reference.
    """

    def __init__(
        self,
        control: ExtendedCarControl,
        runs: int,
        context: ControlContext,
        compiled: bool = True,
    ) -> None:
        self.control = control
        self.compiled = compiled
        self.vehicle = context.vehicle
        self.manoeuvres = np.zeros(runs, np.int64)  # back-offs so far, per run
        self.toward = np.zeros(runs)  # the goal's direction, +1 ahead, -1 behind; 0: not yet
        self.weight = min(1.0, context.period_s / control.check_time_s)
        # exponential averages of x_hat, z_hat [m] and phi [rad] over about check_time_s
        self.averages = np.zeros((3, runs))
        self.offset = context.camera_offset[::-1]  # (l_x, l_z)
        self.phase = np.full(runs, WAITING, dtype=np.int64)
        self._settings = self._kernel_settings()

    def _kernel_settings(self) -> np.ndarray:
        """The compiled step's settings vector (``extended_car_kernel.SETTINGS``): the law's
        fields, then the car's, the camera offset and the averages' weight."""
        loop = {
            "curvature_max": self.vehicle.curvature_max,
            "wheelbase_m": self.vehicle.wheelbase_m,
            "l_x": self.offset[0],
            "l_z": self.offset[1],
            "weight": self.weight,
        }
        names = extended_car_kernel.SETTINGS
        values = [loop[name] if name in loop else getattr(self.control, name) for name in names]
        return np.array(values, dtype=float)

    def _average(self, x_hat: np.ndarray, z_hat: np.ndarray, phi: np.ndarray) -> None:
        """The averages of (x_hat, z_hat, phi) that the alignment check and the creep at the
        goal read: the measurement at a run's first frame, then an exponential average with
        the weight period / check_time_s."""
        measured = np.stack([x_hat, z_hat, phi])
        updated = self.averages + self.weight * (measured - self.averages)
        self.averages = np.where(self.phase == WAITING, measured, updated)

    def step(self, frame: FrameRecord) -> Command:
        """One frame's commands: the phase switches, then the line pursuit.

        Parameters
        ----------
        frame : FrameRecord
            The frame's measurements.

        Returns
        -------
        Command
            ``steer`` the steering angle; diagnostics ``phi_d``, ``x_hat``, ``z_hat``.
        """
        if self.compiled:
            v, omega, steer, heading, x_hat, z_hat, status = self._compiled(frame)
        else:
            v, omega, steer, heading, x_hat, z_hat, status = self._reference(frame)
        diagnostics = {"phi_d": heading, "x_hat": x_hat, "z_hat": z_hat}
        diagnostics.update(manoeuvres=self.manoeuvres.copy(), phase=self.phase.copy())
        return Command(
            v, omega, status, self.phase.copy(), no_desired(len(v)), diagnostics, steer=steer
        )

    def _compiled(self, frame: FrameRecord) -> tuple[np.ndarray, ...]:
        """(v, omega, steer, phi_d, x_hat, z_hat, status) from one call of the compiled step."""
        h13, h33, phi = (
            np.ascontiguousarray(a, dtype=float) for a in (frame.h13, frame.h33, frame.phi)
        )
        started = np.ascontiguousarray(frame.started, dtype=bool)
        out, status = np.empty((6, len(h13))), np.empty(len(h13), np.int64)
        state = (self.phase, self.manoeuvres, self.toward, self.averages)
        extended_car_kernel.extended_car_step(
            state, self._settings, started, h13, h33, phi, out, status
        )
        return (*out, status)

    def _reference(self, frame: FrameRecord) -> tuple[np.ndarray, ...]:
        """(v, omega, steer, phi_d, x_hat, z_hat, status) from the NumPy path."""
        c, car = self.control, self.vehicle
        measured = (frame.h13, frame.h33, frame.phi, c.alpha_x, c.n_z, c.d, *self.offset)
        x_hat, z_hat = offset.state_from_outputs(*measured)
        self._average(x_hat, z_hat, frame.phi)
        x_average, z_average, phi_average = self.averages
        z_room = c.room_lengths / c.k_e(car, np.minimum(self.manoeuvres, c.room_doublings))
        thresholds = (c.z_check, c.x_ok, c.phi_ok, c.z_cap)
        tries = c.max_manoeuvres - self.manoeuvres
        following = switching.next_phase(
            self.phase, x_average, z_hat, phi_average, z_room, tries, *thresholds
        )
        following = np.where(frame.started, following, WAITING)
        self.manoeuvres += (self.phase == APPROACH) & (following == BACKOFF)
        self.phase = following
        k_e = c.k_e(car, self.manoeuvres)
        toward = np.where(z_hat > 0, -1.0, 1.0)  # the goal's depth: forwards (+1) or reverse
        deadband = (np.abs(z_hat) <= c.flip_m) & (self.toward != 0)
        approach_depth = np.where(deadband, z_average, z_hat)
        self.toward = np.where(deadband, self.toward, toward)
        direction = np.where(self.phase == BACKOFF, -self.toward, self.toward)
        bound = np.where(direction > 0, c.phi_ahead, c.phi_behind)
        with np.errstate(all="ignore"):  # a non-finite command is caught below
            curvature, steer, heading = laws.extended_car_steering(
                *measured,
                direction,
                k_e,
                c.heading_ratio * k_e,
                bound,
                c.view_margin,
                car.curvature_max,
                car.wheelbase_m,
            )
            approach = laws.extended_car_approach_speed(approach_depth, c.v_max, c.k_z)
        creep = self.toward * np.maximum(0.0, self.toward * approach)  # never against toward
        v = np.where(self.phase == BACKOFF, direction * c.v_max, creep)
        v, omega, status = guarded_commands(v, v * curvature, np.isfinite(steer))
        steer = np.where(np.isfinite(steer), steer, 0.0)
        return v, omega, steer, heading, x_hat, z_hat, status

"""The controller contract: what a controller is told, what it declares, what it returns.

A controller is two small objects:

* its **settings**, a frozen dataclass that declares what the loop must know of it — its
  registry ``name``, its ``default_duration_s``, the focal length ``alpha_x`` it assumes
  (the image front end measures with it) and the plane constant ``n_z_over_d`` it assumes
  (None if it uses none) — and has ``start(runs, context) -> state``.  ``context`` is a
  ``ControlContext``: the control period, the trajectory options, the target tolerance and
  the camera offset, nothing else of the simulation.
* its **state** for a batch of runs, with one method ``step(frame) -> Command``: what it
  captured at the start, its phase, its filters.

Each frame the loop hands the state a ``FrameRecord`` (everything the vision front end
measured, the time since each run's first valid frame and, in simulation only, the true pose
for oracle baselines) and applies the ``Command``.  The loop, not the controller, stops a
run whose frame has a stopping status or that has not started.

Adding a controller = one module with its settings and state classes, an entry in the
registry (``homovis.controllers.registry``: ``register_controller`` at run time, or the
entry-point group ``homovis.controllers`` of an installed package), and its tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Protocol, runtime_checkable

import numpy as np

from homovis.controllers.trajectories import TrajectoryOptions
from homovis.core.compiled import jit, kernel_array
from homovis.core.validation import InputError, require_offset, require_within
from homovis.generated import extended, offset
from homovis.generated.statuses import Status
from homovis.model.vehicle import Vehicle

_OK, _NON_FINITE = int(Status.OK), int(Status.NON_FINITE)  # plain ints: no enum per call


@dataclass(frozen=True)
class FrameRecord:
    """One processed frame for a batch of R runs; arrays have the runs first.

    Parameters
    ----------
    frame : int
        Index of the processed frame.
    t : numpy.ndarray
        (R,) time since each run's first valid frame [s]; negative before it.
    period_s : float
        Control period [s].
    h13, h33 : numpy.ndarray
        (R,) [px], [-], h22 = 1.
    phi, phi_t : numpy.ndarray
        (R,) [rad].
    status : numpy.ndarray of int
        (R,) the frame's ``Status`` codes.
    epipoles_reliable : numpy.ndarray of bool
        (R,).
    H : numpy.ndarray
        (R, 3, 3) estimated homography, h22 = 1 (NaN where not estimated).
    epipole_current, epipole_target : numpy.ndarray
        (R, 3) homogeneous, unit norm (NaN where not estimated).
    plane_inliers : numpy.ndarray of bool or None
        (R, n) the plane matches H was fitted to.
    target_plane_px, current_plane_px : numpy.ndarray or None
        (R, n, 2) the plane matches in the target image and this frame [px] (NaN: not in
        view).
    true_pose : numpy.ndarray or None
        (R, 3) (x [m], z [m], phi [rad]): in simulation only, for oracles.
    """

    frame: int  # index of the processed frame
    t: np.ndarray  # (R,) time since each run's first valid frame [s]; negative before it
    period_s: float  # control period [s]
    h13: np.ndarray  # (R,) [px], h22 = 1
    h33: np.ndarray  # (R,)
    phi: np.ndarray  # (R,) [rad]
    phi_t: np.ndarray  # (R,) [rad]
    status: np.ndarray  # (R,) the frame's Status codes
    epipoles_reliable: np.ndarray  # (R,) bool
    H: np.ndarray  # (R, 3, 3) estimated homography, h22 = 1 (NaN where not estimated)
    epipole_current: np.ndarray  # (R, 3) homogeneous, unit norm (NaN where not estimated)
    epipole_target: np.ndarray  # (R, 3)
    plane_inliers: np.ndarray | None  # (R, n) bool: the plane matches H was fitted to
    target_plane_px: np.ndarray | None  # (R, n, 2) the plane matches in the target image
    current_plane_px: np.ndarray | None  # (R, n, 2) and in this frame (NaN: not in view)
    true_pose: np.ndarray | None = None  # (R, 3) (x, z, phi): simulation only, for oracles

    @property
    def started(self) -> np.ndarray:
        """(R,) bool: the runs that have had a valid frame (their controllers run)."""
        return self.t >= 0


@dataclass(frozen=True)
class Command:
    """What a controller's ``step`` returns, per run.

    Parameters
    ----------
    v : numpy.ndarray
        (R,) speed [m/s].
    omega : numpy.ndarray
        (R,) turn rate [rad/s].
    status : numpy.ndarray of int
        (R,) ``OK``, or why the command is (0, 0).
    phase : numpy.ndarray of int
        (R,) the controller's own phase number (0: waiting).
    desired : dict
        Desired outputs to record, e.g. ``h13_d``, ``h33_d``; empty: NaN.
    diagnostics : dict
        Anything else per run the simulation records as a (K, R) series.
    steer : numpy.ndarray or None
        (R,) a car's steering angle [rad]; then omega = v tan(steer) / wheelbase.  None from
        a controller of unicycles.
    """

    v: np.ndarray  # [m/s]
    omega: np.ndarray  # [rad/s]
    status: np.ndarray  # Status codes (OK, or why the command is (0, 0))
    phase: np.ndarray  # the controller's own phase number per run (0: waiting)
    desired: dict[str, np.ndarray] = field(default_factory=dict)  # e.g. h13_d, h33_d, recorded
    # anything else per run the simulation records as a (K, R) series (e.g. wrong_solution)
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)
    steer: np.ndarray | None = None  # a car's steering angle [rad]


@dataclass(frozen=True)
class ControlContext:
    """What the loop tells a controller when it starts a batch of runs.

    Parameters
    ----------
    period_s : float
        Control period [s]: one frame, one command.
    trajectory : TrajectoryOptions
        The Section IV-C trajectory options, for controllers that track them.
    target_tolerance : tuple of float or None
        (|h13| [px], |h33 - 1|) below which a tracking controller stops after T2; None:
        never.
    camera_offset : tuple of float
        The camera's true position on the robot, (forward l_z, lateral l_x) [m] from the
        axle, for controllers that assume the world's offset.
    vehicle : Vehicle
        What the robot is (a unicycle, or a car with its steering geometry).
    """

    period_s: float = 0.1
    trajectory: TrajectoryOptions = field(default_factory=TrajectoryOptions)
    target_tolerance: tuple[float, float] | None = None
    camera_offset: tuple[float, float] = (0.0, 0.0)
    vehicle: Vehicle = field(default_factory=Vehicle)

    def __post_init__(self) -> None:
        require_within("period_s", self.period_s, (1e-4, 10.0))
        if not isinstance(self.vehicle, Vehicle):
            raise InputError(f"vehicle must be a Vehicle, got {type(self.vehicle).__name__}")
        if not isinstance(self.trajectory, TrajectoryOptions):
            raise InputError(
                f"trajectory must be a TrajectoryOptions, got {type(self.trajectory).__name__}"
            )
        object.__setattr__(
            self, "camera_offset", require_offset("camera_offset", self.camera_offset)
        )


class ControllerState(Protocol):
    """A controller's state for a batch of runs: one command per frame.

    Methods
    -------
    step(frame)
        The ``Command`` for this ``FrameRecord``.
    """

    def step(self, frame: FrameRecord) -> Command:
        """The command for this frame.

        Parameters
        ----------
        frame : FrameRecord
            The frame's measurements.

        Returns
        -------
        Command
        """
        ...


@runtime_checkable
class ControllerSettings(Protocol):
    """What every controller declares (as fields or properties) and how it starts.

    Attributes
    ----------
    name : str
        Its registry key.
    default_duration_s : float
        How long a run lasts when the user does not say [s].
    alpha_x : float
        The focal length it assumes [px]; the image front end measures with it.
    n_z_over_d : float or None
        The plane constant n_z / d it assumes [1/m]; None if it uses none.

    Methods
    -------
    start(runs, context)
        Its ``ControllerState`` for ``runs`` runs that share the clock, told the
        ``ControlContext``.
    """

    @property
    def name(self) -> str:
        """Its registry key."""
        ...

    @property
    def default_duration_s(self) -> float:
        """How long a run lasts when the user does not say [s]."""
        ...

    @property
    def alpha_x(self) -> float:
        """The focal length it assumes [px]; the image front end measures with it."""
        ...

    @property
    def n_z_over_d(self) -> float | None:
        """The plane constant n_z / d it assumes [1/m]; None if it uses none."""
        ...

    def start(self, runs: int, context: ControlContext) -> ControllerState:
        """Its state for ``runs`` runs that share the clock.

        Parameters
        ----------
        runs : int
        context : ControlContext

        Returns
        -------
        ControllerState
        """
        ...


def supported_vehicles(settings: object) -> tuple[str, ...]:
    """The vehicles a controller drives: its ``VEHICLES`` class attribute, or ``unicycle``
    alone (a controller that may turn in place cannot drive a car).

    Parameters
    ----------
    settings : ControllerSettings

    Returns
    -------
    tuple of str
    """
    return tuple(getattr(settings, "VEHICLES", ("unicycle",)))


def require_supported_vehicle(settings: object, vehicle: Vehicle) -> None:
    """Refuse a vehicle the controller does not drive (``supported_vehicles``).

    Parameters
    ----------
    settings : ControllerSettings
    vehicle : Vehicle

    Raises
    ------
    InputError
        Naming the controller, the vehicles it drives and what to do instead.
    """
    drives = supported_vehicles(settings)
    if vehicle.kind in drives:
        return
    hint = (
        "a car cannot turn in place: use extended-car or reeds-shepp"
        if vehicle.kind == "car"
        else "set vehicle to a car (--vehicle car)"
    )
    name = getattr(settings, "name", type(settings).__name__)
    raise InputError(
        f"controller {name!r} drives {' or '.join(drives)} only, not a {vehicle.kind} ({hint})"
    )


def saturation_scale(
    v: np.ndarray, omega: np.ndarray, v_max: float, omega_max: float
) -> np.ndarray:
    """The factor (>= 1) that (v, omega) are divided by to stay within (v_max, omega_max) with
    their ratio, the path's curvature, kept.

    Parameters
    ----------
    v, omega : numpy.ndarray
        Commands [m/s], [rad/s].
    v_max, omega_max : float
        Bounds [m/s], [rad/s] (inf: none).

    Returns
    -------
    numpy.ndarray
        The factor per run.
    """
    return np.maximum(1.0, np.maximum(np.abs(v) / v_max, np.abs(omega) / omega_max))


def no_desired(runs: int) -> dict[str, np.ndarray]:
    """The desired outputs of a controller that tracks none.

    Parameters
    ----------
    runs : int

    Returns
    -------
    dict
        ``h13_d`` and ``h33_d``, NaN for every run.
    """
    unset = _unset_outputs(runs)
    return {"h13_d": unset, "h33_d": unset}


@lru_cache(maxsize=16)
def _unset_outputs(runs: int) -> np.ndarray:
    """(runs,) NaN, read-only: one array shared by every frame's commands (a consumer that
    tried to write into it would raise)."""
    unset = np.full(runs, np.nan)
    unset.flags.writeable = False
    return unset


def guarded_commands(
    v: np.ndarray,
    omega: np.ndarray,
    inputs_valid: np.ndarray | None = None,
    invalid_status: int = Status.NON_FINITE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The one finite-command guard: (0, 0) wherever a command cannot be trusted.

    Parameters
    ----------
    v, omega : numpy.ndarray
        (R,) the commands as computed [m/s], [rad/s].
    inputs_valid : numpy.ndarray of bool, optional
        (R,) whether the command's inputs were valid (e.g. a pose was decomposed); all
        valid when None.
    invalid_status : int
        The status of a run whose inputs were not valid.

    Returns
    -------
    v, omega : numpy.ndarray
        The commands, 0 where not finite or not valid.
    status : numpy.ndarray of int
        ``OK``; ``invalid_status`` where the inputs were not valid; ``NON_FINITE`` where
        the inputs were valid but a command is not finite.
    """
    v, omega = kernel_array(np.asarray(v, float)), kernel_array(np.asarray(omega, float))
    valid = _ALL_VALID if inputs_valid is None else kernel_array(np.asarray(inputs_valid, bool))
    if v.ndim != 1 or omega.shape != v.shape or valid.shape not in (v.shape, (0,)):
        # the kernel indexes without bounds checks: a shorter array would be read past its end
        raise ValueError(
            f"guarded_commands needs v, omega (and inputs_valid) of one shape (R,); got "
            f"{v.shape}, {omega.shape} and {None if inputs_valid is None else valid.shape}"
        )
    return _guard(v, omega, valid, int(invalid_status))


_ALL_VALID = np.ones(0, bool)  # an empty mask: every run's inputs are valid


@jit
def _guard(
    v: np.ndarray, omega: np.ndarray, valid: np.ndarray, invalid_status: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``guarded_commands`` compiled: one pass over the runs (an empty ``valid``: all valid)."""
    runs = v.shape[0]
    v_out, omega_out = np.zeros(runs), np.zeros(runs)
    status = np.empty(runs, np.int64)
    for r in range(runs):
        finite = np.isfinite(v[r]) and np.isfinite(omega[r])
        status[r] = _OK if finite else _NON_FINITE
        inputs_ok = valid.shape[0] == 0 or valid[r]
        if not inputs_ok:
            status[r] = invalid_status
        if finite and inputs_ok:
            v_out[r], omega_out[r] = v[r], omega[r]
    return v_out, omega_out, status


def held_axle_bearing(
    h13: np.ndarray,
    h33: np.ndarray,
    phi: np.ndarray,
    model: tuple[float, float, float, float, float],
    last: np.ndarray | None,
    radius_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The axle's bearing a law with a camera offset steers by: read from H by identities (7)
    of the offset model (generated ``extended.axle_bearing_from_entries``), or the last frame's
    where the axle is within ``radius_m`` of the target and there is one (near the target the
    ratio of two vanishing offsets is noise).

    Parameters
    ----------
    h13, h33, phi : numpy.ndarray
        (R,) measured [px], [-], [rad].
    model : tuple of float
        What the law assumes: (alpha_x [px], n_z, d [m], l_x [m], l_z [m]).
    last : numpy.ndarray or None
        (R,) the last frame's bearing [rad]; None on the first frame.
    radius_m : float
        Within this distance of the target the last bearing is kept [m].

    Returns
    -------
    bearing : numpy.ndarray
        (R,) [rad].
    held : numpy.ndarray of bool
        (R,) where the last one was kept.
    x_hat, z_hat : numpy.ndarray
        (R,) the axle's offsets [m].
    """
    x_hat, z_hat = offset.state_from_outputs(h13, h33, phi, *model)
    with np.errstate(all="ignore"):  # at z_hat = 0 the ratio is infinite: +-90 deg
        read = extended.axle_bearing_from_entries(h13, h33, phi, *model)
    if last is None:
        return read, np.zeros(np.shape(read), bool), x_hat, z_hat
    held = np.hypot(x_hat, z_hat) < radius_m
    return np.where(held, last, read), held, x_hat, z_hat

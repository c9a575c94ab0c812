"""The input-output linearizing controller, eqs. (8)-(10), in two versions from the same derivation.

* ``published``: L of eq. (8) as printed, i.e. derived from the kinematics of eq. (4)
  (``homovis.generated.printed``);
* ``rederived``: the same law derived from the rigid model, a camera looking along
  the robot's heading (``homovis.generated.rigid``).

The law needs alpha_x, the measured h13, h33 and phi, and the plane's n_z / d, a
constant the user supplies as an estimate (Section IV-B: a gain).  The inverse of
L is applied in closed form from (det L, det L v, det L omega), so the singularity
guard is explicit: where |det L| falls below ``det_relative_threshold`` times its
value at the target (alpha_x |n_z| / d), or an input is not finite, the command
is (0, 0) with a status saying why.  The controller never returns NaN.  Optional
velocity limits scale (v, omega) together, keeping their ratio (the path's curvature).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from types import ModuleType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from homovis import generated
from homovis.controllers import paper_law_kernel
from homovis.controllers.interface import (
    Command,
    ControlContext,
    FrameRecord,
    held_axle_bearing,
    saturation_scale,
)
from homovis.controllers.near_goal import NearGoalManoeuvre, checked_manoeuvre, pose_from_frame
from homovis.controllers.trajectories import AFTER_T2, DesiredTrajectories, TrajectoryOptions
from homovis.core.validation import InputError, require_bounds, require_choice, require_offset
from homovis.generated.statuses import STOPPING, Status
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX
from homovis.model.scene import DEFAULT_PLANE_DISTANCE_M, DEFAULT_PLANE_NORMAL_Z

__all__ = ["CONTROL_LAWS", "STOPPING", "Controller", "Status"]

CONTROL_LAWS: dict[str, ModuleType] = {"published": generated.printed, "rederived": generated.rigid}


@dataclass(frozen=True)
class Controller:
    """Gains and model knowledge of the paper's law, eqs. (8)-(10) (module docstring).

    Parameters
    ----------
    law : str
        ``published`` (L of eq. 8 as printed) or ``rederived`` (from the rigid model).
    k13, k33 : float
        Tracking gains of eq. (10) [1/s] (paper: 1 and 0.2).
    alpha_x : float
        The focal length it assumes [px].
    n_z, d : float
        Its estimate of the plane (eq. 8 uses n_z / d only) [-], [m].
    det_relative_threshold : float
        The guard: |det L| below this fraction of its value at the target stops [-].
    v_max, omega_max : float
        Saturation [m/s], [rad/s]; inf for none; the ratio v / omega is kept.
    camera_offset : tuple of float or None
        (forward l_z, lateral l_x) [m] of the camera the rederived law assumes; None: the
        simulated world's.  The published law belongs to eq. (4) and refuses an offset.
    axle_bearing_hold_m : float
        With an offset, the axle's bearing is held within this distance of the target [m].
    default_duration_s : float
        Run length unless told [s] (the paper's 100 s).
    near_goal : NearGoalManoeuvre or None
        What it does when it starts near the goal (``homovis.controllers.near_goal``);
        None: its own law from every start.
    """

    law: str = "published"
    k13: float = 1.0
    k33: float = 0.2
    alpha_x: float = DEFAULT_ALPHA_X_PX  # the focal length it assumes [px]
    n_z: float = DEFAULT_PLANE_NORMAL_Z  # its estimate of the plane (eq. 8 uses n_z / d only)
    d: float = DEFAULT_PLANE_DISTANCE_M
    det_relative_threshold: float = 1e-3
    v_max: float = math.inf  # [m/s]; saturation keeps the ratio v / omega
    omega_max: float = math.inf  # [rad/s]
    # The camera's offset from the axle that the law assumes, (forward l_z, lateral l_x) [m];
    # None: the simulated world's.  Only the rederived law has an offset-aware form (the
    # generated ``offset`` model); the published law belongs to eq. (4) and ignores it.
    camera_offset: tuple[float, float] | None = None
    # With an offset, the axle's bearing -atan(x/z) is held within this distance of the
    # target [m], where it turns fast (docs/adding-a-model.md: 0 m leaves 1.7 cm from one start;
    # 5 cm left one of 20 noisy runs 16 cm off)
    axle_bearing_hold_m: float = 0.1
    default_duration_s: float = 100.0  # the paper's runs [s]
    near_goal: NearGoalManoeuvre | None = field(default_factory=NearGoalManoeuvre)
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "k13": (1e-6, 1e3),
        "k33": (1e-6, 1e3),
        "alpha_x": ALPHA_X_BOUND_PX,
        "n_z": (-1.0, -1e-6),
        "d": (1e-3, 1e4),
        "det_relative_threshold": (0.0, 1.0),
        "axle_bearing_hold_m": (0.0, 100.0),
        "default_duration_s": (1e-3, 1e5),
    }

    def __post_init__(self) -> None:
        require_choice("law", self.law, sorted(CONTROL_LAWS))
        require_bounds(self, self.BOUNDS)
        if self.camera_offset is not None:
            offset = require_offset("camera_offset", self.camera_offset)
            object.__setattr__(self, "camera_offset", offset)  # a tuple of floats
            if self.law == "published" and offset != (0.0, 0.0):
                raise InputError("the published law has no camera offset (eq. 4 as printed)")
        object.__setattr__(self, "near_goal", checked_manoeuvre(self.near_goal))
        for name in ("v_max", "omega_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and value > 0):
                raise InputError(f"{name} must be > 0 (inf for no limit), got {value!r}")

    @property
    def name(self) -> str:
        """The registry name: the law."""
        return self.law

    @property
    def n_z_over_d(self) -> float:
        """The plane constant of eq. (8) it assumes [1/m]."""
        return self.n_z / self.d

    @property
    def module(self) -> ModuleType:
        """The generated model the law is derived from."""
        return generated.offset if self.parameters else CONTROL_LAWS[self.law]

    @property
    def parameters(self) -> tuple[float, ...]:
        """The model constants its generated functions take: (l_x, l_z) off the axle."""
        if self.law != "rederived" or self.camera_offset in (None, (0.0, 0.0)):
            return ()
        forward, lateral = self.camera_offset
        return (lateral, forward)

    def start(self, runs: int, context: ControlContext) -> HomographyTracking:
        """The law's state for a batch of runs (the controller contract).

        Parameters
        ----------
        runs : int
            Runs that share the clock.
        context : ControlContext
            The trajectory options, the target tolerance and the world's camera offset.

        Returns
        -------
        HomographyTracking
        """
        law = self
        if self.camera_offset is None and self.law == "rederived":
            law = replace(self, camera_offset=context.camera_offset)  # it knows the world's
        return HomographyTracking(law, context.trajectory, context.target_tolerance)

    def auxiliary_inputs(
        self, h13: Any, h33: Any, h13_d: Any, h33_d: Any, h13_d_dot: Any, h33_d_dot: Any
    ) -> tuple[Any, Any]:
        """(nu13, nu33) of eq. (10); plain arithmetic, so NumPy arrays and CasADi graphs work.

        Parameters
        ----------
        h13, h33 : array_like
            Measured [px], [-].
        h13_d, h33_d : array_like
            Desired [px], [-].
        h13_d_dot, h33_d_dot : array_like
            Their rates [px/s], [1/s].

        Returns
        -------
        tuple
            (nu13 [px/s], nu33 [1/s]).
        """
        return h13_d_dot - self.k13 * (h13 - h13_d), h33_d_dot - self.k33 * (h33 - h33_d)

    def unguarded(
        self, h13: Any, h33: Any, phi: Any, nu13: Any, nu33: Any, xp: Any
    ) -> tuple[Any, Any]:
        """(v, omega) = L^-1 nu, eq. (9), without the guard: for CasADi graphs (``xp=casadi``).

        Parameters
        ----------
        h13, h33, phi : array_like
            Measured [px], [-], [rad].
        nu13, nu33 : array_like
            Auxiliary inputs [px/s], [1/s].
        xp : module
            ``numpy``, ``math`` or ``casadi``.

        Returns
        -------
        tuple
            (v [m/s], omega [rad/s]).
        """
        det_l, v_scaled, omega_scaled = self.module.control_law_parts(
            h13, h33, phi, nu13, nu33, self.alpha_x, self.n_z, self.d, *self.parameters, xp=xp
        )
        return v_scaled / det_l, omega_scaled / det_l

    def command(
        self, h13: ArrayLike, h33: ArrayLike, phi: ArrayLike, nu13: ArrayLike, nu33: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The guarded law, eq. (9): (v, omega) per run, (0, 0) wherever the status is not OK.

        Parameters
        ----------
        h13, h33, phi : array_like
            Measured [px], [-], [rad].
        nu13, nu33 : array_like
            Auxiliary inputs [px/s], [1/s].

        Returns
        -------
        v : numpy.ndarray
            [m/s].
        omega : numpy.ndarray
            [rad/s].
        status : numpy.ndarray of int
            ``OK``, ``SINGULAR`` or ``NON_FINITE``.
        """
        inputs = np.stack(
            np.broadcast_arrays(*(np.asarray(a, float) for a in (h13, h33, phi, nu13, nu33)))
        )
        finite = np.isfinite(inputs).all(0)
        safe = np.where(finite, inputs, 0.0)
        with np.errstate(all="ignore"):  # overflow of huge inputs is caught below
            det_l, v_scaled, omega_scaled = self.module.control_law_parts(
                *safe, self.alpha_x, self.n_z, self.d, *self.parameters, xp=np
            )
            finite = finite & np.isfinite(det_l)
            regular = finite & (np.abs(det_l) > self._det_threshold)
            divisor = np.where(regular, det_l, 1.0)
            v, omega = v_scaled / divisor, omega_scaled / divisor
        overflow = regular & ~(np.isfinite(v) & np.isfinite(omega))
        finite, regular = finite & ~overflow, regular & ~overflow
        v, omega = np.where(regular, v, 0.0), np.where(regular, omega, 0.0)
        scale = saturation_scale(v, omega, self.v_max, self.omega_max)
        status = np.where(~finite, Status.NON_FINITE, np.where(regular, Status.OK, Status.SINGULAR))
        return v / scale, omega / scale, status.astype(int)

    @cached_property
    def _det_threshold(self) -> float:
        """|det L| below which the law is singular: the threshold times |det L| at the target
        (derived: ``target_determinant``)."""
        at_target = self.module.target_determinant(
            self.alpha_x, self.n_z, self.d, *self.parameters, xp=math
        )
        return self.det_relative_threshold * abs(at_target)


class HomographyTracking:
    """The paper's law over a batch of runs: the desired trajectories (Section IV-C) tracked by
    eqs. (9)-(10).  After T2 a run within ``target_tolerance`` (|h13| [px], |h33 - 1|) stops
    with ``TARGET_REACHED``.

    A law that assumes a camera off the axle steers by the bearing of the *axle*, not of the
    camera: the trajectories steer the heading towards phi_t, and only the axle moves along
    the heading.  The axle's position comes from (h13, h33, phi) by identities (7) of the
    offset model (``generated.offset.state_from_outputs``, with the assumed n_z / d and
    offset); the camera's own bearing (the epipoles) is used otherwise.

    Parameters
    ----------
    controller : Controller
        The law.
    trajectory : TrajectoryOptions
        The trajectory options.
    target_tolerance : tuple of float or None
        (|h13| [px], |h33 - 1|), or None.
    compiled : bool
        The trajectories and the law in one compiled call per frame
        (``homovis.controllers.paper_law_kernel``); False: the NumPy reference
        (``DesiredTrajectories`` and ``Controller.command``), which gives the same commands.
    """

    def __init__(
        self,
        controller: Controller,
        trajectory: TrajectoryOptions,
        target_tolerance: tuple[float, float] | None,
        compiled: bool = True,
    ) -> None:
        self.controller = controller
        self.desired = DesiredTrajectories(trajectory, controller.alpha_x)
        self.target_tolerance = target_tolerance
        self._settings = _kernel_settings(controller, trajectory, target_tolerance)
        self.compiled = compiled and self._settings is not None  # a law the kernel knows
        self._state: np.ndarray | None = None  # the compiled path's, sized at the first frame
        self._held_bearing: np.ndarray | None = None
        self.near_goal = None if controller.near_goal is None else controller.near_goal.start()

    def step(self, frame: FrameRecord) -> Command:
        """One frame's commands.

        Parameters
        ----------
        frame : FrameRecord
            The frame's measurements.

        Returns
        -------
        Command
            With the desired ``h13_d``, ``h33_d``.
        """
        bearing = self._bearing(frame)
        if self.compiled and self._settings is not None:
            command = self._compiled_command(frame, bearing, self._settings)
        else:
            command = self._reference_command(frame, bearing)
        if self.near_goal is None:
            return command
        law = self.controller
        return self.near_goal.apply(
            frame, lambda: pose_from_frame(frame, law.alpha_x, law.n_z_over_d), command
        )

    def _compiled_command(
        self, frame: FrameRecord, bearing: np.ndarray, settings: np.ndarray
    ) -> Command:
        """The frame's commands from one call of the compiled law."""
        h13 = np.ascontiguousarray(frame.h13, dtype=float)
        t, h33, phi, phi_t = (
            _column(a, h13.shape) for a in (frame.t, frame.h33, frame.phi, bearing)
        )
        if self._state is None:
            self._state = paper_law_kernel.new_state(len(h13))
        out = np.empty((4, len(h13)))
        status, phase = np.empty(len(h13), np.int64), np.empty(len(h13), np.int64)
        paper_law_kernel.tracking_step(
            self._state,
            settings,
            t,
            h13,
            h33,
            phi,
            phi_t,
            float(frame.period_s),
            out,
            status,
            phase,
        )
        return Command(out[0], out[1], status, phase, {"h13_d": out[2], "h33_d": out[3]})

    def _reference_command(self, frame: FrameRecord, bearing: np.ndarray) -> Command:
        """The frame's commands from the NumPy path: the trajectories, then the law."""
        goal = self.desired.update(frame.t, frame.h13, frame.h33, bearing, frame.period_s)
        nu13, nu33 = self.controller.auxiliary_inputs(
            frame.h13, frame.h33, goal.h13, goal.h33, goal.h13_dot, goal.h33_dot
        )
        v, omega, status = self.controller.command(frame.h13, frame.h33, frame.phi, nu13, nu33)
        if self.target_tolerance is not None:
            h13_tolerance, h33_tolerance = self.target_tolerance
            reached = (
                (goal.phase == AFTER_T2)
                & (np.abs(frame.h13) < h13_tolerance)
                & (np.abs(frame.h33 - 1.0) < h33_tolerance)
            )
            status = np.where(reached, Status.TARGET_REACHED, status)
            v, omega = np.where(reached, 0.0, v), np.where(reached, 0.0, omega)
        return Command(v, omega, status, goal.phase, {"h13_d": goal.h13, "h33_d": goal.h33})

    def _bearing(self, frame: FrameRecord) -> np.ndarray:
        """phi_t the trajectories steer by: the camera's, or the axle's for an offset camera."""
        law = self.controller
        if not law.parameters:
            return frame.phi_t
        lateral, forward = law.parameters
        model = (law.alpha_x, law.n_z, law.d, lateral, forward)
        bearing, *_ = held_axle_bearing(
            frame.h13, frame.h33, frame.phi, model, self._held_bearing, law.axle_bearing_hold_m
        )
        self._held_bearing = bearing
        return bearing


def _column(values: ArrayLike, shape: tuple[int, ...]) -> np.ndarray:
    """``values`` as a contiguous float array of ``shape`` (copied only when it is not one)."""
    array = np.asarray(values, dtype=float)
    if array.shape != shape:
        array = np.broadcast_to(array, shape)
    return np.ascontiguousarray(array)


def _kernel_settings(
    controller: Controller,
    trajectory: TrajectoryOptions,
    target_tolerance: tuple[float, float] | None,
) -> np.ndarray | None:
    """The settings vector of ``paper_law_kernel.tracking_step`` (its ``SETTINGS``); None
    for a law the kernel does not compile (it then runs on the NumPy reference)."""
    paper_law_kernel.check_phases()
    if controller.parameters:
        law = paper_law_kernel.OFFSET
    elif controller.law in paper_law_kernel.LAWS:
        law = paper_law_kernel.LAWS[controller.law]
    else:
        return None
    l_x, l_z = controller.parameters or (0.0, 0.0)
    tolerance = (math.nan, math.nan) if target_tolerance is None else target_tolerance
    values = {
        "law": law,
        "alpha_x": controller.alpha_x,
        "n_z": controller.n_z,
        "d": controller.d,
        "l_x": l_x,
        "l_z": l_z,
        "k13": controller.k13,
        "k33": controller.k33,
        "det_threshold": controller._det_threshold,
        "v_max": controller.v_max,
        "omega_max": controller.omega_max,
        "T1": trajectory.T1,
        "T2": trajectory.T2,
        "k_t": trajectory.k_t,
        "g_t_current": trajectory.g_t_source == "current",
        "rate": paper_law_kernel.RATES[trajectory.phi_t_rate],
        "rate_filter_time_s": trajectory.rate_filter_time_s,
        "phi_t_min_rad": trajectory.phi_t_min_rad,
        "tolerance_h13": tolerance[0],
        "tolerance_h33": tolerance[1],
    }
    return np.array([float(values[name]) for name in paper_law_kernel.SETTINGS])

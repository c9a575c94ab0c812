"""The wide-basin controller ``extended``: cross to the target's axis, home, align, finish on H.

The paper's law switches its references at fixed times (T1 = 40 s, T2 = 80 s) whatever the
start, divides by a small phi_t(T1), never reverses and lets the commands grow without bound;
it converges from 44 % of the region-of-attraction starts that see the scene.  This law keeps
its principle -- commands from homography entries and the epipole angle phi_t of the same
front end through the inverse of their derived rates, no decomposition of H -- in four
phases chosen by image conditions.  Its expressions, their rates and each phase's Lyapunov
function are derived in ``derivation/extended.py`` (whose docstring has the argument) and
emitted to ``homovis.generated.extended`` and the C library.

Measured from the frame: h13, h33, phi, phi_t and the de-rotated entries
g13 = h13 cos phi - alpha_x h33 sin phi and g33 = (h13 / alpha_x) sin phi + h33 cos phi, i.e.
the lateral and depth offsets x_hat = g13 / (alpha_x n_z / d), z_hat = (g33 - 1) / (n_z / d)
with the assumed plane constant n_z / d (a gain, as in the paper's L).

1. **cross** (forward): pursue the target's optical axis x = 0 with |heading| < ``phi_max``.
   Used when the target's bearing |phi_t| is too large to home on directly: driving forward
   towards the axis keeps the scene (which lies along that axis) ahead of the camera, and a
   robot that reaches the axis past the target then backs onto it.
2. **home**: towards the target, forwards or backwards (the sign of v is that of -z_hat),
   heading (1 + kappa) phi_t so that the bearing decays with the distance covered; heading
   bound ``phi_ahead`` forwards, ``phi_behind`` backwards (a reversing robot that turns far
   from the axis loses the scene).
3. **align**: a run that reaches the final phase's depth misaligned (|h13| >= ``h13_final``)
   but near the axis (|x_hat| < ``x_align``) pursues the axis there, towards the target's
   depth: the line pursuit of the car controller (``derivation/line_pursuit.py``) at
   v = -v_max tanh(k_z z_hat / v_max), heading reference phi_lim tanh(direction atan(x_hat /
   ``ell_align``) / phi_lim) with phi_lim = ``phi_align``, kept within the home phase's
   heading bound of the scene's bearing, and omega = v times the pursuit's curvature
   (|curvature| < omega_max / v_max, so |omega| < omega_max).  Per metre driven the lateral
   offset and heading decay, critically damped with k_psi = 4 k_e (k_e = 1 / ``ell_align``).
4. **final**: (h13, h33) -> (0, 1) by eq. (9) of the rigid model, which needs neither phi
   nor phi_t (near the target both come from H's first column and a held epipole and are noisy).

The bearing phi_t comes from the epipoles.  Where the front end could not measure them on a
frame (status ``PHI_T_HELD``: too few off-plane matches or too little parallax; it holds the
last value, which goes stale as the robot moves) and the offsets put the robot farther than
``bearing_from_h_m`` from the target, the law uses instead the bearing read from H,
phi_t_hat = -atan(g13 / (alpha_x (g33 - 1))), which is exact whatever n_z / d
(``derivation/extended.py``); nearer, where that ratio of two vanishing offsets is noise, the
held value is kept.  The frames where it does are recorded (``bearing_from_h``).

**A camera off the axle** (``camera_offset``, by default the simulated world's): only the axle
moves along the heading, so the law steers the axle, not the camera.  Its offsets come from
(h13, h33, phi) by identities (7) of the offset model (``generated.offset.state_from_outputs``,
with the assumed n_z / d and offset), its bearing is -atan(x_hat / z_hat) of those, read from
H on every frame beyond ``bearing_from_h_m`` of the target and held nearer (the epipoles give
the camera's bearing, not the axle's), and the final phase is eq. (9) of the offset model.
The phases' laws are the same derivation on that model (``derivation/extended.py``, the
``_offset`` functions).  With the camera on the axle these are the laws above, to rounding;
the law then uses the functions above, unchanged.

Switches (each needs a condition the other side cannot meet at once: no chattering; stated
once in ``derivation/extended_phases.py`` and emitted to Python and C):

* start: home if |phi_t| < ``bearing_home_ahead`` (target ahead, z_hat < 0) or
  ``bearing_home_behind`` (behind), else cross;
* cross -> home: the same bearing condition with |z_hat| > 2 ``z_final`` (not at the
  target), or z_hat > ``z_cap`` (so far past the target that the scene is close);
* home -> align: within ``z_final`` of the target's depth with |h13| >= ``h13_final`` (it
  arrives misaligned) and |x_hat| < ``x_align``;
* home -> cross: the robot has room ahead (z_hat < ``z_cap`` - ``z_room``) and either
  |phi_t| > ``bearing_abort`` (the bearing grew: homing cannot finish) or it arrives
  misaligned farther than ``x_align`` from the axis;
* home -> final: |z_hat| < ``z_final`` and |h13| < ``h13_final``;
* align -> final: |z_hat| < ``z_settle`` (whatever h13: the pursuit stops at the target's
  depth, v -> 0, and the final phase turns what heading error is left).  Final is the last
  phase.

Bounded commands by construction: |v| <= v_max and |omega| <= omega_f + omega_c = omega_max in
cross and home (omega_f = v_max / ell is the largest rate of their heading references), and
|omega| < |v| omega_max / v_max in align; the final phase starts with |h13| < ``h13_final``
and |z_hat| < ``z_final`` (from align: |z_hat| < ``z_settle`` and the small heading the
pursuit leaves), where its commands are below the bounds and then decay.  A last
ratio-keeping saturation catches what the design does not (noise, a wrong n_z / d); the frames
where it acts are recorded (``saturated``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from homovis.controllers import extended_kernel
from homovis.controllers.interface import (
    Command,
    ControlContext,
    FrameRecord,
    guarded_commands,
    held_axle_bearing,
    no_desired,
    saturation_scale,
)
from homovis.controllers.near_goal import NearGoalManoeuvre, checked_manoeuvre, pose_from_frame
from homovis.core.compiled import field_vector
from homovis.core.validation import InputError, require_bounds, require_in_range, require_offset
from homovis.generated import extended as laws
from homovis.generated import extended_phases as switching
from homovis.generated import offset as offset_model
from homovis.generated.statuses import Status
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX
from homovis.model.scene import DEFAULT_PLANE_DISTANCE_M, DEFAULT_PLANE_NORMAL_Z

WAITING, CROSS, HOME, FINAL, ALIGN = (
    switching.WAITING,
    switching.CROSS,
    switching.HOME,
    switching.FINAL,
    switching.ALIGN,
)
PHASE_NAMES = {CROSS: "cross", HOME: "home", ALIGN: "align", FINAL: "final"}
DEFAULT_DURATION_S = 150.0


@dataclass(frozen=True)
class ExtendedControl:
    """Bounds, gains and switching thresholds of the wide-basin law (module docstring).

    Parameters
    ----------
    alpha_x : float
        The focal length it assumes [px].
    n_z, d : float
        Its estimate of the plane (only n_z / d is used) [-], [m].
    v_max : float
        Speed bound [m/s].
    omega_max : float
        Turn-rate bound [rad/s]; must exceed omega_f = v_max / ell.
    ell : float
        Shortest look-ahead of the axis pursuit [m].
    phi_max : float
        The cross phase's heading bound [rad].
    phi_ahead, phi_behind : float
        The home phase's heading bound driving forward, and reversing [rad].
    k_h : float
        Heading-tracking gain [1/s].
    k_z : float
        The home phase's depth gain [1/s].
    kappa : float
        The home phase's bearing gain [-].
    k_13, k_33 : float
        The final phase's gains [1/s].
    ell_align : float
        The align phase's look-ahead 1 / k_e; its heading gain is k_psi = 4 k_e (critically
        damped per metre driven) [m].
    phi_align : float
        The align phase's heading bound [rad].
    bearing_home_ahead, bearing_home_behind : float
        |phi_t| below which a run homes with the target ahead, behind [rad].
    bearing_abort : float
        |phi_t| above which homing gives way to crossing [rad].
    z_final : float
        |z_hat| within which the final phase may start [m].
    h13_final : float
        |h13| below which the final phase may start [px].
    z_cap : float
        z_hat beyond which crossing stops [m].
    z_room : float
        Room ahead a run needs to cross again [m].
    x_align : float
        |x_hat| below which a run that arrives misaligned aligns in place instead of crossing
        again [m].
    z_settle : float
        |z_hat| within which the align phase gives way to the final phase [m].
    bearing_from_h_m : float
        Distance (of the offsets) beyond which a held phi_t gives way to the bearing read
        from H [m]; with a camera offset, within which the axle's bearing is held (module
        docstring).
    camera_offset : tuple of float or None
        (forward l_z, lateral l_x) [m] of the camera the law assumes; None: the simulated
        world's.  Not (0, 0): the offset-aware laws (module docstring).
    default_duration_s : float
        Run length unless told [s].
    near_goal : NearGoalManoeuvre or None
        What it does when it starts near the goal (``homovis.controllers.near_goal``);
        None: its own law from every start.
    """

    alpha_x: float = DEFAULT_ALPHA_X_PX  # the focal length it assumes [px]
    n_z: float = DEFAULT_PLANE_NORMAL_Z  # its estimate of the plane (n_z / d only)
    d: float = DEFAULT_PLANE_DISTANCE_M
    v_max: float = 0.5  # [m/s]
    omega_max: float = math.radians(20.0)  # [rad/s]
    ell: float = 3.0  # shortest look-ahead of the axis pursuit [m]; omega_f = v_max / ell
    phi_max: float = math.radians(40.0)  # cross phase's heading bound
    phi_ahead: float = math.radians(40.0)  # home phase's heading bound, driving forward
    phi_behind: float = math.radians(25.0)  # and reversing
    k_h: float = 1.0  # heading-tracking gain [1/s]
    k_z: float = 0.3  # home phase's depth gain [1/s]
    kappa: float = 1.0  # home phase's bearing gain [-]
    k_13: float = 0.5  # final phase's gains [1/s]
    k_33: float = 0.15
    ell_align: float = 0.6  # align phase's look-ahead [m]
    phi_align: float = math.radians(15.0)  # align phase's heading bound
    bearing_home_ahead: float = math.radians(15.0)
    bearing_home_behind: float = math.radians(6.0)
    bearing_abort: float = math.radians(45.0)
    z_final: float = 2.0  # [m]
    h13_final: float = 20.0  # [px]
    z_cap: float = 14.0  # [m] in front of the target
    z_room: float = 3.0  # [m]
    x_align: float = 0.3  # [m]
    z_settle: float = 0.1  # [m]
    bearing_from_h_m: float = 0.5  # [m] beyond it a held phi_t gives way to H's bearing
    default_duration_s: float = DEFAULT_DURATION_S  # what `homovis simulate` runs by default
    near_goal: NearGoalManoeuvre | None = field(default_factory=NearGoalManoeuvre)
    camera_offset: tuple[float, float] | None = None  # (forward, lateral) [m]; None: the world's

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "alpha_x": ALPHA_X_BOUND_PX,
        "n_z": (-1.0, -1e-6),
        "d": (1e-3, 1e4),
        "v_max": (1e-6, 100.0),
        "omega_max": (1e-6, 100.0),
        "ell": (1e-3, 1e3),
        **{name: (1e-6, 1e3) for name in ("k_h", "k_z", "kappa", "k_13", "k_33")},
        **{
            name: (1e-3, math.radians(80.0))
            for name in ("phi_max", "phi_ahead", "phi_behind", "phi_align")
        },
        "bearing_abort": (0.0, math.pi / 2),
        "z_final": (1e-6, 1e4),
        "h13_final": (1e-6, 1e5),
        "z_cap": (1e-6, 1e4),
        "z_room": (1e-6, 1e4),
        "x_align": (0.0, 1e4),
        "z_settle": (1e-6, 1e4),
        "ell_align": (1e-3, 1e3),
        "bearing_from_h_m": (0.0, 1e4),
        "default_duration_s": (1e-3, 1e5),
    }

    def __post_init__(self) -> None:
        require_bounds(self, self.BOUNDS)
        require_in_range("bearing_home_ahead", self.bearing_home_ahead, 0.0, self.bearing_abort)
        require_in_range("bearing_home_behind", self.bearing_home_behind, 0.0, self.bearing_abort)
        require_in_range("z_settle", self.z_settle, 0.0, self.z_final)
        object.__setattr__(self, "near_goal", checked_manoeuvre(self.near_goal))
        if self.camera_offset is not None:
            offset = require_offset("camera_offset", self.camera_offset)
            object.__setattr__(self, "camera_offset", offset)  # a tuple of floats
        if self.omega_f >= self.omega_max:
            raise InputError(
                f"v_max / ell must be < omega_max (the heading references' rate leaves room "
                f"for correction), got {self.omega_f:.4g} >= {self.omega_max:.4g} rad/s"
            )

    @property
    def name(self) -> str:
        """The registry name."""
        return "extended"

    @property
    def n_z_over_d(self) -> float:
        """The plane constant it assumes [1/m] (its one scene constant)."""
        return self.n_z / self.d

    @property
    def l_x(self) -> float:
        """The lateral camera offset it assumes [m] (0 while the world's is not yet known)."""
        return 0.0 if self.camera_offset is None else self.camera_offset[1]

    @property
    def l_z(self) -> float:
        """The forward camera offset it assumes [m] (0 while the world's is not yet known)."""
        return 0.0 if self.camera_offset is None else self.camera_offset[0]

    @property
    def offset_aware(self) -> bool:
        """Whether it assumes a camera off the axle (the offset-aware laws)."""
        return (self.l_x, self.l_z) != (0.0, 0.0)

    @property
    def omega_f(self) -> float:
        """Largest rate of the cross and home heading references [rad/s]."""
        return self.v_max / self.ell

    @property
    def k_e_align(self) -> float:
        """The align phase's lateral gain k_e = 1 / ell_align [1/m]."""
        return 1.0 / self.ell_align

    @property
    def k_psi_align(self) -> float:
        """The align phase's heading gain [1/m]: the derived k_psi = 4 k_e that makes it
        critically damped per metre (generated ``extended_align_heading_gain``)."""
        return float(laws.extended_align_heading_gain(self.k_e_align))

    @property
    def curvature_max(self) -> float:
        """The align phase's curvature bound omega_max / v_max [1/m]: |omega| <= omega_max."""
        return self.omega_max / self.v_max

    @property
    def omega_c(self) -> float:
        """Largest heading correction [rad/s]: what omega_max leaves."""
        return self.omega_max - self.omega_f

    def start(self, runs: int, context: ControlContext) -> ExtendedSteering:
        """The law's state for a batch of runs (the controller contract).

        Parameters
        ----------
        runs : int
            Runs that share the clock.
        context : ControlContext
            What the loop tells the controller: the world's camera offset, which it assumes
            unless told another.

        Returns
        -------
        ExtendedSteering
        """
        if self.camera_offset is None:
            return ExtendedSteering(replace(self, camera_offset=context.camera_offset), runs)
        return ExtendedSteering(self, runs)

    def offsets(self, h13: ArrayLike, h33: ArrayLike, phi: ArrayLike) -> tuple:
        """(x_hat, z_hat) [m] it steers by: the camera's, or the axle's with an offset.

        Parameters
        ----------
        h13, h33, phi : array_like
            Measured [px], [-], [rad].

        Returns
        -------
        tuple
            (x_hat, z_hat) [m].
        """
        if self.offset_aware:
            return offset_model.state_from_outputs(
                h13, h33, phi, self.alpha_x, self.n_z, self.d, self.l_x, self.l_z
            )
        return laws.offsets_from_entries(h13, h33, phi, self.alpha_x, self.n_z, self.d)

    def cross(self, h13: ArrayLike, h33: ArrayLike, phi: ArrayLike) -> tuple:
        """The cross phase's law with these gains (generated ``extended_cross``).

        Parameters
        ----------
        h13, h33, phi : array_like
            Measured [px], [-], [rad].

        Returns
        -------
        tuple
            (v [m/s], omega [rad/s], phi_d [rad]).
        """
        if self.offset_aware:
            return laws.extended_cross_offset(
                h13, h33, phi, self.alpha_x, self.n_z, self.d, self.l_x, self.l_z, self.v_max,
                self.ell, self.phi_max, self.omega_c, self.k_h,
            )  # fmt: skip
        return laws.extended_cross(
            h13, h33, phi, self.alpha_x, self.n_z, self.d, self.v_max, self.ell, self.phi_max,
            self.omega_c, self.k_h,
        )  # fmt: skip

    def home(
        self, h13: ArrayLike, h33: ArrayLike, phi: ArrayLike, phi_t: ArrayLike, bound: ArrayLike
    ) -> tuple:
        """The home phase's law with heading bound ``bound`` (generated ``extended_home``).

        Parameters
        ----------
        h13, h33, phi, phi_t : array_like
            Measured [px], [-], [rad], [rad] (with an offset, phi_t is the axle's bearing).
        bound : array_like
            The heading bound [rad]: ``phi_ahead`` or ``phi_behind``.

        Returns
        -------
        tuple
            (v [m/s], omega [rad/s], phi_d [rad]).
        """
        if self.offset_aware:
            return laws.extended_home_offset(
                h13, h33, phi, phi_t, self.alpha_x, self.n_z, self.d, self.l_x, self.l_z,
                self.v_max, self.omega_f, self.omega_c, self.k_h, self.k_z, self.kappa, bound,
            )  # fmt: skip
        return laws.extended_home(
            h13, h33, phi, phi_t, self.alpha_x, self.n_z, self.d, self.v_max, self.omega_f,
            self.omega_c, self.k_h, self.k_z, self.kappa, bound,
        )  # fmt: skip

    def align(
        self,
        h13: ArrayLike,
        h33: ArrayLike,
        phi: ArrayLike,
        direction: ArrayLike,
        margin: ArrayLike,
    ) -> tuple:
        """The align phase's law (generated ``extended_align``): the line pursuit at the
        approach speed, omega = v curvature.

        Parameters
        ----------
        h13, h33, phi : array_like
            Measured [px], [-], [rad].
        direction : array_like
            +1 forward (target ahead), -1 reversing [-].
        margin : array_like
            Largest angle between the heading reference and the scene's bearing [rad]: the
            home phase's heading bound in that direction.

        Returns
        -------
        tuple
            (v [m/s], omega [rad/s], phi_d [rad]).
        """
        gains = (
            self.v_max, self.k_z, self.k_e_align, self.k_psi_align, self.phi_align, margin,
            self.curvature_max,
        )  # fmt: skip
        if self.offset_aware:
            return laws.extended_align_offset(
                h13, h33, phi, self.alpha_x, self.n_z, self.d, self.l_x, self.l_z, direction,
                *gains,
            )  # fmt: skip
        return laws.extended_align(h13, h33, phi, self.alpha_x, self.n_z, self.d, direction, *gains)

    def final(self, h13: ArrayLike, h33: ArrayLike) -> tuple:
        """The final phase's law: eq. (9) with nu = -k (y - y*) (generated ``extended_final``,
        or ``extended_final_offset`` of the offset model).

        Parameters
        ----------
        h13, h33 : array_like
            Measured [px], [-].

        Returns
        -------
        tuple
            (v [m/s], omega [rad/s]).
        """
        if self.offset_aware:
            return laws.extended_final_offset(
                h13, h33, self.alpha_x, self.n_z, self.d, self.l_x, self.l_z, self.k_13, self.k_33
            )
        return laws.extended_final(h13, h33, self.alpha_x, self.n_z, self.d, self.k_13, self.k_33)


class ExtendedSteering:
    """The phase of each run, advanced by the image conditions of the module docstring.

    Parameters
    ----------
    control : ExtendedControl
        The gains and thresholds.
    runs : int
        Runs that share the clock.
    compiled : bool
        One compiled call per frame (``homovis.controllers.extended_kernel``); False: the
        NumPy reference, which gives the same commands.
    """

    def __init__(self, control: ExtendedControl, runs: int, compiled: bool = True) -> None:
        self.control = control
        self.compiled = compiled
        self.phase = np.full(runs, WAITING, dtype=np.int64)
        # with a camera offset: the axle's bearing of the last frame, held near the target
        self.axle_bearing = np.full(runs, np.nan)
        self._has_axle_bearing = False  # set after the first frame
        self._settings = field_vector(control, extended_kernel.SETTINGS)
        self.near_goal = None if control.near_goal is None else control.near_goal.start()

    def step(self, frame: FrameRecord) -> Command:
        """One frame's commands: the phase switches, then the phase's law, bounded.

        Parameters
        ----------
        frame : FrameRecord
            The frame's measurements.

        Returns
        -------
        Command
            Diagnostics ``saturated``, ``phi_d``, ``phase`` and ``bearing_from_h`` per run.
        """
        c = self.control
        v, omega, heading, saturated, from_h, status = (
            self._compiled(frame) if self.compiled else self._reference(frame)
        )
        diagnostics = {
            "saturated": saturated,
            "phi_d": heading,
            "phase": self.phase.copy(),
            "bearing_from_h": from_h,
        }
        command = Command(v, omega, status, self.phase.copy(), no_desired(len(v)), diagnostics)
        if self.near_goal is None:
            return command
        return self.near_goal.apply(
            frame, lambda: pose_from_frame(frame, c.alpha_x, c.n_z_over_d), command
        )

    def _compiled(self, frame: FrameRecord) -> tuple[np.ndarray, ...]:
        """(v, omega, phi_d, saturated, bearing_from_h, status) from one compiled call."""
        h13 = np.ascontiguousarray(frame.h13, dtype=float)
        h33, phi, phi_t = (
            np.ascontiguousarray(a, dtype=float) for a in (frame.h33, frame.phi, frame.phi_t)
        )
        started = np.ascontiguousarray(frame.started, dtype=bool)
        held = np.ascontiguousarray(frame.status == Status.PHI_T_HELD)
        out, status = np.empty((5, len(h13))), np.empty(len(h13), np.int64)
        extended_kernel.extended_step(
            self.phase, self._settings, started, h13, h33, phi, phi_t, held,
            self.axle_bearing, self._has_axle_bearing, out, status,
        )  # fmt: skip
        self._has_axle_bearing = True
        return out[0], out[1], out[2], out[3] == 1.0, out[4] == 1.0, status

    def _reference(self, frame: FrameRecord) -> tuple[np.ndarray, ...]:
        """(v, omega, phi_d, saturated, bearing_from_h, status) from the NumPy path."""
        c = self.control
        if c.offset_aware:
            bearing, held, x_hat, z_hat = held_axle_bearing(
                frame.h13, frame.h33, frame.phi, (c.alpha_x, c.n_z, c.d, c.l_x, c.l_z),
                self.axle_bearing if self._has_axle_bearing else None, c.bearing_from_h_m,
            )  # fmt: skip
            self.axle_bearing, self._has_axle_bearing, from_h = bearing, True, ~held
        else:
            x_hat, z_hat = c.offsets(frame.h13, frame.h33, frame.phi)
            bearing, from_h = self._bearing(frame, x_hat, z_hat)
        following = self._next_phase(frame, bearing, x_hat, z_hat)
        self.phase = np.where(frame.started, following, WAITING)
        v, omega, heading = self._commands(frame, bearing, z_hat)
        v, omega, status = guarded_commands(v, omega)
        scale = saturation_scale(v, omega, c.v_max, c.omega_max)
        return v / scale, omega / scale, heading, scale > extended_kernel.SATURATED, from_h, status

    def _bearing(
        self, frame: FrameRecord, x_hat: np.ndarray, z_hat: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(phi_t the law uses [rad], where it is H's): the module docstring's rule."""
        c = self.control
        from_h = (frame.status == Status.PHI_T_HELD) & (np.hypot(x_hat, z_hat) > c.bearing_from_h_m)
        with np.errstate(all="ignore"):  # at g33 = 1 the ratio is infinite: +-90 deg
            read = laws.bearing_from_entries(frame.h13, frame.h33, frame.phi, c.alpha_x)
        return np.where(from_h, read, frame.phi_t), from_h

    def _next_phase(
        self, frame: FrameRecord, bearing: np.ndarray, x_hat: np.ndarray, z_hat: np.ndarray
    ) -> np.ndarray:
        """Each run's phase after this frame's switches (the generated rules)."""
        c = self.control
        return switching.next_phase(
            self.phase,
            frame.h13,
            bearing,
            z_hat,
            x_hat,
            c.bearing_home_ahead,
            c.bearing_home_behind,
            c.bearing_abort,
            c.z_final,
            c.h13_final,
            c.z_cap,
            c.z_room,
            c.x_align,
            c.z_settle,
        )

    def _commands(
        self, frame: FrameRecord, bearing: np.ndarray, z_hat: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(v, omega, phi_d) of each run's phase (phi_d NaN in the final phase)."""
        c, f = self.control, frame
        with np.errstate(all="ignore"):  # a non-finite command is caught by the caller
            v_cross, omega_cross, heading_cross = c.cross(f.h13, f.h33, f.phi)
            bound = np.where(z_hat < 0, c.phi_ahead, c.phi_behind)
            v_home, omega_home, heading_home = c.home(f.h13, f.h33, f.phi, bearing, bound)
            v_final, omega_final = c.final(f.h13, f.h33)
            direction = np.where(z_hat < 0, 1.0, -1.0)
            v_align, omega_align, heading_align = c.align(f.h13, f.h33, f.phi, direction, bound)
        phases = (CROSS, HOME, ALIGN, FINAL)
        chosen = [self.phase == p for p in phases]
        v = np.select(chosen, [v_cross, v_home, v_align, v_final], 0.0)
        omega = np.select(chosen, [omega_cross, omega_home, omega_align, omega_final], 0.0)
        heading = np.select(chosen[:3], [heading_cross, heading_home, heading_align], np.nan)
        return v, omega, heading

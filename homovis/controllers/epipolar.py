"""The epipole-based baseline: align with the target's axis on the epipoles, approach on the
homography's scale error, rotate to the final heading.

A scheme of the family of Mariottini, Oriolo and Prattichizzo ("Image-based visual servoing
for nonholonomic mobile robots using epipolar geometry", IEEE Trans. Robotics 23(1):87-100,
2007): their first step zeros the epipoles with an approximate input-output linearization,
which aligns the robot with the target's optical axis, and their second translates along it on
the image features.  The published scheme needs no scene structure; here the epipoles come
from the same plane-parallax estimator as the paper's law, and the steps are:

1. **turn** (v = 0, omega = -k_c a_c) until the current epipole is centred, |a_c| < the turn
   tolerance: the robot faces the target camera's centre;
2. **drive** (v = k_v (h33 - 1) clipped to v_max, omega = -k_s (a_c + lambda a_t)) until
   |h33 - 1| < the h33 tolerance: the steering turns the robot across the line to the
   target (a_c = -lambda a_t) so that the target epipole a_t, the robot's bearing from the
   target's axis, decays while the robot approaches; h33 - 1 = (n_z / d) z on the target's
   axis, so its sign also makes the robot reverse towards a target behind it;
3. **rotate** (v = 0, omega = -k_phi phi) to the final heading, phi from the front end
   (from H's first column once the epipoles are unreliable).

The epipole angles are a_t = -phi_t and a_c = phi - phi_t (mod pi), from the front end's
angles (``homovis.core.angles``), so the values the front end holds near the target are the ones
used.  The laws are derived and emitted (``derivation/baselines.py``, whose docstring gives
the steering's Lyapunov argument: s = a_c + lambda a_t is ultimately bounded, not zeroed,
since the distance to the target is unknown to an epipole scheme).  Phases only advance.
Epipoles are defined up to sign: a target straight behind looks like a target straight ahead,
which this scheme cannot tell apart (the report's target-behind grid shows the cost).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from homovis.controllers import epipolar_kernel
from homovis.controllers.interface import (
    Command,
    ControlContext,
    FrameRecord,
    guarded_commands,
    no_desired,
)
from homovis.controllers.near_goal import NearGoalManoeuvre, checked_manoeuvre, pose_from_frame
from homovis.core.angles import wrap_half_turn
from homovis.core.compiled import field_vector
from homovis.core.validation import require_bounds
from homovis.generated import baselines
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX

TURN, DRIVE, ROTATE = epipolar_kernel.TURN, epipolar_kernel.DRIVE, epipolar_kernel.ROTATE


@dataclass(frozen=True)
class EpipolarControl:
    """Gains and switching tolerances of the epipolar scheme (module docstring).

    Parameters
    ----------
    k_c : float
        Turn gain [1/s].
    k_s : float
        Steering gain [1/s].
    lambda_t : float
        Weight of the target epipole in the steering output [-].
    k_v : float
        Speed per unit of h33 - 1 [m/s].
    k_phi : float
        Final-rotation gain [1/s].
    v_max : float
        Speed limit [m/s].
    turn_tolerance : float
        |a_c| that ends the turn [rad].
    h33_tolerance : float
        |h33 - 1| that ends the approach [-].
    alpha_x : float
        The focal length its front end assumes [px].
    default_duration_s : float
        Run length unless told [s]; at 100 s it is still 0.18 m short of the target from
        (-10, -25, -5 deg).
    near_goal : NearGoalManoeuvre or None
        What it does when it starts near the goal (``homovis.controllers.near_goal``);
        None: its own law from every start.
    """

    k_c: float = 0.5  # turn gain [1/s]
    k_s: float = 0.5  # steering gain [1/s]
    lambda_t: float = 1.0  # weight of the target epipole in the steering output [-]
    k_v: float = 1.5  # speed per unit of h33 - 1 [m/s]
    k_phi: float = 0.5  # final-rotation gain [1/s]
    v_max: float = 0.5  # [m/s]
    turn_tolerance: float = math.radians(1.0)  # |a_c| that ends the turn [rad]
    h33_tolerance: float = 2e-4  # |h33 - 1| that ends the approach
    alpha_x: float = DEFAULT_ALPHA_X_PX  # the focal length its front end assumes [px]
    default_duration_s: float = 150.0  # [s]: at 100 s it is still 0.18 m short of the target
    near_goal: NearGoalManoeuvre | None = field(default_factory=NearGoalManoeuvre)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        **{name: (1e-6, 1e3) for name in ("k_c", "k_s", "lambda_t", "k_v", "k_phi")},
        "v_max": (1e-6, 100.0),
        "turn_tolerance": (1e-9, math.pi / 2),
        "h33_tolerance": (1e-12, 1.0),
        "alpha_x": ALPHA_X_BOUND_PX,
        "default_duration_s": (1e-3, 1e5),
    }

    def __post_init__(self) -> None:
        require_bounds(self, self.BOUNDS)
        object.__setattr__(self, "near_goal", checked_manoeuvre(self.near_goal))

    @property
    def name(self) -> str:
        """The registry name."""
        return "epipolar"

    @property
    def n_z_over_d(self) -> None:
        """It assumes no plane constant (it acts on the epipoles and h33 - 1 alone)."""
        return None

    def start(self, runs: int, context: ControlContext) -> EpipolarSteering:
        """The scheme's state for a batch of runs (the controller contract).

        Parameters
        ----------
        runs : int
            Runs that share the clock.
        context : ControlContext
            What the loop tells the controller (it needs none of it).

        Returns
        -------
        EpipolarSteering
        """
        return EpipolarSteering(self, runs)


class EpipolarSteering:
    """The scheme's phase per run, advanced by the image conditions of the module docstring.

    Parameters
    ----------
    control : EpipolarControl
        The gains.
    runs : int
        Runs that share the clock.
    compiled : bool
        One compiled call per frame (``homovis.controllers.epipolar_kernel``); False: the
        NumPy reference, which gives the same commands.
    """

    def __init__(self, control: EpipolarControl, runs: int, compiled: bool = True) -> None:
        self.control = control
        self.compiled = compiled
        self.phase = np.full(runs, TURN, dtype=np.int64)
        self._settings = field_vector(control, epipolar_kernel.SETTINGS)
        self.near_goal = None if control.near_goal is None else control.near_goal.start()

    def step(self, frame: FrameRecord) -> Command:
        """One frame's commands.

        Parameters
        ----------
        frame : FrameRecord
            The frame's measurements.

        Returns
        -------
        Command
            Phase 1 turn, 2 drive, 3 rotate; (0, 0) and ``NON_FINITE`` where a command is not
            finite.
        """
        c = self.control
        v, omega, status, phase = self._compiled(frame) if self.compiled else self._reference(frame)
        command = Command(v, omega, status, phase, no_desired(len(frame.h13)))
        if self.near_goal is None:
            return command
        # it assumes no plane: the manoeuvre's own constant scales its pose estimate
        assumed = self.near_goal.manoeuvre.n_z_over_d_if_unknown
        return self.near_goal.apply(
            frame, lambda: pose_from_frame(frame, c.alpha_x, assumed), command
        )

    def _compiled(self, frame: FrameRecord) -> tuple[np.ndarray, ...]:
        """(v, omega, status, phase) from one call of the compiled step."""
        h33, phi, phi_t = (
            np.ascontiguousarray(a, dtype=float) for a in (frame.h33, frame.phi, frame.phi_t)
        )
        started = np.ascontiguousarray(frame.started, dtype=bool)
        out = np.empty((2, len(h33)))
        status, phase = np.empty(len(h33), np.int64), np.empty(len(h33), np.int64)
        epipolar_kernel.epipolar_step(
            self.phase, self._settings, started, h33, phi, phi_t, out, status, phase
        )
        return out[0], out[1], status, phase

    def _reference(self, frame: FrameRecord) -> tuple[np.ndarray, ...]:
        """(v, omega, status, phase) from the NumPy path."""
        c = self.control
        a_t = -frame.phi_t
        a_c = wrap_half_turn(frame.phi - frame.phi_t)
        started = frame.started
        turned = started & (self.phase == TURN) & (np.abs(a_c) < c.turn_tolerance)
        self.phase = np.where(turned, DRIVE, self.phase)
        arrived = started & (self.phase == DRIVE) & (np.abs(frame.h33 - 1.0) < c.h33_tolerance)
        self.phase = np.where(arrived, ROTATE, self.phase)
        v_turn, omega_turn = baselines.epipolar_turn(a_c, c.k_c)
        v_drive, omega_drive = baselines.epipolar_drive(
            a_c, a_t, frame.h33, c.k_s, c.lambda_t, c.k_v
        )
        v_rotate, omega_rotate = baselines.epipolar_rotate(frame.phi, c.k_phi)
        chosen = [self.phase == TURN, self.phase == DRIVE]
        v = np.select(chosen, [v_turn, np.clip(v_drive, -c.v_max, c.v_max)], v_rotate)
        omega = np.select(chosen, [omega_turn, omega_drive], omega_rotate)
        v, omega, status = guarded_commands(v, omega)
        return v, omega, status, np.where(started, self.phase, 0)

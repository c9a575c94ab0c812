"""Pose-based baselines: the polar-coordinate regulator of Aicardi et al. on a pose from H, or
on the true pose.

* ``decomposition``: each frame's H (the same front end as the paper's law) is decomposed with
  the controller's K and full plane estimate (n, d), giving the camera pose (x, z, phi): Malis
  and Vargas' method compiled for the whole batch (``homovis.vision.decomposition.decompose_runs``),
  which chooses as OpenCV's calls do (``decompose``, the reference of the tests);
* ``pose-oracle``: the same regulator fed the true pose (simulation only), which separates
  what is lost to vision from what is lost to control.

The regulator (Aicardi, Casalino, Bicchi, Balestrino, IEEE Robotics & Automation Magazine
2(1):27-35, 1995), derived in ``derivation/baselines.py`` and emitted to
``homovis.generated.baselines``: from the polar coordinates (rho, alpha, psi) of the pose,
v = k rho cos(alpha), omega = k_alpha alpha + k (sin(alpha) cos(alpha) / alpha)(alpha + h psi),
with V = (rho^2 + alpha^2 + h psi^2) / 2 and V' = -k rho^2 cos(alpha)^2 - k_alpha alpha^2 <= 0
for any k > 0 at each instant.  The runtime takes k = min(k_rho, v_max / rho), so |v| <= v_max
by construction and V' <= 0 still holds.  The regulator drives forward or backward (the sign
of cos alpha), so a target behind is reached by turning around or reversing.

With a camera off the axle (the world's offset, ``SimulationSettings.camera_offset``), the
decomposed camera pose is moved to the axle (generated ``offset.camera_centre``) before
regulating: the unicycle's kinematics hold for the axle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from homovis.controllers import pose_regulation_kernel
from homovis.controllers.interface import (
    Command,
    ControlContext,
    FrameRecord,
    guarded_commands,
    no_desired,
)
from homovis.controllers.near_goal import NearGoalManoeuvre, checked_manoeuvre, pose_from_frame
from homovis.core.angles import wrap_angle
from homovis.core.compiled import field_vector
from homovis.core.validation import InputError, require_bounds, require_choice, require_finite
from homovis.generated import baselines, offset
from homovis.generated.statuses import Status
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX
from homovis.model.scene import DEFAULT_PLANE_DISTANCE_M, default_normal
from homovis.model.truth import camera_pose
from homovis.vision.decomposition import decompose_runs
from homovis.vision.decomposition_kernels import wrong_choices

SOURCES = {"decomposition": "decomposition", "oracle": "pose-oracle"}
# A chosen solution counts as the wrong one when its pose is this far from the candidate
# closest to the true pose (near the target the candidates coincide: no ambiguity to count).
WRONG_SOLUTION_M = 0.05
WRONG_SOLUTION_RAD = math.radians(2.0)


@dataclass(frozen=True)
class PoseRegulator:
    """The polar-coordinate regulator of Aicardi et al. (1995): its gains, where its pose comes
    from, and what it knows of the camera.

    Parameters
    ----------
    source : str
        ``decomposition`` (the pose from the Malis-Vargas decomposition of H, as OpenCV
        computes it) or ``oracle`` (the true pose).
    k_rho, k_alpha : float
        Gains [1/s].
    h_psi : float
        Weight of the final heading [-].
    v_max : float
        Speed bound [m/s]: k_rho is lowered to v_max / rho far from the target.
    alpha_x : float
        The focal length it assumes [px].
    plane_normal : tuple of float
        The plane's unit normal, as known to the decomposition.
    d : float
        Its estimate of the plane distance [m].
    default_duration_s : float
        Run length unless told [s]; at 100 s it ends 0.8-3.3 cm off.
    near_goal : NearGoalManoeuvre or None
        What it does when it starts near the goal (``homovis.controllers.near_goal``);
        None: its own law from every start.
    """

    source: str = "decomposition"  # "decomposition" (from H) or "oracle" (the true pose)
    k_rho: float = 0.1  # [1/s]
    k_alpha: float = 0.3  # [1/s]
    h_psi: float = 2.0  # [-]
    v_max: float = 0.5  # [m/s]: k_rho is lowered to v_max / rho far from the target
    alpha_x: float = DEFAULT_ALPHA_X_PX  # the focal length it assumes [px]
    plane_normal: tuple[float, float, float] = field(default_factory=default_normal)
    d: float = DEFAULT_PLANE_DISTANCE_M  # its estimate of the plane distance [m]
    default_duration_s: float = 150.0  # [s]: at 100 s it ends 0.8-3.3 cm off
    near_goal: NearGoalManoeuvre | None = field(default_factory=NearGoalManoeuvre)

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        **{name: (1e-6, 1e3) for name in ("k_rho", "k_alpha", "h_psi")},
        "v_max": (1e-6, 100.0),
        "alpha_x": ALPHA_X_BOUND_PX,
        "d": (1e-3, 1e4),
        "default_duration_s": (1e-3, 1e5),
    }

    def __post_init__(self) -> None:
        require_choice("source", self.source, sorted(SOURCES))
        require_bounds(self, self.BOUNDS)
        normal = require_finite("plane_normal", self.plane_normal)
        if normal.shape != (3,) or not math.isclose(float(np.linalg.norm(normal)), 1.0):
            raise InputError(f"plane_normal must be a unit 3-vector, got {self.plane_normal!r}")
        object.__setattr__(self, "plane_normal", tuple(float(n) for n in normal))
        object.__setattr__(self, "near_goal", checked_manoeuvre(self.near_goal))

    @property
    def name(self) -> str:
        """The registry name: ``decomposition`` or ``pose-oracle``."""
        return SOURCES[self.source]

    @property
    def n_z_over_d(self) -> float | None:
        """The plane constant its decomposition assumes [1/m]; None for the oracle."""
        return None if self.source == "oracle" else self.plane_normal[2] / self.d

    def start(self, runs: int, context: ControlContext) -> PoseRegulation:
        """The regulator's state for a batch of runs (the controller contract).

        Parameters
        ----------
        runs : int
            Runs that share the clock.
        context : ControlContext
            The world's camera offset is used.

        Returns
        -------
        PoseRegulation
        """
        return PoseRegulation(self, context.camera_offset)

    def command(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v, omega) of the regulator at the poses, from the emitted expressions.

        Parameters
        ----------
        pose : numpy.ndarray
            (R, 3) axle poses x [m], z [m], phi [rad].

        Returns
        -------
        tuple of numpy.ndarray
            (v [m/s], omega [rad/s]).
        """
        rho, alpha, psi = baselines.polar_coordinates(pose[:, 0], pose[:, 1], pose[:, 2])
        # at the target (a decomposition that reports a pure rotation) psi is undefined: take
        # the target's axis, psi = 0, so the regulator only turns to the heading
        at_target = rho == 0.0
        psi = np.where(at_target, 0.0, psi)
        alpha = np.where(at_target, wrap_angle(-pose[:, 2]), alpha)
        with np.errstate(divide="ignore", invalid="ignore"):
            gain = np.minimum(self.k_rho, self.v_max / rho)
        # sin(alpha) / alpha -> 1 at alpha = 0: any tiny alpha gives that limit in floating point
        alpha = np.where(alpha == 0.0, np.finfo(float).tiny, alpha)
        return baselines.aicardi_law(rho, alpha, psi, gain, self.k_alpha, self.h_psi)


class PoseRegulation:
    """The regulator over a batch of runs; records how often the decomposition picks a solution
    other than the one closest to the truth (``wrong_solution``).

    Parameters
    ----------
    regulator : PoseRegulator
        The gains.
    camera_offset : tuple of float
        The camera's (forward, lateral) offset from the axle [m].
    compiled : bool
        The regulator in one compiled call per frame (``pose_regulation_kernel``); False:
        ``PoseRegulator.command``, the NumPy reference, which gives the same commands.
    """

    def __init__(
        self, regulator: PoseRegulator, camera_offset: tuple[float, float], compiled: bool = True
    ) -> None:
        self.regulator = regulator
        self.camera_offset = camera_offset
        self.compiled = compiled
        self._settings = field_vector(regulator, pose_regulation_kernel.SETTINGS)
        self.near_goal = None if regulator.near_goal is None else regulator.near_goal.start()

    def step(self, frame: FrameRecord) -> Command:
        """One frame's commands.

        Parameters
        ----------
        frame : FrameRecord
            The frame's measurements (its H, or the true pose for the oracle).

        Returns
        -------
        Command
            (0, 0) and ``BAD_HOMOGRAPHY`` where no pose was decomposed.
        """
        runs = len(frame.h13)
        diagnostics = {}
        oracle = self.regulator.source == "oracle"
        true_pose = frame.true_pose
        if oracle and true_pose is None:
            raise InputError("the pose-oracle controller needs the true pose (simulation)")

        def near_pose() -> np.ndarray:
            return true_pose if true_pose is not None and oracle else self._planar_pose(frame)

        parked, parked_pose = np.zeros(runs, bool), None
        if self.near_goal is not None:
            parked, parked_pose = self.near_goal.update(frame.started, near_pose)
        if oracle:
            pose = near_pose()
        else:  # the manoeuvre's runs need no decomposition
            pose, diagnostics["wrong_solution"] = self._decomposed(frame, frame.started & ~parked)
        finite = np.isfinite(pose).all(-1)
        v, omega = self._command(pose, finite)
        v, omega, status = guarded_commands(v, omega, finite | parked, Status.BAD_HOMOGRAPHY)
        command = Command(v, omega, status, np.ones(runs, int), no_desired(runs), diagnostics)
        if self.near_goal is None:
            return command
        return self.near_goal.override(command, parked, parked_pose)

    def _command(self, pose: np.ndarray, finite: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v, omega) of the regulator at the ``finite`` poses (elsewhere anything, which the
        guard replaces): compiled (NaN from a NaN pose), or the NumPy reference (0 there)."""
        if not self.compiled:
            return self.regulator.command(np.where(finite[:, None], pose, 0.0))
        out = np.empty((2, len(pose)))
        pose_regulation_kernel.regulate(
            np.ascontiguousarray(pose, dtype=float), self._settings, out
        )
        return out[0], out[1]

    def _planar_pose(self, frame: FrameRecord) -> np.ndarray:
        """The pose the near-goal manoeuvre steers by for the decomposition: the planar estimate
        from H's entries (near the target the decomposition is ill-conditioned)."""
        law = self.regulator
        return pose_from_frame(frame, law.alpha_x, law.plane_normal[2] / law.d)

    def _decomposed(self, frame: FrameRecord, runs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The axle pose of each of ``runs`` from its H (NaN elsewhere), and whether the chosen
        solution is the wrong one."""
        law = self.regulator
        matches = None
        if frame.plane_inliers is not None and frame.target_plane_px is not None:
            assert frame.current_plane_px is not None
            matches = (frame.target_plane_px, frame.current_plane_px, frame.plane_inliers)
        found = decompose_runs(frame.H, law.alpha_x, law.plane_normal, law.d, runs, matches)
        wrong = np.zeros(len(frame.h13), bool)
        if frame.true_pose is not None:
            truth = camera_pose(frame.true_pose, self.camera_offset)
            wrong = wrong_choices(
                found.candidates, found.chosen, truth, WRONG_SOLUTION_M, WRONG_SOLUTION_RAD
            )
        return self._axle(found.poses), wrong

    def _axle(self, camera: np.ndarray) -> np.ndarray:
        """The axle pose under a camera pose, for the world's camera offset."""
        forward, lateral = self.camera_offset
        if forward == 0 and lateral == 0:
            return camera
        zeros = np.zeros(len(camera))
        moved_x, moved_z = offset.camera_centre(zeros, zeros, camera[:, 2], lateral, forward)
        return np.stack([camera[:, 0] - moved_x, camera[:, 1] - moved_z, camera[:, 2]], -1)

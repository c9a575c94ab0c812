"""The controller interface: what a controller gets each frame, what it returns, and the registry.

A controller is two small objects:

* its **settings**, a frozen dataclass with a ``name`` (its registry key) and
  ``start(runs, settings) -> state``; it goes into ``SimulationSettings.controller``,
  sweeps, JSON files and the CLI;
* its **state** for a batch of runs, with one method ``step(frame) -> Command``: what it
  captured at the start, its phase, its filters.

Each frame the simulation hands the state a ``FrameRecord`` (everything the vision front end
measured, the time since each run's first valid frame and, in simulation only, the true pose
for oracle baselines) and applies the ``Command``.  The simulation, not the controller,
stops a run whose frame has a stopping status or that has not started.

Adding a controller = one module with its settings and state classes, one
``register_controller`` call, and its tests (``tests/test_controller_interface.py`` shows a
controller written in a few lines).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from homovis.validation import InputError

if TYPE_CHECKING:
    from homovis.simulation import SimulationSettings


@dataclass(frozen=True)
class FrameRecord:
    """One processed frame for a batch of runs; arrays have the runs first."""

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
        """Runs that have had a valid frame (their controllers run)."""
        return self.t >= 0


@dataclass(frozen=True)
class Command:
    """What a controller's ``step`` returns, per run."""

    v: np.ndarray  # [m/s]
    omega: np.ndarray  # [rad/s]
    status: np.ndarray  # Status codes (OK, or why the command is (0, 0))
    phase: np.ndarray  # the controller's own phase number per run (0: waiting)
    desired: dict[str, np.ndarray] = field(default_factory=dict)  # e.g. h13_d, h33_d, recorded
    # anything else per run the simulation records as a (K, R) series (e.g. wrong_solution)
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)


class ControllerState(Protocol):
    def step(self, frame: FrameRecord) -> Command: ...


class ControllerSettings(Protocol):
    @property
    def name(self) -> str: ...

    def start(self, runs: int, settings: SimulationSettings) -> ControllerState: ...


@dataclass(frozen=True)
class Registered:
    """A registry entry: the settings class, and the fields that make it this controller."""

    name: str
    settings_type: type
    fixed: dict[str, Any]


CONTROLLERS: dict[str, Registered] = {}


def register_controller(name: str, settings_type: type, **fixed: Any) -> None:
    """Make ``settings_type(**fixed, **options)`` available as controller ``name``."""
    if name in CONTROLLERS and CONTROLLERS[name] != Registered(name, settings_type, fixed):
        raise InputError(f"a different controller is already registered as {name!r}")
    CONTROLLERS[name] = Registered(name, settings_type, fixed)


def make_controller(name: str, **options: Any) -> ControllerSettings:
    """The settings of the registered controller ``name`` with ``options`` changed."""
    if name not in CONTROLLERS:
        raise InputError(f"controller must be one of {sorted(CONTROLLERS)}, got {name!r}")
    entry = CONTROLLERS[name]
    return entry.settings_type(**{**entry.fixed, **options})


def controller_record(controller: ControllerSettings) -> dict[str, Any]:
    """The settings as plain data with their registry name (for JSON)."""
    values = {f.name: getattr(controller, f.name) for f in fields(controller)}  # type: ignore[arg-type]
    return {"name": controller.name, **values}


def controller_from_record(record: dict[str, Any]) -> ControllerSettings:
    """The inverse of ``controller_record``."""
    values = dict(record)
    name = values.pop("name", None)
    if name not in CONTROLLERS:
        raise InputError(f"controller must be one of {sorted(CONTROLLERS)}, got {name!r}")
    return CONTROLLERS[name].settings_type(**values)


def saturation_scale(
    v: np.ndarray, omega: np.ndarray, v_max: float, omega_max: float
) -> np.ndarray:
    """The factor (>= 1) that (v, omega) are divided by to stay within (v_max, omega_max)
    with their ratio, the path's curvature, kept."""
    return np.maximum(1.0, np.maximum(np.abs(v) / v_max, np.abs(omega) / omega_max))


def no_desired(runs: int) -> dict[str, np.ndarray]:
    """The desired outputs of a controller that tracks none: NaN."""
    return {"h13_d": np.full(runs, np.nan), "h33_d": np.full(runs, np.nan)}

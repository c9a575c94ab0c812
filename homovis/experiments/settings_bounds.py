"""Every public settings class and the bounds it enforces at construction.

``python -m homovis.experiments.settings_bounds`` prints the Markdown table of
docs/reliability.md (its "Bounds" section); ``tests/cli/test_fuzz.py`` draws values for
every field listed here and checks that each class refuses what lies outside.
"""

from __future__ import annotations

from homovis.controllers.epipolar import EpipolarControl
from homovis.controllers.extended import ExtendedControl
from homovis.controllers.extended_car import ExtendedCarControl
from homovis.controllers.near_goal import NearGoalManoeuvre
from homovis.controllers.paper_law import Controller
from homovis.controllers.pose_regulation import PoseRegulator
from homovis.controllers.reeds_shepp import ReedsSheppOracle
from homovis.controllers.trajectories import TrajectoryOptions
from homovis.images.tracking import TrackerOptions
from homovis.model.camera import Camera
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import BOUNDS, SimulationSettings
from homovis.vision.frame import FrontEndOptions

# The classes a user constructs, each with its ``BOUNDS`` table (SimulationSettings': BOUNDS).
BOUNDED_SETTINGS: dict[type, dict[str, tuple[float, float]]] = {
    SimulationSettings: BOUNDS,
    TrajectoryOptions: TrajectoryOptions.BOUNDS,
    Camera: Camera.BOUNDS,
    Controller: Controller.BOUNDS,
    ExtendedControl: ExtendedControl.BOUNDS,
    ExtendedCarControl: ExtendedCarControl.BOUNDS,
    ReedsSheppOracle: ReedsSheppOracle.BOUNDS,
    Vehicle: Vehicle.BOUNDS,
    EpipolarControl: EpipolarControl.BOUNDS,
    PoseRegulator: PoseRegulator.BOUNDS,
    NearGoalManoeuvre: NearGoalManoeuvre.BOUNDS,
    FrontEndOptions: FrontEndOptions.BOUNDS,
    TrackerOptions: TrackerOptions.BOUNDS,
}


def bound_row(settings_type: type, name: str, bound: tuple[float, float]) -> str:
    """One row of the table.

    Parameters
    ----------
    settings_type : type
        The class.
    name : str
        The field.
    bound : tuple
        (low, high).

    Returns
    -------
    str
    """
    low, high = bound
    return f"| `{settings_type.__name__}` | `{name}` | {low:.10g} | {high:.10g} |"


def bounds_table() -> str:
    """The Markdown table of every bounded field.

    Returns
    -------
    str
    """
    rows = ["| class | field | smallest | largest |", "|---|---|---|---|"]
    for settings_type, bounds in BOUNDED_SETTINGS.items():
        rows += [bound_row(settings_type, name, bound) for name, bound in bounds.items()]
    return "\n".join(rows)


if __name__ == "__main__":
    print(bounds_table())

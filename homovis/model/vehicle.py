"""What the robot is: a unicycle that turns in place, or a car with a turning radius.

* ``unicycle`` (the paper's robot): any (v, omega).
* ``car``: the kinematic bicycle of ``derivation/car.py``, rear-axle reference point,
  wheelbase L, steering angle |delta| <= delta_max.  It moves as the unicycle with
  omega = v tan(delta) / L (the generated ``car.car_state_derivative``), so every arc it
  drives has curvature at most tan(delta_max) / L: the turning radius
  L / tan(delta_max).  It cannot turn while it stands.

The simulated world holds v and delta over a control period (zero-order hold), so a car
drives exact arcs, like the unicycle (``homovis.model.world.step``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from homovis.core.validation import require_bounds, require_choice
from homovis.generated import car

VEHICLES = ("unicycle", "car")
DEFAULT_WHEELBASE_M = 1.0
DEFAULT_MAX_STEER_RAD = math.atan(0.5)  # 26.565 deg: a turning radius of 2 wheelbases


@dataclass(frozen=True)
class Vehicle:
    """The robot's kind and, for a car, its steering geometry.

    Parameters
    ----------
    kind : str
        ``unicycle`` or ``car``.
    wheelbase_m : float
        A car's distance from the rear axle to the front axle [m] (unused for a unicycle).
    max_steer_rad : float
        A car's largest steering angle [rad], in (0, 80 deg].
    """

    kind: str = "unicycle"
    wheelbase_m: float = DEFAULT_WHEELBASE_M
    max_steer_rad: float = DEFAULT_MAX_STEER_RAD

    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "wheelbase_m": (0.05, 20.0),
        "max_steer_rad": (math.radians(1.0), math.radians(80.0)),
    }

    def __post_init__(self) -> None:
        require_choice("vehicle", self.kind, VEHICLES)
        require_bounds(self, self.BOUNDS)

    @property
    def turns_in_place(self) -> bool:
        """Whether any (v, omega) is reachable (a unicycle)."""
        return self.kind == "unicycle"

    @property
    def curvature_max(self) -> float:
        """The largest curvature of its path [1/m] (inf for a unicycle)."""
        if self.turns_in_place:
            return math.inf
        return float(car.car_curvature_of_steer(self.max_steer_rad, self.wheelbase_m))

    @property
    def turning_radius_m(self) -> float:
        """Its smallest turning radius [m] (0 for a unicycle)."""
        return 0.0 if self.turns_in_place else 1.0 / self.curvature_max

    def turn_rate(self, v: np.ndarray, steer: np.ndarray) -> np.ndarray:
        """omega = v tan(delta) / L of a car (derivation/car.py).

        Parameters
        ----------
        v : numpy.ndarray
            Speed [m/s].
        steer : numpy.ndarray
            Steering angle [rad], clipped to +-max_steer_rad.

        Returns
        -------
        numpy.ndarray
            [rad/s].
        """
        held = np.clip(steer, -self.max_steer_rad, self.max_steer_rad)
        return car.car_state_derivative(0.0, v, held, self.wheelbase_m)[2]

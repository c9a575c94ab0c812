"""Compile (or load from the cache) every kernel a default image loop uses: one second's loop
of each compiled controller (the car's on a car), and one with the observer.

Run: ``python benchmarks/warm_kernels.py``.  CI runs it beside the linters (``.ci/run``), so
that the tests' processes find the Numba cache filled; ``run_all.py`` times it with an empty
cache (the first call's compile).
"""

from __future__ import annotations

import numpy as np

from homovis.controllers.registry import make_controller
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import SimulationSettings, simulate

COMPILED_CONTROLLERS = ("published", "extended", "epipolar", "decomposition")
START = np.array([-5.0, -15.0, 0.1])
CAR = Vehicle("car", wheelbase_m=1.0)


def main() -> None:
    """One second's image loop of each compiled controller, and of the paper's law with the
    observer."""
    for name in COMPILED_CONTROLLERS:
        simulate(START, SimulationSettings(controller=make_controller(name), duration_s=1.0))
    car = make_controller("extended-car")
    simulate(START, SimulationSettings(controller=car, vehicle=CAR, duration_s=1.0))
    simulate(START, SimulationSettings(observer="ekf", duration_s=1.0))


if __name__ == "__main__":
    main()

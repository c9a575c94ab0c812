"""Compile (or load from the cache) every kernel a default image loop uses: one second's loop
of each compiled controller (the car's on a car), and one with the observer.

Run: ``python benchmarks/warm_kernels.py [image|controllers]``; without an argument, both
parts one after the other.  ``image`` is the image loop of the paper's law: the front end's
kernels, which every image run shares, and most of the compile time.  ``controllers`` is one
second of each other compiled controller and of the observer on exact measurements (their
kernels do not depend on the measurement), and the observer's plane covariance kernel.  CI
runs the two parts as two processes beside the linters (``.ci/run``), so that the tests'
processes find the Numba cache filled; ``run_all.py`` times the whole script with an empty
cache (the first call's compile).
"""

from __future__ import annotations

import argparse

import numpy as np

from homovis.controllers.registry import make_controller
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import SimulationSettings, simulate
from homovis.vision import covariance

COMPILED_CONTROLLERS = ("extended", "epipolar", "decomposition")
START = np.array([-5.0, -15.0, 0.1])
CAR = Vehicle("car", wheelbase_m=1.0)


def warm_image_loop() -> None:
    """One second's image loop of the paper's law (the front end's kernels and its own)."""
    simulate(START, SimulationSettings(duration_s=1.0))


def warm_controllers() -> None:
    """One second's exact loop of each other compiled controller, and of the paper's law with
    the observer."""
    for name in COMPILED_CONTROLLERS:
        controller = make_controller(name)
        simulate(START, SimulationSettings(controller, measurement="exact", duration_s=1.0))
    car = make_controller("extended-car")
    settings = SimulationSettings(car, measurement="exact", vehicle=CAR, duration_s=1.0)
    simulate(START, settings)
    simulate(START, SimulationSettings(measurement="exact", observer="ekf", duration_s=1.0))
    warm_plane_covariance()


def warm_plane_covariance() -> None:
    """The observer's plane covariance kernel, which exact measurements (no matches) skip: one
    frame of four matches, with the argument types of an image frame."""
    H, valid = np.eye(3)[None], np.ones((1, 4), bool)
    points = np.array([[[0.0, 0.0], [100.0, 0.0], [0.0, 100.0], [100.0, 100.0]]])
    out = (np.empty(1), np.empty((1, 6)))
    covariance.frame_noise_batch(H, points, valid, np.ones(1), 600.0, 0.05, out)


PARTS = {"image": warm_image_loop, "controllers": warm_controllers}  # in the order run alone


def main(argv: list[str] | None = None) -> None:
    """Warm one part, or both.

    Parameters
    ----------
    argv : list of str, optional
        ``[part]``; default both parts.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("part", nargs="?", choices=sorted(PARTS))
    part = parser.parse_args(argv).part
    for warm in [PARTS[part]] if part else PARTS.values():
        warm()


if __name__ == "__main__":
    main()

"""The Reeds-Shepp planner (rsplan) checked on closed-form cases and by driving its paths
with homovis's own kinematics, and the car's pose oracle that follows them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homovis.controllers.reeds_shepp import ReedsSheppOracle, drive, shortest_path
from homovis.model.vehicle import Vehicle
from homovis.model.world import step
from homovis.sim.run_metrics import run_records
from homovis.sim.simulation import SimulationSettings, simulate

RADII = (2.0, 5.0)


@pytest.mark.parametrize("radius", RADII)
def test_a_start_on_the_axis_drives_one_straight_segment(radius):
    for z, direction in ((-5.0, 1.0), (7.0, -1.0)):
        path = shortest_path(np.array([0.0, z, 0.0]), radius)
        assert path.total_length_m == pytest.approx(abs(z), abs=1e-9)
        assert list(path.direction) == [direction] and list(path.turn) == [0.0]


@pytest.mark.parametrize("radius", RADII)
@pytest.mark.parametrize("angle", [0.3, 0.8, 1.4])
@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_a_start_one_arc_from_the_goal_drives_that_arc(radius, angle, turn):
    """Drive back from the goal along an arc of radius R: the shortest path is the arc."""
    start = step("rigid", np.zeros(3), -radius * angle, -turn * angle, 1.0)
    path = shortest_path(start, radius)
    assert path.total_length_m == pytest.approx(radius * angle, abs=1e-9)
    assert list(path.turn) == [turn] and list(path.direction) == [1.0]


def _inverse(pose: np.ndarray) -> np.ndarray:
    """The goal's pose seen from ``pose`` (homovis coordinates)."""
    x, z, phi = pose
    c, s = math.cos(phi), math.sin(phi)
    return np.array([-(x * c + z * s), x * s - z * c, -phi])


@pytest.mark.parametrize("radius", RADII)
def test_mirror_image_and_reversed_problems_have_the_same_length(radius):
    rng = np.random.default_rng(3)
    for x, z, phi in rng.uniform([-10, -25, -np.pi], [10, 25, np.pi], (40, 3)):
        length = shortest_path(np.array([x, z, phi]), radius).total_length_m
        mirrored = shortest_path(np.array([-x, z, -phi]), radius).total_length_m
        reversed_ = shortest_path(_inverse(np.array([x, z, phi])), radius).total_length_m
        assert mirrored == pytest.approx(length, rel=1e-9)
        assert reversed_ == pytest.approx(length, rel=1e-9)
        assert length >= math.hypot(x, z) - 1e-9


@pytest.mark.parametrize("radius", RADII)
def test_every_path_driven_by_our_kinematics_ends_at_the_goal(radius):
    rng = np.random.default_rng(4)
    for start in rng.uniform([-10, -25, -np.pi], [10, 25, np.pi], (200, 3)):
        path = shortest_path(start, radius)
        assert path.cusps <= 2 and len(path.length_m) <= 5
        np.testing.assert_allclose(drive(start, path, radius), 0.0, atol=1e-9)


@pytest.mark.parametrize("wheelbase", [1.0, 2.5])
def test_the_oracle_drives_its_plan_to_the_goal(wheelbase):
    """Exact simulation: the oracle ends at the goal, with the planned length and cusps."""
    starts = np.array([[-10.0, -25.0, -0.09], [10.0, -5.0, -0.5], [5.0, 15.0, 0.3]])
    car = Vehicle("car", wheelbase)
    settings = SimulationSettings(
        controller=ReedsSheppOracle(), measurement="exact", vehicle=car, duration_s=150.0
    )
    result = simulate(starts, settings)
    records = run_records(result)
    assert result.final_position_error_m.max() < 1e-9
    assert result.final_orientation_error_deg.max() < 1e-7
    planned = result.diagnostics["planned_length_m"][-1]
    for run, record in enumerate(records):
        # path_length_m sums the chords between frames: a 5 cm step on an arc of radius 2 m
        # is 1.3e-6 m shorter than the arc (s^3 / 24 R^2), some 1e-5 of the length
        assert record["path_length_m"] == pytest.approx(planned[run], rel=5e-5)
        assert record["cusps"] == result.diagnostics["planned_cusps"][-1, run]
        assert record["max_abs_steer_deg"] == pytest.approx(math.degrees(car.max_steer_rad))

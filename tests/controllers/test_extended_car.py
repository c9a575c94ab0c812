"""The car controller: refused where it cannot drive, its limits by construction, the world's
arcs, and its targets from the paper's starts and a sample of the grid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homovis.controllers.extended_car import ExtendedCarControl
from homovis.controllers.interface import ControlContext, FrameRecord
from homovis.controllers.registry import make_controller
from homovis.core.validation import InputError
from homovis.experiments import car as cars
from homovis.experiments.attraction import attraction
from homovis.experiments.closed_loop import PAPER_STARTS
from homovis.generated import car as car_model
from homovis.model.vehicle import Vehicle
from homovis.sim.run_metrics import run_records
from homovis.sim.simulation import SimulationSettings, simulate

CARS = (Vehicle("car", 1.0), Vehicle("car", 2.5))  # turning radius 2 m and 5 m


def test_a_car_is_refused_by_the_laws_that_turn_in_place_and_a_unicycle_by_the_cars():
    for name in ("published", "rederived", "extended", "epipolar", "pose-oracle"):
        with pytest.raises(InputError, match=f"{name}.*cannot turn in place"):
            SimulationSettings(controller=make_controller(name), vehicle=CARS[0])
    for name in ("extended-car", "reeds-shepp"):
        with pytest.raises(InputError, match="--vehicle car"):
            SimulationSettings(controller=make_controller(name))
    with pytest.raises(InputError, match="world"):
        SimulationSettings(controller=ExtendedCarControl(), vehicle=CARS[0], world="printed")


def _frame(runs: int, rng: np.random.Generator) -> FrameRecord:
    """Measurements from anywhere, some of them far outside the field of work."""

    def nan() -> np.ndarray:
        return np.full((runs, 3), np.nan)

    return FrameRecord(
        frame=1,
        t=np.ones(runs),
        period_s=0.1,
        h13=rng.uniform(-3000, 3000, runs),
        h33=rng.uniform(-3, 5, runs),
        phi=rng.uniform(-np.pi, np.pi, runs),
        phi_t=np.zeros(runs),
        status=np.zeros(runs, int),
        epipoles_reliable=np.ones(runs, bool),
        H=np.full((runs, 3, 3), np.nan),
        epipole_current=nan(),
        epipole_target=nan(),
        plane_inliers=None,
        target_plane_px=None,
        current_plane_px=None,
    )


@pytest.mark.parametrize("car", CARS, ids=["L1", "L2.5"])
def test_steering_and_speed_stay_within_the_limits_whatever_the_measurement(car):
    control = ExtendedCarControl()
    state = control.start(5000, ControlContext(vehicle=car))
    rng = np.random.default_rng(1)
    for _ in range(20):
        command = state.step(_frame(5000, rng))
        assert np.all(np.abs(command.steer) <= car.max_steer_rad)
        assert np.all(np.abs(command.v) <= control.v_max)
        turn = car_model.car_state_derivative(0.0, command.v, command.steer, car.wheelbase_m)[2]
        np.testing.assert_allclose(command.omega, turn, rtol=1e-12, atol=1e-15)


def test_the_world_drives_the_car_on_its_arcs():
    """The loop's poses equal a fine Runge-Kutta integration of the generated car model under
    the recorded (v, steer), frame by frame."""
    settings = SimulationSettings(
        controller=ExtendedCarControl(), measurement="exact", vehicle=CARS[1], duration_s=20.0
    )
    result = simulate((5.0, -15.0, math.radians(35)), settings)
    dt = result.t[1] - result.t[0]
    for k in range(0, len(result.t) - 1, 17):
        pose = result.pose[k, 0].copy()
        v, steer = result.v[k, 0], result.steer[k, 0]
        for _ in range(50):
            pose = _rk4(pose, v, steer, CARS[1].wheelbase_m, dt / 50)
        np.testing.assert_allclose(pose, result.pose[k + 1, 0], atol=1e-10)
    assert np.ptp(result.steer[:, 0]) > 0.3  # it did steer (by 0.36 rad)


def _rk4(pose: np.ndarray, v: float, steer: float, wheelbase: float, h: float) -> np.ndarray:
    def rate(p: np.ndarray) -> np.ndarray:
        return np.array(car_model.car_state_derivative(p[2], v, steer, wheelbase))

    k1 = rate(pose)
    k2 = rate(pose + h / 2 * k1)
    k3 = rate(pose + h / 2 * k2)
    k4 = rate(pose + h * k3)
    return pose + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.5, 0.0)], ids=["on-axle", "0.5m-ahead"])
@pytest.mark.parametrize("car", CARS, ids=["L1", "L2.5"])
def test_the_papers_four_starts_end_within_1_cm_and_0_1_degrees(car, offset):
    control = ExtendedCarControl()
    settings = SimulationSettings(
        controller=control,
        measurement="exact",
        vehicle=car,
        camera_offset=offset,
        duration_s=300.0,  # the reproduce study's run length for these starts
    )
    result = simulate(np.array(list(PAPER_STARTS.values())), settings)
    assert result.final_position_error_m.max() < 0.01
    assert result.final_orientation_error_deg.max() < 0.1
    records = run_records(result)
    assert max(r["max_abs_steer_deg"] for r in records) <= math.degrees(car.max_steer_rad)
    assert max(r["max_abs_v_m_s"] for r in records) <= control.v_max


# Both tests of the twentieth of the grid ahead read one batch of runs per car, built once.
twentieth_group = pytest.mark.xdist_group("extended_car_twentieth_ahead")


@pytest.fixture(scope="module", params=CARS, ids=["L1", "L2.5"])
def twentieth_ahead(request):
    """``extended-car`` and the Reeds-Shepp oracle from every twentieth in-view start ahead of
    the target (25 starts), exact measurements, each with its default run length."""
    car = request.param
    starts = cars.in_view_starts("ahead", cars.car_settings("extended-car", car), step=20)
    ours = cars.car_runs(starts, cars.car_settings("extended-car", car))
    return ours, cars.car_runs(starts, cars.car_settings("reeds-shepp", car))


@twentieth_group
def test_a_twentieth_of_the_grid_ahead_converges_and_keeps_the_scene(twentieth_ahead):
    """Every twentieth in-view start ahead of the target (the target: >= 97 % within 2 cm and
    0.5 deg); the scene stays in view on every converged run."""
    ours, _ = twentieth_ahead
    assert ours.converged.mean() >= 0.97
    assert ours.kept_scene[ours.converged].mean() >= 0.97


@twentieth_group
def test_paths_from_a_twentieth_of_the_grid_ahead_are_near_the_shortest(twentieth_ahead):
    """Issue 32's path targets on every twentieth in-view start ahead, exact measurements:
    median path <= 1.5x the Reeds-Shepp shortest path from the same start, median cusps
    <= 2x the shortest paths' median (0 on this sample).  On these 25 starts the gains until
    2026-12-25 gave 1.50x and 2.44x, 2 cusps, for the cars of 2 m and 5 m turning radius;
    today's (docs/cars.md) 1.03x and 1.04x, 0 cusps (19 and 14 of the 25 runs without a
    manoeuvre)."""
    ours, shortest = twentieth_ahead
    row = cars.comparison_row("", ours, shortest)
    assert row["converged"] == 1.0 and shortest.converged.all()
    assert row["length_ratio_median"] <= 1.5, row
    assert row["cusps_median"] <= 2 * row["oracle_cusps_median"], row


def test_the_larger_car_parks_from_behind_the_target_beside_the_plane():
    """Three starts behind the target, 10 m to the side of it, where the larger car (L 2.5 m,
    camera on the axle) needed more than six manoeuvres with the gains until 2026-12-25 (after
    six it was still 12.2, 5.8 and 12.2 cm off).  With today's it parks within 2 cm and
    0.5 deg after two, and its steering stays within the limit."""
    control, car = ExtendedCarControl(), CARS[1]
    settings = SimulationSettings(
        controller=control, measurement="exact", vehicle=car, duration_s=control.default_duration_s
    )
    starts = np.array([[-10.0, 15.0, -math.pi / 6], [-10.0, 15.0, 0.0], [10.0, 15.0, math.pi / 6]])
    result = simulate(starts, settings)
    assert (result.final_position_error_m < 0.02).all()
    assert (result.final_orientation_error_deg < 0.5).all()
    assert (result.diagnostics["manoeuvres"][-1] <= 2).all()
    records = run_records(result)
    assert max(r["max_abs_steer_deg"] for r in records) <= math.degrees(car.max_steer_rad)


def test_the_attraction_study_takes_a_car():
    """Its settings are built once with the changes, so a car's law and its vehicle agree."""
    result = attraction(
        np.array([[-5.0, -15.0, 0.1]]),
        "extended-car",
        "exact",
        changes={"vehicle": CARS[0], "duration_s": 300.0},
    )
    assert result.converged.all()

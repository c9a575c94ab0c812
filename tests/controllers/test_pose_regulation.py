"""The baselines: their derivation, the decomposition, the controllers and the shared harness."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
import sympy as sp

from derivation import baselines as b
from derivation.equality import compare
from homovis.controllers.registry import make_controller
from homovis.core.angles import epipole_angle
from homovis.experiments import comparison
from homovis.experiments.attraction import AHEAD, BEHIND, scene_in_view
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.generated import baselines as emitted
from homovis.generated.statuses import Status
from homovis.model.truth import epipoles_of_pose, homography_of_pose
from homovis.model.views import take_view
from homovis.sim.run_metrics import run_metrics
from homovis.sim.simulation import SimulationSettings, measurement_source, simulate
from homovis.vision.decomposition import decompose, near_target_pose

SETTINGS = SimulationSettings()
GRID = np.vstack([AHEAD, BEHIND])


# --- derivation ---------------------------------------------------------------------------


@pytest.mark.parametrize("index", range(3))
def test_polar_kinematics_follow_from_the_unicycle(index):
    derived, stated = b.polar_kinematics()[index], b.polar_kinematics_textbook()[index]
    verdict = compare(derived, b.in_pose(stated))
    assert verdict.decided and verdict.equal, verdict


def test_the_regulators_lyapunov_rate_is_derived_and_never_positive():
    rate = b.aicardi_lyapunov_rate()
    assert sp.simplify(rate - b.aicardi_lyapunov_rate_claimed()) == 0
    assert b.aicardi_lyapunov_rate_claimed().is_nonpositive  # gains > 0, rho > 0, alpha real
    assert rate.subs(b.alpha, 0.3).subs(b.rho, 2.0).subs({b.k_rho: 0.1, b.k_alpha: 0.3}) < 0


def test_epipole_rates_and_the_steering_rate():
    for derived, stated in zip(b.epipole_rates(), b.epipole_rates_claimed(), strict=True):
        verdict = compare(derived, stated)
        assert verdict.decided and verdict.equal, verdict
    verdict = compare(b.steering_lyapunov_rate(), b.steering_lyapunov_rate_claimed())
    assert verdict.decided and verdict.equal, verdict
    # |q| <= rho, the bound of the steering argument: rho^2 - q^2 is a square
    q = b.x * sp.cos(b.phi) + b.z * sp.sin(b.phi)
    square = (b.x * sp.sin(b.phi) - b.z * sp.cos(b.phi)) ** 2
    assert sp.simplify(b.x**2 + b.z**2 - q**2 - square) == 0


def test_emitted_epipole_angles_match_the_front_ends_definition():
    poses = GRID[::7]
    e_c, e_t = epipoles_of_pose(poses, SETTINGS.camera)
    a_c, a_t = emitted.epipole_angles(poses[:, 0], poses[:, 1], poses[:, 2])
    np.testing.assert_allclose(a_t, epipole_angle(e_t, SETTINGS.camera.alpha_x), atol=1e-12)
    half_turn = np.mod(a_c - epipole_angle(e_c, SETTINGS.camera.alpha_x) + 1.0, np.pi) - 1.0
    np.testing.assert_allclose(half_turn, 0.0, atol=1e-12)  # equal modulo pi


def test_emitted_polar_coordinates():
    x, z, phi = GRID[::11].T
    rho, alpha, psi = emitted.polar_coordinates(x, z, phi)
    np.testing.assert_allclose(rho * np.sin(psi), x, atol=1e-12)
    np.testing.assert_allclose(-rho * np.cos(psi), z, atol=1e-12)
    np.testing.assert_allclose(np.exp(1j * alpha), np.exp(1j * (psi - phi)), atol=1e-12)
    assert np.all(np.abs(alpha) <= np.pi)


# --- the decomposition ----------------------------------------------------------------------


def test_decomposition_recovers_the_pose_that_produced_H():
    """Noise-free H of eq. (1) at every grid pose that sees the scene (a camera beyond the
    plane would need the other normal), with the inlier points and with the normal alone."""
    scene = SETTINGS.scene()
    target = take_view(SETTINGS.camera, scene, np.zeros(3))
    poses = GRID[scene_in_view(GRID)][::5]
    assert len(poses) > 100
    for pose in poses:
        H = homography_of_pose(pose, SETTINGS.camera, scene.plane)
        view = take_view(SETTINGS.camera, scene, pose)
        seen = target.plane_visible & view.plane_visible
        points = (target.plane_px[seen], view.plane_px[seen])
        for given in (points, (None, None)):
            found = decompose(H, SETTINGS.camera.alpha_x, scene.plane.normal, scene.plane.d, *given)
            np.testing.assert_allclose(found.pose, pose, atol=1e-9)


def test_near_the_target_opencv_sees_a_pure_rotation_and_the_planar_form_takes_over():
    """OpenCV gives t = 0 once |t| / d is below about 7e-4 (1.1 cm at d = 15 m); without the
    planar-motion form the decomposition controller stopped 1.08 cm from every paper start."""
    K = np.diag([SETTINGS.camera.alpha_x, SETTINGS.camera.alpha_x, 1.0])

    def solutions(depth):
        H = homography_of_pose(np.array([0.0, -depth, 0.0]), SETTINGS.camera, SETTINGS.plane)
        return cv2.decomposeHomographyMat(H, K)[0]

    assert solutions(0.012) == 4 and solutions(0.010) == 1
    rng = np.random.default_rng(3)
    for _ in range(20):
        pose = rng.uniform([-0.01, -0.01, -0.2], [0.01, 0.01, 0.2])
        H = homography_of_pose(pose, SETTINGS.camera, SETTINGS.plane)
        found = decompose(H, SETTINGS.camera.alpha_x, SETTINGS.plane.normal, SETTINGS.plane.d)
        assert len(found.candidates) == 1  # OpenCV's pure rotation
        np.testing.assert_allclose(found.pose, pose, atol=1e-12)
    far = np.array([-5.0, -15.0, 0.1])  # the planar form is exact everywhere, noise-free
    H = homography_of_pose(far, SETTINGS.camera, SETTINGS.plane)
    near_form = near_target_pose(H, SETTINGS.camera.alpha_x, SETTINGS.plane.normal, 15.0)
    np.testing.assert_allclose(near_form, far, atol=1e-9)


# --- the controllers ------------------------------------------------------------------------


def paper_runs(name: str, measurement: str = "exact", **changes) -> object:
    settings = SimulationSettings(
        controller=make_controller(name), measurement=measurement, duration_s=150.0, **changes
    )
    return simulate(starts_array(PAPER_STARTS), settings)


@pytest.mark.parametrize("name", ["decomposition", "epipolar", "pose-oracle"])
def test_baselines_reach_the_target_from_the_papers_starts(name):
    result = paper_runs(name)
    assert result.final_position_error_m.max() <= 0.01
    assert result.final_orientation_error_deg.max() <= 0.5


def test_the_regulators_lyapunov_function_decreases_along_the_sampled_loop():
    regulator = make_controller("pose-oracle")
    result = paper_runs("pose-oracle")
    rho, alpha, psi = emitted.polar_coordinates(*np.moveaxis(result.pose, -1, 0))
    V, V_dot = emitted.aicardi_lyapunov(rho, alpha, psi, 0.1, regulator.k_alpha, regulator.h_psi)
    assert np.all(V_dot <= 0)
    assert np.mean(np.diff(V, axis=0) <= 1e-12) >= 0.99  # sampled with a zero-order hold


def test_decomposition_picks_the_wrong_solution_on_some_noisy_frames():
    result = paper_runs("decomposition", "image", sigma_px=1.0)
    wrong = result.diagnostics["wrong_solution"]
    assert wrong.shape == result.v.shape
    assert 0.0 < wrong.mean() < 0.5  # measured about 0.2 of the frames at 1 px


def test_the_pose_oracle_needs_a_true_pose():
    state = make_controller("pose-oracle").start(1, SETTINGS.control_context())
    frame = simulate_frame()
    with pytest.raises(ValueError, match="true pose"):
        state.step(replace(frame, true_pose=None))


def simulate_frame():
    from homovis.sim.simulation import _frame_record

    outputs = measurement_source(SETTINGS, SETTINGS.scene(), (0,))(np.array([[-5.0, -15.0, 0.1]]))
    return _frame_record(outputs, 0, np.zeros(1), 0.1, np.array([[-5.0, -15.0, 0.1]]))


def test_bad_gains_are_input_errors():
    for name, option in (("epipolar", "k_s"), ("decomposition", "k_rho")):
        with pytest.raises(ValueError, match=option):
            make_controller(name, **{option: -1.0})
    with pytest.raises(ValueError, match="plane_normal"):
        make_controller("decomposition", plane_normal=(0.0, 0.0, 2.0))


# --- the same harness -----------------------------------------------------------------------


def test_measurement_draws_do_not_depend_on_the_controller():
    settings = SimulationSettings(sigma_px=0.5, outlier_fraction=0.1, estimator="robust")
    scene = settings.scene()
    poses = [np.array([[-5.0, -15.0 + 0.1 * k, 0.087 - 0.001 * k]] * 2) for k in range(20)]
    measured = {}
    for name in ("published", "epipolar", "decomposition", "pose-oracle"):
        measure = measurement_source(
            replace(settings, controller=make_controller(name)), scene, (3, 4)
        )
        views = [measure._view(pose) for pose in poses]
        measured[name] = (
            [np.nan_to_num(v.plane_px) for v, _ in views],
            [hypotheses for _, hypotheses in views],
        )
    first = measured.pop("published")
    for other in measured.values():
        for a, c in zip(first, other, strict=True):
            assert all(np.array_equal(x, y) for x, y in zip(a, c, strict=True))


def test_run_metrics():
    result = simulate(
        np.array([[0.0, -10.0, 0.0], [8.0, -6.0, 0.3]]),
        SimulationSettings(controller=make_controller("pose-oracle"), duration_s=60.0),
    )
    straight, other = run_metrics(result)
    # a start on the target's axis drives straight in: the path is the distance covered
    assert straight["path_length_m"] == pytest.approx(10.0 - result.final_position_error_m[0])
    assert straight["max_abs_v_m_s"] == pytest.approx(0.5)  # the regulator's v_max
    assert straight["max_abs_omega_deg_s"] < 1e-6
    seen = (result.status != Status.TOO_FEW_POINTS).mean(0)
    assert [straight["scene_in_view_fraction"], other["scene_in_view_fraction"]] == list(seen)
    assert other["lost_scene_at_s"] is None or other["scene_in_view_fraction"] < 1
    assert straight["seed"] == 0 and other["seed"] == 1
    assert straight["controller"] == "pose-oracle"
    assert math.isclose(straight["duration_s"], 60.0)


def test_a_comparison_run_replays_alone_from_its_record():
    starts, case = GRID[::150], comparison.CASES["image"]
    runs = comparison.run_case(starts, "epipolar", case, first_seed=5, duration_s=30.0)
    again = comparison.run_case(starts, "epipolar", case, first_seed=5, duration_s=30.0)
    assert runs.runs == again.runs  # same seeds, same records to the last digit
    settings = replace(comparison.case_settings("epipolar", case), duration_s=30.0)
    record = runs.runs[2]
    assert record["seed"] == 7
    start = np.array(
        [record["start_x_m"], record["start_z_m"], math.radians(record["start_phi_deg"])]
    )
    alone = simulate(start, replace(settings, seed=record["seed"]))
    assert alone.final_position_error_m[0] == record["final_position_error_m"]


@pytest.mark.parametrize("name", ["decomposition", "epipolar", "pose-oracle"])
def test_every_baseline_runs_from_the_cli_and_its_record_has_the_metrics(name, tmp_path):
    import json

    from homovis.cli.main import main

    out = tmp_path / "run.json"
    arguments = ["simulate", "--controller", name, "--start", "-5", "-15", "5"]
    assert main([*arguments, "--duration", "20", "--json", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["controller"] == name and record["settings"]["controller"]["name"] == name
    for field in (
        "max_abs_v_m_s",
        "max_abs_omega_deg_s",
        "path_length_m",
        "duration_s",
        "scene_in_view_fraction",
        "min_points_in_view",
        "seed",
    ):
        assert record[field] is not None, field
    assert 0 < record["max_abs_v_m_s"] <= 0.5 and record["duration_s"] == 20.0

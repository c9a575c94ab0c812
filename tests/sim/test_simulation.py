"""Closed loop: trajectories, controller guard, world, ZOH vs CasADi, the paper's bounds."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from homovis import generated
from homovis.cli.main import main
from homovis.controllers.paper_law import Controller, Status
from homovis.controllers.trajectories import DesiredTrajectories, TrajectoryOptions
from homovis.experiments.closed_loop import (
    FIG4_START,
    PAPER_STARTS,
    noisy_seeds,
    printed_vs_rigid,
    starts_array,
)
from homovis.model.truth import target_bearing
from homovis.model.world import step
from homovis.sim.casadi_loop import integrate
from homovis.sim.simulation import SimulationSettings, simulate

LAWS = ("published", "rederived")


# --- building blocks ------------------------------------------------------------------------


@pytest.mark.parametrize("world", ["rigid", "printed"])
def test_zero_order_hold_step_is_the_exact_flow(world):
    pose = np.array([1.0, -5.0, 0.3])
    for v, omega in ((0.7, 0.4), (-0.3, 1e-9), (0.5, -2.0)):
        flow = solve_ivp(
            lambda t, s, v=v, omega=omega: generated.MODELS[world].state_derivative(s[2], v, omega),
            (0.0, 2.0),
            pose,
            rtol=1e-12,
            atol=1e-12,
        )
        np.testing.assert_allclose(step(world, pose, v, omega, 2.0), flow.y[:, -1], atol=1e-9)


@pytest.mark.parametrize("world", ["rigid", "printed"])
def test_the_compiled_step_is_the_numpy_arc_for_every_shape(world):
    """The compiled step against the arc written in NumPy (the step before it was compiled),
    on batches, one pose, broadcast commands, omega = 0 (sinc's guard) and NaN."""
    rng = np.random.default_rng(3)
    pose = rng.uniform(-10, 10, (4, 50, 3))
    v, omega = rng.uniform(-1, 1, (4, 50)), rng.uniform(-2, 2, (4, 50))
    omega[0, :5], v[1, :3] = 0.0, np.nan

    def numpy_arc(pose, v, omega, dt):
        half_turn = 0.5 * np.asarray(omega) * dt
        derivative = generated.MODELS[world].state_derivative(
            pose[..., 2] + half_turn, v * np.sinc(half_turn / np.pi), omega
        )
        return pose + dt * np.stack(np.broadcast_arrays(*derivative), -1)

    for args in ((pose, v, omega, 0.1), (pose[0, 0], 0.7, 0.0, 2.0), (pose, 0.5, omega[0], 0.1)):
        expected = numpy_arc(*args)
        found = step(world, *args)
        assert found.shape == expected.shape
        np.testing.assert_allclose(found, expected, rtol=1e-15, atol=1e-15)
    with pytest.raises(ValueError):
        step(world, pose, v[:, :10], omega, 0.1)  # commands that fit no pose


def test_controller_returns_a_status_and_stops_instead_of_nan():
    controller = Controller()
    v, omega, status = controller.command(
        np.array([10.0, np.nan, 0.0]),
        np.array([1.2, 1.0, 0.0]),
        np.array([0.1, 0.0, 0.0]),
        np.array([1.0, 1.0, 1.0]),
        np.array([0.01, 0.01, 0.01]),
    )
    assert status.tolist() == [Status.OK, Status.NON_FINITE, Status.SINGULAR]
    assert np.isfinite(v).all() and np.isfinite(omega).all()
    assert v[1:].tolist() == [0.0, 0.0] and omega[1:].tolist() == [0.0, 0.0]


def test_controller_inverts_the_decoupling_matrix():
    for law in LAWS:
        controller = Controller(law=law)
        h13, h33, phi, nu13, nu33 = 120.0, 1.3, 0.2, 3.0, -0.02
        v, omega, _ = controller.command(h13, h33, phi, nu13, nu33)
        L = np.reshape(
            controller.module.decoupling_matrix(h13, h33, phi, 600.0, -0.69, 15.0), (2, 2)
        )
        np.testing.assert_allclose(L @ [float(v), float(omega)], [nu13, nu33], rtol=1e-12)


def test_bad_controller_and_trajectory_settings_raise():
    with pytest.raises(ValueError, match=r"k13 must be in \[1e-06, 1000.0\]"):
        Controller(k13=0.0)
    with pytest.raises(ValueError, match="k13 must be a number"):
        Controller(k13="1")
    with pytest.raises(ValueError, match="law must be one of"):
        Controller(law="magic")
    with pytest.raises(ValueError, match="T2 must be > T1"):
        TrajectoryOptions(T1=40.0, T2=30.0)
    with pytest.raises(ValueError, match="phi_t_rate must be one of"):
        TrajectoryOptions(phi_t_rate="guess")


def test_trajectories_capture_the_start_and_the_switch_and_are_continuous_in_h33():
    options = TrajectoryOptions()
    desired = DesiredTrajectories(options, 600.0)
    start = desired.update(0.0, np.array([200.0]), np.array([1.6]), np.array([-0.3]), 0.0)
    assert start.h13[0] == pytest.approx(200.0) and start.h33[0] == pytest.approx(1.6)
    before = desired.update(40.0, np.array([-280.0]), np.array([1.3]), np.array([-0.2]), 0.1)
    after = desired.update(40.1, np.array([-279.0]), np.array([1.29]), np.array([-0.2]), 0.1)
    slope = (1 - 1.6) / 40.0  # equal on both sides of T1 because T2 = 2 T1
    assert after.h33[0] - before.h33[0] == pytest.approx(slope * 0.1, rel=5e-3)
    assert after.h13[0] == pytest.approx(-280.0)  # h13(T1) phi_t / phi_t(T1) with phi_t = phi_t(T1)
    g_t = 600.0 * np.sin(1.5 * -0.3)
    assert before.h13[0] == pytest.approx(g_t)
    end = desired.update(80.1, np.array([1.0]), np.array([1.0]), np.array([0.0]), 0.1)
    assert (end.h13[0], end.h33[0], end.phase) == (0.0, 1.0, 3)


def test_phi_t_near_zero_at_the_switch_uses_the_flagged_fallback():
    desired = DesiredTrajectories(TrajectoryOptions(), 600.0)
    desired.update(0.0, np.array([50.0]), np.array([1.5]), np.array([0.1]), 0.0)
    desired.update(40.0, np.array([3.0]), np.array([1.2]), np.array([1e-5]), 0.1)
    mid = desired.update(60.0, np.array([2.0]), np.array([1.1]), np.array([-0.3]), 0.1)
    assert desired.fallback_active[2].tolist() == [True]
    assert mid.h13[0] == pytest.approx(3.0 * 0.25) and np.isfinite(mid.h13_dot).all()


# --- the paper's bounds (rigid world) -----------------------------------------------------


# The README's closed-loop table (one full run of `homovis reproduce`), bounded within 2x:
# law -> (largest final position error [m], largest orientation error [deg]) from the paper's
# four starts, noise-free; and (median [m], max [m], median orientation [deg]) over 20 seeds at
# sigma = 0.3 px from (-5, -15, 5 deg).
README_NOISE_FREE = {"published": (1.05e-3, 2.35e-3), "rederived": (4.8e-4, 7.5e-4)}
README_NOISY = {"published": (0.0133, 0.0425, 0.0335), "rederived": (0.0145, 0.0298, 0.0367)}


@pytest.fixture(scope="module", params=LAWS)
def exact_runs(request):
    settings = SimulationSettings(controller=Controller(law=request.param), measurement="exact")
    return request.param, simulate(starts_array(PAPER_STARTS), settings)


def test_exact_measurements_reach_the_target_from_the_papers_four_starts(exact_runs):
    law, result = exact_runs
    position, orientation = README_NOISE_FREE[law]
    assert result.final_position_error_m.max() < 2 * position
    assert result.final_orientation_error_deg.max() < 2 * orientation
    assert result.final_status == ["converged"] * 4


@pytest.mark.parametrize("law", LAWS)
def test_noise_free_images_reach_the_target(law):
    settings = SimulationSettings(controller=Controller(law=law), measurement="image")
    result = simulate(starts_array(PAPER_STARTS), settings)
    position, orientation = README_NOISE_FREE[law]
    assert result.final_position_error_m.max() < 2 * position
    assert result.final_orientation_error_deg.max() < 2 * orientation
    assert (result.status == Status.OK).all()


@pytest.mark.parametrize("law", LAWS)
def test_twenty_noisy_runs_from_the_fig4_start(law):
    result = noisy_seeds(sigma_px=0.3, seeds=20, law=law, seed=0)
    position, orientation = result.final_position_error_m, result.final_orientation_error_deg
    median, largest, median_orientation = README_NOISY[law]
    assert median / 2 < np.median(position) < 2 * median
    assert largest / 2 < position.max() < 2 * largest
    assert median_orientation / 2 < np.median(orientation) < 2 * median_orientation
    assert result.converged.all()


# --- the printed world ----------------------------------------------------------------------


def test_phi_t_faces_the_target_only_in_the_rigid_world():
    """With heading phi = phi_t and v > 0, the rigid robot drives straight at the target; the
    printed robot's velocity makes the angle 2 phi_t with that direction (eq. 4 mirrors x)."""
    pose = np.array([-5.0, -15.0])
    bearing = float(target_bearing(np.append(pose, 0.0)))
    towards = -pose / np.linalg.norm(pose)
    for world, expected in (("rigid", 1.0), ("printed", np.cos(2 * bearing))):
        x_dot, z_dot, _ = generated.MODELS[world].state_derivative(bearing, 1.0, 0.0)
        assert np.dot([x_dot, z_dot], towards) == pytest.approx(expected, abs=1e-12)


def test_the_published_loop_fails_in_the_printed_world():
    runs = printed_vs_rigid("exact")
    printed = runs["published", "printed"]
    assert not printed.converged.any()
    assert printed.final_position_error_m.min() > 1.0
    assert 17.4 / 2 < np.median(printed.final_position_error_m) < 2 * 17.4  # README: 17 m
    assert runs["published", "rigid"].converged.all()


# --- CasADi -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("law", "camera_offset"),
    [(law, (0.0, 0.0)) for law in LAWS] + [(law, (0.3, 0.1)) for law in LAWS],
)
def test_casadi_integration_agrees_with_the_zoh_loop_as_the_period_shrinks(law, camera_offset):
    """Over the first 50 s (phase 1 and into phase 2: the sampled loop's order shows there as
    well as over 100 s, at half the frames); also with the camera 0.3 m ahead of the axle and
    0.1 m aside (the rederived law knowing it, the published one not)."""
    settings = SimulationSettings(
        controller=Controller(law=law),
        measurement="exact",
        duration_s=50.0,
        camera_offset=camera_offset,
    )
    continuous = integrate(FIG4_START, settings)
    gaps = []
    for period in (0.1, 0.02, 0.005):
        sampled = simulate(np.asarray(FIG4_START), replace(settings, period_s=period))
        index = np.round(continuous.t / period).astype(int)
        gaps.append(np.abs(sampled.pose[index, 0] - continuous.pose).max())
    assert gaps[1] < 0.35 * gaps[0] and gaps[2] < 0.35 * gaps[1]
    assert gaps[2] < 2e-3


def test_casadi_lyapunov_rate_is_the_derivative_of_v():
    continuous = integrate(
        FIG4_START, SimulationSettings(controller=Controller(law="rederived"), measurement="exact")
    )
    inside = (continuous.phase[1:] == continuous.phase[:-1]) & (continuous.phase[1:] == 1)
    slope = np.diff(continuous.V) / np.diff(continuous.t)
    middle = 0.5 * (continuous.V_dot[1:] + continuous.V_dot[:-1])
    np.testing.assert_allclose(slope[inside], middle[inside], atol=2e-4)


def test_the_stability_claim_is_checked_and_where_it_fails_is_recorded():
    """Eq. (13) < 0 (Table I) holds only in part: recorded here so that a change is noticed."""
    rederived = integrate(
        FIG4_START, SimulationSettings(controller=Controller(law="rederived"), measurement="exact")
    ).lyapunov_summary()
    published = integrate(
        FIG4_START, SimulationSettings(controller=Controller(law="published"), measurement="exact")
    )
    summary = published.lyapunov_summary()
    assert rederived["fraction_not_increasing"] > 0.9
    # The published law (printed L in a rigid world) lets V grow over most of phase 1.
    assert summary["fraction_not_increasing"] < 0.6
    assert any(begin < 10 and end >= 39.9 for begin, end in summary["positive_intervals_s"])
    # Near T2, h13_d = h13(T1) phi_t / phi_t(T1) turns fast as x, z -> 0: CVODES gives up.
    assert published.failure is not None and "phase 2" in published.failure


# --- CLI ----------------------------------------------------------------------------------


def test_cli_simulate_writes_the_documented_json(tmp_path, capsys):
    out = tmp_path / "run.json"
    code = main(
        ["simulate", "--start", "-5", "-15", "5", "--measurement", "exact", "--json", str(out)]
    )
    assert code == 0 and "final pose" in capsys.readouterr().out
    record = json.loads(out.read_text())
    assert set(record["final_state"]) == {"x", "z", "phi_deg"}
    for key in (
        "final_position_error_m",
        "final_orientation_error_deg",
        "converged",
        "status",
        "settings",
    ):
        assert key in record
    assert record["converged"] is True and record["settings"]["world"] == "rigid"


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--start", "1", "2", "nan"], "--start must be three finite numbers"),
        (["--start", "-5", "-15", "5", "--noise", "-1"], "sigma_px must be in [0.0, 100.0]"),
        (
            ["--start", "-5", "-15", "5", "--duration", "0"],
            "duration_s must be in [0.001, 100000.0]",
        ),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(arguments, message, capsys):
    assert main(["simulate", *arguments]) == 2
    error = capsys.readouterr().err.strip()
    assert message in error and "\n" not in error and "Traceback" not in error


def test_switching_to_the_trace_early_leaves_a_lateral_offset_and_the_default_does_not():
    """docs/design-notes.md §4: a parallax threshold set too early stops the lateral correction."""
    starts = starts_array(PAPER_STARTS)
    default = simulate(starts, SimulationSettings())
    careless = simulate(starts, SimulationSettings(parallax_floor_px=5.0))
    assert np.abs(default.final_pose[:, 0]).max() < 2e-3
    assert np.abs(careless.final_pose[:, 0]).max() > 0.1


def test_the_frames_given_to_the_controller_replay_its_commands():
    from homovis.sim.simulation import _applied

    settings = SimulationSettings(measurement="image", sigma_px=0.3, duration_s=30.0)
    samples = []
    starts = np.array([FIG4_START, (-10.0, -25.0, np.radians(-5.0))])
    simulate(starts, settings, on_frame=samples.append)
    assert all(sample.given is not None for sample in samples)
    state = settings.controller.start(2, settings.control_context())  # a fresh controller
    for sample in samples:
        v, omega = _applied(state.step(sample.given), sample.given, settings.vehicle)[:2]
        np.testing.assert_array_equal(v, sample.v)
        np.testing.assert_array_equal(omega, sample.omega)

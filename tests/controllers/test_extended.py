"""The wide-basin controller ``extended``: its derivation, its bounds, its basin, its accuracy."""

from __future__ import annotations

import ast
import math
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from conftest import sample

from derivation import extended as e
from derivation import linearization as lin
from derivation.equality import compare
from derivation.kinematics import RIGID
from derivation.symbols import alpha_x, d, l_x, l_z, n_z, x, z
from homovis.cli.main import build_parser, simulation_settings
from homovis.controllers.extended import ALIGN, CROSS, FINAL, HOME, ExtendedControl
from homovis.controllers.registry import make_controller
from homovis.core.validation import InputError
from homovis.experiments import camera_offset
from homovis.experiments import wide_basin as basin
from homovis.experiments.closed_loop import PAPER_STARTS
from homovis.generated import extended as emitted
from homovis.generated import homography as eq3
from homovis.generated import offset as offset_model
from homovis.model.camera import Camera
from homovis.model.scene import Plane
from homovis.model.truth import homography_of_pose
from homovis.sim.run_metrics import most_phase_entries, path_lengths, phase_entered
from homovis.sim.simulation import SimulationSettings, simulate

CONTROL = ExtendedControl()
LAMBDA = CONTROL.n_z / CONTROL.d


# --- derivation ---------------------------------------------------------------------------


def test_derotated_entries_are_the_offsets_scaled_by_the_plane():
    g13, g33 = e.derotated_entries()
    h13_of_pose, h33_of_pose = lin.model_outputs(RIGID)
    of_pose = {e.h13: h13_of_pose, e.h33: h33_of_pose}
    assert sp.simplify(g13.subs(of_pose) - alpha_x * n_z / d * x) == 0
    assert sp.simplify(g33.subs(of_pose) - (1 + n_z / d * z)) == 0
    G = e.derotated_homography()  # and they are entries of K R^T K^-1 H
    assert sp.simplify(G[0, 2] - g13.subs(of_pose)) == 0
    assert sp.simplify(G[2, 2] - g33.subs(of_pose)) == 0


def test_the_bearing_read_from_h_is_the_targets_bearing_without_the_plane():
    read = e.bearing_from_entries()
    assert not read.free_symbols & {n_z, d}  # n_z / d cancels
    h13_of_pose, h33_of_pose = lin.model_outputs(RIGID)
    of_pose = read.subs({e.h13: h13_of_pose, e.h33: h33_of_pose})
    verdict = compare(sp.tan(of_pose), sp.tan(e.target_bearing()))
    assert verdict.decided and verdict.equal, verdict
    # and numerically through the emitted function, for a plane with n_x != 0 and alpha_y != alpha_x
    p = sample(["x", "z", "phi"], 200, seed=4)
    n = np.array([0.3, -0.6, -math.sqrt(1 - 0.45)])
    camera, plane = Camera(620.0, 580.0), Plane(tuple(n), 11.0)  # centred pixels
    H = homography_of_pose(np.stack([p["x"], p["z"], p["phi"]], -1), camera, plane)
    got = emitted.bearing_from_entries(H[:, 0, 2], H[:, 2, 2], p["phi"], camera.alpha_x)
    np.testing.assert_allclose(got, -np.arctan(p["x"] / p["z"]), atol=1e-11)


def test_the_bearing_rate_is_derived():
    verdict = compare(sp.simplify(RIGID.rate(e.target_bearing())), e.bearing_rate_claimed())
    assert verdict.decided and verdict.equal, verdict


def _exact_inputs(n: int, seed: int) -> dict[str, np.ndarray]:
    """Random poses in the field of work with their exact (h13, h33, phi_t)."""
    values = sample(["x", "z", "phi"], n, seed)
    values["h13"], values["h33"] = eq3.controlled_outputs(
        values["x"], values["z"], values["phi"], CONTROL.alpha_x, CONTROL.n_z, CONTROL.d
    )
    values["phi_t"] = -np.arctan(values["x"] / values["z"])
    return values


def test_the_final_phase_makes_its_lyapunov_function_decrease_as_derived():
    p = _exact_inputs(300, seed=1)
    c = CONTROL
    v, omega = c.final(p["h13"], p["h33"])
    _, rate = emitted.extended_lyapunov_final(
        p["x"], p["z"], p["phi"], v, omega, c.alpha_x, c.n_z, c.d
    )
    claimed = -c.k_13 * (p["h13"] / c.alpha_x) ** 2 - c.k_33 * (p["h33"] - 1) ** 2
    np.testing.assert_allclose(rate, claimed, rtol=1e-9, atol=1e-15)


def test_heading_tracking_makes_the_heading_error_decay_as_designed():
    """V' of the cross and home phases at exact measurements: -omega_c e tanh(k_h e / omega_c)
    (plus z v cos(phi) at home), which fails if a reference's derived rate is wrong."""
    p, c = _exact_inputs(300, seed=2), CONTROL
    v, omega, heading = c.cross(p["h13"], p["h33"], p["phi"])
    error = p["phi"] - heading
    designed = -c.omega_c * error * np.tanh(c.k_h * error / c.omega_c)
    _, rate = emitted.extended_lyapunov_cross(p["x"], p["z"], p["phi"], v, omega, c.ell, c.phi_max)
    np.testing.assert_allclose(rate, designed, rtol=1e-9, atol=1e-14)
    bound = c.phi_ahead
    v, omega, heading = c.home(p["h13"], p["h33"], p["phi"], p["phi_t"], bound)
    error = p["phi"] - heading
    designed = -c.omega_c * error * np.tanh(c.k_h * error / c.omega_c) + p["z"] * v * np.cos(
        p["phi"]
    )
    _, rate = emitted.extended_lyapunov_home(p["x"], p["z"], p["phi"], v, omega, c.kappa, bound)
    np.testing.assert_allclose(rate, designed, rtol=1e-9, atol=1e-14)
    assert (designed[np.cos(p["phi"]) > 0] <= 1e-12).all()


def test_cross_and_home_commands_are_bounded_by_construction():
    """Any measured values (not only consistent ones): |v| <= v_max, |omega| <= omega_max."""
    rng = np.random.default_rng(3)
    n, c = 20000, CONTROL
    h13, h33 = rng.uniform(-900, 900, n), rng.uniform(0.05, 3.0, n)
    phi, phi_t = rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n)
    cross = c.cross(h13, h33, phi)
    home = c.home(h13, h33, phi, phi_t, c.phi_behind)
    for v, omega, _ in (cross, home):
        assert np.abs(v).max() <= c.v_max * (1 + 1e-12)
        assert np.abs(omega).max() <= c.omega_max * (1 + 1e-12)
    assert np.abs(cross[2]).max() < c.phi_max and np.abs(home[2]).max() < c.phi_behind
    # the bound is not vacuous: random inputs use 80 % of the heading-rate budget
    assert max(np.abs(cross[1]).max(), np.abs(home[1]).max()) > 0.7 * c.omega_max


def test_settings_are_validated_with_the_parameter_named():
    with pytest.raises(InputError, match="v_max / ell"):
        ExtendedControl(v_max=2.0, ell=1.0)
    with pytest.raises(InputError, match="kappa"):
        ExtendedControl(kappa=-1.0)
    with pytest.raises(InputError, match="phi_behind"):
        ExtendedControl(phi_behind=math.radians(85))


# --- the offset-aware variant -------------------------------------------------------------

AWARE = ExtendedControl(camera_offset=(0.3, 0.1))  # camera 0.3 m ahead of the axle, 0.1 m aside


def test_the_axle_offsets_are_the_cameras_with_the_camera_on_the_axle():
    on_axle = {l_x: 0, l_z: 0}
    for axle, camera in zip(e.axle_offsets(), e.offsets_from_entries(), strict=True):
        assert sp.simplify(axle.subs(on_axle) - camera) == 0


def _offset_inputs(n: int, seed: int) -> dict[str, np.ndarray]:
    """Random axle poses with the exact (h13, h33) of AWARE's camera and the axle's bearing."""
    values, c = sample(["x", "z", "phi"], n, seed), AWARE
    values["h13"], values["h33"] = offset_model.controlled_outputs(
        values["x"], values["z"], values["phi"], c.alpha_x, c.n_z, c.d, c.l_x, c.l_z
    )
    values["phi_t"] = -np.arctan(values["x"] / values["z"])
    return values


def test_the_offset_aware_laws_steer_the_axle_as_derived():
    """Exact measurements of an offset camera: the axle's offsets and bearing come from H; the
    cross and home phases' V' (of the axle's pose) is the designed decay; the final phase's
    outputs (the camera's h13, h33) move as nu = -k (y - y*).  Each fails if a law reads the
    camera's offsets or differentiates along the wrong model."""
    p, c = _offset_inputs(300, seed=5), AWARE
    measured = (p["h13"], p["h33"], p["phi"])
    x_hat, z_hat = c.offsets(*measured)
    np.testing.assert_allclose(np.stack([x_hat, z_hat]), np.stack([p["x"], p["z"]]), atol=1e-9)
    read = emitted.axle_bearing_from_entries(*measured, c.alpha_x, c.n_z, c.d, c.l_x, c.l_z)
    np.testing.assert_allclose(read, p["phi_t"], atol=1e-11)
    v, omega, heading = c.cross(*measured)
    error = p["phi"] - heading
    designed = -c.omega_c * error * np.tanh(c.k_h * error / c.omega_c)
    _, rate = emitted.extended_lyapunov_cross(p["x"], p["z"], p["phi"], v, omega, c.ell, c.phi_max)
    np.testing.assert_allclose(rate, designed, rtol=1e-9, atol=1e-14)
    v, omega, heading = c.home(*measured, p["phi_t"], c.phi_ahead)
    error = p["phi"] - heading
    designed = -c.omega_c * error * np.tanh(c.k_h * error / c.omega_c)
    designed += p["z"] * v * np.cos(p["phi"])
    _, rate = emitted.extended_lyapunov_home(
        p["x"], p["z"], p["phi"], v, omega, c.kappa, c.phi_ahead
    )
    np.testing.assert_allclose(rate, designed, rtol=1e-9, atol=1e-14)
    v, omega = c.final(p["h13"], p["h33"])
    rates = offset_model.output_rates(
        p["x"], p["z"], p["phi"], v, omega, c.alpha_x, c.n_z, c.d, c.l_x, c.l_z
    )
    np.testing.assert_allclose(rates[0], -c.k_13 * p["h13"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rates[1], -c.k_33 * (p["h33"] - 1), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("offset", [(0.3, 0.0), (0.5, 0.1)])
def test_the_offset_aware_law_drives_the_axle_as_extended_drives_a_camera_on_it(offset):
    """Exact, from the paper's four starts, 150 s.  Until a run's final phase the axle follows
    extended's path with the camera on the axle, phase for phase (4e-15 m in one run; 1e-9
    here), where the law that ignores the offset is 11-19 cm off it.  Then it parks within 1 cm
    and 0.1 deg (the issue's target for l_z = 0.3 m; one run gave 0.07-0.16 cm and at most
    0.0043 deg for both offsets, bounded here at 2x: 3.3 mm, 0.0086 deg)."""
    starts = np.array(list(PAPER_STARTS.values()))
    on_axle = simulate(starts, EXACT)
    aware = simulate(starts, replace(EXACT, camera_offset=offset))
    unaware = simulate(
        starts, replace(EXACT, controller=ExtendedControl(camera_offset=(0.0, 0.0)),
                        camera_offset=offset)
    )  # fmt: skip
    for run in range(len(starts)):
        phases = on_axle.diagnostics["phase"][:, run], aware.diagnostics["phase"][:, run]
        before = int(np.argmax((phases[0] == 3) | (phases[1] == 3)))
        assert before > 450  # 45 s of cross, home and align
        assert (phases[0][:before] == phases[1][:before]).all()
        path = on_axle.pose[:before, run, :2]
        assert np.abs(aware.pose[:before, run, :2] - path).max() < 1e-9
        assert np.abs(unaware.pose[:before, run, :2] - path).max() > 0.05
    assert (aware.final_position_error_m < 0.0033).all()
    assert (aware.final_orientation_error_deg < 0.0086).all()


# --- closed loop --------------------------------------------------------------------------

EXACT = replace(basin.grid_settings("extended", "exact"))


def test_it_parks_from_the_start_where_the_papers_law_runs_away():
    start = np.array([-10.0, -13.89, math.radians(15)])
    paper = simulate(start, replace(EXACT, controller=make_controller("published")))
    extended = simulate(start, EXACT)
    assert paper.final_position_error_m[0] > 100.0  # the runaway (2.3 km)
    assert extended.final_position_error_m[0] < 0.05
    assert extended.final_orientation_error_deg[0] < 0.5


def test_the_papers_four_starts_end_within_3_3_mm_and_0_0086_degrees():
    """The issue asks for 1 cm and 0.1 deg; the report's run gives 0.74-1.64 mm and at most
    0.0043 deg, bounded here at 2x."""
    errors = basin.paper_start_errors()
    assert len(errors) == 4
    for label, (position_m, orientation_deg) in errors.items():
        assert position_m < 0.0033 and orientation_deg < 0.0086, label


# the published counts of exact runs that enter one phase more than twice, per grid (every
# start: docs/wide-basin.md)
PHASE_CYCLES = {"ahead": 0, "behind": 0, "ahead ±45°": 0, "behind ±45°": 2}


@pytest.mark.parametrize("grid", list(basin.GRIDS))
def test_exact_basin_bounds_and_lyapunov_on_every_fifth_start(grid):
    """The issue's exact-measurement targets on a fifth of each grid (the report runs all):
    >= 97 % ahead, >= 90 % behind; the last saturation never acts (the report: 0 frames);
    V' <= 1e-9 on >= 99 % of the frames."""
    runs = basin.basin_runs(grid, "extended", "exact", step=5)
    row = basin.summary_row(runs)
    target = 0.90 if grid.startswith("behind") else 0.97
    assert row["converged_fraction"] >= target, row["failed_starts"]
    assert row["saturated_frames_fraction"] == 0.0
    assert row["max_abs_v_m_s"] <= 0.5 + 1e-9 and row["max_abs_omega_deg_s"] <= 20 + 1e-9
    assert row["lyapunov_within_fraction"] >= 0.99, row["lyapunov_exceptions"]
    assert not row["any_nan"]
    if PHASE_CYCLES[grid] == 0:  # the grids with none: none on the sample either
        assert row["phase_entered_over_twice"] == 0, row
    path_m = 20.6  # docs/wide-basin.md, the median path of the whole grids
    assert path_m / 2 <= row["median_path_m"] <= 2 * path_m


@pytest.mark.parametrize("grid", ["behind", "behind ±45°"])
def test_exact_runs_behind_enter_each_phase_at_most_twice(grid):
    """Every start of the grids behind the target (the cycling starts were there: 9 of 72 and
    11 of 99 with an abort bearing of 35 deg): the published count, within 2x."""
    row = basin.summary_row(basin.basin_runs(grid, "extended", "exact"))
    published = PHASE_CYCLES[grid]
    assert published / 2 <= row["phase_entered_over_twice"] <= 2 * published, row


def test_phase_entries_count_each_entry_of_a_phase():
    result = simulate(basin.GRIDS["behind"][:1], EXACT)
    phase = np.zeros((9, 3), int)
    phase[:, 0] = [0, 1, 1, 2, 1, 2, 2, 1, 3]  # cross three times
    phase[:, 1] = [0, 0, 2, 2, 3, 3, 3, 3, 3]
    # run 2 never starts
    cycled = replace(result, pose=np.zeros((9, 3, 3)), diagnostics={"phase": phase})
    np.testing.assert_array_equal(most_phase_entries(cycled), [3, 1, 0])
    no_phases = replace(cycled, diagnostics={})
    np.testing.assert_array_equal(most_phase_entries(no_phases), [0, 0, 0])


def _phases_entered(result) -> list[int]:
    """The phases of run 0 in the order it entered them."""
    phase = result.diagnostics["phase"][:, 0]
    return [int(p) for p in phase[phase_entered(phase)]]


def test_a_misaligned_arrival_aligns_in_place_instead_of_crossing_again():
    """From (-3.3, -18.3, 0) the home phase reaches the final phase's depth with |h13| >= 20 px
    (a heading of 2.6 deg); the align phase pursues the axis from there (docs: wide-basin),
    where the law before it crossed again, 6 m past the target and back (26.7 m of path)."""
    start = np.array([-3.3, -18.3, 0.0])
    aligned = simulate(start, EXACT)
    path_m = float(path_lengths(aligned)[0])
    assert _phases_entered(aligned) == [HOME, ALIGN, FINAL]
    assert path_m < 1.01 * math.hypot(3.3, 18.3) and aligned.converged[0], path_m
    # with no room for alignment (x_align = 0) the arrival crosses again, as before
    crossing = simulate(start, replace(EXACT, controller=ExtendedControl(x_align=0.0)))
    assert _phases_entered(crossing)[:3] == [HOME, CROSS, HOME] and ALIGN not in _phases_entered(
        crossing
    )
    assert path_lengths(crossing)[0] > 1.3 * path_m


def test_the_align_phase_hands_over_at_the_targets_depth_whatever_heading_is_left():
    """Image run of the grid behind the target, (10, 15, 15 deg) seed 113: its align phase
    reaches the target's depth with 2.5 deg of heading (h13 > 20 px), where the pursuit's
    speed and turn rate vanish; the final phase must take over there or the run stops
    misaligned (it did while the switch also waited for |h13| < 20 px)."""
    start = np.array([10.0, 15.0, math.radians(15)])
    result = simulate(start, basin.grid_settings("extended", "image"), seeds=[113])
    assert _phases_entered(result)[-2:] == [ALIGN, FINAL]
    assert result.converged[0], (result.final_position_error_m, result.final_orientation_error_deg)


def test_the_lyapunov_check_sees_a_law_that_assumes_the_wrong_plane():
    """With n_z / d off by 40 % the references' rates are wrong and V' > 0 shows up."""
    wrong = replace(EXACT, controller=ExtendedControl(n_z=-0.41))
    result = simulate(basin.GRIDS["ahead"][::25], wrong)
    counts = basin.lyapunov_check(result)
    assert counts["frames"] > 0
    assert counts["within"] / counts["frames"] < 0.97


def test_image_runs_converge_and_keep_the_scene_on_a_sample():
    """sigma = 0.5 px, 10 % wrong matches (robust): an 8-start sample of the grid ahead, 6 of
    which see the scene."""
    runs = basin.basin_runs("ahead ±45°", "extended", "image", step=89)
    row = basin.summary_row(runs)
    assert row["in_view_starts"] >= 6
    assert row["converged_fraction"] >= 0.9, row["failed_starts"]
    assert row["kept_scene_of_converged"] == 1.0
    assert row["median_final_error_cm"] < 5.0


def test_noise_from_the_fig4_start():
    """sigma = 0.3 px, 20 seeds: within 2x of docs/wide-basin.md's median 0.58 cm and max
    1.50 cm (the issue asked for 0.7 cm and 2 cm; with phi from the trace they were 1.6, 3.5;
    before the align phase 0.68 and 1.9)."""
    errors = basin.noise_seeds(0.3, 20)
    assert 0.0029 <= np.median(errors) <= 0.0116 and errors.max() <= 0.030


# --- command line ---------------------------------------------------------------------------


def test_simulate_runs_the_extended_controller_for_its_own_default_duration(tmp_path):
    parser = build_parser()
    start = ["simulate", "--start", "-5", "-15", "5"]
    chosen = simulation_settings(parser.parse_args([*start, "--controller", "extended"]))
    assert chosen.duration_s == 150.0
    given = simulation_settings(
        parser.parse_args([*start, "--controller", "extended", "--duration", "20"])
    )
    assert given.duration_s == 20.0
    paper = simulation_settings(parser.parse_args(start))
    assert paper.duration_s == SimulationSettings().duration_s == 100.0


def test_the_camera_offset_study_prints_both_laws_on_both_grids(capsys):
    """``python -m homovis.experiments.camera_offset`` on every 120th start: a row per law and
    grid, every in-view start converging (exact), then the paper's starts."""
    camera_offset.main(["--step", "120", "--offset", "0.3", "0.1"])
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 6
    for line in (lines[0], lines[1], lines[3], lines[4]):
        row = ast.literal_eval(line.split(": ", 1)[1])  # the printed dict
        assert row["in_view"] > 0 and row["converged"] == row["in_view"], line
    assert "paper's starts" in lines[2] and "paper's starts" in lines[5]

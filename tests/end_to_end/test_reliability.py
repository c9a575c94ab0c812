"""Reliability: faults get a status and a safe command; runs recover; limits hold; no NaN."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from homovis.cli.main import main
from homovis.controllers.paper_law import Controller, Status
from homovis.experiments.attraction import AHEAD, BEHIND, attraction, scene_in_view
from homovis.experiments.closed_loop import FIG4_START
from homovis.experiments.faults import bad_input_cases, run_in_a_new_process
from homovis.sim.simulation import SimulationSettings, simulate

START = np.asarray(FIG4_START)


def test_bad_frames_stop_the_robot_for_those_frames_and_the_run_recovers():
    result = simulate(START, SimulationSettings(bad_frames=(100, 101, 102)))
    assert result.status[100:103, 0].tolist() == [Status.BAD_HOMOGRAPHY] * 3
    assert (result.v[100:103, 0] == 0).all() and (result.omega[100:103, 0] == 0).all()
    assert result.converged[0]


def test_a_scene_out_of_view_is_a_status_and_the_robot_stays_put():
    result = simulate(np.array([5.0, -15.0, math.radians(-60.0)]), SimulationSettings())
    assert (result.status[:, 0] == Status.TOO_FEW_POINTS).all()
    np.testing.assert_array_equal(result.pose[-1, 0], result.pose[0, 0])
    assert result.final_status == ["too_few_points"]


def test_velocity_limits_saturate_and_keep_the_ratio():
    limited = Controller(v_max=0.2, omega_max=math.radians(2.0))
    v, omega, _ = limited.command(np.array([250.0]), 1.6, 0.1, np.array([-40.0]), np.array([-0.05]))
    free_v, free_omega, _ = Controller().command(
        np.array([250.0]), 1.6, 0.1, np.array([-40.0]), np.array([-0.05])
    )
    assert abs(v[0]) <= 0.2 + 1e-12 and abs(omega[0]) <= math.radians(2.0) + 1e-12
    assert math.isclose(v[0] / omega[0], free_v[0] / free_omega[0], rel_tol=1e-12)
    run = simulate(START, SimulationSettings(controller=limited))
    assert (
        np.abs(run.v).max() <= 0.2 + 1e-12 and np.abs(run.omega).max() <= math.radians(2.0) + 1e-12
    )


def test_target_reached_stops_the_robot_after_t2():
    result = simulate(START, SimulationSettings(target_tolerance=(0.5, 1e-3)))
    reached = result.status[:, 0] == Status.TARGET_REACHED
    assert reached.any() and (result.t[reached] > 80.0).all()
    assert (result.v[reached, 0] == 0).all()


def test_phi_t_held_near_the_target_under_noise_does_not_stop_the_robot():
    result = simulate(START, SimulationSettings(sigma_px=0.3, seed=1))
    held = result.status[:, 0] == Status.PHI_T_HELD
    assert held.any() and np.abs(result.v[held, 0]).max() > 0
    assert result.converged[0]


def test_region_of_attraction_sample_has_no_nan_and_classifies_blind_starts():
    starts = np.vstack([AHEAD[::25], BEHIND[::25]])
    for measurement, sigma in (("exact", 0.0), ("image", 0.5)):
        outcome = attraction(starts, "published", measurement, sigma)
        assert outcome.finite
        blind = ~scene_in_view(starts)
        assert [s == "scene_not_in_view" for s in outcome.statuses] == blind.tolist()


def test_a_start_counted_in_view_is_measured_on_its_first_frame_with_a_narrow_camera():
    """The in-view rule counts the points the target image sees too: a 40 deg camera's target
    image sees less of the scene, and 51 of the 437 grid starts ahead that see enough of it
    share too little with the target image to be measured at all."""
    from homovis.controllers.registry import make_controller
    from homovis.model.camera import Camera

    alpha_x = 879.0  # 40 deg across 640 px
    settings = SimulationSettings(
        camera=Camera.from_focal_length(alpha_x / 100.0),
        controller=make_controller("extended", alpha_x=alpha_x),
        measurement="image",
        duration_s=0.1,
    )
    starts = AHEAD[::3]
    seen = scene_in_view(starts, settings)
    first = simulate(starts[seen], settings).status[0]
    assert seen.sum() > 100 and not np.any(first == Status.TOO_FEW_POINTS)


def _readme_table(heading: str) -> dict[str, str]:
    """case -> behaviour of the reliability page's table under the bold ``heading``."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "reliability.md").read_text()
    section = text.split(f"**{heading}**", 1)[1].split("\n\n**", 1)[0]
    lines = section.strip().splitlines()
    assert lines[0] == "| case | observed behaviour |"
    rows = {}
    for line in lines[2:]:
        if not line.startswith("| "):
            break
        case, behaviour = re.split(r"(?<!\\) \| ", line[2:-2])
        rows[case.replace("\\|", "|")] = behaviour.replace("\\|", "|")
    return rows


def test_every_documented_bad_input_gives_the_documented_error(run_homovis):
    documented = _readme_table("Bad input")
    observed = dict(bad_input_cases(run_cli=run_homovis))
    assert observed == documented
    for behaviour in observed.values():
        assert behaviour.startswith(("`InputError`", "exit 2, 1 line"))


@pytest.mark.parametrize(
    "arguments",
    [("simulate", "--start", "1", "2"), ("simulate", "--start", "-5", "-15", "5", "--noise", "-1")],
    ids=["argparse", "InputError"],
)
def test_the_cli_gives_the_same_error_in_a_new_process_as_in_this_one(arguments, run_homovis):
    """The table above is checked in this process; the documented table comes from new
    processes (``python -m homovis.experiments.faults``): both must say the same."""
    assert run_in_a_new_process(arguments) == run_homovis(arguments)


def test_a_bug_in_the_cli_is_not_reported_as_bad_input(monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("an internal bug, not the user's input")

    monkeypatch.setattr("homovis.cli.main.simulate", broken)
    with pytest.raises(ValueError, match="internal bug"):
        main(["simulate", "--start", "-5", "-15", "5"])


def test_cli_json_is_strict_json_with_limits(tmp_path):
    out = tmp_path / "run.json"
    assert (
        main(
            [
                "simulate",
                "--start",
                "-5",
                "-15",
                "5",
                "--measurement",
                "exact",
                "--vmax",
                "0.3",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    record = json.loads(
        out.read_text(), parse_constant=lambda name: (_ for _ in ()).throw(ValueError(name))
    )
    assert record["settings"]["controller"]["v_max"] == 0.3
    assert record["settings"]["controller"]["omega_max"] == "inf"

"""Any registered controller runs through simulate, a sweep and the region-of-attraction study."""

from __future__ import annotations

import json
from concurrent.futures import Future
from dataclasses import dataclass, replace

import numpy as np
import pytest

from homovis.cli.main import main
from homovis.controllers.interface import Command, ControlContext, FrameRecord
from homovis.controllers.paper_law import Controller, Status
from homovis.controllers.registry import make_controller, register_controller, registered
from homovis.experiments.attraction import attraction
from homovis.experiments.closed_loop import FIG4_START
from homovis.model.camera import DEFAULT_ALPHA_X_PX
from homovis.sim.settings_io import load_settings, settings_json
from homovis.sim.simulation import SimulationSettings, simulate
from homovis.sim.sweeps import SweepPoint, run_sweep

START = np.asarray(FIG4_START)


# --- a toy controller, in a few lines --------------------------------------------------------


@dataclass(frozen=True)
class Standstill:
    """Commands (0, 0) forever; remembers how many frames it saw."""

    name: str = "standstill"
    default_duration_s: float = 10.0
    alpha_x: float = DEFAULT_ALPHA_X_PX
    n_z_over_d: float | None = None

    def start(self, runs: int, context: ControlContext) -> _StandstillState:
        return _StandstillState(runs)


class _StandstillState:
    def __init__(self, runs: int) -> None:
        self.frames_seen = np.zeros(runs, int)

    def step(self, frame: FrameRecord) -> Command:
        self.frames_seen += frame.started
        zeros = np.zeros_like(frame.h13)
        ok = np.full(zeros.shape, Status.OK, int)
        return Command(zeros, zeros, ok, frame.started.astype(int))


register_controller("standstill", Standstill)


class SubmitOnly:
    def submit(self, function, *args):
        future = Future()
        future.set_result(function(*args))
        return future


def test_a_toy_controller_runs_through_simulate_a_sweep_and_the_attraction_study():
    settings = SimulationSettings(controller=make_controller("standstill"), duration_s=2.0)
    result = simulate(START, settings)
    np.testing.assert_array_equal(result.final_pose[0], START)
    assert np.isnan(result.h13_d).all()  # it tracks no homography entries
    point = SweepPoint("noise", "sigma_px", 0.3, settings, FIG4_START, seeds=2)
    [summary] = run_sweep([point], SubmitOnly(), progress=False)
    assert summary.row()["controller"] == "standstill"
    assert summary.median_position_m == pytest.approx(np.hypot(*START[:2]))
    outcome = attraction(np.vstack([START, START]), "standstill", "exact")
    assert outcome.converged.tolist() == [False, False]
    assert outcome.summary()["controller"] == "standstill"


def test_the_controller_sees_the_frames_and_the_true_pose_in_simulation():
    seen = []

    @dataclass(frozen=True)
    class Spy(Standstill):
        def start(self, runs, context):
            state = _StandstillState(runs)
            original = state.step

            def step(frame):
                seen.append(frame)
                return original(frame)

            state.step = step
            return state

    simulate(START, SimulationSettings(controller=Spy(), duration_s=0.3))
    assert [f.frame for f in seen] == [0, 1, 2, 3]
    np.testing.assert_array_equal(seen[0].true_pose[0], START)
    assert seen[0].H.shape == (1, 3, 3) and seen[0].H[0, 1, 1] == pytest.approx(1.0)
    assert np.isfinite(seen[0].epipole_current).all()
    inliers = seen[0].plane_inliers[0]
    assert inliers.sum() >= 4 and np.isfinite(seen[0].current_plane_px[0][inliers]).all()
    assert seen[0].target_plane_px.shape == seen[0].current_plane_px.shape == (1, 100, 2)


def test_the_registry_serves_the_cli_and_the_settings_files(tmp_path):
    assert {"published", "rederived", "standstill"} <= set(registered())
    settings = SimulationSettings(controller=make_controller("standstill"), duration_s=1.0)
    path = tmp_path / "settings.json"
    path.write_text(settings_json(settings))
    assert load_settings(path) == settings
    out = tmp_path / "run.json"
    arguments = ["simulate", "--start", "-5", "-15", "5", "--controller", "standstill"]
    assert main([*arguments, "--duration", "1", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["settings"]["controller"]["name"] == "standstill"
    assert main([*arguments, "--gains", "1", "0.2"]) == 2  # gains belong to the paper's laws


def test_the_papers_laws_are_registered_controllers():
    assert make_controller("rederived") == Controller(law="rederived")
    assert make_controller("published", k13=2.0).k13 == 2.0
    with pytest.raises(ValueError, match="controller must be one of"):
        make_controller("nonexistent")


def test_the_reproduce_comparison_maps_any_registered_controller(monkeypatch):
    from homovis.experiments.sensitivity import QUICK
    from homovis.studies import comparison as studies
    from homovis.studies.catalogue import STUDIES, Config

    monkeypatch.setattr(studies, "QUICK_GRID_STEP", 125)  # 5 exact starts: an interface test
    monkeypatch.setattr(studies, "QUICK_IMAGE_GRID_STEP", 250)  # 3 image starts

    study = next(s for s in STUDIES if s.name == "comparison")
    config = Config(replace(QUICK, noise_px=(0.5,), seeds=2), True, ("standstill",))
    results = [task.function(*task.arguments) for task in study.tasks(config)]
    attraction, compared = study.sections(results, config)
    assert [row["controller"] for row in attraction.rows] == ["standstill", "standstill"]
    assert all(row["converged_fraction_in_view"] == 0.0 for row in attraction.rows)
    assert [row["controller"] for row in compared.rows] == ["standstill"] * 3
    assert all(row["converged_fraction"] == 0.0 for row in compared.rows)


# --- the finite-command guard and the unset desired outputs ---------------------------------


def _guard_contract(v, omega, valid, invalid_status):
    """The guard's contract in NumPy (its docstring): 0 wherever a command is not finite or
    its inputs were not valid; the status says which."""
    finite = np.isfinite(v) & np.isfinite(omega)
    status = np.where(finite, int(Status.OK), int(Status.NON_FINITE))
    status[~valid] = invalid_status
    usable = finite & valid
    return np.where(usable, v, 0.0), np.where(usable, omega, 0.0), status


def test_the_compiled_guard_keeps_the_guards_contract():
    from homovis.controllers.interface import guarded_commands

    rng = np.random.default_rng(5)
    special = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1e308])
    v = np.r_[rng.normal(size=40), np.repeat(special, 6)]
    omega = np.r_[rng.normal(size=40), np.tile(special, 6)]
    valid = rng.random(len(v)) < 0.7
    for inputs_valid in (valid, None):
        mask = np.ones(len(v), bool) if inputs_valid is None else valid
        got = guarded_commands(v, omega, inputs_valid, Status.BAD_HOMOGRAPHY)
        expected = _guard_contract(v, omega, mask, int(Status.BAD_HOMOGRAPHY))
        for a, b in zip(got, expected, strict=True):
            np.testing.assert_array_equal(a, b)
            assert a.dtype == b.dtype and a.shape == b.shape
    empty = guarded_commands(np.zeros(0), np.zeros(0))
    assert all(len(a) == 0 for a in empty)
    for short in ((v[:-1], omega, valid), (v, omega, valid[:-1])):  # never read past an end
        with pytest.raises(ValueError, match="one shape"):
            guarded_commands(*short)


def test_the_unset_desired_outputs_are_shared_and_cannot_be_written():
    from homovis.controllers.interface import no_desired

    first, second = no_desired(3), no_desired(3)
    assert first is not second and first["h13_d"] is second["h33_d"]  # one array, new dicts
    assert np.isnan(first["h13_d"]).all() and first["h13_d"].shape == (3,)
    with pytest.raises(ValueError, match="read-only"):
        first["h13_d"][0] = 0.0

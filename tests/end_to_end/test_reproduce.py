"""Sweeps and ``homovis reproduce``: executors, ordering, report numbers against its CSV."""

from __future__ import annotations

import csv
import json
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

from homovis.cli.main import main
from homovis.core.tables import format_cell as _format
from homovis.experiments.closed_loop import FIG4_START
from homovis.experiments.comparison import COMPARED
from homovis.experiments.sensitivity import FULL, QUICK, sweep_points
from homovis.sim.simulation import SimulationSettings, simulate
from homovis.sim.sweeps import SweepPoint, run_point, run_sweep
from homovis.studies.comparison import QUICK_COMPARISON_NOISE_PX

# module-scoped fixtures: keep this file on one xdist worker (--dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_reproduce")


class SubmitOnly:
    """The smallest executor the runner accepts: submit() returning objects with result()."""

    def __init__(self) -> None:
        self.submitted = 0

    def submit(self, function, *args):
        self.submitted += 1
        future = Future()
        future.set_result(function(*args))
        return future


def short_point(sigma: float) -> SweepPoint:
    settings = SimulationSettings(measurement="image", sigma_px=sigma, duration_s=20.0)
    return SweepPoint("noise", "sigma_px", sigma, settings, FIG4_START, seeds=3)


def test_a_point_summarizes_runs_that_each_replay_alone():
    point = short_point(0.5)
    summary = run_point(point)
    assert [run["seed"] for run in summary.runs] == [0, 1, 2]
    alone = [
        simulate(np.asarray(FIG4_START), replace(point.settings, seed=seed)).final_position_error_m[
            0
        ]
        for seed in (0, 1, 2)
    ]
    assert [run["final_position_error_m"] for run in summary.runs] == alone
    assert summary.median_position_m == np.median(alone)
    assert summary.p90_position_m == pytest.approx(np.percentile(alone, 90), rel=1e-12)


def test_sweep_results_keep_the_order_of_the_points_on_any_executor():
    points = [short_point(s) for s in (1.0, 0.0)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        threaded = run_sweep(points, pool, progress=False)
    duck = SubmitOnly()
    sequential = run_sweep(points, duck, progress=False)
    assert duck.submitted == 2
    assert [s.point.value for s in threaded] == [1.0, 0.0]
    assert [s.median_position_m for s in threaded] == [s.median_position_m for s in sequential]


def test_sweep_plan_covers_every_figure_for_both_controllers():
    points = sweep_points(QUICK)
    kinds = {(p.sweep, p.settings.controller.name) for p in points}
    assert len(kinds) == 12  # 6 sweeps (noise, focal length, x0, d, n_z, outliers) x 2 laws
    full = sweep_points(FULL)
    true_focal = [p.settings.camera.alpha_x for p in full if p.sweep == "focal_length"]
    np.testing.assert_allclose(sorted(set(true_focal)), [400, 500, 600, 700, 800])  # f / 10 um
    assert all(p.settings.controller.alpha_x == 600.0 for p in points)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    return out


EXPECTED_FILES = [
    "report.md",
    "fig3_trajectories_and_paths.png",
    "fig4_time_series_published.png",
    "fig4_time_series_rederived.png",
    "fig4h_noise.png",
    "fig5_calibration.png",
    "fig6_plane.png",
    "estimators_constrained_vs_general.png",
    "sweeps.csv",
    "printed_vs_rigid.csv",
    "lyapunov.csv",
    "closed_loop_bounds.csv",
    "trajectory_options.csv",
    "fig3.csv",
    "fig4_published.csv",
    "outliers.png",
    "region_of_attraction.png",
    "region_of_attraction.csv",
    "image_tracks.png",
    "sweep_runs.csv",
    "camera_offset.csv",
    "controllers.csv",
    "controller_runs.csv",
    "controllers_compared.png",
    "wide_basin.csv",
    "wide_basin.png",
    "wide_basin_accuracy.csv",
    "cars.csv",
    "car_paths.png",
]


def test_reproduce_quick_writes_every_figure_table_and_the_report(quick_run):
    for name in EXPECTED_FILES:
        assert (quick_run / name).stat().st_size > 0, name
    report = (quick_run / "report.md").read_text()
    assert "Mode: **quick**" in report and "fewer seeds" in report
    for title in (
        "Fig. 3",
        "Fig. 4 (a)-(g)",
        "Fig. 4(h)",
        "Fig. 5 (left)",
        "Fig. 5 (right)",
        "Fig. 6",
        "Printed vs rigid",
        "Lyapunov",
        "Region of attraction",
        "Wrong matches",
        "A camera 0.3 m ahead of the axle",
        "Controllers compared",
        "Wide basin (extended controller)",
        "Wide basin: accuracy",
        "Cars: extended-car beside the Reeds-Shepp shortest paths",
    ):
        assert title in report, title


def test_the_quick_cars_row_parks_within_its_steering_limit(quick_run):
    """The Fig. 4 start of the smaller car: parked, steering below 26.565 deg, its path a
    bounded multiple of the Reeds-Shepp path (1.70 in one run)."""
    with (quick_run / "cars.csv").open() as handle:
        [row] = list(csv.DictReader(handle))
    assert float(row["converged"]) == 1.0
    assert float(row["max_abs_steer_deg"]) < 26.5650511771
    assert 1.0 <= float(row["length_ratio_median"]) <= 3.4


def test_the_wide_basin_section_covers_four_grids_and_both_laws(quick_run):
    with (quick_run / "wide_basin.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert {row["grid"] for row in rows} == {"ahead", "behind", "ahead ±45°", "behind ±45°"}
    assert len(rows) == 4 * 3 and all(row["any_nan"] == "False" for row in rows)
    extended = [r for r in rows if r["controller"] == "extended" and r["measurement"] == "exact"]
    assert all(float(r["lyapunov_within_fraction"]) >= 0.99 for r in extended)


def test_region_of_attraction_has_no_nan(quick_run):
    with (quick_run / "region_of_attraction.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    # every compared controller, exact and image grids
    assert len(rows) == 2 * len(COMPARED) and all(row["any_nan"] == "False" for row in rows)


def _report_table(report: str, title: str) -> list[dict[str, str]]:
    """The rows of the Markdown table under the section ``title`` of report.md."""
    section = report.split(f"## {title}", 1)[1].split("\n## ", 1)[0]
    lines = [line for line in section.splitlines() if line.startswith("|")]
    header = [cell.strip() for cell in lines[0].strip("|").split("|")]
    return [
        dict(zip(header, (c.strip() for c in line.strip("|").split("|")), strict=True))
        for line in lines[2:]
    ]


def test_report_numbers_are_the_csv_numbers(quick_run):
    with (quick_run / "sweeps.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(sweep_points(QUICK))
    table = _report_table((quick_run / "report.md").read_text(), "Fig. 4(h): noise")
    noise = [r for r in rows if r["sweep"] == "noise"]
    assert len(table) == len(noise) > 0
    for row, cell in zip(noise, table, strict=True):
        assert (cell["controller"], float(cell["value"])) == (
            row["controller"],
            float(row["value"]),
        )
        assert cell["median_position_error_m"] == _format(float(row["median_position_error_m"]))


def _replay(settings_file, row: dict[str, str], out) -> dict:
    """``homovis simulate`` of one CSV row (its settings file, seed and start) as JSON."""
    arguments = ["simulate", "--settings", str(settings_file), "--seed", row["seed"]]
    arguments += ["--json", str(out), "--start"]
    arguments += [row["start_x_m"], row["start_z_m"], row["start_phi_deg"]]
    assert main(arguments) == 0
    return json.loads(out.read_text())


def test_any_sweep_run_replays_alone_from_its_csv_row(quick_run, tmp_path):
    with (quick_run / "sweep_runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == sum(p.seeds for p in sweep_points(QUICK))
    seeds = [int(r["seed"]) for r in rows if r["sweep"] == "noise" and r["value"] == "1.0"]
    assert len(set(seeds)) == QUICK.seeds  # every run of a point has its own seed
    row = next(r for r in rows if r["sweep"] == "outliers" and r["seed"] == "2")
    replay = _replay(quick_run / row["settings_file"], row, tmp_path / "replay.json")
    assert replay["final_position_error_m"] == float(row["final_position_error_m"])
    assert replay["status"] == row["status"]


def test_the_comparison_table_is_its_csv_and_every_run_replays(quick_run, tmp_path):
    with (quick_run / "controllers.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    table = _report_table((quick_run / "report.md").read_text(), "Controllers compared")
    assert len(table) == len(rows) == len(COMPARED) * (2 + len(QUICK_COMPARISON_NOISE_PX))
    for row, cell in zip(rows, table, strict=True):
        assert (cell["case"], cell["controller"]) == (row["case"], row["controller"])
        assert cell["converged_fraction"] == _format(float(row["converged_fraction"]))
    with (quick_run / "controller_runs.csv").open() as handle:
        runs = list(csv.DictReader(handle))
    row = next(
        r
        for r in runs
        if r["controller"] == "decomposition" and r["case"].startswith("grid, sigma")
    )
    replay = _replay(quick_run / row["settings_file"], row, tmp_path / "replay.json")
    assert replay["final_position_error_m"] == float(row["final_position_error_m"])
    assert replay["path_length_m"] == float(row["path_length_m"])
    assert replay["controller"] == "decomposition"


def test_extended_runs_the_comparisons_image_grid_on_every_start():
    from homovis.experiments.sensitivity import FULL
    from homovis.studies.catalogue import STUDIES, Config

    study = next(s for s in STUDIES if s.name == "comparison")

    def image_starts(config):
        runs = [t for t in study.tasks(config) if t.function.__name__ == "run_case"]
        image = [t for t in runs if t.arguments[2].key == "image"]
        return sum(len(t.arguments[0]) for t in image)

    controllers = ("published",)
    assert image_starts(Config(FULL, False, controllers, extended=True)) == 625
    assert image_starts(Config(FULL, False, controllers)) == 57


@pytest.mark.parametrize("quick", [False, True])
def test_the_subsampled_grids_cover_every_heading(quick):
    from homovis.experiments.sensitivity import FULL
    from homovis.studies.comparison import attraction_grid, image_grid
    from homovis.studies.study import Config

    config = Config(FULL, quick)
    for grid in (attraction_grid(quick), image_grid(config)):
        assert len(np.unique(np.round(np.degrees(grid[:, 2])))) == 5
    assert main(["reproduce", "--quick", "--extended"]) == 2

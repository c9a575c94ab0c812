"""The Section V sweeps: noise, calibration, plane, wrong matches, period and latency.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from homovis.experiments.sensitivity import SWEEP_SIGMA_PX, SWEEPS, sweep_points
from homovis.figures.sweeps import sweep_figure
from homovis.sim.settings_io import settings_json
from homovis.sim.sweeps import PointSummary, run_point, settings_file_name
from homovis.studies.report import Section
from homovis.studies.study import Config, Task

SWEEP_FIGURES = (
    ("fig4h_noise.png", ("noise",), "Fig. 4(h): final error against image noise"),
    (
        "fig5_calibration.png",
        ("focal_length", "principal_point"),
        f"Fig. 5: final error against calibration errors (sigma = {SWEEP_SIGMA_PX} px)",
    ),
    (
        "outliers.png",
        ("outliers",),
        f"Final error against wrong matches, robust path (sigma = {SWEEP_SIGMA_PX} px)",
    ),
    (
        "fig6_plane.png",
        ("plane_distance", "plane_normal"),
        "Fig. 6: final error against the controller's plane estimate "
        f"(sigma = {SWEEP_SIGMA_PX} px)",
    ),
)


def _sweep_row(summary: PointSummary) -> dict:
    row = summary.row()
    if row["sweep"] in ("plane_distance", "plane_normal"):
        estimate = summary.point.settings.controller
        row["estimated_nz_over_d_per_m"] = estimate.n_z / estimate.d  # type: ignore[attr-defined]
    return row


def sections(results: list, config: Config) -> list[Section]:
    """The study's report sections from its tasks' results.

    Parameters
    ----------
    results : list
        The tasks' results, in the order of ``tasks(config)``.
    config : Config
        The same configuration.

    Returns
    -------
    list of Section
        The study's report sections.
    """
    summaries = results
    rows, seeds = [_sweep_row(s) for s in summaries], config.plan.seeds
    sections = []
    for sweep, (_, label) in SWEEPS.items():
        chosen = [
            {k: v for k, v in row.items() if k not in ("sweep", "parameter")}
            for row in rows
            if row["sweep"] == sweep
        ]
        sections.append(
            Section(
                label.split(":")[0] + f": {sweep.replace('_', ' ')}",
                f"{label}. Start (-5, -15, 5°), image measurements, {seeds} seeds per point, "
                "noise "
                + (f"sigma = {SWEEP_SIGMA_PX} px" if sweep != "noise" else "as given")
                + f", run i with noise seed i (0-{seeds - 1}). Data `sweeps.csv`; every run "
                "with its seed in `sweep_runs.csv`, replayed by `homovis simulate --settings "
                "sweep_settings/<file> --seed S --start X Z PHI`.",
                chosen,
            )
        )
    # the files behind all the sweep sections go with the first
    sections[0].figures = {
        name: sweep_figure(summaries, sweeps, title) for name, sweeps, title in SWEEP_FIGURES
    }
    sections[0].extra_rows = {
        "sweeps.csv": rows,
        "sweep_runs.csv": [run for s in summaries for run in s.run_rows()],
    }
    sections[0].files = {
        settings_file_name(s.point): settings_json(s.point.settings) for s in summaries
    }
    return sections


def tasks(config: Config) -> list[Task]:
    """The study's tasks.

    Parameters
    ----------
    config : Config
        What this reproduce run varies (quick mode, the controllers, ``--extended``).

    Returns
    -------
    list of Task
        Plain function calls an executor can run anywhere.
    """
    return [Task(run_point, (p,)) for p in sweep_points(config.plan)]

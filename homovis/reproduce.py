"""``homovis reproduce``: every experiment of Sections IV-V, as figures, CSV and a report.

Writes into ``out`` (default ``results/``): one PNG per figure, the data behind
each as CSV, and ``report.md`` with one table per experiment; every number in the
report comes from this run, with its settings and seeds.  ``quick`` uses fewer
seeds and sweep points (the report says so).
"""

from __future__ import annotations

import csv
import math
import platform
import time
from collections.abc import Iterable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from homovis.controller import Controller
from homovis.experiments import attraction
from homovis.experiments import closed_loop as loops
from homovis.experiments.estimation import constrained_vs_general
from homovis.experiments.sensitivity import FULL, QUICK, SWEEP_SIGMA_PX, SWEEPS, sweep_points
from homovis.figures.attraction import attraction_figure
from homovis.figures.closed_loop import fig3_figure, run_panels_figure
from homovis.figures.estimation import constrained_vs_general_figure
from homovis.figures.images import image_tracks_figure
from homovis.figures.sweeps import sweep_figure
from homovis.scene import make_scene
from homovis.settings_io import settings_json
from homovis.simulation import DEFAULT_PERIOD_S, SimulationResult, SimulationSettings, simulate
from homovis.sweeps import default_workers, run_point, settings_file_name

FIGURE_DPI = 110
QUICK_GRID_STEP = 20  # quick mode runs every 20th start of the region-of-attraction grid


@dataclass
class Report:
    """Sections of report.md, in order."""

    quick: bool
    sections: list[str] = field(default_factory=list)

    def add(self, title: str, text: str, rows: list[dict] | None = None) -> None:
        body = [f"## {title}", "", text.strip(), ""]
        if rows:
            body += [_markdown_table(rows), ""]
        self.sections.append("\n".join(body))


def reproduce(
    out: Path | str = "results", quick: bool = False, executor: Executor | None = None
) -> Path:
    """Run everything, write figures, CSV and report.md into ``out``; returns the report path.

    Every experiment is a task on ``executor`` (default: a process pool over the cores),
    so the two cores of a small machine stay busy; results are written in a fixed order.
    """
    if executor is None:
        with ProcessPoolExecutor(max_workers=default_workers()) as pool:
            return reproduce(out, quick, pool)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    plan = QUICK if quick else FULL
    seeds = plan.seeds
    jobs = _submit_all(executor, plan, quick)
    results = {key: [f.result() for f in futures] for key, futures in _wait(jobs).items()}

    report = Report(quick)
    _fig3(out, report, results["fig3"][0])
    _fig4(out, report, results["fig4"])
    _bounds(out, report, results["bounds"], results["noisy"], seeds)
    _printed_vs_rigid(out, report, results["printed_vs_rigid"][0])
    _sweeps(out, report, results["sweeps"], plan)
    _trajectory_options(out, report, [row for rows in results["options"] for row in rows])
    _lyapunov(out, report, results["lyapunov"])
    _estimators(out, report, results["estimators"][0])
    _attraction(out, report, results, quick)

    elapsed = time.perf_counter() - began
    header = [
        "# homovis reproduce: report",
        "",
        f"Mode: **{'quick' if quick else 'full'}** ({seeds} seeds per sweep point"
        + ("; fewer seeds and sweep points than the full run" if quick else "")
        + f"). Wall time {elapsed:.0f} s on {default_workers()} cores, Python "
        f"{platform.python_version()}, NumPy {np.__version__}.",
        "",
        "Defaults unless a table says otherwise: rigid world (a camera fixed on the robot), "
        f"control period {DEFAULT_PERIOD_S:g} s, k13 = 1, k33 = 0.2, T1 = 40 s, T2 = 80 s, "
        "k_t = 1.5, camera f = 6 mm with 10 um pixels (alpha_x = 600 px), 640 x 480 px, plane "
        "d = 15 m, n = (0, -0.724, -0.69), 100 plane and 40 off-plane points (scene seed 0), "
        "controller's plane estimate equal to the truth. A run has converged when it ends within "
        "0.1 m and 1 deg of the target. Run i of a batch draws its noise from seed "
        "first_seed + i (its own streams: it is the same run alone), first_seed as given.",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(header) + "\n" + "\n".join(report.sections))
    return path


def _submit_all(executor: Executor, plan, quick: bool) -> dict[str, list]:
    """Every task, longest first within each kind; {kind: [futures]}."""
    seeds = plan.seeds
    submit = executor.submit
    jobs: dict[str, list[Future[Any]]] = {
        "sweeps": [submit(run_point, p) for p in sweep_points(plan)]
    }
    jobs["options"] = [
        submit(loops.trajectory_option_outcomes, g, r, 0.3, seeds, "published")
        for g, r in loops.TRAJECTORY_CHOICES
        if not quick or g == "initial"
    ]
    jobs["lyapunov"] = [
        submit(loops.lyapunov_check, law, label)
        for law in loops.LAWS
        for label in loops.PAPER_STARTS
    ]
    jobs["bounds"] = [
        submit(_paper_starts, law, measurement)
        for law in loops.LAWS
        for measurement in ("exact", "image")
    ]
    jobs["noisy"] = [submit(loops.noisy_seeds, 0.3, seeds, law, 0) for law in loops.LAWS]
    jobs["fig4"] = [submit(loops.fig4, 0.3, 1, law) for law in loops.LAWS]
    jobs["fig3"] = [submit(loops.fig3)]
    jobs["printed_vs_rigid"] = [submit(loops.printed_vs_rigid, "exact")]
    jobs["estimators"] = [
        submit(constrained_vs_general, trials=100 if quick else 500, progress=False)
    ]
    grid = np.vstack([attraction.AHEAD, attraction.BEHIND])[:: QUICK_GRID_STEP if quick else 1]
    for law in loops.LAWS:
        jobs[f"attraction {law} exact"] = [submit(attraction.attraction, grid, law, "exact")]
        chunks = np.array_split(grid, 2 if quick else 8)
        offsets = np.cumsum([0] + [len(chunk) for chunk in chunks[:-1]])
        jobs[f"attraction {law} image"] = [
            submit(attraction.attraction, chunk, law, "image", attraction.ROA_SIGMA_PX, int(first))
            for first, chunk in zip(offsets, chunks, strict=True)
        ]
    return jobs


def _wait(jobs: dict[str, list]) -> dict[str, list]:
    """Block on every future with one progress bar; return ``jobs`` unchanged."""
    everything = [f for futures in jobs.values() for f in futures]
    for future in tqdm(everything, desc="homovis reproduce"):
        future.result()
    return jobs


def _paper_starts(law: str, measurement: str) -> SimulationResult:
    return simulate(
        loops.starts_array(loops.PAPER_STARTS),
        SimulationSettings(controller=Controller(law=law), measurement=measurement),
    )


# --- sections ------------------------------------------------------------------------------


def _fig3(out: Path, report: Report, result: SimulationResult) -> None:
    labels = list(loops.FIG3_STARTS)
    camera = result.settings.camera
    scene = make_scene(camera, result.settings.plane, seed=result.settings.scene_seed)
    tracks = [(label, result.pose[:, i]) for i, label in enumerate(labels)]
    image_tracks_figure(camera, scene, tracks).savefig(out / "image_tracks.png", dpi=FIGURE_DPI)
    fig3_figure(result, labels).savefig(out / "fig3_trajectories_and_paths.png", dpi=FIGURE_DPI)
    _write_series(out / "fig3.csv", result, labels)
    report.add(
        "Fig. 3: desired trajectories and paths",
        "Published controller, exact measurements, rigid world. Figure "
        "`fig3_trajectories_and_paths.png`, data `fig3.csv`; the scene points' image "
        "trajectories against the image border: `image_tracks.png`.",
        _run_rows(result, labels),
    )


def _fig4(out: Path, report: Report, pairs: list) -> None:
    rows = []
    for law, (clean, noisy) in zip(loops.LAWS, pairs, strict=True):
        name = f"fig4_time_series_{law}.png"
        run_panels_figure([("noise-free", clean, 0), ("sigma = 0.3 px", noisy, 0)]).savefig(
            out / name, dpi=FIGURE_DPI
        )
        _write_series(out / f"fig4_{law}.csv", clean, ["noise-free"], noisy, ["sigma 0.3 px"])
        rows += _run_rows(clean, [f"{law}, noise-free"]) + _run_rows(
            noisy, [f"{law}, sigma 0.3 px"]
        )
    report.add(
        "Fig. 4 (a)-(g): the run from (-5, -15, 5°)",
        "Image measurements, noise-free and sigma = 0.3 px (noise seed 1). Figures "
        "`fig4_time_series_published.png` (the paper's controller) and "
        "`fig4_time_series_rederived.png`; data `fig4_<controller>.csv`.",
        rows,
    )


def _bounds(out: Path, report: Report, batches: list, noisy: list, seeds: int) -> None:
    rows = []
    labels = [(law, m) for law in loops.LAWS for m in ("exact", "image")]
    for (law, measurement), result in zip(labels, batches, strict=True):
        rows.append(
            _outcome_row(loops.outcome(f"{law}, {measurement}, 4 paper starts", result), result)
        )
    for law, result in zip(loops.LAWS, noisy, strict=True):
        label = f"{law}, image, sigma 0.3 px, {seeds} seeds"
        rows.append(_outcome_row(loops.outcome(label, result), result))
    _write_rows(out / "closed_loop_bounds.csv", rows)
    report.add(
        "Closed loop from the paper's starts (rigid world)",
        "Final errors at t = 100 s, and the largest tracking errors |h13 - h13d| [px] and "
        "|h33 - h33d| over the run (largest over the row's runs). The noisy rows' runs have "
        f"noise seeds 0-{seeds - 1}, one each.",
        rows,
    )


def _printed_vs_rigid(out: Path, report: Report, runs: dict) -> None:
    rows = [
        _outcome_row(loops.outcome(f"{law} controller, {world} world", result), result)
        for (law, world), result in runs.items()
    ]
    _write_rows(out / "printed_vs_rigid.csv", rows)
    report.add(
        "Printed vs rigid kinematics",
        "Exact measurements, the paper's four starts. In the rigid world (x' = -v sin phi) both "
        "controllers converge; in the printed world (eq. 4 as printed, x' = +v sin phi) the "
        "trajectory design, which steers the heading towards phi_t, turns the robot away from "
        "the target and no run converges.",
        rows,
    )


def _sweeps(out: Path, report: Report, summaries, plan) -> None:
    rows = [s.row() for s in summaries]
    for row in rows:
        if row["sweep"] in ("plane_distance", "plane_normal"):
            d = row["value"] if row["sweep"] == "plane_distance" else 15.0
            n_z = row["value"] if row["sweep"] == "plane_normal" else -0.69
            row["estimated_nz_over_d_per_m"] = n_z / d
    _write_rows(out / "sweeps.csv", rows)
    _write_rows(out / "sweep_runs.csv", [run for s in summaries for run in s.run_rows()])
    for summary in summaries:
        path = out / settings_file_name(summary.point)
        path.parent.mkdir(exist_ok=True)
        path.write_text(settings_json(summary.point.settings))
    figures = (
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
    for name, sweeps, title in figures:
        sweep_figure(summaries, sweeps, title).savefig(out / name, dpi=FIGURE_DPI)
    for sweep, (_, label) in SWEEPS.items():
        chosen = [
            {k: v for k, v in row.items() if k not in ("sweep", "parameter")}
            for row in rows
            if row["sweep"] == sweep
        ]
        report.add(
            label.split(":")[0] + f": {sweep.replace('_', ' ')}",
            f"{label}. Start (-5, -15, 5°), image measurements, {plan.seeds} seeds per point, "
            "noise "
            + (f"sigma = {SWEEP_SIGMA_PX} px" if sweep != "noise" else "as given")
            + f", run i with noise seed i (0-{plan.seeds - 1}). Data `sweeps.csv`; every run "
            "with its seed in `sweep_runs.csv`, replayed by `homovis simulate --settings "
            "sweep_settings/<file> --seed S --start X Z PHI`.",
            chosen,
        )


def _trajectory_options(out: Path, report: Report, outcomes: list) -> None:
    rows = [
        {
            "choice": row.label,
            "median_position_error_m": row.median_position_m,
            "max_position_error_m": row.max_position_m,
            "median_orientation_error_deg": row.median_orientation_deg,
            "max_orientation_error_deg": row.max_orientation_deg,
            "converged_fraction": row.converged_fraction,
        }
        for row in outcomes
    ]
    _write_rows(out / "trajectory_options.csv", rows)
    report.add(
        "Open choices of the desired trajectories (docs/design-notes.md §3)",
        "Published controller, image measurements. g_t from phi_t(0) (`initial`, default) or "
        "from the current phi_t; the phi_t-driven part of dh13d/dt left out (`none`, default), "
        "from a first-order filtered derivative (tau = 2 s) or from a raw backward difference.",
        rows,
    )


def _lyapunov(out: Path, report: Report, summaries: list[dict]) -> None:
    rows = []
    labels = [(law, label) for law in loops.LAWS for label in loops.PAPER_STARTS]
    for (law, label), summary in zip(labels, summaries, strict=True):
        rows.append(
            {
                "controller": law,
                "start": label,
                "fraction_V_not_increasing": summary["fraction_not_increasing"],
                "max_V_dot_per_s": summary["max_V_dot"],
                "t_of_max_s": summary["t_of_max_V_dot"],
                "V_increases_on_s": "; ".join(
                    f"{a:.1f}-{b:.1f}" for a, b in summary["positive_intervals_s"]
                ),
                "integration": summary["failure"] or f"reached t = {summary['t_end']:.0f} s",
            }
        )
    _write_rows(out / "lyapunov.csv", rows)
    report.add(
        "Lyapunov function (12)-(13) along the continuous exact loop (CasADi)",
        "V = (z - z_d)^2/2 + (phi - phi_d)^2/2 with, for t <= T1, z_d and phi_d the pose on the "
        "robot's current line to the target where eq. (3) equals (h13d, h33d) (the paper leaves "
        "them undefined), and z_d = phi_d = 0 for t > T1 (Table I). dV/dt from eq. (13) with the "
        "references' rates by automatic differentiation; 'increases' means dV/dt > 1e-9 /s. "
        "V adds m^2 and rad^2 as plain SI numbers, as eq. (12) does, so V and dV/dt carry no "
        "single unit. "
        "The paper claims dV/dt < 0 throughout; where the table shows increases, the claim "
        "fails for that run.",
        rows,
    )


def _attraction(out: Path, report: Report, results: dict, quick: bool) -> None:
    maps = [
        attraction.merge(results[f"attraction {law} {kind}"])
        for law in loops.LAWS
        for kind in ("exact", "image")
    ]
    attraction_figure(maps).savefig(out / "region_of_attraction.png", dpi=FIGURE_DPI)
    rows = [m.summary() for m in maps]
    _write_rows(out / "region_of_attraction.csv", rows)
    starts = len(maps[0].starts)
    report.add(
        "Region of attraction",
        f"{starts} starts"
        + (f" (every {QUICK_GRID_STEP}th of the full grid: quick mode)" if quick else "")
        + ": target ahead, x in [-10, 10] m, z in [-25, -5] m, phi in [-30, 30] deg (10 x 10 x 5), "
        "and target behind, z in [5, 25] m (5 x 5 x 5). Starts that do not see 4 plane and 2 "
        "off-plane points are `scene_not_in_view`, not controller failures. Image runs: sigma = "
        f"{attraction.ROA_SIGMA_PX} px. `any_nan` checks every time series of every run. Figure "
        "`region_of_attraction.png`.",
        rows,
    )


def _estimators(out: Path, report: Report, study) -> None:
    constrained_vs_general_figure(study).savefig(
        out / "estimators_constrained_vs_general.png", dpi=FIGURE_DPI
    )
    rows = [
        {
            "sigma_px": r.sigma_px,
            "plane_points": study.plane_points,
            "estimator": r.estimator,
            **{f"rms_{q}": v for q, v in r.rms.items()},
        }
        for r in study.by_noise
    ] + [
        {
            "sigma_px": r.sigma_px,
            "plane_points": n,
            "estimator": r.estimator,
            **{f"rms_{q}": v for q, v in r.rms.items()},
        }
        for n, r in study.by_point_count
    ]
    _write_rows(out / "estimators.csv", rows)
    report.add(
        "Homography estimators: general DLT vs planar-motion DLT",
        f"Start (-5, -15, 5°), {study.by_noise[0].trials} trials per point (fresh target and "
        "current noise each), same noise for both estimators. RMS errors of h13 [px], h33, "
        "phi and phi_t [rad]. Figure `estimators_constrained_vs_general.png`.",
        rows,
    )


# --- helpers -------------------------------------------------------------------------------


def _run_rows(result: SimulationResult, labels: list[str]) -> list[dict]:
    tracking_h13, tracking_h33 = result.tracking_error()
    rows = []
    for i, label in enumerate(labels):
        x, z, phi = result.final_pose[i]
        rows.append(
            {
                "run": label,
                "final_x_m": x,
                "final_z_m": z,
                "final_phi_deg": math.degrees(phi),
                "max_abs_h13_minus_h13d_px": tracking_h13[i],
                "max_abs_h33_minus_h33d": tracking_h33[i],
                "status": result.final_status[i],
            }
        )
    return rows


def _outcome_row(row, result: SimulationResult) -> dict:
    tracking_h13, tracking_h33 = result.tracking_error()
    return {
        "runs": row.label,
        "median_position_error_m": row.median_position_m,
        "max_position_error_m": row.max_position_m,
        "median_orientation_error_deg": row.median_orientation_deg,
        "max_orientation_error_deg": row.max_orientation_deg,
        "converged_fraction": row.converged_fraction,
        "max_abs_h13_minus_h13d_px": float(tracking_h13.max()),
        "max_abs_h33_minus_h33d": float(tracking_h33.max()),
        "statuses": ";".join(f"{k}={v}" for k, v in row.statuses.items()),
    }


def _write_series(path: Path, *groups) -> None:
    """Long-format time series of (result, labels) pairs."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            [
                "run",
                "t_s",
                "x_m",
                "z_m",
                "phi_deg",
                "v_m_per_s",
                "omega_deg_per_s",
                "h13_px",
                "h33",
                "h13_d_px",
                "h33_d",
                "status",
            ]
        )
        for result, labels in zip(groups[::2], groups[1::2], strict=True):
            for i, label in enumerate(labels):
                for k, t in enumerate(result.t):
                    x, z, phi = result.pose[k, i]
                    writer.writerow(
                        [
                            label,
                            f"{t:.3f}",
                            f"{x:.6f}",
                            f"{z:.6f}",
                            f"{math.degrees(phi):.6f}",
                            f"{result.v[k, i]:.6f}",
                            f"{math.degrees(result.omega[k, i]):.6f}",
                            f"{result.h13[k, i]:.6f}",
                            f"{result.h33[k, i]:.8f}",
                            f"{result.h13_d[k, i]:.6f}",
                            f"{result.h33_d[k, i]:.8f}",
                            int(result.status[k, i]),
                        ]
                    )


def _write_rows(path: Path, rows: list[dict]) -> None:
    names = list(dict.fromkeys(key for row in rows for key in row))
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        writer.writeheader()
        writer.writerows(rows)


def _format(value: object) -> str:
    if isinstance(value, float | np.floating):
        number = float(value)
        if number == 0 or 1e-3 <= abs(number) < 1e5:
            return f"{number:.4g}"
        return f"{number:.3e}"
    return str(value)


def _markdown_table(rows: Iterable[dict]) -> str:
    rows = list(rows)
    names = list(dict.fromkeys(key for row in rows for key in row))
    lines = ["| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
    lines += [
        "| " + " | ".join(_format(row.get(name, "")) for name in names) + " |" for row in rows
    ]
    return "\n".join(lines)

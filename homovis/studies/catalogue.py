"""The studies of ``homovis reproduce``: what each runs (tasks) and what it reports (sections).

A ``Study`` lists its tasks — plain function calls that an executor can run anywhere — and
turns their results into ``Section`` objects (``homovis.studies.report``).  ``STUDIES`` is in
report order; ``homovis.studies.reproduce`` submits the tasks, waits, and writes the sections.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from homovis.controllers.paper_law import Controller
from homovis.experiments import attraction, comparison
from homovis.experiments import closed_loop as loops
from homovis.experiments.estimation import constrained_vs_general
from homovis.experiments.sensitivity import SWEEP_SIGMA_PX, SWEEPS, SweepPlan, sweep_points
from homovis.figures.attraction import attraction_figure
from homovis.figures.closed_loop import fig3_figure, run_panels_figure
from homovis.figures.comparison import comparison_figure
from homovis.figures.estimation import constrained_vs_general_figure
from homovis.figures.images import image_tracks_figure
from homovis.figures.sweeps import sweep_figure
from homovis.sim.settings_io import settings_json
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate
from homovis.sim.sweeps import PointSummary, run_point, settings_file_name
from homovis.studies import rendered as rendered_study
from homovis.studies import wide_basin as wide_basin_study
from homovis.studies.report import Section

# Subsampling steps are prime to the 5 headings of the grid, so every heading is sampled.
QUICK_GRID_STEP = 21  # quick mode runs every 21st start of the region-of-attraction grid


@dataclass(frozen=True)
class Config:
    """What a reproduce run varies: the sweep plan, quick mode, and the controllers whose
    region of attraction it maps (any registered controllers)."""

    plan: SweepPlan
    quick: bool
    controllers: tuple[str, ...] = comparison.COMPARED
    extended: bool = False  # the comparison's image grid on every start, the rendered images


@dataclass(frozen=True)
class Task:
    """One call for an executor: ``function(*arguments)``."""

    function: Callable[..., Any]
    arguments: tuple = ()


@dataclass(frozen=True)
class Study:
    """What a study runs, and how its results become report sections."""

    name: str
    tasks: Callable[[Config], list[Task]]
    sections: Callable[[list[Any], Config], list[Section]]


def paper_starts(law: str, measurement: str) -> SimulationResult:
    """One law from the paper's four starts."""
    return simulate(
        loops.starts_array(loops.PAPER_STARTS),
        SimulationSettings(controller=Controller(law=law), measurement=measurement),
    )


# --- Fig. 3 and 4 --------------------------------------------------------------------------


def _fig3(results: list, config: Config) -> list[Section]:
    [result] = results
    labels = list(loops.FIG3_STARTS)
    tracks = [(label, result.pose[:, i]) for i, label in enumerate(labels)]
    figures = {
        "image_tracks.png": image_tracks_figure(result.settings.camera, result.scene, tracks),
        "fig3_trajectories_and_paths.png": fig3_figure(result, labels),
    }
    return [
        Section(
            "Fig. 3: desired trajectories and paths",
            "Published controller, exact measurements, rigid world. Figure "
            "`fig3_trajectories_and_paths.png`, data `fig3.csv`; the scene points' image "
            "trajectories against the image border: `image_tracks.png`.",
            _run_rows(result, labels),
            figures=figures,
            series={"fig3.csv": [(label, result, i) for i, label in enumerate(labels)]},
        )
    ]


def _fig4(results: list, config: Config) -> list[Section]:
    rows, figures, series = [], {}, {}
    for law, (clean, noisy) in zip(loops.LAWS, results, strict=True):
        runs = [("noise-free", clean, 0), ("sigma = 0.3 px", noisy, 0)]
        figures[f"fig4_time_series_{law}.png"] = run_panels_figure(runs)
        series[f"fig4_{law}.csv"] = [("noise-free", clean, 0), ("sigma 0.3 px", noisy, 0)]
        rows += _run_rows(clean, [f"{law}, noise-free"]) + _run_rows(
            noisy, [f"{law}, sigma 0.3 px"]
        )
    return [
        Section(
            "Fig. 4 (a)-(g): the run from (-5, -15, 5°)",
            "Image measurements, noise-free and sigma = 0.3 px (noise seed 1). Figures "
            "`fig4_time_series_published.png` (the paper's controller) and "
            "`fig4_time_series_rederived.png`; data `fig4_<controller>.csv`.",
            rows,
            figures=figures,
            series=series,
        )
    ]


# --- closed loop from the paper's starts ----------------------------------------------------

BOUNDS_CASES = [(law, m) for law in loops.LAWS for m in ("exact", "image")]


def _bounds_tasks(config: Config) -> list[Task]:
    tasks = [Task(paper_starts, case) for case in BOUNDS_CASES]
    return tasks + [Task(loops.noisy_seeds, (0.3, config.plan.seeds, law, 0)) for law in loops.LAWS]


def _bounds(results: list, config: Config) -> list[Section]:
    batches, noisy = results[: len(BOUNDS_CASES)], results[len(BOUNDS_CASES) :]
    rows = [
        _outcome_row(loops.outcome(f"{law}, {measurement}, 4 paper starts", result), result)
        for (law, measurement), result in zip(BOUNDS_CASES, batches, strict=True)
    ]
    for law, result in zip(loops.LAWS, noisy, strict=True):
        label = f"{law}, image, sigma 0.3 px, {config.plan.seeds} seeds"
        rows.append(_outcome_row(loops.outcome(label, result), result))
    return [
        Section(
            "Closed loop from the paper's starts (rigid world)",
            "Final errors at t = 100 s, and the largest tracking errors |h13 - h13d| [px] and "
            "|h33 - h33d| over the run (largest over the row's runs). The noisy rows' runs have "
            f"noise seeds 0-{config.plan.seeds - 1}, one each.",
            rows,
            csv_name="closed_loop_bounds.csv",
        )
    ]


def _printed_vs_rigid(results: list, config: Config) -> list[Section]:
    [runs] = results
    rows = [
        _outcome_row(loops.outcome(f"{law} controller, {world} world", result), result)
        for (law, world), result in runs.items()
    ]
    return [
        Section(
            "Printed vs rigid kinematics",
            "Exact measurements, the paper's four starts. In the rigid world (x' = -v sin phi) "
            "both controllers converge; in the printed world (eq. 4 as printed, x' = +v sin phi) "
            "the trajectory design, which steers the heading towards phi_t, turns the robot away "
            "from the target and no run converges.",
            rows,
            csv_name="printed_vs_rigid.csv",
        )
    ]


# --- Section V sweeps -------------------------------------------------------------------------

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


def _sweeps(summaries: list, config: Config) -> list[Section]:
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


# --- trajectory options, Lyapunov, estimators -------------------------------------------------


def _option_tasks(config: Config) -> list[Task]:
    return [
        Task(loops.trajectory_option_outcomes, (g, r, 0.3, config.plan.seeds, "published"))
        for g, r in loops.TRAJECTORY_CHOICES
        if not config.quick or g == "initial"
    ]


def _trajectory_options(results: list, config: Config) -> list[Section]:
    rows = [
        {
            "choice": row.label,
            "median_position_error_m": row.median_position_m,
            "max_position_error_m": row.max_position_m,
            "median_orientation_error_deg": row.median_orientation_deg,
            "max_orientation_error_deg": row.max_orientation_deg,
            "converged_fraction": row.converged_fraction,
        }
        for rows_of_choice in results
        for row in rows_of_choice
    ]
    return [
        Section(
            "Open choices of the desired trajectories (docs/design-notes.md §3)",
            "Published controller, image measurements. g_t from phi_t(0) (`initial`, default) or "
            "from the current phi_t; the phi_t-driven part of dh13d/dt left out (`none`, "
            "default), from a first-order filtered derivative (tau = 2 s) or from a raw backward "
            "difference.",
            rows,
            csv_name="trajectory_options.csv",
        )
    ]


LYAPUNOV_CASES = [(law, label) for law in loops.LAWS for label in loops.PAPER_STARTS]


def _lyapunov(results: list, config: Config) -> list[Section]:
    rows = [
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
        for (law, label), summary in zip(LYAPUNOV_CASES, results, strict=True)
    ]
    return [
        Section(
            "Lyapunov function (12)-(13) along the continuous exact loop (CasADi)",
            "V = (z - z_d)^2/2 + (phi - phi_d)^2/2 with, for t <= T1, z_d and phi_d the pose on "
            "the robot's current line to the target where eq. (3) equals (h13d, h33d) (the paper "
            "leaves them undefined), and z_d = phi_d = 0 for t > T1 (Table I). dV/dt from eq. "
            "(13) with the references' rates by automatic differentiation; 'increases' means "
            "dV/dt > 1e-9 /s. V adds m^2 and rad^2 as plain SI numbers, as eq. (12) does, so V "
            "and dV/dt carry no single unit. The paper claims dV/dt < 0 throughout; where the "
            "table shows increases, the claim fails for that run.",
            rows,
            csv_name="lyapunov.csv",
        )
    ]


def _estimators(results: list, config: Config) -> list[Section]:
    [study] = results
    rows = [
        {
            "sigma_px": r.sigma_px,
            "plane_points": n,
            "estimator": r.estimator,
            **{f"rms_{q}": v for q, v in r.rms.items()},
        }
        for n, r in [(study.plane_points, r) for r in study.by_noise] + list(study.by_point_count)
    ]
    return [
        Section(
            "Homography estimators: general DLT vs planar-motion DLT",
            f"Start (-5, -15, 5°), {study.by_noise[0].trials} trials per point (fresh target and "
            "current noise each), same noise for both estimators. RMS errors of h13 [px], h33, "
            "phi and phi_t [rad]. Figure `estimators_constrained_vs_general.png`.",
            rows,
            csv_name="estimators.csv",
            figures={"estimators_constrained_vs_general.png": constrained_vs_general_figure(study)},
        )
    ]


# --- region of attraction and the controllers compared ----------------------------------------

QUICK_IMAGE_GRID_STEP = 126  # quick mode: the image grid runs every 126th start (5)


def _grid(step: int) -> np.ndarray:
    """Every ``step``-th start of the region-of-attraction grid (ahead, then behind)."""
    return np.vstack([attraction.AHEAD, attraction.BEHIND])[::step]


def _attraction_grid(quick: bool) -> np.ndarray:
    return _grid(QUICK_GRID_STEP if quick else 1)


def _image_grid_step(config: Config) -> int:
    if config.extended:
        return 1
    return QUICK_IMAGE_GRID_STEP if config.quick else comparison.IMAGE_GRID_STEP


def _image_grid(config: Config) -> np.ndarray:
    return _grid(_image_grid_step(config))


QUICK_COMPARISON_NOISE_PX = (1.0,)  # quick mode compares the controllers at one noise level


def _comparison_noise(config: Config) -> tuple[float, ...]:
    return QUICK_COMPARISON_NOISE_PX if config.quick else config.plan.noise_px


def _comparison_plan(config: Config) -> list[tuple[tuple[str, str, float], Task]]:
    """((case, controller, sigma), task) of every run batch: the grids in chunks (start i of
    the grid with seed i), and the noise sweep's points."""
    plan = []
    for controller in config.controllers:
        for key, grid in (
            ("exact", _attraction_grid(config.quick)),
            ("image", _image_grid(config)),
        ):
            chunks = np.array_split(grid, 1 if config.quick else 4)
            offsets = np.cumsum([0] + [len(chunk) for chunk in chunks[:-1]])
            case = comparison.CASES[key]
            plan += [
                (
                    (key, controller, case.sigma_px),
                    Task(comparison.run_case, (chunk, controller, case, int(first))),
                )
                for first, chunk in zip(offsets, chunks, strict=True)
            ]
        plan += [
            (
                ("noise", controller, sigma),
                Task(comparison.noise_runs, (controller, sigma, config.plan.seeds)),
            )
            for sigma in _comparison_noise(config)
        ]
    return plan


def _comparison_results(results: list, config: Config) -> dict[tuple[str, str, float], Any]:
    """The merged runs of each (case, controller, sigma), in plan order."""
    merged: dict[tuple[str, str, float], list] = {}
    for (key, _), result in zip(_comparison_plan(config), results, strict=True):
        merged.setdefault(key, []).append(result)
    return {key: attraction.merge(parts) for key, parts in merged.items()}


def _comparison(results: list, config: Config) -> list[Section]:
    runs = _comparison_results(results, config)
    grids = {
        comparison.CASES[case].short: [
            runs[(case, c, comparison.CASES[case].sigma_px)] for c in config.controllers
        ]
        for case in ("exact", "image")
    }
    noise = [(sigma, a) for (case, _, sigma), a in runs.items() if case == "noise"]
    rows = [comparison.summary_row(_case(key).label, a) for key, a in runs.items()]
    every_run = [
        {
            "case": _case(key).label,
            "controller": a.controller,
            "settings_file": _comparison_file(key),
            **run,
        }
        for key, a in runs.items()
        for run in a.runs
    ]
    files = {
        _comparison_file(key): settings_json(comparison.case_settings(key[1], _case(key)))
        for key in runs
    }
    exact_grid, image_grid = _attraction_grid(config.quick), _image_grid(config)
    return [
        Section(
            "Region of attraction",
            f"{len(exact_grid)} starts with exact measurements"
            + (f" (every {QUICK_GRID_STEP}st of the full grid: quick mode)" if config.quick else "")
            + f", and {len(image_grid)} of them (every {_image_grid_step(config)}th; "
            "`--extended`: all) with "
            "sigma = 0.5 px and 10 % wrong matches through the robust estimator. Grid: target "
            "ahead, x in [-10, 10] m, z in [-25, -5] m, phi in [-30, 30] deg (10 x 10 x 5), and "
            "target behind, z in [5, 25] m (5 x 5 x 5); start i has noise seed i. "
            f"{comparison.DURATION_S:g} s runs. Starts that do not see 4 plane and 2 off-plane "
            "points are `scene_not_in_view`, not controller failures. `any_nan` checks every "
            "time series of every run. Figure `region_of_attraction.png` (exact measurements).",
            [a.summary() for results_of_case in grids.values() for a in results_of_case],
            csv_name="region_of_attraction.csv",
            figures={"region_of_attraction.png": attraction_figure(next(iter(grids.values())))},
        ),
        Section(
            "Controllers compared",
            "Every controller in the same world, from the same starts, with the same noise and "
            "wrong matches (a run's draws depend on its seed only), for "
            f"{comparison.DURATION_S:g} s "
            "(the paper's law keeps T1 = 40 s, T2 = 80 s). Over the in-view starts of each case: "
            "converged fraction (within 0.1 m and 1°), median and 90th-percentile final position "
            "error, median path length, the fraction of runs that lose the scene (a frame with "
            "fewer than 4 plane or 2 off-plane points in view; exact runs are scored by what their "
            "camera would have seen), the largest |v| and |omega|, and for `decomposition` the "
            "fraction of frames on which it chose a solution other than the one nearest the truth. "
            "`knows`: what the controller is given beyond the images. Noise rows: the Fig. 4(h) "
            f"start with {config.plan.seeds} seeds (DLT). Figure `controllers_compared.png`; every "
            "run in `controller_runs.csv`, replayed by `homovis simulate --settings "
            "comparison_settings/<file> --seed S --start X Z PHI`.",
            rows,
            csv_name="controllers.csv",
            figures={"controllers_compared.png": comparison_figure(grids, noise)},
            extra_rows={"controller_runs.csv": every_run},
            files=files,
        ),
    ]


def _case(key: tuple[str, str, float]) -> comparison.Case:
    case, _, sigma = key
    return comparison.noise_case(sigma) if case == "noise" else comparison.CASES[case]


def _comparison_file(key: tuple[str, str, float]) -> str:
    return f"comparison_settings/{_case(key).key}_{key[1]}.json"


# --- a camera off the axle --------------------------------------------------------------------

OFFSET_M = (0.3, 0.0)  # (forward, lateral): the camera 0.3 m ahead of the axle
OFFSET_LAWS = {
    "rederived, aware of the offset": Controller(law="rederived"),
    "rederived, unaware (camera assumed on the axle)": Controller(
        law="rederived", camera_offset=(0.0, 0.0)
    ),
}


def offset_runs(controller: Controller, sigma_px: float, runs: int) -> SimulationResult:
    """The paper's four starts (noise-free) or ``runs`` seeds from the Fig. 4 start."""
    starts = (
        loops.starts_array(loops.PAPER_STARTS)
        if sigma_px == 0
        else np.broadcast_to(np.asarray(loops.FIG4_START), (runs, 3))
    )
    measurement = "exact" if sigma_px == 0 else "image"
    settings = SimulationSettings(
        controller=controller, measurement=measurement, sigma_px=sigma_px, camera_offset=OFFSET_M
    )
    return simulate(starts, settings)


def _offset_tasks(config: Config) -> list[Task]:
    grid = _attraction_grid(config.quick)
    tasks = []
    for law in OFFSET_LAWS.values():
        tasks.append(Task(offset_runs, (law, 0.0, 4)))
        tasks.append(Task(offset_runs, (law, 0.3, config.plan.seeds)))
        tasks.append(Task(attraction.attraction, (grid, law, "exact", 0.0, 0, OFFSET_M)))
    return tasks


def _offset(results: list, config: Config) -> list[Section]:
    rows = []
    for k, label in enumerate(OFFSET_LAWS):
        exact, noisy, grid = results[3 * k : 3 * k + 3]
        summary = grid.summary()
        for name, result in (
            (f"{label}, exact, 4 paper starts", exact),
            (f"{label}, sigma 0.3 px, {config.plan.seeds} seeds", noisy),
        ):
            rows.append(_outcome_row(loops.outcome(name, result), result))
        rows.append(
            {
                "runs": f"{label}, exact, attraction grid ({len(grid.starts)} starts)",
                "converged_fraction": summary["converged_fraction_in_view"],
                "statuses": f"ahead {summary['converged_ahead_in_view']}, behind "
                f"{summary['converged_behind_in_view']} converged (in view)",
            }
        )
    return [
        Section(
            "A camera 0.3 m ahead of the axle",
            "Rigid world with the camera 0.3 m ahead of the axle (the state is the axle pose). "
            "Aware: the rederived law derived for the offset camera (the offset model's L), "
            "steering by the axle's bearing from identities (7); unaware: the axle-camera law. "
            "Paper starts with exact measurements; the Fig. 4 start with sigma = 0.3 px; the "
            "region-of-attraction grid with exact measurements. See docs/adding-a-model.md.",
            rows,
            csv_name="camera_offset.csv",
        )
    ]


# --- the list --------------------------------------------------------------------------------


def _single(function: Callable[..., Any], *arguments: Any) -> Callable[[Config], list]:
    return lambda config: [Task(function, arguments)]


STUDIES = [
    Study("fig3", _single(loops.fig3), _fig3),
    Study("fig4", lambda config: [Task(loops.fig4, (0.3, 1, law)) for law in loops.LAWS], _fig4),
    Study("bounds", _bounds_tasks, _bounds),
    Study("printed_vs_rigid", _single(loops.printed_vs_rigid, "exact"), _printed_vs_rigid),
    Study(
        "sweeps", lambda config: [Task(run_point, (p,)) for p in sweep_points(config.plan)], _sweeps
    ),
    Study("trajectory_options", _option_tasks, _trajectory_options),
    Study(
        "lyapunov",
        lambda config: [Task(loops.lyapunov_check, case) for case in LYAPUNOV_CASES],
        _lyapunov,
    ),
    Study("estimators", lambda config: [Task(_estimator_study, (config.quick,))], _estimators),
    Study("comparison", lambda config: [task for _, task in _comparison_plan(config)], _comparison),
    Study(
        "wide_basin",
        lambda config: [
            Task(f, a) for f, a in wide_basin_study.calls(config.quick, config.extended)
        ],
        lambda results, config: wide_basin_study.sections(results, config.quick, config.extended),
    ),
    Study("camera_offset", _offset_tasks, _offset),
    Study(
        "rendered",
        lambda config: [Task(f, a) for f, a in rendered_study.calls(config.extended)],
        lambda results, config: rendered_study.sections(results, config.extended),
    ),
]


def _estimator_study(quick: bool) -> Any:
    """The estimator comparison, with fewer trials in quick mode."""
    return constrained_vs_general(trials=100 if quick else 500, progress=False)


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


def _outcome_row(row: loops.OutcomeRow, result: SimulationResult) -> dict:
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

"""The wide-basin study of ``homovis reproduce``: the ``extended`` controller's basin on four
grids next to the paper's law's, its commands, its Lyapunov functions along the runs, its
accuracy from the paper's starts and under noise (``homovis.experiments.wide_basin``).

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from homovis.experiments import wide_basin as basin
from homovis.figures.wide_basin import basin_maps_figure
from homovis.studies.report import Section
from homovis.studies.study import Config, Task

# Every n-th start of each grid (steps prime to the 5 and 7 headings).
EXACT_STEP = {"quick": 47, "default": 1, "extended": 1}
IMAGE_STEP = {"quick": 401, "default": 11, "extended": 1}
IMAGE_PARTS = {"quick": 1, "default": 1, "extended": 4}
BATCHES = (("extended", "exact"), ("published", "exact"), ("extended", "image"))
NOISE_PX = 0.3
NOISE_SEEDS = {"quick": 3, "default": 20, "extended": 20}


def _mode(quick: bool, extended: bool) -> str:
    return "extended" if extended else "quick" if quick else "default"


def _plan(mode: str) -> list[tuple[tuple[str, str, str], tuple]]:
    """((grid, controller, measurement), basin_runs arguments) of every task."""
    plan = []
    for grid in basin.GRIDS:
        for controller, measurement in BATCHES:
            image = measurement == "image"
            step = (IMAGE_STEP if image else EXACT_STEP)[mode]
            parts = IMAGE_PARTS[mode] if image else 1
            plan += [
                ((grid, controller, measurement), (grid, controller, measurement, step, k, parts))
                for k in range(parts)
            ]
    return plan


def tasks(config: Config) -> list[Task]:
    """Every task: the grids' batches, the paper's starts, the noise seeds.

    Parameters
    ----------
    config : Config
        What this reproduce run varies (quick mode, the controllers, ``--extended``).

    Returns
    -------
    list of Task
        Plain function calls an executor can run anywhere.
    """
    mode = _mode(config.quick, config.extended)
    batches = [Task(basin.basin_runs, arguments) for _, arguments in _plan(mode)]
    noise = Task(basin.noise_seeds, (NOISE_PX, NOISE_SEEDS[mode]))
    return [*batches, Task(basin.paper_start_errors), noise]


def sections(results: list, config: Config) -> list[Section]:
    """The basin table and maps, the commands, the Lyapunov check, the accuracy.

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
    mode = _mode(config.quick, config.extended)
    seeds = NOISE_SEEDS[mode]
    plan = _plan(mode)
    merged: dict[tuple[str, str, str], list] = {}
    for (key, _), result in zip(plan, results[: len(plan)], strict=True):
        merged.setdefault(key, []).append(result)
    runs = {key: basin.merge(parts) for key, parts in merged.items()}
    paper, noise = results[len(plan)], np.asarray(results[len(plan) + 1])
    rows = [basin.summary_row(r) for r in runs.values()]
    accuracy = [
        {"case": f"{label}, exact", "final_error_cm": 100 * p, "final_orientation_deg": o}
        for label, (p, o) in paper.items()
    ]
    accuracy.append(
        {
            "case": f"(-5, -15, 5°), sigma {NOISE_PX:g} px, {seeds} seeds",
            "final_error_cm": f"median {100 * np.median(noise):.2f}, max {100 * noise.max():.2f}",
            "final_orientation_deg": "",
        }
    )
    return [
        Section(
            "Wide basin (extended controller)",
            _text(mode),
            rows,
            csv_name="wide_basin.csv",
            figures={"wide_basin.png": basin_maps_figure(_panels(runs))},
        ),
        Section(
            "Wide basin: accuracy",
            "The `extended` controller from the paper's four starts (exact measurements) and "
            f"from the start of Fig. 4 at sigma = {NOISE_PX:g} px "
            f"(DLT, seeds 0-{seeds - 1}), {basin.DURATION_S:g} s.",
            accuracy,
            csv_name="wide_basin_accuracy.csv",
        ),
    ]


def _panels(runs: dict) -> dict[str, Any]:
    """The maps: the +-45 deg grids (ahead and behind together) per controller and case."""
    wide = [g for g in basin.GRIDS if "45" in g]
    titles = {
        ("published", "exact"): "published, exact",
        ("extended", "exact"): "extended, exact",
        ("extended", "image"): "extended, σ 0.5 px, 10 % wrong",
    }
    return {
        title: basin.as_attraction(basin.merge([runs[(g, *key)] for g in wide]))
        for key, title in titles.items()
    }


def _text(mode: str) -> str:
    image_step = IMAGE_STEP[mode]
    return (
        "The `extended` controller (`homovis.controllers.extended`) and the paper's law on four "
        "grids: the region-of-attraction grids (headings -30..30 deg) and the same positions with "
        "headings -45..45 deg (7 headings), exact measurements on "
        + ("every start" if EXACT_STEP[mode] == 1 else f"every {EXACT_STEP[mode]}th start")
        + "; sigma = 0.5 px with 10 % wrong matches (robust estimator) on "
        + ("every start" if image_step == 1 else f"every {image_step}th start (`--extended`: all)")
        + f"; {basin.DURATION_S:g} s runs, start i of a grid with seed i. Over the in-view starts: "
        "converged (within 0.1 m and 1°), `kept_scene_of_converged` (no frame with too few points "
        "in view), the median path length, the runs that entered one phase more than twice "
        "(`extended`'s home -> cross -> home zigzags), the fraction of frames where the last "
        "saturation acted, the largest |v| and "
        f"|omega|, and along converged exact runs the fraction of frames with V' <= "
        f"{basin.LYAPUNOV_TOLERANCE:g} for the phase's Lyapunov function (exceptions by phase, "
        f"at a switch = within {basin.SWITCH_WINDOW_S:g} s of one). Every start `extended` fails "
        "from is listed with its seed (for the paper's law, their number); it replays alone with "
        "`homovis simulate --settings comparison_settings/<extended's file of the case> --seed S "
        "--start X Z PHI`. "
        "Figure `wide_basin.png`: the -45..45 deg grids."
    )

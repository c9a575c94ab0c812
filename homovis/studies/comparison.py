"""The region of attraction and the controllers compared.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from homovis.experiments import attraction, comparison
from homovis.figures.attraction import attraction_figure
from homovis.figures.comparison import comparison_figure
from homovis.sim.settings_io import settings_json
from homovis.studies.report import Section
from homovis.studies.study import QUICK_GRID_STEP, Config, Task

QUICK_IMAGE_GRID_STEP = 126  # quick mode: the image grid runs every 126th start (5)


def attraction_grid(quick: bool) -> np.ndarray:
    """The region-of-attraction grid (every ``QUICK_GRID_STEP``-th start in quick mode).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    """
    return comparison.grid_starts(QUICK_GRID_STEP if quick else 1)


def _image_grid_step(config: Config) -> int:
    if config.extended:
        return 1
    return QUICK_IMAGE_GRID_STEP if config.quick else comparison.IMAGE_GRID_STEP


def image_grid(config: Config) -> np.ndarray:
    """The starts the image comparison runs (every n-th of the grid; all with ``--extended``).

    Parameters
    ----------
    config : Config

    Returns
    -------
    numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    """
    return comparison.grid_starts(_image_grid_step(config))


QUICK_COMPARISON_NOISE_PX = (1.0,)  # quick mode compares the controllers at one noise level


def _comparison_noise(config: Config) -> tuple[float, ...]:
    return QUICK_COMPARISON_NOISE_PX if config.quick else config.plan.noise_px


def _comparison_plan(config: Config) -> list[tuple[tuple[str, str, float], Task]]:
    """((case, controller, sigma), task) of every run batch: the grids in chunks (start i of
    the grid with seed i), and the noise sweep's points."""
    plan = []
    for controller in config.controllers:
        for key, grid in (
            ("exact", attraction_grid(config.quick)),
            ("image", image_grid(config)),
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
    exact_grid, image_starts = attraction_grid(config.quick), image_grid(config)
    return [
        Section(
            "Region of attraction",
            f"{len(exact_grid)} starts with exact measurements"
            + (f" (every {QUICK_GRID_STEP}st of the full grid: quick mode)" if config.quick else "")
            + f", and {len(image_starts)} of them (every {_image_grid_step(config)}th; "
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
    return [task for _, task in _comparison_plan(config)]

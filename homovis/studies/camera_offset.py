"""A camera 0.3 m ahead of the axle: the offset-aware law against the one that ignores it.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

import numpy as np

from homovis.controllers.paper_law import Controller
from homovis.experiments import attraction
from homovis.experiments import closed_loop as loops
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate
from homovis.studies.comparison import attraction_grid
from homovis.studies.report import Section
from homovis.studies.rows import outcome_row
from homovis.studies.study import Config, Task

OFFSET_M = (0.3, 0.0)  # (forward, lateral): the camera 0.3 m ahead of the axle
OFFSET_LAWS = {
    "rederived, aware of the offset": Controller(law="rederived"),
    "rederived, unaware (camera assumed on the axle)": Controller(
        law="rederived", camera_offset=(0.0, 0.0)
    ),
}


def offset_runs(controller: Controller, sigma_px: float, runs: int) -> SimulationResult:
    """The paper's four starts (noise-free) or ``runs`` seeds from the Fig. 4 start.

    Parameters
    ----------
    controller : Controller
        The law, with the offset it assumes.
    sigma_px : float
        Pixel noise [px]; 0 for the four starts.
    runs : int
        Seeds when noisy.

    Returns
    -------
    SimulationResult
    """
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
    grid = attraction_grid(config.quick)
    tasks = []
    for law in OFFSET_LAWS.values():
        tasks.append(Task(offset_runs, (law, 0.0, 4)))
        tasks.append(Task(offset_runs, (law, 0.3, config.plan.seeds)))
        tasks.append(Task(attraction.attraction, (grid, law, "exact", 0.0, 0, OFFSET_M)))
    return tasks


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
    rows = []
    for k, label in enumerate(OFFSET_LAWS):
        exact, noisy, grid = results[3 * k : 3 * k + 3]
        summary = grid.summary()
        for name, result in (
            (f"{label}, exact, 4 paper starts", exact),
            (f"{label}, sigma 0.3 px, {config.plan.seeds} seeds", noisy),
        ):
            rows.append(outcome_row(loops.outcome(name, result), result))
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

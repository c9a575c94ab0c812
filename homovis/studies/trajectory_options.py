"""The trajectory options the paper leaves open, compared.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from homovis.experiments import closed_loop as loops
from homovis.studies.report import Section
from homovis.studies.study import Config, Task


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
    return [
        Task(loops.trajectory_option_outcomes, (g, r, 0.3, config.plan.seeds, "published"))
        for g, r in loops.TRAJECTORY_CHOICES
        if not config.quick or g == "initial"
    ]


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

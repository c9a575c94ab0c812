"""Printed vs rigid kinematics: both laws in both worlds from the paper's starts.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from homovis.experiments import closed_loop as loops
from homovis.studies.report import Section
from homovis.studies.rows import outcome_row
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
    return [Task(loops.printed_vs_rigid, ("exact",))]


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
    [runs] = results
    rows = [
        outcome_row(loops.outcome(f"{law} controller, {world} world", result), result)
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

"""The closed loop from the paper's starts: final errors and the largest tracking errors.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from homovis.experiments import closed_loop as loops
from homovis.studies.report import Section
from homovis.studies.rows import outcome_row, paper_starts
from homovis.studies.study import Config, Task

BOUNDS_CASES = [(law, m) for law in loops.LAWS for m in ("exact", "image")]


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
    tasks = [Task(paper_starts, case) for case in BOUNDS_CASES]
    return tasks + [Task(loops.noisy_seeds, (0.3, config.plan.seeds, law, 0)) for law in loops.LAWS]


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
    batches, noisy = results[: len(BOUNDS_CASES)], results[len(BOUNDS_CASES) :]
    rows = [
        outcome_row(loops.outcome(f"{law}, {measurement}, 4 paper starts", result), result)
        for (law, measurement), result in zip(BOUNDS_CASES, batches, strict=True)
    ]
    for law, result in zip(loops.LAWS, noisy, strict=True):
        label = f"{law}, image, sigma 0.3 px, {config.plan.seeds} seeds"
        rows.append(outcome_row(loops.outcome(label, result), result))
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

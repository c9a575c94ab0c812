"""Fig. 4 (a)-(g): both laws from (-5, -15, 5 deg), noise-free and at sigma = 0.3 px.

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from homovis.experiments import closed_loop as loops
from homovis.figures.closed_loop import run_panels_figure
from homovis.studies.report import Section
from homovis.studies.rows import run_rows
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
    return [Task(loops.fig4, (0.3, 1, law)) for law in loops.LAWS]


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
    rows, figures, series = [], {}, {}
    for law, (clean, noisy) in zip(loops.LAWS, results, strict=True):
        runs = [("noise-free", clean, 0), ("sigma = 0.3 px", noisy, 0)]
        figures[f"fig4_time_series_{law}.png"] = run_panels_figure(runs)
        series[f"fig4_{law}.csv"] = [("noise-free", clean, 0), ("sigma 0.3 px", noisy, 0)]
        rows += run_rows(clean, [f"{law}, noise-free"]) + run_rows(noisy, [f"{law}, sigma 0.3 px"])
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

"""The homography estimators compared (constrained vs general DLT, robust).

A study of ``homovis reproduce`` (``homovis.studies.study``: ``tasks`` and ``sections``)."""

from __future__ import annotations

from typing import Any

from homovis.experiments.estimation import constrained_vs_general
from homovis.figures.estimation import constrained_vs_general_figure
from homovis.studies.report import Section
from homovis.studies.study import Config, Task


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


def estimator_study(quick: bool) -> Any:
    """The estimator comparison, with fewer trials in quick mode.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    EstimatorComparison
    """
    return constrained_vs_general(trials=100 if quick else 500, progress=False)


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
    return [Task(estimator_study, (config.quick,))]

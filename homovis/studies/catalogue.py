"""The studies of ``homovis reproduce`` in report order.

Each is a module of ``homovis.studies`` that follows the one convention of
``homovis.studies.study``: ``tasks(config)`` lists plain function calls an executor can run
anywhere, ``sections(results, config)`` turns their results into report sections.
``homovis.studies.reproduce`` submits the tasks, waits, and writes the sections.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from homovis.studies import (
    bounds,
    camera_offset,
    cars,
    comparison,
    estimators,
    fig3,
    fig4,
    lyapunov,
    printed_vs_rigid,
    rendered,
    sweeps,
    trajectory_options,
    wide_basin,
)
from homovis.studies.report import Section
from homovis.studies.study import Config, Task

__all__ = ["STUDIES", "Config", "Study", "Task"]


@dataclass(frozen=True)
class Study:
    """A study: its name (its module's), its tasks and how their results become sections.

    Parameters
    ----------
    name : str
    tasks : callable
        ``tasks(config) -> list of Task``.
    sections : callable
        ``sections(results, config) -> list of Section``.
    """

    name: str
    tasks: Callable[[Config], list[Task]]
    sections: Callable[[list[Any], Config], list[Section]]

    @classmethod
    def of(cls, module: ModuleType) -> Study:
        """The study a module of ``homovis.studies`` defines.

        Parameters
        ----------
        module : module
            With ``tasks`` and ``sections``.

        Returns
        -------
        Study
        """
        return cls(module.__name__.rsplit(".", 1)[-1], module.tasks, module.sections)


STUDIES = tuple(
    Study.of(module)
    for module in (
        fig3,
        fig4,
        bounds,
        printed_vs_rigid,
        sweeps,
        trajectory_options,
        lyapunov,
        estimators,
        comparison,
        wide_basin,
        camera_offset,
        rendered,
        cars,
    )
)

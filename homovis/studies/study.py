"""The convention every study of ``homovis reproduce`` follows.

A study is a module of ``homovis.studies`` with

* ``tasks(config) -> list[Task]``: plain function calls an executor can run anywhere;
* ``sections(results, config) -> list[Section]``: the report sections (``homovis.studies.report``)
  from the tasks' results, in the order of the tasks.

``homovis.studies.catalogue.STUDIES`` lists them in report order.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from homovis.experiments import comparison
from homovis.experiments.sensitivity import SweepPlan

# Subsampling steps are prime to the 5 headings of the grid, so every heading is sampled.
QUICK_GRID_STEP = 21  # quick mode runs every 21st start of the region-of-attraction grid


@dataclass(frozen=True)
class Config:
    """What a reproduce run varies.

    Parameters
    ----------
    plan : SweepPlan
        The sweeps' values and seeds.
    quick : bool
        Fewer seeds, points and starts.
    controllers : tuple of str
        The registered controllers compared on the region-of-attraction grids.
    extended : bool
        The image grids on every start, and the rendered-image study.
    """

    plan: SweepPlan
    quick: bool
    controllers: tuple[str, ...] = comparison.COMPARED
    extended: bool = False  # the comparison's image grid on every start, the rendered images


@dataclass(frozen=True)
class Task:
    """One call for an executor: ``function(*arguments)``.

    Parameters
    ----------
    function : callable
        A module-level function (picklable).
    arguments : tuple
    """

    function: Callable[..., Any]
    arguments: tuple = ()

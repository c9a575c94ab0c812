"""Parameter sweeps: many closed loops per point, points spread over an executor.

A sweep point is one ``SimulationSettings`` and a number of runs; its runs advance
together in one batched ``simulate`` call (the vision front end and the controller
are vectorized over runs), run i with its own noise seed ``settings.seed + i``.  Each
run's record (``PointSummary.run_rows``) names its settings file, seed and start, so
``homovis simulate --settings FILE --seed S --start X Z PHI`` replays it exactly.  Points are
independent tasks handed to a ``concurrent.futures``-style executor: anything with
``submit(fn, *args)`` returning futures with ``result()``.  The default is a
``ProcessPoolExecutor`` over the machine's cores; a ``dask.distributed.Client`` has
the same interface and spreads the points over a cluster::

    from dask.distributed import Client          # pip install "homovis[dask]"
    summaries = run_sweep(points, executor=Client("scheduler-address:8786"))

Results come back in the order of ``points`` whatever the executor.
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from homovis.core.compiled import CORES, process_pool
from homovis.core.validation import require_count
from homovis.sim.run_metrics import run_records
from homovis.sim.simulation import SimulationSettings, simulate


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep: what is varied, its value, and the settings of its runs.

    Parameters
    ----------
    sweep : str
        The sweep's name, e.g. ``noise``.
    parameter : str
        The varied parameter, e.g. ``sigma_px``.
    value : float
        Its value here, in the parameter's unit.
    settings : SimulationSettings
        The runs' settings (with ``value`` applied).
    start : tuple of float
        The start pose: x [m], z [m], phi [rad].
    seeds : int
        How many runs (seeds ``settings.seed`` onwards).
    """

    sweep: str  # e.g. "noise"
    parameter: str  # e.g. "sigma_px"
    value: float
    settings: SimulationSettings
    start: tuple[float, float, float]
    seeds: int


@dataclass(frozen=True)
class PointSummary:
    """Final errors over the seeds of one point.

    Parameters
    ----------
    point : SweepPoint
        The point.
    median_position_m, p90_position_m : float
        Median and 90th percentile of the final position error [m].
    median_orientation_deg, p90_orientation_deg : float
        The same for the orientation [deg].
    converged_fraction : float
        Share of the runs that converged [-].
    statuses : dict
        Final status name -> number of runs.
    runs : list of dict
        One record per run: its seed, final errors and status.
    """

    point: SweepPoint
    median_position_m: float
    p90_position_m: float
    median_orientation_deg: float
    p90_orientation_deg: float
    converged_fraction: float
    statuses: dict[str, int]
    runs: list[dict[str, object]]  # one record per run: its seed, final errors and status

    def run_rows(self) -> list[dict[str, object]]:
        """One flat record per run, with what replays it: the settings file, seed and start.

        Returns
        -------
        list of dict
        """
        x, z, phi = self.point.start
        where = {
            "sweep": self.point.sweep,
            "parameter": self.point.parameter,
            "value": self.point.value,
            "controller": self.point.settings.controller.name,
            "settings_file": settings_file_name(self.point),
            "start_x_m": x,
            "start_z_m": z,
            "start_phi_deg": round(math.degrees(phi), 9),
        }
        return [{**where, **run} for run in self.runs]

    def row(self) -> dict[str, object]:
        """A flat record of the point for CSV files and report tables.

        Returns
        -------
        dict
        """
        return {
            "sweep": self.point.sweep,
            "parameter": self.point.parameter,
            "value": self.point.value,
            "controller": self.point.settings.controller.name,
            "seeds": self.point.seeds,
            "first_seed": self.point.settings.seed,
            "median_position_error_m": self.median_position_m,
            "p90_position_error_m": self.p90_position_m,
            "median_orientation_error_deg": self.median_orientation_deg,
            "p90_orientation_error_deg": self.p90_orientation_deg,
            "converged_fraction": self.converged_fraction,
            "statuses": ";".join(f"{k}={v}" for k, v in sorted(self.statuses.items())),
        }


def settings_file_name(point: SweepPoint) -> str:
    """Where a point's settings are written (JSON), relative to the sweep's CSV.

    Parameters
    ----------
    point : SweepPoint

    Returns
    -------
    str
    """
    value = f"{point.value:g}".replace("-", "m")
    return f"sweep_settings/{point.sweep}-{point.settings.controller.name}-{value}.json"


def run_point(point: SweepPoint) -> PointSummary:
    """All runs of one point in one batched closed loop; run i has seed ``settings.seed + i``.

    Parameters
    ----------
    point : SweepPoint

    Returns
    -------
    PointSummary
    """
    seeds = require_count("seeds", point.seeds, 1)
    result = simulate(np.broadcast_to(np.asarray(point.start), (seeds, 3)), point.settings)
    position, orientation = result.final_position_error_m, result.final_orientation_error_deg
    names = result.final_status
    runs = run_records(result)
    return PointSummary(
        point,
        float(np.median(position)),
        float(np.percentile(position, 90)),
        float(np.median(orientation)),
        float(np.percentile(orientation, 90)),
        float(result.converged.mean()),
        {name: names.count(name) for name in sorted(set(names))},
        runs,
    )


def default_workers() -> int:
    """Worker processes of the default pool: the cores this process may use.

    Returns
    -------
    int
    """
    return CORES


def run_sweep(
    points: list[SweepPoint],
    executor: Executor | None = None,
    progress: bool = True,
    description: str = "sweep points",
) -> list[PointSummary]:
    """Run every point of a sweep, with a progress bar.

    Parameters
    ----------
    points : list of SweepPoint
        The points.
    executor : concurrent.futures.Executor, optional
        Where the points run (any ``submit``-style executor, e.g. a Dask client); default a
        process pool over ``default_workers()``.
    progress : bool
        Show a progress bar.
    description : str
        The bar's label.

    Returns
    -------
    list of PointSummary
        In the order of ``points``.
    """
    if executor is None:
        with process_pool(min(default_workers(), max(len(points), 1))) as pool:
            return run_sweep(points, pool, progress, description)
    futures = [executor.submit(run_point, point) for point in points]
    return [f.result() for f in tqdm(futures, desc=description, disable=not progress)]

"""``homovis reproduce``: every experiment of Sections IV-V, as figures, CSV and a report.

Writes into ``out`` (default ``results/``): one PNG per figure, the data behind each as
CSV, and ``report.md`` with one table per experiment; every number in the report comes
from this run, with its settings and seeds.  ``quick`` uses fewer seeds and sweep points
(the report says so).  The studies themselves are in ``homovis.studies.catalogue``; this module
submits their tasks, waits, and writes their sections (``homovis.studies.report``).
"""

from __future__ import annotations

import platform
import time
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from homovis.controllers.paper_law import Controller
from homovis.controllers.registry import make_controller
from homovis.core.compiled import process_pool
from homovis.core.validation import InputError
from homovis.experiments.comparison import COMPARED
from homovis.experiments.sensitivity import FULL, QUICK, SweepPlan
from homovis.model.camera import DEFAULT_FOCAL_LENGTH_MM, DEFAULT_PIXEL_PITCH_UM
from homovis.sim.simulation import (
    CONVERGED_ORIENTATION_DEG,
    CONVERGED_POSITION_M,
    SimulationSettings,
)
from homovis.sim.sweeps import default_workers
from homovis.studies.catalogue import STUDIES, Config
from homovis.studies.report import write_section


def reproduce(
    out: Path | str = "results",
    quick: bool = False,
    executor: Executor | None = None,
    controllers: tuple[str, ...] = COMPARED,
    extended: bool = False,
) -> Path:
    """Run every study; write figures, CSV and report.md.

    Every task of every study goes to ``executor`` (default: a process pool over the cores),
    so the two cores of a small machine stay busy; results are written in a fixed order.

    Parameters
    ----------
    out : path-like
        The output folder.
    quick : bool
        Fewer seeds, points and starts (the report says so).
    executor : concurrent.futures.Executor, optional
        Anything with ``submit`` (a Dask client too).
    controllers : tuple of str
        Registered controllers compared on the region-of-attraction grids and the noise sweep.
    extended : bool
        The comparison's image grid on every start of the full grid (default: every
        ``IMAGE_GRID_STEP``-th) and the rendered-image study; not with ``quick``.

    Returns
    -------
    pathlib.Path
        The report's path.

    Raises
    ------
    InputError
        For ``quick`` with ``extended``, or an unknown controller, before anything runs.
    """
    if quick and extended:
        raise InputError("--quick and --extended exclude each other")
    for name in controllers:
        make_controller(name)  # an unknown name is an InputError before anything runs
    if executor is None:
        with process_pool(default_workers()) as pool:
            return reproduce(out, quick, pool, controllers, extended)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    plan = QUICK if quick else FULL
    config = Config(plan, quick, tuple(controllers), extended)
    futures = {
        study.name: [executor.submit(t.function, *t.arguments) for t in study.tasks(config)]
        for study in STUDIES
    }
    sections = _written_as_completed(out, futures, config)
    header = _header(plan, quick, extended, time.perf_counter() - began)
    path = out / "report.md"
    path.write_text("\n".join(header) + "\n" + "\n".join(sections))
    return path


def _written_as_completed(
    out: Path, futures: dict[str, list[Future[Any]]], config: Config
) -> list[str]:
    """Each study's sections written (figures drawn) as soon as all its tasks are done, while
    later studies still run; one progress bar over every task.  Waits on the tasks in
    submission order (``result()`` only, so Dask futures work too).  Returns the Markdown
    of every section in the order of STUDIES."""
    markdown: dict[str, list[str]] = {}

    def write_finished() -> None:
        for study in STUDIES:
            group = futures[study.name]
            if study.name not in markdown and all(f.done() for f in group):
                results = [f.result() for f in group]
                markdown[study.name] = [
                    write_section(out, s) for s in study.sections(results, config)
                ]

    everything = [f for group in futures.values() for f in group]
    for future in tqdm(everything, desc="homovis reproduce"):
        future.result()  # a failed task raises here, with its traceback
        write_finished()
    write_finished()  # studies without tasks
    return [text for study in STUDIES for text in markdown[study.name]]


def _header(plan: SweepPlan, quick: bool, extended: bool, elapsed: float) -> list[str]:
    """The report's opening: mode, machine, and the defaults (from the dataclasses)."""
    defaults, law, trajectory = SimulationSettings(), Controller(), SimulationSettings().trajectory
    camera, plane = defaults.camera, defaults.plane
    normal = ", ".join(f"{n:.3g}" for n in plane.normal)
    return [
        "# homovis reproduce: report",
        "",
        f"Mode: **{'quick' if quick else 'extended' if extended else 'full'}** "
        f"({plan.seeds} seeds per sweep point"
        + ("; fewer seeds and sweep points than the full run" if quick else "")
        + f"). Wall time {elapsed:.0f} s on {default_workers()} cores, Python "
        f"{platform.python_version()}, NumPy {np.__version__}.",
        "",
        f"Defaults unless a table says otherwise: {defaults.world} world (a camera fixed on the "
        f"robot), control period {defaults.period_s:g} s, k13 = {law.k13:g}, k33 = {law.k33:g}, "
        f"T1 = {trajectory.T1:g} s, T2 = {trajectory.T2:g} s, k_t = {trajectory.k_t:g}, camera "
        f"alpha_x = {camera.alpha_x:g} px (f = {DEFAULT_FOCAL_LENGTH_MM:g} mm with "
        f"{DEFAULT_PIXEL_PITCH_UM:g} um pixels), {camera.width} x "
        f"{camera.height} px, plane d = {plane.d:g} m, n = ({normal}), {defaults.plane_points} "
        f"plane and {defaults.offplane_points} off-plane points (scene seed "
        f"{defaults.scene_seed}), controller's plane estimate equal to the truth. A run has "
        f"converged when it ends within {CONVERGED_POSITION_M:g} m and "
        f"{CONVERGED_ORIENTATION_DEG:g} deg of the target. Run i of a batch draws its noise from "
        "seed first_seed + i (its own streams: it is the same run alone), first_seed as given.",
        "",
    ]

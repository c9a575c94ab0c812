"""Region of attraction: a grid of starting poses, target ahead and target behind, both controllers.

Starts whose target scene is not in view at the start (fewer than 4 plane or 2
off-plane points visible) are reported as ``scene_not_in_view``, not counted as
controller failures.  Every time series of every run is checked for NaN.
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

from homovis.controllers.interface import ControllerSettings
from homovis.controllers.registry import make_controller
from homovis.core.validation import require_count
from homovis.model.truth import camera_pose
from homovis.sim.run_metrics import enough_points, run_records, shared_points
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate


def start_grid(
    x_m: tuple[float, float] = (-10.0, 10.0),
    z_m: tuple[float, float] = (-25.0, -5.0),
    phi_deg: tuple[float, float] = (-30.0, 30.0),
    counts: tuple[int, int, int] = (10, 10, 5),
) -> np.ndarray:
    """A regular grid of start poses.

    Parameters
    ----------
    x_m, z_m : tuple of float
        (smallest, largest) x and z [m].
    phi_deg : tuple of float
        (smallest, largest) heading [deg].
    counts : tuple of int
        Values along x, z and phi.

    Returns
    -------
    numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    """
    xs, zs, phis = (np.linspace(*r, n) for r, n in zip((x_m, z_m, phi_deg), counts, strict=True))
    grid = np.stack(np.meshgrid(xs, zs, np.deg2rad(phis), indexing="ij"), -1)
    return grid.reshape(-1, 3)


AHEAD = start_grid()  # 500 starts, target ahead (z < 0)
BEHIND = start_grid(z_m=(5.0, 25.0), counts=(5, 5, 5))  # 125 starts, target behind (z > 0)
DEFAULT_CHUNK_STARTS = 1000  # starts per task of a large grid (exact: ~100 MB a task)


def scene_in_view(starts: np.ndarray, settings: SimulationSettings | None = None) -> np.ndarray:
    """Where a start sees enough of the scene for H and the epipoles, from where its camera is
    (the offset from the axle included): enough points that the target image sees too
    (``homovis.sim.run_metrics.shared_points``), the front end's rule.  A start whose view
    overlaps the target's too little cannot be measured, whatever it sees of the scene.

    Parameters
    ----------
    starts : numpy.ndarray
        (n, 3) axle poses x [m], z [m], phi [rad].
    settings : SimulationSettings, optional
        The scene, camera and offset (default settings).

    Returns
    -------
    numpy.ndarray of bool
        (n,).
    """
    settings = settings or SimulationSettings()
    pose = camera_pose(starts, settings.camera_offset)
    return enough_points(*shared_points(settings.camera, settings.scene(), pose))


@dataclass(frozen=True)
class Attraction:
    """The outcome of every start of a grid for one controller and measurement.

    Parameters
    ----------
    controller : str
        Its registry name.
    measurement : str
        ``exact``, ``image`` or ``rendered``.
    sigma_px : float
        Pixel noise [px].
    starts : numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    in_view : numpy.ndarray of bool
        (n,) whether each start sees the scene.
    converged : numpy.ndarray of bool
        (n,).
    final_position_m : numpy.ndarray
        (n,) final position error [m].
    statuses : list of str
        Each run's final status (``scene_not_in_view`` for blind starts).
    finite : bool
        No NaN or infinity in any time series of any run.
    duration_s : float
        Run length [s].
    runs : tuple of dict
        Per run: seed, start, final errors and metrics (when asked for).
    """

    controller: str  # its registry name
    measurement: str
    sigma_px: float
    starts: np.ndarray
    in_view: np.ndarray
    converged: np.ndarray
    final_position_m: np.ndarray
    statuses: list[str]
    finite: bool  # no NaN or infinity in any time series of any run
    duration_s: float = 100.0
    runs: tuple[dict, ...] = ()  # per run: seed, start, final errors, metrics (if asked for)

    def summary(self) -> dict[str, object]:
        """The grid's figures: converged shares over all and over in-view starts.

        Returns
        -------
        dict
        """
        shown = [s for s, seen in zip(self.statuses, self.in_view, strict=True) if seen]
        counts = {name: shown.count(name) for name in sorted(set(shown))}
        return {
            "controller": self.controller,
            "measurement": self.measurement
            + (f" (sigma {self.sigma_px:g} px)" if self.measurement == "image" else ""),
            "starts": len(self.starts),
            "scene_not_in_view": int((~self.in_view).sum()),
            "converged_fraction_in_view": float(self.converged[self.in_view].mean())
            if self.in_view.any()
            else 0.0,
            "converged_ahead_in_view": self._converged_of(self.starts[:, 1] < 0),
            "converged_behind_in_view": self._converged_of(self.starts[:, 1] > 0),
            "statuses_in_view": ";".join(f"{k}={v}" for k, v in counts.items()),
            "any_nan": not self.finite,
        }

    def _converged_of(self, chosen: np.ndarray) -> str:
        """'converged / in view' among the ``chosen`` starts."""
        seen = chosen & self.in_view
        return f"{int((self.converged & seen).sum())}/{int(seen.sum())}"


def merge(parts: list[Attraction]) -> Attraction:
    """One ``Attraction`` from the results of consecutive chunks of a grid.

    Parameters
    ----------
    parts : list of Attraction

    Returns
    -------
    Attraction
    """
    first = parts[0]
    return Attraction(
        first.controller,
        first.measurement,
        first.sigma_px,
        np.concatenate([p.starts for p in parts]),
        np.concatenate([p.in_view for p in parts]),
        np.concatenate([p.converged for p in parts]),
        np.concatenate([p.final_position_m for p in parts]),
        [s for p in parts for s in p.statuses],
        all(p.finite for p in parts),
        first.duration_s,
        tuple(run for p in parts for run in p.runs),
    )


def attraction_settings(
    controller: str | ControllerSettings,
    measurement: str,
    sigma_px: float = 0.0,
    first_seed: int = 0,
    camera_offset: tuple[float, float] = (0.0, 0.0),
    changes: dict | None = None,
) -> SimulationSettings:
    """The settings ``attraction`` runs with.

    Parameters
    ----------
    controller : str or ControllerSettings
        A registered controller's name or settings.
    measurement : str
        ``exact``, ``image`` or ``rendered``.
    sigma_px : float
        Pixel noise [px].
    first_seed : int
        Start i has noise seed ``first_seed + i``.
    camera_offset : tuple of float
        The world's camera offset [m].
    changes : dict, optional
        Any further ``SimulationSettings`` fields.

    Returns
    -------
    SimulationSettings
    """
    chosen = make_controller(controller) if isinstance(controller, str) else controller
    fields = {
        "controller": chosen,
        "measurement": measurement,
        "sigma_px": sigma_px,
        "seed": first_seed,
        "camera_offset": camera_offset,
    }
    # one construction, so that a car's controller and its vehicle (in changes) agree
    return SimulationSettings(**{**fields, **(changes or {})})


def attraction(
    starts: np.ndarray,
    controller: str | ControllerSettings,
    measurement: str,
    sigma_px: float = 0.0,
    first_seed: int = 0,
    camera_offset: tuple[float, float] = (0.0, 0.0),
    *,
    changes: dict | None = None,
    metrics: bool = False,
) -> Attraction:
    """Run every start together with any registered controller, and classify each.

    Start i has noise seed ``first_seed + i`` (so a grid split into chunks gives each start
    the seed of its index in the grid).

    Parameters
    ----------
    starts : numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    controller, measurement, sigma_px, first_seed, camera_offset, changes
        As for ``attraction_settings``.
    metrics : bool
        Keep a record of every run (``homovis.sim.run_metrics``).

    Returns
    -------
    Attraction
    """
    settings = attraction_settings(
        controller, measurement, sigma_px, first_seed, camera_offset, changes
    )
    chosen = settings.controller
    result = simulate(starts, settings)
    in_view = scene_in_view(starts, settings)
    statuses = [
        name if seen else "scene_not_in_view"
        for name, seen in zip(result.final_status, in_view, strict=True)
    ]
    return Attraction(
        chosen.name,
        measurement,
        sigma_px,
        starts,
        in_view,
        result.converged,
        result.final_position_error_m,
        statuses,
        all_finite(result),
        settings.duration_s,
        tuple(_run_records(result, statuses)) if metrics else (),
    )


def attraction_in_chunks(
    starts: np.ndarray,
    controller: str,
    measurement: str,
    sigma_px: float = 0.0,
    chunk_starts: int = DEFAULT_CHUNK_STARTS,
    executor: Executor | None = None,
) -> Attraction:
    """``attraction`` on a grid of any size, ``chunk_starts`` starts per task (a task's memory
    is bounded by the chunk, not the grid).  Start i keeps seed i, so the result does not
    depend on the chunk size or the executor.

    Parameters
    ----------
    starts : numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    controller, measurement, sigma_px
        As for ``attraction``.
    chunk_starts : int
        Starts per task.
    executor : concurrent.futures.Executor, optional
        Anything with ``submit`` (a process pool, a Dask client); default: here, one chunk
        after the other.

    Returns
    -------
    Attraction
    """
    chunk_starts = require_count("chunk_starts", chunk_starts, 1)
    firsts = range(0, len(starts), chunk_starts)
    chunks = [(starts[i : i + chunk_starts], controller, measurement, sigma_px, i) for i in firsts]
    if executor is None:
        return merge([attraction(*chunk) for chunk in chunks])
    futures = [executor.submit(attraction, *chunk) for chunk in chunks]
    return merge([future.result() for future in futures])


def all_finite(result: SimulationResult) -> bool:
    """No NaN or infinity in any time series (the desired outputs unless all NaN: a controller
    that tracks none).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    bool
    """
    arrays = [
        result.pose,
        result.v,
        result.omega,
        result.h13,
        result.h33,
        result.phi_measured,
        result.phi_t_measured,
    ]
    arrays += [a for a in (result.h13_d, result.h33_d) if not np.isnan(a).all()]
    return all(bool(np.isfinite(a).all()) for a in arrays)


def _run_records(result: SimulationResult, statuses: list[str]) -> list[dict]:
    """Each run's start, whether it converged, its final errors, status and metrics."""
    wrong = result.diagnostics.get("wrong_solution")
    records = []
    for run, record in enumerate(run_records(result, statuses)):
        x, z, phi = result.pose[0, run]
        first = result.start_frame[run]
        start = {"start_x_m": float(x), "start_z_m": float(z)}
        start["start_phi_deg"] = round(math.degrees(phi), 9)
        records.append(
            {
                **start,
                "converged": bool(result.converged[run]),
                **record,
                # of the frames since the run started (it decomposes H on those)
                "wrong_solution_fraction": None
                if wrong is None or first < 0
                else float(wrong[first:, run].mean()),
            }
        )
    return records

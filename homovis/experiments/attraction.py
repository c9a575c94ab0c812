"""Region of attraction: a grid of starting poses, target ahead and target behind, both controllers.

Starts whose target scene is not in view at the start (fewer than 4 plane or 2
off-plane points visible) are reported as ``scene_not_in_view``, not counted as
controller failures.  Every time series of every run is checked for NaN.
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass, replace

import numpy as np

from homovis.controllers.interface import ControllerSettings
from homovis.controllers.registry import make_controller
from homovis.core.validation import require_count
from homovis.model.truth import camera_pose
from homovis.model.views import take_view
from homovis.sim.run_metrics import enough_points, run_records
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate


def start_grid(
    x_m: tuple[float, float] = (-10.0, 10.0),
    z_m: tuple[float, float] = (-25.0, -5.0),
    phi_deg: tuple[float, float] = (-30.0, 30.0),
    counts: tuple[int, int, int] = (10, 10, 5),
) -> np.ndarray:
    """A regular grid of starts (x [m], z [m], phi [rad]), shape (n, 3)."""
    xs, zs, phis = (np.linspace(*r, n) for r, n in zip((x_m, z_m, phi_deg), counts, strict=True))
    grid = np.stack(np.meshgrid(xs, zs, np.deg2rad(phis), indexing="ij"), -1)
    return grid.reshape(-1, 3)


AHEAD = start_grid()  # 500 starts, target ahead (z < 0)
BEHIND = start_grid(z_m=(5.0, 25.0), counts=(5, 5, 5))  # 125 starts, target behind (z > 0)
DEFAULT_CHUNK_STARTS = 1000  # starts per task of a large grid (exact: ~100 MB a task)


def scene_in_view(starts: np.ndarray, settings: SimulationSettings | None = None) -> np.ndarray:
    """True where the start sees enough of the scene of ``settings`` (default settings) for H
    and the epipoles, from where its camera is (the offset from the axle included)."""
    settings = settings or SimulationSettings()
    pose = camera_pose(starts, settings.camera_offset)
    view = take_view(settings.camera, settings.scene(), pose)
    return enough_points(view.plane_visible.sum(-1), view.offplane_visible.sum(-1))


@dataclass(frozen=True)
class Attraction:
    """Outcome of every start of a grid for one controller and measurement."""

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
    """One Attraction from the results of consecutive chunks of a grid."""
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
    """The settings ``attraction`` runs with (``changes``: any further fields)."""
    chosen = make_controller(controller) if isinstance(controller, str) else controller
    settings = SimulationSettings(
        controller=chosen,
        measurement=measurement,
        sigma_px=sigma_px,
        seed=first_seed,
        camera_offset=camera_offset,
    )
    return replace(settings, **(changes or {}))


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
    """Run every start together with any registered controller (its name or its settings) and
    classify it; start i has noise seed ``first_seed + i`` (so a grid split into chunks gives
    each start the seed of its index in the grid).  ``camera_offset`` is the world's;
    ``changes`` are further settings (e.g. duration, estimator); ``metrics`` keeps a record of
    every run (``homovis.sim.run_metrics``)."""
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
    """``attraction`` on a grid of any size, ``chunk_starts`` starts per task (the memory of
    a task is bounded by the chunk, not the grid), on ``executor`` (anything with
    ``submit``: a process pool, a Dask client; default: here, one chunk after the other).
    Start i keeps seed i, so the result does not depend on the chunk size or the executor."""
    chunk_starts = require_count("chunk_starts", chunk_starts, 1)
    firsts = range(0, len(starts), chunk_starts)
    chunks = [(starts[i : i + chunk_starts], controller, measurement, sigma_px, i) for i in firsts]
    if executor is None:
        return merge([attraction(*chunk) for chunk in chunks])
    futures = [executor.submit(attraction, *chunk) for chunk in chunks]
    return merge([future.result() for future in futures])


def all_finite(result: SimulationResult) -> bool:
    """No NaN or infinity in any time series (the desired outputs unless all NaN: a
    controller that tracks none)."""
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

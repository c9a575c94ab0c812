"""The wide-basin controller measured: its basin on four grids, its commands, its Lyapunov
functions along the runs, its accuracy from the paper's starts and under noise.

Grids: the region-of-attraction grids (target ahead, 500 starts; behind, 125; headings
-30..30 deg) and the same positions with headings -45..45 deg (7 headings: 700 and 175
starts).  Runs last the comparison's 150 s, with exact measurements or with sigma = 0.5 px and
10 % wrong matches through the robust estimator, start i of a grid with seed i.  A run keeps
the scene if none of its frames has too few points in view (``homovis.sim.run_metrics``; image
runs stop on such a frame).  Along converged exact runs, each frame's V' is the derived rate
of the phase's Lyapunov function (``homovis.generated.extended``) at the true pose under the
applied command; the frames where it exceeds ``LYAPUNOV_TOLERANCE`` are located by phase and
by the time since the last switch.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from homovis.controllers.extended import (
    ALIGN,
    CROSS,
    FINAL,
    HOME,
    PHASE_NAMES,
    ExtendedControl,
)
from homovis.controllers.interface import ControllerSettings
from homovis.controllers.registry import make_controller
from homovis.experiments.attraction import (
    AHEAD,
    BEHIND,
    Attraction,
    all_finite,
    scene_in_view,
    start_grid,
)
from homovis.experiments.closed_loop import PAPER_STARTS
from homovis.experiments.comparison import CASES, DURATION_S, case_settings, noise_runs
from homovis.generated import extended as laws
from homovis.sim.run_metrics import (
    enough_points,
    most_phase_entries,
    path_lengths,
    points_in_view,
)
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate

GRIDS = {
    "ahead": AHEAD,
    "behind": BEHIND,
    "ahead ±45°": start_grid(phi_deg=(-45.0, 45.0), counts=(10, 10, 7)),
    "behind ±45°": start_grid(z_m=(5.0, 25.0), phi_deg=(-45.0, 45.0), counts=(5, 5, 7)),
}
LYAPUNOV_TOLERANCE = 1e-9
SWITCH_WINDOW_S = 1.0  # an exception this soon after a switch is counted as at the switch


@dataclass(frozen=True)
class BasinRuns:
    """What the study keeps of one batch of runs (one grid, controller and measurement).

    Parameters
    ----------
    grid, controller, measurement : str
    starts : numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    seeds : numpy.ndarray
        Each start's noise seed: its index in the grid.
    in_view, converged : numpy.ndarray of bool
    final_position_error_m : numpy.ndarray
        [m].
    kept_scene : numpy.ndarray of bool
        No frame with too few points in view.
    most_phase_entries : numpy.ndarray of int
        How often each run entered the phase it entered most (0: a controller without
        phases).
    path_length_m : numpy.ndarray
        Each run's path [m].
    saturated_frames : int
        Frames where the last saturation acted (``extended`` only).
    frames : int
        Frames of started runs.
    max_abs_v_m_s : float
        [m/s].
    max_abs_omega_deg_s : float
        [deg/s].
    lyapunov : dict
        Frames checked, within tolerance, exceptions by place.
    finite : bool
        No NaN or infinity in any time series.
    """

    grid: str
    controller: str
    measurement: str
    starts: np.ndarray
    seeds: np.ndarray  # each start's noise seed: its index in the grid
    in_view: np.ndarray
    converged: np.ndarray
    final_position_error_m: np.ndarray
    kept_scene: np.ndarray  # no frame with too few points in view
    most_phase_entries: np.ndarray
    path_length_m: np.ndarray
    saturated_frames: int  # frames where the last saturation acted (extended only)
    frames: int  # frames of started runs
    max_abs_v_m_s: float
    max_abs_omega_deg_s: float
    lyapunov: dict[str, int]  # frames checked / within tolerance / exceptions by place
    finite: bool  # no NaN or infinity in any time series


def grid_settings(controller: str, measurement: str) -> SimulationSettings:
    """The comparison's settings of a case: 150 s, the robust estimator with wrong matches.

    Parameters
    ----------
    controller : str
    measurement : str

    Returns
    -------
    SimulationSettings
    """
    return case_settings(controller, CASES[measurement])


def basin_runs(
    grid: str,
    controller: str,
    measurement: str,
    step: int = 1,
    part: int = 0,
    parts: int = 1,
    control: ControllerSettings | None = None,
) -> BasinRuns:
    """Part ``part`` of ``parts`` of every ``step``-th start of ``GRIDS[grid]`` (start i of the
    grid keeps seed i, so the parts merge into the whole: ``merge``).

    Parameters
    ----------
    grid, controller, measurement : str
    step, part, parts : int
    control : ControllerSettings, optional
        Settings of ``controller`` other than its registered defaults.

    Returns
    -------
    BasinRuns
    """
    indices = np.array_split(np.arange(0, len(GRIDS[grid]), step), parts)[part]
    starts = GRIDS[grid][indices]
    settings = grid_settings(controller, measurement)
    if control is not None:
        settings = replace(settings, controller=control)
    result = simulate(starts, settings, seeds=indices.tolist())
    frames = np.arange(len(result.t))[:, None]
    started = (result.start_frame >= 0) & (frames >= result.start_frame)
    saturated = result.diagnostics.get("saturated", np.zeros_like(started))
    lyapunov = lyapunov_check(result) if measurement == "exact" else {}
    return BasinRuns(
        grid,
        controller,
        measurement,
        starts,
        indices,
        scene_in_view(starts, settings),
        result.converged,
        result.final_position_error_m,
        kept_scene(result),
        most_phase_entries(result),
        path_lengths(result),
        int((saturated & started).sum()),
        int(started.sum()),
        float(np.abs(result.v).max()),
        float(np.degrees(np.abs(result.omega).max())),
        lyapunov,
        all_finite(result),
    )


def merge(parts: list[BasinRuns]) -> BasinRuns:
    """One batch from consecutive parts of the same grid, controller and measurement.

    Parameters
    ----------
    parts : list of BasinRuns

    Returns
    -------
    BasinRuns
    """
    first = parts[0]
    lyapunov: dict[str, int] = {}
    for p in parts:
        for key, count in p.lyapunov.items():
            lyapunov[key] = lyapunov.get(key, 0) + count
    arrays = {name: np.concatenate([getattr(p, name) for p in parts]) for name in ARRAYS}
    return BasinRuns(
        grid=first.grid,
        controller=first.controller,
        measurement=first.measurement,
        **arrays,
        saturated_frames=sum(p.saturated_frames for p in parts),
        frames=sum(p.frames for p in parts),
        max_abs_v_m_s=max(p.max_abs_v_m_s for p in parts),
        max_abs_omega_deg_s=max(p.max_abs_omega_deg_s for p in parts),
        lyapunov=lyapunov,
        finite=all(p.finite for p in parts),
    )


ARRAYS = (
    "starts",
    "seeds",
    "in_view",
    "converged",
    "final_position_error_m",
    "kept_scene",
    "most_phase_entries",
    "path_length_m",
)


def as_attraction(runs: BasinRuns) -> Attraction:
    """The batch as an ``Attraction`` (for the region-of-attraction maps).

    Parameters
    ----------
    runs : BasinRuns

    Returns
    -------
    Attraction
    """
    statuses = [
        "converged" if c else ("not_converged" if seen else "scene_not_in_view")
        for c, seen in zip(runs.converged, runs.in_view, strict=True)
    ]
    case = CASES[runs.measurement]
    return Attraction(
        runs.controller,
        runs.measurement,
        case.sigma_px,
        runs.starts,
        runs.in_view,
        runs.converged,
        runs.final_position_error_m,
        statuses,
        runs.finite,
        DURATION_S,
    )


def kept_scene(result: SimulationResult) -> np.ndarray:
    """Runs none of whose frames had too few points in view (scored from the poses, so exact
    runs are judged by what their camera would have seen).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    numpy.ndarray of bool
        (R,).
    """
    return np.asarray(enough_points(*points_in_view(result)).all(0))


def lyapunov_rates(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """The phase and V' per frame and run of an ``extended`` result: V' of the frame's phase at
    the true pose under the applied command (NaN where no phase runs).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    phase : numpy.ndarray of int
        (K, R).
    rate : numpy.ndarray
        (K, R).
    """
    control = result.settings.controller
    if not isinstance(control, ExtendedControl):
        raise TypeError(f"the Lyapunov check needs an extended run, got {control.name!r}")
    phase = result.diagnostics["phase"]
    x, z, phi = np.moveaxis(result.pose, -1, 0)
    v, omega, c = result.v, result.omega, control
    bound = np.where(z < 0, c.phi_ahead, c.phi_behind)
    with np.errstate(all="ignore"):
        rates = {
            CROSS: laws.extended_lyapunov_cross(x, z, phi, v, omega, c.ell, c.phi_max)[1],
            HOME: laws.extended_lyapunov_home(x, z, phi, v, omega, c.kappa, bound)[1],
            FINAL: laws.extended_lyapunov_final(x, z, phi, v, omega, c.alpha_x, c.n_z, c.d)[1],
            ALIGN: laws.extended_lyapunov_align(
                x, z, phi, v, omega, np.where(z < 0, 1.0, -1.0), c.k_e_align, c.k_psi_align
            )[1],
        }
    chosen = [phase == p for p in rates]
    return phase, np.select(chosen, list(rates.values()), np.nan)


def lyapunov_check(result: SimulationResult) -> dict[str, int]:
    """Frames of converged runs checked, within tolerance, and the exceptions by phase and by
    whether they fall within ``SWITCH_WINDOW_S`` of a switch.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    dict
    """
    if not isinstance(result.settings.controller, ExtendedControl):
        return {}
    phase, rate = lyapunov_rates(result)
    checked = (phase > 0) & result.converged[None, :]
    exception = checked & ~(rate <= LYAPUNOV_TOLERANCE)
    window = int(round(SWITCH_WINDOW_S / result.settings.period_s))
    switched = np.zeros_like(phase, bool)
    switched[1:] = phase[1:] != phase[:-1]
    near_switch = np.zeros_like(switched)
    for lag in range(window + 1):
        near_switch[lag:] |= switched[: len(switched) - lag]
    counts = {"frames": int(checked.sum()), "within": int((checked & ~exception).sum())}
    for number, name in PHASE_NAMES.items():
        here = exception & (phase == number)
        counts[f"{name}_at_switch"] = int((here & near_switch).sum())
        counts[f"{name}_elsewhere"] = int((here & ~near_switch).sum())
    return counts


def summary_row(runs: BasinRuns) -> dict[str, object]:
    """The study's figures for one batch, over its in-view starts.

    Parameters
    ----------
    runs : BasinRuns

    Returns
    -------
    dict
    """
    seen = runs.in_view
    converged = runs.converged & seen
    failed = seen & ~runs.converged
    row: dict[str, object] = {
        "grid": runs.grid,
        "controller": runs.controller,
        "measurement": runs.measurement,
        "in_view_starts": int(seen.sum()),
        "converged": int(converged.sum()),
        "converged_fraction": float(converged.sum() / max(seen.sum(), 1)),
        "median_final_error_cm": float(np.median(runs.final_position_error_m[converged]) * 100)
        if converged.any()
        else None,
        "kept_scene_of_converged": float(runs.kept_scene[converged].mean())
        if converged.any()
        else None,
        "median_path_m": float(np.median(runs.path_length_m[seen])) if seen.any() else None,
        "phase_entered_over_twice": int((runs.most_phase_entries[seen] > 2).sum()),
        "saturated_frames_fraction": runs.saturated_frames / max(runs.frames, 1),
        "max_abs_v_m_s": runs.max_abs_v_m_s,
        "max_abs_omega_deg_s": runs.max_abs_omega_deg_s,
        "any_nan": not runs.finite,
        "failed_starts": _listed(runs.starts[failed], runs.seeds[failed])
        if runs.controller == "extended"
        else f"{int(failed.sum())}",
    }
    if runs.lyapunov:
        counts = runs.lyapunov
        row["lyapunov_within_fraction"] = counts["within"] / max(counts["frames"], 1)
        row["lyapunov_exceptions"] = "; ".join(
            f"{k}={v}" for k, v in counts.items() if k not in ("frames", "within") and v
        )
    return row


def _listed(starts: np.ndarray, seeds: np.ndarray) -> str:
    """Starts as '(x, z, phi deg) seed s; ...' (every start ``extended`` fails from, with the
    seed that replays it)."""
    return "; ".join(
        f"({x:.2f}, {z:.2f}, {np.degrees(p):.0f}°) seed {seed}"
        for (x, z, p), seed in zip(starts, seeds, strict=True)
    )


def paper_start_errors(controller: ControllerSettings | None = None) -> dict[str, tuple]:
    """Final errors from the paper's four starts, exact measurements, 150 s.

    Parameters
    ----------
    controller : ControllerSettings, optional
        Default ``extended``.

    Returns
    -------
    dict
        Start label -> (position [m], orientation [deg]).
    """
    chosen = controller or make_controller("extended")
    settings = replace(grid_settings("extended", "exact"), controller=chosen)
    result = simulate(np.array(list(PAPER_STARTS.values())), settings)
    errors = zip(result.final_position_error_m, result.final_orientation_error_deg, strict=True)
    return {label: (float(p), float(o)) for label, (p, o) in zip(PAPER_STARTS, errors, strict=True)}


def noise_seeds(
    sigma_px: float = 0.3, seeds: int = 20, control: ControllerSettings | None = None
) -> np.ndarray:
    """Final position errors from (-5, -15, 5 deg): the comparison's noise runs of ``extended``
    (DLT).

    Parameters
    ----------
    sigma_px : float
        [px].
    seeds : int
        Seeds 0 to seeds - 1.
    control : ControllerSettings, optional
        ``extended``'s settings other than its registered defaults.

    Returns
    -------
    numpy.ndarray
        (seeds,) [m].
    """
    return noise_runs(control or "extended", sigma_px, seeds).final_position_m

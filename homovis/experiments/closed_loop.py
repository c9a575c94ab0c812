"""Closed-loop experiments (Sections IV-C, V): Fig. 3, Fig. 4 a-g, printed vs rigid, options.

Every function returns data; ``homovis.figures.closed_loop`` draws it and
``homovis.studies.reproduce`` writes it into the report.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from homovis.controllers.paper_law import Controller
from homovis.controllers.trajectories import G_T_SOURCES, PHI_T_RATES, TrajectoryOptions
from homovis.sim.casadi_loop import integrate
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate


def degrees_pose(x: float, z: float, phi_deg: float) -> tuple[float, float, float]:
    """A pose given with its heading in degrees.

    Parameters
    ----------
    x, z : float
        [m].
    phi_deg : float
        [deg].

    Returns
    -------
    tuple of float
        (x [m], z [m], phi [rad]).
    """
    return (x, z, float(np.deg2rad(phi_deg)))


FIG3_STARTS = {
    "(-10, -25, -5°)": degrees_pose(-10.0, -25.0, -5.0),
    "(10, -20, 15°)": degrees_pose(10.0, -20.0, 15.0),
    "(5, -15, 35°)": degrees_pose(5.0, -15.0, 35.0),
}
FIG4_START = degrees_pose(-5.0, -15.0, 5.0)
PAPER_STARTS = {**FIG3_STARTS, "(-5, -15, 5°)": FIG4_START}
LAWS = ("published", "rederived")


def starts_array(starts: dict[str, tuple[float, float, float]]) -> np.ndarray:
    """Named start poses as an array.

    Parameters
    ----------
    starts : dict
        Label -> (x [m], z [m], phi [rad]).

    Returns
    -------
    numpy.ndarray
        (n, 3), in the dict's order.
    """
    return np.array(list(starts.values()))


def fig3(settings: SimulationSettings | None = None) -> SimulationResult:
    """The three starts of Fig. 3 in one batch.

    Parameters
    ----------
    settings : SimulationSettings, optional
        Default: the published law, rigid world, exact measurements.

    Returns
    -------
    SimulationResult
    """
    return simulate(starts_array(FIG3_STARTS), settings or SimulationSettings(measurement="exact"))


def fig4(
    sigma_px: float = 0.3, seed: int = 1, law: str = "published"
) -> tuple[SimulationResult, SimulationResult]:
    """Fig. 4 a-g: the paper's start with noise-free images and with noise.

    Parameters
    ----------
    sigma_px : float
        Pixel noise of the noisy run [px].
    seed : int
        Its noise seed.
    law : str
        ``published`` or ``rederived``.

    Returns
    -------
    tuple of SimulationResult
        (noise-free, noisy).
    """
    base = SimulationSettings(controller=Controller(law=law), measurement="image")
    clean = simulate(np.asarray(FIG4_START), base)
    noisy = simulate(np.asarray(FIG4_START), replace(base, sigma_px=sigma_px, seed=seed))
    return clean, noisy


@dataclass(frozen=True)
class OutcomeRow:
    """Final errors of a group of runs.

    Parameters
    ----------
    label : str
        The group's label.
    runs : int
        How many runs.
    median_position_m, max_position_m : float
        [m].
    median_orientation_deg, max_orientation_deg : float
        [deg].
    converged_fraction : float
        [-].
    statuses : dict
        Final status -> number of runs.
    """

    label: str
    runs: int
    median_position_m: float
    max_position_m: float
    median_orientation_deg: float
    max_orientation_deg: float
    converged_fraction: float
    statuses: dict[str, int]


def outcome(label: str, result: SimulationResult) -> OutcomeRow:
    """The final errors of a batch of runs.

    Parameters
    ----------
    label : str
        The row's label.
    result : SimulationResult

    Returns
    -------
    OutcomeRow
    """
    position, orientation = result.final_position_error_m, result.final_orientation_error_deg
    names = result.final_status
    return OutcomeRow(
        label,
        len(position),
        float(np.median(position)),
        float(position.max()),
        float(np.median(orientation)),
        float(orientation.max()),
        float(result.converged.mean()),
        {name: names.count(name) for name in sorted(set(names))},
    )


def noisy_seeds(
    sigma_px: float = 0.3,
    seeds: int = 20,
    law: str = "published",
    seed: int = 0,
    trajectory: TrajectoryOptions | None = None,
    start: tuple[float, float, float] = FIG4_START,
    progress: bool = False,
) -> SimulationResult:
    """``seeds`` runs from one start with independent image noise, advancing together.

    Parameters
    ----------
    sigma_px : float
        Pixel noise [px].
    seeds : int
        Runs (seeds ``seed`` to ``seed + seeds - 1``).
    law : str
        ``published`` or ``rederived``.
    seed : int
        The first seed.
    trajectory : TrajectoryOptions, optional
        Default: the paper's.
    start : tuple of float
        x [m], z [m], phi [rad] (default: Fig. 4's).
    progress : bool
        Show a progress bar.

    Returns
    -------
    SimulationResult
    """
    settings = SimulationSettings(
        controller=Controller(law=law),
        measurement="image",
        sigma_px=sigma_px,
        seed=seed,
        trajectory=trajectory or TrajectoryOptions(),
    )
    return simulate(np.broadcast_to(np.asarray(start), (seeds, 3)), settings, progress=progress)


def printed_vs_rigid(measurement: str = "exact") -> dict[tuple[str, str], SimulationResult]:
    """Both laws in both worlds from the paper's four starts.

    Parameters
    ----------
    measurement : str
        ``exact`` or ``image``.

    Returns
    -------
    dict
        (law, world) -> SimulationResult.
    """
    return {
        (law, world): simulate(
            starts_array(PAPER_STARTS),
            SimulationSettings(
                controller=Controller(law=law), world=world, measurement=measurement
            ),
        )
        for law in LAWS
        for world in ("rigid", "printed")
    }


def trajectory_option_outcomes(
    g_t_source: str, phi_t_rate: str, sigma_px: float = 0.3, seeds: int = 20, law: str = "published"
) -> list[OutcomeRow]:
    """One (g_t source, phi_t rate) choice (docs/design-notes.md §3): noise-free from the
    paper's four starts, and ``seeds`` noisy runs from the Fig. 4 start.

    Parameters
    ----------
    g_t_source, phi_t_rate : str
        ``TrajectoryOptions`` values.
    sigma_px : float
        Pixel noise of the noisy runs [px].
    seeds : int
        Noisy runs.
    law : str
        ``published`` or ``rederived``.

    Returns
    -------
    list of OutcomeRow
    """
    options = TrajectoryOptions(g_t_source=g_t_source, phi_t_rate=phi_t_rate)
    label = f"g_t {g_t_source}, phi_t rate {phi_t_rate}"
    clean = simulate(
        starts_array(PAPER_STARTS),
        SimulationSettings(controller=Controller(law=law), measurement="image", trajectory=options),
    )
    noisy = noisy_seeds(sigma_px, seeds, law, trajectory=options)
    return [
        outcome(f"{label}, sigma 0, 4 paper starts", clean),
        outcome(f"{label}, sigma {sigma_px:g} px, {seeds} seeds", noisy),
    ]


TRAJECTORY_CHOICES = [(g, r) for g in G_T_SOURCES for r in PHI_T_RATES]


def lyapunov_check(law: str, start_label: str, duration_s: float = 100.0) -> dict:
    """The CasADi closed loop (exact measurements) from one paper start: the V-dot summary.

    Parameters
    ----------
    law : str
        ``published`` or ``rederived``.
    start_label : str
        A key of ``PAPER_STARTS``.
    duration_s : float
        [s].

    Returns
    -------
    dict
        ``ContinuousResult.lyapunov_summary`` with the law and start.
    """
    settings = SimulationSettings(
        controller=Controller(law=law), measurement="exact", duration_s=duration_s
    )
    result = integrate(PAPER_STARTS[start_label], settings)
    summary: dict[str, Any] = dict(result.lyapunov_summary())
    summary["failure"] = result.failure
    summary["final_pose"] = result.pose[-1].tolist()
    summary["t_end"] = float(result.t[-1])
    return summary

"""Controllers compared in one harness: the paper's laws and the baselines, the same runs.

Every controller runs in the same simulated world (camera, field of view, scene), from the
same starts, for the same 150 s, and with image measurements from the same noise and wrong
matches: a run's draws depend on its seed, the frame and the point only
(``homovis.core.streams``), never on the controller.  The paper's law keeps its T1 = 40 s,
T2 = 80 s.  Three cases:

* the region-of-attraction grid (target ahead and behind) with exact measurements;
* the same grid, every ``IMAGE_GRID_STEP``-th start, with sigma = 0.5 px and 10 % wrong
  matches through the robust estimator (USAC/MAGSAC++ inliers, MSAC epipoles);
* the Fig. 4(h) noise sweep from (-5, -15, 5 deg), DLT, ``seeds`` seeds per sigma.

Starts that do not see the scene are left out of every fraction (``scene_in_view``); a run
loses the scene at its first frame with too few matches in view (``homovis.sim.run_metrics``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.controllers.interface import ControllerSettings
from homovis.experiments.attraction import (
    AHEAD,
    BEHIND,
    Attraction,
    attraction,
    attraction_settings,
)
from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.simulation import SimulationSettings

COMPARED = ("published", "rederived", "extended", "decomposition", "epipolar", "pose-oracle")
DURATION_S = 150.0
# the image grid runs every 11th start of the full grid: 57 starts, every heading sampled (a
# step that divides the 5 headings would sample one heading only)
IMAGE_GRID_STEP = 11
# What each controller is given beyond the images and alpha_x.
KNOWS = {
    "published": "n_z / d (one gain)",
    "rederived": "n_z / d (one gain)",
    "extended": "n_z / d (one gain)",
    "decomposition": "the plane's n and d (more than the paper's law)",
    "epipolar": "nothing of the plane (h33 - 1 gives the direction of travel)",
    "pose-oracle": "the true pose (no vision)",
}


def grid_starts(step: int = 1) -> np.ndarray:
    """Every ``step``-th start of the region-of-attraction grid (ahead, then behind): the
    comparison's grids (``IMAGE_GRID_STEP`` for the image grid).

    Parameters
    ----------
    step : int

    Returns
    -------
    numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    """
    return np.vstack([AHEAD, BEHIND])[::step]


@dataclass(frozen=True)
class Case:
    """What the runs of a comparison case measure with.

    Parameters
    ----------
    key : str
        Its identifier (file names).
    label : str
        Its description in tables.
    short : str
        For figure titles.
    measurement : str
        ``exact`` or ``image``.
    sigma_px : float
        Pixel noise [px].
    estimator : str
        ``dlt``, ``planar`` or ``robust``.
    outlier_fraction : float
        Share of wrong matches [-].
    """

    key: str
    label: str
    short: str  # for figure titles
    measurement: str
    sigma_px: float
    estimator: str = "dlt"
    outlier_fraction: float = 0.0


CASES = {
    "exact": Case("exact", "grid, exact", "exact", "exact", 0.0),
    "image": Case(
        "image",
        "grid, sigma 0.5 px, 10 % wrong, robust",
        "σ 0.5 px, 10 % wrong",
        "image",
        0.5,
        "robust",
        0.1,
    ),
}


def noise_case(sigma_px: float) -> Case:
    """The Fig. 4(h) point at ``sigma_px`` (image measurements, DLT).

    Parameters
    ----------
    sigma_px : float
        [px].

    Returns
    -------
    Case
    """
    label = f"Fig. 4(h) start, sigma {sigma_px:g} px"
    return Case(f"noise_{sigma_px:g}", label, f"σ {sigma_px:g} px", "image", sigma_px)


def _changes(case: Case, duration_s: float = DURATION_S) -> dict[str, object]:
    return {
        "duration_s": duration_s,
        "estimator": case.estimator,
        "outlier_fraction": case.outlier_fraction,
    }


def case_settings(controller: str, case: Case) -> SimulationSettings:
    """The settings of a case's runs (seed 0: run i of a grid chunk has first_seed + i).

    Parameters
    ----------
    controller : str
        A registered controller.
    case : Case

    Returns
    -------
    SimulationSettings
    """
    return attraction_settings(controller, case.measurement, case.sigma_px, changes=_changes(case))


def run_case(
    starts: np.ndarray,
    controller: str | ControllerSettings,
    case: Case,
    first_seed: int = 0,
    duration_s: float = DURATION_S,
) -> Attraction:
    """The runs of one controller from ``starts`` (start i has seed ``first_seed + i``).

    Parameters
    ----------
    starts : numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    controller : str or ControllerSettings
        A registered controller's name or settings.
    case : Case
    first_seed : int
    duration_s : float
        Run length [s]: the comparison's unless a notebook's small budget says otherwise.

    Returns
    -------
    Attraction
    """
    return attraction(
        starts,
        controller,
        case.measurement,
        case.sigma_px,
        first_seed,
        changes=_changes(case, duration_s),
        metrics=True,
    )


def noise_runs(
    controller: str | ControllerSettings,
    sigma_px: float,
    seeds: int,
    duration_s: float = DURATION_S,
) -> Attraction:
    """``seeds`` runs from the Fig. 4 start at ``sigma_px`` (seeds 0 to seeds - 1).

    Parameters
    ----------
    controller : str or ControllerSettings
        A registered controller's name or settings.
    sigma_px : float
        [px].
    seeds : int
    duration_s : float
        [s].

    Returns
    -------
    Attraction
    """
    starts = np.broadcast_to(np.asarray(FIG4_START), (seeds, 3))
    return run_case(starts, controller, noise_case(sigma_px), duration_s=duration_s)


def summary_row(case_label: str, runs: Attraction) -> dict[str, object]:
    """The comparison's figures for one controller and case, over its in-view starts.

    Parameters
    ----------
    case_label : str
    runs : Attraction

    Returns
    -------
    dict
    """
    seen = [run for run, in_view in zip(runs.runs, runs.in_view, strict=True) if in_view]
    position = np.array([run["final_position_error_m"] for run in seen])
    path = np.array([run["path_length_m"] for run in seen])
    wrong = [run["wrong_solution_fraction"] for run in seen]
    known = [w for w in wrong if w is not None]
    return {
        "case": case_label,
        "controller": runs.controller,
        "knows": KNOWS.get(runs.controller, ""),
        "in_view_starts": len(seen),
        "converged_fraction": float(np.mean([run["converged"] for run in seen])),
        "median_final_error_m": float(np.median(position)),
        "p90_final_error_m": float(np.percentile(position, 90)),
        "median_path_length_m": float(np.median(path)),
        "lost_scene_fraction": float(np.mean([run["lost_scene_at_s"] is not None for run in seen])),
        "max_abs_v_m_s": max(float(run["max_abs_v_m_s"]) for run in seen),  # type: ignore[arg-type]
        "max_abs_omega_deg_s": max(float(run["max_abs_omega_deg_s"]) for run in seen),  # type: ignore[arg-type]
        "wrong_solution_fraction": float(np.mean(known)) if known else None,
    }

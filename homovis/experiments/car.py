"""The car measured: ``extended-car`` against the Reeds-Shepp pose oracle on the grids.

Two cars, wheelbase 1 m and 2.5 m with delta_max = 26.565 deg (turning radius 2 m and 5 m),
each with the camera on the rear axle and 0.5 m ahead of it.  Starts: the in-view starts of
the region-of-attraction grids (``homovis.experiments.attraction``: ahead, behind), start i of
a grid with seed i.  Runs last ``extended-car``'s default 600 s (the oracle's 150 s); a run
converges within ``EXACT_TOLERANCE`` (2 cm, 0.5 deg) and keeps the scene if every frame sees
enough points (``homovis.sim.run_metrics``).  The noisy case is sigma = 0.5 px with 10 % wrong
matches through the robust estimator, tolerance ``NOISY_TOLERANCE`` (10 cm, 1 deg), with the
car's alignment check widened to ``NOISY_CHECK`` (the measured x_hat near the goal is biased by
about 3 cm by the heading's error: 0.1 deg of phi is 3.6 cm of x_hat with this plane).

``python -m homovis.experiments.car`` prints the table of docs/cars.md (every grid start;
``--step N`` every N-th), then for each car 200 held-out random starts ahead
(``held_out_starts``) and the noisy case; ``--gains`` instead prints the retuning of
2026-12-25 step by step on the grid ahead (``gain_steps``).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from homovis.controllers.extended_car import ExtendedCarControl
from homovis.controllers.reeds_shepp import ReedsSheppOracle
from homovis.experiments.attraction import AHEAD, BEHIND, scene_in_view
from homovis.model.vehicle import Vehicle
from homovis.sim.run_metrics import run_records
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate

CARS = {"L 1 m, R 2 m": Vehicle("car", 1.0), "L 2.5 m, R 5 m": Vehicle("car", 2.5)}
OFFSETS = {"camera on the rear axle": (0.0, 0.0), "camera 0.5 m ahead": (0.5, 0.0)}
GRIDS = {"ahead": AHEAD, "behind": BEHIND}
DURATION_S = ExtendedCarControl().default_duration_s
ORACLE_DURATION_S = 150.0  # the oracle's paths from the grids end within 75 m at 0.5 m/s
EXACT_TOLERANCE = (0.02, 0.5)  # [m], [deg]
NOISY_TOLERANCE = (0.1, 1.0)
NOISY_CHECK = (0.08, math.radians(0.8))  # the alignment check's (x_ok [m], phi_ok) under noise


@dataclass(frozen=True)
class CarRuns:
    """What the study keeps of one batch of runs.

    Parameters
    ----------
    controller : str
    starts : numpy.ndarray
        (n, 3) x [m], z [m], phi [rad].
    converged, kept_scene : numpy.ndarray of bool
        (n,) within the tolerance at the end; every frame saw the scene.
    path_length_m : numpy.ndarray
        (n,) [m].
    cusps : numpy.ndarray of int
        (n,) direction changes.
    max_abs_steer_deg, max_abs_v_m_s : float
        Over every frame of every run.
    final_error : numpy.ndarray
        (n, 2) the final position [m] and heading [deg] errors.
    paths : numpy.ndarray
        (K, n, 3) the rear axle's poses every tenth frame (for the figures).
    """

    controller: str
    starts: np.ndarray
    converged: np.ndarray
    kept_scene: np.ndarray
    path_length_m: np.ndarray
    cusps: np.ndarray
    max_abs_steer_deg: float
    max_abs_v_m_s: float
    final_error: np.ndarray
    paths: np.ndarray


def car_settings(
    controller: str,
    vehicle: Vehicle,
    offset: tuple[float, float] = (0.0, 0.0),
    noisy: bool = False,
    duration_s: float | None = None,
) -> SimulationSettings:
    """A car's runs: exact, or sigma = 0.5 px with 10 % wrong matches (robust estimator).

    Parameters
    ----------
    controller : str
        ``extended-car`` or ``reeds-shepp``.
    vehicle : Vehicle
    offset : tuple of float
        The camera's (forward, lateral) position from the rear axle [m].
    noisy : bool
    duration_s : float, optional
        Run length [s]; default ``DURATION_S``, ``ORACLE_DURATION_S`` for the oracle.

    Returns
    -------
    SimulationSettings
    """
    law = ExtendedCarControl()
    if noisy:
        law = replace(law, x_ok=NOISY_CHECK[0], phi_ok=NOISY_CHECK[1])
    return SimulationSettings(
        controller=law if controller == "extended-car" else ReedsSheppOracle(),
        measurement="image" if noisy else "exact",
        vehicle=vehicle,
        camera_offset=offset,
        duration_s=duration_s
        or (DURATION_S if controller == "extended-car" else ORACLE_DURATION_S),
        sigma_px=0.5 if noisy else 0.0,
        outlier_fraction=0.1 if noisy else 0.0,
        estimator="robust" if noisy else "dlt",
    )


def in_view_starts(grid: str, settings: SimulationSettings, step: int = 1) -> np.ndarray:
    """Every ``step``-th start of a grid from which the camera sees the scene.

    Parameters
    ----------
    grid : str
        ``ahead`` or ``behind``.
    settings : SimulationSettings
        The camera and its offset.
    step : int

    Returns
    -------
    numpy.ndarray
        (n, 3).
    """
    starts = GRIDS[grid]
    return starts[scene_in_view(starts, settings)][::step]


def held_out_starts(settings: SimulationSettings, count: int = 200, seed: int = 2026) -> np.ndarray:
    """Random in-view starts ahead of the target, not on the grid the gains were chosen on:
    x in [-10, 10] m, z in [-25, -5] m, phi in [-30, 30] deg from ``default_rng(seed)``,
    the first ``count`` that see the scene.

    Parameters
    ----------
    settings : SimulationSettings
        The camera and its offset.
    count : int
    seed : int

    Returns
    -------
    numpy.ndarray
        (count, 3).
    """
    rng = np.random.default_rng(seed)
    draws = 2 * count
    starts = np.c_[
        rng.uniform(-10, 10, draws),
        rng.uniform(-25, -5, draws),
        np.radians(rng.uniform(-30, 30, draws)),
    ]
    return starts[scene_in_view(starts, settings)][:count]


def car_runs(starts: np.ndarray, settings: SimulationSettings) -> CarRuns:
    """Run ``starts`` (start i with seed i) and keep the study's measures.

    Parameters
    ----------
    starts : numpy.ndarray
        (n, 3).
    settings : SimulationSettings

    Returns
    -------
    CarRuns
    """
    result = simulate(starts, settings, seeds=range(len(starts)))
    return _kept(settings, starts, result)


def _kept(settings: SimulationSettings, starts: np.ndarray, result: SimulationResult) -> CarRuns:
    position, angle = NOISY_TOLERANCE if settings.measurement == "image" else EXACT_TOLERANCE
    records = run_records(result)
    converged = (result.final_position_error_m < position) & (
        result.final_orientation_error_deg < angle
    )
    return CarRuns(
        settings.controller.name,
        starts,
        converged,
        np.array([r["scene_in_view_fraction"] == 1.0 for r in records]),
        np.array([r["path_length_m"] for r in records]),
        np.array([r["cusps"] for r in records]),
        max(r["max_abs_steer_deg"] for r in records),
        max(r["max_abs_v_m_s"] for r in records),
        np.stack([result.final_position_error_m, result.final_orientation_error_deg], -1),
        result.pose[::10],
    )


def comparison_row(label: str, ours: CarRuns, oracle: CarRuns) -> dict[str, object]:
    """One row of the table: ``extended-car`` on a grid against the oracle on the same starts.

    Parameters
    ----------
    label : str
        The car, camera and grid.
    ours, oracle : CarRuns
        ``extended-car``'s and ``reeds-shepp``'s runs.

    Returns
    -------
    dict
    """
    both = oracle.converged & ours.converged
    ratio = ours.path_length_m[both] / oracle.path_length_m[both]
    return {
        "runs": label,
        "starts": len(ours.starts),
        "converged": float(ours.converged.mean()),
        "converged_where_oracle_converges": float(ours.converged[oracle.converged].mean()),
        "kept_scene_of_converged": float(ours.kept_scene[ours.converged].mean()),
        "oracle_kept_scene": float(oracle.kept_scene.mean()),
        "length_ratio_median": float(np.median(ratio)) if ratio.size else math.nan,
        "length_ratio_p90": float(np.percentile(ratio, 90)) if ratio.size else math.nan,
        "cusps_median": float(np.median(ours.cusps)),
        "oracle_cusps_median": float(np.median(oracle.cusps)),
        "cusps_max": int(ours.cusps.max()),
        "max_abs_steer_deg": ours.max_abs_steer_deg,
        "max_abs_v_m_s": ours.max_abs_v_m_s,
    }


def noisy_row(label: str, runs: CarRuns) -> dict[str, object]:
    """One row of the noisy case.

    Parameters
    ----------
    label : str
    runs : CarRuns

    Returns
    -------
    dict
    """
    return {
        "runs": label,
        "starts": len(runs.starts),
        "converged": float(runs.converged.mean()),
        "kept_scene_of_converged": float(runs.kept_scene[runs.converged].mean()),
        "cusps_median": float(np.median(runs.cusps)),
        "max_abs_steer_deg": runs.max_abs_steer_deg,
    }


# The retuning of 2026-12-25 (docs/cars.md), one change after another from the gains before it
# to today's defaults: entry i keeps the old values of the fields after its i-th.
OLD_GAINS = (
    ("lateral_gain", 2.5),
    ("room_lengths", 4.0),  # z_room = room_lengths / k_e: the same distance as 8 / (5 kappa_max)
    ("z_check", 1.0),
    ("view_margin", math.radians(25.0)),
    ("phi_ahead", math.radians(40.0)),
)
GAIN_STEPS = (
    ("until 2026-12-25", 0),
    ("lateral_gain 2.5 -> 5, room_lengths 4 -> 8 (z_room the same)", 2),
    ("and z_check 1 -> 0.3 m", 3),
    ("and view_margin 25 -> 35 deg", 4),
    ("and phi_ahead 40 -> 50 deg (today's)", 5),
)


def gain_steps(vehicle: Vehicle, step: int = 1) -> list[dict[str, object]]:
    """The retuning of 2026-12-25 on the grid ahead, exact: one row per entry of
    ``GAIN_STEPS`` (``comparison_row`` and the share of runs that park without a manoeuvre).

    Parameters
    ----------
    vehicle : Vehicle
    step : int
        Every ``step``-th in-view start ahead.

    Returns
    -------
    list of dict
    """
    settings = car_settings("extended-car", vehicle)
    starts = in_view_starts("ahead", settings, step)
    oracle = car_runs(starts, car_settings("reeds-shepp", vehicle))
    rows = []
    for label, changed in GAIN_STEPS:
        old: dict[str, Any] = dict(OLD_GAINS[changed:])  # float fields only
        law = replace(ExtendedCarControl(), **old)
        ours = car_runs(starts, replace(settings, controller=law))
        row = comparison_row(label, ours, oracle)
        row["without_manoeuvre"] = float(np.mean(ours.cusps == 0))
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> None:
    """Print the comparison (every grid start, or every ``--step``-th) and the noisy case.

    Parameters
    ----------
    argv : list of str, optional
        The command line (default ``sys.argv[1:]``): ``--step``, ``--noisy-step``, ``--car``,
        ``--gains`` (the retuning's steps instead, ``gain_steps``).
    """
    parser = argparse.ArgumentParser(prog="python -m homovis.experiments.car")
    parser.add_argument("--step", type=int, default=1, help="every STEP-th start (1)")
    parser.add_argument("--noisy-step", type=int, default=5, help="noisy case: every N-th (5)")
    parser.add_argument("--car", choices=list(CARS), action="append", help="(both)")
    parser.add_argument("--gains", action="store_true", help="the retuning of 2026-12-25")
    arguments = parser.parse_args(argv)
    if arguments.gains:
        for car_name in arguments.car or CARS:
            for row in gain_steps(CARS[car_name], arguments.step):
                print(car_name, row)
        return
    for car_name in arguments.car or CARS:
        car = CARS[car_name]
        for offset_name, offset in OFFSETS.items():
            for grid in GRIDS:
                settings = car_settings("extended-car", car, offset)
                starts = in_view_starts(grid, settings, arguments.step)
                ours = car_runs(starts, settings)
                oracle = car_runs(starts, car_settings("reeds-shepp", car, offset))
                print(comparison_row(f"{car_name}, {offset_name}, {grid}", ours, oracle))
        settings = car_settings("extended-car", car)
        starts = held_out_starts(settings)
        ours = car_runs(starts, settings)
        oracle = car_runs(starts, car_settings("reeds-shepp", car))
        print(comparison_row(f"{car_name}, held-out random starts ahead", ours, oracle))
        noisy = car_settings("extended-car", car, noisy=True)
        starts = in_view_starts("ahead", noisy, arguments.noisy_step)
        print(noisy_row(f"{car_name}, sigma 0.5 px, 10 % wrong, ahead", car_runs(starts, noisy)))


if __name__ == "__main__":
    main()

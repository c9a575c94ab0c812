"""Report rows shared by the studies: one row per run, one per outcome; the paper's four starts."""

from __future__ import annotations

import math

from homovis.controllers.paper_law import Controller
from homovis.experiments import closed_loop as loops
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate


def paper_starts(law: str, measurement: str) -> SimulationResult:
    """One law from the paper's four starts.

    Parameters
    ----------
    law : str
        ``published`` or ``rederived``.
    measurement : str
        ``exact`` or ``image``.

    Returns
    -------
    SimulationResult
    """
    return simulate(
        loops.starts_array(loops.PAPER_STARTS),
        SimulationSettings(controller=Controller(law=law), measurement=measurement),
    )


def run_rows(result: SimulationResult, labels: list[str]) -> list[dict]:
    """One report row per run: final pose and largest tracking errors.

    Parameters
    ----------
    result : SimulationResult
    labels : list of str
        One per run.

    Returns
    -------
    list of dict
    """
    tracking_h13, tracking_h33 = result.tracking_error()
    rows = []
    for i, label in enumerate(labels):
        x, z, phi = result.final_pose[i]
        rows.append(
            {
                "run": label,
                "final_x_m": x,
                "final_z_m": z,
                "final_phi_deg": math.degrees(phi),
                "max_abs_h13_minus_h13d_px": tracking_h13[i],
                "max_abs_h33_minus_h33d": tracking_h33[i],
                "status": result.final_status[i],
            }
        )
    return rows


def outcome_row(row: loops.OutcomeRow, result: SimulationResult) -> dict:
    """One report row for a group of runs.

    Parameters
    ----------
    row : OutcomeRow
        Its final errors.
    result : SimulationResult
        The runs (for the tracking errors).

    Returns
    -------
    dict
    """
    tracking_h13, tracking_h33 = result.tracking_error()
    return {
        "runs": row.label,
        "median_position_error_m": row.median_position_m,
        "max_position_error_m": row.max_position_m,
        "median_orientation_error_deg": row.median_orientation_deg,
        "max_orientation_error_deg": row.max_orientation_deg,
        "converged_fraction": row.converged_fraction,
        "max_abs_h13_minus_h13d_px": float(tracking_h13.max()),
        "max_abs_h33_minus_h33d": float(tracking_h33.max()),
        "statuses": ";".join(f"{k}={v}" for k, v in row.statuses.items()),
    }

"""What a run cost and whether it kept the scene: the metrics every run record carries.

Per run of a ``SimulationResult``: the largest |v| and |omega|, the path length, the
number of direction changes (cusps), a car's largest |steering angle|, the duration, the
fraction of frames that see the scene, the fewest matches in view over the run, and the
frame at which it first lost the scene.  "In view" is the rule of the image front end
(``homovis.sim.sources``): at least 4 plane and 2 off-plane points seen in both the target
image and the frame.  It is evaluated from the poses, so a run with exact measurements (which
never loses anything) is scored by what its camera would have seen; for image runs it is the
same as counting the frames whose status is not ``too_few_points`` (tests check this).
"""

from __future__ import annotations

import math

import numpy as np

from homovis.generated.statuses import TrackState
from homovis.images.tracking import started_in_background
from homovis.model.camera import Camera
from homovis.model.scene import Scene
from homovis.model.truth import camera_pose
from homovis.model.views import take_view
from homovis.sim.simulation import SimulationResult
from homovis.vision.limits import MIN_OFFPLANE_MATCHES, MIN_PLANE_MATCHES

FRAMES_PER_CHUNK = 100  # frames imaged at once (memory: chunk x runs x points)
MOVING_M_S = 1e-3  # |v| above which a frame counts for the direction of motion (cusps)


def points_in_view(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """The plane and off-plane matches in view per frame and run.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    plane, offplane : numpy.ndarray of int
        (K, R) each.
    """
    settings, scene = result.settings, result.scene
    plane, offplane = [], []
    for first in range(0, len(result.t), FRAMES_PER_CHUNK):
        poses = camera_pose(result.pose[first : first + FRAMES_PER_CHUNK], settings.camera_offset)
        counts = shared_points(settings.camera, scene, poses)
        plane.append(counts[0])
        offplane.append(counts[1])
    return np.concatenate(plane), np.concatenate(offplane)


def shared_points(camera: Camera, scene: Scene, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plane and off-plane points that both the target image and a camera at ``poses``
    see: the matches an image front end can have.

    Parameters
    ----------
    camera : Camera
    scene : Scene
    poses : numpy.ndarray
        (..., 3) camera poses x [m], z [m], phi [rad].

    Returns
    -------
    plane, offplane : numpy.ndarray of int
        Counts, shaped as ``poses`` without its last axis.
    """
    target = take_view(camera, scene, np.zeros(3))
    view = take_view(camera, scene, poses)
    plane = (view.plane_visible & target.plane_visible).sum(-1)
    return plane, (view.offplane_visible & target.offplane_visible).sum(-1)


def enough_points(plane: np.ndarray, offplane: np.ndarray) -> np.ndarray:
    """The front end's in-view rule on match counts: 4 plane and 2 off-plane points.

    Parameters
    ----------
    plane, offplane : numpy.ndarray of int
        Counts.

    Returns
    -------
    numpy.ndarray of bool
    """
    return (np.asarray(plane) >= MIN_PLANE_MATCHES) & (np.asarray(offplane) >= MIN_OFFPLANE_MATCHES)


def path_lengths(result: SimulationResult) -> np.ndarray:
    """The length of each run's path of the reference point [m].

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    numpy.ndarray
        (R,) [m].
    """
    steps = np.diff(result.pose[:, :, :2], axis=0)
    # summed along each run's own contiguous row, so a run's path is the same in any batch
    return np.ascontiguousarray(np.hypot(steps[..., 0], steps[..., 1]).T).sum(-1)


def phase_entered(phase: np.ndarray) -> np.ndarray:
    """The frames on which a run enters a phase: a phase above 0 that differs from the last
    frame's (the first frame's phase counts as entered).

    Parameters
    ----------
    phase : numpy.ndarray of int
        (K,) or (K, R) each frame's phase (0: waiting, or no phases).

    Returns
    -------
    numpy.ndarray of bool
        The same shape.
    """
    phase = np.asarray(phase)
    entered = phase > 0
    entered[1:] &= phase[1:] != phase[:-1]
    return entered


def most_phase_entries(result: SimulationResult) -> np.ndarray:
    """How often each run entered the phase it entered most (``diagnostics["phase"]``: a
    controller with phases, such as ``extended``; 0 for one without, or a run never started).

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    numpy.ndarray of int
        (R,).
    """
    phase = result.diagnostics.get("phase")
    if phase is None:
        return np.zeros(result.pose.shape[1], int)
    phase = np.asarray(phase)
    entered = phase_entered(phase)
    numbers = np.unique(phase[phase > 0])
    counts = [(entered & (phase == number)).sum(0) for number in numbers]
    return np.max(counts, axis=0) if counts else np.zeros(phase.shape[1], int)


def run_metrics(result: SimulationResult) -> list[dict[str, object]]:
    """One record per run (module docstring); every name ends in its unit.

    Parameters
    ----------
    result : SimulationResult

    Returns
    -------
    list of dict
    """
    plane, offplane = points_in_view(result)
    in_view = enough_points(plane, offplane)
    path = path_lengths(result)
    records = []
    for run, seed in enumerate(result.seeds):
        lost = np.flatnonzero(~in_view[:, run])
        records.append(
            {
                "controller": result.settings.controller.name,
                "seed": seed,
                "max_abs_v_m_s": float(np.abs(result.v[:, run]).max()),
                "max_abs_omega_deg_s": math.degrees(float(np.abs(result.omega[:, run]).max())),
                "path_length_m": float(path[run]),
                "cusps": cusps(result.v[:, run]),
                "max_abs_steer_deg": _largest_steer_deg(result.steer[:, run]),
                "duration_s": float(result.t[-1]),
                "scene_in_view_fraction": float(in_view[:, run].mean()),
                "min_points_in_view": int((plane[:, run] + offplane[:, run]).min()),
                "lost_scene_at_s": float(result.t[lost[0]]) if lost.size else None,
            }
        )
    return records


def cusps(v: np.ndarray) -> int:
    """How often a run changes its direction of motion: sign changes of v among the frames
    where |v| > ``MOVING_M_S`` (a run that creeps to a stop does not count its noise).

    Parameters
    ----------
    v : numpy.ndarray
        (K,) speed [m/s].

    Returns
    -------
    int
    """
    signs = np.sign(v[np.abs(v) > MOVING_M_S])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def _largest_steer_deg(steer: np.ndarray) -> float | None:
    """The largest |steering angle| commanded [deg]; None for a unicycle (NaN)."""
    return None if np.all(np.isnan(steer)) else math.degrees(float(np.nanmax(np.abs(steer))))


def run_records(result: SimulationResult, statuses: list[str] | None = None) -> list[dict]:
    """Each run's final errors, status and metrics.

    Parameters
    ----------
    result : SimulationResult
    statuses : list of str, optional
        The final statuses (default the result's).

    Returns
    -------
    list of dict
    """
    statuses = statuses or result.final_status
    return [
        {
            "final_position_error_m": float(result.final_position_error_m[run]),
            "final_orientation_error_deg": float(result.final_orientation_error_deg[run]),
            "status": statuses[run],
            **metrics,
        }
        for run, metrics in enumerate(run_metrics(result))
    ]


def front_end_summary(result: SimulationResult, run: int) -> dict:
    """What the front end did in one run: frames processed and dropped, its cost [ms] (wall
    time, this machine), and the tracker's re-detections and lost frames.

    Parameters
    ----------
    result : SimulationResult
    run : int
        Which run of the batch.

    Returns
    -------
    dict
        ``front_end``, ``frames_processed``, ``frames_dropped``, ``cost_ms_median``,
        ``cost_ms_p99`` and, with the tracker, ``redetections`` (on the control path),
        ``background_redetections`` (started off it) and ``lost_frames``.
    """
    cost = result.front_end["cost_ms"][:, run]
    processed = np.isfinite(cost)
    summary = {
        "front_end": result.settings.front_end
        if result.settings.measurement == "rendered"
        else result.settings.measurement,
        "frames_processed": int(processed.sum()),
        "frames_dropped": int((~processed).sum()),
        "cost_ms_median": float(np.median(cost[processed])),
        "cost_ms_p99": float(np.percentile(cost[processed], 99)),
    }
    if "track_state" in result.front_end:
        states = result.front_end["track_state"][:, run]
        background = started_in_background(states, result.front_end["redetect_cause"][:, run])
        summary["redetections"] = int(np.sum(states == TrackState.REDETECTED))
        summary["background_redetections"] = int(np.sum(background))
        summary["lost_frames"] = int(np.sum(states == TrackState.LOST))
    return summary

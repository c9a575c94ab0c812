"""The tracking front end along rendered sequences: accuracy against the truth, faults and
recovery, closed loops in both timing modes, drift.

``python -m homovis.experiments.tracking`` prints the tables of the vision front end's docs
page (90 minutes in its run of 2026-12-17 on a 2-core machine with other jobs on it: it closes
10 rendered loops with a fault, 16 from the paper's starts and 30 from random starts, each to
its controller's duration, then times a 1000-frame loop, replays the last 10 s of five loops
(noise seeds ``DRIFT_SEEDS``) through the detection path and holds the camera still for 60 s);
``--faults`` prints only the fault table (about 5 minutes), ``--drift`` only the last three,
``--random`` only the thirty random starts (about 15 minutes), ``--paper`` only the paper's
four starts in both timing modes. ``--seeds`` (not in the default run; about 35 minutes) closes
each law from each of the paper's starts with noise seeds 0-6 with the default tracker and with
re-detections on the control path (``TrackerOptions.adopt_after_s`` 0), and the paper's law
once more without the parallax floor (``TrackerOptions.parallax_floor_px`` 0), and prints the
final errors. ``--phi-from`` (about 15 s) compares the two sources of the tracker's heading
along one approach; ``--parallax`` (about two minutes) measures phi_t along three approaches
with each parallax floor.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, replace

import numpy as np
from tqdm.auto import tqdm

from homovis.controllers.registry import make_controller
from homovis.core.validation import require_choice
from homovis.experiments import closed_loop as loops
from homovis.experiments.attraction import scene_in_view
from homovis.generated.statuses import Status, TrackState
from homovis.images.faults import FAULT_KINDS
from homovis.images.tracking import TrackerOptions
from homovis.model.scene import Scene
from homovis.model.truth import homography_of_pose, target_bearing
from homovis.sim.run_metrics import front_end_summary
from homovis.sim.simulation import (
    SimulationResult,
    SimulationSettings,
    measurement_source,
    simulate,
)

FAULT_START_S = 5.0
FAULT_DURATIONS_S = {
    "occlusion": 2.0,
    "black": 0.5,
    "brightness": 1.0,
    "blur": 1.0,
    "yaw_jump": 0.0,
}
FAULT_RUN_S = 15.0
RECOVERY_S = 1.0  # the tracker is back to tracking this soon after a fault ends
LIMITED = {"v_max": 0.5, "omega_max": np.radians(30.0)}  # --vmax 0.5 --wmax 30
RANDOM_STARTS = 30
RANDOM_SEED = 7


def errors(result: SimulationResult, run: int = 0) -> dict[str, np.ndarray]:
    """Every frame's measurement error against the renderer's truth (eq. 3 and the pose),
    phi_t only where it was measured this frame (status OK).

    Parameters
    ----------
    result : SimulationResult
        A run on rendered images.
    run : int
        Which run.

    Returns
    -------
    dict
        ``h13_px``, ``h33``, ``phi_deg``, ``phi_t_deg``: (K,) absolute errors (NaN where not
        measured).
    """
    pose = result.pose[:, run]
    fresh = result.front_end["track_state"][:, run] if "track_state" in result.front_end else None
    measured = {
        "h13": result.h13[:, run],
        "h33": result.h33[:, run],
        "phi": result.phi_measured[:, run],
        "phi_t": result.phi_t_measured[:, run],
    }
    return _errors_against_truth(result.settings, pose, measured, result.status[:, run], fresh)


def _errors_against_truth(
    settings: SimulationSettings,
    pose: np.ndarray,
    measured: dict[str, np.ndarray],
    status: np.ndarray,
    fresh: np.ndarray | None,
) -> dict[str, np.ndarray]:
    """|measured - truth| of h13, h33, phi and phi_t per frame (as ``errors``)."""
    truth = homography_of_pose(pose, settings.camera, settings.plane)
    valid = status != Status.TOO_FEW_POINTS
    with np.errstate(invalid="ignore", divide="ignore"):
        bearing = target_bearing(pose)
    ok = np.isin(status, (Status.OK, Status.NEAR_GOAL))
    if fresh is not None:
        ok &= fresh >= 0
    out = {
        "h13_px": np.abs(measured["h13"] - truth[:, 0, 2]),
        "h33": np.abs(measured["h33"] - truth[:, 2, 2]),
        "phi_deg": np.degrees(np.abs(measured["phi"] - pose[:, 2])),
        "phi_t_deg": np.degrees(np.abs(measured["phi_t"] - bearing)),
    }
    out = {name: np.where(valid, value, np.nan) for name, value in out.items()}
    out["phi_t_deg"] = np.where(ok, out["phi_t_deg"], np.nan)
    return out


@dataclass(frozen=True)
class FaultOutcome:
    """One fault along a rendered closed loop.

    Parameters
    ----------
    kind : str
    controller : str
    states_during : dict
        Track-state name -> frames during the fault (and the second after a yaw jump).
    recovered_after_s : float
        From the fault's end to the first of ten tracked frames in a row [s] (inf: never).
    max_abs_v, max_abs_omega_deg : float
        Over the run [m/s], [deg/s].
    finite : bool
        No command was NaN or infinite.
    final_error_cm : float
        Distance from the target at the end [cm].
    """

    kind: str
    controller: str
    states_during: dict
    recovered_after_s: float
    max_abs_v: float
    max_abs_omega_deg: float
    finite: bool
    final_error_cm: float


def fault_settings(
    kind: str, controller: str, duration_s: float = FAULT_RUN_S
) -> SimulationSettings:
    """A rendered closed loop from the start of Fig. 4 with one fault at ``FAULT_START_S``,
    the controller bounded as ``--vmax 0.5 --wmax 30``.

    Parameters
    ----------
    kind : str
        One of ``FAULT_KINDS``.
    controller : str
        A registered controller's name.
    duration_s : float
        Run length [s].

    Returns
    -------
    SimulationSettings
    """
    chosen = make_controller(controller, **LIMITED)
    fault = (kind, FAULT_START_S, FAULT_DURATIONS_S[kind])
    return SimulationSettings(
        controller=chosen, measurement="rendered", duration_s=duration_s, faults=(fault,)
    )


def fault_outcome(kind: str, controller: str, duration_s: float = FAULT_RUN_S) -> FaultOutcome:
    """Run ``fault_settings`` and say what the tracker and the controller did.

    Parameters
    ----------
    kind, controller, duration_s
        As for ``fault_settings``.

    Returns
    -------
    FaultOutcome
    """
    require_choice("kind", kind, FAULT_KINDS)
    result = simulate(np.asarray(loops.FIG4_START), fault_settings(kind, controller, duration_s))
    return outcome_of(result, kind, controller)


def outcome_of(result: SimulationResult, kind: str, controller: str) -> FaultOutcome:
    """The ``FaultOutcome`` of a run made with ``fault_settings``.

    Parameters
    ----------
    result : SimulationResult
    kind, controller : str

    Returns
    -------
    FaultOutcome
    """
    t, states = result.t, result.front_end["track_state"][:, 0]
    end = FAULT_START_S + max(FAULT_DURATIONS_S[kind], result.settings.period_s)
    during = (t >= FAULT_START_S) & (t < end + (1.0 if kind == "yaw_jump" else 0.0))
    names = {s.name.lower(): int(np.sum(states[during] == s)) for s in TrackState}
    tracked = states == TrackState.TRACKED
    run_of_ten = np.convolve(tracked, np.ones(10), "full")[: len(tracked)] >= 10
    back = np.flatnonzero(run_of_ten & (t >= end))
    recovered = float(t[back[0] - 9] - end) if len(back) else np.inf
    commands = np.concatenate([result.v[:, 0], result.omega[:, 0]])
    return FaultOutcome(
        kind,
        controller,
        {name: count for name, count in names.items() if count},
        max(recovered, 0.0),
        float(np.abs(result.v[:, 0]).max()),
        float(np.degrees(np.abs(result.omega[:, 0]).max())),
        bool(np.all(np.isfinite(commands))),
        float(result.final_position_error_m[0] * 100),
    )


def loop_outcome(
    start: np.ndarray, controller: str, realtime: bool, front_end: str = "track"
) -> dict:
    """A rendered closed loop to the controller's default duration, and how it ended.

    Parameters
    ----------
    start : numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    controller : str
    realtime : bool
    front_end : str

    Returns
    -------
    dict
        Final errors, convergence, the front end's cost, the frames it dropped and its
        re-detections (on the control path and in the background).
    """
    chosen = make_controller(controller)
    settings = SimulationSettings(
        controller=chosen,
        measurement="rendered",
        duration_s=chosen.default_duration_s,
        realtime=realtime,
        front_end=front_end,
    )
    result = simulate(np.asarray(start, dtype=float), settings)
    summary = front_end_summary(result, 0)
    measured = errors(result)
    return {
        "controller": controller,
        "realtime": realtime,
        "start": f"({start[0]:g}, {start[1]:g}, {np.degrees(start[2]):.0f} deg)",
        "final_position_error_cm": float(result.final_position_error_m[0] * 100),
        "final_orientation_error_deg": float(result.final_orientation_error_deg[0]),
        "converged": bool(result.converged[0]),
        "cost_ms_median": summary["cost_ms_median"],
        "cost_ms_p99": summary["cost_ms_p99"],
        "frames_dropped": summary["frames_dropped"],
        "redetections": summary.get("redetections", 0),
        "background_redetections": summary.get("background_redetections", 0),
        **{f"{name}_median": float(np.nanmedian(v)) for name, v in measured.items()},
    }


def random_starts(count: int = RANDOM_STARTS, seed: int = RANDOM_SEED) -> np.ndarray:
    """In-view starts drawn with ``numpy.random.default_rng(seed)``: z in [-28, -4] m,
    |x| <= 0.8 |z|, phi in [-45, 45] deg, kept when the scene is in view
    (``homovis.experiments.attraction.scene_in_view``).

    Parameters
    ----------
    count : int
    seed : int

    Returns
    -------
    numpy.ndarray
        (count, 3) x [m], z [m], phi [rad].
    """
    rng = np.random.default_rng(seed)
    kept: list[np.ndarray] = []
    while len(kept) < count:
        z = rng.uniform(-28.0, -4.0)
        pose = np.array([rng.uniform(-0.8, 0.8) * abs(z), z, np.radians(rng.uniform(-45, 45))])
        if scene_in_view(pose[None])[0]:
            kept.append(pose)
    return np.array(kept)


def errors_along(
    settings: SimulationSettings,
    pose: np.ndarray,
    seed: int = 0,
    scene: Scene | None = None,
    first_frame: int = 0,
) -> dict[str, np.ndarray]:
    """The front end of ``settings`` on images rendered from the poses ``pose`` in order,
    open loop (the renderer and noise streams of a run with noise seed ``seed``).

    Parameters
    ----------
    settings : SimulationSettings
        Rendered measurement; its ``front_end`` is measured.
    pose : numpy.ndarray
        (K, 3) axle poses, one per frame: x [m], z [m], phi [rad].
    seed : int
        The run's noise seed.
    scene : Scene, optional
        Default ``settings.scene()``.
    first_frame : int
        The run's frame number of ``pose[0]``: the frames before it are passed over
        (``RenderedMeasurement.skip_frames``; the detection path only).

    Returns
    -------
    dict
        As ``errors``: (K,) absolute errors per quantity.
    """
    source = measurement_source(settings, scene or settings.scene(), (seed,))
    if first_frame:
        source.skip_frames(first_frame)
    frames = tqdm(range(len(pose)), desc=settings.front_end)
    outputs = [source(pose[k][None], first_frame + k) for k in frames]
    measured = {
        name: np.array([getattr(o, name)[0] for o in outputs])
        for name in ("h13", "h33", "phi", "phi_t")
    }
    status = np.array([o.status[0] for o in outputs])
    return _errors_against_truth(settings, pose, measured, status, None)


DRIFT_SEEDS = (0, 1, 2, 3, 4)  # noise seeds of the drift table's loops
DRIFT_QUANTITIES = ("h13_px", "h33", "phi_deg")  # phi_t is held by both paths at the goal


def drift_outcome(
    duration_s: float = 100.0, tail_s: float = 10.0, seed: int = 0
) -> dict[str, float]:
    """The tracker against the detection path over the last ``tail_s`` of a tracked loop
    from the start of Fig. 4 (``extended``), on the same images (the window's poses rendered
    again with the run's noise streams).

    Parameters
    ----------
    duration_s, tail_s : float
        Loop length and the window compared [s].
    seed : int
        The run's noise seed.

    Returns
    -------
    dict
        ``<quantity>_track`` and ``<quantity>_detect`` for each of ``DRIFT_QUANTITIES``:
        medians over the window.
    """
    settings = SimulationSettings(
        controller=make_controller("extended"),
        measurement="rendered",
        duration_s=duration_s,
        seed=seed,
    )
    result = simulate(np.asarray(loops.FIG4_START), settings)
    first = len(result.pose) - int(round(tail_s / settings.period_s))
    detect = replace(settings, front_end="detect")
    compared = {
        "track": {name: value[first:] for name, value in errors(result).items()},
        "detect": errors_along(
            detect, result.pose[first:, 0], result.seeds[0], result.scene, first_frame=first
        ),
    }
    return {
        f"{name}_{path}": float(np.nanmedian(values[name]))
        for path, values in compared.items()
        for name in DRIFT_QUANTITIES
    }


# Open-loop approaches to the target, (first pose, last pose), x [m], z [m], phi [deg]: ahead,
# from the side, behind.  They close in as the loops do: 5 cm a frame, and near the end 3 % of
# what is left a frame, down to ``APPROACH_END`` of the way.
APPROACHES = (
    ((-1.2, -12.0, 4.0), (0.0, 0.0, 0.0)),
    ((0.8, -6.0, -6.0), (0.0, 0.0, 0.0)),
    ((0.3, 3.0, 2.0), (0.0, 0.0, 0.0)),
)
APPROACH_STEP_M, APPROACH_SHARE, APPROACH_END = 0.05, 0.03, 0.002
DISTANCE_BANDS_M = ((3.0, 13.0), (1.0, 3.0), (0.0, 1.0))
PARALLAX_FLOORS_PX = (0.0, 2.0, 4.0, 6.0, 8.0, 10.0)


def approach_poses(which: int = 0) -> np.ndarray:
    """The poses of ``APPROACHES[which]`` (their comment): each frame moves the lesser of
    ``APPROACH_STEP_M`` and ``APPROACH_SHARE`` of the distance left along the line.

    Parameters
    ----------
    which : int

    Returns
    -------
    numpy.ndarray
        (K, 3) x [m], z [m], phi [rad].
    """
    first, last = (np.array([e[0], e[1], np.radians(e[2])]) for e in APPROACHES[which])
    length = float(np.hypot(*(first - last)[:2]))
    left = [1.0]  # share of the line still ahead
    while left[-1] > APPROACH_END:
        left.append(left[-1] - min(APPROACH_STEP_M / length, APPROACH_SHARE * left[-1]))
    return last + np.array(left)[:, None] * (first - last)


def heading_sources_outcome() -> dict[str, dict[str, float]]:
    """The tracker's heading phi from each ``TrackerOptions.phi_from`` along one rendered
    approach (``APPROACHES[0]``, from 12 m to 2.4 cm short of the target, open loop, noise
    seed 0): the median |phi error| over every frame and in each distance band.

    Returns
    -------
    dict
        source -> {``all``: median [deg], ``<low>-<high> m``: median in that band [deg]}.
    """
    pose = approach_poses(0)
    distance = np.hypot(pose[:, 0], pose[:, 1])
    found = {}
    for source in ("column", "epipoles"):
        settings = SimulationSettings(
            measurement="rendered", tracker=TrackerOptions(phi_from=source)
        )
        error = errors_along(settings, pose)["phi_deg"]
        bands = {
            f"{low:g}-{high:g} m": float(np.median(error[(distance >= low) & (distance < high)]))
            for low, high in DISTANCE_BANDS_M
        }
        found[source] = {"all": float(np.median(error)), **bands}
    return found


def still_camera_outcome(duration_s: float = 60.0) -> dict[str, float]:
    """The tracker on a camera standing still at the start of Fig. 4: the errors of the
    first and the last frame, and their medians over the first and the last second.

    Parameters
    ----------
    duration_s : float
        [s]

    Returns
    -------
    dict
        ``<quantity>_first``, ``<quantity>_last``, ``<quantity>_first_1s``,
        ``<quantity>_last_1s``.
    """
    settings = SimulationSettings(controller=make_controller("extended"), measurement="rendered")
    frames = int(round(duration_s / settings.period_s)) + 1
    second = int(round(1.0 / settings.period_s))
    pose = np.repeat(np.asarray(loops.FIG4_START, dtype=float)[None], frames, 0)
    measured = errors_along(settings, pose)
    out: dict[str, float] = {}
    for name, value in measured.items():
        out[f"{name}_first"], out[f"{name}_last"] = float(value[0]), float(value[-1])
        out[f"{name}_first_1s"] = float(np.nanmedian(value[:second]))
        out[f"{name}_last_1s"] = float(np.nanmedian(value[-second:]))
    return out


def timed_loop_s(duration_s: float = 100.0) -> float:
    """Wall time of one tracked, rendered closed loop from the start of Fig. 4 (``extended``),
    rendering included, alone in its process [s].

    Parameters
    ----------
    duration_s : float
        Loop length [s] (100 s: 1000 frames).

    Returns
    -------
    float
        [s]
    """
    settings = SimulationSettings(
        controller=make_controller("extended"), measurement="rendered", duration_s=duration_s
    )
    began = time.perf_counter()
    simulate(np.asarray(loops.FIG4_START), settings)
    return time.perf_counter() - began


def _fault_table() -> None:
    print(
        "| fault | controller | states during | back to tracking after [s] | max abs v [m/s] | "
        "max abs omega [deg/s] | finite | final error [cm] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for kind in tqdm(FAULT_KINDS, desc="faults"):
        for controller in ("published", "extended"):
            o = fault_outcome(kind, controller, make_controller(controller).default_duration_s)
            states = ", ".join(f"{k} {v}" for k, v in o.states_during.items())
            print(
                f"| {kind} | {controller} | {states} | {o.recovered_after_s:.1f} | "
                f"{o.max_abs_v:.3f} | {o.max_abs_omega_deg:.1f} | {o.finite} | "
                f"{o.final_error_cm:.0f} |"
            )


def _paper_table() -> None:
    rows = [
        loop_outcome(start, controller, realtime)
        for start in tqdm(loops.starts_array(loops.PAPER_STARTS), desc="paper starts")
        for controller in ("published", "extended")
        for realtime in (False, True)
    ]
    print(
        "\n| start | controller | real time | error [cm] | error [deg] | cost median / p99 "
        "[ms] | dropped | re-detections: on the control path / in the background |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['start']} | {r['controller']} | {r['realtime']} | "
            f"{r['final_position_error_cm']:.2f} | {r['final_orientation_error_deg']:.3f} | "
            f"{r['cost_ms_median']:.1f} / {r['cost_ms_p99']:.0f} | {r['frames_dropped']} | "
            f"{r['redetections']} / {r['background_redetections']} |"
        )


def seeded_errors_cm(
    controller: str, start: np.ndarray, seeds: int, tracker: TrackerOptions
) -> np.ndarray:
    """Final position errors of one law's rendered loops from one start, one per noise seed.

    Parameters
    ----------
    controller : str
    start : numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    seeds : int
        Noise seeds 0 to seeds - 1, each its own run.
    tracker : TrackerOptions
        The tracker's options.

    Returns
    -------
    numpy.ndarray
        (seeds,) [cm].
    """
    chosen = make_controller(controller)
    settings = SimulationSettings(
        controller=chosen,
        measurement="rendered",
        duration_s=chosen.default_duration_s,
        tracker=tracker,
    )
    runs = [simulate(start, settings, seeds=(seed,)) for seed in range(seeds)]
    return np.array([run.final_position_error_m[0] * 100 for run in runs])


SEEDED_CASES = (  # (law, the tracker's options, as the table names them)
    ("extended", TrackerOptions(), "default"),
    ("published", TrackerOptions(), "default"),
    ("published", TrackerOptions(parallax_floor_px=0.0), "floor 0"),
    ("extended", TrackerOptions(adopt_after_s=0.0), "control path"),
    ("published", TrackerOptions(adopt_after_s=0.0), "control path"),
)


def _seeds_table(seeds: int = 7) -> None:
    print(
        f"\n| law | tracker | start | final errors, seeds 0-{seeds - 1} [cm] | median |"
        "\n|---|---|---|---|---|"
    )
    for controller, tracker, name in tqdm(SEEDED_CASES, desc="laws and trackers"):
        everything = []
        for start in loops.starts_array(loops.PAPER_STARTS):
            found = seeded_errors_cm(controller, start, seeds, tracker)
            everything.append(found)
            listed = " ".join(f"{e:.2f}" for e in found)
            place = f"({start[0]:g}, {start[1]:g}, {np.degrees(start[2]):.0f} deg)"
            print(f"| {controller} | {name} | {place} | {listed} | {np.median(found):.2f} |")
        pooled = np.concatenate(everything)
        print(f"| {controller} | {name} | all | max {pooled.max():.2f} | {np.median(pooled):.2f} |")


def _random_line() -> None:
    random_rows = [
        loop_outcome(start, "extended", False) for start in tqdm(random_starts(), desc="random")
    ]
    converged = sum(r["converged"] for r in random_rows)
    failed = [r["start"] for r in random_rows if not r["converged"]]
    print(
        f"\n`extended` from {len(random_rows)} random in-view starts (rng 7): {converged} "
        f"converged (10 cm, 1 deg); not: {', '.join(failed) or 'none'}"
    )


def _drift_lines() -> None:
    print(f"\nA 100 s tracked loop (1000 frames), rendering included: {timed_loop_s():.1f} s")
    print("\nLast 10 s of a 100 s loop, medians: tracker / detection on the same images = ratio")
    print("\n| seed | " + " | ".join(DRIFT_QUANTITIES) + " |")
    print("|---|" + "---|" * len(DRIFT_QUANTITIES))
    ratios = []
    for seed in DRIFT_SEEDS:
        drift = drift_outcome(seed=seed)
        cells = [(drift[f"{name}_track"], drift[f"{name}_detect"]) for name in DRIFT_QUANTITIES]
        ratios.append([track / detect for track, detect in cells])
        shown = [f"{t:.3g} / {d:.3g} = {t / d:.2f}" for t, d in cells]
        print(f"| {seed} | " + " | ".join(shown) + " |")
    median = np.median(ratios, axis=0)
    print("| median ratio | " + " | ".join(f"{r:.2f}" for r in median) + " |")
    still = still_camera_outcome()
    print("\n| camera still 60 s | first frame | last frame | first 1 s | last 1 s |")
    print("|---|---|---|---|---|")
    for name in ("h13_px", "h33", "phi_deg", "phi_t_deg"):
        values = [still[f"{name}_{part}"] for part in ("first", "last", "first_1s", "last_1s")]
        print(f"| {name} | " + " | ".join(f"{v:.3g}" for v in values) + " |")


def parallax_floor_outcome(
    floors: tuple[float, ...] = PARALLAX_FLOORS_PX, near_m: float = 2.0
) -> list[dict[str, float]]:
    """The tracker's phi_t on the three ``APPROACHES`` (open loop, noise seed 0) with each
    ``TrackerOptions.parallax_floor_px``: on how many frames it is measured, and its error
    there, over every frame and within ``near_m`` of the target.

    Parameters
    ----------
    floors : tuple of float
        [px].
    near_m : float
        [m].

    Returns
    -------
    list of dict
        Per floor: ``floor_px``, ``measured`` (frames), ``p90_deg``, ``near_measured``,
        ``near_median_deg``, ``near_p90_deg``.
    """
    poses = [approach_poses(which) for which in range(len(APPROACHES))]
    near = np.concatenate([np.hypot(p[:, 0], p[:, 1]) < near_m for p in poses])
    rows = []
    for floor in tqdm(floors, desc="parallax floors"):
        settings = SimulationSettings(
            measurement="rendered", tracker=TrackerOptions(parallax_floor_px=floor)
        )
        error = np.concatenate([errors_along(settings, pose)["phi_t_deg"] for pose in poses])
        measured = np.isfinite(error)
        close = error[measured & near]
        rows.append(
            {
                "floor_px": floor,
                "measured": int(measured.sum()),
                "p90_deg": float(np.percentile(error[measured], 90)),
                "near_measured": len(close),
                "near_median_deg": float(np.median(close)) if len(close) else np.nan,
                "near_p90_deg": float(np.percentile(close, 90)) if len(close) else np.nan,
            }
        )
    return rows


def _parallax_table() -> None:
    rows = parallax_floor_outcome()
    print(
        "\n| parallax floor [px] | frames with phi_t | p90 [deg] | within 2 m: frames | "
        "median [deg] | p90 [deg] |\n|---|---|---|---|---|---|"
    )
    for r in rows:
        print(
            f"| {r['floor_px']:g} | {r['measured']} | {r['p90_deg']:.2f} | "
            f"{r['near_measured']} | {r['near_median_deg']:.2f} | {r['near_p90_deg']:.2f} |"
        )


def _heading_table() -> None:
    found = heading_sources_outcome()
    bands = list(found["column"])
    print("\n| phi from | " + " | ".join(f"median \\|error\\| [deg], {b}" for b in bands) + " |")
    print("|---|" + "---|" * len(bands))
    for source, medians in found.items():
        print(f"| {source} | " + " | ".join(f"{medians[b]:.4f}" for b in bands) + " |")


def main(argv: list[str] | None = None) -> None:
    """Print the tables (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The command line (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m homovis.experiments.tracking")
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--faults", action="store_true", help="only the fault table")
    only.add_argument(
        "--drift", action="store_true", help="only the wall time, drift and still-camera tables"
    )
    only.add_argument("--random", action="store_true", help="only the thirty random starts")
    only.add_argument(
        "--paper", action="store_true", help="only the paper's four starts, both timing modes"
    )
    only.add_argument(
        "--seeds",
        action="store_true",
        help="only (not in the default run) the paper's starts with noise seeds 0-6: both "
        "laws with the default tracker and on the control path, the paper's law without the "
        "parallax floor",
    )
    only.add_argument(
        "--phi-from",
        action="store_true",
        help="only the heading from H's first column against the epipoles along an approach",
    )
    only.add_argument(
        "--parallax",
        action="store_true",
        help="only phi_t along three approaches with each parallax floor",
    )
    arguments = parser.parse_args(argv)
    if arguments.parallax:
        _parallax_table()
        return
    if arguments.phi_from:
        _heading_table()
        return
    if arguments.seeds:
        _seeds_table()
        return
    everything = not (arguments.faults or arguments.drift or arguments.random or arguments.paper)
    if everything or arguments.faults:
        _fault_table()
    if everything or arguments.paper:
        _paper_table()
    if everything or arguments.random:
        _random_line()
    if everything or arguments.drift:
        _drift_lines()


if __name__ == "__main__":
    main()

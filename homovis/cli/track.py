"""``homovis track TARGET_IMAGE SOURCE``: the front end and a controller on an image sequence.

Every frame of the source (``homovis.images.sources``: a folder, a video, a camera device,
a ROS 2 bag) is measured against the target image, by the tracking front end
(``homovis.images.tracking.PlaneTracker``) or with ``--front-end detect`` by the detection
pipeline on every frame, and the chosen controller computes the command it would send, as
the simulated loop does (``homovis.sim.simulation.ControlStep``: the trajectories start at
the first valid frame; a frame without a usable H keeps the last values).  Each frame's
record is the ``measure --json`` record plus ``frame``, ``stamp_s``, the tracker's state and
the command (``v_m_s``, ``omega_deg_s``, ``command_status``), written as JSON lines or CSV,
and with ``--record`` as an MCAP recording (``homovis.recording``).

A homovis recording (``homovis simulate --record run.mcap``) can be both TARGET and SOURCE:
its target image, its camera (``/camera/camera_info``) and its seed are then read from it,
and ``homovis track run.mcap run.mcap`` measures the recorded images as the run did.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path
from typing import TextIO

import numpy as np
from tqdm.auto import tqdm

from homovis.cli.boundary import (
    VALIDATE_HELP,
    checked_output_file,
    exit_codes_epilog,
)
from homovis.cli.camera_options import add_camera_options, camera_of, strict
from homovis.cli.measure import exit_code
from homovis.controllers.registry import controller_names, make_controller
from homovis.core.validation import InputError, require_in_range
from homovis.generated.statuses import Status
from homovis.images.pair import PairMeasurement, checked_options, detect, measure_images
from homovis.images.sources import (
    FPS_BOUND,
    FrameSource,
    bag_lens,
    is_bag,
    open_frames,
    read_image,
)
from homovis.images.tracking import PlaneTracker, TrackerOptions
from homovis.recording.replay import recorded_run, recorded_target
from homovis.recording.topics import frame_measurement
from homovis.sim.frame_outputs import PairOutputs, initial_outputs
from homovis.sim.observer import OBSERVERS
from homovis.sim.rendered_source import epipole_draws, epipole_generator
from homovis.sim.simulation import BOUNDS, ControlStep, SimulationSettings

OUTPUT_FORMATS = ("jsonl", "csv")
DEFAULT_SEED = 0  # the epipole fits' seed when neither --seed nor a recording gives one


def add_parser(commands) -> None:
    """Add ``homovis track`` to the subcommands.

    Parameters
    ----------
    commands : argparse subparsers
    """
    parser = commands.add_parser(
        "track",
        help="measure an image sequence against a target image and compute the commands",
        description="The front end and a controller on a folder of images, a video file, a "
        "camera device or a ROS 2 bag, frame by frame (homovis.cli.track).",
        epilog=exit_codes_epilog("track"),
    )
    parser.add_argument(
        "target",
        type=Path,
        metavar="TARGET_IMAGE",
        help="the target image, or a homovis recording (its /homovis/target_image)",
    )
    parser.add_argument(
        "source",
        metavar="SOURCE",
        help="a folder of images (sorted by name), a video file, a camera device index, a "
        "ROS 2 bag (a folder with metadata.yaml; SQLite or MCAP storage) or an MCAP file; a "
        "bag's camera_info beside the image topic is its camera unless one is given",
    )
    add_camera_options(parser)
    parser.add_argument(
        "--controller", choices=controller_names(), default="extended", help="(extended)"
    )
    parser.add_argument(
        "--fps",
        type=float,
        help=f"frames per second of a folder (or a video without its own), in "
        f"[{FPS_BOUND[0]:g}, {FPS_BOUND[1]:g}] (default 10); the controller's period is 1/fps",
    )
    parser.add_argument(
        "--topic",
        help="a ROS 2 bag's sensor_msgs/Image or CompressedImage topic (default: its only one)",
    )
    parser.add_argument("--front-end", choices=("track", "detect"), default="track", help="(track)")
    low, high = TrackerOptions.BOUNDS["adopt_after_s"]
    parser.add_argument(
        "--adopt-after",
        type=float,
        metavar="S",
        help=f"the tracker adopts a re-detection it runs in the background this long after "
        f"the frame it detects [s], in [{low:g}, {high:g}]; above the detection's cost no "
        f"frame waits for it; 0: on the control path (default "
        f"{TrackerOptions().adopt_after_s:g})",
    )
    parser.add_argument(
        "--observer",
        choices=OBSERVERS,
        default="none",
        help="what the controller acts on: each frame's measurement (none) or the extended "
        "Kalman filter's estimate (ekf; ekf-depth: in the controller's n_z / d units), "
        "predicted with the commands the loop computes",
    )
    parser.add_argument(
        "--out", type=Path, metavar="FILE", help="every frame's record: .jsonl or .csv"
    )
    low, high = BOUNDS["seed"]
    parser.add_argument(
        "--seed",
        type=int,
        help=f"seed of the epipole fits' hypotheses, in [{low:g}, {high:g}] (default: a "
        f"recording's own, else {DEFAULT_SEED})",
    )
    parser.add_argument(
        "--record",
        type=Path,
        metavar="FILE",
        help="also write the run as MCAP (.mcap): images, camera_info, /cmd_vel, the "
        "measurements (needs homovis[ros])",
    )
    parser.add_argument("--validate", action="store_true", help=VALIDATE_HELP)


def run(arguments: argparse.Namespace) -> dict:
    """``homovis track``: every frame measured and its command computed (module docstring).

    Parameters
    ----------
    arguments : argparse.Namespace

    Returns
    -------
    dict
        The last frame's record (empty with ``--validate``).
    """
    checked_output_file("--out", arguments.out, OUTPUT_FORMATS)
    checked_output_file("--record", arguments.record, ("mcap",))
    if arguments.record is not None:
        import homovis.recording.mcap_recording  # noqa: F401 - says what to install if missing
    if arguments.seed is not None:
        require_in_range("--seed", arguments.seed, *BOUNDS["seed"])
    if arguments.adopt_after is not None:
        require_in_range(
            "--adopt-after", arguments.adopt_after, *TrackerOptions.BOUNDS["adopt_after_s"]
        )
    source = open_frames(arguments.source, arguments.fps, arguments.topic)
    camera = camera_of(arguments, bag_lens(source))
    target = camera.ideal(_target_image(arguments.target))
    if (target.shape[1], target.shape[0]) != source.size:
        raise InputError(
            f"the target image is {target.shape[1]} x {target.shape[0]} px, the sequence "
            f"{source.size[0]} x {source.size[1]} px"
        )
    checked_options(target.shape, camera.alpha_x, camera.principal_point, 0.75)
    settings = SimulationSettings(
        controller=make_controller(arguments.controller),
        period_s=1.0 / source.fps,
        observer=arguments.observer,
    )
    _refuse_oracles(settings)
    if arguments.validate:
        print(f"valid: {source.kind} {source.location}, {source.size[0]} x {source.size[1]} px")
        return {}
    return _tracked(arguments, camera, source, target, settings)


def _tracker_options(arguments: argparse.Namespace) -> TrackerOptions:
    """The tracker's options: the defaults, ``--adopt-after`` if given."""
    if arguments.adopt_after is None:
        return TrackerOptions()
    return TrackerOptions(adopt_after_s=arguments.adopt_after)


def _target_image(path: Path):
    """The target image: an image file, or a recording's own."""
    return recorded_target(path) if is_bag(path) else read_image(path)


def _seed(arguments: argparse.Namespace) -> int:
    """--seed, else the seed of a recording given as the source, else ``DEFAULT_SEED``."""
    if arguments.seed is not None:
        return arguments.seed
    run = recorded_run(arguments.source)
    return DEFAULT_SEED if run is None else int(run["seed"])


def _refuse_oracles(settings: SimulationSettings) -> None:
    """A controller that needs the true pose (an oracle) cannot run on recorded images."""
    probe = ControlStep(settings, 1, settings.period_s)
    try:
        probe(initial_outputs(1), 0, None)
    except InputError as error:
        raise InputError(f"--controller {settings.controller.name}: {error}") from None


def _tracked(arguments, camera, source: FrameSource, target, settings) -> dict:
    """The loop over the frames; writes the records and prints the achieved rate."""
    features = detect(target)
    tracker = PlaneTracker(
        features,
        camera.alpha_x,
        camera.principal_point,
        _tracker_options(arguments),
        period_s=settings.period_s,
    )
    control = ControlStep(settings, 1, settings.period_s)
    outputs = PairOutputs(1)
    writer = _Writer(arguments.out)
    seed = _seed(arguments)
    draws = epipole_draws(seed)
    recording = _recording(arguments, camera, source, target, seed)
    record: dict = {}
    costs = []
    began = time.perf_counter()
    frames = tqdm(source.frames(), total=source.count, desc="homovis track", unit="frame")
    for index, (stamp, image) in enumerate(frames):
        rng = epipole_generator(draws.next()[0])
        started = time.perf_counter()
        ideal = camera.ideal(image)
        measured, tracking = _measured(arguments.front_end, tracker, features, camera, ideal, rng)
        costs.append(time.perf_counter() - started)
        seen = outputs.update([measured], [len(features.points)])
        command, (v, omega, status, desired, _) = control(seen, index, None)
        record = {
            "frame": index,
            "stamp_s": stamp,
            **measured.record(),
            **camera.record(),
            **tracking,
            "v_m_s": float(v[0]),
            "omega_deg_s": float(np.degrees(omega[0])),
            "command_status": Status(int(status[0])).name.lower(),
            **_observer_record(command.diagnostics),
        }
        writer.write(record)
        if recording is not None:
            _record_frame(recording, stamp, ideal, seen, (v, omega, status), desired)
    writer.close()
    if recording is not None:
        recording.close()
    elapsed = time.perf_counter() - began
    count = len(costs)
    if count == 0:
        raise InputError(f"no frame could be decoded from {source.location}")
    print(
        f"{count} frames in {elapsed:.1f} s: {count / elapsed:.1f} frames/s; front end median "
        f"{np.median(costs) * 1e3:.1f} ms a frame; last frame: status {record['status']}, "
        f"v = {record['v_m_s']:.3f} m/s, omega = {record['omega_deg_s']:.2f} deg/s"
    )
    return record


def _observer_record(diagnostics: dict) -> dict:
    """The filter's estimate of n_z / d [1/m], its NIS and whether it gated the frame out
    (nothing without ``--observer ekf``)."""
    if "observer_nis" not in diagnostics:
        return {}
    return {
        "observer_c_s_per_m": float(diagnostics["observer_c_s"][0]),
        "observer_nis": float(diagnostics["observer_nis"][0]),
        "observer_gated": bool(diagnostics["observer_gated"][0]),
    }


def _recording(arguments, camera, source: FrameSource, target, seed: int):
    """The MCAP recording of ``--record`` with its target image written (None without)."""
    if arguments.record is None:
        return None
    from homovis.recording.mcap_recording import Recording
    from homovis.recording.messages import square_pixel_K

    K = square_pixel_K(camera.alpha_x, source.size, camera.principal_point)  # noqa: N806
    run = {"kind": "homovis track", "source": source.location, "seed": seed}
    recording = Recording(arguments.record, run, K, source.size, None)
    recording.target(target)
    return recording


def _record_frame(recording, stamp: float, image, seen, applied: tuple, desired: tuple) -> None:
    """One frame of ``--record``: the ideal image, the command, the measurement."""
    v, omega, status = applied
    measured = frame_measurement(seen, desired, status)
    recording.frame(stamp, (float(v[0]), float(omega[0])), measured, pixels=image)


def _measured(
    front_end: str, tracker, features, camera, ideal, rng
) -> tuple[PairMeasurement, dict]:
    """One frame (as the ideal camera took it) through the chosen front end, and the tracker's
    record of it (``TrackRecord.record``; only ``track_state`` with ``--front-end detect``)."""
    if front_end == "detect":
        found = measure_images(features, ideal, camera.alpha_x, camera.principal_point, rng=rng)
        return found, {"track_state": "detected"}
    tracked = tracker.measure(ideal, rng)
    return tracked.measurement, tracked.track.record()


class _Writer:
    """Records to a JSON-lines or CSV file (None: nowhere); CSV flattens H and the epipoles."""

    def __init__(self, path: Path | None) -> None:
        self.path = path
        self._handle: TextIO | None = None if path is None else path.open("w", newline="")
        self._csv: csv.DictWriter | None = None

    def write(self, record: dict) -> None:
        if self._handle is None:
            return
        if self.path is not None and self.path.suffix.lower() == ".csv":
            row = _flat(strict(record))
            if self._csv is None:
                self._csv = csv.DictWriter(self._handle, fieldnames=list(row))
                self._csv.writeheader()
            self._csv.writerow(row)
        else:
            self._handle.write(json.dumps(strict(record), allow_nan=False) + "\n")

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()


def _flat(record: dict, prefix: str = "") -> dict:
    """A record as one CSV row: H as H11..H33, other lists as numbered columns, nested
    records as prefixed columns, missing epipoles as three empty columns."""
    row: dict = {}
    for key, value in record.items():
        name = prefix + key
        if key == "H":
            row.update({f"H{i + 1}{j + 1}": value[i][j] for i in range(3) for j in range(3)})
        elif isinstance(value, dict):
            row.update(_flat(value, f"{name}_"))
        elif key.startswith("epipole") and value is None:
            row.update({f"{name}_{i}": None for i in range(3)})
        elif isinstance(value, list):
            row.update({f"{name}_{i}": item for i, item in enumerate(value)})
        else:
            row[name] = value
    return row


def track_exit_code(record: dict) -> int:
    """The exit code of ``homovis track`` for its last frame's record: ``measure``'s codes
    (``EXIT_CODES["track"]`` lists the same numbers, said of the last frame).

    Parameters
    ----------
    record : dict
        The last frame's record (empty with ``--validate``).

    Returns
    -------
    int
    """
    return exit_code(record)

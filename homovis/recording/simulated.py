"""``homovis simulate --record run.mcap``: one simulated run written as it runs.

The recording holds the run's description (start, seed, settings: enough to run it again),
and per frame the command, the true pose, the measured H and values, the status, and on
rendered images the camera image and the target image, so that ``homovis track run.mcap
run.mcap`` replays the front end on the recorded images (``homovis.recording.replay``).
"""

from __future__ import annotations

import json
from importlib.metadata import version
from pathlib import Path

import numpy as np

from homovis.recording.mcap_recording import Recording
from homovis.recording.messages import square_pixel_K
from homovis.recording.topics import frame_measurement
from homovis.sim.samples import FrameSample
from homovis.sim.settings_io import settings_json
from homovis.sim.simulation import SimulationResult, SimulationSettings, simulate

RECORDED_KIND = "homovis simulate"


def told_K(settings: SimulationSettings) -> np.ndarray:  # noqa: N802
    """The camera the front end is told, as ``CameraInfo`` gives it: the controller's
    alpha_x, square pixels, the principal point at the image centre, or the lens's with one
    (the recorded images are then the rectified ones; OpenCV's convention).

    Parameters
    ----------
    settings : SimulationSettings

    Returns
    -------
    numpy.ndarray
        (3, 3) [px].
    """
    camera, lens = settings.camera, settings.lens
    principal_point = None if lens is None else lens.principal_point
    return square_pixel_K(
        settings.controller.alpha_x, (camera.width, camera.height), principal_point
    )


def run_description(start: np.ndarray, settings: SimulationSettings) -> dict:
    """What ``/homovis/run`` says of a simulated run.

    Parameters
    ----------
    start : numpy.ndarray
        (3,) the start pose, x [m], z [m], phi [rad].
    settings : SimulationSettings

    Returns
    -------
    dict
        ``kind``, ``homovis`` (the version), ``start`` [m, m, rad], ``seed`` and ``settings``
        (``settings_json``'s record, which ``homovis.sim.settings_io`` reads back).
    """
    return {
        "kind": RECORDED_KIND,
        "homovis": version("homovis"),
        "start": [float(value) for value in start],
        "seed": settings.seed,
        "settings": json.loads(settings_json(settings)),
    }


def record_simulation(path: Path, start: np.ndarray, settings: SimulationSettings):
    """Simulate one run and record it (module docstring).

    Parameters
    ----------
    path : pathlib.Path
        The ``.mcap`` file.
    start : numpy.ndarray
        (3,) or (1, 3) the start pose, x [m], z [m], phi [rad].
    settings : SimulationSettings

    Returns
    -------
    SimulationResult
    """
    start = np.asarray(start, float).reshape(3)
    camera = settings.camera
    size = (camera.width, camera.height)
    description = run_description(start, settings)
    with Recording(path, description, told_K(settings), size, settings.camera_offset) as record:
        result: SimulationResult = simulate(
            start, settings, on_frame=lambda sample: _write(record, sample)
        )
    return result


def _write(record: Recording, sample: FrameSample) -> None:
    """One frame of run 0; a real-time frame whose front end was busy has no measurement."""
    if sample.target_images is not None:
        record.target(sample.target_images[0])
    command = (float(sample.v[0]), float(sample.omega[0]))
    pixels = None if sample.images is None else sample.images[0]
    seen = sample.outputs
    if seen is None:
        record.frame(sample.t_s, command, None, pixels=pixels, pose=sample.pose[0])
        return
    measured = frame_measurement(seen, (sample.h13_d, sample.h33_d), sample.status)
    record.frame(sample.t_s, command, measured, pixels=pixels, pose=sample.pose[0])

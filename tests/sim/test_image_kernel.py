"""The compiled image frame (homovis.sim.image_kernel) against the NumPy reference
(``ImageMeasurement(compiled=False)``): every output of every frame equal, to the bit, on
recorded poses that reach every status of the source."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from homovis.core.compiled import THREADED_FROM_RUNS
from homovis.experiments.closed_loop import FIG4_START
from homovis.generated.statuses import Status
from homovis.sim.simulation import SimulationSettings, measurement_source, simulate

# Fig. 4's start, one nearer, one before the target (phi_t held: little parallax), one that
# turns the scene out of view (too few points) and one beside it
STARTS = np.array(
    [
        FIG4_START,
        [-3.0, -8.0, 0.3],
        [0.0, -1.0, 0.0],
        [8.0, -4.0, math.radians(60)],
        [-4.0, -2.0, math.radians(-30)],
    ]
)
FAULTY = {"outlier_fraction": 0.01, "bad_frames": (40, 41, 42)}  # wrong matches; all wrong
CASES = {
    "dlt, noise, wrong matches": {"sigma_px": 0.5, **FAULTY},
    "planar DLT, noise, offset camera": {
        "sigma_px": 0.5,
        "camera_offset": (0.3, -0.05),
        "estimator": "planar",
    },
    "dlt, exact pixels": {"sigma_px": 0.0},
}
# a batch large enough to be split among threads (homovis.core.compiled.over_runs)
THREADED_STARTS = np.vstack([STARTS, STARTS + [0.5, 0.5, 0.05]])
assert len(THREADED_STARTS) >= THREADED_FROM_RUNS


def _replayed(settings: SimulationSettings, starts: np.ndarray = STARTS) -> tuple[list, list]:
    """The outputs of both paths on the poses of one closed loop."""
    result = simulate(starts, settings)
    sources = [measurement_source(settings, result.scene, result.seeds) for _ in range(2)]
    sources[1].compiled = False
    frames = [[], []]
    for k, pose in enumerate(result.pose):
        for source, outputs in zip(sources, frames, strict=True):
            outputs.append(source(pose, k))
    assert sources[0].compiled  # the default, and what the simulation ran
    return frames[0], frames[1]


@pytest.mark.parametrize("threaded", [False, True], ids=["one call", "threads"])
@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_the_compiled_image_frame_equals_the_reference(case, threaded):
    settings = replace(SimulationSettings(measurement="image", duration_s=20.0), **CASES[case])
    compiled, reference = _replayed(settings, THREADED_STARTS if threaded else STARTS)
    for k, (fast, slow) in enumerate(zip(compiled, reference, strict=True)):
        for field in fields(slow):
            a, b = getattr(fast, field.name), getattr(slow, field.name)
            assert (a is None) == (b is None), (k, field.name)
            if b is not None:
                np.testing.assert_array_equal(a, b, err_msg=f"frame {k}: {field.name}")
    statuses = {int(s) for frame in reference for s in frame.status}
    expected = {Status.OK, Status.TOO_FEW_POINTS}
    if settings.sigma_px > 0:
        expected.add(Status.PHI_T_HELD)
    if settings.outlier_fraction > 0:
        expected.add(Status.BAD_HOMOGRAPHY)
    assert expected <= statuses, statuses


def test_the_robust_estimator_stays_on_the_reference_path():
    settings = SimulationSettings(measurement="image", sigma_px=0.5, estimator="robust")
    result = simulate(STARTS[:1], replace(settings, duration_s=0.5))
    assert not measurement_source(settings, result.scene, result.seeds).compiled

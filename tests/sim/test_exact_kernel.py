"""The compiled exact frame (homovis.sim.exact_kernel) against the NumPy reference
(``ExactMeasurement(compiled=False)``, homovis.model.truth): every output equal to 1e-12
relative, NaN where the reference has NaN, on poses over the field of work, at the target,
beside it (z = 0) and so near it that the epipoles' norm underflows; a general K and a tilted
plane; and on the poses of closed loops with and without a camera offset."""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from homovis.model.camera import Camera
from homovis.model.scene import Plane
from homovis.sim.simulation import SimulationSettings, measurement_source, simulate
from homovis.sim.sources import ExactMeasurement

RELATIVE = 1e-12
TILTED = tuple(np.array([0.2, -0.1, -0.97]) / np.linalg.norm([0.2, -0.1, -0.97]))


def _assert_same(compiled, reference, where: str) -> None:
    for field in fields(reference):
        a, b = getattr(compiled, field.name), getattr(reference, field.name)
        assert (a is None) == (b is None), (where, field.name)
        if b is None:
            continue
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=f"{where}: {field.name}")
        scale = np.maximum(1.0, np.abs(np.nan_to_num(b)))
        error = np.abs(np.nan_to_num(a) - np.nan_to_num(b)) / scale
        assert error.max() <= RELATIVE, (where, field.name, error.max())


def _poses() -> np.ndarray:
    rng = np.random.default_rng(3)
    field_of_work = np.column_stack(
        [rng.uniform(-10, 10, 500), rng.uniform(-25, 25, 500), rng.uniform(-math.pi, math.pi, 500)]
    )
    special = [[0.0, 0.0, 0.0], [1.5, 0.0, 0.2], [-2.0, 0.0, -1.0], [1e-200, -1e-200, 0.1]]
    return np.vstack([special, field_of_work])


@pytest.mark.parametrize(
    "camera, plane",
    [
        (Camera.from_focal_length(), Plane()),
        (Camera(610.0, 590.0, x0=12.0, y0=-7.0, skew=0.8), Plane(TILTED, 9.0)),
    ],
    ids=["default", "general K, tilted plane"],
)
def test_the_compiled_exact_frame_equals_the_reference(camera, plane):
    poses = _poses()
    compiled = ExactMeasurement(camera, plane)(poses)
    reference = ExactMeasurement(camera, plane, compiled=False)(poses)
    _assert_same(compiled, reference, "poses")
    assert np.isnan(reference.epipole_target[[0, 3]]).all()  # the special cases were reached
    assert np.isclose(abs(reference.phi_t[1]), math.pi / 2)


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.3, -0.05)], ids=["on the axle", "offset"])
def test_the_compiled_exact_frame_replays_closed_loops(offset):
    settings = SimulationSettings(measurement="exact", duration_s=30.0, camera_offset=offset)
    starts = np.array([[-5.0, -15.0, 0.1], [4.0, -8.0, -0.3], [-2.0, 6.0, 0.2]])
    result = simulate(starts, settings)
    source = measurement_source(settings, result.scene, result.seeds)
    assert source.compiled  # the default, and what the simulation ran
    reference = _on_numpy(source)
    for k, pose in enumerate(result.pose):
        _assert_same(source(pose, k), reference(pose, k), f"frame {k}")


def _on_numpy(source: ExactMeasurement) -> ExactMeasurement:
    """The same source on its NumPy path."""
    return ExactMeasurement(source.camera, source.plane, source.camera_offset, compiled=False)


def test_a_single_pose_keeps_its_shape():
    source = ExactMeasurement(Camera.from_focal_length(), Plane())
    outputs = source(np.array([-5.0, -15.0, 0.1]))
    assert outputs.H.shape == (3, 3) and outputs.epipole_current.shape == (3,)
    assert outputs.phi_t.shape == () and outputs.h13.shape == ()

"""The essential-matrix motion (``homovis.vision.essential``) on synthetic scenes without a
plane: points spread in depth, seen from the target and from a pose (x, z, phi)."""

from __future__ import annotations

import numpy as np
import pytest

from homovis.model.truth import target_bearing
from homovis.vision.essential import MIN_INLIERS, essential_motion

ALPHA_PX = 800.0


def _views(pose, count=200, noise_px=0.0, seed=0):
    """Centred pixels of random points 4-30 m ahead in the target and in the current view."""
    rng = np.random.default_rng(seed)
    points = np.column_stack(
        [rng.uniform(-8, 8, count), rng.uniform(-3, 3, count), rng.uniform(4, 30, count)]
    )
    x, z, phi = pose
    c, s = np.cos(phi), np.sin(phi)
    rx, ry, rz = points[:, 0] - x, points[:, 1], points[:, 2] - z
    seen = np.column_stack([c * rx + s * rz, ry, -s * rx + c * rz])  # R(phi) (X - c), eq. (1)
    target = ALPHA_PX * points[:, :2] / points[:, 2:]
    current = ALPHA_PX * seen[:, :2] / seen[:, 2:]
    return (
        target + noise_px * rng.standard_normal(target.shape),
        current + noise_px * rng.standard_normal(current.shape),
    )


@pytest.mark.parametrize("pose", [(-2.0, -12.0, 0.1), (1.5, -9.0, -0.15), (3.0, -1.0, 0.4)])
def test_the_motion_of_a_scene_without_a_plane_is_recovered(pose):
    exact = essential_motion(*_views(pose), ALPHA_PX)
    assert exact is not None and exact.inliers.all()
    assert abs(exact.phi - pose[2]) < 1e-6
    assert abs(exact.phi_t - target_bearing(np.array(pose))) < 1e-6
    noisy = essential_motion(*_views(pose, noise_px=0.5), ALPHA_PX)
    assert noisy is not None
    # 0.5 px of noise: at most 0.036 deg and 0.061 deg over these poses (2026-12-18)
    assert np.degrees(abs(noisy.phi - pose[2])) < 0.07
    assert np.degrees(abs(noisy.phi_t - target_bearing(np.array(pose)))) < 0.12


def test_the_epipoles_are_the_other_cameras_centre():
    pose = (-2.0, -12.0, 0.1)
    found = essential_motion(*_views(pose), ALPHA_PX)
    centre = np.array([pose[0], 0.0, pose[1]])  # the current camera in the target frame
    expected = np.array([ALPHA_PX * centre[0], 0.0, centre[2]])
    assert abs(abs(found.epipole_target @ expected / np.linalg.norm(expected)) - 1) < 1e-9


def test_too_few_pairs_give_no_motion():
    target, current = _views((-2.0, -12.0, 0.1), count=MIN_INLIERS - 1)
    assert essential_motion(target, current, ALPHA_PX) is None

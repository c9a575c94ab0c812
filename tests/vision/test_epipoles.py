"""Epipoles from plane parallax (Appendix A): exact on noise-free matches, robust to wrong
matches, and refusing what it cannot use."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from homovis.core.validation import InputError
from homovis.model.camera import Camera
from homovis.model.scene import make_scene
from homovis.model.truth import epipoles_of_pose, homography_of_pose
from homovis.model.views import take_view, target_view
from homovis.vision.epipoles import estimate_epipoles

CAMERA = Camera.from_focal_length()
SCENE = make_scene(CAMERA, seed=0)
POSES = np.array([[-5.0, -15.0, np.radians(5.0)], [10.0, -20.0, np.radians(15.0)]])


def _aligned(estimated: np.ndarray, true: np.ndarray) -> np.ndarray:
    """|sin| of the angle between unit homogeneous vectors (the sign is arbitrary)."""
    return np.linalg.norm(np.cross(estimated, true), axis=-1)


def _offplane_matches(poses: np.ndarray, sigma_px: float = 0.0, seed: int = 0):
    rng = np.random.default_rng(seed)
    target = target_view(CAMERA, SCENE, sigma_px, rng)
    current = take_view(CAMERA, SCENE, poses, sigma_px, rng)
    mask = target.offplane_visible & current.offplane_visible
    target_px = np.broadcast_to(target.offplane_px, current.offplane_px.shape)
    # estimate_epipoles wants finite pixels everywhere: points out of view are masked out
    return np.nan_to_num(target_px), np.nan_to_num(current.offplane_px), mask


def test_noise_free_parallax_gives_the_true_epipoles():
    H = homography_of_pose(POSES, CAMERA, SCENE.plane)
    target_px, current_px, mask = _offplane_matches(POSES)
    found = estimate_epipoles(H, target_px, current_px, mask)
    true_current, true_target = epipoles_of_pose(POSES, CAMERA)
    assert _aligned(found.current, true_current).max() < 1e-9
    assert _aligned(found.target, true_target).max() < 1e-9
    assert (found.parallax_px > 1.0).all()  # these poses are metres from the target


def test_wrong_matches_are_left_out_of_the_intersection():
    H = homography_of_pose(POSES, CAMERA, SCENE.plane)
    target_px, current_px, mask = _offplane_matches(POSES)
    true_current, _ = epipoles_of_pose(POSES, CAMERA)
    # 8 of the off-plane matches move 30 px across their epipolar lines (a shift along its
    # line would leave a match consistent with the epipole: no test could reject it)
    epipole_px = true_current[:, None, :2] / true_current[:, None, 2:]
    along = current_px - epipole_px
    across = np.stack([-along[..., 1], along[..., 0]], -1)
    across /= np.linalg.norm(across, axis=-1, keepdims=True)
    wrong = np.zeros(mask.shape, bool)
    wrong[:, :8] = True
    current_px = np.where(wrong[..., None], current_px + 30.0 * across, current_px)
    found = estimate_epipoles(H, target_px, current_px, mask)
    assert _aligned(found.current, true_current).max() < 1e-6
    assert not (found.inliers & wrong).any()


def test_fewer_than_two_valid_matches_is_an_input_error():
    H = homography_of_pose(POSES[:1], CAMERA, SCENE.plane)
    target_px, current_px, mask = _offplane_matches(POSES[:1])
    mask = np.zeros_like(mask)
    mask[0, 0] = True
    with pytest.raises(InputError):
        estimate_epipoles(H, target_px, current_px, mask)


def test_the_true_epipoles_are_nan_at_the_target_and_where_their_norm_underflows():
    """At the target there is no epipole; a pose 1e-320 m from it has one in exact
    arithmetic, but its norm underflows to zero: NaN, without a floating-point warning
    (before: ``divide by zero`` and infinite entries)."""
    camera = Camera(800.0, 800.0, 4.0, -3.0)
    poses = np.array([[0.0, 0.0, 0.0], [1e-320, 0.0, 0.0], [0.0, 1e-320, 0.1]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        current, target = epipoles_of_pose(poses, camera)
    assert np.isnan(current).all() and np.isnan(target).all()
    current, target = epipoles_of_pose(np.array([[-2.0, -12.0, 0.1]]), camera)
    assert np.allclose(np.linalg.norm(current, axis=-1), 1.0)
    assert np.allclose(np.linalg.norm(target, axis=-1), 1.0)

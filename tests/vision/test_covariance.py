"""The plane fit's first-order covariance and the pixel noise its residual implies
(``homovis.vision.covariance``), against Monte-Carlo trials of the front end."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homovis.core.angles import phi_from_first_column
from homovis.model.camera import Camera
from homovis.model.scene import make_scene
from homovis.model.truth import homography_of_pose
from homovis.model.views import take_view
from homovis.vision.covariance import (
    frame_noise_batch,
    homography_information,
    output_covariance,
    pixel_noise,
)
from homovis.vision.frame import measure_views

TRIALS = 1500
# (x [m], z [m], phi [rad]): ahead on the axis, turned with a third of the plane in view, turned
# the other way, and 30 cm from the target
POSES = {
    "ahead": (-1.0, -8.0, 0.0),
    "turned, 23 of 100 points": (-4.0, -12.0, math.radians(30)),
    "turned back, 35 points": (2.0, -6.0, math.radians(-35)),
    "next to the target": (0.05, -0.3, 0.01),
}


def _trials(pose, target_sigma_px: float, seed: int = 1):
    """The front end's estimates of ``TRIALS`` frames at ``pose`` with 1 px in the current image."""
    camera = Camera.from_focal_length()
    scene = make_scene(camera, seed=0)
    rng = np.random.default_rng(seed)
    target = take_view(camera, scene, np.zeros((TRIALS, 3)), target_sigma_px, rng)
    current = take_view(camera, scene, np.broadcast_to(np.asarray(pose), (TRIALS, 3)), 1.0, rng)
    estimate = measure_views(target, current, camera.alpha_x, rng=rng)
    exact = homography_of_pose(np.asarray(pose), camera, scene.plane)
    return camera, target, estimate, exact


@pytest.mark.parametrize("pose", POSES.values(), ids=list(POSES))
def test_the_first_order_covariance_is_the_spread_of_h13_h33_and_phi_from_h(pose):
    """With an exact target image the fit's (h13, h33, phi from H's first column) spread over
    the trials as sigma^2 (J^T J)^-1 says: within 10 % in standard deviation and 0.05 in
    correlation, where the plane half leaves the view (the h13-h33 correlation reaches 0.94)
    as where it fills it.  A Jacobian without the projective division by w is 1.18-1.40x off
    at three of the four poses."""
    camera, target, estimate, exact = _trials(pose, target_sigma_px=0.0)
    phi = phi_from_first_column(estimate.H[:, 0, 0], estimate.H[:, 2, 0], camera.alpha_x)
    errors = np.stack([estimate.h13 - exact[0, 2], estimate.h33 - exact[2, 2], phi - pose[2]], -1)
    information, _ = homography_information(estimate.H, target.plane_px, estimate.plane_inliers)
    modelled = np.mean(
        output_covariance(estimate.H, information, np.ones(TRIALS), camera.alpha_x), 0
    )
    measured = np.cov(errors.T)
    ratio = np.sqrt(np.diag(measured) / np.diag(modelled))
    np.testing.assert_allclose(ratio, 1.0, atol=0.1)

    def correlation(c):
        deviations = np.sqrt(np.diag(c))
        return c / np.outer(deviations, deviations)

    np.testing.assert_allclose(correlation(measured), correlation(modelled), atol=0.05)


@pytest.mark.parametrize("pose", POSES.values(), ids=list(POSES))
def test_the_pixel_noise_read_from_the_residual_is_the_image_noise(pose):
    """Both images at 1 px: the sigma that explains each frame's RMS residual given how H maps
    the target image is 1 px within 3 % (median over the trials), where RMS / 1.6, the constant
    measured far from the target, reads 1.07-1.21 px at three of the four poses."""
    _, target, estimate, _ = _trials(pose, target_sigma_px=1.0)
    _, norms = homography_information(estimate.H, target.plane_px, estimate.plane_inliers)
    sigma = pixel_noise(estimate.plane_rms_px, norms, estimate.plane_inliers)
    assert abs(np.median(sigma) - 1.0) <= 0.03


def test_a_frame_whose_matches_do_not_fix_h_has_no_covariance():
    """Three matches (and a valid mask with nothing else) leave J^T J singular: NaN, not a
    confident number; a pixel noise needs five matches."""
    H = np.eye(3)
    points = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0], [50.0, 50.0]])
    valid = np.array([True, True, True, False])
    information, norms = homography_information(H, points, valid)
    assert np.isnan(output_covariance(H, information, 1.0, 600.0)).all()
    assert np.isnan(pixel_noise(np.array(1.0), norms, valid))


def test_the_compiled_batch_gives_the_numpy_functions_values():
    """``frame_noise_batch`` against ``pixel_noise`` (floored) and ``output_covariance`` at it
    over noisy frames: 1e-12 relative (measured 2.4e-13); a frame of four matches has no
    residual to read (the floor) but its H is determined (1e-10: exactly determined, it
    amplifies the rounding, 5.5e-12); a frame without matches has neither."""
    camera, target, estimate, _ = _trials(POSES["turned, 23 of 100 points"], 1.0)
    H, target_px = estimate.H[:50].copy(), target.plane_px[:50].copy()
    valid = estimate.plane_inliers[:50].copy()
    valid[1] = False
    valid[1, np.flatnonzero(estimate.plane_inliers[1])[:4]] = True
    valid[2] = False
    rms, floor = estimate.plane_rms_px[:50].copy(), 0.05
    sigma, block = np.empty(len(H)), np.empty((len(H), 6))
    frame_noise_batch(H, target_px, valid, rms, camera.alpha_x, floor, (sigma, block))
    information, norms = homography_information(H, target_px, valid)
    reference_sigma = np.fmax(np.nan_to_num(pixel_noise(rms, norms, valid), nan=0.0), floor)
    upper = np.triu_indices(3)
    reference = output_covariance(H, information, reference_sigma, camera.alpha_x)
    reference = reference[:, upper[0], upper[1]]
    np.testing.assert_allclose(sigma, reference_sigma, rtol=1e-12)
    assert (sigma[[1, 2]] == floor).all()
    np.testing.assert_allclose(block[3:], reference[3:], rtol=1e-12, atol=0.0)
    np.testing.assert_allclose(block[:2], reference[:2], rtol=1e-10, atol=0.0)
    assert np.isnan(block[2]).all() and np.isfinite(block[[0, 1]]).all()
    assert np.isfinite(block[3:]).all()

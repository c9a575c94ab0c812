"""Vision front end: camera, scene, homography estimators, epipoles, angles (issue: vision)."""

from __future__ import annotations

import numpy as np
import pytest

from homovis.core.angles import angles_from_epipoles, epipole_angle, phi_from_homography
from homovis.experiments.estimation import constrained_vs_general, estimation_errors, summarize
from homovis.model.camera import Camera, rotation
from homovis.model.scene import Plane, default_normal, make_scene
from homovis.model.truth import homography_of_pose, target_bearing
from homovis.model.views import take_view, target_view
from homovis.vision.frame import FrontEndOptions, MatchSet, measure, measure_views
from homovis.vision.homography import (
    DegenerateMatchesError,
    apply,
    dlt,
    dlt_planar,
    find_homography_robust,
    normalize_by_h22,
    planar_residual,
)

# module-scoped fixtures: keep this file on one xdist worker (--dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_vision")

CAMERA = Camera.from_focal_length()
SCENE = make_scene(CAMERA, seed=1)


def random_poses(n: int, seed: int) -> np.ndarray:
    """Poses in the field of work: target ahead, |x| < 8 m, z in [-25, -3] m, |phi| < 30 deg."""
    rng = np.random.default_rng(seed)
    return np.stack(
        [rng.uniform(-8, 8, n), rng.uniform(-25, -3, n), rng.uniform(-0.52, 0.52, n)], -1
    )


def relative_error(estimate: np.ndarray, exact: np.ndarray) -> np.ndarray:
    return np.abs(estimate - exact).max(axis=(-2, -1)) / np.abs(exact).max(axis=(-2, -1))


# --- camera and scene -------------------------------------------------------------------


def test_default_camera_is_the_stated_one():
    assert CAMERA.alpha_x == pytest.approx(600.0) and CAMERA.alpha_y == pytest.approx(600.0)
    assert (CAMERA.width, CAMERA.height) == (640, 480)


def test_projection_follows_k_r_t():
    camera = Camera(550.0, 610.0, 12.0, -7.0, 0.5)
    pose = np.array([1.5, -9.0, 0.3])
    points = np.array([[0.4, -0.2, 12.0], [-1.0, 0.5, 20.0]])
    pixels, visible = camera.project(points, pose)
    R = rotation(pose[2])
    t = -R @ np.array([pose[0], 0.0, pose[1]])
    homogeneous = (camera.K @ (R @ points.T + t[:, None])).T
    np.testing.assert_allclose(pixels, homogeneous[:, :2] / homogeneous[:, 2:], rtol=1e-13)
    assert visible.all()


def test_visibility_mask_rejects_points_behind_and_outside():
    points = np.array([[0.0, 0.0, 10.0], [0.0, 0.0, -10.0], [100.0, 0.0, 10.0]])
    pixels, visible = CAMERA.project(points)
    assert visible.tolist() == [True, False, False]
    assert np.isnan(pixels[1]).all()


def test_pixel_noise_has_the_requested_spread_and_only_where_points_are_seen():
    pose = np.broadcast_to(np.array([-1.0, -8.0, 0.05]), (400, 3))
    exact = take_view(CAMERA, SCENE, pose)
    noisy = take_view(CAMERA, SCENE, pose, 0.3, np.random.default_rng(5))
    assert (noisy.plane_visible == exact.plane_visible).all()
    error = (noisy.plane_px - exact.plane_px)[exact.plane_visible]
    assert np.std(error) == pytest.approx(0.3, rel=0.02)
    assert np.isnan(noisy.plane_px[~exact.plane_visible]).all()


def test_scene_points_lie_where_stated():
    plane = SCENE.plane
    residual = SCENE.plane_points @ np.asarray(plane.normal) + plane.d
    np.testing.assert_allclose(residual, 0.0, atol=1e-12)
    off = SCENE.offplane_points @ np.asarray(plane.normal) + plane.d
    rays = CAMERA.back_project(SCENE.target_offplane_px)
    factor = -(SCENE.offplane_points[:, 2]) / (plane.d / (rays @ np.asarray(plane.normal)))
    assert np.all(np.abs(off) > 0) and np.all(np.abs(factor - 1) >= 0.1 - 1e-12)
    again = make_scene(CAMERA, seed=1)
    np.testing.assert_array_equal(again.plane_points, SCENE.plane_points)


def test_default_plane_is_the_papers():
    n = np.asarray(default_normal())
    assert np.linalg.norm(n) == pytest.approx(1.0) and n[2] == -0.69 and n[0] == 0.0
    assert Plane().d == 15.0


def test_scene_stays_in_view_from_the_papers_starts():
    starts = np.array([[-10, -25, -5], [10, -20, 15], [5, -15, 35], [-5, -15, 5]], float)
    starts[:, 2] = np.deg2rad(starts[:, 2])
    view = take_view(CAMERA, SCENE, starts)
    # The homography needs 4 plane matches and the epipoles 2 off-plane ones; the
    # fraction in view at the start of each of the paper's runs is recorded here.
    assert view.plane_visible.sum(-1).min() >= 20
    assert view.offplane_visible.sum(-1).min() >= 8


# --- noise-free estimation equals eq. (3) -------------------------------------------------


@pytest.mark.parametrize("estimator", ["dlt", "planar", "robust"])
def test_noise_free_estimates_equal_the_generated_homography_and_the_pose(estimator):
    poses = random_poses(240, seed=11)
    target, current = target_view(CAMERA, SCENE), take_view(CAMERA, SCENE, poses)
    assert current.plane_visible.sum(-1).min() >= 8 and current.offplane_visible.sum(-1).min() >= 4
    estimate = measure_views(target, current, CAMERA.alpha_x, FrontEndOptions(estimator))
    exact = homography_of_pose(poses, CAMERA, SCENE.plane)
    assert relative_error(estimate.H, exact).max() < 1e-9
    assert np.abs(estimate.phi - poses[:, 2]).max() < 1e-9
    assert np.abs(estimate.phi_t - target_bearing(poses)).max() < 1e-9
    assert estimate.epipoles_reliable.all()
    assert planar_residual(estimate.H).max() < 1e-9


def test_dlt_recovers_a_general_k_homography():
    camera = Camera(580.0, 640.0, 15.0, -9.0, 0.8)
    scene = make_scene(camera, seed=4)
    poses = random_poses(50, seed=2)
    target, current = target_view(camera, scene), take_view(camera, scene, poses)
    valid = current.plane_visible
    H = dlt(
        np.broadcast_to(target.plane_px, current.plane_px.shape),
        np.nan_to_num(current.plane_px),
        valid,
    )
    exact = homography_of_pose(poses, camera, scene.plane)
    assert relative_error(H, exact).max() < 1e-9
    # y0 != 0 moves row 2 away from (0, 1, 0): eq. (2) needs y0 = 0.
    assert planar_residual(exact).min() > 1e-4


def test_planar_dlt_is_exact_for_y0_zero_and_needs_only_three_matches():
    camera = Camera(580.0, 640.0, 15.0, 0.0, 0.8)
    exact = homography_of_pose(np.array([-2.0, -11.0, 0.2]), camera, Plane())
    p1 = np.array([[10.0, 20.0], [-150.0, 80.0], [90.0, -120.0]])
    H = dlt_planar(p1, apply(exact, p1))
    np.testing.assert_allclose(H, exact, rtol=1e-10, atol=1e-12)
    with pytest.raises(DegenerateMatchesError, match="at least 4"):
        dlt(p1, apply(exact, p1))


# --- OpenCV: h33 = 1 is undone ------------------------------------------------------------


def test_normalization_does_not_depend_on_the_scale_or_sign_opencv_returns():
    pose = np.array([-5.0, -15.0, np.deg2rad(5)])
    view = take_view(CAMERA, SCENE, pose)
    seen = view.plane_visible
    fit = find_homography_robust(SCENE.target_plane_px[seen], view.plane_px[seen], refine=False)
    exact = homography_of_pose(pose, CAMERA, SCENE.plane)
    assert fit.H[1, 1] == 1.0 and relative_error(fit.H, exact) < 1e-5
    assert abs(fit.H[2, 2] - 1.0) > 0.5  # OpenCV's own h33 = 1 would have hidden h33
    for scale in (-3.7, 1e-3, 42.0, -1.0):
        np.testing.assert_allclose(normalize_by_h22(scale * fit.H), fit.H, rtol=1e-14)


# --- noise and outliers at the paper's start ----------------------------------------------


@pytest.fixture(scope="module")
def noise_summaries():
    clean = summarize(estimation_errors(sigma_px=0.3, trials=500, seed=3), 0.3, "dlt", 0.0)
    robust_clean = summarize(
        estimation_errors(sigma_px=0.3, trials=500, estimator="robust", seed=3), 0.3, "robust", 0.0
    )
    robust_outliers = summarize(
        estimation_errors(
            sigma_px=0.3, trials=500, estimator="robust", outlier_fraction=0.2, seed=3
        ),
        0.3,
        "robust",
        0.2,
    )
    return clean, robust_clean, robust_outliers


# Spread bounds at sigma = 0.3 px, 100 plane + 40 off-plane points, start (-5, -15, 5 deg):
# 1.5x the README's figures (0.14 px, 7.9e-4, 0.043 deg, 0.11 deg).
SPREAD_BOUNDS = {"h13": 0.2, "h33": 1.2e-3, "phi": np.deg2rad(0.065), "phi_t": np.deg2rad(0.16)}


def test_noise_bias_and_spread_are_bounded(noise_summaries):
    for summary in noise_summaries[:2]:
        for quantity, bound in SPREAD_BOUNDS.items():
            spread = summary.spread[quantity]
            assert bound / 3 < spread < bound, (summary.estimator, quantity, spread)
            # unbiased within 4 standard errors of the mean
            assert abs(summary.bias[quantity]) < 4 * spread / np.sqrt(summary.trials), quantity


def test_robust_path_with_20_percent_outliers_stays_within_twice_the_clean_spread(noise_summaries):
    clean, _, with_outliers = noise_summaries
    for quantity in SPREAD_BOUNDS:
        assert with_outliers.spread[quantity] < 2 * clean.spread[quantity], quantity


def test_plain_dlt_breaks_down_with_outliers():
    errors = estimation_errors(sigma_px=0.3, trials=50, outlier_fraction=0.2, seed=3)
    assert np.median(np.abs(errors["h13"])) > 163.0 / 2  # px (README: ~160): why robust exists


def test_planar_constraint_helps_with_few_points_only():
    study = constrained_vs_general(sigmas_px=(), point_counts=(8, 100), trials=300, progress=False)
    rms = {(n, r.estimator): r.rms["h33"] for n, r in study.by_point_count}
    assert rms[8, "planar"] / rms[8, "dlt"] < 0.9
    assert 0.95 < rms[100, "planar"] / rms[100, "dlt"] < 1.02


# --- near the target: parallax vanishes -----------------------------------------------------


@pytest.mark.parametrize("phi_deg", [-7.0, 3.0])
def test_pure_rotation_switches_to_the_first_column_with_the_right_sign(phi_deg):
    pose = np.array([0.0, 0.0, np.deg2rad(phi_deg)])
    estimate = measure_views(
        target_view(CAMERA, SCENE), take_view(CAMERA, SCENE, pose), CAMERA.alpha_x
    )
    assert not estimate.epipoles_reliable
    assert estimate.phi == pytest.approx(np.deg2rad(phi_deg), abs=1e-7)


def test_noise_free_epipoles_stay_in_use_a_millimetre_from_the_target():
    pose = np.array([1e-3, -1e-3, np.deg2rad(2.0)])
    estimate = measure_views(
        target_view(CAMERA, SCENE), take_view(CAMERA, SCENE, pose), CAMERA.alpha_x
    )
    assert estimate.epipoles_reliable
    assert estimate.phi_t == pytest.approx(target_bearing(pose), abs=1e-6)


def test_with_noise_the_switch_happens_where_parallax_meets_the_noise():
    rng = np.random.default_rng(0)
    poses = np.array([[0.002, -0.002, 0.01], [-2.0, -6.0, 0.1]])
    estimate = measure_views(
        target_view(CAMERA, SCENE, 0.3, rng),
        take_view(CAMERA, SCENE, poses, 0.3, rng),
        CAMERA.alpha_x,
    )
    assert estimate.epipoles_reliable.tolist() == [False, True]


@pytest.mark.parametrize("pose", [(0.0, 0.0, -0.4), (0.1, -0.2, -0.035), (-0.3, 0.3, 0.05)])
def test_phi_without_parallax_is_exact_whatever_the_translation(pose):
    # H's first column is K R e_1 / alpha_x for any camera centre (trace(H) = 1 + 2 cos phi
    # holds for a pure rotation only)
    H = homography_of_pose(np.array(pose), CAMERA, SCENE.plane)
    assert phi_from_homography(H, CAMERA.alpha_x) == pytest.approx(pose[2], abs=1e-12)


@pytest.mark.parametrize("pose", [(0.1, -0.2, -0.035), (0.02, -0.01, 0.0087)])
def test_near_the_target_with_noise_phi_comes_from_the_first_column(pose):
    # 0.3 px hides the parallax; the trace gave phi = 0 at the first pose (2.0 deg off) and
    # 1.1 deg off at the second; the column's spread at 0.3 px is 0.035 deg
    rng = np.random.default_rng(3)
    estimate = measure_views(
        target_view(CAMERA, SCENE, 0.3, rng),
        take_view(CAMERA, SCENE, np.array(pose), 0.3, rng),
        CAMERA.alpha_x,
    )
    assert not estimate.epipoles_reliable
    assert np.degrees(abs(estimate.phi - pose[2])) < 0.15


def test_epipole_angles_at_infinity():
    assert epipole_angle(np.array([1.0, 0.0, 0.0]), 600.0) == pytest.approx(np.pi / 2)
    assert epipole_angle(np.array([-3.0, 0.0, -1.0]), 600.0) == pytest.approx(np.arctan(3 / 600))
    # a sideways translation: both epipoles at infinity on the x axis, no rotation
    phi, phi_t = angles_from_epipoles(
        np.array([1.0, 0.0, -1e-9]), np.array([-1.0, 0.0, 1e-9]), 600.0
    )
    assert phi == pytest.approx(0.0, abs=1e-9)
    assert abs(phi_t) == pytest.approx(np.pi / 2, abs=1e-6)  # e_3 = 1e-9: 6e-7 rad off
    pose = np.array([3.0, 0.0, 0.0])  # beside the target: the same pair from the camera model
    e_c = rotation(pose[2]) @ -np.array([pose[0], 0.0, pose[1]])
    phi, phi_t = angles_from_epipoles(CAMERA.K @ e_c, CAMERA.K @ np.array([3.0, 0.0, 0.0]), 600.0)
    assert phi == pytest.approx(0.0, abs=1e-12)


# --- bad input -----------------------------------------------------------------------------

P = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0], [100.0, 120.0], [-50.0, 60.0]])


@pytest.mark.parametrize(
    ("target", "current", "message"),
    [
        (P[:3], P[:3], "at least 4"),
        (
            np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0], [5.0, 5.0]]),
            P,
            "collinear or repeated",
        ),
        (np.array([P[0], P[0], P[1], P[1], P[2]]), P, "only 3 distinct"),
        (np.where(np.arange(10).reshape(5, 2) == 3, np.nan, P), P, "finite"),
        (P, P[:4], "same shape"),
        (P[:, 0], P[:, 0], r"shape \(\.\.\., n, 2\)"),
    ],
)
def test_bad_matches_raise_a_clear_error(target, current, message):
    with pytest.raises(ValueError, match=message):
        dlt(target, current)


def test_h22_zero_cannot_be_normalized():
    with pytest.raises(ValueError, match="h22"):
        normalize_by_h22(np.array([[1.0, 0, 0], [0, 0, 0], [0, 0, 1.0]]))


def test_measure_rejects_nan_in_valid_matches_and_bad_options():
    view = take_view(CAMERA, SCENE, np.array([-5.0, -15.0, 0.1]))
    target = target_view(CAMERA, SCENE)
    with pytest.raises(ValueError, match="estimator"):
        measure_views(target, view, 600.0, FrontEndOptions("magic"))
    with pytest.raises(ValueError, match="alpha_x"):
        measure_views(target, view, -1.0)
    current = view.plane_px.copy()
    current[0] = np.nan
    with pytest.raises(ValueError, match="finite where the mask is True"):
        measure(
            MatchSet(target.plane_px, current),
            MatchSet(target.offplane_px, view.offplane_px),
            600.0,
        )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"alpha_x": 0.0, "alpha_y": 600.0}, r"alpha_x must be in \[1.0, 100000.0\]"),
        ({"alpha_x": 1e9, "alpha_y": 600.0}, r"alpha_x must be in \[1.0, 100000.0\]"),
        ({"alpha_x": 600.0, "alpha_y": np.nan}, "alpha_y must be finite"),
        ({"alpha_x": 600.0, "alpha_y": 600.0, "width": -640}, "width must be an integer >= 8"),
        ({"alpha_x": 600.0, "alpha_y": 600.0, "width": 640.5}, "width must be an integer"),
    ],
)
def test_bad_camera_raises(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Camera(**kwargs)


def test_bad_plane_and_scene_raise():
    with pytest.raises(ValueError, match="unit vector"):
        Plane((0.0, 0.0, -0.5), 15.0)
    with pytest.raises(ValueError, match="n_z must be < 0"):
        Plane((0.0, 0.0, 1.0), 15.0)
    with pytest.raises(ValueError, match=r"d must be in \[0.001, 10000.0\]"):
        Plane(default_normal(), 0.0)
    with pytest.raises(ValueError, match="plane_points must be an integer >= 4"):
        make_scene(CAMERA, plane_points=3)
    with pytest.raises(ValueError, match=r"focal_length_mm must be in \[0.1, 10000.0\]"):
        Camera.from_focal_length(0.0)
    with pytest.raises(ValueError, match="focal_length_mm"):  # the 1e9 mm
        Camera.from_focal_length(1e9)


def test_plane_rms_residual_of_a_normal_frame_is_about_1_6_sigma():
    """The figure quoted beside MAX_PLANE_RMS_PX in homovis/vision/limits.py."""
    rng = np.random.default_rng(3)
    poses = np.broadcast_to(np.array([-5.0, -15.0, np.deg2rad(5.0)]), (300, 3))
    estimate = measure_views(
        take_view(CAMERA, SCENE, np.zeros((300, 3)), 0.3, rng),
        take_view(CAMERA, SCENE, poses, 0.3, rng),
        CAMERA.alpha_x,
    )
    assert 1.5 < np.median(estimate.plane_rms_px) / 0.3 < 1.7


def test_the_default_assumed_focal_length_is_the_default_cameras():
    from homovis.controllers.paper_law import Controller
    from homovis.model.camera import DEFAULT_ALPHA_X_PX

    assert Controller().alpha_x == DEFAULT_ALPHA_X_PX == pytest.approx(CAMERA.alpha_x, rel=1e-12)


@pytest.mark.parametrize("sigma_px", [1.0, 2.0])
def test_the_robust_paths_residual_and_spread_follow_the_noise_as_the_dlts(sigma_px):
    """With the robust estimator's 2 px threshold fixed, at 2 px of noise its inliers were the
    matches that happened to be good: a plane RMS of 0.64 sigma instead of 1.6 (1.21 at 1 px);
    the observer's noise model reads sigma from it, and gated 89 % of a closed loop's frames."""
    rng = np.random.default_rng(3)
    poses = np.broadcast_to(np.array([-5.0, -15.0, np.deg2rad(5.0)]), (200, 3))
    views = (take_view(CAMERA, SCENE, np.zeros((200, 3)), sigma_px, rng),)
    views += (take_view(CAMERA, SCENE, poses, sigma_px, rng),)
    dlt = measure_views(*views, CAMERA.alpha_x)
    robust = measure_views(*views, CAMERA.alpha_x, FrontEndOptions(estimator="robust"))
    assert 1.5 < np.median(robust.plane_rms_px) / sigma_px < 1.7
    for name in ("h13", "h33", "phi"):
        ratio = np.std(getattr(robust, name)) / np.std(getattr(dlt, name))
        assert ratio < 1.2, (name, ratio)


def _matches_under(H: np.ndarray, sigma_px: float, wrong: float, seed: int):
    """100 target points, their images under H with sigma_px of noise, a share ``wrong`` of
    them replaced by uniform points of a 640 x 480 image."""
    rng = np.random.default_rng(seed)
    target = rng.uniform([-320, -240], [320, 240], (100, 2))
    current = apply(H, target) + rng.normal(0.0, sigma_px, (100, 2))
    replaced = rng.random(100) < wrong
    current[replaced] = rng.uniform([-320, -240], [320, 240], (replaced.sum(), 2))
    return target, current


H_NEAR_IDENTITY = np.array([[1.02, 0.0, 8.0], [0.0, 1.0, 0.0], [2e-5, 0.0, 0.97]])


def test_below_the_threshold_the_robust_fits_own_inliers_are_kept():
    from homovis.vision.homography import noise_adapted

    target, current = _matches_under(H_NEAR_IDENTITY, 0.3, 0.2, seed=4)
    own = np.random.default_rng(5).random(100) < 0.7  # any mask: it must come back as it was
    assert np.array_equal(noise_adapted(H_NEAR_IDENTITY, target, current, own, 2.0), own)


def test_with_most_matches_wrong_the_widened_threshold_stops_at_five_times_the_given_one():
    from homovis.vision.homography import noise_adapted

    target, current = _matches_under(H_NEAR_IDENTITY, 0.3, 0.6, seed=4)
    kept = noise_adapted(H_NEAR_IDENTITY, target, current, np.ones(100, bool), 2.0)
    distance = np.hypot(*(current - apply(H_NEAR_IDENTITY, target)).T)
    assert np.array_equal(kept, distance < 10.0)  # the median is a wrong match's distance here
    assert 0.3 < kept.mean() < 0.5  # the true matches (about 40 %), not the uniform ones


def test_a_batch_of_robust_fits_equals_its_frames_fitted_one_at_a_time():
    """robust_inliers_batch (one OpenCV call per frame, one noise-adaptation kernel call for
    the batch) against robust_inliers frame by frame, on frames with different noise (one
    widened, one not), different masks and one shared target image; and the widened frame's
    inliers are exactly the rule's: distance < 3.5 x median / sqrt(2 ln 2) over its matches."""
    from homovis.vision.homography import robust_inliers, robust_inliers_batch

    rng = np.random.default_rng(1)
    target = rng.uniform([-320, -240], [320, 240], (100, 2))
    frames = []
    for sigma_px in (0.3, 1.5):
        frame = apply(H_NEAR_IDENTITY, target) + rng.normal(0.0, sigma_px, (100, 2))
        frame[:15] = rng.uniform([-320, -240], [320, 240], (15, 2))  # wrong matches
        frames.append(frame)
    current = np.stack(frames)
    valid = np.ones((2, 100), bool)
    valid[1, ::7] = False
    current[1, ::7] = np.nan  # unseen points may hold NaN
    batch = robust_inliers_batch(target[None], current, valid)
    for k in range(2):
        seen = valid[k]
        one = robust_inliers(target[seen], current[k, seen])
        assert np.array_equal(batch[k, seen], one) and not batch[k, ~seen].any()
    fitted = find_homography_robust(target[valid[1]], current[1, valid[1]], refine=False).H
    distance = np.hypot(*(current[1, valid[1]] - apply(fitted, target[valid[1]])).T)
    widened = 3.5 * np.median(distance) / np.sqrt(2 * np.log(2))
    assert widened > 2.0  # this frame's noise does widen the threshold
    assert np.array_equal(batch[1, valid[1]], distance < widened)

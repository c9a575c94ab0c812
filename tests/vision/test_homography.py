"""Property-based tests (hypothesis): valid inputs give finite outputs, bad ones the error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from homovis.controllers.paper_law import Controller, Status
from homovis.controllers.trajectories import DesiredTrajectories, TrajectoryOptions
from homovis.model.camera import Camera
from homovis.model.scene import Plane, make_scene
from homovis.model.truth import homography_of_pose
from homovis.model.views import take_view, target_view
from homovis.vision.frame import measure_views
from homovis.vision.homography import DegenerateMatchesError, apply, dlt, dlt_planar

CAMERA = Camera.from_focal_length()
SCENE = make_scene(CAMERA, seed=2)
QUICK = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

poses = st.tuples(st.floats(-8.0, 8.0), st.floats(-25.0, -3.0), st.floats(-0.5, 0.5)).map(np.array)
anything = st.floats(allow_nan=True, allow_infinity=True, width=64)


@QUICK
@given(
    pose=poses, count=st.integers(4, 40), seed=st.integers(0, 2**32 - 1), noise=st.floats(0.0, 2.0)
)
def test_dlt_on_random_matches_is_finite_or_says_degenerate(pose, count, seed, noise):
    rng = np.random.default_rng(seed)
    p1 = rng.uniform([-320, -240], [320, 240], size=(count, 2))
    p2 = apply(homography_of_pose(pose, CAMERA, SCENE.plane), p1) + noise * rng.standard_normal(
        (count, 2)
    )
    for estimator in (dlt, dlt_planar):
        try:
            H = estimator(p1, p2)
        except DegenerateMatchesError:
            continue
        assert np.isfinite(H).all() and H[1, 1] == pytest.approx(1.0)


@QUICK
@given(pose=poses, noise=st.floats(0.0, 1.0), seed=st.integers(0, 1000))
def test_front_end_on_random_valid_frames_is_finite(pose, noise, seed):
    rng = np.random.default_rng(seed)
    estimate = measure_views(
        target_view(CAMERA, SCENE, noise, rng),
        take_view(CAMERA, SCENE, pose, noise, rng),
        CAMERA.alpha_x,
        rng=rng,
    )
    for value in (estimate.h13, estimate.h33, estimate.phi, estimate.phi_t, estimate.parallax_px):
        assert np.isfinite(value)


@QUICK
@given(
    inputs=st.lists(anything, min_size=5, max_size=5),
    law=st.sampled_from(["published", "rederived"]),
)
def test_controller_never_returns_nan(inputs, law):
    v, omega, status = Controller(law=law).command(*inputs)
    assert np.isfinite(v) and np.isfinite(omega)
    assert int(status) in {s.value for s in Status}
    if int(status) != Status.OK:
        assert v == 0.0 and omega == 0.0


@QUICK
@given(
    h13=st.floats(-600, 600),
    h33=st.floats(0.3, 3.0),
    phi_t=st.floats(-1.2, 1.2),
    times=st.lists(st.floats(0.0, 120.0), min_size=1, max_size=20),
)
def test_desired_trajectories_are_finite(h13, h33, phi_t, times):
    desired = DesiredTrajectories(TrajectoryOptions(), 600.0)
    for t in [0.0, *sorted(times)]:
        goal = desired.update(t, np.array([h13]), np.array([h33]), np.array([phi_t]), 0.1)
        for value in (goal.h13, goal.h33, goal.h13_dot, goal.h33_dot):
            assert np.isfinite(value).all()


@QUICK
@given(gain=st.one_of(st.floats(max_value=0.0), st.just(math.nan)))
def test_non_positive_or_nan_gains_are_refused(gain):
    with pytest.raises(ValueError, match="k13 must be"):
        Controller(k13=gain)


@QUICK
@given(T1=st.floats(0.1, 100.0), shortfall=st.floats(0.0, 100.0))
def test_t2_not_after_t1_is_refused(T1, shortfall):
    # a T2 below T2's own bound is refused by the bound, any other by the order
    with pytest.raises(ValueError, match=r"T2 must be (> |in \[)"):
        TrajectoryOptions(T1=T1, T2=T1 - shortfall)


@QUICK
@given(normal=st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, -0.01)))
def test_non_unit_normals_are_refused(normal):
    if abs(math.sqrt(sum(c * c for c in normal)) - 1.0) <= 1e-9:
        return
    with pytest.raises(ValueError, match="unit vector"):
        Plane(normal, 15.0)


@QUICK
@given(alpha=st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan)))
def test_bad_focal_lengths_are_refused(alpha):
    with pytest.raises(ValueError, match="alpha_x must be"):
        Camera(alpha, 600.0)

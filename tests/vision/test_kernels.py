"""The compiled frame kernels: the fast DLT path agrees with the SVD, the fallback is taken
where it should be, a shared target image equals a broadcast one, and a large grid in chunks
is the same grid."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
import pytest

from homovis.experiments.attraction import AHEAD, attraction, attraction_in_chunks
from homovis.model.camera import Camera
from homovis.model.scene import make_scene
from homovis.model.views import take_view, target_view
from homovis.vision import kernels
from homovis.vision.frame import FrontEndOptions, MatchSet, measure
from homovis.vision.homography import DegenerateMatchesError, dlt

CAMERA = Camera.from_focal_length()
SCENE = make_scene(CAMERA, seed=0)


def _normalized_system(p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    valid = np.ones(len(p1), bool)
    T1, _ = kernels.hartley(p1, valid)
    T2, _ = kernels.hartley(p2, valid)
    return kernels._dlt_rows(p1, p2, valid, T1, T2)


def _svd_null_vector(A: np.ndarray) -> np.ndarray:
    return np.linalg.svd(A)[2][-1]


def test_eigh_null_vector_equals_the_svds_on_in_view_frames():
    rng = np.random.default_rng(3)
    target = target_view(CAMERA, SCENE, 0.5, rng)
    poses = np.column_stack(
        [rng.uniform(-6, 6, 40), rng.uniform(-20, -1, 40), rng.uniform(-0.4, 0.4, 40)]
    )
    current = take_view(CAMERA, SCENE, poses, 0.5, rng)
    checked = 0
    for frame in range(len(poses)):
        seen = target.plane_visible & current.plane_visible[frame]
        if seen.sum() < 8:
            continue
        A = _normalized_system(target.plane_px[seen], current.plane_px[frame][seen])
        h, ratio = kernels._eigen_null_vector(A.T @ A)
        reference = _svd_null_vector(A)
        assert ratio >= kernels.WELL_CONDITIONED  # the fast path holds
        assert np.abs(h * np.sign(h @ reference) - reference).max() < 1e-11
        checked += 1
    assert checked >= 30


def _homography(null_vector: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """H of a normalized system's null vector, h22 = 1."""
    valid = np.ones(len(p1), bool)
    T1, T2 = kernels.hartley(p1, valid)[0], kernels.hartley(p2, valid)[0]
    H = np.linalg.inv(T2) @ null_vector.reshape(3, 3) @ T1
    return H / H[1, 1]


def test_an_ill_conditioned_system_takes_the_svd_and_collinear_points_are_refused():
    # five points 1e-3 px off a line: the normal matrix's eigenvectors lose digits the SVD keeps
    p1 = np.array([[0.0, 0.0], [100.0, 0.0], [200.0, 1e-3], [300.0, 0.0], [50.0, 1e-3]])
    p2 = p1 + [3.0, 2.0]
    A = _normalized_system(p1, p2)
    by_eigen, ratio = kernels._eigen_null_vector(A.T @ A)
    assert ratio < kernels.WELL_CONDITIONED
    from_svd = _homography(_svd_null_vector(A), p1, p2)
    assert np.abs(_homography(by_eigen, p1, p2) - from_svd).max() > 1e-6  # the test can tell
    np.testing.assert_allclose(dlt(p1, p2), from_svd, rtol=0, atol=1e-9)
    collinear = np.column_stack([np.arange(6.0) * 50, np.zeros(6)])
    with pytest.raises(DegenerateMatchesError, match="collinear"):
        dlt(collinear, collinear + [1.0, 0.0])


def test_the_normal_matrix_summed_per_match_is_the_dlt_systems():
    rng = np.random.default_rng(8)
    p1, p2 = rng.uniform(-300, 300, (2, 60, 2))
    valid = rng.random(60) < 0.7
    T1, T2 = kernels.hartley(p1, valid)[0], kernels.hartley(p2, valid)[0]
    A = kernels._dlt_rows(p1, p2, valid, T1, T2)
    normal = kernels._dlt_normal(p1, p2, valid, T1, T2)
    np.testing.assert_allclose(normal, A.T @ A, rtol=0, atol=1e-12 * np.abs(A.T @ A).max())


def test_a_shared_target_image_gives_the_same_frames_as_a_broadcast_one():
    rng = np.random.default_rng(4)
    target = target_view(CAMERA, SCENE, 0.3, rng)
    current = take_view(CAMERA, SCENE, np.array([[0.5, -8.0, 0.1], [-1.0, -12.0, -0.2]]), 0.3, rng)
    plane_mask = target.plane_visible & current.plane_visible
    offplane_mask = target.offplane_visible & current.offplane_visible
    for estimator in ("dlt", "robust"):
        shared = measure(
            MatchSet(target.plane_px, current.plane_px, plane_mask),
            MatchSet(target.offplane_px, current.offplane_px, offplane_mask),
            600.0,
            FrontEndOptions(estimator),
        )
        broadcast = measure(
            MatchSet(
                np.broadcast_to(target.plane_px, current.plane_px.shape),
                current.plane_px,
                plane_mask,
            ),
            MatchSet(
                np.broadcast_to(target.offplane_px, current.offplane_px.shape),
                current.offplane_px,
                offplane_mask,
            ),
            600.0,
            FrontEndOptions(estimator),
        )
        for name in ("H", "phi", "phi_t", "plane_rms_px", "parallax_px"):
            assert np.array_equal(getattr(shared, name), getattr(broadcast, name)), name


def _non_contiguous_or_read_only(dispatcher) -> list:
    """The array types of ``dispatcher``'s compiled signatures that are strided or read-only."""
    found = []
    for signature in dispatcher.signatures:
        for kind in signature:
            if isinstance(kind, numba.types.Array) and (kind.layout != "C" or not kind.mutable):
                found.append(kind)
    return found


def test_strided_and_read_only_inputs_compile_no_second_kernel():
    # each such array used to compile frame_batch anew (7 s on a fresh checkout)
    rng = np.random.default_rng(5)
    target = target_view(CAMERA, SCENE, 0.3, rng)
    current = take_view(CAMERA, SCENE, np.array([[0.5, -8.0, 0.1], [-1.0, -12.0, -0.2]]), 0.3, rng)
    strided = np.concatenate([current.plane_px, current.plane_px], axis=-1)[..., :2]
    plane = MatchSet(
        np.broadcast_to(target.plane_px, current.plane_px.shape),
        strided,
        target.plane_visible & current.plane_visible,
    )
    offplane = MatchSet(
        np.broadcast_to(target.offplane_px, current.offplane_px.shape),
        current.offplane_px[:, ::-1][:, ::-1],
        target.offplane_visible & current.offplane_visible,
    )
    for estimator in ("dlt", "robust"):
        measure(plane, offplane, 600.0, FrontEndOptions(estimator))
    finite = np.nan_to_num(current.plane_px)
    dlt(plane.target_px, np.concatenate([finite, finite], axis=-1)[..., :2], plane.mask)
    for dispatcher in (kernels.frame_batch, kernels.dlt_batch):
        assert _non_contiguous_or_read_only(dispatcher) == [], dispatcher.__name__


def test_a_grid_in_chunks_on_an_executor_is_the_same_grid():
    starts = AHEAD[::83]  # 7 starts, every heading sampled
    whole = attraction(starts, "published", "image", 0.5)
    with ThreadPoolExecutor(2) as pool:
        chunked = attraction_in_chunks(starts, "published", "image", 0.5, 3, pool)
    assert np.array_equal(chunked.final_position_m, whole.final_position_m)
    assert chunked.statuses == whole.statuses
    assert np.array_equal(chunked.converged, whole.converged)
    with pytest.raises(ValueError, match="chunk_starts"):
        attraction_in_chunks(starts, "published", "exact", chunk_starts=0)


def test_the_masked_median_is_numpy_sorts_middle_on_ties_nan_and_inf():
    """masked_median selects (Hoare) instead of sorting: on 3000 random vectors of 0-59
    entries, with ties, NaN (sorted last by NumPy) and infinities, and random masks, it must
    give the mean of the two middle entries of numpy.sort of the valid ones, to the bit."""
    rng = np.random.default_rng(0)
    for trial in range(3000):
        values = rng.normal(size=int(rng.integers(0, 60)))
        if trial % 3 == 0:
            values = np.round(values, 1)
        values[rng.random(len(values)) < (0.2 if trial % 5 == 0 else 0.0)] = np.nan
        values[rng.random(len(values)) < (0.1 if trial % 7 == 0 else 0.0)] = np.inf
        valid = rng.random(len(values)) < 0.8
        ordered = np.sort(values[valid])
        count = len(ordered)
        expected = 0.5 * (ordered[(count - 1) // 2] + ordered[count // 2]) if count else np.nan
        got = kernels.masked_median(values, valid)
        assert got == expected or (np.isnan(got) and np.isnan(expected)), (trial, got, expected)

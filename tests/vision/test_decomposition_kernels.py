"""The compiled homography decomposition against OpenCV's, and the decomposition controller's
batched step against its per-run reference (OpenCV's calls, one run at a time)."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from homovis.controllers import pose_regulation
from homovis.controllers.registry import make_controller
from homovis.experiments.closed_loop import FIG4_START, PAPER_STARTS, starts_array
from homovis.sim.simulation import SimulationSettings, frames_given
from homovis.vision import decomposition_kernels as kernels
from homovis.vision.decomposition import decompose, decompose_runs

ALPHA_X = 600.0
K = np.diag([ALPHA_X, ALPHA_X, 1.0])
RELATIVE = 1e-9  # the bound: 1e-9 times the condition number
STEP = 1e-7  # the relative perturbation of H that measures the condition number


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


def plane_induced(rng: np.random.Generator, distance_ratio: tuple[float, float]) -> np.ndarray:
    """H = K (R - t nᵀ / d) K⁻¹ (nᵀ X + d = 0) for a random motion: rotation up to 45° about
    a random axis, a plane facing the camera (n_z < -0.3), d in 5-30 m, |t| / d in the range."""
    R = _rotation(rng.normal(size=3), rng.uniform(0.0, np.radians(45)))
    n = rng.normal(size=3)
    n[2] = -abs(n[2]) - 0.3 * np.linalg.norm(n)
    n /= np.linalg.norm(n)
    d = rng.uniform(5.0, 30.0)
    t = rng.normal(size=3)
    t *= rng.uniform(*distance_ratio) * d / np.linalg.norm(t)
    H = K @ (R - np.outer(t, n) / d) @ np.linalg.inv(K)
    return H / H[2, 2]


def opencv_solutions(H: np.ndarray) -> np.ndarray:
    """(m, 15) each solution's R, t, n, as ``cv2.decomposeHomographyMat`` gives them."""
    _, rotations, translations, normals = cv2.decomposeHomographyMat(H, K)
    solutions = zip(rotations, translations, normals, strict=True)
    return np.array([np.r_[R.ravel(), t.ravel(), n.ravel()] for R, t, n in solutions])


def compiled_solutions(H: np.ndarray) -> np.ndarray:
    count, rotations, translations, normals = kernels.solutions(kernels.euclidean(H, ALPHA_X))
    return np.hstack([rotations.reshape(4, 9), translations, normals])[:count]


def set_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The largest entry difference between two solution sets, each solution matched to the
    nearest of the other set (both ways): the order of the solutions does not count."""
    gaps = np.abs(a[:, None, :] - b[None, :, :]).max(-1)
    return float(max(gaps.min(1).max(), gaps.min(0).max()))


def condition_number(H: np.ndarray, rng: np.random.Generator, tries: int = 3) -> float:
    """How much OpenCV's solutions move per relative change of H: the largest of ``tries``
    random perturbations of relative size ``STEP``."""
    reference = opencv_solutions(H)
    moved = []
    for _ in range(tries):
        bump = rng.normal(size=(3, 3))
        bump *= STEP * np.abs(H).max() / np.abs(bump).max()
        moved.append(set_distance(opencv_solutions(H + bump), reference) / STEP)
    return max(moved)


def agreement(poses: int, distance_ratio: tuple[float, float], seed: int) -> dict:
    """Over ``poses`` random plane-induced H: how many OpenCV calls a rotation, the counts that
    differ, every set distance, and the worst error in units of the bound (1e-9 times the
    condition number, at least 1e-9)."""
    rng = np.random.default_rng(seed)
    rotations, count_mismatches, errors, worst = 0, 0, [], 0.0
    for _ in range(poses):
        H = plane_induced(rng, distance_ratio)
        ours, theirs = compiled_solutions(H), opencv_solutions(H)
        rotations += len(theirs) == 1
        if len(ours) != len(theirs):
            count_mismatches += 1
            continue
        errors.append(set_distance(ours, theirs))
        if errors[-1] > RELATIVE:  # only then is the condition number needed
            worst = max(worst, errors[-1] / (RELATIVE * max(1.0, condition_number(H, rng))))
    return {
        "rotations": rotations,
        "count_mismatches": count_mismatches,
        "errors": np.array(errors),
        "worst": worst,
    }


def test_ten_thousand_plane_induced_homographies_decompose_as_opencv_does():
    found = agreement(10_000, (0.02, 3.0), seed=0)
    assert found["count_mismatches"] == 0
    assert found["worst"] <= 1.0
    # measured (this seed): median 2.4e-15, 99th percentile 7.3e-13; 3 of the 10^4 above
    # 1e-9 (largest 6.1e-6), each with a condition number near 2e7
    assert np.percentile(found["errors"], 99) <= 1.45e-12
    assert np.sum(found["errors"] > RELATIVE) <= 6


def test_near_degenerate_homographies_agree_with_opencv_and_switch_to_a_rotation_alike():
    # |t| / d in [1e-4, 1e-2]: below about 7e-4 both call H a rotation (one solution)
    found = agreement(1000, (1e-4, 1e-2), seed=1)
    assert found["count_mismatches"] == 0 and found["rotations"] == 87  # this seed's draws
    assert found["errors"].max() <= 2.2e-10  # measured 1.1e-10


def test_a_rotation_gives_one_solution_and_the_planar_pose():
    H = K @ _rotation(np.array([0.0, 1.0, 0.0]), 0.2) @ np.linalg.inv(K)
    count, rotations, _, _ = kernels.solutions(kernels.euclidean(H, ALPHA_X))
    assert count == 1 and len(opencv_solutions(H)) == 1
    np.testing.assert_allclose(rotations[0], opencv_solutions(H)[0, :9].reshape(3, 3), atol=1e-14)


def _recorded_frames(starts: np.ndarray | None = None, **changes) -> list:
    """What the decomposition controller was given on every frame of noisy image runs
    (default: sigma 0.5 px with 10 % wrong matches, robust path; 4 runs from the Fig. 4
    start)."""
    settings = SimulationSettings(
        controller=make_controller("decomposition"),
        measurement="image",
        sigma_px=0.5,
        outlier_fraction=0.1,
        estimator="robust",
        duration_s=40.0,
    )
    chosen = np.broadcast_to(np.asarray(FIG4_START), (4, 3)) if starts is None else starts
    return frames_given(chosen, replace(settings, **changes))


def test_the_batched_step_chooses_as_the_per_run_reference_on_recorded_frames():
    frames = _recorded_frames()
    law = make_controller("decomposition")
    compared, position_gap, heading_gap = 0, 0.0, 0.0
    for frame in frames:
        runs = np.isfinite(frame.H).all((1, 2))
        matches = (frame.target_plane_px, frame.current_plane_px, frame.plane_inliers)
        batched = decompose_runs(frame.H, law.alpha_x, law.plane_normal, law.d, runs, matches)
        for run in np.flatnonzero(runs):
            used = frame.plane_inliers[run]
            reference = decompose(
                frame.H[run],
                law.alpha_x,
                law.plane_normal,
                law.d,
                frame.target_plane_px[run][used],
                frame.current_plane_px[run][used],
            )
            assert batched.chosen[run] == reference.chosen
            position = np.abs(batched.poses[run, :2] - reference.pose[:2]).max()
            position_gap = max(position_gap, position)
            heading_gap = max(heading_gap, abs(batched.poses[run, 2] - reference.pose[2]))
            compared += 1
    assert compared >= 4 * 300
    # measured: 1.7e-11 m and 7.6e-13 rad (the rounding of the singular value that scales H,
    # times the conditioning of the pose near the target), the same solution on every frame
    assert position_gap <= 3.4e-11 and heading_gap <= 1.5e-12


def test_the_batched_step_gives_the_reference_commands(monkeypatch):
    frames = _recorded_frames()

    def reference_poses(self, frame, runs):  # the per-run loop this step replaced
        poses = np.full((len(frame.h13), 3), np.nan)
        for run in np.flatnonzero(runs):
            used = frame.plane_inliers[run]
            found = decompose(
                frame.H[run],
                self.regulator.alpha_x,
                self.regulator.plane_normal,
                self.regulator.d,
                frame.target_plane_px[run][used],
                frame.current_plane_px[run][used],
            )
            poses[run] = found.pose
        return self._axle(poses), np.zeros(len(frame.h13), bool)

    law = make_controller("decomposition")
    context = SimulationSettings(controller=law).control_context()
    batched, reference = law.start(4, context), law.start(4, context)
    monkeypatch.setattr(reference, "_decomposed", reference_poses.__get__(reference))
    gap = 0.0
    for frame in frames:
        ours, theirs = batched.step(frame), reference.step(frame)
        np.testing.assert_array_equal(ours.status, theirs.status)
        gap = max(gap, np.abs(ours.v - theirs.v).max(), np.abs(ours.omega - theirs.omega).max())
    # measured: 1.2e-11 m/s or rad/s, above the 1e-12: the poses differ by the rounding
    # of the singular value that scales H (OpenCV's SVD; Jacobi rotations here), not the choice
    assert gap <= 2.38e-11


def test_wrong_choices_are_the_per_run_reference_on_recorded_frames():
    # plain DLT at 1 px over 150 s: near the target about a fifth of the choices are wrong
    frames = _recorded_frames(sigma_px=1.0, outlier_fraction=0.0, estimator="dlt", duration_s=150.0)
    law = make_controller("decomposition")
    far_m, far_rad = pose_regulation.WRONG_SOLUTION_M, pose_regulation.WRONG_SOLUTION_RAD
    flagged = 0
    for frame in frames:
        runs = np.isfinite(frame.H).all((1, 2))
        matches = (frame.target_plane_px, frame.current_plane_px, frame.plane_inliers)
        found = decompose_runs(frame.H, law.alpha_x, law.plane_normal, law.d, runs, matches)
        truth = frame.true_pose  # the camera sits on the axle in these runs
        wrong = kernels.wrong_choices(found.candidates, found.chosen, truth, far_m, far_rad)
        for run in np.flatnonzero(runs):
            candidates = found.candidates[run, : found.count[run]]
            nearest = candidates[np.argmin(np.hypot(*(candidates[:, :2] - truth[run, :2]).T))]
            off = candidates[found.chosen[run]] - nearest
            expected = np.hypot(off[0], off[1]) > far_m or abs(off[2]) > far_rad
            assert wrong[run] == expected
            flagged += expected
    assert flagged > 0  # the noisy frames include wrong choices


def test_a_run_decomposes_the_same_alone_and_in_any_batch():
    frame = _recorded_frames(starts_array(PAPER_STARTS), duration_s=16.0)[150]  # four poses
    law = make_controller("decomposition")
    runs = np.isfinite(frame.H).all((1, 2))
    matches = (frame.target_plane_px, frame.current_plane_px, frame.plane_inliers)
    together = decompose_runs(frame.H, law.alpha_x, law.plane_normal, law.d, runs, matches)
    order = np.array([3, 1, 0, 2])
    shuffled = decompose_runs(
        frame.H[order],
        law.alpha_x,
        law.plane_normal,
        law.d,
        runs[order],
        tuple(part[order] for part in matches),
    )
    for position, run in enumerate(order):
        alone = decompose_runs(
            frame.H[run : run + 1],
            law.alpha_x,
            law.plane_normal,
            law.d,
            runs[run : run + 1],
            tuple(part[run : run + 1] for part in matches),
        )
        for found, index in ((alone, 0), (shuffled, position)):
            np.testing.assert_array_equal(found.poses[index], together.poses[run])
            np.testing.assert_array_equal(found.candidates[index], together.candidates[run])
            assert found.chosen[index] == together.chosen[run]


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_nonfinite_homography_is_not_decomposed(bad):
    H = np.stack([np.eye(3), np.eye(3)])
    H[1, 0, 2] = bad
    found = decompose_runs(H, ALPHA_X, (0.0, -0.724, -0.69), 15.0, np.array([True, True]))
    assert found.count.tolist() == [1, 0] and found.chosen.tolist() == [0, -1]
    assert np.isfinite(found.poses[0]).all() and np.isnan(found.poses[1]).all()

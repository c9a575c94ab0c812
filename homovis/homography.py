"""Estimating H (``p_current ~ H p_target``) from matches, normalized by h22 as in eq. (2).

Three estimators, all returning H with h22 = 1:

* ``dlt``: the normalized direct linear transform (Hartley), vectorized over a
  batch of frames, with a mask of valid matches per frame;
* ``dlt_planar``: the same problem with row 2 fixed to (0, 1, 0) (eq. 2, planar
  motion and y0 = 0): six unknowns, linear least squares;
* ``find_homography_robust``: OpenCV's ``findHomography`` (USAC/MAGSAC++ by
  default, or RANSAC) for matches with outliers.  OpenCV fixes h33 = 1, which
  would hide one of the two controlled outputs; the result is renormalized by h22.

``planar_residual`` measures how far row 2 is from (0, 1, 0): zero for planar
motion with y0 = 0, so it flags a tilted camera or a wrong calibration.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from homovis.validation import InputError, require_points

# Smallest |h22| / ||H||_F accepted by the normalization; eq. (3) gives h22 = 1
# for every pose, so a tiny h22 means the estimate is wrong, not a pose.
H22_TOLERANCE = 1e-8
# A DLT system whose second-smallest singular value is below this fraction of the
# largest has a null space of dimension > 1: collinear or repeated points.
RANK_TOLERANCE = 1e-10
ROBUST_METHODS = {"usac": cv2.USAC_MAGSAC, "ransac": cv2.RANSAC}


class DegenerateMatchesError(ValueError):
    """The matches do not determine a homography (too few, collinear or repeated)."""


def normalize_by_h22(H: np.ndarray) -> np.ndarray:
    """H / h22 for a matrix or a stack (..., 3, 3); ``ValueError`` if h22 is (nearly) zero."""
    H = np.asarray(H, dtype=float)
    if H.shape[-2:] != (3, 3):
        raise InputError(f"H must have shape (..., 3, 3), got {H.shape}")
    if not np.all(np.isfinite(H)):
        raise InputError("H must be finite")
    h22 = H[..., 1, 1]
    scale = np.linalg.norm(H, axis=(-2, -1))
    bad = np.abs(h22) <= H22_TOLERANCE * scale
    if np.any(bad):
        worst = float(np.min(np.abs(h22) / np.where(scale > 0, scale, 1.0)))
        raise InputError(
            f"H cannot be normalized by h22: |h22|/||H|| = {worst:.3g} <= {H22_TOLERANCE:g}"
        )
    return H / h22[..., None, None]


def planar_residual(H: np.ndarray) -> np.ndarray:
    """||row 2 of H - (0, 1, 0)|| for h22-normalized H; shape (...)."""
    H = np.asarray(H, dtype=float)
    return np.linalg.norm(H[..., 1, :] - np.array([0.0, 1.0, 0.0]), axis=-1)


def apply(H: np.ndarray, points: np.ndarray) -> np.ndarray:
    """H applied to pixels: (..., 3, 3) and (..., n, 2) -> (..., n, 2)."""
    homogeneous = np.concatenate([points, np.ones(points.shape[:-1] + (1,))], -1)
    mapped = homogeneous @ np.swapaxes(H, -1, -2)
    return mapped[..., :2] / mapped[..., 2:3]


def dlt(
    target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """Normalized DLT over a batch: points (..., n, 2), mask (..., n) -> H (..., 3, 3), h22 = 1."""
    A, T1, T2 = _normalized_system(*_matches(target_px, current_px, mask))
    return _denormalize(_null_vector(A), T1, T2)


def dlt_planar(
    target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """Normalized DLT constrained to planar motion: row 2 of H is (0, h22, 0) (eq. 2).

    The two constraints h21 = h23 = 0 are linear in the entries of the normalized
    homography ``H' = T2 H T1^-1``, so the DLT is solved on their null space: 6
    degrees of freedom instead of 8, and three matches suffice.  Valid only when
    the true row 2 is (0, 1, 0): planar motion and y0 = 0.
    """
    p1, p2, w = _matches(target_px, current_px, mask, minimum=3)
    A, T1, T2 = _normalized_system(p1, p2, w)
    # Row 2 of H = T2^-1 H' T1: T2^-1 has row 2 (0, 1/s2, c2y); columns 0 and 2 of it vanish.
    inverse_row = np.linalg.inv(T2)[..., 1, :]  # (..., 3)
    constraints = (
        np.einsum("...k,...l->...kl", inverse_row, np.ones(3))[..., None] * T1[..., None, :, :]
    )
    constraints = np.stack([constraints[..., 0], constraints[..., 2]], -3)  # (..., 2, 3, 3)
    constraints = constraints.reshape(constraints.shape[:-2] + (9,))
    basis = np.swapaxes(np.linalg.svd(constraints)[2][..., 2:, :], -1, -2)  # (..., 9, 7)
    return _denormalize((basis @ _null_vector(A @ basis)[..., None])[..., 0], T1, T2)


@dataclass(frozen=True)
class RobustFit:
    """Result of ``find_homography_robust`` for one frame."""

    H: np.ndarray  # (3, 3), h22 = 1
    inliers: np.ndarray  # (n,) bool


def _opencv_fit(
    target_px: np.ndarray,
    current_px: np.ndarray,
    method: str,
    threshold_px: float,
    max_iterations: int,
    confidence: float,
) -> tuple[np.ndarray, np.ndarray]:
    """OpenCV's robust H and its inliers (n,) bool for one frame (points (n, 2))."""
    if method not in ROBUST_METHODS:
        raise InputError(f"method must be one of {sorted(ROBUST_METHODS)}, got {method!r}")
    p1, p2, _ = _matches(target_px, current_px, None)
    if p1.ndim != 2:
        raise InputError(f"robust fits take one frame, shape (n, 2); got {p1.shape}")
    H, inliers = cv2.findHomography(
        p1, p2, ROBUST_METHODS[method], threshold_px, maxIters=max_iterations, confidence=confidence
    )
    if H is None:
        raise DegenerateMatchesError(f"OpenCV found no homography ({method}) for {len(p1)} matches")
    return H, inliers.ravel().astype(bool)


def robust_inliers(
    target_px: np.ndarray,
    current_px: np.ndarray,
    method: str = "usac",
    threshold_px: float = 2.0,
    max_iterations: int = 2000,
    confidence: float = 0.999,
) -> np.ndarray:
    """The inliers (n,) bool of OpenCV's robust fit for one frame; at least 4, or
    DegenerateMatchesError.  ``homovis.vision`` refits H to them for all frames at once."""
    _, inliers = _opencv_fit(
        target_px, current_px, method, threshold_px, max_iterations, confidence
    )
    if inliers.sum() < 4:
        raise DegenerateMatchesError(f"OpenCV kept {int(inliers.sum())} inliers; 4 are needed")
    return inliers


def find_homography_robust(
    target_px: np.ndarray,
    current_px: np.ndarray,
    method: str = "usac",
    threshold_px: float = 2.0,
    max_iterations: int = 2000,
    confidence: float = 0.999,
    refine: bool = True,
) -> RobustFit:
    """OpenCV's robust fit for one frame (points (n, 2)), renormalized by h22.

    With ``refine`` (default) OpenCV only selects the inliers and H is re-fitted to
    them by ``dlt``: OpenCV's own final estimate is accurate to about 1e-6 relative
    even on exact matches, the DLT to machine precision.
    """
    options = (method, threshold_px, max_iterations, confidence)
    if not refine:
        H, inliers = _opencv_fit(target_px, current_px, *options)
        return RobustFit(normalize_by_h22(H), inliers)
    inliers = robust_inliers(target_px, current_px, *options)
    p1, p2 = np.asarray(target_px, dtype=float), np.asarray(current_px, dtype=float)
    return RobustFit(dlt(p1[inliers], p2[inliers]), inliers)


def _matches(
    target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None, minimum: int = 4
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validated points and a 0/1 weight per match; at least ``minimum`` valid matches per frame."""
    p1 = require_points("target_px", target_px)
    p2 = require_points("current_px", current_px)
    if p1.shape != p2.shape:
        raise InputError(
            f"target_px and current_px must have the same shape, got {p1.shape} and {p2.shape}"
        )
    if mask is None:
        w = np.ones(p1.shape[:-1])
    else:
        m = np.asarray(mask)
        if m.shape != p1.shape[:-1]:
            raise InputError(f"mask must have shape {p1.shape[:-1]}, got {m.shape}")
        w = m.astype(bool).astype(float)
    fewest = int(w.sum(-1).min()) if w.size else 0
    if fewest < minimum:
        raise DegenerateMatchesError(
            f"this estimator needs at least {minimum} matches, got {fewest}"
        )
    for name, points in (("target_px", p1), ("current_px", p2)):
        distinct = _distinct_count(points, w)
        if distinct < minimum:
            raise DegenerateMatchesError(
                f"{name} has only {distinct} distinct valid points in a frame; "
                f"at least {minimum} are needed"
            )
    return p1, p2, w


def _distinct_count(points: np.ndarray, w: np.ndarray) -> int:
    """Fewest distinct valid points (closer than 1e-9 px counts as the same) over the frames.

    Sorting x + iy (lexicographic) puts repeated points next to each other; masked
    points get far-apart sentinels so they never look repeated.
    """
    sentinel = 1e30 * (1.0 + np.arange(points.shape[-2]))
    keys = np.where(w > 0, points[..., 0] + 1j * points[..., 1], sentinel)
    repeated = np.abs(np.diff(np.sort(keys, axis=-1), axis=-1)) < 1e-9
    return int(((w > 0).sum(-1) - repeated.sum(-1)).min())


def hartley_normalization(points: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(..., 3, 3) similarity taking the valid points' centroid to 0, mean distance to sqrt(2)."""
    count = w.sum(-1)
    centroid = (points * w[..., None]).sum(-2) / count[..., None]
    distance = np.linalg.norm(points - centroid[..., None, :], axis=-1)
    mean_distance = (distance * w).sum(-1) / count
    if np.any(mean_distance <= 0):
        raise DegenerateMatchesError("all matches are at the same pixel")
    s = np.sqrt(2.0) / mean_distance
    T = np.zeros(points.shape[:-2] + (3, 3))
    T[..., 0, 0] = T[..., 1, 1] = s
    T[..., :2, 2] = -s[..., None] * centroid
    T[..., 2, 2] = 1.0
    return T


def _normalized_system(
    p1: np.ndarray, p2: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The DLT matrix A (..., 2n, 9) of the Hartley-normalized matches, with T1 and T2."""
    T1, T2 = hartley_normalization(p1, w), hartley_normalization(p2, w)
    q1, q2 = _transform(T1, p1), _transform(T2, p2)
    u1, v1, u2, v2 = q1[..., 0], q1[..., 1], q2[..., 0], q2[..., 1]
    zero, one = np.zeros_like(u1), np.ones_like(u1)
    rows_u = np.stack([u1, v1, one, zero, zero, zero, -u2 * u1, -u2 * v1, -u2], -1)
    rows_v = np.stack([zero, zero, zero, u1, v1, one, -v2 * u1, -v2 * v1, -v2], -1)
    A = np.concatenate([rows_u, rows_v], -2) * np.concatenate([w, w], -1)[..., None]
    return A, T1, T2


def _denormalize(h: np.ndarray, T1: np.ndarray, T2: np.ndarray) -> np.ndarray:
    """H = T2^-1 H' T1 from the 9 entries of H', normalized by h22."""
    Hn = h.reshape(h.shape[:-1] + (3, 3))
    return normalize_by_h22(np.linalg.solve(T2, Hn @ T1))


def _transform(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ np.swapaxes(T[..., :2, :2], -1, -2) + T[..., None, :2, 2]


def _null_vector(A: np.ndarray) -> np.ndarray:
    """Unit h minimizing |A h| for A (..., rows, k); error unless the minimizer is unique."""
    rows, columns = A.shape[-2:]
    if rows < columns:  # the reduced SVD would drop the null space
        A = np.concatenate([A, np.zeros(A.shape[:-2] + (columns - rows, columns))], -2)
    _, singular, vh = np.linalg.svd(A, full_matrices=False)
    ratio = singular[..., -2] / singular[..., 0]
    if np.any(ratio < RANK_TOLERANCE):
        raise DegenerateMatchesError(
            "the matches do not determine a homography: points collinear or repeated "
            f"(relative singular value {float(np.min(ratio)):.2g} < {RANK_TOLERANCE:g})"
        )
    return vh[..., -1, :]

"""Epipoles from plane parallax (Appendix A), vectorized over a batch of frames.

For a point off the plane seen at ``p1`` (target) and ``p2`` (current), the line
through ``p2`` and ``H p1`` is its epipolar line in the current image, so all such
lines meet at the current epipole ``e_c``.  The target epipole is the null vector
of ``F = [e_c]x H``, i.e. ``e_t ~ H^-1 e_c``.

The residual of a match under a candidate epipole ``e`` is the distance (px) of
``p2`` from the line through ``H p1`` and ``e``: it stays meaningful when ``e`` is
at infinity, and it weights each line by its parallax automatically (a line
through two close points turns a lot under noise, and is trusted less).  The
intersection is robust: MSAC over pairs of lines, then the inliers' least-squares
epipole (iteratively reweighted SVD, in Hartley-normalized coordinates: in raw
pixels the unit-norm solution is biased, by 0.7 deg in phi_t at 1.8 m from the
target under 0.3 px noise, enough to leave a 10 cm lateral error at the end).  Pairs are drawn
uniformly: drawing them in proportion to parallax, as the raw parallax suggests,
favours wrong matches, whose parallax is large.  Epipoles are homogeneous 3-vectors of
unit norm (the sign is arbitrary); they may lie at infinity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.homography import apply, hartley_normalization
from homovis.validation import InputError, require_count, require_points

DEFAULT_HYPOTHESES = 50
DEFAULT_INLIER_THRESHOLD_PX = 1.0


@dataclass(frozen=True)
class Epipoles:
    """Per frame (leading batch shape ``...``)."""

    current: np.ndarray  # e_c, (..., 3), unit norm
    target: np.ndarray  # e_t ~ H^-1 e_c, (..., 3), unit norm
    parallax_px: np.ndarray  # median |p2 - H p1| over the valid off-plane matches, (...)
    inliers: np.ndarray  # (..., m) bool, matches used in the final intersection


def parallax(H: np.ndarray, target_px: np.ndarray, current_px: np.ndarray) -> np.ndarray:
    """|p2 - H p1| per match, px: (..., 3, 3), (..., m, 2) -> (..., m)."""
    return np.linalg.norm(current_px - apply(H, target_px), axis=-1)


def estimate_epipoles(
    H: np.ndarray,
    target_px: np.ndarray,
    current_px: np.ndarray,
    mask: np.ndarray | None = None,
    rng: np.random.Generator | None = None,
    hypotheses: int = DEFAULT_HYPOTHESES,
    inlier_threshold_px: float | np.ndarray = DEFAULT_INLIER_THRESHOLD_PX,
    refinement_iterations: int = 2,
    hypothesis_draws: np.ndarray | None = None,
) -> Epipoles:
    """Robust e_c and e_t from off-plane matches (..., m, 2) and H (..., 3, 3), h22 = 1.

    ``inlier_threshold_px`` (a number, or one per frame) is the largest residual of an
    inlier.  The MSAC pairs are picked by uniforms in [0, 1) of shape (..., hypotheses, 2):
    ``hypothesis_draws`` if given (the simulation's per-run streams), else drawn from
    ``rng`` (default: a fixed seed, reproducible).
    """
    H, p1, p2, valid = _checked(H, target_px, current_px, mask)
    hypotheses = require_count("hypotheses", hypotheses, 1)
    threshold = np.broadcast_to(np.asarray(inlier_threshold_px, dtype=float), valid.shape[:-1])
    if not np.all(threshold > 0) or not np.all(np.isfinite(threshold)):
        raise InputError(f"inlier_threshold_px must be finite and > 0, got {inlier_threshold_px!r}")
    draws_shape = valid.shape[:-1] + (hypotheses, 2)
    if hypothesis_draws is None:
        draws = (rng if rng is not None else np.random.default_rng(0)).random(draws_shape)
    else:
        draws = np.asarray(hypothesis_draws, dtype=float)
    if draws.shape != draws_shape:
        raise InputError(f"hypothesis_draws must have shape {draws_shape}, got {draws.shape}")

    mapped = _homogeneous(apply(H, p1))  # H p1, (..., m, 3)
    seen = _homogeneous(p2)
    lines = _cross(seen, mapped)  # epipolar lines; e . line = 0 at the epipole
    usable = valid & (np.linalg.norm(lines[..., :2], axis=-1) > 0)
    current, inliers = _msac(lines, mapped, usable, threshold[..., None, None], draws)
    current = _refit(current, lines, mapped, seen, inliers, refinement_iterations)
    target = np.linalg.solve(H, current[..., None])[..., 0]
    target = target / np.linalg.norm(target, axis=-1, keepdims=True)
    median_parallax = _masked_median(np.linalg.norm(p2 - mapped[..., :2], axis=-1), valid)
    return Epipoles(current, target, median_parallax, inliers)


def _checked(
    H: np.ndarray, target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The inputs as arrays of matching shapes, with at least 2 valid matches per frame."""
    p1 = require_points("target_px", target_px)
    p2 = require_points("current_px", current_px)
    if p1.shape != p2.shape:
        raise InputError(
            f"target_px and current_px must have the same shape, got {p1.shape} and {p2.shape}"
        )
    H = np.asarray(H, dtype=float)
    if H.shape != p1.shape[:-2] + (3, 3):
        raise InputError(f"H must have shape {p1.shape[:-2] + (3, 3)}, got {H.shape}")
    valid = np.ones(p1.shape[:-1], bool) if mask is None else np.asarray(mask, bool)
    if valid.shape != p1.shape[:-1]:
        raise InputError(f"mask must have shape {p1.shape[:-1]}, got {valid.shape}")
    if int(valid.sum(-1).min(initial=p1.shape[-2])) < 2:
        raise InputError("the epipole needs at least 2 valid off-plane matches in every frame")
    return H, p1, p2, valid


def _msac(
    lines: np.ndarray,
    mapped: np.ndarray,
    usable: np.ndarray,
    threshold: np.ndarray,
    draws: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(epipole, inliers) of the best of the hypotheses: MSAC over pairs of distinct usable
    lines, drawn uniformly (usable indices first by a stable argsort, then two different
    positions among the first ``count``)."""
    order = np.argsort(~usable, axis=-1, kind="stable")
    count = np.maximum(usable.sum(-1), 2)[..., None]
    i = np.floor(draws[..., 0] * count).astype(int)
    j = np.floor(draws[..., 1] * (count - 1)).astype(int)
    j = j + (j >= i)
    first = np.take_along_axis(lines, np.take_along_axis(order, i, -1)[..., None], axis=-2)
    second = np.take_along_axis(lines, np.take_along_axis(order, j, -1)[..., None], axis=-2)
    candidates = _cross(first, second)  # (..., K, 3)
    residual = _distance_to_epipolar_line(candidates, mapped, lines)
    cost = np.where(usable[..., None, :], np.minimum(residual, threshold) ** 2, 0.0).sum(-1)
    best = np.argmin(cost, axis=-1)
    current = np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]
    best_residual = np.take_along_axis(residual, best[..., None, None], axis=-2)[..., 0, :]
    inliers = usable & (best_residual < threshold[..., 0, :])
    return current, np.where((inliers.sum(-1) < 2)[..., None], usable, inliers)


def _refit(
    current: np.ndarray,
    lines: np.ndarray,
    mapped: np.ndarray,
    seen: np.ndarray,
    inliers: np.ndarray,
    iterations: int,
) -> np.ndarray:
    """The inliers' least-squares epipole: minimize the squared distances of p2 and H p1 from
    a line through e, by iteratively reweighted least squares on e . line = 0, solved in
    Hartley-normalized coordinates (in pixels the unit-norm solution is biased)."""
    both = np.concatenate([seen[..., :2], mapped[..., :2]], -2)
    T = hartley_normalization(both, np.concatenate([inliers, inliers], -1).astype(float))
    normalized_lines = lines @ np.linalg.inv(T)
    for _ in range(iterations):
        spread = np.hypot(
            _join_norm(mapped, current[..., None, :]), _join_norm(seen, current[..., None, :])
        )
        weight = inliers / np.maximum(spread, 1e-12 * np.linalg.norm(lines, axis=-1).max())
        weighted = normalized_lines * weight[..., None]
        normal = np.swapaxes(weighted, -1, -2) @ weighted  # (..., 3, 3); its least eigenvector
        normalized = np.linalg.eigh(normal)[1][..., :, 0]
        current = np.linalg.solve(T, normalized[..., None])[..., 0]
        current = current / np.linalg.norm(current, axis=-1, keepdims=True)
    return current


def _homogeneous(points: np.ndarray) -> np.ndarray:
    return np.concatenate([points, np.ones(points.shape[:-1] + (1,))], -1)


def _distance_to_epipolar_line(
    epipoles: np.ndarray, mapped: np.ndarray, lines: np.ndarray
) -> np.ndarray:
    """Distance of p2 from the line through H p1 and each candidate epipole: (..., K, m).

    ``epipoles`` (..., K, 3); ``mapped`` = H p1 (..., m, 3) with third coordinate 1;
    ``lines`` = p2 x H p1 (..., m, 3).  The line through H p1 and e is (H p1) x e, and
    ((H p1) x e) . p2 = e . (p2 x H p1), so the numerator is one matrix product.
    """
    numerator = np.abs(epipoles @ np.swapaxes(lines, -1, -2))
    norm = _join_norm(mapped[..., None, :, :], epipoles[..., :, None, :])
    return numerator / np.where(norm > 0, norm, 1.0)


def _join_norm(points: np.ndarray, epipole: np.ndarray) -> np.ndarray:
    """|first two components of p x e| for points p = (x, y, 1): the line's normal length."""
    ex, ey, ez = epipole[..., 0], epipole[..., 1], epipole[..., 2]
    return np.hypot(points[..., 1] * ez - ey, ex - points[..., 0] * ez)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (numpy.cross without its axis bookkeeping)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack(
        np.broadcast_arrays(a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), -1
    )


def _masked_median(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Median over the last axis of the entries where ``mask``; NaN where there are none."""
    ordered = np.sort(np.where(mask, values, np.inf), axis=-1)
    count = mask.sum(-1)
    low = np.take_along_axis(ordered, np.maximum((count - 1) // 2, 0)[..., None], -1)[..., 0]
    high = np.take_along_axis(ordered, np.maximum(count // 2, 0)[..., None], -1)[..., 0]
    return np.where(count > 0, 0.5 * (low + high), np.nan)

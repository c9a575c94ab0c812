"""Compiled kernels of one vision frame (Numba): H by the normalized DLT (eq. 2), the
epipoles by plane parallax (Appendix A), frame by frame over a batch.

These are the only implementations: ``homovis.vision.homography.dlt``/``dlt_planar``,
``homovis.vision.epipoles.estimate_epipoles`` and ``homovis.vision.frame.measure`` validate their
inputs and call them.  A frame the maths cannot handle is not an exception here (a
compiled loop cannot stop half-way through a batch cleanly): every kernel returns a
failure code per frame, with one number for the message (``FAILURES``), and the
Python wrappers raise for it.  NumPy's per-call overhead (about 200 small operations a
frame) was what made a frame cost 7x ``cv2.findHomography``; the arithmetic is the
same, written as loops over the matches.

Conventions: points are pixels (n, 2) with a boolean mask of valid matches per frame;
H maps target to current pixels, ``p_current ~ H p_target``; epipoles are homogeneous
unit 3-vectors (the sign is arbitrary).
"""

from __future__ import annotations

import numpy as np

from homovis.core.angles import epipole_x_angle, phi_from_first_column, wrap_half_turn
from homovis.core.compiled import copy_into, jit

OK, TOO_FEW, REPEATED, COINCIDENT, RANK_DEFICIENT, H22_ZERO, NONFINITE = range(7)
FAILURES = {
    TOO_FEW: "this estimator needs at least {minimum} matches, got {info:.0f}",
    REPEATED: "the matches have only {info:.0f} distinct valid points in a frame; "
    "at least {minimum} are needed",
    COINCIDENT: "all matches are at the same pixel",
    RANK_DEFICIENT: "the matches do not determine a homography: points collinear or repeated "
    "(relative singular value {info:.2g} < {rank_tolerance:g})",
    H22_ZERO: "H cannot be normalized by h22: |h22|/||H|| = {info:.3g} <= {h22_tolerance:g}",
    NONFINITE: "{what} pixels must be finite where the mask is True",
}
INPUT_ERRORS = (H22_ZERO, NONFINITE)  # reported as InputError; the rest as degenerate matches
# Smallest |h22| / ||H||_F accepted by the normalization; eq. (3) gives h22 = 1
# for every pose, so a tiny h22 means the estimate is wrong, not a pose.
H22_TOLERANCE = 1e-8
# A DLT system whose second-smallest singular value is below this fraction of the
# largest has a null space of dimension > 1: collinear or repeated points.
RANK_TOLERANCE = 1e-10
# A normalized DLT system with this second-smallest / largest singular value or more is solved
# by the eigenvectors of A^T A (measured on 2000 random in-view frames: 0.06 at the least).
WELL_CONDITIONED = 1e-2
# Points closer than this [px] count as one point.
SAME_POINT_PX = 1e-9


@jit
def distinct_points(points: np.ndarray, valid: np.ndarray) -> int:
    """The number of distinct valid points (closer than ``SAME_POINT_PX`` counts as one).

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) [px].
    valid : numpy.ndarray of bool
        (n,).

    Returns
    -------
    int
    """
    index = np.flatnonzero(valid)
    ordered = index[np.argsort(points[index, 0], kind="mergesort")]
    repeated = np.zeros(len(ordered), np.bool_)
    for a in range(len(ordered)):
        b = a + 1
        while b < len(ordered) and points[ordered[b], 0] - points[ordered[a], 0] < SAME_POINT_PX:
            dx = points[ordered[b], 0] - points[ordered[a], 0]
            dy = points[ordered[b], 1] - points[ordered[a], 1]
            if not repeated[b] and np.hypot(dx, dy) < SAME_POINT_PX:
                repeated[b] = True
            b += 1
    return len(ordered) - int(repeated.sum())


@jit
def hartley(points: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, bool]:
    """Hartley's normalizing similarity of the valid points.

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) [px].
    valid : numpy.ndarray of bool
        (n,).

    Returns
    -------
    T : numpy.ndarray
        (3, 3): the valid points' centroid to 0, their mean distance from it to sqrt(2).
    ok : bool
        False when all valid points coincide.
    """
    count = 0.0
    cx = cy = 0.0
    for k in range(points.shape[0]):
        if valid[k]:
            count += 1.0
            cx += points[k, 0]
            cy += points[k, 1]
    cx, cy = cx / count, cy / count
    mean_distance = 0.0
    for k in range(points.shape[0]):
        if valid[k]:
            mean_distance += np.hypot(points[k, 0] - cx, points[k, 1] - cy)
    mean_distance /= count
    T = np.eye(3)
    if not mean_distance > 0:
        return T, False
    s = np.sqrt(2.0) / mean_distance
    T[0, 0] = T[1, 1] = s
    T[0, 2], T[1, 2] = -s * cx, -s * cy
    return T, True


@jit
def similarity_inverse(T: np.ndarray) -> np.ndarray:
    """T^-1 of a Hartley similarity (diag(s, s, 1) with a translation), in closed form.

    Parameters
    ----------
    T : numpy.ndarray
        (3, 3).

    Returns
    -------
    numpy.ndarray
        (3, 3).
    """
    inverse = np.eye(3)
    inverse[0, 0] = inverse[1, 1] = 1.0 / T[0, 0]
    inverse[0, 2], inverse[1, 2] = -T[0, 2] / T[0, 0], -T[1, 2] / T[0, 0]
    return inverse


@jit
def _dlt_rows(p1: np.ndarray, p2: np.ndarray, valid: np.ndarray, T1, T2) -> np.ndarray:
    """The DLT matrix (max(2n, 9), 9) of the valid Hartley-normalized matches (zero rows pad)."""
    count = int(valid.sum())
    A = np.zeros((max(2 * count, 9), 9))
    row = 0
    for k in range(p1.shape[0]):
        if not valid[k]:
            continue
        u1 = T1[0, 0] * p1[k, 0] + T1[0, 2]
        v1 = T1[1, 1] * p1[k, 1] + T1[1, 2]
        u2 = T2[0, 0] * p2[k, 0] + T2[0, 2]
        v2 = T2[1, 1] * p2[k, 1] + T2[1, 2]
        A[row, 0], A[row, 1], A[row, 2] = u1, v1, 1.0
        A[row, 6], A[row, 7], A[row, 8] = -u2 * u1, -u2 * v1, -u2
        A[row + 1, 3], A[row + 1, 4], A[row + 1, 5] = u1, v1, 1.0
        A[row + 1, 6], A[row + 1, 7], A[row + 1, 8] = -v2 * u1, -v2 * v1, -v2
        row += 2
    return A


@jit
def _dlt_normal(p1: np.ndarray, p2: np.ndarray, valid: np.ndarray, T1, T2) -> np.ndarray:
    """A^T A (9, 9) of ``_dlt_rows``, summed match by match without forming A.

    A match's two rows are (a, 0, -u2 a) and (0, a, -v2 a) with a = (u1, v1, 1), so its share
    is S = a a^T in the diagonal blocks 0 and 1, -u2 S and -v2 S in the blocks (0, 2) and
    (1, 2) (and their transposes), and (u2^2 + v2^2) S in block (2, 2)."""
    sums = np.zeros((4, 3, 3))  # the sums of S, u2 S, v2 S and (u2^2 + v2^2) S
    a = np.ones(3)
    for k in range(p1.shape[0]):
        if not valid[k]:
            continue
        a[0] = T1[0, 0] * p1[k, 0] + T1[0, 2]
        a[1] = T1[1, 1] * p1[k, 1] + T1[1, 2]
        u2 = T2[0, 0] * p2[k, 0] + T2[0, 2]
        v2 = T2[1, 1] * p2[k, 1] + T2[1, 2]
        square = u2 * u2 + v2 * v2
        for r in range(3):
            for c in range(r, 3):
                share = a[r] * a[c]
                sums[0, r, c] += share
                sums[1, r, c] += u2 * share
                sums[2, r, c] += v2 * share
                sums[3, r, c] += square * share
    normal = np.zeros((9, 9))
    for r in range(3):
        for c in range(r, 3):
            for rr, cc in ((r, c), (c, r)):
                normal[rr, cc] = normal[3 + rr, 3 + cc] = sums[0, r, c]
                normal[rr, 6 + cc] = normal[6 + cc, rr] = -sums[1, r, c]
                normal[3 + rr, 6 + cc] = normal[6 + cc, 3 + rr] = -sums[2, r, c]
                normal[6 + rr, 6 + cc] = sums[3, r, c]
    return normal


@jit
def _eigen_null_vector(normal: np.ndarray) -> tuple[np.ndarray, float]:
    """(unit h minimizing h^T N h, sqrt of N's second-smallest / largest eigenvalue) of a
    normal matrix N = A^T A: A's null vector and singular value ratio.  Its error is about
    eps / ratio^2, below 1e-12 from ``WELL_CONDITIONED`` on (three times faster than A's
    SVD); below that the caller takes ``_svd_null_vector``."""
    values, vectors = np.linalg.eigh(normal)
    return vectors[:, 0].copy(), np.sqrt(max(values[1], 0.0) / values[-1])


@jit
def _svd_null_vector(A: np.ndarray) -> tuple[np.ndarray, float]:
    """(unit h minimizing |A h|, second-smallest / largest singular value) by A's SVD, which
    resolves the ratio down to ``RANK_TOLERANCE``, for rows >= columns."""
    _, singular, vh = np.linalg.svd(A, full_matrices=False)
    return vh[-1].copy(), singular[-2] / singular[0]


@jit
def _planar_basis(T1: np.ndarray, T2: np.ndarray) -> np.ndarray:
    """(9, 7) basis of the normalized H' whose H = T2^-1 H' T1 has h21 = h23 = 0 (eq. 2)."""
    inverse_row = similarity_inverse(T2)[1]
    constraints = np.zeros((2, 9))
    for r, column in enumerate((0, 2)):
        for k in range(3):
            for m in range(3):
                constraints[r, 3 * k + m] = inverse_row[k] * T1[m, column]
    vh = np.linalg.svd(constraints)[2]
    return vh[2:].T.copy()


@jit
def dlt_frame(
    p1: np.ndarray, p2: np.ndarray, valid: np.ndarray, planar: bool
) -> tuple[np.ndarray, int, float]:
    """The normalized DLT of one frame's valid matches.

    Parameters
    ----------
    p1, p2 : numpy.ndarray
        (n, 2) target and current pixels [px].
    valid : numpy.ndarray of bool
        (n,).
    planar : bool
        Fix row 2 of H to (0, h22, 0), on the null space of those two constraints.

    Returns
    -------
    H : numpy.ndarray
        (3, 3), h22 = 1.
    code : int
        0, or the failure code (``FAILURES``).
    info : float
        The number the failure's message names.
    """
    H = np.full((3, 3), np.nan)
    minimum = 3 if planar else 4
    count = int(valid.sum())
    if count < minimum:
        return H, TOO_FEW, float(count)
    distinct = min(distinct_points(p1, valid), distinct_points(p2, valid))
    if distinct < minimum:
        return H, REPEATED, float(distinct)
    T1, ok1 = hartley(p1, valid)
    T2, ok2 = hartley(p2, valid)
    if not (ok1 and ok2):
        return H, COINCIDENT, 0.0
    normal = _dlt_normal(p1, p2, valid, T1, T2)
    if planar:
        basis = _planar_basis(T1, T2)
        x, ratio = _eigen_null_vector(basis.T @ normal @ basis)
        if ratio < WELL_CONDITIONED:
            x, ratio = _svd_null_vector(_dlt_rows(p1, p2, valid, T1, T2) @ basis)
        h = basis @ x
    else:
        h, ratio = _eigen_null_vector(normal)
        if ratio < WELL_CONDITIONED:
            h, ratio = _svd_null_vector(_dlt_rows(p1, p2, valid, T1, T2))
    if ratio < RANK_TOLERANCE:
        return H, RANK_DEFICIENT, ratio
    H = similarity_inverse(T2) @ h.reshape(3, 3) @ T1
    scale = np.sqrt((H**2).sum())
    if not np.abs(H[1, 1]) > H22_TOLERANCE * scale:
        return H, H22_ZERO, np.abs(H[1, 1]) / scale if scale > 0 else 0.0
    return H / H[1, 1], OK, 0.0


@jit
def dlt_batch(
    p1: np.ndarray, p2: np.ndarray, valid: np.ndarray, planar: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``dlt_frame`` over frames.

    Parameters
    ----------
    p1, p2 : numpy.ndarray
        (F, n, 2) [px].
    valid : numpy.ndarray of bool
        (F, n).
    planar : bool
        As for ``dlt_frame``.

    Returns
    -------
    H : numpy.ndarray
        (F, 3, 3).
    codes, infos : numpy.ndarray
        (F,) each.
    """
    frames = p1.shape[0]
    H = np.empty((frames, 3, 3))
    codes, infos = np.zeros(frames, np.int64), np.zeros(frames)
    for f in range(frames):
        estimate, codes[f], infos[f] = dlt_frame(p1[f], p2[f], valid[f], planar)
        copy_into(H[f], estimate)
    return H, codes, infos


@jit
def mapped_points(H: np.ndarray, points: np.ndarray) -> np.ndarray:
    """H p for pixels.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3).
    points : numpy.ndarray
        (n, 2) [px].

    Returns
    -------
    numpy.ndarray
        (n, 2) [px].
    """
    out = np.empty_like(points)
    for k in range(points.shape[0]):
        x, y = points[k, 0], points[k, 1]
        w = H[2, 0] * x + H[2, 1] * y + H[2, 2]
        out[k, 0] = (H[0, 0] * x + H[0, 1] * y + H[0, 2]) / w
        out[k, 1] = (H[1, 0] * x + H[1, 1] * y + H[1, 2]) / w
    return out


@jit
def transfer_distances(H: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """The transfer distance of each match, the parallax of an off-plane match.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3).
    p1, p2 : numpy.ndarray
        (n, 2) target and current pixels [px].

    Returns
    -------
    numpy.ndarray
        (n,) distance between p2 and H p1 [px].
    """
    mapped = mapped_points(H, p1)
    return np.hypot(p2[:, 0] - mapped[:, 0], p2[:, 1] - mapped[:, 1])


@jit
def _squared_join_norm(x: float, y: float, e0: float, e1: float, e2: float) -> float:
    """|first two components of (x, y, 1) x e|^2: the squared length of their line's normal."""
    a, b = y * e2 - e1, e0 - x * e2
    return a * a + b * b


@jit
def _join_norm(x: float, y: float, e0: float, e1: float, e2: float) -> float:
    """|first two components of (x, y, 1) x e|: the length of the normal of their line."""
    return np.sqrt(_squared_join_norm(x, y, e0, e1, e2))


@jit
def _squared_line_residuals(e0, e1, e2, mapped: np.ndarray, lines: np.ndarray, out) -> None:
    """Into ``out``: the squared distance of p2 from the line through H p1 and e, per match:
    (e . (p2 x H p1))^2 over the squared normal length of (H p1) x e (1 where that vanishes)."""
    for k in range(lines.shape[0]):
        squared_norm = _squared_join_norm(mapped[k, 0], mapped[k, 1], e0, e1, e2)
        numerator = e0 * lines[k, 0] + e1 * lines[k, 1] + e2 * lines[k, 2]
        out[k] = numerator * numerator / (squared_norm if squared_norm > 0 else 1.0)


@jit
def _usable_first(usable: np.ndarray) -> np.ndarray:
    """The indices of the usable lines in order, then the others in order: a stable argsort
    of ~usable, without compiling Numba's merge sort for it."""
    order, count = np.empty(len(usable), np.int64), 0
    for first in (True, False):
        for k in range(len(usable)):
            if usable[k] == first:
                order[count] = k
                count += 1
    return order


@jit
def _msac(
    lines: np.ndarray, mapped: np.ndarray, usable: np.ndarray, threshold: float, draws
) -> tuple[np.ndarray, np.ndarray]:
    """(epipole, inliers) of the best of the hypotheses: pairs of distinct usable lines,
    two different positions among the first ``count`` of the usable-first order, picked by
    the draws (K, 2) in [0, 1); cost sum of min(residual, threshold)^2 over usable lines
    (the first lowest cost wins, a NaN cost before any number, as ``np.argmin``)."""
    order = _usable_first(usable)
    count = max(int(usable.sum()), 2)
    best, best_cost, found_nan = np.zeros(3), np.inf, False
    squared, best_squared = np.empty(lines.shape[0]), np.zeros(lines.shape[0])
    ceiling = threshold * threshold
    for k in range(draws.shape[0]):
        i = int(np.floor(draws[k, 0] * count))
        j = int(np.floor(draws[k, 1] * (count - 1)))
        j += j >= i
        a, b = lines[order[i]], lines[order[j]]
        e0, e1, e2 = a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
        _squared_line_residuals(e0, e1, e2, mapped, lines, squared)
        cost = 0.0
        for m in range(lines.shape[0]):
            if usable[m]:
                cost += min(squared[m], ceiling)
        if not found_nan and (cost < best_cost or np.isnan(cost)):  # np.argmin's order
            best[0], best[1], best[2], best_cost = e0, e1, e2, cost
            for m in range(lines.shape[0]):
                best_squared[m] = squared[m]
            found_nan = np.isnan(cost)
    inliers = usable & (best_squared < ceiling)
    if inliers.sum() < 2:
        inliers = usable.copy()
    return best, inliers


@jit
def _refit(current, lines, mapped, seen, inliers, iterations: int) -> tuple[np.ndarray, bool]:
    """The inliers' least-squares epipole: iteratively reweighted least squares on
    e . line = 0, each line weighted by 1 / the spread of its two points from e, in
    Hartley-normalized coordinates of both point sets (in pixels the unit-norm solution is
    biased).  ok is False when all inlier points coincide."""
    T, ok = hartley(np.concatenate((seen, mapped)), np.concatenate((inliers, inliers)))
    if not ok:
        return current, False
    inverse = similarity_inverse(T)
    normalized = lines @ inverse
    floor = 0.0
    for k in range(lines.shape[0]):
        floor = max(floor, np.sqrt(lines[k, 0] ** 2 + lines[k, 1] ** 2 + lines[k, 2] ** 2))
    floor *= 1e-12
    normal = np.empty((3, 3))
    for _ in range(iterations):
        normal[:] = 0.0
        e0, e1, e2 = current[0], current[1], current[2]
        for k in range(lines.shape[0]):
            if not inliers[k]:
                continue
            spread = np.hypot(
                _join_norm(mapped[k, 0], mapped[k, 1], e0, e1, e2),
                _join_norm(seen[k, 0], seen[k, 1], e0, e1, e2),
            )
            weight = 1.0 / max(spread, floor) ** 2
            for r in range(3):
                for c in range(3):
                    normal[r, c] += weight * normalized[k, r] * normalized[k, c]
        current = inverse @ np.linalg.eigh(normal)[1][:, 0]
        current = current / np.sqrt((current**2).sum())
    return current, True


@jit
def masked_median(values: np.ndarray, valid: np.ndarray) -> float:
    """The median of the valid entries.

    Parameters
    ----------
    values : numpy.ndarray
        (n,).
    valid : numpy.ndarray of bool
        (n,).

    Returns
    -------
    float
        NaN if there are none.
    """
    chosen = values[valid]  # a copy, reordered below
    count = len(chosen)
    if count == 0:
        return np.nan
    lower = upper = _select(chosen, (count - 1) // 2)
    if count % 2 == 0:  # the next in order: the least of those after the lower one
        upper = chosen[count // 2]
        for m in range(count // 2 + 1, count):
            if _nan_last_less(chosen[m], upper):
                upper = chosen[m]
    return 0.5 * (lower + upper)


@jit
def _nan_last_less(a: float, b: float) -> bool:
    """a before b in ``numpy.sort``'s order, which puts NaN last."""
    return a < b or (b != b and a == a)


@jit
def _select(values: np.ndarray, k: int) -> float:
    """The k-th smallest of ``values`` in ``numpy.sort``'s order (Hoare's selection, in
    place: afterwards no entry after index k comes before it).  The median needs no full
    sort, and Numba's sort takes seconds to compile (docs/benchmarks.md, "Compile time")."""
    low, high = 0, len(values) - 1
    while low < high:
        pivot = values[(low + high) // 2]
        i, j = low, high
        while i <= j:
            while _nan_last_less(values[i], pivot):
                i += 1
            while _nan_last_less(pivot, values[j]):
                j -= 1
            if i <= j:
                values[i], values[j] = values[j], values[i]
                i, j = i + 1, j - 1
        if k <= j:
            high = j
        elif k >= i:
            low = i
        else:
            return values[k]
    return values[k]


@jit
def noise_adapted_batch(H, p1, p2, valid, inliers, threshold_px: float, widening) -> None:
    """In place: each frame's robust inliers widened to follow its own pixel noise
    (``homovis.vision.homography.noise_adapted`` gives the rule).

    Parameters
    ----------
    H : numpy.ndarray
        (F, 3, 3) each frame's robust fit.
    p1 : numpy.ndarray
        (F, n, 2) target pixels [px], or (1, n, 2): one target image for every frame.
    p2 : numpy.ndarray
        (F, n, 2) current pixels [px].
    valid : numpy.ndarray of bool
        (F, n) the matches the fit was given (the median runs over these).
    inliers : numpy.ndarray of bool
        (F, n) the fit's inliers, replaced where the noise widens the threshold.
    threshold_px : float
        The fit's threshold [px].
    widening : tuple of float
        (standard deviations kept, Rayleigh median ratio, largest widening factor) [-].
    """
    sigmas, rayleigh_median, max_widening = widening
    for f in range(p2.shape[0]):
        target = p1[0] if p1.shape[0] == 1 else p1[f]
        distance = transfer_distances(H[f], target, p2[f])
        widened = sigmas * (masked_median(distance, valid[f]) / rayleigh_median)
        if widened > max_widening * threshold_px:
            widened = max_widening * threshold_px
        if widened > threshold_px:  # False for a NaN median: the fit's inliers stay
            for k in range(p2.shape[1]):
                inliers[f, k] = valid[f, k] and distance[k] < widened


@jit
def epipoles_frame(H, q1, q2, valid, threshold: float, draws, iterations: int):
    """The epipoles of one frame (Appendix A): the lines through p2 and H p1 meet at e_c;
    MSAC over pairs of lines, then the reweighted refit; e_t ~ H^-1 e_c.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3), h22 = 1.
    q1, q2 : numpy.ndarray
        (m, 2) off-plane target and current pixels [px].
    valid : numpy.ndarray of bool
        (m,).
    threshold : float
        Inlier threshold [px].
    draws : numpy.ndarray
        (hypotheses, 2) uniforms that pick the pairs.
    iterations : int
        Refit passes.

    Returns
    -------
    e_c, e_t : numpy.ndarray
        (3,) unit homogeneous.
    parallax : float
        Median parallax [px].
    inliers : numpy.ndarray of bool
        (m,).
    code : int
        0, or the failure code.
    """
    mapped = mapped_points(H, q1)
    lines = np.empty((q1.shape[0], 3))
    for k in range(q1.shape[0]):  # p2 x H p1 (an array assignment costs seconds to compile)
        lines[k, 0] = q2[k, 1] - mapped[k, 1]
        lines[k, 1] = mapped[k, 0] - q2[k, 0]
        lines[k, 2] = q2[k, 0] * mapped[k, 1] - q2[k, 1] * mapped[k, 0]
    usable = valid & (np.hypot(lines[:, 0], lines[:, 1]) > 0)
    current, inliers = _msac(lines, mapped, usable, threshold, draws)
    current, ok = _refit(current, lines, mapped, q2, inliers, iterations)
    target = np.linalg.solve(H, current)
    target = target / np.sqrt((target**2).sum())
    parallax = np.hypot(q2[:, 0] - mapped[:, 0], q2[:, 1] - mapped[:, 1])
    return current, target, masked_median(parallax, valid), inliers, OK if ok else COINCIDENT


@jit
def epipoles_batch(H, q1, q2, valid, thresholds, draws, iterations: int):
    """``epipoles_frame`` over frames (leading axis F).

    Parameters
    ----------
    H, q1, q2, valid, thresholds, draws
        Those of ``epipoles_frame`` with F frames first (``thresholds`` one per frame).
    iterations : int
        Refit passes.

    Returns
    -------
    e_c, e_t : numpy.ndarray
        (F, 3).
    parallax : numpy.ndarray
        (F,) [px].
    inliers : numpy.ndarray of bool
        (F, m).
    codes : numpy.ndarray
        (F,).
    """
    frames, m = q1.shape[0], q1.shape[1]
    current, target = np.empty((frames, 3)), np.empty((frames, 3))
    parallax, inliers = np.empty(frames), np.zeros((frames, m), np.bool_)
    codes = np.zeros(frames, np.int64)
    for f in range(frames):
        e_c, e_t, parallax[f], chosen, codes[f] = epipoles_frame(
            H[f], q1[f], q2[f], valid[f], thresholds[f], draws[f], iterations
        )
        copy_into(current[f], e_c)
        copy_into(target[f], e_t)
        copy_into(inliers[f], chosen)
    return current, target, parallax, inliers, codes


@jit
def _masked_copy(points: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, bool]:
    """(points with the masked-out entries set to 0, all valid entries finite)."""
    out = np.zeros_like(points)
    finite = True
    for k in range(points.shape[0]):
        if valid[k]:
            out[k, 0], out[k, 1] = points[k, 0], points[k, 1]
            finite = finite and np.isfinite(points[k, 0]) and np.isfinite(points[k, 1])
    return out, finite


@jit
def planar_residuals(H: np.ndarray) -> np.ndarray:
    """||row 2 of H - (0, 1, 0)|| per frame.

    Parameters
    ----------
    H : numpy.ndarray
        (F, 3, 3), h22 = 1.

    Returns
    -------
    numpy.ndarray
        (F,) [-].
    """
    out = np.empty(H.shape[0])
    for f in range(H.shape[0]):
        out[f] = np.sqrt(H[f, 1, 0] ** 2 + (H[f, 1, 1] - 1.0) ** 2 + H[f, 1, 2] ** 2)
    return out


@jit
def _angles(H, e_c, e_t, parallax_px, rms, alpha_x, parallax_to_noise, parallax_floor_px):
    """(phi, phi_t, reliable) of one frame: phi_t = -arctan(e_tx / alpha_x) and phi from the
    epipoles while the parallax is at least max(floor, parallax_to_noise x plane RMS),
    else from H's first column (``homovis.core.angles``)."""
    phi_t = -epipole_x_angle(e_t[0], e_t[2], alpha_x)
    reliable = parallax_px >= max(parallax_floor_px, parallax_to_noise * rms)
    if reliable:
        phi = wrap_half_turn(epipole_x_angle(e_c[0], e_c[2], alpha_x) + phi_t)
    else:
        phi = phi_from_first_column(H[0, 0], H[2, 0], alpha_x)
    return phi, phi_t, reliable


@jit
def frame_into(matches, planar, alpha_x, thresholds, iterations, estimates):
    """One frame of ``frame_batch``: H, the epipoles and the angles of one set of matches.

    Parameters
    ----------
    matches : tuple
        (p1, p2, plane_valid, q1, q2, off_valid, draws): the frame's (n, 2) plane and (m, 2)
        off-plane matches [px] with their (n,) and (m,) masks, and its (hypotheses, 2)
        uniforms.
    planar, alpha_x, thresholds, iterations
        As for ``frame_batch``.
    estimates : tuple
        (H (3, 3), e_c (3,), e_t (3,), epipole inliers (m,)), written where the frame gets
        that far (left as they were otherwise).

    Returns
    -------
    tuple
        (rms [px], parallax [px], phi, phi_t [rad], reliable, code, info); NaN where the
        frame does not get that far.
    """
    p1, p2, plane_valid, q1, q2, off_valid, draws = matches
    H, current, target, inliers = estimates
    ratio, floor_px, parallax_to_noise, parallax_floor_px = thresholds
    nan = np.nan
    a1, ok1 = _masked_copy(p1, plane_valid)
    a2, ok2 = _masked_copy(p2, plane_valid)
    b1, ok3 = _masked_copy(q1, off_valid)
    b2, ok4 = _masked_copy(q2, off_valid)
    if not (ok1 and ok2 and ok3 and ok4):
        return nan, nan, nan, nan, False, NONFINITE, 0.0 if not (ok1 and ok2) else 1.0
    estimate, code, info = dlt_frame(a1, a2, plane_valid, planar)
    copy_into(H, estimate)
    if code != OK:
        return nan, nan, nan, nan, False, code, info
    residual = transfer_distances(H, a1, a2)[plane_valid]
    rms = np.sqrt((residual**2).sum() / len(residual))
    threshold = max(floor_px, ratio * rms)
    e_c, e_t, parallax, chosen, code = epipoles_frame(
        H, b1, b2, off_valid, threshold, draws, iterations
    )
    copy_into(current, e_c)
    copy_into(target, e_t)
    copy_into(inliers, chosen)
    phi, phi_t, reliable = _angles(
        H, current, target, parallax, rms, alpha_x, parallax_to_noise, parallax_floor_px
    )
    return rms, parallax, phi, phi_t, reliable, code, info


@jit
def frame_batch(
    p1, p2, plane_valid, q1, q2, off_valid, planar, draws, alpha_x, thresholds, iterations
):
    """The front end over frames (leading axis F): H (``dlt_frame`` on ``plane_valid``), the
    plane matches' RMS residual, the epipoles with an inlier threshold of
    max(floor, ratio x RMS), and the angles.

    The target points p1, q1 have F frames or one (shared by every frame).  Masked-out
    points are ignored (any value, NaN too); a valid non-finite point is code NONFINITE with
    info 0 (plane) or 1 (off-plane).

    Parameters
    ----------
    p1, p2 : numpy.ndarray
        (F or 1, n, 2) and (F, n, 2) plane matches [px].
    plane_valid : numpy.ndarray of bool
        (F, n).
    q1, q2 : numpy.ndarray
        (F or 1, m, 2) and (F, m, 2) off-plane matches [px].
    off_valid : numpy.ndarray of bool
        (F, m).
    planar : bool
        The planar-motion DLT.
    draws : numpy.ndarray
        (F, hypotheses, 2) uniforms for the epipole fit.
    alpha_x : float
        Focal length [px].
    thresholds : tuple of float
        (epipole threshold ratio [-], its floor [px], parallax-to-noise ratio [-], parallax
        floor [px]).
    iterations : int
        Epipole refit passes.

    Returns
    -------
    tuple
        H (F, 3, 3), rms (F,) [px], e_c, e_t (F, 3), parallax (F,) [px], epipole inliers
        (F, m), phi, phi_t (F,) [rad], reliable (F,), codes, infos (F,).
    """
    frames, m = p2.shape[0], q2.shape[1]
    H = np.full((frames, 3, 3), np.nan)
    rms, parallax = np.full(frames, np.nan), np.full(frames, np.nan)
    current, target = np.full((frames, 3), np.nan), np.full((frames, 3), np.nan)
    phi, phi_t = np.full(frames, np.nan), np.full(frames, np.nan)
    inliers = np.zeros((frames, m), np.bool_)
    reliable = np.zeros(frames, np.bool_)
    codes, infos = np.zeros(frames, np.int64), np.zeros(frames)
    for f in range(frames):
        shared = 0 if p1.shape[0] == 1 else f  # one target image for every frame, or one each
        estimates = (H[f], current[f], target[f], inliers[f])
        values = frame_into(
            (p1[shared], p2[f], plane_valid[f], q1[shared], q2[f], off_valid[f], draws[f]),
            planar,
            alpha_x,
            thresholds,
            iterations,
            estimates,
        )
        rms[f], parallax[f], phi[f], phi_t[f], reliable[f], codes[f], infos[f] = values
    return H, rms, current, target, parallax, inliers, phi, phi_t, reliable, codes, infos

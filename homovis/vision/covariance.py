"""How well a frame's plane matches determine H: first-order covariance and the pixel noise.

H (``p_current ~ H p_target``, h22 = 1) has eight free entries, theta = (h11, h12, h13, h21,
h23, h31, h32, h33).  With the target image held fixed and isotropic noise of standard deviation
sigma on each current pixel, the least-squares fit's error has, to first order, the covariance
sigma^2 (J^T J)^-1, where J (2n x 8) is the Jacobian of the transferred points H p_i with
respect to theta (Hartley & Zisserman, *Multiple View Geometry*, 2nd ed., Sec. 5.2).  It
depends on how many plane points are seen and how they are spread: a frame that sees half the
plane in one corner of the image measures h13 and h33 much worse than one that sees all of it.

The noise itself comes from the fit's residual.  Each match's residual q_i - H p_i carries
the current pixel's noise and the target pixel's, the latter scaled by the local Jacobian
A_i = d(H p)/dp of the transfer; the fit absorbs eight of the 2n degrees of freedom.  So
E[sum |r_i|^2] = sigma^2 (1 - 8 / 2n) sum_i (2 + ||A_i||_F^2) when both images have the same
noise: about 4 sigma^2 (1 - 4/n) per match next to the target (H = I), less far away, where H
shrinks the target image (``pixel_noise``).
"""

from __future__ import annotations

import numpy as np

from homovis.core.compiled import jit

# The order of theta, H's free entries (row, column), h22 = 1 excluded.
ENTRIES = ((0, 0), (0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1), (2, 2))
H11, H13, H31, H33 = (ENTRIES.index(entry) for entry in ((0, 0), (0, 2), (2, 0), (2, 2)))
FREE_ENTRIES = len(ENTRIES)
# A pivot of the Jacobi-scaled J^T J's Cholesky factor at most this: the matches do not fix H
PIVOT_FLOOR = 1e-10
# where the entry (i, j) of p p^T (p = (x, y, 1), i <= j) sits in its upper triangle's order
MOMENT_INDEX = ((0, 1, 2), (1, 3, 4), (2, 4, 5))


def _transfer(H: np.ndarray, target_px: np.ndarray, valid: np.ndarray):
    """(u, v, w, x, y, seen) of H p for every match, zero where not ``seen``."""
    seen = valid & np.isfinite(target_px).all(-1)
    x, y = (np.where(seen, target_px[..., i], 0.0) for i in (0, 1))
    rows = [H[..., None, i, 0] * x + H[..., None, i, 1] * y + H[..., None, i, 2] for i in (0, 1, 2)]
    w = np.where(seen, rows[2], 1.0)
    seen &= np.abs(w) > 0.0
    w = np.where(seen, w, 1.0)
    return rows[0] / w, rows[1] / w, w, x, y, seen


def homography_information(
    H: np.ndarray, target_px: np.ndarray, valid: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """J^T J of the transfer H p over each frame's valid plane matches (module docstring).

    Parameters
    ----------
    H : numpy.ndarray
        (..., 3, 3), h22 = 1.
    target_px : numpy.ndarray
        (..., n, 2) the plane points in the target image [px] (centred coordinates, as H).
    valid : numpy.ndarray of bool
        (..., n) the matches H was fitted to.

    Returns
    -------
    information : numpy.ndarray
        (..., 8, 8) J^T J in the order of ``ENTRIES`` [1/px^2 times the entries' units].
    jacobian_norms : numpy.ndarray
        (..., n) ||A_i||_F^2 of each match's transfer Jacobian d(H p)/dp [-] (0 where not valid).
    """
    u, v, w, x, y, seen = _transfer(H, target_px, valid)
    zero = np.zeros_like(x)
    one = np.where(seen, 1.0, 0.0)
    by_u = np.stack([x, y, one, zero, zero, -u * x, -u * y, -u * one], -1) / w[..., None]
    by_v = np.stack([zero, zero, zero, x, one, -v * x, -v * y, -v * one], -1) / w[..., None]
    information = np.swapaxes(by_u, -1, -2) @ by_u + np.swapaxes(by_v, -1, -2) @ by_v
    # A = (H[:2, :2] - (u, v)^T H[2, :2]) / w, its squared Frobenius norm
    norms = sum(
        ((H[..., None, i, j] - m * H[..., None, 2, j]) / w) ** 2
        for i, m in ((0, u), (1, v))
        for j in (0, 1)
    )
    return information, np.where(seen, norms, 0.0)


def pixel_noise(rms_px: np.ndarray, jacobian_norms: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """The per-axis pixel noise sigma that explains a plane fit's RMS residual, both images
    equally noisy (module docstring).

    Parameters
    ----------
    rms_px : numpy.ndarray
        (...) the RMS of |q_i - H p_i| over the fitted matches [px].
    jacobian_norms : numpy.ndarray
        (..., n) from ``homography_information``.
    valid : numpy.ndarray of bool
        (..., n) the fitted matches.

    Returns
    -------
    numpy.ndarray
        (...) sigma [px]; NaN where fewer than five matches leave no residual to read.
    """
    count = valid.sum(-1)
    spread = np.sum(np.where(valid, 2.0 + jacobian_norms, 0.0), -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        expected = spread * (1.0 - FREE_ENTRIES / (2.0 * count)) / count  # per unit sigma^2
        return np.where(count > FREE_ENTRIES / 2, rms_px / np.sqrt(expected), np.nan)


def output_covariance(
    H: np.ndarray, information: np.ndarray, sigma_px: np.ndarray, alpha_x: float
) -> np.ndarray:
    """The covariance of the fitted h13, h33 and of phi from H's first column
    (``homovis.core.angles.phi_from_first_column``), from the current image's noise alone.

    Parameters
    ----------
    H : numpy.ndarray
        (..., 3, 3), h22 = 1, the fitted H.
    information : numpy.ndarray
        (..., 8, 8) from ``homography_information``.
    sigma_px : numpy.ndarray
        (...) the current image's per-axis noise [px].
    alpha_x : float
        The focal length phi assumes [px].

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) of (h13 [px], h33 [-], phi [rad]); NaN where the matches do not determine H.
    """
    # Jacobi scaling first: theta's entries differ by px^2 in scale (h31 against h13)
    diagonal = np.diagonal(information, axis1=-2, axis2=-1)
    finite = np.isfinite(information).all((-2, -1)) & (diagonal > 0).all(-1)
    scale = np.where(finite[..., None], 1.0 / np.sqrt(np.where(diagonal > 0, diagonal, 1.0)), 1.0)
    scaled = np.where(finite[..., None, None], information, np.eye(FREE_ENTRIES))
    scaled = scaled * scale[..., :, None] * scale[..., None, :]
    # positive definite, and every pivot of its Cholesky factor above PIVOT_FLOOR
    finite &= np.linalg.eigvalsh(scaled)[..., 0] > 0.0
    safe = np.where(finite[..., None, None], scaled, np.eye(FREE_ENTRIES))
    pivots = np.diagonal(np.linalg.cholesky(safe), axis1=-2, axis2=-1) ** 2
    finite &= (pivots > PIVOT_FLOOR).all(-1)
    inverse = np.linalg.inv(np.where(finite[..., None, None], scaled, np.eye(FREE_ENTRIES)))
    inverse = inverse * scale[..., :, None] * scale[..., None, :]
    # the outputs' gradients in theta: h13, h33, and phi = atan2(-alpha_x h31, h11)
    gradients = np.zeros(H.shape[:-2] + (3, FREE_ENTRIES))
    gradients[..., 0, H13], gradients[..., 1, H33] = 1.0, 1.0
    sine, cosine = -alpha_x * H[..., 2, 0], H[..., 0, 0]
    radius = sine**2 + cosine**2
    gradients[..., 2, H11] = -sine / radius
    gradients[..., 2, H31] = -alpha_x * cosine / radius
    covariance = gradients @ inverse @ np.swapaxes(gradients, -1, -2)
    covariance = covariance * (np.asarray(sigma_px, float) ** 2)[..., None, None]
    return np.where(finite[..., None, None], covariance, np.nan)


@jit
def _accumulate(H, target_px, valid, moments) -> tuple[int, float]:
    """Over one frame's valid matches, the moments J^T J is made of (``_information``) into
    ``moments``; (count, sum of 2 + ||A||^2)."""
    moments[:] = 0.0
    count, spread = 0, 0.0
    for k in range(len(valid)):
        x, y = target_px[k, 0], target_px[k, 1]
        w = H[2, 0] * x + H[2, 1] * y + H[2, 2]
        if not valid[k] or not (np.isfinite(x) and np.isfinite(y)) or w == 0.0:
            continue
        inverse = 1.0 / w
        u = (H[0, 0] * x + H[0, 1] * y + H[0, 2]) * inverse
        v = (H[1, 0] * x + H[1, 1] * y + H[1, 2]) * inverse
        weight = inverse * inverse
        # w^-2 c p p^T's upper triangle (p = (x, y, 1)) for c = 1, -u, u^2, -v, v^2
        for a, factor in enumerate(
            (weight, -u * weight, u * u * weight, -v * weight, v * v * weight)
        ):
            moments[a, 0] += factor * x * x
            moments[a, 1] += factor * x * y
            moments[a, 2] += factor * x
            moments[a, 3] += factor * y * y
            moments[a, 4] += factor * y
            moments[a, 5] += factor
        # ||A||^2, A = (H[:2, :2] - (u, v)^T H[2, :2]) / w
        norm = (H[0, 0] - u * H[2, 0]) ** 2 + (H[0, 1] - u * H[2, 1]) ** 2
        norm += (H[1, 0] - v * H[2, 0]) ** 2 + (H[1, 1] - v * H[2, 1]) ** 2
        count += 1
        spread += 2.0 + norm * weight
    return count, spread


@jit
def _information(moments, information) -> None:
    """J^T J's lower triangle from the moments sum w^-2 c p p^T, c = 1, -u, u^2, -v, v^2: the
    row of u is (p, 0, 0, -u p) / w and that of v (0, 0, 0, x, 1, -v p) / w in theta's order."""
    information[:] = 0.0
    for a in range(3):
        for b in range(a + 1):
            m = MOMENT_INDEX[b][a]
            information[a, b] = moments[0, m]  # h1j with h1j
            information[5 + a, b] = moments[1, MOMENT_INDEX[min(a, b)][max(a, b)]]
            information[5 + a, 5 + b] = moments[2, m] + moments[4, m]  # h3j with h3j
    for b in range(3):
        for a in range(b + 1, 3):
            information[5 + b, a] = moments[1, MOMENT_INDEX[b][a]]  # h3j with h1k
    # h21, h23 (q = (x, 1): p's entries 0 and 2) with themselves and with h3j
    for a, pa in ((0, 0), (1, 2)):
        for b, pb in ((0, 0), (1, 2)):
            if b <= a:
                information[3 + a, 3 + b] = moments[0, MOMENT_INDEX[min(pa, pb)][max(pa, pb)]]
        for c in range(3):
            information[5 + c, 3 + a] = moments[3, MOMENT_INDEX[min(pa, c)][max(pa, c)]]


@jit
def _scaled_cholesky(information, scale) -> bool:
    """The Jacobi-scaled J^T J's Cholesky factor L in place of its lower triangle, ``scale``
    its 1 / sqrt(diagonal); False where a pivot is at most ``PIVOT_FLOOR``, as in
    ``output_covariance``."""
    for a in range(FREE_ENTRIES):
        if not information[a, a] > 0.0:
            return False
        scale[a] = 1.0 / np.sqrt(information[a, a])
    for a in range(FREE_ENTRIES):
        for b in range(a + 1):
            information[a, b] *= scale[a] * scale[b]
    for j in range(FREE_ENTRIES):
        pivot = information[j, j]
        for k in range(j):
            pivot -= information[j, k] ** 2
        if not pivot > PIVOT_FLOOR:
            return False
        information[j, j] = np.sqrt(pivot)
        for i in range(j + 1, FREE_ENTRIES):
            total = information[i, j]
            for k in range(j):
                total -= information[i, k] * information[j, k]
            information[i, j] = total / information[j, j]
    return True


@jit
def _output_block(H, alpha_x: float, factor, scale, solved, out) -> None:
    """G (J^T J)^-1 G^T's upper triangle into ``out``, G the outputs' gradients (scaled), by
    forward substitution in the Cholesky ``factor``."""
    solved[:] = 0.0
    solved[H13, 0], solved[H33, 1] = scale[H13], scale[H33]
    sine, cosine = -alpha_x * H[2, 0], H[0, 0]
    radius = sine**2 + cosine**2
    solved[H11, 2] = -sine / radius * scale[H11]
    solved[H31, 2] = -alpha_x * cosine / radius * scale[H31]
    for column in range(3):
        for i in range(FREE_ENTRIES):
            total = solved[i, column]
            for k in range(i):
                total -= factor[i, k] * solved[k, column]
            solved[i, column] = total / factor[i, i]
    k = 0
    for i in range(3):
        for j in range(i, 3):
            total = 0.0
            for a in range(FREE_ENTRIES):
                total += solved[a, i] * solved[a, j]
            out[k] = total
            k += 1


@jit
def frame_noise_batch(H, target_px, valid, rms_px, alpha_x: float, floor_px: float, out) -> None:
    """``pixel_noise`` (at least ``floor_px``, 0 where unknown) and ``output_covariance`` at it,
    its upper triangle row by row, for every frame, compiled.

    Parameters
    ----------
    H : numpy.ndarray
        (R, 3, 3), h22 = 1.
    target_px : numpy.ndarray
        (R, n, 2) [px].
    valid : numpy.ndarray of bool
        (R, n).
    rms_px : numpy.ndarray
        (R,) the fits' RMS residuals [px].
    alpha_x : float
        [px].
    floor_px : float
        The least sigma [px] (a frame without a residual to read gets it).
    out : tuple of numpy.ndarray
        Written: sigma (R,) [px] and the (h13, h33, phi) covariance (R, 6) at it (NaN where the
        matches do not determine H).
    """
    sigma_out, block_out = out
    information, moments = np.empty((FREE_ENTRIES, FREE_ENTRIES)), np.empty((5, 6))
    scale, solved = np.empty(FREE_ENTRIES), np.empty((FREE_ENTRIES, 3))
    for r in range(len(H)):
        count, spread = _accumulate(H[r], target_px[r], valid[r], moments)
        _information(moments, information)
        sigma = 0.0
        if count > FREE_ENTRIES / 2:
            sigma = rms_px[r] / np.sqrt(spread * (1.0 - FREE_ENTRIES / (2.0 * count)) / count)
        sigma_out[r] = max(sigma if sigma == sigma else 0.0, floor_px)
        block_out[r] = np.nan
        if np.isfinite(information).all() and _scaled_cholesky(information, scale):
            _output_block(H[r], alpha_x, information, scale, solved, block_out[r])
            block_out[r] *= sigma_out[r] ** 2

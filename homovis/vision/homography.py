"""Estimating H (``p_current ~ H p_target``) from matches, normalized by h22 as in eq. (2).

Three estimators, all returning H with h22 = 1:

* ``dlt``: the normalized direct linear transform (Hartley), over a batch of frames,
  with a mask of valid matches per frame (compiled: ``homovis.vision.kernels``);
* ``dlt_planar``: the same problem with row 2 fixed to (0, 1, 0) (eq. 2, planar
  motion and y0 = 0): six unknowns, linear least squares;
* ``find_homography_robust``: OpenCV's ``findHomography`` (USAC/MAGSAC++ by
  default, or RANSAC) for matches with outliers.  OpenCV fixes h33 = 1, which
  would hide one of the two controlled outputs; the result is renormalized by h22.
  With ``refine`` (the default) its inliers follow the noise (``noise_adapted``): a
  fixed threshold near the pixel noise would keep only the matches that happen to be
  good, so the refit's residual would understate the noise and the fit would rest on
  fewer points.

``planar_residual`` measures how far row 2 is from (0, 1, 0): zero for planar
motion with y0 = 0, so it flags a tilted camera or a wrong calibration.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from homovis.core.compiled import kernel_array
from homovis.core.validation import InputError, require_choice, require_points
from homovis.vision import kernels
from homovis.vision.kernels import H22_TOLERANCE

ROBUST_METHODS = {"usac": cv2.USAC_MAGSAC, "ransac": cv2.RANSAC}
# The transfer distance of a match with isotropic Gaussian pixel errors is Rayleigh
# distributed: its median is sqrt(2 ln 2) times the per-axis standard deviation.
RAYLEIGH_MEDIAN = float(np.sqrt(2.0 * np.log(2.0)))
INLIER_SIGMAS = 3.5  # within 3.5 standard deviations: 99.8 % of a Rayleigh distribution
MAX_WIDENING = 5.0  # the adapted threshold at most 5 times the given one (bad frames)
WIDENING = (INLIER_SIGMAS, RAYLEIGH_MEDIAN, MAX_WIDENING)  # as noise_adapted_batch takes them


class DegenerateMatchesError(ValueError):
    """The matches do not determine a homography (too few, collinear or repeated).

    Parameters
    ----------
    message : str
        Which frame, and what was missing.
    """


def normalize_by_h22(H: np.ndarray) -> np.ndarray:
    """H / h22.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) or (..., 3, 3).

    Returns
    -------
    numpy.ndarray
        Same shape, h22 = 1.

    Raises
    ------
    ValueError
        If h22 is (nearly) zero.
    """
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
    """How far H is from planar motion: ||row 2 of H - (0, 1, 0)|| (eq. 2).

    Parameters
    ----------
    H : numpy.ndarray
        (..., 3, 3), h22 = 1.

    Returns
    -------
    numpy.ndarray
        (...) [-].
    """
    H = np.asarray(H, dtype=float)
    return kernels.planar_residuals(H.reshape(-1, 3, 3)).reshape(H.shape[:-2])


def apply(H: np.ndarray, points: np.ndarray) -> np.ndarray:
    """H applied to pixels.

    Parameters
    ----------
    H : numpy.ndarray
        (..., 3, 3).
    points : numpy.ndarray
        (..., n, 2) [px].

    Returns
    -------
    numpy.ndarray
        (..., n, 2) [px].
    """
    homogeneous = np.concatenate([points, np.ones(points.shape[:-1] + (1,))], -1)
    mapped = homogeneous @ np.swapaxes(H, -1, -2)
    return mapped[..., :2] / mapped[..., 2:3]


def dlt(
    target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """The normalized DLT over a batch of frames.

    Parameters
    ----------
    target_px, current_px : numpy.ndarray
        (..., n, 2) matches [px].
    mask : numpy.ndarray of bool, optional
        (..., n) the valid matches; all when None.

    Returns
    -------
    numpy.ndarray
        H (..., 3, 3), h22 = 1.

    Raises
    ------
    DegenerateMatchesError
        If a frame's valid matches do not determine H.
    """
    return _fit(target_px, current_px, mask, planar=False)


def dlt_planar(
    target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None = None
) -> np.ndarray:
    """The normalized DLT constrained to planar motion: row 2 of H is (0, h22, 0) (eq. 2).

    The two constraints h21 = h23 = 0 are linear in the entries of the normalized
    homography ``H' = T2 H T1^-1``, so the DLT is solved on their null space: 6 degrees of
    freedom instead of 8, and three matches suffice.  Valid only when the true row 2 is
    (0, 1, 0): planar motion and y0 = 0.

    Parameters
    ----------
    target_px, current_px, mask
        As for ``dlt``.

    Returns
    -------
    numpy.ndarray
        H (..., 3, 3), h22 = 1.
    """
    return _fit(target_px, current_px, mask, planar=True)


def _fit(target_px, current_px, mask, planar: bool) -> np.ndarray:
    """``kernels.dlt_batch`` on validated matches of any batch shape."""
    p1, p2, valid = matches(target_px, current_px, mask)
    batch = p1.shape[:-2]
    H, codes, infos = kernels.dlt_batch(
        kernel_array(p1.reshape(-1, *p1.shape[-2:])),
        kernel_array(p2.reshape(-1, *p2.shape[-2:])),
        kernel_array(valid.reshape(-1, valid.shape[-1])),
        planar,
    )
    raise_failures(codes, infos, minimum=3 if planar else 4)
    return H.reshape(batch + (3, 3))


def raise_failures(codes: np.ndarray, infos: np.ndarray, minimum: int) -> None:
    """Raise the first failing frame's error (``kernels.FAILURES``); nothing if all are OK.

    Parameters
    ----------
    codes : numpy.ndarray of int
        (F,) the kernels' failure codes per frame.
    infos : numpy.ndarray
        (F,) the number each code's message names.
    minimum : int
        The matches the estimator needs (for the message).
    """
    failed = np.flatnonzero(codes != kernels.OK)
    if not failed.size:
        return
    code, info = int(codes[failed[0]]), float(infos[failed[0]])
    message = kernels.FAILURES[code].format(
        minimum=minimum,
        info=info,
        rank_tolerance=kernels.RANK_TOLERANCE,
        h22_tolerance=H22_TOLERANCE,
        what="offplane" if info else "plane",
    )
    error = InputError if code in kernels.INPUT_ERRORS else DegenerateMatchesError
    raise error(message)


@dataclass(frozen=True)
class RobustFit:
    """The result of ``find_homography_robust`` for one frame.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3), h22 = 1.
    inliers : numpy.ndarray of bool
        (n,) the matches H was fitted to.
    """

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
    """OpenCV's robust H and its inliers (n,) bool for one frame (points (n, 2)), checked."""
    require_choice("method", method, sorted(ROBUST_METHODS))
    p1, p2 = _one_frame(target_px, current_px)
    return _opencv_call(p1, p2, method, threshold_px, max_iterations, confidence)


def _one_frame(target_px: np.ndarray, current_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One frame's matches, checked: (n, 2) each."""
    p1, p2, _ = matches(target_px, current_px, None)
    if p1.ndim != 2:
        raise InputError(f"robust fits take one frame, shape (n, 2); got {p1.shape}")
    return p1, p2


def _opencv_call(
    p1: np.ndarray,
    p2: np.ndarray,
    method: str,
    threshold_px: float,
    max_iterations: int,
    confidence: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``_opencv_fit`` on points already checked (finite, (n, 2), a known method)."""
    if len(p1) < 4:
        raise DegenerateMatchesError(f"a robust fit needs at least 4 matches, got {len(p1)}")
    H, inliers = cv2.findHomography(
        p1, p2, ROBUST_METHODS[method], threshold_px, maxIters=max_iterations, confidence=confidence
    )
    if H is None:
        raise DegenerateMatchesError(f"OpenCV found no homography ({method}) for {len(p1)} matches")
    return H, inliers.ravel().astype(bool)


def noise_adapted(
    H: np.ndarray,
    target_px: np.ndarray,
    current_px: np.ndarray,
    inliers: np.ndarray,
    threshold_px: float,
) -> np.ndarray:
    """The inliers of ``H`` at a threshold that follows the pixel noise.

    The noise is read from the matches: the median transfer distance over all of them,
    divided by ``RAYLEIGH_MEDIAN``, is the per-axis standard deviation s (wrong matches
    inflate it: by 19 % when a fifth of the matches are wrong).  Where ``INLIER_SIGMAS`` x s
    exceeds ``threshold_px`` the inliers are the matches within that distance (at most
    ``MAX_WIDENING`` x ``threshold_px``); otherwise they are ``inliers``, unchanged.  One
    frame of ``kernels.noise_adapted_batch``.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) the robust fit.
    target_px, current_px : numpy.ndarray
        (n, 2) matches [px].
    inliers : numpy.ndarray of bool
        (n,) the robust fit's own inliers.
    threshold_px : float
        Its threshold [px].

    Returns
    -------
    numpy.ndarray of bool
        (n,).
    """
    p1, p2 = (kernel_array(np.asarray(a, dtype=float)[None]) for a in (target_px, current_px))
    adapted = np.array(inliers, dtype=bool)[None]
    everything = np.ones(adapted.shape, bool)
    H = kernel_array(np.asarray(H, dtype=float)[None])
    kernels.noise_adapted_batch(H, p1, p2, everything, adapted, threshold_px, WIDENING)
    return adapted[0]


def robust_inliers_batch(
    target_px: np.ndarray,
    current_px: np.ndarray,
    valid: np.ndarray,
    method: str = "usac",
    threshold_px: float = 2.0,
    max_iterations: int = 2000,
    confidence: float = 0.999,
) -> np.ndarray:
    """The inliers of OpenCV's robust fit for each frame of a batch, adapted to each frame's
    noise (``noise_adapted``) in one kernel call; ``homovis.vision.frame`` refits H to them.

    OpenCV has no batch API, so it is called once per frame, on that frame's valid matches.

    Parameters
    ----------
    target_px : numpy.ndarray
        (F, n, 2) target pixels [px], or (1, n, 2): one target image for every frame.
    current_px : numpy.ndarray
        (F, n, 2) current pixels [px].
    valid : numpy.ndarray of bool
        (F, n) the matches each frame has.
    method : str
        ``usac`` (USAC/MAGSAC++) or ``ransac``.
    threshold_px : float
        Inlier threshold [px].
    max_iterations : int
        OpenCV's iteration limit.
    confidence : float
        OpenCV's confidence [-].

    Returns
    -------
    numpy.ndarray of bool
        (F, n) at least 4 inliers per frame, among its valid matches.

    Raises
    ------
    DegenerateMatchesError
        If OpenCV finds no homography, or keeps fewer than 4 inliers, for some frame.
    """
    require_choice("method", method, sorted(ROBUST_METHODS))
    p1, p2, valid = _checked_batch(target_px, current_px, valid)
    options = (method, threshold_px, max_iterations, confidence)
    fits, inliers = np.zeros((len(p2), 3, 3)), np.zeros(valid.shape, bool)
    for k, (current, seen) in enumerate(zip(p2, valid, strict=True)):
        target = p1[0 if len(p1) == 1 else k]
        fits[k], inliers[k, seen] = _opencv_call(target[seen], current[seen], *options)
    kernels.noise_adapted_batch(fits, p1, p2, valid, inliers, threshold_px, WIDENING)
    kept = inliers.sum(axis=-1)
    if (kept < 4).any():
        raise DegenerateMatchesError(f"OpenCV kept {int(kept.min())} inliers; 4 are needed")
    return inliers


def _checked_batch(
    target_px: np.ndarray, current_px: np.ndarray, valid: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A batch of matches as kernel arrays: (F or 1, n, 2), (F, n, 2), (F, n); the valid
    matches must be finite (the others may hold anything, NaN of unseen points too)."""
    p1, p2 = (kernel_array(np.asarray(a, dtype=float)) for a in (target_px, current_px))
    valid = kernel_array(np.asarray(valid, dtype=bool))
    same_frames = p2.ndim == 3 and p2.shape[-1] == 2 and p1.shape[1:] == p2.shape[1:]
    if not same_frames or len(p1) not in (1, len(p2)):
        raise InputError(
            "robust batches take current pixels (F, n, 2) and target pixels of that shape or "
            f"(1, n, 2); got {p2.shape} and {p1.shape}"
        )
    if valid.shape != p2.shape[:-1]:
        raise InputError(f"valid must have shape {p2.shape[:-1]}, got {valid.shape}")
    target_valid = valid if len(p1) == len(p2) else valid.any(axis=0, keepdims=True)
    for name, points, used in (("target_px", p1, target_valid), ("current_px", p2, valid)):
        if not np.isfinite(points).all() and not np.isfinite(points[used]).all():
            raise InputError(f"{name} must be finite where valid")
    return p1, p2, valid


def robust_inliers(
    target_px: np.ndarray,
    current_px: np.ndarray,
    method: str = "usac",
    threshold_px: float = 2.0,
    max_iterations: int = 2000,
    confidence: float = 0.999,
) -> np.ndarray:
    """The inliers of OpenCV's robust fit for one frame: ``robust_inliers_batch`` of one.

    Parameters
    ----------
    target_px, current_px : numpy.ndarray
        (n, 2) matches [px].
    method, threshold_px, max_iterations, confidence
        As for ``robust_inliers_batch``.

    Returns
    -------
    numpy.ndarray of bool
        (n,) at least 4 inliers: OpenCV's, or those of ``noise_adapted``.

    Raises
    ------
    DegenerateMatchesError
        If OpenCV finds no homography with 4 inliers.
    """
    p1, p2 = _one_frame(target_px, current_px)
    options = (method, threshold_px, max_iterations, confidence)
    return robust_inliers_batch(p1[None], p2[None], np.ones((1, len(p1)), bool), *options)[0]


def find_homography_robust(
    target_px: np.ndarray,
    current_px: np.ndarray,
    method: str = "usac",
    threshold_px: float = 2.0,
    max_iterations: int = 2000,
    confidence: float = 0.999,
    refine: bool = True,
) -> RobustFit:
    """OpenCV's robust fit for one frame, renormalized by h22.

    With ``refine`` (default) OpenCV only selects the inliers and H is re-fitted to them by
    ``dlt``: OpenCV's own final estimate is accurate to about 1e-6 relative even on exact
    matches, the DLT to machine precision.

    Parameters
    ----------
    target_px, current_px, method, threshold_px, max_iterations, confidence
        As for ``robust_inliers``.
    refine : bool
        Refit H to the inliers by the DLT.

    Returns
    -------
    RobustFit
    """
    options = (method, threshold_px, max_iterations, confidence)
    if not refine:
        H, inliers = _opencv_fit(target_px, current_px, *options)
        return RobustFit(normalize_by_h22(H), inliers)
    inliers = robust_inliers(target_px, current_px, *options)
    p1, p2 = np.asarray(target_px, dtype=float), np.asarray(current_px, dtype=float)
    return RobustFit(dlt(p1[inliers], p2[inliers]), inliers)


def matches(
    target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validated matches of equal shapes and their mask (how many valid, distinct matches an
    estimator needs, its kernel checks).

    Parameters
    ----------
    target_px, current_px : numpy.ndarray
        (..., n, 2) [px].
    mask : numpy.ndarray of bool or None
        (..., n); all valid when None.

    Returns
    -------
    target_px, current_px : numpy.ndarray
    valid : numpy.ndarray of bool
    """
    p1 = require_points("target_px", target_px)
    p2 = require_points("current_px", current_px)
    if p1.shape != p2.shape:
        raise InputError(
            f"target_px and current_px must have the same shape, got {p1.shape} and {p2.shape}"
        )
    if mask is None:
        return p1, p2, np.ones(p1.shape[:-1], bool)
    valid = np.asarray(mask)
    if valid.shape != p1.shape[:-1]:
        raise InputError(f"mask must have shape {p1.shape[:-1]}, got {valid.shape}")
    return p1, p2, valid.astype(bool)

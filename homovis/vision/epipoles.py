"""Epipoles from plane parallax (Appendix A), over a batch of frames.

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
unit norm (the sign is arbitrary); they may lie at infinity.  The arithmetic is compiled
(``homovis.vision.kernels.epipoles_frame``); this module validates and reshapes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from homovis.core.compiled import kernel_array
from homovis.core.validation import InputError, require_count
from homovis.vision import kernels
from homovis.vision.homography import matches, raise_failures

DEFAULT_HYPOTHESES = 50
DEFAULT_INLIER_THRESHOLD_PX = 1.0


@dataclass(frozen=True)
class Epipoles:
    """The epipoles of a batch of frames (leading batch shape ``...``).

    Parameters
    ----------
    current : numpy.ndarray
        e_c, (..., 3), unit norm (the sign is arbitrary).
    target : numpy.ndarray
        e_t ~ H^-1 e_c, (..., 3), unit norm.
    parallax_px : numpy.ndarray
        (...) median |p2 - H p1| over the valid off-plane matches [px].
    inliers : numpy.ndarray of bool
        (..., m) the matches used in the final intersection.
    """

    current: np.ndarray  # e_c, (..., 3), unit norm
    target: np.ndarray  # e_t ~ H^-1 e_c, (..., 3), unit norm
    parallax_px: np.ndarray  # median |p2 - H p1| over the valid off-plane matches, (...)
    inliers: np.ndarray  # (..., m) bool, matches used in the final intersection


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
    """Robust e_c and e_t from off-plane matches and H (``kernels.epipoles_frame``).

    Parameters
    ----------
    H : numpy.ndarray
        (..., 3, 3), h22 = 1.
    target_px, current_px : numpy.ndarray
        (..., m, 2) the off-plane matches [px].
    mask : numpy.ndarray of bool, optional
        (..., m) the valid matches; all when None.
    rng : numpy.random.Generator, optional
        Draws the MSAC pairs unless ``hypothesis_draws`` are given (default: a fixed seed).
    hypotheses : int
        MSAC hypotheses per frame.
    inlier_threshold_px : float or numpy.ndarray
        The largest residual of an inlier [px], one number or one per frame.
    refinement_iterations : int
        Reweighted least-squares passes of the final fit.
    hypothesis_draws : numpy.ndarray, optional
        (..., hypotheses, 2) uniforms in [0, 1) that pick the pairs (the simulation's
        per-run streams).

    Returns
    -------
    Epipoles
    """
    H, p1, p2, valid = checked_offplane(H, target_px, current_px, mask)
    hypotheses = require_count("hypotheses", hypotheses, 1)
    iterations = require_count("refinement_iterations", refinement_iterations, 0)
    batch = valid.shape[:-1]
    threshold = inlier_thresholds(inlier_threshold_px, batch)
    draws = hypothesis_uniforms(batch, hypotheses, rng, hypothesis_draws)

    def flat(a: np.ndarray) -> np.ndarray:
        return kernel_array(a.reshape(-1, *a.shape[len(batch) :]))

    current, target, median_parallax, inliers, codes = kernels.epipoles_batch(
        flat(H), flat(p1), flat(p2), flat(valid), flat(threshold), flat(draws), iterations
    )
    raise_failures(codes, np.zeros(len(codes)), minimum=2)
    return Epipoles(
        current.reshape(batch + (3,)),
        target.reshape(batch + (3,)),
        median_parallax.reshape(batch),
        inliers.reshape(valid.shape),
    )


def checked_offplane(
    H: np.ndarray, target_px: np.ndarray, current_px: np.ndarray, mask: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The epipole inputs as arrays of matching shapes, with at least 2 valid matches a frame.

    Parameters
    ----------
    H, target_px, current_px, mask
        As for ``estimate_epipoles``.

    Returns
    -------
    H, target_px, current_px : numpy.ndarray
    valid : numpy.ndarray of bool
    """
    p1, p2, valid = matches(target_px, current_px, mask)
    H = np.asarray(H, dtype=float)
    if H.shape != p1.shape[:-2] + (3, 3):
        raise InputError(f"H must have shape {p1.shape[:-2] + (3, 3)}, got {H.shape}")
    require_offplane_matches(valid)
    return H, p1, p2, valid


def require_offplane_matches(valid: np.ndarray) -> None:
    """Check that every frame has 2 valid off-plane matches.

    Parameters
    ----------
    valid : numpy.ndarray of bool
        (..., m) the valid matches.

    Raises
    ------
    InputError
        If a frame has fewer than 2.
    """
    if int(valid.sum(-1).min(initial=valid.shape[-1])) < 2:
        raise InputError("the epipole needs at least 2 valid off-plane matches in every frame")


@functools.lru_cache(maxsize=64)
def _fixed_seed_uniforms(shape: tuple[int, ...]) -> np.ndarray:
    """``default_rng(0).random(shape)``, made once per shape (read-only)."""
    draws = np.random.default_rng(0).random(shape)
    draws.flags.writeable = False
    return draws


def inlier_thresholds(value: float | np.ndarray, batch: tuple[int, ...]) -> np.ndarray:
    """The epipole fit's inlier threshold per frame, checked finite and > 0.

    Parameters
    ----------
    value : float or numpy.ndarray
        One threshold, or one per frame [px].
    batch : tuple of int
        The batch shape.

    Returns
    -------
    numpy.ndarray
        Shape ``batch`` [px].
    """
    threshold = np.broadcast_to(np.asarray(value, dtype=float), batch)
    if not np.all(threshold > 0) or not np.all(np.isfinite(threshold)):
        raise InputError(f"inlier_threshold_px must be finite and > 0, got {value!r}")
    return threshold


def hypothesis_uniforms(
    batch: tuple[int, ...],
    hypotheses: int,
    rng: np.random.Generator | None,
    given: np.ndarray | None,
) -> np.ndarray:
    """The uniforms that pick the MSAC pairs.

    Parameters
    ----------
    batch : tuple of int
        The batch shape.
    hypotheses : int
        Pairs per frame.
    rng : numpy.random.Generator, optional
        Their source when ``given`` is None (default: a fixed seed).
    given : numpy.ndarray, optional
        (..., hypotheses, 2) uniforms in [0, 1).

    Returns
    -------
    numpy.ndarray
        (..., hypotheses, 2).
    """
    shape = batch + (hypotheses, 2)
    if given is None:
        return rng.random(shape) if rng is not None else _fixed_seed_uniforms(shape)
    draws = np.asarray(given, dtype=float)
    if draws.shape != shape:
        raise InputError(f"hypothesis_draws must have shape {shape}, got {draws.shape}")
    return draws

"""One frame of the vision front end (Fig. 2): matches -> H -> epipoles -> (h13, h33, phi, phi_t).

``measure`` takes the plane matches and the off-plane matches, batched over frames (each a
``MatchSet``: target and current pixels and a mask of the valid ones; points out of view
carry any value, including NaN, and must be masked).  It estimates H with
the chosen estimator, the epipoles by plane parallax and the angles, and says per
frame whether phi came from the epipoles or from H's first column.

The switch to H's first column is decided by the data, not by a fixed distance: the
epipoles are used while the median parallax of the off-plane matches is at least
``parallax_to_noise`` times the RMS residual of the plane matches under H (the
image noise as this frame shows it), and at least ``parallax_floor_px``.  With
noise-free pixels that keeps the epipoles down to sub-millimetre distances, so
the lateral correction never stops early (see docs/design-notes.md §4 and the closed-loop tests).
The epipoles' inlier threshold scales with the same noise estimate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from homovis.core.compiled import kernel_array
from homovis.core.validation import InputError, require_bounds, require_choice, require_positive
from homovis.model.views import View
from homovis.vision import kernels
from homovis.vision.epipoles import (
    DEFAULT_HYPOTHESES,
    Epipoles,
    hypothesis_uniforms,
    require_offplane_matches,
)
from homovis.vision.homography import planar_residual, raise_failures, robust_inliers_batch

ESTIMATORS = ("dlt", "planar", "robust")
DEFAULT_PARALLAX_TO_NOISE = 3.0
DEFAULT_PARALLAX_FLOOR_PX = 1e-6
# Inlier threshold of the epipole fit: this many times the plane RMS residual, at least the floor.
EPIPOLE_THRESHOLD_TO_NOISE = 3.0
EPIPOLE_THRESHOLD_FLOOR_PX = 1.0
EPIPOLE_REFINEMENT_ITERATIONS = 2


@dataclass(frozen=True)
class Measurement:
    """What the controller gets from one frame; every field has the batch shape (...) first.

    Parameters
    ----------
    H : numpy.ndarray
        (..., 3, 3), h22 = 1.
    h13, h33 : numpy.ndarray
        H's entries (1, 3) [px] and (3, 3) [-]: the controlled outputs.
    phi : numpy.ndarray
        The heading [rad], from the epipoles, or from H's first column when they are not reliable.
    phi_t : numpy.ndarray
        The target's bearing [rad] from the epipoles (ill-conditioned when not
        ``epipoles_reliable``).
    epipoles_reliable : numpy.ndarray of bool
        phi from the epipoles (True) or from H's first column (False).
    parallax_px : numpy.ndarray
        Median parallax of the off-plane matches [px].
    plane_rms_px : numpy.ndarray
        RMS residual |p2 - H p1| of the plane matches H was fitted to [px].
    planar_residual : numpy.ndarray
        ||row 2 of H - (0, 1, 0)|| [-].
    plane_inliers : numpy.ndarray of bool
        (..., n) the plane matches H was fitted to.
    epipoles : Epipoles
    """

    H: np.ndarray  # (..., 3, 3), h22 = 1
    h13: np.ndarray
    h33: np.ndarray
    phi: np.ndarray  # rad
    phi_t: np.ndarray  # rad, from the epipoles (ill-conditioned when not epipoles_reliable)
    epipoles_reliable: np.ndarray  # bool: phi from the epipoles (True) or from H's column 1 (False)
    parallax_px: np.ndarray  # median parallax of the off-plane matches
    plane_rms_px: np.ndarray  # RMS residual |p2 - H p1| of the plane matches used for H
    planar_residual: np.ndarray  # ||row 2 of H - (0, 1, 0)||
    plane_inliers: np.ndarray  # (..., n) bool: plane matches H was fitted to
    epipoles: Epipoles


@dataclass(frozen=True)
class MatchSet:
    """Matches of one kind (on the plane, or off it) for a batch of frames.

    Parameters
    ----------
    target_px : numpy.ndarray
        (..., n, 2) target-image pixels [px], or (n, 2) for one target image shared by
        every frame.
    current_px : numpy.ndarray
        (..., n, 2) current-image pixels [px].
    mask : numpy.ndarray of bool, optional
        (..., n) the valid matches (points out of view may hold any value, NaN included,
        and must be masked out); all valid when None.
    """

    target_px: np.ndarray
    current_px: np.ndarray
    mask: np.ndarray | None = None


@dataclass(frozen=True)
class FrontEndOptions:
    """How ``measure`` estimates one frame.

    Parameters
    ----------
    estimator : str
        ``dlt`` (normalized DLT), ``planar`` (planar-motion DLT, row 2 of H fixed) or
        ``robust`` (OpenCV's USAC/MAGSAC++, then a DLT refit on its inliers).
    parallax_to_noise : float
        The epipoles are used while the off-plane matches' median parallax is at least this
        many times the plane fit's RMS residual [-].
    parallax_floor_px : float
        ... and at least this [px].
    robust_threshold_px : float
        The robust estimator's inlier threshold [px].
    match_noise_px : float
        The off-plane matches' noise [px] when the plane points are located better than
        they are (``homovis.images.pair`` fits H to corners aligned on the images): the
        epipole and parallax thresholds scale with the larger of it and the plane fit's RMS.
    """

    estimator: str = "dlt"
    parallax_to_noise: float = DEFAULT_PARALLAX_TO_NOISE
    parallax_floor_px: float = DEFAULT_PARALLAX_FLOOR_PX
    robust_threshold_px: float = 2.0
    match_noise_px: float = 0.0
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "parallax_to_noise": (0.0, 1e3),
        "parallax_floor_px": (0.0, 1e3),
        "robust_threshold_px": (1e-3, 1e3),
        "match_noise_px": (0.0, 100.0),
    }

    def __post_init__(self) -> None:
        require_choice("estimator", self.estimator, ESTIMATORS)
        require_bounds(self, self.BOUNDS)

    def kernel_thresholds(self) -> tuple[float, float, float, float]:
        """The thresholds ``kernels.frame_batch`` takes: the epipole inliers' and the parallax
        test's, each a ratio to the frame's noise and a floor, both scaled by
        ``match_noise_px`` where the plane points are located better than the matches.

        Returns
        -------
        tuple of float
            (epipole threshold ratio [-], its floor [px], parallax-to-noise ratio [-],
            parallax floor [px]).
        """
        noise = self.match_noise_px
        return (
            EPIPOLE_THRESHOLD_TO_NOISE,
            max(EPIPOLE_THRESHOLD_FLOOR_PX, EPIPOLE_THRESHOLD_TO_NOISE * noise),
            float(self.parallax_to_noise),
            max(float(self.parallax_floor_px), self.parallax_to_noise * noise),
        )


DEFAULT_OPTIONS = FrontEndOptions()


def measure(
    plane: MatchSet,
    offplane: MatchSet,
    alpha_x: float,
    options: FrontEndOptions = DEFAULT_OPTIONS,
    *,
    rng: np.random.Generator | None = None,
    hypothesis_draws: np.ndarray | None = None,
) -> Measurement:
    """Estimate (h13, h33, phi, phi_t) for a batch of frames (see the module docstring).

    Parameters
    ----------
    plane, offplane : MatchSet
        The plane matches (H is fitted to them) and the off-plane matches (their parallax
        gives the epipoles, Appendix A).
    alpha_x : float
        The focal length the measurement assumes [px].
    options : FrontEndOptions
        The estimator and the thresholds.
    rng, hypothesis_draws
        What picks the epipole fit's hypotheses (``homovis.vision.epipoles``): a generator,
        or uniforms of shape (..., hypotheses, 2).

    Returns
    -------
    Measurement
        Every field with the batch shape first; h22 = 1, angles in rad.
    """
    alpha_x = require_positive("alpha_x", alpha_x)
    estimator = options.estimator
    p1, p2, plane_valid = _checked(plane, "plane")
    q1, q2, off_valid = _checked(offplane, "offplane")
    require_offplane_matches(off_valid)
    batch = p2.shape[:-2]
    draws = hypothesis_uniforms(batch, DEFAULT_HYPOTHESES, rng, hypothesis_draws)
    if estimator == "robust":
        inliers = _robust(p1, p2, plane_valid, options.robust_threshold_px)
    else:
        inliers = plane_valid

    def flat(a: np.ndarray, trailing: int) -> np.ndarray:  # (frames, ...); a shared target: 1
        return kernel_array(a.reshape(-1, *a.shape[a.ndim - trailing :]))

    thresholds = options.kernel_thresholds()
    *estimates, codes, infos = kernels.frame_batch(
        flat(p1, 2),
        flat(p2, 2),
        flat(inliers, 1),
        flat(q1, 2),
        flat(q2, 2),
        flat(off_valid, 1),
        estimator == "planar",
        flat(draws, 2),
        alpha_x,
        thresholds,
        EPIPOLE_REFINEMENT_ITERATIONS,
    )
    raise_failures(codes, infos, minimum=3 if estimator == "planar" else 4)
    H, rms, e_c, e_t, parallax_px, off_inliers, phi, phi_t, reliable = (
        a.reshape(batch + a.shape[1:]) for a in estimates
    )
    return Measurement(
        H=H,
        h13=H[..., 0, 2],
        h33=H[..., 2, 2],
        phi=phi,
        phi_t=phi_t,
        epipoles_reliable=reliable,
        parallax_px=parallax_px,
        plane_rms_px=rms,
        planar_residual=planar_residual(H),
        plane_inliers=inliers,
        epipoles=Epipoles(e_c, e_t, parallax_px, off_inliers),
    )


def measure_views(
    target: View,
    current: View,
    alpha_x: float,
    options: FrontEndOptions = DEFAULT_OPTIONS,
    *,
    rng: np.random.Generator | None = None,
    hypothesis_draws: np.ndarray | None = None,
) -> Measurement:
    """``measure`` on simulated views: a match is valid where both images see the point.

    Parameters
    ----------
    target, current : View
        The target view (one, or one per frame) and the current views (a batch).
    alpha_x, options, rng, hypothesis_draws
        As for ``measure``.

    Returns
    -------
    Measurement
        As ``measure`` returns it.
    """
    plane_seen = target.plane_visible & current.plane_visible
    offplane_seen = target.offplane_visible & current.offplane_visible
    return measure(
        MatchSet(target.plane_px, current.plane_px, plane_seen),
        MatchSet(target.offplane_px, current.offplane_px, offplane_seen),
        alpha_x,
        options,
        rng=rng,
        hypothesis_draws=hypothesis_draws,
    )


def _checked(matches: MatchSet, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Current pixels (..., n, 2), target pixels of that shape or (n, 2) (one target image for
    every frame), and the mask (..., n); masked-out entries may hold anything (NaN of unseen
    points too): the kernel never reads them."""
    p1 = np.asarray(matches.target_px, dtype=float)
    p2 = np.asarray(matches.current_px, dtype=float)
    mask = matches.mask
    if p2.ndim < 2 or p2.shape[-1] != 2 or p1.shape not in (p2.shape, p2.shape[-2:]):
        raise InputError(
            f"{what} target and current pixels must have shapes (..., n, 2), the target's "
            f"the same or (n, 2); got {p1.shape} and {p2.shape}"
        )
    valid = np.ones(p2.shape[:-1], bool) if mask is None else np.asarray(mask, bool)
    if valid.shape != p2.shape[:-1]:
        raise InputError(f"{what}_mask must have shape {p2.shape[:-1]}, got {valid.shape}")
    return p1, p2, valid


def _robust(p1: np.ndarray, p2: np.ndarray, valid: np.ndarray, threshold_px: float) -> np.ndarray:
    """OpenCV's inliers per frame (``robust_inliers_batch``), on the valid matches only; the
    kernel then refits H to every frame's inliers."""
    flat1, flat2 = p1.reshape(-1, *p1.shape[-2:]), p2.reshape(-1, *p2.shape[-2:])
    flat_valid = valid.reshape(-1, valid.shape[-1])
    inliers = robust_inliers_batch(flat1, flat2, flat_valid, threshold_px=threshold_px)
    return inliers.reshape(valid.shape)

"""The dominant plane's homography refined on the images themselves (KLT in the plane's frame).

Feature matches locate a point to a few tenths of a pixel at best (SIFT's blob centres move
with scale), and a far camera sees only a few of them on the plane.  Once a homography H of
the plane is roughly known, the current image warped by H into the target's frame,
``warped(p) = current(H p)``, coincides with the target image wherever the plane is seen and
is displaced elsewhere (by the parallax of what lies off the plane).  Corners of the target
image (Shi-Tomasi) are tracked from the target into the warped image by pyramidal
Lucas-Kanade (OpenCV): a corner of the plane moves by the small error of H, anything else by
its parallax or not at all consistently.  The corners that move less than a threshold are
the plane's; H refitted (DLT) to (corner, H(corner + shift)) and the warp redone, a few times,
with the threshold shrinking to a few times the fit's RMS residual.  Hundreds of corners,
each located by its whole window, give H to hundredths of a pixel where matches gave tenths.

The same count decides which consensus of the matches is the plane: the one whose warp aligns
the most corners covers the most of the view (a textured panel can hold more matches than
the plane, but aligns only its own corners).

Coordinates: H maps target to current pixels centred on ``centre`` (array coordinates of
the principal point), as in ``homovis.images.pair``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from homovis.vision.homography import DegenerateMatchesError, apply, dlt
from homovis.vision.limits import MIN_PLANE_MATCHES

CELL_PX = 32  # the target image is divided into cells of this size ...
CORNERS_PER_CELL = 4  # ... and its strongest Shi-Tomasi corners in each are tracked
CORNER_QUALITY = 0.001  # of the strongest corner's score
CORNER_SPACING_PX = 5.0
WINDOW_PX = 11  # Lucas-Kanade window
PYRAMID_LEVELS = 1
ITERATIONS = 4
FIRST_SHIFT_PX = 8.0  # a plane corner moves less than this under the matches' H ...
FIRST_FIT_PX = 1.0  # ... and the plane's corners fit one H within this
NOISE_FACTOR = 3.0  # later thresholds: this many RMS residuals of the fit ...
FLOOR_PX = 0.3  # ... and at least this
COUNT_SHIFT_PX = 1.0  # candidates for the plane compared by their corners within this
# Exposure (``exposure_gain``): windows with less spread than this [grey levels] are not
# compared (flat, an occluder, a black frame), at least this many are, in bins of this width
# of the log ratio; images are matched only when the gain differs from 1 by more than the
# tolerance.
MIN_WINDOW_SPREAD = 2.0
MIN_EXPOSURE_POINTS = 20
EXPOSURE_BIN = 0.02
EXPOSURE_TOLERANCE = 0.08
_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 1e-3)
Windows = tuple[np.ndarray, np.ndarray]  # window_statistics: (mean, spread), (k,) each


@dataclass(frozen=True)
class Alignment:
    """The plane's H and the corners that fit it.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) in centred pixels, h22 = 1.
    target_px : numpy.ndarray
        (k, 2) the target corners, centred [px].
    current_px : numpy.ndarray
        (k, 2) where they are in the current image, centred [px].
    """

    H: np.ndarray
    target_px: np.ndarray  # (k, 2) centred
    current_px: np.ndarray  # (k, 2) centred: H(corner + shift)

    @property
    def count(self) -> int:
        """How many corners fit H."""
        return len(self.target_px)

    @property
    def cells(self) -> int:
        """How many cells of the target image hold a corner that fits H: the area it covers."""
        return len(np.unique(_cells(self.target_px), axis=0))

    @property
    def rms_px(self) -> float:
        """RMS residual of the corners under H [px]."""
        residual = np.linalg.norm(apply(self.H, self.target_px) - self.current_px, axis=-1)
        return float(np.sqrt(np.mean(residual**2))) if len(residual) else np.nan


def target_corners(target: np.ndarray) -> np.ndarray:
    """Shi-Tomasi corners of a grey target image, the strongest ``CORNERS_PER_CELL`` in every
    cell, so that a richly textured object does not take them all.

    Parameters
    ----------
    target : numpy.ndarray
        (H, W) uint8 grey image.

    Returns
    -------
    numpy.ndarray
        (k, 2) corners in array coordinates (column, row) [px].
    """
    size = target.shape[0] * target.shape[1]
    corners = cv2.goodFeaturesToTrack(target, size // 25, CORNER_QUALITY, CORNER_SPACING_PX)
    if corners is None:
        return np.zeros((0, 2))
    corners = corners.reshape(-1, 2).astype(float)  # strongest first
    _, cell = np.unique(_cells(corners), axis=0, return_inverse=True)
    rank = np.zeros(len(corners), int)
    for index in np.unique(cell):
        rank[cell == index] = np.arange(np.sum(cell == index))
    return corners[rank < CORNERS_PER_CELL]


@dataclass(frozen=True)
class Track:
    """Target corners tracked into the current image warped by H.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) the warp, centred pixels.
    target_px : numpy.ndarray
        (k, 2) the corners, centred [px].
    current_px : numpy.ndarray
        (k, 2) H(corner + shift), centred [px].
    shift_px : numpy.ndarray
        (k,) how far each moved in the warped image [px].
    tracked : numpy.ndarray of bool
        (k,) found, and seen inside the current image.
    """

    H: np.ndarray
    target_px: np.ndarray  # (k, 2) the corners
    current_px: np.ndarray  # (k, 2) H(corner + shift)
    shift_px: np.ndarray  # (k,) how far each moved in the warped image
    tracked: np.ndarray  # (k,) bool: found, and seen inside the current image

    def within(self, limit_px: float) -> Alignment:
        """The corners that moved less than ``limit_px``: the plane's, under H.

        Parameters
        ----------
        limit_px : float
            [px].

        Returns
        -------
        Alignment
        """
        kept = self.tracked & (self.shift_px < limit_px)
        return Alignment(self.H, self.target_px[kept], self.current_px[kept])


def track(
    target: np.ndarray,
    current: np.ndarray,
    corners: np.ndarray,
    centre: np.ndarray,
    H: np.ndarray,
    target_windows: Windows | None = None,
    levels: int = PYRAMID_LEVELS,
) -> Track:
    """Corners tracked from the target into the current image warped by H, by pyramidal
    Lucas-Kanade from where H puts them.

    Parameters
    ----------
    target, current : numpy.ndarray
        (H, W) uint8 grey images.
    corners : numpy.ndarray
        (k, 2) target corners, array coordinates [px].
    centre : numpy.ndarray
        (2,) principal point, array coordinates [px].
    H : numpy.ndarray
        (3, 3) the warp, centred pixels.
    target_windows : tuple of numpy.ndarray, optional
        ``window_statistics(target, corners)``, when the caller keeps them (a sequence's
        target does not change); computed here otherwise.
    levels : int
        Pyramid levels of the Lucas-Kanade search (0: the images only, for an H known to
        within a few pixels).

    Returns
    -------
    Track
    """
    if target_windows is None:
        target_windows = window_statistics(target, corners)
    found, tracked = _tracked(target, current, centre, H, corners, target_windows, levels)
    current_px = apply(H, found - centre)
    shift = np.linalg.norm(found - corners, axis=1)
    return Track(H, corners - centre, current_px, shift, tracked & _seen(current_px, target))


def _tracked(
    target, current, centre, H, corners, target_windows, levels
) -> tuple[np.ndarray, np.ndarray]:
    """Where pyramidal Lucas-Kanade finds the target's corners (array coordinates) in the
    current image warped by H, ``warped(p) = current(H p)``, starting from the corners
    themselves; and whether it found them."""
    to_array = np.array([[1.0, 0.0, centre[0]], [0.0, 1.0, centre[1]], [0.0, 0.0, 1.0]])
    H_array = to_array @ H @ np.linalg.inv(to_array)
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    warped = cv2.warpPerspective(current, H_array, target.shape[::-1], flags=flags)
    gain = gain_of_windows(target_windows, window_statistics(warped, corners))
    warped = exposure_matched(warped, gain)
    start = corners.astype(np.float32).reshape(-1, 1, 2)
    found, status, _ = cv2.calcOpticalFlowPyrLK(
        target,
        warped,
        start,
        start.copy(),
        winSize=(WINDOW_PX, WINDOW_PX),
        maxLevel=levels,
        criteria=_CRITERIA,
        flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
    )
    return found.reshape(-1, 2).astype(float), status.ravel() == 1


def exposure_gain(
    reference: np.ndarray, image: np.ndarray, reference_px: np.ndarray, image_px: np.ndarray
) -> float:
    """How much brighter ``image`` is than ``reference`` where the same points are seen: the
    most common ratio of their windows' mean grey levels (a histogram's mode, refined) over
    the windows with texture in both, so that a flat occluder does not count and a moving
    object over many of the points moves the mode little.

    Parameters
    ----------
    reference, image : numpy.ndarray
        (H, W) uint8 grey images.
    reference_px, image_px : numpy.ndarray
        (k, 2) the same points in each, array coordinates [px].

    Returns
    -------
    float
        The gain (1: the same exposure; also when fewer than ``MIN_EXPOSURE_POINTS`` windows
        have texture in both to compare).
    """
    return gain_of_windows(
        window_statistics(reference, reference_px), window_statistics(image, image_px)
    )


def gain_of_windows(reference: Windows, image: Windows) -> float:
    """``exposure_gain`` from the windows' statistics (``window_statistics``) of the same
    points in the reference and in the image.

    Parameters
    ----------
    reference, image : tuple of numpy.ndarray
        (mean, standard deviation) of each window [grey levels], (k,) each.

    Returns
    -------
    float
        As ``exposure_gain``.
    """
    (mean_ref, spread_ref), (mean, spread) = reference, image
    textured = (spread_ref > MIN_WINDOW_SPREAD) & (spread > MIN_WINDOW_SPREAD)
    textured &= (mean_ref > MIN_WINDOW_SPREAD) & (mean > MIN_WINDOW_SPREAD)
    if textured.sum() < MIN_EXPOSURE_POINTS:
        return 1.0
    ratios = np.log(mean[textured] / mean_ref[textured])
    counts, edges = np.histogram(ratios, bins=np.arange(-1.0, 1.0 + 1e-9, EXPOSURE_BIN))
    mode = edges[np.argmax(counts)] + EXPOSURE_BIN / 2
    near = np.abs(ratios - mode) < 2 * EXPOSURE_BIN
    return float(np.exp(np.mean(ratios[near])))


def window_statistics(grey: np.ndarray, points: np.ndarray) -> Windows:
    """The mean and the standard deviation of the grey levels in the ``WINDOW_PX`` window
    around each point (the window clipped to the image).

    Parameters
    ----------
    grey : numpy.ndarray
        (H, W) uint8 image.
    points : numpy.ndarray
        (k, 2) array coordinates [px].

    Returns
    -------
    tuple of numpy.ndarray
        (mean, standard deviation) [grey levels], (k,) each.
    """
    half = WINDOW_PX // 2
    offsets = np.arange(-half, half + 1)
    column = np.clip(np.rint(points[:, 0]).astype(np.intp)[:, None] + offsets, 0, grey.shape[1] - 1)
    row = np.clip(np.rint(points[:, 1]).astype(np.intp)[:, None] + offsets, 0, grey.shape[0] - 1)
    flat = (row[:, :, None] * grey.shape[1] + column[:, None, :]).reshape(len(points), -1)
    patches = grey.ravel()[flat].astype(np.float32)  # one gather: a third cheaper than 2-D
    mean = patches.mean(axis=1)
    spread = np.sqrt(np.maximum(np.mean(patches * patches, axis=1) - mean * mean, 0.0))
    return mean.astype(float), spread.astype(float)


def exposure_matched(image: np.ndarray, gain: float) -> np.ndarray:
    """``image`` divided by ``gain`` where it differs from 1 by more than
    ``EXPOSURE_TOLERANCE`` (below that the ratios measure what the views show, not the
    exposure).

    Parameters
    ----------
    image : numpy.ndarray
        (H, W) uint8.
    gain : float
        From ``exposure_gain``.

    Returns
    -------
    numpy.ndarray
        (H, W) uint8.
    """
    if abs(gain - 1.0) < EXPOSURE_TOLERANCE:
        return image
    return cv2.convertScaleAbs(image, alpha=1.0 / gain)


def _seen(current_px: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Centred points whose window lies inside the image."""
    return np.all(np.abs(current_px) < np.asarray(target.shape[::-1]) / 2 - WINDOW_PX, axis=1)


def refine(
    target: np.ndarray, current: np.ndarray, corners: np.ndarray, centre: np.ndarray, H: np.ndarray
) -> Alignment | None:
    """H refined on the images (module docstring).

    The first pass fits H robustly (USAC/MAGSAC++ within ``FIRST_FIT_PX``) to every corner
    that moved less than ``FIRST_SHIFT_PX``: a consensus of a few matches can be pixels off,
    and then corners of the plane and of a panel move alike; later passes refit by the DLT.

    Parameters
    ----------
    target, current, corners, centre, H
        As for ``track``; H is the starting estimate.

    Returns
    -------
    Alignment or None
        None when fewer than 4 corners align.
    """
    first = track(target, current, corners, centre, H).within(FIRST_SHIFT_PX)
    if first.count < MIN_PLANE_MATCHES:
        return None
    H, inliers = cv2.findHomography(
        first.target_px, first.current_px, cv2.USAC_MAGSAC, FIRST_FIT_PX
    )
    if H is None or inliers.sum() < MIN_PLANE_MATCHES:
        return None
    best = Alignment(
        H / H[1, 1], first.target_px[inliers.ravel() > 0], first.current_px[inliers.ravel() > 0]
    )
    limit = max(FLOOR_PX, NOISE_FACTOR * best.rms_px)
    for _ in range(ITERATIONS):
        found = track(target, current, corners, centre, best.H).within(limit)
        if found.count < MIN_PLANE_MATCHES:
            return best
        try:
            best = Alignment(
                dlt(found.target_px, found.current_px), found.target_px, found.current_px
            )
        except DegenerateMatchesError:
            return best
        limit = max(FLOOR_PX, NOISE_FACTOR * best.rms_px)
    return best


def _cells(points: np.ndarray) -> np.ndarray:
    """The (column, row) cell of each point."""
    return np.floor(points / CELL_PX).astype(int)

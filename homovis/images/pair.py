"""Two camera images -> (h13, h33, phi, phi_t): features, matching, plane segmentation.

The front end of ``homovis.vision.frame`` is given plane and off-plane matches already
separated; a camera gives two images.  ``measure_images`` finds them:

1. features and descriptors (OpenCV: SIFT by default, ORB, or any ``cv2.<NAME>_create``
   the installed OpenCV has — ``detectors()``);
2. matches: nearest neighbours with Lowe's ratio test and, by default, a cross-check
   (a match is kept only if it is also the target feature's best match back);
3. the dominant plane, in pixels centred on the principal point: OpenCV's robust
   homography (USAC/MAGSAC++) on all the unlabelled matches, then on the rest, up to
   CANDIDATES consensus sets (``_consensus``); each H refined on the images themselves
   (``homovis.images.plane_alignment``: Shi-Tomasi corners of the target tracked by Lucas-Kanade
   into the current image warped by H) and the one whose corners cover the most of the
   view is the plane (only the largest when the identity fits half as many matches as it:
   the camera stood still, and a rival is an object that moved by itself, ``_stood_still``);
   its matches are those within a few times their RMS residual. If
   that plane's corners do not lie on one H (RMS above ``MAX_ALIGNED_RMS_PX``: no dominant
   plane in the scene), the alignment is dropped, H comes from the matches, and phi, phi_t
   and the epipoles from the essential matrix of all of them (``homovis.vision.essential``)
   when phi_t is measured;
   Without the images (``measure_matches`` given matches only, or ``align=False``) the
   plane is chosen from the matches (``_dominant_plane``) and refitted to them by the DLT
   (``_plane_matches``);
4. the rest, through ``homovis.vision.frame.measure``: H fitted by the DLT to the aligned
   corners (or to the plane matches), normalized by h22, and the epipoles from the
   matches clearly off the plane by MSAC, which separates parallax matches (its inliers)
   from mismatches (rejected): a mismatch does not pull the epipole;
5. the angles and statuses exactly as the simulated front end defines them: too few
   features or matches -> ``too_few_points``; H fits its own inliers badly ->
   ``bad_homography``; too little parallax, or a camera that did not move -> phi from H's
   first column and phi_t not measured (``phi_t_held``: a closed loop holds its last value).
   A camera that did not move has H = I (R = I and t = 0 for a plane at a finite depth):
   where H moves none of the plane's points by more than ``STILL_FACTOR`` times its own RMS
   residual there is no baseline, and whatever lies off the plane moved by itself (a person
   with a chessboard before a camera on a tripod); its "parallax" gives no epipole.

Pixel coordinates are centred on the principal point, by default the image centre
((W - 1) / 2, (H - 1) / 2 in array coordinates, pixel centres at integers).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from homovis.core.angles import phi_from_homography
from homovis.core.validation import (
    InputError,
    require_choice,
    require_count,
    require_in_range,
    require_positive,
)
from homovis.generated.statuses import Status
from homovis.images.plane_alignment import (
    COUNT_SHIFT_PX,
    Alignment,
    refine,
    target_corners,
    track,
)
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX
from homovis.vision.essential import essential_motion
from homovis.vision.frame import DEFAULT_PARALLAX_FLOOR_PX, FrontEndOptions, MatchSet, measure
from homovis.vision.homography import DegenerateMatchesError, apply, dlt
from homovis.vision.limits import MAX_PLANE_RMS_PX, MIN_OFFPLANE_MATCHES, MIN_PLANE_MATCHES

DEFAULT_RATIO = 0.75
DEFAULT_PLANE_THRESHOLD_PX = 2.0
DEFAULT_MAX_FEATURES = 4000
# Half OpenCV's default: about twice the features, most of them on small, distant surfaces;
# on 77 rendered pairs of the field of work the median h33 error fell from 9.1e-4 to 6.0e-4.
SIFT_CONTRAST_THRESHOLD = 0.02
# The epipoles count as measured only with at least this many parallax matches, and at least
# this fraction of all matches: a pure rotation leaves off the plane only the plane's
# near-threshold points and a few mismatches (about 1 % of the matches in rendered pairs,
# against 14-45 % with the parallax objects in view), which may happen to meet at a point.
MIN_PARALLAX_MATCHES = 8
MIN_PARALLAX_FRACTION = 0.05
# H within this many plane RMS residuals (at least the floor) of the identity on every plane
# point: the camera stood still (module docstring, step 5).
STILL_FACTOR = 3.0
STILL_FLOOR_PX = 0.1
OFF_PLANE_MARGIN = 2.0  # parallax matches lie at least this many plane thresholds off H
# The plane fit (``_plane_matches``, ``_dominant_plane``): refits, their inlier threshold
# (this many RMS residuals, at least the floor), and when a second consensus is the plane.
PLANE_REFITS = 2
PLANE_NOISE_FACTOR = 3.0
PLANE_FLOOR_PX = 0.75
CANDIDATES = 3  # consensus sets compared on the images for the plane ...
RIVAL_COUNT = 8  # ... each after the first with at least this many matches
RIVAL_MATCHES = 0.5
RIVAL_AREA = 2.0
# The alignment is kept only when its corners lie on one H to within this RMS [px]; beyond
# it they are not on a plane (a real scene without a dominant plane) and H comes from the
# matches alone. Chosen on the 625 rendered pairs of ``homovis.experiments.rendered`` (their
# aligned RMS: median 0.16 px, p99 0.58, largest 1.71 px, an oblique far view), evaluated on a
# real stereo pair (2.48 and 2.54 px; docs: the vision front end). The margins are thin.
MAX_ALIGNED_RMS_PX = 2.0


def detectors() -> tuple[str, ...]:
    """The feature detectors this OpenCV build offers with descriptors.

    Returns
    -------
    tuple of str
        Lower-case names (``cv2.<NAME>_create`` exists), e.g. ``sift``, ``orb``.
    """
    names = ("sift", "orb", "akaze", "brisk", "kaze")
    return tuple(n for n in names if hasattr(cv2, f"{n.upper()}_create"))


@dataclass(frozen=True)
class Features:
    """Keypoints and descriptors of one image.

    Parameters
    ----------
    points : numpy.ndarray
        (k, 2) keypoints in array coordinates (column, row) [px].
    descriptors : numpy.ndarray or None
        (k, d) their descriptors.
    detector : str
        The detector that found them.
    shape : tuple of int
        The image's (height, width) [px].
    image : numpy.ndarray, optional
        The grey image: the plane's alignment needs it.
    corners : numpy.ndarray, optional
        (c, 2) its Shi-Tomasi corners, for the alignment.
    """

    points: np.ndarray  # (k, 2)
    descriptors: np.ndarray | None
    detector: str
    shape: tuple[int, int]  # (height, width)
    image: np.ndarray | None = None  # the grey image: the plane's alignment needs it
    corners: np.ndarray | None = None  # its Shi-Tomasi corners (k, 2), for the alignment


@dataclass(frozen=True)
class ImageMatches:
    """Matched keypoints of an image pair and their classes.

    Parameters
    ----------
    target_px, current_px : numpy.ndarray
        (k, 2) array coordinates (column, row) [px].
    plane : numpy.ndarray of bool
        (k,) inliers of the plane's homography.
    parallax : numpy.ndarray of bool
        (k,) off the plane, through the epipole.
    features : tuple of int
        Keypoints found in the target and the current image.
    """

    target_px: np.ndarray  # (k, 2)
    current_px: np.ndarray  # (k, 2)
    plane: np.ndarray  # (k,) bool: inliers of the plane's homography
    parallax: np.ndarray  # (k,) bool: off the plane, through the epipole
    features: tuple[int, int] = (0, 0)  # keypoints found in the target and current images

    @property
    def rejected(self) -> np.ndarray:
        """The matches neither on the plane nor through the epipole: mismatches.

        Returns
        -------
        numpy.ndarray of bool
            (k,).
        """
        return ~(self.plane | self.parallax)

    def classified(self, plane: np.ndarray, parallax: np.ndarray) -> ImageMatches:
        """The same matches with new classes.

        Parameters
        ----------
        plane, parallax : numpy.ndarray of bool
            (k,) each.

        Returns
        -------
        ImageMatches
        """
        return ImageMatches(self.target_px, self.current_px, plane, parallax, self.features)


@dataclass(frozen=True)
class PairMeasurement:
    """What ``measure_images`` found.

    Parameters
    ----------
    status : Status
        ``OK``; ``PHI_T_HELD`` when the epipoles were not measured; ``TOO_FEW_POINTS`` or
        ``BAD_HOMOGRAPHY`` when there is no usable H.
    H : numpy.ndarray
        (3, 3) in centred pixels, h22 = 1.
    h13, h33 : float
        [px] and [-].
    phi : float
        Heading [rad].
    phi_t : float
        Bearing of the target [rad]; NaN unless the epipoles were measured.
    matches : ImageMatches
        The matches and their classes.
    principal_point : tuple of float
        The principal point used, array coordinates (column, row) [px].
    epipole_current, epipole_target : numpy.ndarray, optional
        (3,) homogeneous, centred pixels.
    plane_rms_px : float
        RMS residual of the plane matches under H [px].
    aligned_corners : int
        Corners H was fitted to when aligned on the images (0: from the matches alone).
    essential : bool
        phi, phi_t and the epipoles come from the essential matrix of all the matches (a
        scene without a dominant plane: ``homovis.vision.essential``).
    phi_from_column : bool
        phi comes from H's first column although the epipoles were measured (the tracker's
        default, ``homovis.images.tracking.TrackerOptions.phi_from``).
    """

    status: Status
    H: np.ndarray
    h13: float
    h33: float
    phi: float
    phi_t: float  # NaN unless the epipoles were measured
    matches: ImageMatches
    principal_point: tuple[float, float]  # array coordinates (column, row)
    epipole_current: np.ndarray | None = None  # homogeneous, centred pixels
    epipole_target: np.ndarray | None = None
    plane_rms_px: float = np.nan
    aligned_corners: int = 0  # corners H was fitted to when aligned on the images
    essential: bool = False  # the angles from the essential matrix, not from H
    phi_from_column: bool = False  # phi from H's first column, phi_t from the epipoles

    def record(self) -> dict:
        """The JSON record of ``homovis measure --json``.

        Returns
        -------
        dict
            Status, h13, h33, angles in degrees, H, the match counts, the principal point used
            (column, row) [px], the epipoles (homogeneous, centred pixels, unit norm; None
            when not measured) and what the angles came from (``angles_from``: ``epipoles``,
            ``homography`` when phi_t was not measured, ``homography_and_epipoles`` when phi
            came from H and phi_t from the epipoles, ``essential``; None without H).
        """
        m = self.matches
        return {
            "status": self.status.name.lower(),
            "h13": self.h13,
            "h33": self.h33,
            "phi_deg": float(np.degrees(self.phi)),
            "phi_t_deg": float(np.degrees(self.phi_t)),
            "H": self.H.tolist(),
            "plane_matches": int(m.plane.sum()),
            "parallax_matches": int(m.parallax.sum()),
            "rejected_matches": int(m.rejected.sum()),
            "features": list(m.features),
            "aligned_corners": self.aligned_corners,
            "principal_point_px": list(self.principal_point),
            "epipole_current": _homogeneous(self.epipole_current),
            "epipole_target": _homogeneous(self.epipole_target),
            "angles_from": self._angles_from(),
        }

    def with_phi_from_column(self, alpha_x: float) -> PairMeasurement:
        """This measurement with phi from H's first column (``homovis.core.angles``) where the
        epipoles gave it, phi_t still from the epipoles.

        Parameters
        ----------
        alpha_x : float
            The focal length assumed [px].

        Returns
        -------
        PairMeasurement
            Unchanged where phi already came from H (phi_t held) or from the essential
            matrix, or where H is not usable.
        """
        if self.status != Status.OK or self.essential:
            return self
        return replace(self, phi=float(phi_from_homography(self.H, alpha_x)), phi_from_column=True)

    def _angles_from(self) -> str | None:
        if self.essential:
            return "essential"
        if self.phi_from_column:
            return "homography_and_epipoles"
        return {Status.OK: "epipoles", Status.PHI_T_HELD: "homography"}.get(self.status)


def _homogeneous(epipole: np.ndarray | None) -> list[float] | None:
    """An epipole for the record: homogeneous, centred pixels, scaled to unit norm."""
    if epipole is None:
        return None
    return [float(value) for value in epipole / np.linalg.norm(epipole)]


def detect(
    image: np.ndarray, detector: str = "sift", max_features: int = DEFAULT_MAX_FEATURES
) -> Features:
    """Keypoints and descriptors of an image (the strongest ``max_features``).

    Parameters
    ----------
    image : numpy.ndarray
        (H, W) grey or (H, W, 3) colour; uint8, or other dtypes scaled to 0-255.
    detector : str
        One of ``detectors()``.
    max_features : int
        The most keypoints kept.

    Returns
    -------
    Features
    """
    grey = _grey(image, "image")
    require_choice("detector (this OpenCV's)", detector, detectors())
    limit = require_count("max_features", max_features, 8)
    create = getattr(cv2, f"{detector.upper()}_create")
    if detector == "sift":
        extractor = create(nfeatures=limit, contrastThreshold=SIFT_CONTRAST_THRESHOLD)
    else:
        extractor = create(limit) if detector == "orb" else create()
    keypoints, descriptors = extractor.detectAndCompute(grey, None)
    if len(keypoints) > limit:  # detectors without a feature limit of their own
        strongest = np.argsort([-k.response for k in keypoints])[:limit]
        keypoints = [keypoints[i] for i in strongest]
        descriptors = descriptors[strongest]
    points = np.array([k.pt for k in keypoints], dtype=float).reshape(-1, 2)
    return Features(points, descriptors, detector, grey.shape, grey, target_corners(grey))


def match(
    target: Features, current: Features, ratio: float = DEFAULT_RATIO, cross_check: bool = True
) -> ImageMatches:
    """Target features matched to current ones: the nearest neighbour with Lowe's ratio test.

    Parameters
    ----------
    target, current : Features
        Both images' features (same detector).
    ratio : float
        Lowe's ratio: nearest over second nearest below it [-].
    cross_check : bool
        Keep a match only where the target feature is also the current one's nearest.

    Returns
    -------
    ImageMatches
        Unclassified (no plane or parallax yet).
    """
    ratio = require_in_range("ratio", ratio, 0.0, 1.0)
    counts = (len(target.points), len(current.points))
    if min(counts) < 2 or target.descriptors is None or current.descriptors is None:
        return ImageMatches(np.zeros((0, 2)), np.zeros((0, 2)), *_unclassified(0), counts)
    binary = target.descriptors.dtype == np.uint8
    matcher = cv2.BFMatcher(cv2.NORM_HAMMING if binary else cv2.NORM_L2)
    pairs = matcher.knnMatch(target.descriptors, current.descriptors, k=2)
    kept = [p[0] for p in pairs if len(p) == 2 and p[0].distance < ratio * p[1].distance]
    query = np.array([m.queryIdx for m in kept], dtype=int)
    train = np.array([m.trainIdx for m in kept], dtype=int)
    if cross_check and len(kept):
        back = matcher.match(current.descriptors[train], target.descriptors)
        mutual = np.array([b.trainIdx for b in back]) == query
        query, train = query[mutual], train[mutual]
    # a keypoint found twice (two orientations at one place) would count its match twice
    located = np.column_stack([target.points[query], current.points[train]])
    _, first = np.unique(np.round(located, 3), axis=0, return_index=True)
    query, train = query[np.sort(first)], train[np.sort(first)]
    return ImageMatches(
        target.points[query], current.points[train], *_unclassified(len(query)), counts
    )


def measure_images(
    target_image: np.ndarray | Features,
    current_image: np.ndarray,
    alpha_x: float = DEFAULT_ALPHA_X_PX,
    principal_point: tuple[float, float] | None = None,
    detector: str = "sift",
    ratio: float = DEFAULT_RATIO,
    cross_check: bool = True,
    plane_threshold_px: float = DEFAULT_PLANE_THRESHOLD_PX,
    max_features: int = DEFAULT_MAX_FEATURES,
    rng: np.random.Generator | None = None,
    align: bool = True,
) -> PairMeasurement:
    """(h13, h33, phi, phi_t) of the current image relative to the target (module docstring).

    Parameters
    ----------
    target_image : numpy.ndarray or Features
        The target image, (H, W) grey or (H, W, 3) colour, or its ``Features`` (a closed loop
        detects them once).
    current_image : numpy.ndarray
        The current image, the same size.
    alpha_x : float
        The focal length assumed [px].
    principal_point : tuple of float, optional
        (column, row) [px]; the image centre when None.
    detector : str
        One of ``detectors()``.
    ratio, cross_check
        As for ``match``.
    plane_threshold_px : float
        Inlier threshold of the plane's homography [px].
    max_features : int
        The most keypoints per image.
    rng : numpy.random.Generator, optional
        Picks the epipole fit's hypotheses (default: fixed).
    align : bool
        Refine the plane's H on the images (``homovis.images.plane_alignment``).

    Returns
    -------
    PairMeasurement
    """
    alpha_x, centre = checked_options(np.shape(current_image), alpha_x, principal_point, ratio)
    plane_threshold_px = require_positive("plane_threshold_px", plane_threshold_px)
    current = detect(current_image, detector, max_features)
    if isinstance(target_image, Features):
        target = target_image
        if target.detector != detector:
            raise InputError(f"the target's features are {target.detector}, not {detector}")
    else:
        target = detect(target_image, detector, max_features)
    if target.shape != current.shape:
        raise InputError(
            f"the images must have the same size, got {target.shape[::-1]} and "
            f"{current.shape[::-1]} (width x height)"
        )
    matches = match(target, current, ratio, cross_check)
    views = (target, current) if align else None
    return measure_matches(matches, alpha_x, centre, plane_threshold_px, rng, views)


def measure_matches(
    matches: ImageMatches,
    alpha_x: float,
    centre: np.ndarray,
    threshold_px: float = DEFAULT_PLANE_THRESHOLD_PX,
    rng: np.random.Generator | None = None,
    views: tuple[Features, Features] | None = None,
) -> PairMeasurement:
    """Plane segmentation, H, epipoles and angles from unlabelled matches (steps 3-5 of the
    module docstring).

    Parameters
    ----------
    matches : ImageMatches
        The pair's matches.
    alpha_x : float
        The focal length assumed [px].
    centre : numpy.ndarray
        (2,) the principal point in array coordinates [px].
    threshold_px : float
        Inlier threshold of the plane's homography [px].
    rng : numpy.random.Generator, optional
        Picks the epipole fit's hypotheses.
    views : tuple of Features, optional
        The target and current features with their images: then the plane is chosen and its
        H refined on the images; without, from the matches alone.

    Returns
    -------
    PairMeasurement
    """
    p1, p2 = matches.target_px - centre, matches.current_px - centre
    point = (float(centre[0]), float(centre[1]))
    nan = np.nan
    failed = PairMeasurement(
        Status.TOO_FEW_POINTS, np.full((3, 3), nan), nan, nan, nan, nan, matches, point
    )
    if len(p1) < MIN_PLANE_MATCHES:
        return failed
    plane, residual, plane_threshold, fit, planar = _plane(p1, p2, threshold_px, views, centre)
    if plane.sum() < MIN_PLANE_MATCHES:
        return failed
    fit_target, fit_current = fit if fit is not None else (p1[plane], p2[plane])
    # off the plane by a clear margin: a match just outside the threshold is more likely a
    # plane point detected off by a pixel than parallax, whose direction it cannot give
    off = ~plane & (residual >= OFF_PLANE_MARGIN * plane_threshold)
    noise = float(np.sqrt(np.mean(residual[plane] ** 2))) if fit is not None else 0.0
    found = estimate_from_pairs(
        (fit_target, fit_current), (p1[off], p2[off]), alpha_x, noise, len(p1), rng
    )
    if found is None:
        return failed
    if not planar:  # the corners do not lie on one H
        found = found.without_a_plane(p1, p2, alpha_x)
    parallax = np.zeros(len(p1), bool)
    parallax[np.flatnonzero(off)[found.parallax]] = True
    aligned = len(fit_target) if fit is not None else 0
    return found.measurement(
        matches.classified(plane, parallax), point, found.plane_rms_px, aligned
    )


@dataclass(frozen=True)
class PairEstimate:
    """What the plane's fitted points and the off-plane pairs give (``estimate_from_pairs``).

    Parameters
    ----------
    status : Status
        ``OK``, ``PHI_T_HELD`` or ``BAD_HOMOGRAPHY``.
    H : numpy.ndarray
        (3, 3) centred pixels, h22 = 1.
    phi : float
        Heading [rad]: from the epipoles when measured, else from H's first column.
    phi_t : float
        Bearing of the target [rad]; NaN unless the epipoles were measured.
    parallax : numpy.ndarray of bool
        (m,) the off-plane pairs through the epipole.
    epipole_current, epipole_target : numpy.ndarray or None
        (3,) homogeneous, centred pixels.
    plane_rms_px : float
        RMS residual of the fitted points under H [px] (NaN without parallax).
    essential : bool
        phi, phi_t and the epipoles from the essential matrix (``PairMeasurement``).
    """

    status: Status
    H: np.ndarray
    phi: float
    phi_t: float
    parallax: np.ndarray
    epipole_current: np.ndarray | None = None
    epipole_target: np.ndarray | None = None
    plane_rms_px: float = np.nan
    essential: bool = False

    def measurement(
        self,
        matches: ImageMatches,
        principal_point: tuple[float, float],
        plane_rms_px: float,
        aligned_corners: int,
    ) -> PairMeasurement:
        """The ``PairMeasurement`` of this estimate.

        Parameters
        ----------
        matches : ImageMatches
            The frame's pairs, classified.
        principal_point : tuple of float
            (column, row) [px].
        plane_rms_px : float
            The plane's RMS residual to report [px].
        aligned_corners : int
            Corners H was fitted to when aligned on the images (0: from the matches).

        Returns
        -------
        PairMeasurement
        """
        return PairMeasurement(
            self.status,
            self.H,
            float(self.H[0, 2]),
            float(self.H[2, 2]),
            self.phi,
            self.phi_t,
            matches,
            principal_point,
            self.epipole_current,
            self.epipole_target,
            plane_rms_px,
            aligned_corners,
            self.essential,
        )

    def without_a_plane(
        self, target_px: np.ndarray, current_px: np.ndarray, alpha_x: float
    ) -> PairEstimate:
        """This estimate with the angles and the epipoles of the essential matrix of all the
        pairs, where it has them and phi_t was measured (a scene without a dominant plane:
        the epipoles through H's parallax lean with the compromise H).

        Parameters
        ----------
        target_px, current_px : numpy.ndarray
            (k, 2) every pair, centred pixels [px].
        alpha_x : float
            The focal length assumed [px].

        Returns
        -------
        PairEstimate
            Itself when phi_t was not measured or no essential matrix was found.
        """
        if self.status != Status.OK:
            return self
        motion = essential_motion(target_px, current_px, alpha_x)
        if motion is None:
            return self
        return replace(
            self,
            phi=motion.phi,
            phi_t=motion.phi_t,
            epipole_current=motion.epipole_current,
            epipole_target=motion.epipole_target,
            essential=True,
        )


def estimate_from_pairs(
    fit: tuple[np.ndarray, np.ndarray],
    offplane: tuple[np.ndarray, np.ndarray],
    alpha_x: float,
    noise_px: float,
    pairs: int,
    rng: np.random.Generator | None = None,
    parallax_floor_px: float = DEFAULT_PARALLAX_FLOOR_PX,
) -> PairEstimate | None:
    """H fitted to the plane's points, the epipoles from the off-plane pairs and the angles,
    with the statuses of step 5 of the module docstring (the detection path and the tracker
    share it).

    Parameters
    ----------
    fit : tuple of numpy.ndarray
        (target, current) (k, 2) centred points of the plane H is fitted to [px].
    offplane : tuple of numpy.ndarray
        (target, current) (m, 2) centred pairs clearly off the plane [px].
    alpha_x : float
        The focal length assumed [px].
    noise_px : float
        The plane points' noise, for the epipoles' threshold [px] (0: the floor).
    pairs : int
        All pairs of the frame, plane and off-plane: the epipoles count as measured only
        with at least ``MIN_PARALLAX_FRACTION`` of them through the epipole.
    rng : numpy.random.Generator, optional
        Picks the epipole fit's hypotheses.
    parallax_floor_px : float
        The least median parallax of the off-plane pairs for the epipoles to count as
        measured [px] (``FrontEndOptions.parallax_floor_px``).

    Returns
    -------
    PairEstimate or None
        None when no H can be fitted (fewer than 4 distinct points without parallax).
    """
    off_target, off_current = offplane
    none = np.zeros(len(off_target), bool)
    if len(off_target) < MIN_OFFPLANE_MATCHES:  # one homography for every pair: no parallax
        try:
            H = dlt(*fit)
        except DegenerateMatchesError:
            return None
        return PairEstimate(
            Status.PHI_T_HELD, H, float(phi_from_homography(H, alpha_x)), np.nan, none
        )
    try:
        found = measure(
            MatchSet(*fit),
            MatchSet(off_target, off_current),
            alpha_x,
            FrontEndOptions(match_noise_px=noise_px, parallax_floor_px=parallax_floor_px),
            rng=rng,
        )
    except DegenerateMatchesError:  # e.g. the plane's points on fewer than 4 distinct places
        nan = np.full((3, 3), np.nan)
        return PairEstimate(Status.BAD_HOMOGRAPHY, nan, np.nan, np.nan, none)
    parallax = none.copy()
    parallax[found.epipoles.inliers] = True
    measured = (
        bool(found.epipoles_reliable)
        and parallax.sum() >= MIN_PARALLAX_MATCHES
        and parallax.sum() >= MIN_PARALLAX_FRACTION * pairs
        and camera_moved(found.H, fit[0], float(found.plane_rms_px))
    )
    status = Status.OK if measured else Status.PHI_T_HELD
    if found.plane_rms_px > MAX_PLANE_RMS_PX:
        status = Status.BAD_HOMOGRAPHY
    return PairEstimate(
        status,
        found.H,
        float(found.phi) if measured else float(phi_from_homography(found.H, alpha_x)),
        float(found.phi_t) if measured else np.nan,
        parallax,
        found.epipoles.current,
        found.epipoles.target,
        float(found.plane_rms_px),
    )


def camera_moved(H: np.ndarray, target_px: np.ndarray, rms_px: float) -> bool:  # noqa: N803
    """Whether H is farther from the identity than its own noise on the plane's points: a
    camera that did not move has none of the baseline the epipoles need (module docstring).

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) target -> current, centred pixels.
    target_px : numpy.ndarray
        (k, 2) the plane points H was fitted to, target image, centred [px].
    rms_px : float
        H's RMS residual on them [px].

    Returns
    -------
    bool
        True when some point moves by more than ``STILL_FACTOR`` residuals (at least
        ``STILL_FLOOR_PX`` each).
    """
    shift = np.linalg.norm(apply(H, target_px) - target_px, axis=1)
    return bool(shift.max() > STILL_FACTOR * max(rms_px, STILL_FLOOR_PX))


def _plane(
    p1: np.ndarray,
    p2: np.ndarray,
    threshold_px: float,
    views: tuple[Features, Features] | None,
    centre: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, float, tuple[np.ndarray, np.ndarray] | None, bool]:
    """The plane's matches, every match's residual [px], the threshold that chose them [px],
    the points H is to be fitted to, and whether the scene has a plane: with the views, the
    consensus whose H aligns the most corners of the images and that H refined on them
    (``_aligned_plane``), the largest alone when the camera stood still (``_stood_still``);
    otherwise (when no consensus aligns, or its corners fit H worse
    than ``MAX_ALIGNED_RMS_PX``: no plane) ``_plane_matches`` and its matches."""
    candidates = _consensus(p1, p2, threshold_px)
    if _stood_still(p1, p2, threshold_px, candidates):
        candidates = candidates[:1]
    target, current = views if views is not None else (None, None)
    if target and current and target.image is not None and current.image is not None:
        corners = target.corners if target.corners is not None else target_corners(target.image)
        alignment = _aligned_plane(candidates, target.image, current.image, corners, centre)
        if alignment is not None and alignment.rms_px <= MAX_ALIGNED_RMS_PX:
            residual = np.linalg.norm(apply(alignment.H, p1) - p2, axis=-1)
            chosen = residual < threshold_px
            rms = float(np.sqrt(np.mean(residual[chosen] ** 2))) if chosen.any() else threshold_px
            threshold = min(threshold_px, max(PLANE_FLOOR_PX, PLANE_NOISE_FACTOR * rms))
            fit = (alignment.target_px, alignment.current_px)
            return residual < threshold, residual, threshold, fit, True
        planar = alignment is None  # aligned, but its corners are not on one plane
        return (*_plane_matches(p1, p2, threshold_px, candidates), None, planar)
    return (*_plane_matches(p1, p2, threshold_px, candidates), None, True)


def _stood_still(p1: np.ndarray, p2: np.ndarray, threshold_px: float, candidates: list) -> bool:
    """Whether the identity fits at least RIVAL_MATCHES as many matches (within
    ``threshold_px``) as the largest consensus: the camera stood still, or nearly, and a rival
    consensus is an object that moved by itself (a chessboard held before a camera on a
    tripod, whose corners cover more of the view than the room behind it).  On the 625
    rendered pairs of the accuracy study the identity fits at most 0.043 of the largest
    consensus's matches; 0.98-1.01 on a real still camera (docs: the vision front end)."""
    if len(candidates) < 2:
        return False
    still = np.linalg.norm(p2 - p1, axis=-1) < threshold_px
    return bool(still.sum() >= RIVAL_MATCHES * candidates[0][1].sum())


def _aligned_plane(
    candidates: list[tuple[np.ndarray, np.ndarray]],
    target: np.ndarray,
    current: np.ndarray,
    corners: np.ndarray,
    centre: np.ndarray,
) -> Alignment | None:
    """The candidate H, refined on the grey images, whose corners cover the most of the view."""
    refined = [refine(target, current, corners, centre, H) for H, _ in candidates]
    found = [r for r in refined if r is not None]
    if not found:
        return None
    coverage = [
        track(target, current, corners, centre, r.H).within(COUNT_SHIFT_PX).cells for r in found
    ]
    return found[int(np.argmax(coverage))]


def _plane_matches(
    p1: np.ndarray,
    p2: np.ndarray,
    threshold_px: float,
    candidates: list[tuple[np.ndarray, np.ndarray]],
) -> tuple[np.ndarray, np.ndarray, float]:
    """The dominant plane's matches: ``_dominant_plane``'s inliers, then PLANE_REFITS times
    H refitted by the DLT and the inliers taken again within PLANE_NOISE_FACTOR times their
    RMS residual (at least PLANE_FLOOR_PX, at most ``threshold_px``): off-plane points that
    fit within the threshold bias H, and a biased H pushes plane points off the plane.
    Returns the plane mask, every match's residual |p2 - H p1| [px] (inf without an H) and
    the threshold that chose the mask [px]."""
    H, plane = _dominant_plane(p1, p2, candidates)
    residual, threshold = np.full(len(p1), np.inf), threshold_px
    if H is not None:
        residual = np.linalg.norm(apply(H, p1) - p2, axis=-1)
    for _ in range(PLANE_REFITS):
        if plane.sum() < MIN_PLANE_MATCHES:
            break
        try:
            H = dlt(p1[plane], p2[plane])
        except DegenerateMatchesError:
            break
        residual = np.linalg.norm(apply(H, p1) - p2, axis=-1)
        rms = float(np.sqrt(np.mean(residual[plane] ** 2)))
        threshold = min(threshold_px, max(PLANE_FLOOR_PX, PLANE_NOISE_FACTOR * rms))
        plane = residual < threshold
    return plane, residual, threshold


def _consensus(
    p1: np.ndarray, p2: np.ndarray, threshold_px: float
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(H, inliers) of OpenCV's largest consensus, then of the largest among the remaining
    matches while it has at least RIVAL_COUNT of them (at most CANDIDATES in all): the
    plane's candidates, largest first."""
    found: list[tuple[np.ndarray, np.ndarray]] = []
    rest = np.arange(len(p1))
    while len(found) < CANDIDATES:
        H, inliers_of_rest = _usac(p1[rest], p2[rest], threshold_px)
        if H is None or (found and inliers_of_rest.sum() < RIVAL_COUNT):
            break
        inliers = np.zeros(len(p1), bool)
        inliers[rest[inliers_of_rest]] = True
        found.append((H, inliers))
        rest = rest[~inliers_of_rest]
    return found


def _dominant_plane(
    p1: np.ndarray, p2: np.ndarray, candidates: list[tuple[np.ndarray, np.ndarray]]
) -> tuple[np.ndarray | None, np.ndarray]:
    """(H, inliers) of the plane that covers the view, from the matches alone: the largest
    consensus, unless the second has at least RIVAL_MATCHES of its matches and spans more
    than RIVAL_AREA times its area in the current image — a textured object in front of the
    plane can hold the most matches in a small region (a panel at an oblique view, from
    15-25 m, in the rendered world)."""
    if not candidates:
        return None, np.zeros(len(p1), bool)
    first, first_inliers = candidates[0]
    if len(candidates) > 1:
        second, second_inliers = candidates[1]
        rival = second_inliers.sum() >= RIVAL_MATCHES * first_inliers.sum()
        if rival and _area(p2[second_inliers]) > RIVAL_AREA * _area(p2[first_inliers]):
            return second, second_inliers
    return first, first_inliers


def _usac(p1: np.ndarray, p2: np.ndarray, threshold_px: float):
    """OpenCV's USAC/MAGSAC++ homography and inliers (None and no inliers if it finds none)."""
    if len(p1) < MIN_PLANE_MATCHES:
        return None, np.zeros(len(p1), bool)
    H, inliers = cv2.findHomography(p1, p2, cv2.USAC_MAGSAC, threshold_px)
    if H is None or inliers is None:
        return None, np.zeros(len(p1), bool)
    return H, inliers.ravel().astype(bool)


def _area(points: np.ndarray) -> float:
    """Area of the convex hull of image points [px^2]."""
    if len(points) < 3:
        return 0.0
    return float(cv2.contourArea(cv2.convexHull(points.astype(np.float32))))


def _unclassified(count: int) -> tuple[np.ndarray, np.ndarray]:
    return np.zeros(count, bool), np.zeros(count, bool)


def _grey(image: np.ndarray, name: str) -> np.ndarray:
    """A 2-D uint8 image from grey, RGB or RGBA input; InputError for anything else."""
    array = np.asarray(image)
    if array.ndim == 3 and array.shape[-1] in (3, 4):
        code = cv2.COLOR_RGB2GRAY if array.shape[-1] == 3 else cv2.COLOR_RGBA2GRAY
        array = cv2.cvtColor(_as_uint8(array, name), code)
    elif array.ndim != 2:
        raise InputError(f"{name} must be (H, W) grey or (H, W, 3) colour, got shape {array.shape}")
    array = _as_uint8(array, name)
    if min(array.shape) < 16:
        raise InputError(f"{name} is too small ({array.shape[1]} x {array.shape[0]} px)")
    return array


def _as_uint8(array: np.ndarray, name: str) -> np.ndarray:
    if array.dtype == np.uint8:
        return array
    if array.dtype == bool or not np.issubdtype(array.dtype, np.number):
        raise InputError(f"{name} must be numeric pixel values, got dtype {array.dtype}")
    top = 1.0 if np.issubdtype(array.dtype, np.floating) and array.max() <= 1.0 else 255.0
    if np.issubdtype(array.dtype, np.integer) and array.max() > 255:
        top = float(np.iinfo(array.dtype).max)
    return np.clip(np.rint(array * (255.0 / top)), 0, 255).astype(np.uint8)


def checked_options(
    shape: tuple[int, ...],
    alpha_x: float,
    principal_point: tuple[float, float] | None,
    ratio: float,
) -> tuple[float, np.ndarray]:
    """What ``measure_images`` is told, checked before any work: the focal length within
    ``ALPHA_X_BOUND_PX``, the principal point inside the image, Lowe's ratio in [0, 1].

    Parameters
    ----------
    shape : tuple of int
        The image's shape, (height, width[, channels]).
    alpha_x : float
        Focal length [px].
    principal_point : tuple of float or None
        (column, row) [px]; None: the image centre.
    ratio : float
        Lowe's ratio [-].

    Returns
    -------
    alpha_x : float
    centre : numpy.ndarray
        (2,) the principal point [px].

    Raises
    ------
    InputError
        Naming the value out of range.
    """
    alpha_x = require_in_range("alpha_x", alpha_x, *ALPHA_X_BOUND_PX)
    centre = _principal_point(principal_point, shape)
    require_in_range("ratio", ratio, 0.0, 1.0)
    return alpha_x, centre


def _principal_point(given: tuple[float, float] | None, shape: tuple[int, ...]) -> np.ndarray:
    """(column, row) of the principal point, inside the image of ``shape``; default its
    centre."""
    if given is None:
        return np.array([(shape[1] - 1) / 2, (shape[0] - 1) / 2])
    point = np.asarray(given, dtype=float)
    if point.shape != (2,) or not np.all(np.isfinite(point)):
        raise InputError(f"principal_point must be two finite numbers (u, v), got {given!r}")
    height, width = shape[:2]
    if not (0 <= point[0] <= width - 1 and 0 <= point[1] <= height - 1):
        raise InputError(
            f"principal_point must lie in the image, u in [0, {width - 1}] and v in "
            f"[0, {height - 1}] px, got ({point[0]:g}, {point[1]:g})"
        )
    return point

"""Images at camera rate: detect once against the target, then track the plane frame to frame.

``measure_images`` detects and matches features in every frame and refines the plane on the
images: about 0.2 s a frame.  A camera sequence changes little from one frame to the next,
so ``PlaneTracker`` detects once and then, each frame:

1. **tracks** ``PREDICTION_CORNERS`` of the previous frame's plane corners (spread over
   them) and the off-plane points (pyramidal Lucas-Kanade from the previous frame,
   ``window_px`` and ``levels``), and fits the predicted H (target -> current) to the plane
   corners robustly (USAC/MAGSAC++); the prediction only seeds step 2 (tracking all 200
   gave the same h13 and h33 errors along the rendered loop from the start of Fig. 4);
2. **corrects** H against the target image itself, so that nothing drifts: up to
   ``plane_corners`` Shi-Tomasi corners of the target (the previous frame's inliers first,
   then new ones from the whole target, well spread: the **replenished** points) are tracked
   from the target into the current image warped by the predicted H
   (``homovis.images.plane_alignment.track``, one pass), and H is refitted to those that fit
   one homography (USAC/MAGSAC++, then the DLT on those within ``NOISE_FACTOR`` RMS
   residuals);
3. measures the epipoles and the angles from the corrected H and the tracked off-plane
   points exactly as the detection path does (``homovis.images.pair.estimate_from_pairs``).

It goes back to detection (``measure_images``, the whole pipeline) when tracking degrades:
fewer than ``min_inliers`` corners fit H; their RMS residual above ``max_residual_px``; the
corrected H moves one of its corners more than ``max_jump_px`` from where the tracked
prediction put it; and on the frame after a loss.  Those frames are detected on the control
path (``REDETECTED``): tracking has no H to give.  A frame neither tracking nor detection gives
an H is ``LOST``: its measurement says so (``too_few_points`` or ``bad_homography``) and the
next frame detects again.

Two re-detections are wanted while the plane is still tracked: the off-plane points being
lost (fewer than ``PARALLAX_MARGIN`` times what the epipoles need), at most once every
``parallax_gap`` frames, or every ``NO_PARALLAX_RETRY_GAPS`` times that after a detection
that found no parallax; and optionally every ``redetect_every`` frames.  With
``adopt_after_s`` > 0 (the default) they run **off the control path**.  The frame is
tracked and measured as usual (``TRACKED``, with the cause set), and the detection of that
frame runs on a worker thread.  ``adopt_after_s`` later (a
whole number of frame periods, ``PlaneTracker.adopt_frames``) the tracker adopts it
(``adopted``): its off-plane points, carried from the detected frame into the current one by
Lucas-Kanade seeded where the plane's motion between the two frames puts them; and its plane
corners chosen afresh as after a detection (those the detection's H did not align on its
frame are left out for ``parallax_gap`` frames).  The plane's H stays tracked.  The frame of
adoption is fixed, so a sequence gives the same measurements however fast the worker is: if
it has not finished, that frame waits for it (``waited_ms``).  With ``adopt_after_s`` = 0
these detections, too, replace the frame's measurement (``REDETECTED``).

The heading: by default (``TrackerOptions.phi_from = "column"``) every frame's phi comes from
the corrected H's first column (``homovis.core.angles.phi_from_first_column``), which no
translation enters and which is corrected against the target each frame, and phi_t alone from
the epipoles.  The off-plane points behind the epipoles are carried from frame to frame
between detections, and their drift biases the heading they give: along a rendered approach
from 12 m the epipoles' phi was off by 0.043 deg at the median (0.099 deg beyond 3 m) against
0.015 deg from the column (``homovis.experiments.tracking.heading_sources_outcome``).  The
identity holds for a plane whose normal has no component along the image's x axis, the model
every law here assumes; ``"epipoles"`` gives the detection path's rule.

The bearing: phi_t counts as measured on a tracked frame only while the tracked off-plane
points' median parallax is at least ``parallax_floor_px`` (6 px).  Near the target a
parallax of a few pixels still passed the detection path's test (three times the plane's
residual, about 0.3 px here), and the epipoles it gave were off by degrees.  The floor was
chosen on three rendered open-loop approaches (``homovis.experiments.tracking
.parallax_floor_outcome``): the smallest of 0, 2, 4, 6, 8 and 10 px with phi_t's p90 error
within 2 m of the target under issue 29's 0.9 deg (2.99 deg without a floor, 2.80 at 4 px,
0.57 at 6 px, where 70 of those 304 frames still measure it).

Every frame's ``TrackRecord`` says what happened (``TrackState``, ``RedetectCause``, generated
from ``derivation/statuses.py`` with their C enums) and counts what the tracker decided.
The thresholds were measured on rendered sequences (``homovis.experiments.tracking``).

Exposure: Lucas-Kanade assumes constant brightness, and a camera's exposure changes.  Each
frame whose gain over the previous frame (measured at the points tracked into it) exceeds a
tolerance is divided by it and tracked again, and the warped frame is divided by its gain
over the target before the correction
(``homovis.images.plane_alignment.exposure_gain``: the mode of the window ratios at the
tracked points, which an occluder over half of them does not move).
"""

from __future__ import annotations

import functools
import os
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from homovis.core.validation import InputError, require_bounds, require_choice, require_positive
from homovis.generated.statuses import RedetectCause, Status, TrackState
from homovis.images.pair import (
    DEFAULT_PLANE_THRESHOLD_PX,
    MIN_PARALLAX_FRACTION,
    MIN_PARALLAX_MATCHES,
    OFF_PLANE_MARGIN,
    PLANE_FLOOR_PX,
    Features,
    ImageMatches,
    PairMeasurement,
    _grey,
    checked_options,
    detect,
    estimate_from_pairs,
    measure_images,
)
from homovis.images.plane_alignment import (
    CELL_PX,
    COUNT_SHIFT_PX,
    EXPOSURE_TOLERANCE,
    WINDOW_PX,
    exposure_gain,
    exposure_matched,
    track,
    window_statistics,
)
from homovis.model.camera import DEFAULT_ALPHA_X_PX
from homovis.vision.homography import DegenerateMatchesError, apply, dlt
from homovis.vision.limits import MIN_PLANE_MATCHES

NOISE_FACTOR = 3.0  # the corrected H is refitted to corners within this many RMS residuals ...
FLOOR_PX = 0.3  # ... and at least this ...
CEILING_PX = 0.6  # ... and at most this (a looser fit would take in what lies near the plane)
PREDICTION_FIT_PX = 1.0  # USAC threshold of the predicted and the first corrected fit [px]
PREDICTION_CORNERS = 100  # plane corners tracked from frame to frame for the prediction
# The correction searches the images only (no pyramid): the prediction puts the corners within
# a pixel or two (a worse one is a jump: detect again), and the pyramid cost as much as the search.
CORRECTION_LEVELS = 0
GAIN_POINTS = 64  # of them, the exposure step from frame to frame is measured at
REJECT_PX = 2.0  # a corner this far off the corrected H is left out for a while [px]
# Fewer tracked off-plane points than this many times what the epipoles need
# (``homovis.images.pair``: MIN_PARALLAX_MATCHES, MIN_PARALLAX_FRACTION of all pairs): the
# parallax is being lost, detect again before phi_t must be held.
PARALLAX_MARGIN = 2.0
MIN_PARALLAX_POINTS = 8  # a detection with twice this many parallax matches had parallax
# After a detection without parallax, detect again for it this many parallax gaps later (the
# scene's off-plane parts grow as the robot nears them).
NO_PARALLAX_RETRY_GAPS = 5
ANCHOR_SHIFT_PX = 1.5  # off-plane points corrected on the target image by less than this ...
ANCHOR_ERROR = 6.0  # ... where their window differs from the target's by less (grey levels)
BORDER_PX = 12  # points this close to the image border are dropped
FAILED = (Status.TOO_FEW_POINTS, Status.BAD_HOMOGRAPHY)
PHI_SOURCES = ("column", "epipoles")  # TrackerOptions.phi_from
PARALLAX_FLOOR_PX = 6.0  # TrackerOptions.parallax_floor_px (module docstring, "The bearing")


@dataclass(frozen=True)
class TrackerOptions:
    """What the tracker tracks and when it detects again (module docstring).

    Parameters
    ----------
    plane_corners : int
        Target corners aligned per frame.
    window_px : int
        Lucas-Kanade window from frame to frame [px] (odd).
    levels : int
        Pyramid levels from frame to frame (0: the image only).
    min_inliers : int
        Fewer corners fitting H: detect again.
    max_residual_px : float
        RMS residual of the corners above this: detect again [px].
    max_jump_px : float
        The corrected H moving one of its corners farther than this from where the tracked
        prediction put it: detect again [px].
    parallax_gap : int
        Frames at least between two re-detections for lost parallax.
    redetect_every : int
        Detect every this many frames regardless (0: never).
    adopt_after_s : float
        How long after it started a re-detection wanted while tracking (lost parallax,
        periodic) is adopted, rounded up to whole frame periods [s]; it runs on a worker
        thread meanwhile (0: on the control path, replacing that frame's measurement).  Above
        the detection's cost (about 0.2 s on a 2-core machine), no frame waits for it.
    parallax_floor_px : float
        The least median parallax of the tracked off-plane points for the epipoles, and so
        phi_t, to count as measured on a tracked frame [px] (module docstring, "The
        bearing"); below it phi_t is held (``PHI_T_HELD``).
    phi_from : str
        Where each frame's heading phi comes from (module docstring, "The heading"):
        ``"column"``, H's first column on every frame (phi_t still from the epipoles), or
        ``"epipoles"``, the epipoles where they were measured, as the detection path does.
    """

    plane_corners: int = 200
    window_px: int = 15
    levels: int = 2
    min_inliers: int = 30
    max_residual_px: float = 0.5
    max_jump_px: float = 4.0
    parallax_gap: int = 20
    redetect_every: int = 0
    adopt_after_s: float = 0.3
    parallax_floor_px: float = PARALLAX_FLOOR_PX
    phi_from: str = "column"

    BOUNDS = {
        "plane_corners": (8, 5000),
        "window_px": (5, 101),
        "levels": (0, 6),
        "min_inliers": (MIN_PLANE_MATCHES, 5000),
        "max_residual_px": (0.01, 10.0),
        "max_jump_px": (0.1, 1000.0),
        "parallax_gap": (1, 100_000),
        "redetect_every": (0, 100_000),
        "adopt_after_s": (0.0, 10.0),
        "parallax_floor_px": (0.0, 1000.0),
    }

    def __post_init__(self) -> None:
        require_bounds(self, self.BOUNDS)
        require_choice("phi_from", self.phi_from, PHI_SOURCES)
        if self.window_px % 2 == 0:
            raise InputError(f"window_px must be odd, got {self.window_px}")
        if self.min_inliers > self.plane_corners:
            raise InputError(
                f"min_inliers ({self.min_inliers}) must not exceed plane_corners "
                f"({self.plane_corners})"
            )


@dataclass(frozen=True)
class TrackRecord:
    """What the tracker did with one frame.

    Parameters
    ----------
    state : TrackState
        Detected, tracked, re-detected or lost.
    cause : RedetectCause
        Why it detected again (``NONE`` otherwise).
    tracked : int
        Points carried from the previous frame (plane corners and off-plane points).
    replenished : int
        Plane corners aligned this frame that were not tracked in the previous one.
    inliers : int
        Corners H was fitted to.
    offplane : int
        Off-plane points tracked.
    residual_px : float
        RMS residual of the corners under H [px] (NaN when detected).
    redetections : int
        Re-detections so far (those started in the background included).
    adopted : bool
        This frame took the off-plane points of a background re-detection.
    detection_ms : float
        That detection's own cost on its worker [ms] (NaN on other frames).
    waited_ms : float
        How long this frame waited for it [ms] (0 when it had finished).
    """

    state: TrackState
    cause: RedetectCause = RedetectCause.NONE
    tracked: int = 0
    replenished: int = 0
    inliers: int = 0
    offplane: int = 0
    residual_px: float = np.nan
    redetections: int = 0
    adopted: bool = False
    detection_ms: float = np.nan
    waited_ms: float = 0.0

    def record(self) -> dict:
        """The record as plain JSON values (state and cause in lower case).

        Returns
        -------
        dict
        """
        return {
            "track_state": self.state.name.lower(),
            "redetect_cause": self.cause.name.lower(),
            "points_tracked": self.tracked,
            "points_replenished": self.replenished,
            "inliers": self.inliers,
            "offplane_points": self.offplane,
            "residual_px": None if np.isnan(self.residual_px) else self.residual_px,
            "redetections": self.redetections,
            "adopted_detection": self.adopted,
            "detection_ms": None if np.isnan(self.detection_ms) else self.detection_ms,
            "waited_ms": self.waited_ms,
        }


@dataclass(frozen=True)
class TrackedFrame:
    """One frame measured by the tracker: ``measure_images``'s result and the track record.

    Parameters
    ----------
    measurement : PairMeasurement
        As ``measure_images`` gives it.
    track : TrackRecord
        What the tracker did.
    """

    measurement: PairMeasurement
    track: TrackRecord

    def record(self) -> dict:
        """``measure --json``'s record with the track record's fields.

        Returns
        -------
        dict
        """
        return {**self.measurement.record(), **self.track.record()}


@dataclass
class _Track:
    """The state carried from frame to frame."""

    H: np.ndarray  # (3, 3) target -> current, centred pixels
    previous: np.ndarray  # the previous frame, grey
    corners: np.ndarray  # (k,) indices into the target's corner pool: last frame's inliers
    off_target: np.ndarray  # (m, 2) off-plane points, target image, centred [px]
    off_current: np.ndarray  # (m, 2) where they were in the previous frame, array coordinates
    rms_px: float  # the last correction's RMS residual [px]
    had_parallax: bool  # the last detection found parallax
    since_detection: int = 0  # frames since the last detection
    rejected_at: np.ndarray = field(default_factory=lambda: np.zeros(0, int))


@dataclass(frozen=True)
class _Pending:
    """A re-detection running on the worker thread."""

    result: Future  # of _timed_detection's (measurement, corner marks, cost [s])
    image: np.ndarray  # the frame it detects, grey
    H: np.ndarray  # the tracked H of that frame (target -> it), centred pixels
    due: int  # the tracker's frame number that adopts it


@dataclass(frozen=True)
class _OffPlane:
    """A frame's off-plane points: tracked from the previous frame, or adopted from a
    background re-detection (then with its cost and the wait for it)."""

    target: np.ndarray  # (m, 2) target image, centred [px]
    current: np.ndarray  # (m, 2) this frame, array coordinates [px]
    had_parallax: bool  # the detection they came from found parallax
    adopted: bool = False
    detection_ms: float = np.nan
    waited_ms: float = 0.0
    rejected_at: np.ndarray | None = None  # the detection's corner marks (_rejected_after)


class PlaneTracker:
    """The tracking front end for one image sequence (module docstring).

    Parameters
    ----------
    target : numpy.ndarray or Features
        The target image, (H, W) grey or (H, W, 3) colour, or its ``Features``.
    alpha_x : float
        The focal length assumed [px].
    principal_point : tuple of float, optional
        (column, row) [px]; the image centre when None.
    options : TrackerOptions, optional
        Thresholds and sizes.
    detector : str
        The detector of the detection path (``homovis.images.pair.detectors()``).
    period_s : float
        The frames' period [s]: ``adopt_after_s`` in frames (``adopt_frames``).
    """

    def __init__(
        self,
        target: np.ndarray | Features,
        alpha_x: float = DEFAULT_ALPHA_X_PX,
        principal_point: tuple[float, float] | None = None,
        options: TrackerOptions | None = None,
        detector: str = "sift",
        period_s: float = 0.1,
    ) -> None:
        self.target = target if isinstance(target, Features) else detect(target, detector)
        if self.target.image is None or self.target.corners is None:
            raise InputError("the target's Features must carry its image and corners (detect)")
        self._target_image: np.ndarray = self.target.image
        self._corners: np.ndarray = self.target.corners
        self.detector = self.target.detector
        self.alpha_x, self.centre = checked_options(
            self.target.shape, alpha_x, principal_point, 0.5
        )
        self.options = options or TrackerOptions()
        if not isinstance(self.options, TrackerOptions):
            raise InputError(f"options must be a TrackerOptions, got {type(options).__name__}")
        period_s = require_positive("period_s", period_s)
        after = self.options.adopt_after_s
        self.adopt_frames = int(np.ceil(after / period_s - 1e-9)) if after > 0 else 0
        self._order = _spread_order(self._corners)
        self._pool = self._corners - self.centre  # centred target corners
        self._windows = window_statistics(self._target_image, self._corners)
        self._state: _Track | None = None
        self._pending: _Pending | None = None
        self._frames = 0
        self.redetections = 0

    def measure(self, image: np.ndarray, rng: np.random.Generator | None = None) -> TrackedFrame:
        """This frame's measurement and what the tracker did.

        Parameters
        ----------
        image : numpy.ndarray
            The frame, (H, W) grey or (H, W, 3) colour, the target's size.
        rng : numpy.random.Generator, optional
            Picks the epipole fit's hypotheses.

        Returns
        -------
        TrackedFrame
        """
        tracked = self._measure(image, rng)
        if self.options.phi_from == "epipoles":
            return tracked
        return replace(tracked, measurement=tracked.measurement.with_phi_from_column(self.alpha_x))

    def _measure(self, image: np.ndarray, rng: np.random.Generator | None) -> TrackedFrame:
        """``measure`` with phi as the detection path gives it."""
        grey = _grey(image, "image")
        if grey.shape != self.target.shape:
            raise InputError(
                f"the frame must have the target's size {self.target.shape[::-1]}, got "
                f"{grey.shape[::-1]} (width x height)"
            )
        self._frames += 1
        state, cause = self._state, RedetectCause.NONE
        if state is None and self._frames > 1:
            cause = RedetectCause.AFTER_LOSS
        elif state is not None:
            every = self.options.redetect_every
            periodic = bool(every) and state.since_detection + 1 >= every
            if periodic and not self.adopt_frames:
                cause = RedetectCause.PERIODIC
            else:
                tracked = self._track(grey, state, rng, periodic)
                if isinstance(tracked, TrackedFrame):
                    return tracked
                cause = tracked
        return self._detect(grey, cause, rng)

    def _detect(
        self, grey: np.ndarray, cause: RedetectCause, rng: np.random.Generator | None
    ) -> TrackedFrame:
        """The detection path on this frame; the track restarts from its result (and a
        background re-detection still running is dropped)."""
        if self._pending is not None:
            self._pending.result.cancel()
            self._pending = None
        found = measure_images(self.target, grey, self.alpha_x, _point(self.centre), rng=rng)
        first = self._frames == 1
        if not first:
            self.redetections += 1
        if found.status in FAILED:
            self._state = None
            return TrackedFrame(
                found, TrackRecord(TrackState.LOST, cause, redetections=self.redetections)
            )
        off = self._detected_parallax(found)
        rejected_at = self._rejected_after(grey, found.H, self._frames)
        self._state = _Track(
            found.H,
            grey,
            self._visible(found.H, np.zeros(0, int), rejected_at),
            off.target,
            off.current,
            found.plane_rms_px if np.isfinite(found.plane_rms_px) else FLOOR_PX / NOISE_FACTOR,
            off.had_parallax,
            rejected_at=rejected_at,
        )
        state = TrackState.DETECTED if first else TrackState.REDETECTED
        record = TrackRecord(
            state,
            cause,
            inliers=found.aligned_corners or int(found.matches.plane.sum()),
            offplane=len(off.target),
            redetections=self.redetections,
        )
        return TrackedFrame(found, record)

    def _detected_parallax(self, found: PairMeasurement) -> _OffPlane:
        """A detection's parallax matches, on the frame it detected, and whether it had
        parallax (``MIN_PARALLAX_POINTS`` twice over)."""
        matches = found.matches
        return _OffPlane(
            matches.target_px[matches.parallax] - self.centre,
            matches.current_px[matches.parallax],
            bool(matches.parallax.sum() >= 2 * MIN_PARALLAX_POINTS),
        )

    def _rejected_after(self, grey: np.ndarray, H: np.ndarray, frame: int) -> np.ndarray:
        """The target corners a detection's H does not align on its frame (one alignment pass),
        marked as rejected on that frame (retried ``parallax_gap`` frames on); the others are
        cleared."""
        aligned = track(self._target_image, grey, self._corners, self.centre, H, self._windows)
        on_plane = aligned.tracked & (aligned.shift_px < COUNT_SHIFT_PX)
        return np.where(on_plane, -(10**9), frame)

    def _track(
        self, grey: np.ndarray, state: _Track, rng: np.random.Generator | None, periodic: bool
    ) -> TrackedFrame | RedetectCause:
        """Steps 1-3 of the module docstring, or why the frame must be detected again."""
        found = self._plane(grey, state)
        if isinstance(found, RedetectCause):
            return found
        H, inliers, rms, tracked, off = found
        if self._pending is not None and self._frames >= self._pending.due:
            off = self._adopted(grey, H, off)
        off_target = off.target
        off_current = self._anchored(grey, off_target, off.current)
        wanted = self._wanted(len(inliers), len(off_target), off.had_parallax, state, periodic)
        if wanted != RedetectCause.NONE and not self.adopt_frames:
            return wanted
        measurement, through = self._estimate(H, inliers, rms, off_target, off_current, rng)
        if measurement.status == Status.OK:  # drop the points the epipole fit rejected
            off_target, off_current = off_target[through], off_current[through]
        since = state.since_detection + 1
        if wanted != RedetectCause.NONE:  # off the control path: adopted adopt_frames on
            self._start(grey, H, rng)
            since = 0
        replenished = int(np.sum(~np.isin(inliers, state.corners)))
        corners, rejected_at = inliers, state.rejected_at
        if off.rejected_at is not None:  # the corners chosen afresh, as after a detection
            rejected_at = off.rejected_at
            corners = self._visible(H, np.zeros(0, int), rejected_at)
        self._state = _Track(
            H, grey, corners, off_target, off_current, rms, off.had_parallax, since, rejected_at
        )
        record = TrackRecord(
            TrackState.TRACKED,
            wanted,
            tracked,
            replenished,
            len(inliers),
            len(off_target),
            rms,
            self.redetections,
            off.adopted,
            off.detection_ms,
            off.waited_ms,
        )
        return TrackedFrame(measurement, record)

    def _plane(
        self, grey: np.ndarray, state: _Track
    ) -> tuple[np.ndarray, np.ndarray, float, int, _OffPlane] | RedetectCause:
        """Steps 1 and 2: (the corrected H, its corners' pool indices, their RMS residual [px],
        the points tracked from the previous frame, the off-plane points tracked), or why the
        frame must be detected again."""
        options = self.options
        carried = _spread_subset(state.corners, PREDICTION_CORNERS)
        previous = apply(state.H, self._pool[carried]) + self.centre
        points = np.concatenate([previous, state.off_current]).astype(np.float32)
        moved, ok = _lucas_kanade(state.previous, grey, points, options)
        sample = _spread_subset(np.flatnonzero(ok), GAIN_POINTS)
        gain = exposure_gain(state.previous, grey, points[sample], moved[sample])
        if abs(gain - 1.0) >= EXPOSURE_TOLERANCE:  # an exposure step: track again, matched
            moved, ok = _lucas_kanade(state.previous, exposure_matched(grey, gain), points, options)
        ok &= _inside(moved, grey.shape)
        plane_ok, off_ok = ok[: len(previous)], ok[len(previous) :]
        if plane_ok.sum() < options.min_inliers:
            return RedetectCause.FEW_INLIERS
        predicted = _robust_fit(
            self._pool[carried[plane_ok]], moved[: len(previous)][plane_ok] - self.centre
        )
        if predicted is None:
            return RedetectCause.FEW_INLIERS
        corrected = self._correct(grey, predicted, state)
        if corrected is None or len(corrected[1]) < options.min_inliers:
            return RedetectCause.FEW_INLIERS
        H, inliers, rms = corrected
        if rms > options.max_residual_px:
            return RedetectCause.RESIDUAL
        if _largest_shift(H, predicted, self._pool[inliers]) > options.max_jump_px:
            return RedetectCause.JUMP
        off = _OffPlane(
            state.off_target[off_ok], moved[len(previous) :][off_ok], state.had_parallax
        )
        return H, inliers, rms, int(ok.sum()), off

    def _wanted(
        self, inliers: int, offplane: int, had_parallax: bool, state: _Track, periodic: bool
    ) -> RedetectCause:
        """Whether a tracked frame wants a re-detection: its off-plane points lost (at most
        once every ``parallax_gap`` frames, or ``NO_PARALLAX_RETRY_GAPS`` times that after a
        detection without parallax), or the periodic one; none while one is running in the
        background."""
        if self._pending is not None:
            return RedetectCause.NONE
        needed = max(MIN_PARALLAX_MATCHES, MIN_PARALLAX_FRACTION * (inliers + offplane))
        gap = self.options.parallax_gap * (1 if had_parallax else NO_PARALLAX_RETRY_GAPS)
        if offplane < PARALLAX_MARGIN * needed and state.since_detection + 1 >= gap:
            return RedetectCause.PARALLAX
        return RedetectCause.PERIODIC if periodic else RedetectCause.NONE

    def _start(self, grey: np.ndarray, H: np.ndarray, rng: np.random.Generator | None) -> None:
        """Detect this frame on the worker thread, to be adopted ``adopt_frames`` frames on;
        its epipole fit draws from a generator seeded from ``rng`` here, on this thread."""
        seed = None if rng is None else int(rng.integers(2**63))
        worker = _detection_worker(os.getpid())
        result = worker.submit(self._timed_detection, grey, seed, self._frames)
        self._pending = _Pending(result, grey, H, self._frames + self.adopt_frames)
        self.redetections += 1

    def _timed_detection(
        self, grey: np.ndarray, seed: int | None, frame: int
    ) -> tuple[PairMeasurement, np.ndarray | None, float]:
        """The detection path on a frame, the corners its H does not align there
        (``_rejected_after``; None when it failed) and its cost [s] (run on the worker
        thread)."""
        began = time.perf_counter()
        rng = None if seed is None else np.random.default_rng(seed)
        found = measure_images(self.target, grey, self.alpha_x, _point(self.centre), rng=rng)
        failed = found.status in FAILED
        rejected_at = None if failed else self._rejected_after(grey, found.H, frame)
        return found, rejected_at, time.perf_counter() - began

    def _adopted(self, grey: np.ndarray, H: np.ndarray, tracked: _OffPlane) -> _OffPlane:
        """The off-plane points of the background re-detection now due, carried into this
        frame: Lucas-Kanade from the detected frame, seeded where H (this frame) and the
        detected frame's H put them were they on the plane.  A detection that failed leaves
        the tracked points as they are."""
        pending, self._pending = self._pending, None
        assert pending is not None
        began = time.perf_counter()
        found, rejected_at, cost_s = pending.result.result()
        waited_ms, detection_ms = (time.perf_counter() - began) * 1e3, cost_s * 1e3
        if found.status in FAILED:
            return _OffPlane(
                tracked.target, tracked.current, tracked.had_parallax, True, detection_ms, waited_ms
            )
        then = self._detected_parallax(found)
        seed = apply(H @ np.linalg.inv(pending.H), then.current - self.centre) + self.centre
        moved, ok = _lucas_kanade(pending.image, grey, then.current, self.options, seed)
        ok &= _inside(moved, grey.shape)
        return _OffPlane(
            then.target[ok],
            moved[ok],
            then.had_parallax,
            True,
            detection_ms,
            waited_ms,
            rejected_at,
        )

    def _correct(
        self, grey: np.ndarray, predicted: np.ndarray, state: _Track
    ) -> tuple[np.ndarray, np.ndarray, float] | None:
        """H corrected against the target (step 2): the chosen corners tracked from the target
        into this frame warped by the prediction and H refitted to those that fit; (H, the
        corners' pool indices, their RMS residual [px]) or None.  Corners off by more than
        ``REJECT_PX`` are not chosen again for ``parallax_gap`` frames (an occluder, a panel
        in front)."""
        chosen = self._visible(predicted, state.corners, state.rejected_at)
        if len(chosen) < MIN_PLANE_MATCHES:
            return None
        windows = (self._windows[0][chosen], self._windows[1][chosen])
        found = track(
            self._target_image,
            grey,
            self._corners[chosen],
            self.centre,
            predicted,
            windows,
            CORRECTION_LEVELS,
        )
        kept = found.tracked
        fitted = _robust_fit(found.target_px[kept], found.current_px[kept])
        if fitted is None:
            return None
        residual = np.linalg.norm(apply(fitted, found.target_px) - found.current_px, axis=1)
        limit = min(CEILING_PX, max(FLOOR_PX, NOISE_FACTOR * state.rms_px))
        within = kept & (residual < limit)
        state.rejected_at[chosen[~kept | (residual > REJECT_PX)]] = self._frames
        if within.sum() < MIN_PLANE_MATCHES:
            return None
        try:
            H = dlt(found.target_px[within], found.current_px[within])
        except DegenerateMatchesError:
            return None
        fit = apply(H, found.target_px[within]) - found.current_px[within]
        return H, chosen[within], float(np.sqrt(np.mean(np.sum(fit**2, axis=1))))

    def _anchored(
        self, grey: np.ndarray, off_target: np.ndarray, off_current: np.ndarray
    ) -> np.ndarray:
        """The off-plane points corrected against the target image where they still look as
        they do there (near the target, where their parallax is small and drift would count):
        Lucas-Kanade from the target into this frame, from where they were tracked, kept when
        it moves a point less than ``ANCHOR_SHIFT_PX`` with a window error below
        ``ANCHOR_ERROR``."""
        if not len(off_target):
            return off_current
        start = off_current.astype(np.float32).reshape(-1, 1, 2)
        found, status, error = cv2.calcOpticalFlowPyrLK(
            self._target_image,
            grey,
            (off_target + self.centre).astype(np.float32).reshape(-1, 1, 2),
            start.copy(),
            winSize=(WINDOW_PX, WINDOW_PX),
            maxLevel=0,
            criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01),
            flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
        )
        found = found.reshape(-1, 2).astype(float)
        shift = np.linalg.norm(found - off_current, axis=1)
        good = (status.ravel() == 1) & (shift < ANCHOR_SHIFT_PX) & (error.ravel() < ANCHOR_ERROR)
        self.anchored = int(good.sum())
        return np.where(good[:, None], found, off_current)

    def _estimate(
        self,
        H: np.ndarray,
        inliers: np.ndarray,
        rms: float,
        off_target: np.ndarray,
        off_current: np.ndarray,
        rng: np.random.Generator | None,
    ) -> tuple[PairMeasurement, np.ndarray]:
        """Step 3: the measurement from the corrected H's corners and the off-plane points, and
        which off-plane points pass through the epipole."""
        corners_target = self._pool[inliers]
        corners_current = apply(H, corners_target)
        off_centred = off_current - self.centre
        residual = np.linalg.norm(apply(H, off_target) - off_centred, axis=1)
        threshold = min(DEFAULT_PLANE_THRESHOLD_PX, max(PLANE_FLOOR_PX, NOISE_FACTOR * rms))
        clear = residual >= OFF_PLANE_MARGIN * threshold
        pairs = len(inliers) + len(off_target)
        found = estimate_from_pairs(
            (corners_target, corners_current),
            (off_target[clear], off_centred[clear]),
            self.alpha_x,
            rms,
            pairs,
            rng,
            self.options.parallax_floor_px,
        )
        through = np.ones(len(off_target), bool)
        if found is None:  # cannot happen: H was fitted to these corners
            raise RuntimeError("the corrected H's corners gave no homography")
        through[np.flatnonzero(clear)[~found.parallax]] = False
        plane = np.concatenate([np.ones(len(inliers), bool), np.zeros(len(off_target), bool)])
        parallax = np.concatenate([np.zeros(len(inliers), bool), np.zeros(len(off_target), bool)])
        parallax[len(inliers) + np.flatnonzero(clear)[found.parallax]] = True
        matches = ImageMatches(
            np.concatenate([corners_target, off_target]) + self.centre,
            np.concatenate([corners_current + self.centre, off_current]),
            plane,
            parallax,
            (len(self.target.points), 0),
        )
        measurement = found.measurement(matches, _point(self.centre), rms, len(inliers))
        return measurement, through

    def _visible(self, H: np.ndarray, previous: np.ndarray, rejected_at: np.ndarray) -> np.ndarray:
        """Up to ``plane_corners`` pool indices H puts inside the image: the previous inliers
        first, then the rest in the spread order, leaving out corners rejected in the last
        ``parallax_gap`` frames."""
        inside = _inside(apply(H, self._pool) + self.centre, self.target.shape)
        recent = rejected_at > self._frames - self.options.parallax_gap
        carried = previous[inside[previous]]
        fresh = self._order[inside[self._order] & ~recent[self._order]]
        fresh = fresh[~np.isin(fresh, carried)]
        return np.concatenate([carried, fresh])[: self.options.plane_corners]


def _lucas_kanade(
    before: np.ndarray,
    after: np.ndarray,
    points: np.ndarray,
    options: TrackerOptions,
    start: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Points (k, 2) tracked from one frame to another, searched from ``start`` (k, 2) when
    given (else from where they were): where, and whether found."""
    if not len(points):
        return np.zeros((0, 2)), np.zeros(0, bool)
    guess = None if start is None else np.asarray(start, np.float32).reshape(-1, 1, 2)
    found, status, _ = cv2.calcOpticalFlowPyrLK(
        before,
        after,
        np.asarray(points, np.float32).reshape(-1, 1, 2),
        guess,
        winSize=(options.window_px, options.window_px),
        maxLevel=options.levels,
        criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01),
        flags=0 if start is None else cv2.OPTFLOW_USE_INITIAL_FLOW,
    )
    return found.reshape(-1, 2).astype(float), status.ravel() == 1


@functools.cache
def _detection_worker(process: int) -> ThreadPoolExecutor:
    """The thread background re-detections run on: one per process (a forked child, whose
    copy of the parent's thread does not run, makes its own)."""
    return ThreadPoolExecutor(1, thread_name_prefix=f"homovis-detection-{process}")


def _robust_fit(target: np.ndarray, current: np.ndarray) -> np.ndarray | None:
    """USAC/MAGSAC++ H of centred pairs (h22 = 1), or None with too few inliers."""
    if len(target) < MIN_PLANE_MATCHES:
        return None
    H, inliers = cv2.findHomography(target, current, cv2.USAC_MAGSAC, PREDICTION_FIT_PX)
    if H is None or inliers is None or inliers.sum() < MIN_PLANE_MATCHES:
        return None
    return H / H[1, 1]


def started_in_background(states: np.ndarray, causes: np.ndarray) -> np.ndarray:
    """Which frames started a re-detection in the background: tracked, with a cause.

    Parameters
    ----------
    states, causes : numpy.ndarray of int
        ``TrackState`` and ``RedetectCause`` codes, one per frame.

    Returns
    -------
    numpy.ndarray of bool
    """
    return (np.asarray(states) == TrackState.TRACKED) & (np.asarray(causes) != RedetectCause.NONE)


def _spread_subset(indices: np.ndarray, count: int) -> np.ndarray:
    """At most ``count`` of the indices, evenly through their order (which is spread over the
    image: ``_visible``)."""
    if len(indices) <= count:
        return indices
    return indices[np.linspace(0, len(indices) - 1, count).round().astype(int)]


def _largest_shift(H: np.ndarray, other: np.ndarray, points: np.ndarray) -> float:
    """The largest distance between where two homographies put the points [px]."""
    return float(np.max(np.linalg.norm(apply(H, points) - apply(other, points), axis=1)))


def _inside(points: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Array-coordinate points at least ``BORDER_PX`` inside an image of ``shape``."""
    height, width = shape
    x, y = points[:, 0], points[:, 1]  # NaN compares False: not inside
    inside = (x >= BORDER_PX) & (x <= width - 1 - BORDER_PX)
    return inside & (y >= BORDER_PX) & (y <= height - 1 - BORDER_PX)


def _spread_order(corners: np.ndarray) -> np.ndarray:
    """The corners' indices ordered so that any prefix is spread over the image: one per cell
    (in a fixed shuffled order of cells) before any cell's second."""
    cells = np.floor(corners / CELL_PX).astype(int)
    _, cell = np.unique(cells, axis=0, return_inverse=True)
    cell = cell.ravel()
    rank = np.zeros(len(corners), int)
    for index in np.unique(cell):
        rank[cell == index] = np.arange(np.sum(cell == index))
    shuffled = np.random.default_rng(0).permutation(cell.max() + 1 if len(cell) else 0)
    return np.lexsort((shuffled[cell] if len(cell) else cell, rank))


def _point(centre: np.ndarray) -> tuple[float, float]:
    return float(centre[0]), float(centre[1])

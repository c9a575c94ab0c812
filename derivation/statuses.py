"""The status codes of a command, and of the tracking front end's frames: tables emitted to
Python (``IntEnum`` classes) and to C (enums, written by
``derivation/templates/homovis_controller.h.j2``).

A status says why a command is what it is.  ``stops`` marks the statuses that come with the
command (0, 0); a run continues with the next frame either way.  A track state says what the
tracking front end (``homovis.images.tracking``) did with a frame, and a re-detection cause
why it went back to detection.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StatusCode:
    name: str
    code: int
    stops: bool
    meaning: str


STATUSES = (
    StatusCode("OK", 0, False, "(v, omega) from the control law"),
    StatusCode("SINGULAR", 1, True, "|det L| below the guard"),
    StatusCode("NON_FINITE", 2, True, "a measurement or desired value is NaN or infinite"),
    StatusCode("TOO_FEW_POINTS", 3, True, "not enough matches in view for H or the epipoles"),
    StatusCode("BAD_HOMOGRAPHY", 4, True, "H could not be estimated, or fits its matches badly"),
    StatusCode(
        "PHI_T_HELD", 5, False, "too little parallax: phi from H's column 1, phi_t held (goes on)"
    ),
    StatusCode("TARGET_REACHED", 6, True, "after T2, H is the identity within the tolerances"),
    StatusCode("BAD_ARGUMENT", 7, True, "a null pointer or an invalid setting (C): nothing done"),
    StatusCode(
        "NEAR_GOAL", 8, False, "near the goal at the first frame: the near-goal manoeuvre drives"
    ),
)


@dataclass(frozen=True)
class Code:
    name: str
    code: int
    meaning: str


TRACK_STATES = (
    Code("DETECTED", 0, "the first frame: detected against the target (SIFT, matching, plane)"),
    Code("TRACKED", 1, "the plane tracked from the previous frame, corrected on the target image"),
    Code("REDETECTED", 2, "tracking degraded (see the cause): detected against the target again"),
    Code("LOST", 3, "neither tracking nor detection gave an H: the previous values are held"),
)
REDETECT_CAUSES = (
    Code("NONE", 0, "not re-detected"),
    Code("FEW_INLIERS", 1, "too few plane corners tracked or aligned"),
    Code("RESIDUAL", 2, "the corners fit the corrected H badly"),
    Code("JUMP", 3, "the corrected H moves the view far from the tracked prediction"),
    Code("PARALLAX", 4, "the off-plane points were lost while the scene still had parallax"),
    Code("PERIODIC", 5, "the periodic re-detection (every N frames)"),
    Code("AFTER_LOSS", 6, "the previous frame was lost"),
)


def _enum(name: str, doc: str, codes: tuple) -> str:
    members = "\n".join(f"    {s.name} = {s.code}  # {s.meaning}" for s in codes)
    return f'class {name}(IntEnum):\n    """{doc}"""\n\n{members}\n'


def python_module(header: str) -> str:
    """``homovis/generated/statuses.py``: the ``Status`` enum and the set of stopping ones, the
    ``TrackState`` and ``RedetectCause`` enums."""
    stopping = "".join(f"        Status.{s.name},\n" for s in STATUSES if s.stops)
    return (
        header
        + '"""Status codes of a command and of the tracker\'s frames (derivation/statuses.py);\n'
        + 'the C enums have the same."""\n'
        + "\nfrom enum import IntEnum\n\n"
        + "__all__ = ('Status', 'STOPPING', 'TrackState', 'RedetectCause')\n\n\n"
        + _enum(
            "Status",
            "Why a command is what it is; those in ``STOPPING`` come with (0, 0).",
            STATUSES,
        )
        + f"\n\nSTOPPING = frozenset(\n    {{\n{stopping}    }}\n)\n\n\n"
        + _enum("TrackState", "What the tracking front end did with a frame.", TRACK_STATES)
        + "\n\n"
        + _enum("RedetectCause", "Why the tracking front end detected again.", REDETECT_CAUSES)
    )

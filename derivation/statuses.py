"""The status codes of a command: one table, emitted to Python (an ``IntEnum``) and to C (an enum,
written by ``derivation/templates/homovis_controller.h.j2``).

A status says why a command is what it is.  ``stops`` marks the statuses that come with the
command (0, 0); a run continues with the next frame either way.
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


def python_module(header: str) -> str:
    """``homovis/generated/statuses.py``: the ``Status`` enum and the set of stopping ones."""
    members = "\n".join(f"    {s.name} = {s.code}  # {s.meaning}" for s in STATUSES)
    stopping = "".join(f"        Status.{s.name},\n" for s in STATUSES if s.stops)
    return (
        header
        + '"""Status codes of a command (derivation/statuses.py); the C enum has the same."""\n'
        + "\nfrom enum import IntEnum\n\n__all__ = ('Status', 'STOPPING')\n\n\n"
        + "class Status(IntEnum):\n"
        + '    """Why a command is what it is; those in ``STOPPING`` come with (0, 0)."""\n\n'
        + members
        + f"\n\n\nSTOPPING = frozenset(\n    {{\n{stopping}    }}\n)\n"
    )

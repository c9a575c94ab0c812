"""The extended controller's switching rules, stated once and emitted to Python and C.

The rules (``homovis.controllers.extended`` explains each) are SymPy booleans over the
measured h13, phi_t, z_hat, x_hat and the thresholds (``derivation.switching``);
``python -m derivation`` prints them into ``homovis.generated.extended_phases`` (NumPy,
vectorized over runs) and into the C function ``homovis_extended_next_phase``.
"""

from __future__ import annotations

import sympy as sp

from derivation.switching import Rule, SwitchingRules
from derivation.symbols import h13, phi_t, x_hat, z_hat

WAITING, CROSS, HOME, FINAL, ALIGN = 0, 1, 2, 3, 4
PHASE_NUMBERS = {"waiting": WAITING, "cross": CROSS, "home": HOME, "final": FINAL, "align": ALIGN}

THRESHOLDS = sp.symbols(
    "bearing_home_ahead bearing_home_behind bearing_abort z_final h13_final z_cap z_room x_align "
    "z_settle",
    positive=True,
)
(
    bearing_home_ahead,
    bearing_home_behind,
    bearing_abort,
    z_final,
    h13_final,
    z_cap,
    z_room,
    x_align,
    z_settle,
) = THRESHOLDS
ARGUMENT_DOCS = {
    "h13": "measured h13 [px]",
    "phi_t": "measured phi_t [rad]",
    "z_hat": "depth offset read from the de-rotated homography [m]",
    "x_hat": "lateral offset read from the de-rotated homography [m]",
    "bearing_home_ahead": "|phi_t| below which a run homes with the target ahead [rad]",
    "bearing_home_behind": "and with the target behind [rad]",
    "bearing_abort": "|phi_t| above which homing gives way to crossing [rad]",
    "z_final": "|z_hat| within which the final phase may start [m]",
    "h13_final": "|h13| below which the final phase may start [px]",
    "z_cap": "z_hat beyond which crossing stops [m]",
    "z_room": "room ahead a run needs to cross again [m]",
    "x_align": "|x_hat| below which a misaligned arrival aligns instead of crossing again [m]",
    "z_settle": "|z_hat| within which the align phase gives way to the final phase [m]",
}


def _rules() -> tuple[Rule, ...]:
    """The switching rules in the order they are applied."""
    homing = sp.Or(
        sp.And(z_hat < 0, sp.Abs(phi_t) < bearing_home_ahead),
        sp.And(z_hat >= 0, sp.Abs(phi_t) < bearing_home_behind),
    )
    near = sp.Abs(z_hat) < z_final
    room = z_hat < z_cap - z_room
    misaligned = sp.And(near, sp.Abs(h13) >= h13_final)
    return (
        Rule(WAITING, HOME, homing),
        Rule(WAITING, CROSS, sp.true),
        Rule(CROSS, HOME, sp.Or(sp.And(homing, sp.Abs(z_hat) > 2 * z_final), z_hat > z_cap)),
        Rule(HOME, ALIGN, sp.And(misaligned, sp.Abs(x_hat) < x_align)),
        Rule(
            HOME,
            CROSS,
            sp.And(room, sp.Or(sp.Abs(phi_t) > bearing_abort, misaligned)),
        ),
        Rule(HOME, FINAL, sp.And(near, sp.Abs(h13) < h13_final)),
        Rule(ALIGN, FINAL, sp.Abs(z_hat) < z_settle),
    )


SWITCHING = SwitchingRules(
    name="extended_phases",
    controller="extended",
    phases=PHASE_NUMBERS,
    measured=(h13, phi_t, z_hat, x_hat),
    thresholds=THRESHOLDS,
    docs=ARGUMENT_DOCS,
    rules=_rules(),
)

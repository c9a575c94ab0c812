"""The car controller's switching rules, stated once and emitted to Python and C.

Two phases after waiting (``derivation/extended_car.py`` explains the manoeuvre):

* waiting -> approach: at the first valid frame;
* approach -> backoff: within z_check of the goal's depth with |x_hat| >= x_ok or
  |phi| >= phi_ok (the car would stop misaligned), while it has manoeuvres left;
* backoff -> approach: |z_hat| > z_room (room to pursue the axis again), or z_hat > z_cap
  (so far past the target that the scene is close).

The alignment check reads x_hat and phi averaged over the last frames (the runtime's
``check_time_s``), so that one noisy frame does not start a manoeuvre.  z_room > z_check
makes the switches hysteretic: a run cannot go back and forth in one frame.
``python -m derivation`` prints them into ``homovis.generated.extended_car_phases`` and into
the C function ``homovis_extended_car_next_phase``.
"""

from __future__ import annotations

import sympy as sp

from derivation.switching import Rule, SwitchingRules
from derivation.symbols import phi, x_hat, z_hat

WAITING, APPROACH, BACKOFF = 0, 1, 2
PHASE_NUMBERS = {"waiting": WAITING, "approach": APPROACH, "backoff": BACKOFF}

THRESHOLDS = sp.symbols("z_check x_ok phi_ok z_cap", positive=True)
z_check, x_ok, phi_ok, z_cap = THRESHOLDS
z_room = sp.Symbol("z_room", positive=True)  # grows with each manoeuvre: an argument
tries = sp.Symbol("tries", real=True)  # manoeuvres left
ARGUMENT_DOCS = {
    "x_hat": "the rear axle's lateral offset read from H, averaged over frames [m]",
    "z_hat": "the rear axle's depth offset read from H [m]",
    "phi": "measured heading, averaged over frames [rad]",
    "z_check": "|z_hat| within which the car checks its alignment [m]",
    "x_ok": "|x_hat| below which it may finish [m]",
    "phi_ok": "|phi| below which it may finish [rad]",
    "z_room": "|z_hat| a backing-off car reaches before it approaches again [m]",
    "z_cap": "z_hat beyond which backing off stops (the scene is close) [m]",
    "tries": "manoeuvres left: max_manoeuvres less those made [-]",
}


def _rules() -> tuple[Rule, ...]:
    misaligned = sp.Or(sp.Abs(x_hat) >= x_ok, sp.Abs(phi) >= phi_ok)
    return (
        Rule(WAITING, APPROACH, sp.true),
        Rule(APPROACH, BACKOFF, sp.And(sp.Abs(z_hat) < z_check, misaligned, tries > 0)),
        Rule(BACKOFF, APPROACH, sp.Or(sp.Abs(z_hat) > z_room, z_hat > z_cap)),
    )


SWITCHING = SwitchingRules(
    name="extended_car_phases",
    controller="extended-car",
    phases=PHASE_NUMBERS,
    measured=(x_hat, z_hat, phi, z_room, tries),
    thresholds=THRESHOLDS,
    docs=ARGUMENT_DOCS,
    rules=_rules(),
)

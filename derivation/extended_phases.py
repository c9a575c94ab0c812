"""The extended controller's switching rules, stated once and emitted to Python and C.

The rules (``homovis.controllers.extended`` explains each) are an ordered list of
(from, to, condition):
each frame, every rule in turn moves a run in phase ``from`` whose condition holds to phase
``to``.  Conditions are SymPy booleans over the measured h13, phi_t, z_hat and the
thresholds; ``python -m derivation`` prints them into ``homovis.generated.extended_phases``
(NumPy, vectorized over runs) and into the C function ``homovis_extended_next_phase``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp

from derivation.printer import to_source
from derivation.symbols import h13, phi_t

WAITING, CROSS, HOME, FINAL = 0, 1, 2, 3
PHASE_NUMBERS = {"waiting": WAITING, "cross": CROSS, "home": HOME, "final": FINAL}

z_hat = sp.Symbol("z_hat", real=True)
THRESHOLDS = sp.symbols(
    "bearing_home_ahead bearing_home_behind bearing_abort z_final h13_final z_cap z_room",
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
) = THRESHOLDS
ARGUMENTS = (h13, phi_t, z_hat, *THRESHOLDS)
ARGUMENT_DOCS = {
    "h13": "measured h13 [px]",
    "phi_t": "measured phi_t [rad]",
    "z_hat": "depth offset read from the de-rotated homography [m]",
    "bearing_home_ahead": "|phi_t| below which a run homes with the target ahead [rad]",
    "bearing_home_behind": "and with the target behind [rad]",
    "bearing_abort": "|phi_t| above which homing gives way to crossing [rad]",
    "z_final": "|z_hat| within which the final phase may start [m]",
    "h13_final": "|h13| below which the final phase may start [px]",
    "z_cap": "z_hat beyond which crossing stops [m]",
    "z_room": "room ahead a run needs to cross again [m]",
}


@dataclass(frozen=True)
class Rule:
    source: int
    target: int
    condition: sp.Basic


def rules() -> tuple[Rule, ...]:
    """The switching rules in the order they are applied."""
    homing = sp.Or(
        sp.And(z_hat < 0, sp.Abs(phi_t) < bearing_home_ahead),
        sp.And(z_hat >= 0, sp.Abs(phi_t) < bearing_home_behind),
    )
    near = sp.Abs(z_hat) < z_final
    room = z_hat < z_cap - z_room
    return (
        Rule(WAITING, HOME, homing),
        Rule(WAITING, CROSS, sp.true),
        Rule(CROSS, HOME, sp.Or(sp.And(homing, sp.Abs(z_hat) > 2 * z_final), z_hat > z_cap)),
        Rule(
            HOME,
            CROSS,
            sp.And(
                room, sp.Or(sp.Abs(phi_t) > bearing_abort, sp.And(near, sp.Abs(h13) >= h13_final))
            ),
        ),
        Rule(HOME, FINAL, sp.And(near, sp.Abs(h13) < h13_final)),
    )


def _condition(condition: sp.Basic, value: Callable[[sp.Expr], str], c: bool = False) -> str:
    """A condition as source, every operand parenthesized: ``&``, ``|`` and ``True`` for NumPy
    (elementwise on boolean arrays), ``&&``, ``||`` and ``1`` for C; ``value`` prints the
    sides of each comparison."""
    if condition is sp.true:
        return "1" if c else "True"
    if isinstance(condition, (sp.And, sp.Or)):
        joiner = {(True, True): " && ", (True, False): " || ", (False, True): " & "}
        token = joiner.get((c, isinstance(condition, sp.And)), " | ")
        parts = sorted(_condition(a, value, c) for a in condition.args)
        return token.join(f"({p})" for p in parts)
    if isinstance(condition, sp.core.relational.Relational):
        left, right = (value(side) for side in condition.args)
        return f"{left} {condition.rel_op} {right}"
    raise TypeError(f"no rule for {type(condition).__name__}: {condition}")


def _python_value(expression: sp.Expr) -> str:
    if isinstance(expression, sp.Abs):
        return f"abs({to_source(expression.args[0])})"
    return to_source(expression)


def python_module(header: str) -> str:
    """``homovis/generated/extended_phases.py``: the phase numbers and ``next_phase``."""
    numbers = "".join(f"{name.upper()} = {number}\n" for name, number in PHASE_NUMBERS.items())
    return (
        header
        + '"""The extended controller\'s switching rules (derivation/extended_phases.py)."""\n\n'
        + "import numpy as _numpy\n\n"
        + f"__all__ = {(*(n.upper() for n in PHASE_NUMBERS), 'next_phase')!r}\n\n"
        + numbers
        + "\n\n"
        + python_source()
    )


def python_source() -> str:
    """``next_phase``: the rules over arrays of runs (NumPy)."""
    names = ", ".join(s.name for s in ARGUMENTS)
    lines = [
        f"def next_phase(phase, {names}, xp=_numpy):",
        '    """The phase of each run after one frame\'s switches (derivation/extended_phases.py).',
        "",
        "    Arguments:",
        "        phase: each run's phase before the frame (0 waiting, 1 cross, 2 home, 3 final)",
    ]
    lines += [f"        {s.name}: {ARGUMENT_DOCS[s.name]}" for s in ARGUMENTS]
    lines += ["        xp: numpy", "", "    Returns:", "        phase", '    """']
    lines.append("    phase = xp.asarray(phase)")
    for rule in rules():
        condition = _condition(rule.condition, _python_value)
        lines.append(
            f"    phase = xp.where((phase == {rule.source}) & ({condition}), {rule.target}, phase)"
        )
    lines.append("    return phase")
    return "\n".join(lines) + "\n"


def c_rules(printer: sp.printing.c.C99CodePrinter) -> list[dict[str, object]]:
    """The rules for the C ``homovis_extended_next_phase`` (its template writes the function):
    each rule's phases and its condition printed in C on the gains struct ``g``."""
    fields = {s: sp.Symbol(f"g->{s.name}", real=True) for s in THRESHOLDS}
    return [
        {
            "source": rule.source,
            "target": rule.target,
            "condition": _condition(rule.condition.subs(fields), printer.doprint, c=True),
        }
        for rule in rules()
    ]

"""Switching rules of a phased controller, stated once as SymPy booleans and printed to
Python and C.

A controller's rules are an ordered list of (from, to, condition): each frame, every rule in
turn moves a run in phase ``from`` whose condition holds to phase ``to``.  Conditions are
SymPy booleans over measured quantities and thresholds; ``SwitchingRules`` prints them into
``homovis.generated.<name>`` (``next_phase``, NumPy, vectorized over runs; and
``next_phase_one_run``, the same rules on one run's scalars, for the compiled kernels) and
into the C function ``homovis_<name>_next_phase`` (its template writes the function from
``c_rules``).  A kernel calling the vectorized form under Numba allocates a 0-d array at
each of its ``where`` calls; what that cost is measured on the benchmarks page
(docs/benchmarks.md, "The switching rules in the kernels").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp

from derivation.printer import to_source


@dataclass(frozen=True)
class Rule:
    """Move a run from phase ``source`` to ``target`` where ``condition`` holds."""

    source: int
    target: int
    condition: sp.Basic


@dataclass(frozen=True)
class SwitchingRules:
    """One controller's phases and rules.

    Parameters
    ----------
    name : str
        The generated module's name, ``<controller>_phases``.
    controller : str
        What the docstrings call the controller.
    phases : dict
        Phase name -> number (0: waiting).
    measured : tuple of sympy.Symbol
        The measured arguments of ``next_phase``, in order.
    thresholds : tuple of sympy.Symbol
        The thresholds (the gains struct's fields in C), in order.
    docs : dict
        Argument name -> what it is, with its unit.
    rules : tuple of Rule
        In the order they are applied.
    """

    name: str
    controller: str
    phases: dict[str, int]
    measured: tuple[sp.Symbol, ...]
    thresholds: tuple[sp.Symbol, ...]
    docs: dict[str, str]
    rules: tuple[Rule, ...]

    @property
    def arguments(self) -> tuple[sp.Symbol, ...]:
        """``next_phase``'s arguments after the phase: the measured ones, then the thresholds."""
        return (*self.measured, *self.thresholds)

    def python_module(self, header: str) -> str:
        """``homovis/generated/<name>.py``: the phase numbers and ``next_phase``."""
        numbers = "".join(f"{name.upper()} = {n}\n" for name, n in self.phases.items())
        exported = (
            *(name.upper() for name in self.phases),
            "next_phase",
            "next_phase_one_run",
        )
        return (
            header
            + f'"""The {self.controller} controller\'s switching rules '
            + f'(derivation/{self.name}.py)."""\n\n'
            + "import numpy as _numpy\n\n"
            + f"__all__ = {exported!r}\n\n"
            + numbers
            + "\n\n"
            + self.python_source()
            + "\n\n"
            + self.scalar_source()
        )

    def python_source(self) -> str:
        """``next_phase``: the rules over arrays of runs (NumPy)."""
        names = ", ".join(s.name for s in self.arguments)
        listed = ", ".join(f"{n} {name}" for name, n in self.phases.items())
        lines = [
            f"def next_phase(phase, {names}, xp=_numpy):",
            '    """The phase of each run after one frame\'s switches '
            f"(derivation/{self.name}.py).",
            "",
            "    Arguments:",
            f"        phase: each run's phase before the frame ({listed})",
        ]
        lines += [f"        {s.name}: {self.docs[s.name]}" for s in self.arguments]
        lines += ["        xp: numpy", "", "    Returns:", "        phase", '    """']
        lines.append("    phase = xp.asarray(phase)")
        for rule in self.rules:
            condition = _condition(rule.condition, _python_value)
            lines.append(
                f"    phase = xp.where((phase == {rule.source}) & ({condition}), "
                f"{rule.target}, phase)"
            )
        lines.append("    return phase")
        return "\n".join(lines) + "\n"

    def scalar_source(self) -> str:
        """``next_phase_one_run``: the same rules, in the same order, on one run's scalars
        (plain ``if`` statements; what a compiled kernel calls)."""
        names = ", ".join(s.name for s in self.arguments)
        lines = [
            f"def next_phase_one_run(phase, {names}):",
            '    """``next_phase`` for one run: scalars in, the phase (int) out '
            f"(derivation/{self.name}.py).",
            '    """',
            "    phase = int(phase)",
        ]
        for rule in self.rules:
            condition = _condition(rule.condition, _python_value)
            lines += [
                f"    if (phase == {rule.source}) & ({condition}):",
                f"        phase = {rule.target}",
            ]
        lines.append("    return phase")
        return "\n".join(lines) + "\n"

    def c_rules(self, printer: sp.printing.c.C99CodePrinter) -> list[dict[str, object]]:
        """The rules for the C ``homovis_<controller>_next_phase``: each rule's phases and its
        condition printed in C on the gains struct ``g``."""
        fields = {s: sp.Symbol(f"g->{s.name}", real=True) for s in self.thresholds}
        return [
            {
                "source": rule.source,
                "target": rule.target,
                "condition": _condition(rule.condition.subs(fields), printer.doprint, c=True),
            }
            for rule in self.rules
        ]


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

"""Deciding whether two SymPy expressions are equal, with evidence either way.

``compare(a, b)`` first asks SymPy to simplify ``a - b`` to zero (a proof).
Failing that, it evaluates ``a - b`` exactly at random rational points: every
angle that appears only inside sin/cos/tan is replaced by its rational
parametrization (sin = 2u/(1+u^2), cos = (1-u^2)/(1+u^2)), so the arithmetic
stays in the rationals and a zero is exact.  A non-zero value is a witness that
the two expressions differ; it is confirmed at 50 significant digits with the
original (unparametrized) expressions before being reported.  Points where the
difference is undefined (NaN, division by zero) say nothing; unless ``points``
finite values are found within ``MAX_ATTEMPTS_PER_POINT * points`` draws, the
verdict is *undecided*, never "equal".
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

import sympy as sp

_TRIG = (sp.sin, sp.cos, sp.tan)
MAX_ATTEMPTS_PER_POINT = 4


@dataclass(frozen=True)
class Verdict:
    """The outcome of a comparison: ``equal`` plus how it was established.

    ``decided`` is False when the evidence was insufficient (then ``equal`` is False too).
    """

    equal: bool
    method: str  # "simplify", "exact evaluation at N points", "witness" or why undecided
    witness: dict[str, str] = field(default_factory=dict)
    witness_value: str = ""
    decided: bool = True

    def __str__(self) -> str:
        if not self.decided:
            return f"undecided ({self.method})"
        if self.equal:
            return f"equal ({self.method})"
        return f"differs: value {self.witness_value} at {self.witness}"


def _angles_inside_trig(expr: sp.Expr) -> set[sp.Symbol]:
    """Symbols that occur only as arguments of sin, cos and tan."""
    expanded = sp.expand_trig(expr)
    inside: set[sp.Symbol] = set()
    for node in expanded.atoms(*_TRIG):
        inside |= node.args[0].free_symbols
    bare = expanded.replace(lambda e: isinstance(e, _TRIG), lambda e: sp.Integer(1))
    return {s for s in inside if s not in bare.free_symbols}


def _rational_parametrization(expr: sp.Expr, angles: set[sp.Symbol]) -> sp.Expr:
    """Replace sin/cos/tan of each angle by rational functions of a new symbol."""
    expanded = sp.expand_trig(expr)
    substitutions: dict[sp.Expr, sp.Expr] = {}
    for angle in angles:
        u = sp.Symbol(f"u_{angle.name}", real=True)
        substitutions[sp.sin(angle)] = 2 * u / (1 + u**2)
        substitutions[sp.cos(angle)] = (1 - u**2) / (1 + u**2)
        substitutions[sp.tan(angle)] = 2 * u / (1 - u**2)
    return expanded.xreplace(substitutions)


def _random_rational(rng: random.Random, symbol: sp.Symbol) -> sp.Rational:
    value = sp.Rational(rng.randint(1, 997), rng.randint(1, 211))
    if not symbol.is_positive and rng.random() < 0.5:
        value = -value
    return value


def compare(a: sp.Expr, b: sp.Expr, points: int = 100, seed: int = 2007) -> Verdict:
    """Decide ``a == b`` as functions of their free symbols (see module docstring)."""
    difference = sp.sympify(a) - sp.sympify(b)
    if sp.simplify(sp.expand_trig(difference)) == 0:
        return Verdict(equal=True, method="simplify")
    angles = _angles_inside_trig(difference)
    rational = _rational_parametrization(difference, angles)
    rng = random.Random(seed)
    symbols = sorted(rational.free_symbols, key=lambda s: s.name)
    finite = 0
    for _ in range(MAX_ATTEMPTS_PER_POINT * points):
        point = {s: _random_rational(rng, s) for s in symbols}
        value = rational.xreplace(point)
        if value.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
            continue
        if value != 0:
            return _confirmed_witness(difference, point, angles)
        finite += 1
        if finite == points:
            return Verdict(equal=True, method=f"exact evaluation at {points} points")
    return Verdict(
        equal=False,
        decided=False,
        method=f"only {finite} of {MAX_ATTEMPTS_PER_POINT * points} sample points defined, "
        f"{points} needed",
    )


def _confirmed_witness(
    difference: sp.Expr, point: dict[sp.Symbol, sp.Rational], angles: set[sp.Symbol]
) -> Verdict:
    """Map a parametrized point back to angles and re-evaluate at 50 digits."""
    original_point: dict[sp.Symbol, sp.Expr] = {}
    for symbol, value in point.items():
        angle = next((a for a in angles if symbol.name == f"u_{a.name}"), None)
        original_point[angle or symbol] = 2 * sp.atan(value) if angle else value
    value = sp.N(difference.xreplace(original_point), 50)
    if abs(value) < sp.Float("1e-40"):
        raise RuntimeError(f"exact and 50-digit evaluations disagree at {original_point}")
    return Verdict(
        equal=False,
        method="witness",
        witness={s.name: str(sp.N(v, 8)) for s, v in sorted(original_point.items(), key=str)},
        witness_value=str(sp.N(value, 8)),
    )

"""The backend-neutral Python printer: what it emits evaluates to SymPy's value with each of
the namespaces the generated code is called with (math, NumPy, CasADi)."""

from __future__ import annotations

import math

import casadi
import numpy as np
import pytest
import sympy as sp

from derivation.printer import to_source

x = sp.Symbol("x", real=True)
# |x| and the roots the car's arc-limited pursuit uses (line_pursuit.sharp_saturation:
# (1 + u^8)^(1/8), its sqrt(1 + c |x|)), with the powers next to them
EXPRESSIONS = (
    sp.Abs(x),
    x * sp.Abs(x),
    (1 + x**8) ** sp.Rational(1, 8),
    x / (1 + x**8) ** sp.Rational(1, 8),
    (1 + x**2) ** sp.Rational(3, 4),
    (1 + x**2) ** sp.Rational(-3, 8),
    sp.sqrt(1 + 3 * sp.Abs(x)),
)


@pytest.mark.parametrize("expression", EXPRESSIONS, ids=str)
@pytest.mark.parametrize("value", [-1.7, -0.3, 0.0, 0.45, 2.5])
def test_the_printed_source_evaluates_to_sympys_value(expression, value):
    source = to_source(expression)
    expected = float(expression.subs(x, value))
    for namespace in (math, np):
        assert eval(source, {"xp": namespace, "x": value}) == pytest.approx(expected, rel=1e-14)
    symbol = casadi.SX.sym("x")
    graph = casadi.Function("f", [symbol], [eval(source, {"xp": casadi, "x": symbol})])
    assert float(graph(value)) == pytest.approx(expected, rel=1e-14)


def test_a_root_is_printed_without_a_power_of_one():
    assert to_source(x ** sp.Rational(1, 8)) == "xp.sqrt(xp.sqrt(xp.sqrt(x)))"
    assert to_source((1 + x) ** sp.Rational(-1, 4)) == "1 / xp.sqrt(xp.sqrt(1 + x))"

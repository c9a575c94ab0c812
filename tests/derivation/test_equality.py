"""The tools the consistency tests rely on must themselves be able to fail."""

from __future__ import annotations

import pytest
import sympy as sp

from derivation.equality import compare
from derivation.printer import UnsupportedExpression, to_source
from derivation.symbols import phi, x, z


def test_compare_proves_a_trig_identity():
    assert compare(sp.sin(2 * phi), 2 * sp.sin(phi) * sp.cos(phi)).equal


def test_compare_finds_a_witness_for_a_sign_error():
    verdict = compare(sp.cos(phi) + x * sp.sin(phi), sp.cos(phi) - x * sp.sin(phi))
    assert not verdict.equal
    assert set(verdict.witness) == {"phi", "x"}


def test_compare_exact_evaluation_path():
    # simplify() does not close this one; exact rational evaluation must.
    a = sp.sin(phi) ** 6 + sp.cos(phi) ** 6
    b = 1 - 3 * sp.sin(phi) ** 2 * sp.cos(phi) ** 2
    verdict = compare(a, b)
    assert verdict.equal and verdict.method.startswith("exact evaluation")
    assert not compare(a, b + sp.sin(phi) ** 8).equal


def test_compare_is_undecided_when_no_sample_point_is_defined():
    # sin^2 + cos^2 - 1 vanishes at every point, so the difference is never defined there;
    # with nothing evaluated, "equal" would be a claim without evidence.
    never_defined = 1 / (sp.sin(phi) ** 2 + sp.cos(phi) ** 2 - 1)
    verdict = compare(never_defined, sp.Integer(0))
    assert not verdict.decided and not verdict.equal
    assert str(verdict).startswith("undecided")


def test_matrix_verdicts_say_how_each_entry_was_decided():
    from derivation.catalogue import by_key

    verdict = by_key()["eq8.printed"].verdict
    assert verdict.equal and verdict.method.startswith("entrywise: (0, 0) ")
    assert verdict.method.count(";") == 3  # four entries, each with its own method


@pytest.mark.parametrize(
    "expr", [sp.Piecewise((x, z > 0), (z, True)), sp.gamma(x), x ** sp.Rational(1, 3)]
)
def test_printer_rejects_unknown_nodes(expr):
    with pytest.raises(UnsupportedExpression):
        to_source(expr)


@pytest.mark.parametrize(
    "expr",
    [
        x / 2,
        -x / (2 * z),
        (x + z) ** -2,
        sp.sqrt(x**2 + z**2),
        x - 3 * z * sp.sin(phi),
        -(x**2),
        sp.Rational(-3, 4) * x + 1 / (x * z),
        (x - z) ** 3 / (x + 1),
        sp.atan2(x, z) - sp.tan(phi),
    ],
)
def test_printer_round_trips_numerically(expr):
    import math

    point = {"x": 1.3, "z": -0.7, "phi": 0.4}
    source = to_source(expr)
    value = eval(source, {"xp": math}, dict(point))  # noqa: S307 - our own generated source
    expected = float(expr.subs({x: point["x"], z: point["z"], phi: point["phi"]}))
    assert value == pytest.approx(expected, rel=1e-14)

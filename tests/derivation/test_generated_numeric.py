"""The generated functions against SymPy, for the three backends: floats, arrays, CasADi."""

from __future__ import annotations

import math
import zlib

import casadi
import mpmath
import numpy as np
import pytest
import sympy as sp
from conftest import sample

from derivation.codegen import module_specs, spec_table
from homovis import generated
from homovis.core import backends

N_POINTS = 1000
RTOL = 1e-12

# The generated modules of ``module_specs`` and the functions each one exports, read from the
# generated code so that collecting these tests derives nothing.
EMITTED = (
    "homography",
    *generated.MODELS,
    "trajectories",
    "baselines",
    "extended",
    "car",
    "extended_car",
    "observer",
)
CASES = [(module, name) for module in EMITTED for name in getattr(generated, module).__all__]


def test_the_cases_are_every_derived_function():
    assert CASES == [(m.name, spec.name) for m in module_specs() for spec in m.functions]


def _magnitude(expr):
    """The expression with every sum replaced by the sum of absolute values of its terms.

    Its value is the scale against which floating-point cancellation is measured: a
    result that is small because large terms cancel is compared relative to the terms.
    """
    return sp.sympify(expr).replace(
        lambda e: isinstance(e, sp.Add), lambda e: sp.Add(*(sp.Abs(a) for a in e.args))
    )


def _reference(spec, points):
    """Values and cancellation scales of the un-CSE'd SymPy expressions, at 30 digits."""
    mpmath.mp.dps = 30
    exprs = [expr for _, expr in spec.outputs]
    functions = [sp.lambdify(spec.arguments, e, modules="mpmath") for e in exprs]
    scales = [sp.lambdify(spec.arguments, _magnitude(e), modules="mpmath") for e in exprs]
    names = [s.name for s in spec.arguments]
    values, magnitudes = [], []
    for i in range(N_POINTS):
        args = [mpmath.mpf(points[n][i]) for n in names]
        values.append([float(f(*args)) for f in functions])
        magnitudes.append([float(abs(f(*args))) for f in scales])
    return np.array(values), np.array(magnitudes)


def _assert_close(actual, reference, label):
    expected, scale = reference
    error = np.abs(actual - expected)
    bad = error > RTOL * np.maximum(np.abs(expected), scale)
    assert not bad.any(), (
        f"{label}: {bad.sum()} of {bad.size} values off; worst relative error "
        f"{np.max(error / np.maximum(np.abs(expected), 1e-300)):.3e}"
    )


@pytest.fixture(scope="module", params=CASES, ids=lambda p: f"{p[0]}.{p[1]}")
def case(request):
    module_name, function_name = request.param
    spec = spec_table(module_specs())[module_name][function_name]
    function = getattr(getattr(generated, module_name), spec.name)
    points = sample([s.name for s in spec.arguments], N_POINTS, seed=zlib.crc32(spec.name.encode()))
    return function, points, _reference(spec, points)


def test_numpy_arrays(case):
    function, points, expected = case
    actual = backends.evaluate(function, *points.values())
    assert actual.shape == expected[0].shape
    _assert_close(actual, expected, "numpy")


def test_python_floats_with_math(case):
    function, points, expected = case
    columns = list(points.values())
    actual = np.array(
        [
            backends.as_tuple(function(*(float(c[i]) for c in columns), xp=math))
            for i in range(N_POINTS)
        ],
        dtype=float,
    )
    _assert_close(actual, expected, "math")


def test_casadi_graph(case):
    function, points, expected = case
    mapped = backends.casadi_function(function).map(N_POINTS)
    result = mapped(*(casadi.DM(c).T for c in points.values()))
    result = result if isinstance(result, tuple) else (result,)
    actual = np.column_stack([np.asarray(r).ravel() for r in result])
    _assert_close(actual, expected, "casadi")


def test_broadcasting_keeps_shapes():
    h13 = np.linspace(-100, 100, 7)[:, None]
    phi = np.linspace(-0.3, 0.3, 5)[None, :]
    L = backends.evaluate(generated.rigid.decoupling_matrix, h13, 1.2, phi, 600.0, -0.69, 15.0)
    assert L.shape == (7, 5, 4)
    np.testing.assert_array_equal(L[..., 0], 0.0)

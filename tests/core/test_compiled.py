"""The runtime's one Numba decorator: NumPy's IEEE arithmetic, no exceptions mid-batch."""

from __future__ import annotations

import math

import numpy as np

from homovis.core.compiled import jit


def _ratios(numerators: np.ndarray, denominators: np.ndarray) -> np.ndarray:
    out = np.empty(len(numerators))
    for k in range(len(numerators)):
        out[k] = numerators[k] / denominators[k]
    return out


def test_a_division_by_zero_gives_what_numpy_gives_instead_of_raising():
    numerators, denominators = np.array([1.0, -1.0, 0.0, 2.0]), np.array([0.0, 0.0, 0.0, 4.0])
    got = jit(_ratios)(numerators, denominators)
    with np.errstate(divide="ignore", invalid="ignore"):
        expected = numerators / denominators
    np.testing.assert_array_equal(got, expected)  # inf, -inf, NaN, 0.5
    assert math.isnan(got[2]) and got[0] == math.inf

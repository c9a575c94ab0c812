"""The compiled angle ufuncs at their edges: a line's angle modulo pi, and inputs that are not
numbers (a controller's reference step is given NaN by design on frames without a
measurement)."""

from __future__ import annotations

import warnings

import numpy as np

from homovis.core.angles import wrap_half_turn


def test_a_line_angle_is_wrapped_into_half_open_half_turn():
    angles = np.array([0.0, np.pi / 2, -np.pi / 2, 3.0, -3.0, 10.0])
    wrapped = wrap_half_turn(angles)
    assert np.all((wrapped >= -np.pi / 2) & (wrapped < np.pi / 2))
    turns = (angles - wrapped) / np.pi
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)


def test_nan_and_infinite_angles_give_nan_without_a_floating_point_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wrapped = wrap_half_turn(np.array([np.nan, np.inf, -np.inf, 0.5]))
    assert np.isnan(wrapped[:3]).all() and wrapped[3] == 0.5

"""The one hold rule of the image sources (``hold_last_values``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from homovis.sim.frame_outputs import hold_last_values, initial_outputs


def _fresh(runs: int, reliable: list[bool], phi_t: list[float]):
    """New values for every run: h13 = 10 + run, phi_t as given."""
    base = initial_outputs(runs)
    H = np.broadcast_to(2.0 * np.eye(3), (runs, 3, 3)).copy()
    return replace(
        base,
        h13=10.0 + np.arange(runs),
        h33=np.full(runs, 1.5),
        phi=np.full(runs, 0.1),
        phi_t=np.array(phi_t),
        epipoles_reliable=np.array(reliable),
        H=H,
        epipole_current=np.ones((runs, 3)),
        epipole_target=np.ones((runs, 3)),
    )


def _last(runs: int):
    return replace(initial_outputs(runs), phi_t=np.full(runs, -0.3))


def test_a_run_without_a_measurement_keeps_every_previous_value():
    last, fresh = _last(2), _fresh(2, [True, True], [0.2, 0.2])
    held = hold_last_values(last, fresh, np.array([False, True]), np.ones(2, bool))
    assert held.h13.tolist() == [0.0, 11.0]
    assert held.phi_t.tolist() == [-0.3, 0.2]
    np.testing.assert_array_equal(held.H[0], np.eye(3))
    np.testing.assert_array_equal(held.H[1], 2.0 * np.eye(3))
    assert np.isnan(held.epipole_current[0]).all() and (held.epipole_current[1] == 1).all()
    assert held.phi_t_held.tolist() == [False, False]  # not measured is not "held"


def test_phi_t_is_held_while_the_epipoles_are_not_measured():
    last, fresh = _last(3), _fresh(3, [False, False, True], [0.2, 0.2, 0.2])
    has_phi_t = np.array([True, False, True])
    held = hold_last_values(last, fresh, np.ones(3, bool), has_phi_t)
    # run 0 had a value: held; run 1 never had one: takes the front end's; run 2 is fresh
    assert held.phi_t.tolist() == [-0.3, 0.2, 0.2]
    assert held.phi_t_held.tolist() == [True, False, False]
    assert has_phi_t.tolist() == [True, True, True]  # updated in place
    assert held.h13.tolist() == [10.0, 11.0, 12.0]  # the rest is always the new frame's


def test_a_non_finite_phi_t_is_never_taken():
    last, fresh = _last(1), _fresh(1, [True], [np.nan])
    has_phi_t = np.zeros(1, bool)
    held = hold_last_values(last, fresh, np.ones(1, bool), has_phi_t)
    assert held.phi_t.tolist() == [-0.3] and held.phi_t_held.tolist() == [True]
    assert has_phi_t.tolist() == [False]

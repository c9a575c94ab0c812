"""Section IV-C trajectories and the Lyapunov references, checked symbolically and numerically."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from conftest import sample

from derivation.symbols import T1, T2, alpha_x, g_t, h13_0, h13_T1, h33_0, k_t, phi_t, phi_t_T1, t
from derivation.trajectories import path_gain, phase_1, phase_2
from homovis.controllers.trajectories import DesiredTrajectories, TrajectoryOptions
from homovis.generated import homography, trajectories


def test_phase_1_starts_at_the_measured_values_and_ends_at_g_t_with_zero_slope():
    first = phase_1()
    assert sp.simplify(first.h13.subs(t, 0) - h13_0) == 0
    assert sp.simplify(first.h33.subs(t, 0) - h33_0) == 0
    assert sp.simplify(first.h13.subs(t, T1) - g_t) == 0
    assert sp.simplify(first.h13_dt.subs(t, T1)) == 0


def test_h33_is_continuous_at_t1_and_smooth_only_when_t2_is_twice_t1():
    first, second = phase_1(), phase_2()
    assert sp.simplify(first.h33.subs(t, T1) - second.h33.subs(t, T1)) == 0
    slope_jump = sp.factor(first.h33_dt.subs(t, T1) - second.h33_dt.subs(t, T1))
    assert sp.simplify(slope_jump.subs(T2, 2 * T1)) == 0
    assert (
        sp.simplify(slope_jump.subs(T2, 3 * T1)) != 0
    )  # the paper's T2 = 2 T1 is what makes it smooth


# Around each switch: the runtime (generated functions) a small step left and right of it,
# against the one-sided limits of the derivation's expressions, taken by SymPy.
CAPTURED = {h13_0: 200.0, h33_0: 1.6, h13_T1: -250.0}
PHI_T_0, PHI_T_T1, PHI_T_T2, EPS = -0.3, -0.2, -0.05, 1e-6


def _runtime(T2_value: float):
    """Desired values at T1 -+ EPS and T2 -+ EPS of a run captured with CAPTURED."""
    desired = DesiredTrajectories(TrajectoryOptions(T1=40.0, T2=T2_value, k_t=1.5), 600.0)
    desired.update(0.0, CAPTURED[h13_0], CAPTURED[h33_0], PHI_T_0, 0.1)
    at = {}
    for when, phi_t_now in ((40.0 - EPS, PHI_T_T1), (40.0, PHI_T_T1), (40.0 + EPS, PHI_T_T1)):
        h13_now = CAPTURED[h13_T1] if when == 40.0 else 0.0
        at[when] = desired.update(when, h13_now, 1.3, phi_t_now, 0.1)
    for when in (T2_value - EPS, T2_value + EPS):
        at[when] = desired.update(when, 0.0, 1.0, PHI_T_T2, 0.1)
    return at


def _limit(expression, at, side, values):
    return float(sp.limit(expression.subs(values), t, at, side))


def test_values_and_slopes_left_and_right_of_t1_are_the_derived_limits():
    first, second = phase_1(), phase_2()
    values = {**CAPTURED, T1: 40, T2: 80, k_t: sp.Rational(3, 2), alpha_x: 600}
    values[g_t] = float(path_gain().subs({alpha_x: 600, k_t: 1.5, phi_t: PHI_T_0}))
    left, right = _runtime(80.0)[40.0 - EPS], _runtime(80.0)[40.0 + EPS]
    values_right = {**values, phi_t: PHI_T_T1, phi_t_T1: PHI_T_T1}
    assert left.h13[0] == pytest.approx(_limit(first.h13, 40, "-", values), abs=1e-3)
    assert right.h13[0] == pytest.approx(_limit(second.h13, 40, "+", values_right), abs=1e-9)
    assert left.h33[0] == pytest.approx(_limit(first.h33, 40, "-", values), abs=1e-6)
    assert right.h33[0] == pytest.approx(_limit(second.h33, 40, "+", values_right), abs=1e-6)
    assert left.h33_dot[0] == pytest.approx(_limit(first.h33_dt, 40, "-", values), rel=1e-6)
    assert right.h33_dot[0] == pytest.approx(_limit(second.h33_dt, 40, "+", values), rel=1e-6)
    # the properties themselves: h13 jumps from g_t to the measured h13(T1); h33 is continuous
    # with a continuous slope because T2 = 2 T1 (see the symbolic test above)
    assert left.h13[0] == pytest.approx(values[g_t], abs=1e-3)
    assert right.h13[0] == pytest.approx(CAPTURED[h13_T1], abs=1e-9)
    assert right.h33[0] - left.h33[0] == pytest.approx(0.0, abs=1e-6)
    assert right.h33_dot[0] == pytest.approx(left.h33_dot[0], rel=1e-6)
    assert (left.phase[0], right.phase[0]) == (1, 2)


def test_with_t2_not_twice_t1_the_h33_slope_jumps_by_the_derived_amount():
    first, second = phase_1(), phase_2()
    values = {**CAPTURED, T1: 40, T2: 120}
    left, right = _runtime(120.0)[40.0 - EPS], _runtime(120.0)[40.0 + EPS]
    jump = _limit(second.h33_dt, 40, "+", values) - _limit(first.h33_dt, 40, "-", values)
    assert abs(jump) > 1e-3
    assert right.h33_dot[0] - left.h33_dot[0] == pytest.approx(jump, rel=1e-5)


def test_left_and_right_of_t2_h33_lands_on_one_flat_and_h13_drops_to_zero():
    second = phase_2()
    at = _runtime(80.0)
    left, right = at[80.0 - EPS], at[80.0 + EPS]
    values = {**CAPTURED, T1: 40, T2: 80, phi_t: PHI_T_T2, phi_t_T1: PHI_T_T1}
    assert left.h33[0] == pytest.approx(_limit(second.h33, 80, "-", values), abs=1e-9)
    assert left.h33[0] == pytest.approx(1.0, abs=1e-9)
    assert left.h33_dot[0] == pytest.approx(0.0, abs=1e-7)
    assert left.h13[0] == pytest.approx(_limit(second.h13, 80, "-", values), abs=1e-9)
    assert left.h13[0] == pytest.approx(CAPTURED[h13_T1] * PHI_T_T2 / PHI_T_T1, abs=1e-9)
    assert (right.h13[0], right.h33[0], right.h13_dot[0], right.h33_dot[0]) == (0, 1, 0, 0)
    assert (left.phase[0], right.phase[0]) == (2, 3)


def test_lyapunov_references_invert_eq_3_on_the_bearing_line():
    points = sample(["z", "phi_t", "phi", "n_z", "d"], 500, seed=17)
    z, bearing, heading = points["z"], points["phi_t"], points["phi"]
    x = -z * np.tan(bearing)
    h13, h33 = homography.controlled_outputs(x, z, heading, 600.0, points["n_z"], points["d"])
    z_d, phi_d = trajectories.lyapunov_references(
        h13, h33, bearing, 600.0, points["n_z"], points["d"]
    )
    np.testing.assert_allclose(z_d, z, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(phi_d, heading, atol=1e-10)


def test_lyapunov_references_are_zero_at_the_identity():
    z_d, phi_d = trajectories.lyapunov_references(0.0, 1.0, 0.3, 600.0, -0.69, 15.0)
    assert abs(z_d) < 1e-12 and abs(phi_d) < 1e-12

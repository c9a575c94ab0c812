"""Section IV-C trajectories and the Lyapunov references, checked symbolically and numerically."""

from __future__ import annotations

import numpy as np
import sympy as sp
from conftest import sample

from derivation.symbols import T1, T2, g_t, h13_0, h13_T1, h33_0, phi_t, phi_t_T1, t
from derivation.trajectories import phase_1, phase_2, phase_3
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


def test_h13_continuity_at_t1_holds_when_the_tracking_is_exact():
    first, second = phase_1(), phase_2()
    # At T1 phase 2 starts from the measured h13(T1); phase 1 ends at g_t.
    jump = second.h13.subs({phi_t: phi_t_T1}) - first.h13.subs(t, T1)
    assert sp.simplify(jump - (h13_T1 - g_t)) == 0


def test_phase_2_reaches_h33_one_with_zero_slope_and_h13_jumps_to_zero_unless_phi_t_does():
    second, third = phase_2(), phase_3()
    assert sp.simplify(second.h33.subs(t, T2) - third.h33) == 0
    assert sp.simplify(second.h33_dt.subs(t, T2)) == 0
    assert sp.simplify(second.h13 - third.h13 - h13_T1 * phi_t / phi_t_T1) == 0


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

"""The car derived: its rolling constraint, its output rates against the offset camera's,
its decoupling matrix and singular set, and the car controller's arc-length Lyapunov
argument."""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from derivation import car, extended, extended_car
from derivation import linearization as lin
from derivation.kinematics import OFFSET
from derivation.symbols import delta, k_e, k_psi, omega, v, wheelbase
from homovis.generated import car as generated_car
from homovis.generated import extended_car as generated_law
from homovis.generated import offset


def test_the_front_wheels_constraint_gives_phi_dot_v_tan_delta_over_the_wheelbase():
    assert sp.simplify(car.turn_rate() - v * sp.tan(delta) / wheelbase) == 0


def test_the_cars_output_rates_are_the_offset_cameras_at_omega_v_tan_delta_over_l():
    """Derived along the car's own state derivative, they equal the offset model's at the same
    (l_x, l_z) with omega = v tan(delta) / L, and not at another relation."""
    offset_rates = lin.output_rates(OFFSET)
    for ours, theirs in zip(car.output_rates(), offset_rates, strict=True):
        assert sp.simplify(ours - theirs.subs(omega, v * sp.tan(delta) / wheelbase)) == 0
    wrong = offset_rates[0].subs(omega, v * sp.sin(delta) / wheelbase)
    assert sp.simplify(car.output_rates()[0] - wrong) != 0


def test_the_decoupling_determinant_factors_and_vanishes_where_the_car_stands():
    assert sp.simplify(car.decoupling_determinant() - car.determinant_claimed()) == 0
    assert car.decoupling_determinant().subs(v, 0) == 0
    # away from v = 0 it is the offset camera's singular set, scaled
    moving = car.decoupling_determinant().subs({v: 1, delta: 0, wheelbase: 1})
    assert sp.simplify(moving - lin.decoupling_determinant(OFFSET)) == 0


def test_the_steering_of_a_curvature_inverts_the_curvature_of_a_steering():
    angles = np.linspace(-1.2, 1.2, 9)
    curvatures = generated_car.car_curvature_of_steer(angles, 2.5)
    np.testing.assert_allclose(generated_car.car_steer_of_curvature(curvatures, 2.5), angles)


def test_the_pursuit_is_linear_and_hurwitz_in_arc_length_forwards_and_in_reverse():
    A = extended_car.arc_length_dynamics()
    assert A == sp.Matrix([[0, -1], [k_e * k_psi, -k_psi]])
    P = extended_car.lyapunov_matrix()
    assert sp.simplify(A.T * P + P * A + sp.eye(2)) == sp.zeros(2)
    assert all(sp.simplify(m).is_positive for m in (P[0, 0], P.det()))


def test_the_unicycles_align_phase_has_the_cars_arc_length_dynamics():
    """extended's align phase turns at omega = v curvature of the same pursuit: per metre
    driven its linearization is the car's, so the car's Lyapunov matrix serves it too."""
    assert extended.align_arc_length_dynamics() == extended_car.arc_length_dynamics()
    V = sp.expand(extended.align_lyapunov_function() - extended_car.lyapunov_function())
    assert V == 0
    assert extended.align_heading_gain() == 4 * k_e  # the double root: critically damped


def test_the_lyapunov_function_falls_along_the_closed_loop_near_the_axis():
    """Integrate the car under the steering law (exact measurements of the axle's offsets,
    camera on the axle) from small errors, forwards and in reverse: V falls every metre."""
    gains = {"k_e": 0.5, "k_psi": 2.0, "phi_lim": 0.7, "view_margin": 0.45}
    for direction in (1.0, -1.0):
        pose = np.array([0.05, -10.0 if direction > 0 else 10.0, 0.02])
        values = []
        for _ in range(400):  # 4 m in steps of 1 cm
            x, z, phi = pose
            h13, h33 = _outputs_of_pose(x, z, phi)
            curvature, _, _ = generated_law.extended_car_steering(
                h13,
                h33,
                phi,
                600.0,
                -0.69,
                15.0,
                0.0,
                0.0,
                direction,
                **gains,
                curvature_max=0.5,
                wheelbase=1.0,
            )
            values.append(generated_law.extended_car_lyapunov(x, phi, direction, 0.5, 2.0))
            step = 0.01 * direction
            pose = pose + np.array([-step * math.sin(phi), step * math.cos(phi), step * curvature])
        assert np.all(np.diff(values) < 0), direction
        assert values[-1] < 0.05 * values[0]


def _outputs_of_pose(x: float, z: float, phi: float) -> tuple[float, float]:
    return offset.controlled_outputs(x, z, phi, 600.0, -0.69, 15.0, 0.0, 0.0)

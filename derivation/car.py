"""A car: the kinematic bicycle, derived from its wheels, with the camera off the rear axle.

The state is the pose of the rear axle's centre relative to where it was when the target
image was taken (as for ``kinematics.OFFSET``).  Two rolling constraints make the model:

* the rear wheels roll along the heading, so the rear axle moves as the rigid model's
  camera, (x', z') = v R(phi)^T e3 (``kinematics._rigid_state_derivative``);
* the front wheels, ``wheelbase`` ahead on the same body, roll along the heading turned by
  the steering angle delta: their velocity has no component across R(phi + delta)^T e3.

Solving the second constraint for phi' gives phi' = v tan(delta) / wheelbase
(``turn_rate``, derived below): the car is the unicycle with omega = v tan(delta) /
wheelbase, so every reachable (v, omega) has |omega| <= |v| tan(delta_max) / wheelbase.  It
cannot turn in place, and it cannot turn at all while it stands.

The camera sits at (l_x, l_z) from the rear axle, so the outputs are ``OFFSET``'s eq. (3) at
its camera centre; their rates follow by the chain rule along the car's own state
derivative.  In the car's inputs (v, delta) the rates are not affine: they are v times
(L_0 + tan(delta) / wheelbase L_1), where L_0, L_1 are the columns of ``OFFSET``'s L.  The
decoupling matrix, the Jacobian of the rates in (v, delta), is therefore

    [L_0 + (tan(delta) / wheelbase) L_1,  v / (wheelbase cos(delta)^2) L_1],

whose determinant v / (wheelbase cos(delta)^2) det L_offset vanishes where the offset
camera's L is singular and, new for the car, wherever it stands (v = 0): a standing car's
steering moves neither output.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivation import linearization as lin
from derivation.kinematics import OFFSET, _rigid_state_derivative
from derivation.perception import rotation
from derivation.symbols import (
    alpha_x,
    curvature,
    d,
    delta,
    h13,
    h33,
    l_x,
    l_z,
    n_z,
    omega,
    phi,
    v,
    wheelbase,
    x,
    z,
)

PARAMETERS = (l_x, l_z, wheelbase)  # the car's constants: the camera offset, its wheelbase
phi_dot = sp.Symbol("phi_dot", real=True)  # the unknown of the front wheels' constraint


@cache
def turn_rate() -> sp.Expr:
    """phi' = v tan(delta) / wheelbase: the front wheels' rolling constraint solved."""
    axle_velocity = sp.Matrix([_rigid_state_derivative()[0], 0, _rigid_state_derivative()[1]])
    forward = rotation().T * sp.Matrix([0, 0, 1])  # the heading in the target frame
    front_velocity = axle_velocity + wheelbase * sp.diff(forward, phi) * phi_dot
    wheel_direction = forward.subs(phi, phi + delta)
    across = sp.Matrix([wheel_direction[2], 0, -wheel_direction[0]])  # in-plane normal
    [solution] = sp.solve(sp.expand_trig(front_velocity.dot(across)), phi_dot)
    return sp.simplify(solution)


@cache
def state_derivative() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(x', z', phi') of the rear axle under (v, delta)."""
    x_dot, z_dot, _ = _rigid_state_derivative()
    return (x_dot, z_dot, turn_rate())


def steer_of_curvature() -> sp.Expr:
    """delta = atan(wheelbase curvature): the steering angle that drives a path of curvature."""
    return sp.atan(wheelbase * curvature)


def curvature_of_steer() -> sp.Expr:
    """curvature = phi' / v = tan(delta) / wheelbase."""
    return sp.simplify(turn_rate() / v)


def rate(expression: sp.Expr) -> sp.Expr:
    """d/dt of a function of (x, z, phi) along the car: the chain rule."""
    pairs = zip((x, z, phi), state_derivative(), strict=True)
    return sum((sp.diff(expression, s) * r for s, r in pairs), sp.Integer(0))


@cache
def output_rates() -> tuple[sp.Expr, sp.Expr]:
    """(h13', h33') along the car, in pose coordinates: the offset camera's eq. (3) derived."""
    h13_rate, h33_rate = (rate(e) for e in lin.model_outputs(OFFSET))
    return lin._tidy(sp.expand(h13_rate)), lin._tidy(sp.expand(h33_rate))


@cache
def decoupling_matrix() -> sp.Matrix:
    """d(h13', h33') / d(v, delta) in measured quantities (the offset model's elimination)."""
    rates = sp.Matrix(output_rates())
    jacobian = rates.jacobian(sp.Matrix([v, delta])).subs(lin.pose_elimination(OFFSET))
    return jacobian.applyfunc(lin._tidy)


@cache
def decoupling_determinant() -> sp.Expr:
    """det of ``decoupling_matrix``: v / (wheelbase cos(delta)^2) det L_offset."""
    return lin._tidy(decoupling_matrix().det())


def determinant_claimed() -> sp.Expr:
    """The factorization this module's docstring states."""
    return v / (wheelbase * sp.cos(delta) ** 2) * lin.decoupling_determinant(OFFSET)


def unicycle_equivalent() -> dict[sp.Symbol, sp.Expr]:
    """omega of the unicycle that moves as the car: {omega: v tan(delta) / wheelbase}."""
    return {omega: turn_rate()}


def emitted_functions() -> list[tuple[str, str, tuple[sp.Symbol, ...], tuple]]:
    """(name, summary, arguments, named outputs) of each function emitted to Python and C."""
    pose_inputs = (x, z, phi, v, delta, alpha_x, n_z, d, *PARAMETERS)
    measured_inputs = (h13, h33, phi, v, delta, alpha_x, n_z, d, *PARAMETERS)
    L = decoupling_matrix()
    return [
        (
            "car_state_derivative",
            "(x', z', phi') of the rear axle under speed v and steering angle delta.",
            (phi, v, delta, wheelbase),
            tuple(zip(("x_dot", "z_dot", "phi_dot"), state_derivative(), strict=True)),
        ),
        (
            "car_curvature_of_steer",
            "The curvature tan(delta) / wheelbase of the path the steering angle drives.",
            (delta, wheelbase),
            (("curvature", curvature_of_steer()),),
        ),
        (
            "car_steer_of_curvature",
            "The steering angle atan(wheelbase curvature) that drives a path of curvature.",
            (curvature, wheelbase),
            (("delta", steer_of_curvature()),),
        ),
        (
            "car_output_rates",
            "(h13', h33') along the car, in pose coordinates (the offset camera's eq. 3).",
            pose_inputs,
            tuple(zip(("h13_dot", "h33_dot"), output_rates(), strict=True)),
        ),
        (
            "car_decoupling_matrix",
            "d(h13', h33') / d(v, delta), row-major, in measured quantities.",
            measured_inputs,
            tuple(zip(("L11", "L12", "L21", "L22"), L, strict=True)),
        ),
        (
            "car_decoupling_determinant",
            "det of the car's decoupling matrix: v / (wheelbase cos(delta)^2) det L_offset.",
            measured_inputs,
            (("det_l", decoupling_determinant()),),
        ),
    ]

"""Pursuit of the target's optical axis, per metre driven: the law the car drives on
(``derivation/extended_car.py``) and the unicycle's align phase (``derivation/extended.py``).

The target's optical axis x = 0 is a line through the goal with the goal's heading.  Driving
in the direction ``direction`` (+1 forward, -1 reverse), the vehicle pursues it with the
heading phi_p = phi_lim tanh(direction atan(k_e x_hat) / phi_lim), kept within
``view_margin`` of the heading phi_s that faces the scene's centre on the axis, and turns by
the curvature (phi' / v) curvature_max tanh(direction k_psi (phi_d - phi) / curvature_max).
Its speed towards the goal's depth is v = -v_max tanh(k_z z_hat / v_max).

Everything here is written in the measured offsets: the symbols ``x_hat``, ``z_hat`` (of the
point whose path is steered: the axle) and the camera's offsets, passed in by the caller as
expressions in the measured homography entries, so each vehicle substitutes its own.
Each vehicle derives its rates per metre driven from its own kinematics; ``arc_length_matrix``
linearizes them about the axis and ``lyapunov_matrix`` solves A^T P + P A = -I.
"""

from __future__ import annotations

import sympy as sp

from derivation.symbols import (
    curvature_max,
    d,
    direction,
    k_e,
    k_psi,
    k_z,
    n_z,
    phi,
    phi_lim,
    v_max,
    view_margin,
    x,
    x_hat,
    z,
    z_hat,
)

psi = sp.Symbol("psi", real=True)  # heading relative to the direction of motion [rad]


def pursuit_heading() -> sp.Expr:
    """phi_p = phi_lim tanh(direction atan(k_e x_hat) / phi_lim): back to the axis."""
    return phi_lim * sp.tanh(direction * sp.atan(k_e * x_hat) / phi_lim)


def scene_bearing(camera_offsets: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
    """phi_s = atan2(x_c, -d / n_z - z_c): the heading that faces the scene's centre on the
    target's axis, from the camera's offsets (x_c, z_c): the plane crosses the axis at depth
    -d / n_z, the laws' one scene constant."""
    x_c, z_c = camera_offsets
    return sp.atan2(x_c, -d / n_z - z_c)


def heading_reference(camera_offsets: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
    """phi_d = phi_s + view_margin tanh((phi_p - phi_s) / view_margin): the pursuit's
    heading, kept within view_margin of the scene's bearing.  At the goal phi_s = 0 and the
    bound's slope is 1, so the pursuit's linearization (and its Lyapunov matrix) is kept."""
    facing = scene_bearing(camera_offsets)
    return facing + view_margin * sp.tanh((pursuit_heading() - facing) / view_margin)


def curvature_command(camera_offsets: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
    """curvature = curvature_max tanh(direction k_psi (phi_d - phi) / curvature_max)."""
    error = heading_reference(camera_offsets) - phi
    return curvature_max * sp.tanh(direction * k_psi * error / curvature_max)


def curvature_at_pose(camera_offsets: tuple[sp.Expr, sp.Expr]) -> sp.Expr:
    """The curvature command at the true pose: the axle's and the camera's offsets both (x, z)
    (the camera on the axle, which is what the linearization about the axis assumes)."""
    at_pose = {x_hat: x, **dict(zip(camera_offsets, (x, z), strict=True))}
    return curvature_command(camera_offsets).subs(at_pose)


def approach_speed() -> sp.Expr:
    """v = -v_max tanh(k_z z_hat / v_max): towards the goal's depth, |v| < v_max."""
    return -v_max * sp.tanh(k_z * z_hat / v_max)


def arc_length_matrix(x_per_metre: sp.Expr, phi_per_metre: sp.Expr) -> sp.Matrix:
    """A of (x, psi)_sigma = A (x, psi) with psi = direction phi, from a vehicle's rates of x
    and phi per metre driven (v = direction |v|), linearized at x = psi = 0 with the
    saturations inactive (the camera in front of the plane: there the scene's bearing is 0)."""
    along = {phi: direction * psi}  # psi = direction phi, as direction^2 = 1
    per_metre = sp.Matrix([x_per_metre.subs(along), direction * phi_per_metre.subs(along)])
    jacobian = per_metre.jacobian(sp.Matrix([x, psi])).subs({x: 0, psi: 0})
    jacobian = jacobian.subs(sp.atan2(0, -d / n_z - z), 0)
    return jacobian.subs(direction**2, 1).applyfunc(sp.simplify)


def lyapunov_matrix(A: sp.Matrix) -> sp.Matrix:
    """P with A^T P + P A = -I for 2 x 2 arc-length dynamics A of (x, psi)."""
    p11, p12, p22 = sp.symbols("p11 p12 p22")
    P = sp.Matrix([[p11, p12], [p12, p22]])
    equations = A.T * P + P * A + sp.eye(2)
    solution = sp.solve([equations[0, 0], equations[0, 1], equations[1, 1]], [p11, p12, p22])
    return P.subs(solution).applyfunc(sp.simplify)


def lyapunov_function(P: sp.Matrix) -> sp.Expr:
    """V = xi^T P xi with xi = (x, direction phi)."""
    xi = sp.Matrix([x, direction * phi])
    return sp.expand((xi.T * P * xi)[0, 0]).subs(direction**2, 1)

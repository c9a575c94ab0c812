"""The car's controller ``extended-car``: pursue the target's optical axis, forwards or in
reverse, and back off to try again when the car arrives misaligned.

The principle is ``extended``'s: the commands come from homography entries through derived
identities, with n_z / d the one scene constant and no decomposition of H.  What changes is
the vehicle: a car cannot turn in place, so every command is a speed v and a path curvature
|curvature| < curvature_max = tan(delta_max) / wheelbase, and the steering angle is
delta = atan(wheelbase curvature) (``derivation.car``).

**Measured pose.**  The rear axle's (x_hat, z_hat) come from (h13, h33, phi) by the offset
camera's identities (7) (``linearization.pose_from_outputs(OFFSET)``, emitted as
``offset.state_from_outputs``) with the assumed n_z / d and camera offset; with the camera on
the axle these are ``extended``'s de-rotated entries.

**Line pursuit (both phases).**  The target's optical axis x = 0 is a line through the goal
with the goal's heading.  Driving in the direction ``direction`` (+1 forward, -1 reverse), the
car pursues it with the heading phi_p = phi_lim tanh(direction atan(k_e x_hat) / phi_lim),
which points the direction of motion back to the axis (x' = -v sin phi, so x x' < 0 once
phi = phi_p, forwards and in reverse).  The scene lies on that axis, at depth -d / n_z where
the plane crosses it, so the camera faces it with the heading phi_s = atan2(x_c, -d / n_z -
z_c) ((x_c, z_c) the camera's offsets); the reference phi_d = phi_s + view_margin
tanh((phi_p - phi_s) / view_margin) keeps the pursuit within view_margin of that bearing (a
car reversing towards the axis near the scene would otherwise turn its camera away from it).
The car steers by curvature = curvature_max tanh(direction k_psi (phi_d - phi) /
curvature_max), so |delta| < delta_max on every frame by construction.

In the arc length sigma driven (d sigma = |v| dt) and with psi = direction phi, the heading
relative to the direction of motion, the closed loop near the axis is linear and the same in
both directions: x_sigma = -psi, psi_sigma = k_psi k_e x - k_psi psi (derived below from the
car's kinematics).  Its matrix A has trace -k_psi and determinant k_psi k_e > 0, so it is
Hurwitz for any positive gains, and V = xi^T P xi with A^T P + P A = -I (P solved below,
positive definite) has dV/d sigma = -(x^2 + psi^2): the errors decay per metre driven,
whatever the speed.  Far from the axis the saturations act and V is not claimed to decrease;
the switches below make up for it.

**Speed.**  In ``approach`` the car drives towards the goal's depth, v = -v_max tanh(k_z
z_hat / v_max) (forwards when the target is ahead, z_hat < 0; in reverse when it is behind),
so |v| < v_max and v -> 0 as z_hat -> 0.  In ``backoff`` it drives away from the target at
v_max.  A car arriving within z_check of the goal's depth with |x_hat| >= x_ok or |phi| >=
phi_ok backs off to |z_hat| > z_room (pursuing the axis in the other direction, so the errors
keep decaying), then approaches again: each manoeuvre adds two cusps and about
2 (z_room - z_check) of path, and the decay per metre bounds how many are needed.
The rules are stated once in ``derivation/extended_car_phases.py``.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivation import car, line_pursuit
from derivation.extended import axle_offsets, offsets_from_entries
from derivation.symbols import (
    alpha_x,
    curvature,
    curvature_max,
    d,
    delta,
    direction,
    h13,
    h33,
    k_e,
    k_psi,
    k_z,
    l_x,
    l_z,
    n_z,
    phi,
    phi_lim,
    v,
    v_max,
    view_margin,
    wheelbase,
    x,
    x_hat,
    z_hat,
)


@cache
def steering_law() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(curvature, delta, phi_d) in measured quantities (the axle's offsets from H)."""
    offsets = dict(zip((x_hat, z_hat), axle_offsets(), strict=True))
    camera = offsets_from_entries()
    command = line_pursuit.curvature_command(camera)
    steer = car.steer_of_curvature().subs(curvature, command)
    reference = line_pursuit.heading_reference(camera)
    return tuple(e.subs(offsets) for e in (command, steer, reference))  # type: ignore[return-value]


@cache
def arc_length_dynamics() -> sp.Matrix:
    """A of (x, psi)_sigma = A (x, psi) near the axis: the car's rates per metre driven,
    v = direction |v|, linearized at x = psi = 0 (the camera in front of the plane) with
    the saturations inactive."""
    speed = sp.Symbol("speed", positive=True)  # |v|
    command = line_pursuit.curvature_at_pose(offsets_from_entries())
    steer = car.steer_of_curvature().subs(curvature, command)
    moving = {v: direction * speed, delta: steer}
    x_dot, _, phi_dot = (rate.subs(moving) / speed for rate in car.state_derivative())
    return line_pursuit.arc_length_matrix(x_dot, phi_dot)


@cache
def lyapunov_matrix() -> sp.Matrix:
    """P with A^T P + P A = -I for the arc-length dynamics."""
    return line_pursuit.lyapunov_matrix(arc_length_dynamics())


def lyapunov_function() -> sp.Expr:
    """V = xi^T P xi with xi = (x, direction phi)."""
    return line_pursuit.lyapunov_function(lyapunov_matrix())


MEASURED = (h13, h33, phi, alpha_x, n_z, d, l_x, l_z)


def emitted_functions() -> list[tuple[str, str, tuple[sp.Symbol, ...], tuple]]:
    """(name, summary, arguments, named outputs) of each function emitted to Python and C."""
    return [
        (
            "extended_car_steering",
            "(curvature, delta, phi_d) of the car's line pursuit in the direction of motion.",
            (*MEASURED, direction, k_e, k_psi, phi_lim, view_margin, curvature_max, wheelbase),
            tuple(zip(("curvature", "delta", "phi_d"), steering_law(), strict=True)),
        ),
        (
            "extended_car_approach_speed",
            "v of the approach phase: towards the goal's depth, |v| < v_max.",
            (z_hat, v_max, k_z),
            (("v", line_pursuit.approach_speed()),),
        ),
        (
            "extended_car_lyapunov",
            "V of the line pursuit near the axis, xi^T P xi with xi = (x, direction phi).",
            (x, phi, direction, k_e, k_psi),
            (("V", lyapunov_function()),),
        ),
    ]

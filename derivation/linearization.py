"""Section IV-A/B, input-output linearization of y = (h13, h33) along a kinematic model.

Derives, for any ``KinematicModel``: the output rates (eq. 6), the pose
elimination that the paper writes as identities (7), the decoupling matrix L
(eq. 8), its inverse (eq. 9), det L in output and in pose coordinates, and the
invertibility condition (11) after substituting x = -z tan(phi_t).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivation.kinematics import KinematicModel
from derivation.perception import controlled_outputs
from derivation.symbols import alpha_x, d, h13, h33, n_z, nu13, nu33, omega, phi, phi_t, v, x, z

OUTPUT_SPACE_SYMBOLS = frozenset({h13, h33, phi, alpha_x, n_z, d})


def _tidy(expr: sp.Expr) -> sp.Expr:
    return sp.factor_terms(sp.simplify(expr))


@cache
def model_outputs(model: KinematicModel) -> tuple[sp.Expr, sp.Expr]:
    """(h13, h33) of eq. (3) as functions of the model's state: eq. (3) at its camera centre."""
    outputs = controlled_outputs()
    c_x, c_z = model.camera_centre
    if (c_x, c_z) == (x, z):
        return outputs
    centre = {x: c_x, z: c_z}
    return tuple(_tidy(e.subs(centre, simultaneous=True)) for e in outputs)  # type: ignore[return-value]


@cache
def output_rates(model: KinematicModel) -> tuple[sp.Expr, sp.Expr]:
    """(h13', h33') as functions of pose and inputs: the chain rule along the model."""
    state = sp.Matrix([x, z, phi])
    f = sp.Matrix(model.state_derivative)
    rates = sp.Matrix(model_outputs(model)).jacobian(state) * f
    return _tidy(sp.expand(rates[0])), _tidy(sp.expand(rates[1]))


@cache
def pose_from_outputs(model: KinematicModel | None = None) -> dict[sp.Symbol, sp.Expr]:
    """Solve eq. (3) for the state (x, z) given (h13, h33, phi): the content of identities (7).

    Without a model, for the camera centre itself (the printed and rigid models)."""
    h13_of_pose, h33_of_pose = model_outputs(model) if model else controlled_outputs()
    solution = sp.solve([h13_of_pose - h13, h33_of_pose - h33], [x, z], dict=True)
    if len(solution) != 1:
        raise RuntimeError(f"eq. (3) should be linear in (x, z); got {solution}")
    return {key: _tidy(value) for key, value in solution[0].items()}


@cache
def decoupling_matrix_pose(model: KinematicModel) -> sp.Matrix:
    """L(x, z, phi): the coefficients of (v, omega) in the output rates."""
    rates = sp.Matrix(output_rates(model))
    return rates.jacobian(sp.Matrix([v, omega])).applyfunc(_tidy)


@cache
def decoupling_matrix(model: KinematicModel) -> sp.Matrix:
    """L of eq. (8) in measurable quantities (h13, h33, phi), the pose eliminated."""
    L = decoupling_matrix_pose(model).subs(pose_elimination(model)).applyfunc(_tidy)
    unknown = L.free_symbols - OUTPUT_SPACE_SYMBOLS - set(model.parameters)
    if unknown:
        raise RuntimeError(f"L of the {model.name} model still depends on {unknown}")
    return L


def pose_elimination(model: KinematicModel) -> dict[sp.Symbol, sp.Expr]:
    """The pose elimination of the model (the shared one when the camera is on the axle)."""
    return pose_from_outputs(model) if model.parameters else pose_from_outputs()


@cache
def decoupling_determinant(model: KinematicModel) -> sp.Expr:
    """det L in (h13, h33, phi) (Section IV-B)."""
    return _tidy(decoupling_matrix(model).det())


def target_determinant(model: KinematicModel) -> sp.Expr:
    """det L at the target (H = I: h13 = 0, h33 = 1, phi = 0): the scale of the singularity
    guard, which stops where |det L| falls below a fraction of |det L(target)|."""
    return sp.simplify(decoupling_determinant(model).subs({h13: 0, h33: 1, phi: 0}))


@cache
def decoupling_determinant_pose(model: KinematicModel) -> sp.Expr:
    """det L as a function of (x, z, phi) (Section IV-B, before eq. 11)."""
    return _tidy(decoupling_matrix_pose(model).det())


@cache
def control_matrix(model: KinematicModel) -> sp.Matrix:
    """L^-1 of eq. (9)."""
    return decoupling_matrix(model).inv().applyfunc(_tidy)


@cache
def control_law_parts(model: KinematicModel) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(det L, det L * v, det L * omega) for (v, omega) = L^-1 (nu13, nu33), eq. (9).

    The 2x2 system is solved in closed form through the adjugate, so that the
    caller divides by det L only after checking it (the singularity guard).
    """
    L = decoupling_matrix(model)
    scaled = L.adjugate() * sp.Matrix([nu13, nu33])
    return decoupling_determinant(model), _tidy(scaled[0]), _tidy(scaled[1])


@cache
def singularity_condition(model: KinematicModel) -> sp.Expr:
    """Left side of condition (11): det L(x, z, phi) at x = -z tan(phi_t), scaled.

    The scale -cos(phi_t) d / (alpha_x n_z) is the one that turns the paper's
    determinant into the printed form of (11); it is applied to both models.
    """
    on_line = decoupling_determinant_pose(model).subs(x, _x_on_the_bearing_line(model))
    scaled = on_line * sp.cos(phi_t) * d / (-alpha_x * n_z)
    return _tidy(sp.expand_trig(sp.expand(scaled)))


def _x_on_the_bearing_line(model: KinematicModel) -> sp.Expr:
    """x where the camera centre lies on the line to the target at angle phi_t
    (c_x = -c_z tan phi_t; for a camera on the axle, x = -z tan phi_t)."""
    if not model.parameters:
        return -z * sp.tan(phi_t)
    c_x, c_z = model.camera_centre
    [solution] = sp.solve(c_x + c_z * sp.tan(phi_t), x)
    return solution

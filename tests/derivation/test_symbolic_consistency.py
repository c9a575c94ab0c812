"""Derived equations against the paper's printed ones (derivation.catalogue)."""

from __future__ import annotations

import pytest
import sympy as sp

from derivation import linearization as lin
from derivation.catalogue import by_key, comparisons
from derivation.kinematics import MODELS, PRINTED, RIGID
from derivation.perception import calibration_matrix, plane_normal, rotation
from derivation.symbols import d, nu13, nu33, omega, phi, v, x, z

# Where the derivation must disagree with the print, and why.
EXPECTED_DIFFERENCES = {
    # y0 != 0 breaks the (0, 1, 0) row: eq. (2) needs the principal point on the horizon row.
    "eq2.row2.general",
    # Section IV-D prints cos(phi + phi_t) where x = -z tan(phi_t) gives cos(phi - phi_t).
    "stability.h33_on_line",
    # The rigid model is not eq. (4), so nothing that follows from (4) may hold for it...
    "eq4.rigid",
    "eq6.h13.rigid",
    "eq6.h33.rigid",
    "eq8.rigid",
    "eq9.rigid",
    "detL.rigid",
    "detL.pose.rigid",
    "eq11.rigid",
    # ...except L L^-1 = I and eq. (13), whose z' = v cos(phi) is common to both models.
}

ALL_KEYS = [c.key for c in comparisons()]


def test_catalogue_covers_the_paper():
    prefixes = {key.split(".")[0] for key in ALL_KEYS}
    assert {
        "eq1",
        "eq2",
        "eq3",
        "eq4",
        "eq6",
        "eq7",
        "eq8",
        "eq9",
        "detL",
        "eq11",
        "eq12",
        "eq13",
        "stability",
    } <= prefixes
    assert EXPECTED_DIFFERENCES <= set(ALL_KEYS)


@pytest.mark.parametrize("key", ALL_KEYS)
def test_derived_against_printed(key):
    verdict = by_key()[key].verdict
    assert verdict.decided, f"{key}: {verdict}"
    expected_equal = key not in EXPECTED_DIFFERENCES
    assert verdict.equal == expected_equal, f"{key}: {verdict}"
    if not verdict.equal:
        # A difference is only claimed with a concrete, confirmed witness.
        assert verdict.witness and verdict.witness_value


def _output_rates_by_matrix_product(model):
    """An independent route to eq. (6): differentiate H = K R (I + c n^T/d) K^-1 as a matrix."""
    K = calibration_matrix(centred=True)
    R = rotation()
    state, rates = sp.Matrix([x, z, phi]), sp.Matrix(model.state_derivative)
    c_x, c_z = model.camera_centre
    c = sp.Matrix([c_x, 0, c_z])
    c_dot = c.jacobian(state) * rates
    R_dot = R.diff(phi) * rates[2]
    n = plane_normal()
    H_dot = K * (R_dot * (sp.eye(3) + c * n.T / d) + R * c_dot * n.T / d) * K.inv()
    return H_dot[0, 2], H_dot[2, 2]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
def test_output_rates_by_an_independent_route(model):
    for chain_rule, product_rule in zip(
        lin.output_rates(model), _output_rates_by_matrix_product(model), strict=True
    ):
        assert sp.simplify(chain_rule - product_rule) == 0


def test_rigid_model_moves_along_the_optical_axis():
    """The rigid velocity is parallel to R^T e3 and independent of omega."""
    x_dot, z_dot, _ = RIGID.state_derivative
    axis = rotation().T * sp.Matrix([0, 0, 1])
    assert sp.simplify(x_dot * axis[2] - z_dot * axis[0]) == 0
    assert not sp.Matrix([x_dot, z_dot]).has(omega)


def test_rigid_h13_rate_does_not_depend_on_v():
    """Moving along the optical axis leaves h13' free of v: the first column of L is (0, .)."""
    assert lin.decoupling_matrix(RIGID)[0, 0] == 0
    assert not lin.output_rates(RIGID)[0].has(v)
    assert lin.output_rates(PRINTED)[0].has(v)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.name)
def test_adjugate_solution_equals_inverse(model):
    det_l, v_scaled, omega_scaled = lin.control_law_parts(model)
    by_inverse = lin.control_matrix(model) * sp.Matrix([nu13, nu33])
    assert sp.simplify(v_scaled / det_l - by_inverse[0]) == 0
    assert sp.simplify(omega_scaled / det_l - by_inverse[1]) == 0


def test_pose_elimination_round_trips():
    from derivation.perception import controlled_outputs

    h13_of_pose, h33_of_pose = controlled_outputs()
    pose = lin.pose_from_outputs()
    back = {
        s: sp.simplify(
            e.subs(
                {sp.Symbol("h13", real=True): h13_of_pose, sp.Symbol("h33", real=True): h33_of_pose}
            )
        )
        for s, e in pose.items()
    }
    assert back == {x: x, z: z}


def test_the_guard_scale_is_det_l_at_the_target_for_both_models():
    from derivation import linearization as lin
    from derivation.kinematics import MODELS
    from derivation.symbols import alpha_x, d, n_z

    for model in (m for m in MODELS if m.in_paper):
        assert sp.simplify(lin.target_determinant(model) + alpha_x * n_z / d) == 0, model.name


def test_the_offset_model_is_the_rigid_model_when_the_camera_is_on_the_axle():
    from derivation.kinematics import OFFSET
    from derivation.symbols import l_x, l_z

    on_axle = {l_x: 0, l_z: 0}
    pairs = [
        (lin.model_outputs(OFFSET), lin.model_outputs(RIGID)),
        (lin.output_rates(OFFSET), lin.output_rates(RIGID)),
        (lin.decoupling_matrix(OFFSET), lin.decoupling_matrix(RIGID)),
        (lin.control_law_parts(OFFSET), lin.control_law_parts(RIGID)),
        ([lin.singularity_condition(OFFSET)], [lin.singularity_condition(RIGID)]),
        ([lin.target_determinant(OFFSET)], [lin.target_determinant(RIGID)]),
    ]
    for offset, rigid in pairs:
        for a, b in zip(offset, rigid, strict=True):
            assert sp.simplify(sp.sympify(a).subs(on_axle) - b) == 0
    # and with the camera off the axle, L really changes: a forward offset enters L12
    assert (
        sp.simplify(lin.decoupling_matrix(OFFSET)[0, 1] - lin.decoupling_matrix(RIGID)[0, 1]) != 0
    )


def test_the_offset_camera_centre_is_the_axle_plus_the_turned_offset():
    from derivation.kinematics import OFFSET
    from derivation.symbols import l_x, l_z

    c_x, c_z = OFFSET.camera_centre
    at_target = {x: 0, z: 0, phi: 0}
    assert (c_x.subs(at_target), c_z.subs(at_target)) == (0, 0)  # the target camera
    half_turn = {x: 0, z: 0, phi: sp.pi}  # turned in place: the camera swings to -2 offset
    assert (sp.simplify(c_x.subs(half_turn)), sp.simplify(c_z.subs(half_turn))) == (
        -2 * l_x,
        -2 * l_z,
    )


def test_phi_from_the_first_column_of_h_holds_for_any_translation():
    """The front end's phi without parallax (``homovis.core.angles.phi_from_first_column``):
    with the normal in the y-z plane, H's first column is (cos phi, 0, -sin phi / alpha_x)
    wherever the camera is; the trace identity the front end used before holds at x = z = 0
    only."""
    from derivation.perception import homography
    from derivation.symbols import alpha_x, n_x

    H = homography(centred=True).subs(n_x, 0)
    assert sp.simplify(H[0, 0] - sp.cos(phi)) == 0
    assert sp.simplify(H[1, 0]) == 0
    assert sp.simplify(-alpha_x * H[2, 0] - sp.sin(phi)) == 0
    trace_error = sp.simplify(H.trace() - (1 + 2 * sp.cos(phi)))
    assert trace_error != 0 and sp.simplify(trace_error.subs({x: 0, z: 0})) == 0

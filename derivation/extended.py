"""The wide-basin controller ``extended``: four phases, each with its Lyapunov function.

The paper's law drives (h13, h33) along references that switch at fixed times.  This
controller keeps its principle -- the commands come from homography entries and the epipole
angle phi_t of the same front end, through the inverse of their derived rates; H is never
decomposed -- and switches phases on image conditions
(``homovis.controllers.extended``).  Everything
below is derived for the rigid model (x' = -v sin phi, z' = v cos phi, phi' = omega).

**De-rotated entries.**  With the front end's phi, the homography turned back by the
rotation, G = K R(phi)^T K^-1 H, has the entries

    g13 = h13 cos(phi) - alpha_x h33 sin(phi) = alpha_x (n_z / d) x,
    g33 = (h13 / alpha_x) sin(phi) + h33 cos(phi) = 1 + (n_z / d) z,

(derived below from eq. 1 and checked), so x_hat = g13 / (alpha_x n_z / d) and
z_hat = (g33 - 1) / (n_z / d) are the lateral and depth offsets scaled by the assumed n_z / d,
the same identities (7) the paper's L is written with.  A wrong n_z / d scales them, it does
not change their signs.

**The bearing from H.**  Their ratio does not hold n_z / d at all:
phi_t_hat = -atan(g13 / (alpha_x (g33 - 1))) = -atan(x / z) is the target's bearing phi_t
from the homography alone (derived below; H's third column is R's plus t n_z / d, so the plane's
n_x and n_y do not enter either).  The front end measures phi_t from the epipoles, which need
points off the plane; where it could not (status PHI_T_HELD: too few off-plane matches or too
little parallax, and it holds the last value) the controller steers on phi_t_hat instead,
while the offsets put the robot farther than a set distance from the target (0.5 m by
default).  Nearer, both vanish and their ratio is noise; there the held value is kept (and
the final phase uses neither).

**Heading tracking (cross and home phases).**  Each phase sets a heading reference phi_d
and commands omega = phi_d' - omega_c tanh(k_h e / omega_c), e = phi - phi_d, where phi_d'
is the reference's derived rate along the model.  Then e' = -omega_c tanh(k_h e / omega_c)
and V_e = e^2 / 2 has V_e' = -omega_c e tanh(k_h e / omega_c) <= 0.  The speed is scaled by
s(e) = ((1 + cos e) / 2)^4 (1 at e = 0, 1/16 at 90 deg): a robot facing the wrong way turns
first.  |phi_d'| <= omega_f by the choice of the speed, so |omega| <= omega_f + omega_c.

* **cross**: forward, pursuing the target's optical axis x = 0 at the look-ahead
  L = sqrt(ell^2 + (x_hat / tan phi_max)^2): phi_d = atan(x_hat / L), |phi_d| < phi_max,
  |d phi_d / d x| <= 1 / ell, so v = v_max s(e) gives |phi_d'| <= v_max / ell = omega_f.
  Along it x x' = -v x sin(phi_d) < 0 once e = 0: |x| falls by sin|phi_d(x)| per metre
  driven (by sin(phi_max) while |x| is large).  V_cross = e^2 / 2.
* **home**: towards the target, forward or backwards (v has the sign of -z_hat), steering on
  the target epipole: phi_d = phi_lim tanh(atan((1 + kappa) tan phi_t) / phi_lim), which
  for small angles is (1 + kappa) phi_t: then phi_t' = (kappa v / z) phi_t, a decay since v
  and z have opposite signs (the bearing falls in proportion to the distance covered,
  phi_t ~ |z|^kappa and x ~ |z|^(1 + kappa)).  With phi_t' =
  v q / rho^2 (q = x cos phi + z sin phi, rho^2 = x^2 + z^2), |phi_d'| <= (1 + kappa) |v| /
  rho; the speed v = -v_cap tanh(k_z z_hat / v_cap) s(e) with v_cap = (v_max^-2 +
  ((1 + kappa) / (omega_f rho))^2)^(-1/2) <= min(v_max, omega_f rho / (1 + kappa)) keeps it
  within omega_f.  V_home = e^2 / 2 + z^2 / 2 (z in m, weight 1 rad^2 / m^2): V_home' =
  -omega_c e tanh(.) + z v cos(phi) <= 0 wherever |phi| < 90 deg.
* **align**: from the final phase's depth, when the home phase arrives misaligned, the line
  pursuit of ``derivation/line_pursuit.py`` (the car's): v = -v_max tanh(k_z z_hat / v_max),
  heading reference phi_lim tanh(direction atan(k_e x_hat) / phi_lim) kept within a margin
  of the scene's bearing, omega = v curvature with |curvature| < curvature_max, so
  |omega| < v_max curvature_max.  The scene's bearing is read from the same offsets that
  steer (the axle's, with a camera offset).  Per metre driven sigma, with psi = direction phi,
  the linearization about the axis is (x, psi)_sigma = A (x, psi), A = [[0, -1],
  [k_psi k_e, -k_psi]]: the unicycle under omega = v curvature moves along its path as the
  car does (derived below from each model and checked equal), so V_align = xi^T P xi with
  A^T P + P A = -I falls per metre near the axis; k_psi = 4 k_e (derived below) makes it
  critically damped.
* **final**: the paper's outputs, (h13, h33) -> (0, 1), with eq. (9) of the rigid model:
  nu13 = -k_13 h13, nu33 = -k_33 (h33 - 1).  V_final = ((h13 / alpha_x)^2 + (h33 - 1)^2) / 2
  has V_final' = -k_13 (h13 / alpha_x)^2 - k_33 (h33 - 1)^2 (derived).  It needs neither phi
  nor phi_t, which near the target come from H's first column and a held epipole; it starts
  with |z_hat| short and |h13| small (from home) or with the small heading error the align
  phase leaves within z_settle of the target's depth, so its commands are bounded by their
  values at entry (both outputs decay exponentially).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivation import line_pursuit
from derivation import linearization as lin
from derivation.kinematics import OFFSET, RIGID, KinematicModel
from derivation.perception import calibration_matrix, homography, rotation
from derivation.symbols import (
    alpha_x,
    curvature_max,
    d,
    direction,
    ell,
    h13,
    h33,
    k_13,
    k_33,
    k_e,
    k_h,
    k_psi,
    k_z,
    kappa,
    l_x,
    l_z,
    n_x,
    n_z,
    nu13,
    nu33,
    omega,
    omega_c,
    omega_f,
    phi,
    phi_lim,
    phi_max,
    phi_t,
    v,
    v_max,
    view_margin,
    x,
    x_hat,
    z,
    z_hat,
)

LAMBDA = n_z / d  # the plane's n_z / d, the law's one scene constant


def derotated_homography() -> sp.Matrix:
    """G = K R(phi)^T K^-1 H of the rigid model's H (eq. 1, centred, n_x = 0), simplified."""
    K = calibration_matrix(centred=True)
    H = homography(centred=True).subs(n_x, 0)
    return (K * rotation().T * K.inv() * H).applyfunc(sp.simplify)


def derotated_entries() -> tuple[sp.Expr, sp.Expr]:
    """(g13, g33) in the measured (h13, h33, phi): the entries of G from those of H."""
    K = calibration_matrix(centred=True)
    measured = sp.Matrix([[0, 0, h13], [0, 1, 0], [0, 0, h33]])  # only column 3 matters
    G = K * rotation().T * K.inv() * measured
    return sp.expand(G[0, 2]), sp.expand(G[2, 2])


def offsets_from_entries() -> tuple[sp.Expr, sp.Expr]:
    """(x_hat, z_hat): g13 / (alpha_x n_z / d) and (g33 - 1) / (n_z / d)."""
    g13, g33 = derotated_entries()
    return g13 / (alpha_x * LAMBDA), (g33 - 1) / LAMBDA


def axle_offsets() -> tuple[sp.Expr, sp.Expr]:
    """(x_hat, z_hat) of the axle centre from (h13, h33, phi): identities (7) of OFFSET, with
    the assumed n_z / d and camera offset (l_x, l_z); with l_x = l_z = 0 they are
    ``offsets_from_entries``."""
    pose = lin.pose_from_outputs(OFFSET)
    return pose[x], pose[z]


def measured_offsets(model: KinematicModel) -> tuple[sp.Expr, sp.Expr]:
    """The offsets a law on ``model`` reads from H: the camera's (RIGID) or the axle's (OFFSET)."""
    return axle_offsets() if model.parameters else offsets_from_entries()


def speed_scale(error: sp.Expr) -> sp.Expr:
    """s(e) = ((1 + cos e) / 2)^4: full speed when aligned, 1/16 at 90 deg, 0 facing away."""
    return ((1 + sp.cos(error)) / 2) ** 4


def heading_rate(reference: sp.Expr, reference_rate: sp.Expr) -> sp.Expr:
    """omega = phi_d' - omega_c tanh(k_h (phi - phi_d) / omega_c)."""
    return reference_rate - omega_c * sp.tanh(k_h * (phi - reference) / omega_c)


def look_ahead(lateral: sp.Expr) -> sp.Expr:
    """L = sqrt(ell^2 + (x / tan phi_max)^2) of the cross phase."""
    return sp.sqrt(ell**2 + (lateral / sp.tan(phi_max)) ** 2)


def cross_reference(lateral: sp.Expr) -> sp.Expr:
    """phi_d = atan(x / L(x)): the heading towards the axis point L ahead."""
    return sp.atan(lateral / look_ahead(lateral))


@cache
def cross_law(model: KinematicModel = RIGID) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(v, omega, phi_d) of the cross phase in measured quantities (``model``'s offsets)."""
    x_hat, _ = measured_offsets(model)
    reference = cross_reference(x)
    speed = v_max * speed_scale(phi - reference)
    reference_rate = sp.diff(reference, x) * model.state_derivative[0].subs(v, speed)
    turn = heading_rate(reference, reference_rate)
    measured = {x: x_hat}
    return tuple(e.subs(measured) for e in (speed, turn, reference))  # type: ignore[return-value]


def home_reference(bearing: sp.Expr) -> sp.Expr:
    """phi_d = phi_lim tanh(atan((1 + kappa) tan phi_t) / phi_lim)."""
    return phi_lim * sp.tanh(sp.atan((1 + kappa) * sp.tan(bearing)) / phi_lim)


def target_bearing() -> sp.Expr:
    """phi_t = -atan(x / z) of the pose (Section IV-B's line from the robot to the target)."""
    return -sp.atan(x / z)


def bearing_from_entries() -> sp.Expr:
    """phi_t_hat = -atan(g13 / (alpha_x (g33 - 1))): phi_t from H, without n_z / d."""
    g13, g33 = derotated_entries()
    return -sp.atan(g13 / (alpha_x * (g33 - 1)))


def axle_bearing_from_entries() -> sp.Expr:
    """-atan(x_hat / z_hat) of the axle's offsets: the target's bearing from the axle, which
    the heading steers (it needs n_z / d: the camera offset is metric)."""
    x_hat, z_hat = axle_offsets()
    return -sp.atan(x_hat / z_hat)


def speed_cap(distance: sp.Expr) -> sp.Expr:
    """v_cap = (v_max^-2 + ((1 + kappa) / (omega_f rho))^2)^(-1/2)."""
    return 1 / sp.sqrt(v_max**-2 + ((1 + kappa) / (omega_f * distance)) ** 2)


@cache
def home_law(model: KinematicModel = RIGID) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(v, omega, phi_d) of the home phase: phi_t measured, its rate from (x_hat, z_hat)
    (``model``'s offsets: for OFFSET, phi_t is the axle's bearing)."""
    x_hat, z_hat = measured_offsets(model)
    reference = home_reference(phi_t)
    cap = speed_cap(sp.sqrt(x**2 + z**2))
    speed = -cap * sp.tanh(k_z * z / cap) * speed_scale(phi - reference)
    bearing_rate = sp.simplify(model.rate(target_bearing()))
    reference_rate = sp.diff(reference, phi_t) * bearing_rate.subs(v, speed)
    turn = heading_rate(reference, reference_rate)
    measured = {x: x_hat, z: z_hat}
    return tuple(e.subs(measured) for e in (speed, turn, reference))  # type: ignore[return-value]


def bearing_rate_claimed() -> sp.Expr:
    """phi_t' = v q / rho^2 with q = x cos phi + z sin phi, as the module docstring states."""
    return v * (x * sp.cos(phi) + z * sp.sin(phi)) / (x**2 + z**2)


@cache
def final_law(model: KinematicModel = RIGID) -> tuple[sp.Expr, sp.Expr]:
    """(v, omega) of the final phase: eq. (9) of ``model`` with nu = -k (y - y_target)."""
    det_l, v_scaled, omega_scaled = lin.control_law_parts(model)
    auxiliary = {nu13: -k_13 * h13, nu33: -k_33 * (h33 - 1)}
    return tuple(sp.simplify(p.subs(auxiliary) / det_l) for p in (v_scaled, omega_scaled))  # type: ignore[return-value]


@cache
def align_law(model: KinematicModel = RIGID) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(v, omega, phi_d) of the align phase: the line pursuit (``derivation.line_pursuit``) at
    the approach speed, turning at omega = v curvature.  ``model``'s offsets steer, and the
    scene's bearing is taken from them too: with a camera off the axle the law steers the
    axle exactly as it steers a camera on it."""
    x_a, z_a = measured_offsets(model)
    speed = line_pursuit.approach_speed()
    turn = speed * line_pursuit.curvature_command((x_hat, z_hat))
    measured = {x_hat: x_a, z_hat: z_a}
    expressions = (speed, turn, line_pursuit.heading_reference((x_hat, z_hat)))
    return tuple(e.subs(measured) for e in expressions)  # type: ignore[return-value]


@cache
def align_arc_length_dynamics() -> sp.Matrix:
    """A of the align phase's (x, psi) per metre driven near the axis: the unicycle under
    v = direction |v| and omega = v curvature (``line_pursuit.arc_length_matrix``)."""
    speed = sp.Symbol("speed", positive=True)  # |v|
    turn = line_pursuit.curvature_at_pose((x_hat, z_hat))
    moving = {v: direction * speed, omega: direction * speed * turn}
    x_dot, _, phi_dot = (rate.subs(moving) / speed for rate in RIGID.state_derivative)
    return line_pursuit.arc_length_matrix(x_dot, phi_dot)


def align_heading_gain() -> sp.Expr:
    """k_psi that makes the align phase critically damped per metre: the double root of
    det(s I - A) = s^2 + k_psi s + k_psi k_e, i.e. k_psi^2 = 4 k_psi k_e, so k_psi = 4 k_e."""
    s = sp.Symbol("s")
    A = align_arc_length_dynamics()
    a2, a1, a0 = sp.Poly((s * sp.eye(2) - A).det(), s).all_coeffs()
    (gain,) = [g for g in sp.solve(a1**2 - 4 * a2 * a0, k_psi) if g != 0]
    return gain


def align_lyapunov_function() -> sp.Expr:
    """V_align = xi^T P xi, xi = (x, direction phi), A^T P + P A = -I for the align phase."""
    return line_pursuit.lyapunov_function(line_pursuit.lyapunov_matrix(align_arc_length_dynamics()))


def lyapunov_functions() -> dict[str, sp.Expr]:
    """Each phase's V as a function of the pose (references at the true pose)."""
    h13_of_pose, h33_of_pose = lin.model_outputs(RIGID)
    return {
        "cross": (phi - cross_reference(x)) ** 2 / 2,
        "home": (phi - home_reference(target_bearing())) ** 2 / 2 + z**2 / 2,
        "final": ((h13_of_pose / alpha_x) ** 2 + (h33_of_pose - 1) ** 2) / 2,
        "align": align_lyapunov_function(),
    }


@cache
def lyapunov_rates() -> dict[str, sp.Expr]:
    """dV/dt of each phase's V along the rigid model, for any (v, omega)."""
    return {name: RIGID.rate(V) for name, V in lyapunov_functions().items()}


def final_lyapunov_rate_claimed() -> sp.Expr:
    """V_final' = -k_13 (h13 / alpha_x)^2 - k_33 (h33 - 1)^2 under the final law."""
    return -k_13 * (h13 / alpha_x) ** 2 - k_33 * (h33 - 1) ** 2


PHASE_ARGUMENTS = {
    "cross": (h13, h33, phi, alpha_x, n_z, d, v_max, ell, phi_max, omega_c, k_h),
    "home": (
        h13,
        h33,
        phi,
        phi_t,
        alpha_x,
        n_z,
        d,
        v_max,
        omega_f,
        omega_c,
        k_h,
        k_z,
        kappa,
        phi_lim,
    ),
    "final": (h13, h33, alpha_x, n_z, d, k_13, k_33),
    "align": (
        h13,
        h33,
        phi,
        alpha_x,
        n_z,
        d,
        direction,
        v_max,
        k_z,
        k_e,
        k_psi,
        phi_lim,
        view_margin,
        curvature_max,
    ),
}
OFFSET_PHASE_ARGUMENTS = {  # the same with the camera offset after the plane
    phase: (*arguments[: arguments.index(d) + 1], l_x, l_z, *arguments[arguments.index(d) + 1 :])
    for phase, arguments in PHASE_ARGUMENTS.items()
}
LYAPUNOV_ARGUMENTS = {
    "cross": (x, z, phi, v, omega, ell, phi_max),
    "home": (x, z, phi, v, omega, kappa, phi_lim),
    "final": (x, z, phi, v, omega, alpha_x, n_z, d),
    "align": (x, z, phi, v, omega, direction, k_e, k_psi),
}


def emitted_functions() -> list[tuple[str, str, tuple[sp.Symbol, ...], tuple]]:
    """(name, summary, arguments, named outputs) of each function emitted to Python and C."""
    g13, g33 = derotated_entries()
    x_hat, z_hat = offsets_from_entries()
    functions: list[tuple[str, str, tuple[sp.Symbol, ...], tuple]] = [
        (
            "derotated_entries",
            "(g13, g33): entries of G = K R(phi)^T K^-1 H, alpha_x (n_z/d) x and 1 + (n_z/d) z.",
            (h13, h33, phi, alpha_x),
            (("g13", g13), ("g33", g33)),
        ),
        (
            "offsets_from_entries",
            "(x_hat, z_hat): the lateral and depth offsets read from G with the assumed n_z / d.",
            (h13, h33, phi, alpha_x, n_z, d),
            (("x_hat", x_hat), ("z_hat", z_hat)),
        ),
        (
            "bearing_from_entries",
            "phi_t_hat = -atan(g13 / (alpha_x (g33 - 1))): the target's bearing from H alone.",
            (h13, h33, phi, alpha_x),
            (("phi_t_hat", bearing_from_entries()),),
        ),
        (
            "extended_align_heading_gain",
            "k_psi of the align phase that makes it critically damped per metre driven.",
            (k_e,),
            (("k_psi", align_heading_gain()),),
        ),
    ]
    functions += _phase_functions(RIGID)
    functions += _offset_functions()
    rates = lyapunov_rates()
    functions += [
        (
            f"extended_lyapunov_{phase}",
            f"V of the {phase} phase at the pose and its rate along the rigid model under "
            "(v, omega).",
            LYAPUNOV_ARGUMENTS[phase],
            (("V", V), ("V_dot", rates[phase])),
        )
        for phase, V in lyapunov_functions().items()
    ]
    return functions


def _phase_functions(model: KinematicModel) -> list[tuple[str, str, tuple[sp.Symbol, ...], tuple]]:
    """The four phases' laws on ``model``: ``extended_<phase>`` for RIGID, and
    ``extended_<phase>_offset`` (the camera offset among the arguments) for OFFSET."""
    aware = bool(model.parameters)
    suffix, arguments = ("_offset", OFFSET_PHASE_ARGUMENTS) if aware else ("", PHASE_ARGUMENTS)
    where = " for a camera at (l_x, l_z) off the axle" if aware else ""
    of_model = " of the offset model" if aware else ""
    laws = {"cross": cross_law(model), "home": home_law(model), "align": align_law(model)}
    functions: list[tuple[str, str, tuple[sp.Symbol, ...], tuple]] = [
        (
            f"extended_{phase}{suffix}",
            f"(v, omega, phi_d) of the extended controller's {phase} phase{where}.",
            arguments[phase],
            tuple(zip(("v", "omega", "phi_d"), laws[phase], strict=True)),
        )
        for phase in ("cross", "home", "align")
    ]
    functions.append(
        (
            f"extended_final{suffix}",
            f"(v, omega) of the extended controller's final phase{where}: eq. (9){of_model}, "
            "nu = -k (y - y*).",
            arguments["final"],
            tuple(zip(("v", "omega"), final_law(model), strict=True)),
        )
    )
    return functions


def _offset_functions() -> list[tuple[str, str, tuple[sp.Symbol, ...], tuple]]:
    """The offset-aware variant's functions: the axle's bearing and the four phases' laws on
    the OFFSET model (the axle's offsets and bearing, eq. 9 of OFFSET)."""
    return [
        (
            "axle_bearing_from_entries",
            "-atan(x_hat / z_hat) of the axle's offsets: the target's bearing from the axle.",
            (h13, h33, phi, alpha_x, n_z, d, l_x, l_z),
            (("phi_t_hat", axle_bearing_from_entries()),),
        ),
        *_phase_functions(OFFSET),
    ]

"""The baselines' expressions: a pose regulator in polar coordinates and an epipole steering.

Both are derived here for the rigid model (x' = -v sin phi, z' = v cos phi, phi' = omega;
the target at the origin with heading 0) and emitted like the paper's law
(``homovis/generated/baselines.py`` and the C library).

**Polar coordinates** (Aicardi, Casalino, Bicchi, Balestrino, IEEE Robotics & Automation
Magazine 2(1), 1995).  rho = sqrt(x^2 + z^2) is the distance to the target, psi =
atan2(x, -z) the direction of the target seen from the robot in the target frame (0 when the
robot is on the target's optical axis behind it, i.e. when driving forward along the axis
reaches the target with heading 0), and alpha = psi - phi (wrapped) the target's bearing
relative to the heading.  Along the unicycle,

    rho' = -v cos(alpha),   alpha' = -omega + v sin(alpha) / rho,   psi' = v sin(alpha) / rho.

The regulator v = k_rho rho cos(alpha), omega = k_alpha alpha + k_rho (sin(alpha) cos(alpha)
/ alpha)(alpha + h psi) makes V = (rho^2 + alpha^2 + h psi^2) / 2 decrease:
V' = -k_rho rho^2 cos(alpha)^2 - k_alpha alpha^2 <= 0.  The identity holds for any k_rho > 0
at each instant, so k_rho may vary in time (the runtime takes k_rho = min(k_rho, v_max / rho)
to bound |v| by v_max without losing V' <= 0).  With V' = 0 only at alpha = 0, rho cos
alpha = 0, LaSalle's argument in the paper gives convergence to rho = alpha = psi = 0.

**Epipole angles** a = arctan(e_x / alpha_x) (``homovis.core.angles``): the target epipole e_t = K c
gives a_t = arctan(x / z) = -phi_t; the current epipole e_c = -K R c gives a_c =
arctan((x cos phi + z sin phi) / (z cos phi - x sin phi)) = phi + a_t (mod pi).  Along the
unicycle a_t' = -v q / rho^2 and a_c' = omega + a_t', with q = x cos phi + z sin phi,
|q| <= rho.

The epipole steering regulates s = a_c + lambda a_t with omega = -k_s s.  Then
V_s = s^2 / 2 has V_s' = -k_s s^2 - (1 + lambda) s v q / rho^2, negative wherever
|s| > (1 + lambda) |v| / (k_s rho): s is ultimately bounded, not zeroed (the distance rho is
what an epipole-only scheme does not know; Mariottini et al. approximate the same term).  With
s near 0, a_c = -lambda a_t turns the robot across the target's axis and a_t decays.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivation.kinematics import RIGID
from derivation.symbols import (
    a_c,
    a_t,
    alpha,
    h33,
    h_psi,
    k_alpha,
    k_c,
    k_phi,
    k_rho,
    k_s,
    k_v,
    lambda_t,
    omega,
    phi,
    psi,
    rho,
    v,
    x,
    z,
)


def polar_coordinates() -> dict[sp.Symbol, sp.Expr]:
    """{rho, alpha, psi} as functions of the pose (x, z, phi); alpha wrapped to (-pi, pi]."""
    bearing = sp.atan2(x, -z)
    return {
        rho: sp.sqrt(x**2 + z**2),
        psi: bearing,
        alpha: sp.atan2(sp.sin(bearing - phi), sp.cos(bearing - phi)),
    }


@cache
def polar_kinematics() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(rho', alpha', psi') derived from the pose's rates (functions of x, z, phi, v, omega)."""
    coordinates = polar_coordinates()
    return tuple(RIGID.rate(coordinates[s]) for s in (rho, alpha, psi))  # type: ignore[return-value]


def polar_kinematics_textbook() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(rho', alpha', psi') in the polar coordinates, as Aicardi et al. write them."""
    return (-v * sp.cos(alpha), -omega + v * sp.sin(alpha) / rho, v * sp.sin(alpha) / rho)


def in_pose(expression: sp.Expr) -> sp.Expr:
    """A function of (rho, alpha, psi) written in the pose; alpha may be psi - phi unwrapped
    wherever it appears only inside sin and cos."""
    coordinates = polar_coordinates()
    unwrapped = {**coordinates, alpha: coordinates[psi] - phi}
    return expression.subs(unwrapped)


def aicardi_law() -> tuple[sp.Expr, sp.Expr]:
    """(v, omega) of the polar-coordinate regulator."""
    linear = k_rho * rho * sp.cos(alpha)
    angular = k_alpha * alpha + k_rho * sp.sin(alpha) * sp.cos(alpha) / alpha * (
        alpha + h_psi * psi
    )
    return linear, angular


def aicardi_lyapunov() -> sp.Expr:
    """V = (rho^2 + alpha^2 + h psi^2) / 2."""
    return (rho**2 + alpha**2 + h_psi * psi**2) / 2


@cache
def aicardi_lyapunov_rate() -> sp.Expr:
    """V' along the polar kinematics under the regulator, simplified."""
    linear, angular = aicardi_law()
    rates = [r.subs({v: linear, omega: angular}) for r in polar_kinematics_textbook()]
    V = aicardi_lyapunov()
    raw = sum(
        (sp.diff(V, s) * r for s, r in zip((rho, alpha, psi), rates, strict=True)), sp.Integer(0)
    )
    return sp.simplify(sp.expand(raw))


def aicardi_lyapunov_rate_claimed() -> sp.Expr:
    """The rate Aicardi et al. state: -k_rho rho^2 cos(alpha)^2 - k_alpha alpha^2."""
    return -k_rho * rho**2 * sp.cos(alpha) ** 2 - k_alpha * alpha**2


def epipole_angles() -> tuple[sp.Expr, sp.Expr]:
    """(a_c, a_t) as functions of the pose: the epipoles -K R c and K c, arctan(e_x / e_z)."""
    lateral = x * sp.cos(phi) + z * sp.sin(phi)
    depth = z * sp.cos(phi) - x * sp.sin(phi)
    return sp.atan(lateral / depth), sp.atan(x / z)


def epipole_rates() -> tuple[sp.Expr, sp.Expr]:
    """(a_c', a_t') derived from the pose's rates."""
    return tuple(RIGID.rate(angle) for angle in epipole_angles())  # type: ignore[return-value]


def epipole_rates_claimed() -> tuple[sp.Expr, sp.Expr]:
    """(a_c', a_t') as the module docstring states them: omega - v q / rho^2, -v q / rho^2."""
    target_rate = -v * (x * sp.cos(phi) + z * sp.sin(phi)) / (x**2 + z**2)
    return omega + target_rate, target_rate


def steering_output() -> sp.Expr:
    """s = a_c + lambda a_t, the epipole steering's output."""
    return a_c + lambda_t * a_t


def epipolar_laws() -> dict[str, tuple[sp.Expr, sp.Expr]]:
    """(v, omega) of the epipolar scheme's three phases (``homovis.controllers.epipolar``)."""
    return {
        "turn": (sp.Integer(0), -k_c * a_c),
        "drive": (k_v * (h33 - 1), -k_s * steering_output()),
        "rotate": (sp.Integer(0), -k_phi * phi),
    }


@cache
def steering_lyapunov_rate() -> sp.Expr:
    """V_s' of V_s = s^2 / 2 along the rigid model with omega = -k_s s (functions of the pose)."""
    current, target = epipole_angles()
    s = steering_output().subs({a_c: current, a_t: target})
    rate = RIGID.rate(s**2 / 2).subs(omega, -k_s * s)
    return rate


def steering_lyapunov_rate_claimed() -> sp.Expr:
    """V_s' = -k_s s^2 - (1 + lambda) s v q / rho^2, as the module docstring states."""
    current, target = epipole_angles()
    s = steering_output().subs({a_c: current, a_t: target})
    q = x * sp.cos(phi) + z * sp.sin(phi)
    return -k_s * s**2 - (1 + lambda_t) * s * v * q / (x**2 + z**2)


def emitted_functions() -> list[tuple[str, str, tuple[sp.Symbol, ...], tuple]]:
    """(name, summary, arguments, named outputs) of each function emitted to Python and C."""
    polar = polar_coordinates()
    gains = (rho, alpha, psi, k_rho, k_alpha, h_psi)
    laws = epipolar_laws()
    phases = {
        "turn": ((a_c, k_c), "phase 1: turn in place until the current epipole is centred."),
        "drive": (
            (a_c, a_t, h33, k_s, lambda_t, k_v),
            "phase 2: speed from the feature error h33 - 1, steering on s = a_c + lambda a_t.",
        ),
        "rotate": ((phi, k_phi), "phase 3: rotate in place to the final heading."),
    }
    functions = [
        (
            "polar_coordinates",
            "(rho, alpha, psi) of the pose (Aicardi et al. 1995), alpha wrapped to (-pi, pi].",
            (x, z, phi),
            tuple((s.name, polar[s]) for s in (rho, alpha, psi)),
        ),
        (
            "aicardi_law",
            "(v, omega) of the polar-coordinate regulator (0/0 at alpha = 0 exactly, where "
            "sin(alpha) / alpha -> 1).",
            gains,
            tuple(zip(("v", "omega"), aicardi_law(), strict=True)),
        ),
        (
            "aicardi_lyapunov",
            "V = (rho^2 + alpha^2 + h psi^2) / 2 and its rate along the regulated loop.",
            gains,
            (("V", aicardi_lyapunov()), ("V_dot", aicardi_lyapunov_rate())),
        ),
        (
            "epipole_angles",
            "(a_c, a_t): arctan(e_x / alpha_x) of the current and target epipoles.",
            (x, z, phi),
            tuple(zip(("a_c", "a_t"), epipole_angles(), strict=True)),
        ),
    ]
    functions += [
        (
            f"epipolar_{phase}",
            f"(v, omega) of the epipolar scheme's {summary}",
            arguments,
            tuple(zip(("v", "omega"), laws[phase], strict=True)),
        )
        for phase, (arguments, summary) in phases.items()
    ]
    return functions

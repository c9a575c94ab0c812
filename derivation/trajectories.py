"""Section IV-C, the desired trajectories of h13 and h33, and Section IV-D's references z_d, phi_d.

The trajectories are written once, as printed, per phase:

* phase 1 (0 <= t <= T1): h13_d from h13(0) to g_t = alpha_x sin(k_t phi_t) with a
  parabola of zero slope at T1; h33_d from h33(0) to (1 + h33(0)) / 2;
* phase 2 (T1 < t <= T2): h13_d = h13(T1) phi_t(t) / phi_t(T1); h33_d to 1 with zero
  slope at T2;
* phase 3 (t > T2): h13_d = 0, h33_d = 1;
* ``phase_2_fallback``: phase 2 when phi_t(T1) is nearly 0 (the ratio is ill-conditioned).

Their time derivatives are split into the explicit part (d/dt at fixed phi_t and
g_t) and the sensitivity to phi_t (or g_t): phi_t(t) changes as the robot moves
and no image gives its rate, so the runtime decides how to use it (docs/design-notes.md §3).

The paper's Lyapunov function (12) needs z_d and phi_d for t <= T1, which it does
not define.  ``lyapunov_references`` defines them as the pose, on the robot's
current line to the target (x = -z tan phi_t), at which eq. (3) takes the desired
values (h13_d, h33_d): solving eq. (3) there gives, with a = h13_d / alpha_x,
b = h33_d and psi = phi - phi_t, ``a cos psi - b sin psi = sin phi_t``, hence
``psi = acos(sin phi_t / sqrt(a^2 + b^2)) - atan2(b, a)`` (the branch through
psi = -phi_t at H = I) and ``z = cos phi_t (b - cos phi) / (cos psi n_z / d)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derivation.symbols import (
    T1,
    T2,
    alpha_x,
    d,
    g_t,
    h13_0,
    h13_d,
    h13_T1,
    h33_0,
    h33_d,
    k_t,
    n_z,
    phi_t,
    phi_t_T1,
    t,
)


@dataclass(frozen=True)
class Phase:
    """Desired (h13, h33) over one phase, as functions of t and the captured values."""

    h13: sp.Expr
    h33: sp.Expr

    @property
    def h13_dt(self) -> sp.Expr:
        return sp.diff(self.h13, t)

    @property
    def h33_dt(self) -> sp.Expr:
        return sp.diff(self.h33, t)


def path_gain() -> sp.Expr:
    """g_t = alpha_x sin(k_t phi_t), the phase-1 goal of h13 (Section IV-C)."""
    return alpha_x * sp.sin(k_t * phi_t)


def phase_1() -> Phase:
    tau = t / T1
    return Phase(
        h13=(h13_0 - g_t) * (tau**2 - 2 * tau + 1) + g_t,
        h33=((1 - h33_0) / 2) * (tau**2 + 1) + (3 * h33_0 - 1) / 2,
    )


def phase_2() -> Phase:
    tau = (t - T1) / (T2 - T1)
    return Phase(
        h13=h13_T1 * phi_t / phi_t_T1,
        h33=((h33_0 - 1) / 2) * (tau**2 - 2 * tau + 1) + 1,
    )


def phase_2_fallback() -> Phase:
    """Phase 2 when |phi_t(T1)| is too small for h13(T1) phi_t / phi_t(T1): h13_d decays from
    h13(T1) to 0 with the zero-slope parabola of h33_d (the project's choice, not the paper's)."""
    tau = (t - T1) / (T2 - T1)
    return Phase(h13=h13_T1 * (tau - 1) ** 2, h33=phase_2().h33)


def phase_3() -> Phase:
    return Phase(h13=sp.Integer(0), h33=sp.Integer(1))


def lyapunov_references() -> tuple[sp.Expr, sp.Expr]:
    """(z_d, phi_d): the pose on the line x = -z tan(phi_t) where eq. (3) gives (h13_d, h33_d)."""
    a, b = h13_d / alpha_x, h33_d
    psi = sp.acos(sp.sin(phi_t) / sp.sqrt(a**2 + b**2)) - sp.atan2(b, a)
    phi_ref = psi + phi_t
    z_ref = sp.cos(phi_t) * (b - sp.cos(phi_ref)) / (sp.cos(psi) * n_z / d)
    return z_ref, phi_ref

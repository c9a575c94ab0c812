"""Section IV-D, the Lyapunov candidate (12) and its derivative (13) along a model."""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivation.kinematics import KinematicModel
from derivation.symbols import phi, phi_d, phi_d_dot, z, z_d, z_d_dot


def lyapunov_function() -> sp.Expr:
    """V = (z - z_d)^2 / 2 + (phi - phi_d)^2 / 2, eq. (12)."""
    return (z - z_d) ** 2 / 2 + (phi - phi_d) ** 2 / 2


@cache
def lyapunov_rate(model: KinematicModel) -> sp.Expr:
    """dV/dt along the model, with the references allowed to move (z_d', phi_d').

    Eq. (13) is the special case z_d' = phi_d' = 0.
    """
    V = lyapunov_function()
    _, z_rate, phi_rate = model.state_derivative
    rate = (
        sp.diff(V, z) * z_rate
        + sp.diff(V, phi) * phi_rate
        + sp.diff(V, z_d) * z_d_dot
        + sp.diff(V, phi_d) * phi_d_dot
    )
    return rate

"""The paper's equations exactly as printed, kept as data.

Nothing here is derived: these are transcriptions, so that the tests can
compare each derived expression with what the paper prints, and record where
they disagree.  Equation numbers are the paper's.
"""

from __future__ import annotations

import sympy as sp

from derivation.symbols import (
    alpha_x,
    alpha_y,
    d,
    h13,
    h33,
    n_x,
    n_y,
    n_z,
    omega,
    phi,
    phi_d,
    phi_t,
    v,
    x,
    z,
    z_d,
)

_s, _c = sp.sin(phi), sp.cos(phi)
_A = x * _c + z * _s  # the combination (x cos phi + z sin phi) of eqs. (3), (7)
_B = -x * _s + z * _c  # the combination (-x sin phi + z cos phi)

EQ3_ENTRIES: dict[str, sp.Expr] = {
    "h11": _c + _A * n_x / d,
    "h12": alpha_x / alpha_y * _A * n_y / d,
    "h13": alpha_x * (_s + _A * n_z / d),
    "h21": sp.Integer(0),
    "h22": sp.Integer(1),
    "h23": sp.Integer(0),
    "h31": (-_s + (-x * _s + z * _c) * n_x / d) / alpha_x,
    "h32": _B * n_y / (alpha_y * d),
    "h33": _c + _B * n_z / d,
}

EQ4_STATE_DERIVATIVE = (v * _s, v * _c, omega)

EQ6_OUTPUT_RATES = (
    2 * alpha_x * _s * _c * n_z / d * v + alpha_x * h33 * omega,
    (_c**2 - _s**2) * n_z / d * v - h13 / alpha_x * omega,
)

# Identities (7): left side -> printed right side.
EQ7_IDENTITIES = (
    (_A, (h13 / alpha_x - _s) * d / n_z),
    (_B, (h33 - _c) * d / n_z),
)

EQ8_DECOUPLING = sp.Matrix(
    [
        [alpha_x * sp.sin(2 * phi) * n_z / d, alpha_x * h33],
        [sp.cos(2 * phi) * n_z / d, -h13 / alpha_x],
    ]
)

_EQ9_DENOMINATOR = sp.sin(2 * phi) * h13 + alpha_x * h33 * sp.cos(2 * phi)
EQ9_CONTROL_MATRIX = (
    sp.Matrix(
        [
            [h13 / alpha_x * d / n_z, alpha_x * h33 * d / n_z],
            [sp.cos(2 * phi), -alpha_x * sp.sin(2 * phi)],
        ]
    )
    / _EQ9_DENOMINATOR
)

DET_L = -sp.sin(2 * phi) * h13 * n_z / d - alpha_x * sp.cos(2 * phi) * h33 * n_z / d
# det L "as a function of x, z and phi", printed up to the factor -alpha_x n_z / d.
DET_L_POSE = _c + (x * _s + z * _c) * n_z / d
EQ11_CONDITION = sp.cos(phi) * sp.cos(phi_t) + sp.cos(phi + phi_t) * z * n_z / d

EQ12_LYAPUNOV = (z - z_d) ** 2 / 2 + (phi - phi_d) ** 2 / 2
EQ13_LYAPUNOV_RATE = (z - z_d) * v * _c + (phi - phi_d) * omega

# Section IV-D: h13, h33 "knowing that x = -z tan(phi_t)".
STABILITY_H13 = alpha_x / sp.cos(phi_t) * (_s * sp.cos(phi_t) + z * sp.sin(phi - phi_t) * n_z / d)
STABILITY_H33 = (_c * sp.cos(phi_t) + z * sp.cos(phi + phi_t) * n_z / d) / sp.cos(phi_t)

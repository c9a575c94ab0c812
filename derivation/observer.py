"""An extended Kalman filter on the measurements, derived from the same model as the laws.

**State.**  s = (x_s, z_s, phi, c_s): the offsets scaled by the plane's inverse depth,
x_s = (n_z / d) x and z_s = (n_z / d) z (the de-rotated entries of ``derivation/extended.py``
are g13 = alpha_x x_s and g33 = 1 + z_s), the heading, and c_s = n_z / d itself, the one scene
constant the laws assume, as a state with no dynamics (a wrong assumption is corrected by
the filter when the robot moves: the measured motion of x_s, z_s is c_s times the commanded
one).

**Prediction** over one control period with (v, omega) held (the rigid model, camera on the
axle: x' = -v sin phi, z' = v cos phi, phi' = omega).  The exact solution is an arc: the pose
moves by the chord c = v dt sinc(omega dt / 2) along the mid-period heading phi + omega dt / 2
(``homovis.model.world``), so

    x_s+ = x_s - c_s c sin(phi + omega dt / 2),  z_s+ = z_s + c_s c cos(phi + omega dt / 2),
    phi+ = phi + omega dt,                         c_s+ = c_s.

The chord and the turn omega dt are arguments: the runtime evaluates sinc, so the emitted
expressions have no removable singularity at omega = 0.  F = d s+ / d s is derived below.

**Measurement** y = (h13, h33, phi, phi_t) from the state, eq. (3) in scaled form

    h13 = alpha_x (x_s cos phi + (1 + z_s) sin phi),  h33 = (1 + z_s) cos phi - x_s sin phi,

phi measured directly and phi_t = -atan(x_s / z_s) (the scale cancels); checked against
``perception.controlled_outputs`` and the target bearing in ``checks()``.  M = d y / d s is
derived below.  The filter itself (covariances, gating) is the runtime's
(``homovis.sim.observer``); only the model and its Jacobians are symbolic.
"""

from __future__ import annotations

import sympy as sp

from derivation.perception import controlled_outputs
from derivation.symbols import alpha_x, c_s, chord, d, n_z, phi, turn, x, x_s, z, z_s

STATE = (x_s, z_s, phi, c_s)
STATE_NAMES = ("x_s", "z_s", "phi", "c_s")
MEASUREMENT_NAMES = ("h13", "h33", "phi", "phi_t")


def predicted_state() -> sp.Matrix:
    """s+ of one period (module docstring)."""
    heading = phi + turn / 2
    return sp.Matrix(
        [x_s - c_s * chord * sp.sin(heading), z_s + c_s * chord * sp.cos(heading), phi + turn, c_s]
    )


def measured_outputs() -> sp.Matrix:
    """y(s) = (h13, h33, phi, phi_t) (module docstring)."""
    return sp.Matrix(
        [
            alpha_x * (x_s * sp.cos(phi) + (1 + z_s) * sp.sin(phi)),
            (1 + z_s) * sp.cos(phi) - x_s * sp.sin(phi),
            phi,
            -sp.atan(x_s / z_s),
        ]
    )


def checks() -> dict[str, sp.Expr]:
    """Residuals that must simplify to 0: y(s) against eq. (3) and phi_t = -atan(x / z) with
    x_s = (n_z / d) x, z_s = (n_z / d) z; the prediction against the rigid model's rates."""
    scaled = {x_s: n_z * x / d, z_s: n_z * z / d, c_s: n_z / d}
    y = measured_outputs().subs(scaled)
    h13_pose, h33_pose = controlled_outputs()
    dt = sp.Symbol("dt", positive=True)
    v, omega = sp.symbols("v omega", real=True)
    step = predicted_state().subs({chord: v * dt, turn: omega * dt})  # first order in dt
    rates = (sp.diff(step, dt).subs(dt, 0)).subs(scaled)
    return {
        "h13": y[0] - h13_pose,
        "h33": y[1] - h33_pose,
        "phi_t": sp.tan(y[3]) - sp.tan(-sp.atan(x / z)),
        "x_s rate": rates[0] - (n_z / d) * (-v * sp.sin(phi)),
        "z_s rate": rates[1] - (n_z / d) * (v * sp.cos(phi)),
        "phi rate": rates[2] - omega,
    }


def _entries(name: str, matrix: sp.Matrix) -> tuple[tuple[str, sp.Expr], ...]:
    return tuple(
        (f"{name}_{row}{column}", matrix[row, column])
        for row in range(matrix.rows)
        for column in range(matrix.cols)
    )


def emitted_functions() -> list[tuple[str, str, tuple[sp.Symbol, ...], tuple]]:
    """(name, summary, arguments, named outputs) of each function emitted to Python and C."""
    s_next = predicted_state()
    y = measured_outputs()
    state = sp.Matrix(STATE)
    return [
        (
            "observer_prediction",
            "The state after one period and its Jacobian F (row-major F_ij = d s+_i / d s_j).",
            (x_s, z_s, phi, c_s, chord, turn),
            tuple(zip(("x_s_next", "z_s_next", "phi_next", "c_s_next"), s_next, strict=True))
            + _entries("F", s_next.jacobian(state)),
        ),
        (
            "observer_measurement",
            "(h13, h33, phi, phi_t) of the state and the Jacobian M (M_ij = d y_i / d s_j).",
            (x_s, z_s, phi, alpha_x),
            tuple(zip(("h13", "h33", "phi_m", "phi_t"), y, strict=True))
            + _entries("M", y.jacobian(state)),
        ),
    ]

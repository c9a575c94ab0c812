"""Eq. (6) against finite differences of the generated h13, h33 along simulated motion."""

from __future__ import annotations

import numpy as np
import pytest

from homovis import generated
from homovis.generated.homography import controlled_outputs

ALPHA_X, N_Z, D = 600.0, -0.69, 15.0


def _motion(model, state, v, omega, dt, steps):
    """Integrate the model's own state derivative with classical RK4 (small steps)."""
    path = [np.asarray(state, float)]
    for _ in range(steps):
        s = path[-1]

        def f(q):
            return np.array(model.state_derivative(q[2], v(q), omega(q)))

        k1 = f(s)
        k2 = f(s + dt / 2 * k1)
        k3 = f(s + dt / 2 * k2)
        k4 = f(s + dt * k3)
        path.append(s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    return np.array(path)


@pytest.mark.parametrize("model_name", ["printed", "rigid"])
def test_output_rates_match_central_differences(model_name):
    model = generated.MODELS[model_name]
    dt = 1e-3

    def v(q):
        return 0.4 + 0.1 * np.sin(q[2])

    def omega(q):
        return -0.05 + 0.02 * q[0]

    path = _motion(model, (-5.0, -15.0, np.deg2rad(5.0)), v, omega, dt, 4000)
    h13, h33 = controlled_outputs(path[:, 0], path[:, 1], path[:, 2], ALPHA_X, N_Z, D)
    numeric = np.stack([(h13[2:] - h13[:-2]) / (2 * dt), (h33[2:] - h33[:-2]) / (2 * dt)], axis=1)
    inner = path[1:-1]
    inputs = np.array([(v(q), omega(q)) for q in inner])
    analytic = np.stack(
        model.output_rates(
            inner[:, 0], inner[:, 1], inner[:, 2], inputs[:, 0], inputs[:, 1], ALPHA_X, N_Z, D
        ),
        axis=1,
    )
    scale = np.abs(analytic).max(axis=0)
    assert np.max(np.abs(numeric - analytic) / scale) < 1e-6


def test_printed_rates_fail_along_rigid_motion():
    """Eq. (6) as printed does not describe a camera moving along its optical axis."""
    dt = 1e-3
    path = _motion(generated.rigid, (-5.0, -15.0, 0.3), lambda q: 0.5, lambda q: 0.0, dt, 200)
    h13, _ = controlled_outputs(path[:, 0], path[:, 1], path[:, 2], ALPHA_X, N_Z, D)
    measured = (h13[2:] - h13[:-2]) / (2 * dt)
    inner = path[1:-1]
    printed_prediction = generated.printed.output_rates(
        inner[:, 0], inner[:, 1], inner[:, 2], 0.5, 0.0, ALPHA_X, N_Z, D
    )[0]
    # With omega = 0 the rigid h13 is constant, while eq. (6) predicts a drift.
    assert np.max(np.abs(measured)) < 1e-8
    assert np.min(np.abs(printed_prediction)) > 1.0

"""Sampled-data design: python-control vs closed form, linear vs nonlinear, nlsys vs CasADi."""

from __future__ import annotations

import numpy as np
import pytest

from homovis.controllers.paper_law import Controller
from homovis.controllers.sampled_design import (
    closed_form_bound,
    design_gains,
    gain_for_time_constant,
    largest_stable_gain,
    spectral_radius,
    stability_map,
)
from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.casadi_loop import integrate
from homovis.sim.nlsys_loop import phase_by_input_output_response
from homovis.sim.simulation import SimulationSettings, simulate


@pytest.mark.parametrize("period", [1 / 30, 1 / 15, 0.1, 0.2])
@pytest.mark.parametrize("latency", [0, 1, 2, 3, 4])
def test_python_control_bound_equals_the_closed_form(period, latency):
    assert largest_stable_gain(period, latency) == pytest.approx(
        closed_form_bound(period, latency), rel=1e-8
    )


def test_the_stability_map_has_the_documented_entries():
    rows = {(r["frame_rate_hz"], r["latency_frames"]): r for r in stability_map()}
    assert rows[10.0, 0]["largest_stable_gain_per_s"] == pytest.approx(20.0)
    assert rows[30.0, 1]["largest_stable_gain_per_s"] == pytest.approx(30.0)
    assert rows[10.0, 2]["largest_stable_gain_per_s"] == pytest.approx(20 * np.sin(np.pi / 10))


PERIOD, LATENCY = 0.1, 2


@pytest.mark.parametrize("gain_name", ["k13", "k33"])
def test_linear_prediction_matches_the_nonlinear_loop_on_both_sides_of_the_bound(gain_name):
    bound = largest_stable_gain(PERIOD, LATENCY)
    errors = {}
    for factor in (0.8, 1.2):
        gain = factor * bound
        controller = Controller(law="rederived", **{gain_name: gain})
        result = simulate(
            np.asarray(FIG4_START),
            SimulationSettings(
                controller=controller,
                measurement="exact",
                latency_frames=LATENCY,
                period_s=PERIOD,
                duration_s=30.0,
            ),
        )
        error = np.abs(
            result.h13 - result.h13_d if gain_name == "k13" else result.h33 - result.h33_d
        )[:, 0]
        errors[factor] = (error[50], error[250], spectral_radius(gain, PERIOD, LATENCY))
    early, late, radius = errors[0.8]
    assert radius < 1 and late <= 2 * early + 1e-9  # stable: the error does not grow
    early, late, radius = errors[1.2]
    assert radius > 1 and late > 100 * early  # unstable: it grows by orders of magnitude


def test_nlsys_interconnection_agrees_with_the_casadi_integration():
    settings = SimulationSettings(controller=Controller(law="rederived"), measurement="exact")
    cvodes = integrate(FIG4_START, settings)
    scipy = integrate(FIG4_START, settings, solve_phase=phase_by_input_output_response)
    assert cvodes.failure is None and scipy.failure is None
    assert np.abs(cvodes.pose - scipy.pose).max() < 2 * 1.7e-7  # README: 1.7e-7 m


def test_published_loop_agrees_until_cvodes_stops():
    settings = SimulationSettings(
        controller=Controller(law="published"), measurement="exact", duration_s=77.0
    )
    cvodes = integrate(FIG4_START, settings)
    scipy = integrate(FIG4_START, settings, solve_phase=phase_by_input_output_response)
    assert np.abs(cvodes.pose - scipy.pose).max() < 1e-5


def test_design_returns_the_papers_gains_for_a_fast_camera_and_converges_at_10_hz_with_latency():
    fast = design_gains(1e-3, 0)
    assert fast.k13 == pytest.approx(1.0, rel=1e-3) and fast.k33 == pytest.approx(0.2, rel=1e-3)
    design = design_gains(PERIOD, LATENCY)
    assert design.radius13 == pytest.approx(np.exp(-PERIOD / 1.0))
    controller = Controller(law="rederived", k13=design.k13, k33=design.k33)
    result = simulate(
        np.asarray(FIG4_START),
        SimulationSettings(
            controller=controller, measurement="exact", latency_frames=LATENCY, period_s=PERIOD
        ),
    )
    assert result.converged[0]


def test_a_time_constant_faster_than_the_loop_allows_is_refused():
    with pytest.raises(ValueError, match="time_constant_s = 0.05 s is faster"):
        gain_for_time_constant(0.05, PERIOD, LATENCY)

"""The observer (``homovis.sim.observer``): its emitted model against the simulated world, its
Jacobians against finite differences, its noise constants against a fresh measurement, and its
consistency over Monte-Carlo closed loops (``homovis.experiments.observer``)."""

from __future__ import annotations

import numpy as np
import pytest

from homovis.core.validation import InputError
from homovis.experiments.observer import consistency, sensitivities
from homovis.generated import observer as derived
from homovis.model.world import step
from homovis.sim.observer import SENSITIVITY, SENSITIVITY_DISTANCES_M, TARGET_SENSITIVITY
from homovis.sim.simulation import SimulationSettings

pytestmark = pytest.mark.xdist_group("observer")
RNG = np.random.default_rng(5)
POSES = np.c_[RNG.uniform(-8, 8, 50), RNG.uniform(-25, -1, 50), RNG.uniform(-0.8, 0.8, 50)]
V, OMEGA = RNG.uniform(-1, 1, 50), RNG.uniform(-0.6, 0.6, 50)
C_S, DT = -0.69 / 15.0, 0.1


def test_the_prediction_is_the_worlds_exact_step_in_scaled_coordinates():
    moved = step("rigid", POSES, V, OMEGA, DT)
    turn = OMEGA * DT
    chord = V * DT * np.sinc(turn / 2 / np.pi)
    x, z, phi = POSES.T
    predicted = derived.observer_prediction(C_S * x, C_S * z, phi, C_S, chord, turn)[:4]
    np.testing.assert_allclose(predicted[0], C_S * moved[:, 0], atol=1e-13)
    np.testing.assert_allclose(predicted[1], C_S * moved[:, 1], atol=1e-13)
    np.testing.assert_allclose(predicted[2], moved[:, 2], atol=1e-13)


@pytest.mark.parametrize("function", ["observer_prediction", "observer_measurement"])
def test_the_jacobians_are_the_derivatives(function):
    state = np.c_[C_S * POSES[:, 0], C_S * POSES[:, 1], POSES[:, 2], np.full(50, C_S)]
    turn = OMEGA * DT
    extra = (V * DT, turn) if function == "observer_prediction" else (600.0,)

    def values(s):
        args = (*s.T, *extra) if function == "observer_prediction" else (*s[:, :3].T, *extra)
        return np.stack(np.broadcast_arrays(*getattr(derived, function)(*args)), -1)

    jacobian = values(state)[:, 4:].reshape(-1, 4, 4)
    step_size = 1e-6
    for column in range(4):
        shift = np.zeros(4)
        shift[column] = step_size
        central = (values(state + shift)[:, :4] - values(state - shift)[:, :4]) / (2 * step_size)
        np.testing.assert_allclose(jacobian[:, :, column], central, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("index", [1, 5])
def test_the_noise_tables_are_within_2x_of_a_fresh_measurement(index):
    """h13 and h33 with only the current image noisy, phi and phi_t as half of both images'
    variance (a factor 1/sqrt(2) on the deviation), the target image's table alone."""
    distance = SENSITIVITY_DISTANCES_M[index]

    def measured(image):
        return sensitivities(distance, trials=200, seed=1, image=image)

    current, both, target = measured("current"), measured("both"), measured("target")
    fresh = {
        "h13": current["h13"],
        "h33": current["h33"],
        "phi": both["phi"] / np.sqrt(2),
        "phi_t": both["phi_t"] / np.sqrt(2),
    }
    for table, found in ((SENSITIVITY, fresh), (TARGET_SENSITIVITY, target)):
        for name, values in table.items():
            assert 0.5 <= values[index] / found[name] <= 2.0, (name, values[index], found[name])


@pytest.fixture(scope="module")
def nominal():
    return consistency(runs=8)  # whole runs: the controller's own duration


def test_the_time_averaged_nis_is_inside_its_95_percent_bounds(nominal):
    """1.012 on these 8 runs (bounds 0.986-1.014), by cancellation: about 1.4 per value in the
    first 40 s, 0.85 after; on the 20 runs of docs/observer.md 1.014 against 0.991-1.009."""
    low, high = nominal["nis_bounds"]
    assert low <= nominal["nis_per_value"] <= high


def test_the_check_fails_when_the_noise_model_is_3x_off():
    found = consistency(runs=8, noise_scale=3.0)
    low, _ = found["nis_bounds"]
    assert found["nis_per_value"] < low / 4  # (about 1/9: the variance is 9x)


@pytest.mark.xfail(
    strict=True,
    reason="per-frame NIS coverage 85 % on 8 runs: over-confident for 40 s, cautious after",
)
def test_the_per_frame_nis_coverage_is_90_to_99_percent(nominal):
    assert 0.90 <= nominal["nis_coverage"] <= 0.99


def test_the_target_images_noise_is_the_nees_excess(nominal):
    """Against P + T T^T (the target image's noise counted, ``consider_target``) the NEES per
    state is 1.01 on these 8 runs, 10.5 against the filter's own P (docs/observer.md): within
    2x of both figures, and of their ratio."""
    with_target = nominal["nees_with_target_per_state"]
    assert 1.01 / 2 <= with_target <= 1.01 * 2
    assert nominal["nees_per_state"] / with_target >= 10.4 / 2


@pytest.mark.parametrize(
    "covariance",
    [
        pytest.param(
            "nees",
            marks=pytest.mark.xfail(
                strict=True, reason="NEES 10 per state: the target image's noise is a bias"
            ),
            id="the filter's P",
        ),
        pytest.param("nees_with_target", id="the target image counted"),
    ],
)
def test_the_nees_is_inside_its_bounds(nominal, covariance):
    """With the target image counted, 1.006 per state on these 8 runs (bounds 0.987-1.013), by
    cancellation as the NIS (1.4 in the first 20 s, 0.8 after 80 s); 0.942 on 20 runs."""
    low, high = nominal[f"{covariance}_bounds"]
    assert low <= nominal[f"{covariance}_per_state"] <= high


@pytest.mark.parametrize(
    "changes",
    [
        {"camera_offset": (0.3, 0.0)},
        {"latency_frames": 1},
        {"world": "printed"},
        {"observer": "kalman"},
    ],
)
def test_settings_the_filter_does_not_model_are_refused(changes):
    with pytest.raises(InputError, match="observer"):
        SimulationSettings(**{"observer": "ekf", **changes})


def test_with_the_plane_assumed_3x_nearer_extended_converges_on_the_filters_estimate():
    from homovis.experiments.observer import wrong_depth

    # 15 of 24 without it (one run; 0 of 24 before the align phase): within 2x, not all
    assert 0.31 <= wrong_depth("extended", 1 / 3, "none").mean() <= 0.8
    assert wrong_depth("extended", 1 / 3, "ekf-depth").mean() >= 0.9  # the target; 100 %


def test_at_2_px_on_the_robust_path_the_filter_gates_a_few_percent_of_the_loop():
    """docs/observer.md: median NIS 3.3 (its chi-squared median for 4 values is 3.36) and 3.7 %
    of the frames gated (one run of ``--gating``), within 2x; with the noise table alone 4.7
    and 19 %, with the robust inliers at a fixed 2 px 130 and 89 %, and the loop ended 2.15 m
    off."""
    from homovis.experiments.observer import gating

    found = gating(2.0, 0.0)
    assert 3.3 / 2 <= found["median_nis"] <= 3.3 * 2
    assert 0.037 / 2 <= found["gated"] <= 0.037 * 2
    assert found["final_m"] < 0.1

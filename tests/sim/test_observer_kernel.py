"""The compiled filter frame (homovis.sim.observer_kernel) against the NumPy reference
(``MeasurementFilter(compiled=False)``): the same outputs and diagnostics on every frame of
recorded front-end frames, with lost, wrong and gated measurements and restarts."""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest

from homovis.core.validation import InputError
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.generated.statuses import Status
from homovis.sim.observer import MeasurementFilter, frame_noise, target_deviations
from homovis.sim.simulation import SimulationSettings, assumed_inverse_depth, simulate

# On the outputs handed to the controller, the bound: 1e-12 relative, or 1e-12 of the
# quantity's scale where it passes through 0 (alpha_x for h13 [px], 1 for h33, phi, phi_t)
TOLERANCE = 1e-12
SCALE = {"h13": 600.0, "h33": 1.0, "phi": 1.0, "phi_t": 1.0}
# The filter's own record is held looser, with the measured gaps printed: its state sums 4 x 4
# products in another order than NumPy's batched matmul and accumulates the rounding over
# hundreds of frames (c_s: up to 8e-13 relative on these frames), and the NIS is a quadratic
# form in S^-1 where S holds 1e12 on frames without phi_t (up to 1.5e-12 relative, or of 1
# where it is near 0). (relative, absolute) bounds:
RECORD_TOLERANCE = {"observer_nis": (1e-10, 1e-10), "observer_c_s": (1e-11, 0.0)}
STARTS = np.vstack([starts_array(PAPER_STARTS), [[-5.0, -15.0, math.radians(5)]]])
CASES = {  # (measurement, the filter's options)
    "ekf": ("image", {}),
    "ekf-depth, noise model 3x": ("image", {"rescale": True, "noise_scale": 3.0}),
    "exact frames (no residual)": ("exact", {}),
}


@functools.cache
def _recorded(measurement: str) -> list:
    """(frame, v, omega) as the filter was given them in a closed loop, with the faults."""
    frames: list = []
    original = MeasurementFilter.step

    def recording(self, seen, v, omega):
        frames.append((seen, v.copy(), omega.copy()))
        return original(self, seen, v, omega)

    sigma_px = 0.5 if measurement == "image" else 0.0
    settings = SimulationSettings(
        measurement=measurement, sigma_px=sigma_px, duration_s=60.0, observer="ekf"
    )
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(MeasurementFilter, "step", recording)
        simulate(STARTS, settings)
    return _with_faults(frames)


def _with_faults(frames: list) -> list:
    """Run 0 lost for 2 s (NaN, TOO_FEW_POINTS), run 1 without phi_t for 3 s, run 2 starting
    1 s late, run 3 measuring h13 = 3000 px for 1.5 s (gated, then restarted), run 4 one
    wrong frame."""
    faulty = []
    for k, (seen, v, omega) in enumerate(frames):
        h13, h33, phi = seen.h13.copy(), seen.h33.copy(), seen.phi.copy()
        status, reliable = seen.status.copy(), seen.epipoles_reliable.copy()
        if 50 <= k < 70:
            h13[0] = h33[0] = phi[0] = np.nan
            status[0] = Status.TOO_FEW_POINTS
        if 100 <= k < 130:
            reliable[1] = False
            status[1] = Status.PHI_T_HELD
        if k < 10:
            status[2] = Status.TOO_FEW_POINTS
        if 200 <= k < 215:
            h13[3] = 3000.0
        if k == 250:
            h13[4] += 80.0
        frame = replace(seen, h13=h13, h33=h33, phi=phi, status=status, epipoles_reliable=reliable)
        faulty.append((frame, v, omega))
    return faulty


def _replayed(frames: list, compiled: bool, **options) -> list:
    settings = SimulationSettings()
    c_s = assumed_inverse_depth(settings.controller)
    runs = len(frames[0][0].h13)
    filtered = MeasurementFilter(
        runs, settings.controller.alpha_x, c_s, settings.period_s, compiled=compiled, **options
    )
    handed = []
    for seen, v, omega in frames:
        out = filtered.step(seen, v, omega)
        handed.append((out, filtered.diagnostics()))
    return handed


def _relative_gap(a: np.ndarray, b: np.ndarray, floor: float) -> float:
    """The largest |a - b| / (|b| + floor) where b is finite."""
    both = np.isfinite(b)
    if not both.any():
        return 0.0
    return float(np.max(np.abs(a[both] - b[both]) / (np.abs(b[both]) + floor)))


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_the_compiled_filter_hands_on_what_the_reference_does(case):
    measurement, options = CASES[case]
    frames = _recorded(measurement)
    compiled, reference = (_replayed(frames, flag, **options) for flag in (True, False))
    gap, record_gap = 0.0, dict.fromkeys(RECORD_TOLERANCE, 0.0)
    for (fast, fast_record), (slow, slow_record) in zip(compiled, reference, strict=True):
        for name in ("h13", "h33", "phi", "phi_t"):
            a, b = getattr(fast, name), getattr(slow, name)
            bound = TOLERANCE * SCALE[name]
            np.testing.assert_allclose(a, b, rtol=TOLERANCE, atol=bound, err_msg=name)
            gap = max(gap, float(np.nanmax(np.abs(a - b) / (np.abs(b) + SCALE[name]))))
        assert fast_record.keys() == slow_record.keys()
        for name, value in fast_record.items():
            rtol, atol = RECORD_TOLERANCE.get(name, (0.0, 0.0))
            np.testing.assert_allclose(value, slow_record[name], rtol=rtol, atol=atol, err_msg=name)
            if name in RECORD_TOLERANCE:
                floor = atol / rtol  # the scale below which the bound is absolute
                gap_here = _relative_gap(value, slow_record[name], floor)
                record_gap[name] = max(record_gap[name], gap_here)
    record = ", ".join(f"{name} {value:.2g}" for name, value in record_gap.items())
    print(f"{case}: largest relative gaps: outputs {gap:.2g}, {record}")
    last = reference[-1][1]
    assert last["observer_restarts"][3] >= 1  # the wrong h13 was gated until a restart
    gated = np.array([record["observer_gated"] for _, record in reference])
    assert gated[:, 4].any()  # the single wrong frame was gated
    values = np.array([record["observer_values"] for _, record in reference])
    assert (values[100:130, 1] == 3).all() and (values == 4).any()


def _considering(frames: list, **options) -> MeasurementFilter:
    runs = len(frames[0][0].h13)
    c_s = assumed_inverse_depth(SimulationSettings().controller)
    return MeasurementFilter(runs, 600.0, c_s, 0.1, compiled=False, **options)


def test_counting_the_target_image_changes_nothing_the_filter_hands_on():
    """``consider_target`` only adds a covariance: the outputs and the record are the same to the
    bit, and it is refused on the compiled path."""
    frames = _recorded("image")
    plain, considering = _replayed(frames, False), _considering(frames, consider_target=True)
    for (seen, v, omega), (out, record) in zip(frames, plain, strict=True):
        found = considering.step(seen, v, omega)
        for name in ("h13", "h33", "phi", "phi_t"):
            np.testing.assert_array_equal(getattr(found, name), getattr(out, name))
        for name, value in considering.diagnostics().items():
            np.testing.assert_array_equal(value, record[name])
    with pytest.raises(InputError, match="compiled=False"):
        MeasurementFilter(2, 600.0, 0.05, 0.1, consider_target=True)


@pytest.mark.parametrize("quantity", range(3), ids=["h13", "h33", "phi"])
def test_at_a_start_the_target_map_is_how_the_start_moves_with_the_measurement(quantity):
    """T (``P_with_target`` = P + T T^T) at a start, against the filter's start itself: a start
    frame's h13, h33 or phi shifted by eta times the target image's deviation of it
    (``target_deviations``) moves the start state by eta times T's column (the start inverts
    the measurement; phi_t does not enter it, and without it the start frame's update has no
    innovation).  Along the run T neglects what every EKF covariance neglects, the gain's own
    dependence on the state (first order in the shift times the innovation), so there the
    check is the NEES in ``tests/sim/test_observer.py``."""
    seen, v, omega = _recorded("image")[0]
    seen = replace(seen, epipoles_reliable=np.zeros_like(seen.epipoles_reliable))
    eta = 1e-6
    base, shifted = _considering([(seen, v, omega)], consider_target=True), _considering([(seen,)])
    base.step(seen, v, omega)
    name = ("h13", "h33", "phi")[quantity]
    deviation = target_deviations(frame_noise(seen, base.alpha_x), base.state)[
        :, quantity
    ]  # NaN: not started
    shifted_value = getattr(seen, name) + eta * np.nan_to_num(deviation)
    shifted.step(replace(seen, **{name: shifted_value}), v, omega)
    on = base.started
    assert on.sum() >= 4
    response = (shifted.state - base.state)[on] / eta
    column = base._target_map[on][:, :, quantity]
    np.testing.assert_allclose(response, column, rtol=1e-4, atol=1e-6 * np.abs(column).max())

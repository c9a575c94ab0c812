"""The tracking front end (issue 29): accuracy along a rendered sequence against the truth,
faults and recovery in closed loops, a tracked loop from a paper start, the real-time loop,
the grey renderer, bad options."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("skimage")
# The tests of the tracked loop share one worker, which builds it once; the rest go anywhere.
tracked_loop_group = pytest.mark.xdist_group("test_tracking_loop")

from homovis.controllers.registry import make_controller  # noqa: E402
from homovis.core.validation import InputError  # noqa: E402
from homovis.experiments import closed_loop as loops  # noqa: E402
from homovis.experiments.tracking import (  # noqa: E402
    FAULT_DURATIONS_S,
    FAULT_START_S,
    RECOVERY_S,
    errors,
    errors_along,
    fault_settings,
    heading_sources_outcome,
    outcome_of,
    parallax_floor_outcome,
    random_starts,
)
from homovis.generated.statuses import Status, TrackState  # noqa: E402
from homovis.images.rendering import GREY_NOISE_SCALE, default_world, render  # noqa: E402
from homovis.images.tracking import PlaneTracker, TrackerOptions  # noqa: E402
from homovis.model.camera import Camera  # noqa: E402
from homovis.sim.simulation import SimulationSettings, simulate  # noqa: E402

CAMERA, WORLD = Camera.from_focal_length(), default_world()
# Issue 29's accuracy targets at the median over every frame (phi_t where measured).
TARGETS = {"h13_px": 0.1, "h33": 3e-4, "phi_deg": 0.05, "phi_t_deg": 0.3}


# Random start 25 of issue 29's thirty (rng 7): it sees too few of the panels off the plane
# that the target sees, so the front end holds phi_t on 98 % of the frames; before the
# controller read the bearing from H there it crossed the goal and ended 2.2 m off.
FEW_PANELS_START = random_starts()[25]  # (-4.2 m, -14.9 m, 23 deg)


@pytest.fixture(scope="module")
def tracked_loop():
    """``extended`` closed on rendered images, tracker on, for 110 s: run 0 from the start of
    Fig. 4 (with exact measurements within 1 cm and 0.1 deg from 95.7 s on), run 1 from
    ``FEW_PANELS_START`` (within 10 cm and 1 deg from 80 s on in the run of 2026-12-18), each
    with noise seed 0 as in the study of ``homovis.experiments.tracking``."""
    settings = SimulationSettings(
        controller=make_controller("extended"), measurement="rendered", duration_s=110.0
    )
    starts = np.stack([np.asarray(loops.FIG4_START), FEW_PANELS_START])
    return simulate(starts, settings, seeds=(0, 0))  # each with the seed it has alone


@tracked_loop_group
def test_a_tracked_loop_from_the_fig4_start_parks_and_measures_to_the_targets(tracked_loop):
    run = tracked_loop
    assert run.final_position_error_m[0] < 0.01  # the 1 cm and 0.1 deg for extended
    assert run.final_orientation_error_deg[0] < 0.1
    states = run.front_end["track_state"][:, 0]
    assert states[0] == TrackState.DETECTED and np.mean(states == TrackState.TRACKED) > 0.99
    for name, value in errors(run).items():
        assert np.nanmedian(value) <= TARGETS[name], (name, np.nanmedian(value))
        assert np.nanpercentile(value, 90) <= 3 * TARGETS[name], (name, np.nanpercentile(value, 90))


@tracked_loop_group
def test_where_phi_t_is_held_the_loop_steers_on_the_bearing_read_from_h(tracked_loop):
    run = tracked_loop
    held = run.status[:, 1] == Status.PHI_T_HELD
    # few off-plane points: the epipoles are measured on a minority of the frames (phi_t held
    # on 98 % of them on 2026-12-17; on 87 % once the prediction tracked 100 corners and on
    # 71 % once the correction searched without a pyramid, 2026-12-18): the scenario, not a
    # claim about the tracker
    assert held.mean() > 0.5
    from_h = run.diagnostics["bearing_from_h"][:, 1]
    assert from_h.any() and not (from_h & ~held).any()
    assert run.converged[1], (run.final_position_error_m[1], run.final_orientation_error_deg[1])


@tracked_loop_group
def test_the_tracker_is_many_times_cheaper_than_detecting_every_frame(tracked_loop):
    """Wall time compared within one run (both measured on this machine, same frames)."""
    cost = tracked_loop.front_end["cost_ms"][:, 0]
    assert np.median(cost[1:]) * 10 < cost[0]  # cost[0] is the detection of the first frame


def test_the_trackers_heading_from_hs_first_column_beats_the_epipoles_along_an_approach():
    """One run of ``python -m homovis.experiments.tracking --phi-from`` (2026-12-18): median
    |phi error| 0.0149 deg from H's first column (the default), 0.0427 deg from the
    epipoles, whose off-plane points are carried frame to frame (2.9 times; bounds within 2x
    of those)."""
    found = heading_sources_outcome()
    assert found["column"]["all"] <= 0.03, found
    assert found["epipoles"]["all"] >= 1.5 * found["column"]["all"], found


def test_near_the_target_the_tracker_holds_phi_t_where_the_parallax_is_too_small():
    """One run of ``python -m homovis.experiments.tracking --parallax`` (2026-12-18): within
    2 m of the target phi_t's p90 error was 2.99 deg without a parallax floor and 0.57 deg with
    the default 6 px, on 70 of 304 frames (the issue's p90 target: 0.9 deg)."""
    (found,) = parallax_floor_outcome((TrackerOptions().parallax_floor_px,))
    assert found["near_p90_deg"] <= 0.9, found
    assert 35 <= found["near_measured"] <= 140, found


@pytest.mark.parametrize("kind", sorted(FAULT_DURATIONS_S))
def test_a_fault_is_reported_and_tracking_is_back_within_a_second(kind):
    settings = fault_settings(kind, "extended", duration_s=FAULT_START_S + 4.0)
    result = simulate(np.asarray(loops.FIG4_START), settings)
    outcome = outcome_of(result, kind, "extended")
    assert outcome.finite
    assert outcome.max_abs_v <= 0.5 + 1e-9 and outcome.max_abs_omega_deg <= 30.0 + 1e-9
    assert outcome.recovered_after_s <= RECOVERY_S
    if kind == "black":  # nothing to measure: every black frame is lost, and says so
        assert outcome.states_during == {"lost": 5}
    after = result.t >= FAULT_START_S + FAULT_DURATIONS_S[kind] + RECOVERY_S
    h13 = errors(result)["h13_px"][after]
    assert np.nanmedian(h13) < 3 * TARGETS["h13_px"], np.nanmedian(h13)


def test_after_a_detection_without_parallax_the_tracker_still_tries_again_later():
    """Before, only a detection that had found parallax led to another for lost parallax: in
    the paper's law's loop from (-10, -25, -5 deg) with noise seed 3 the tracker kept 10
    off-plane points from 21 m on, phi_t was held for the remaining 130 s, and the loop ended
    2.29 m off (1.9 cm with the retry)."""
    from types import SimpleNamespace

    from homovis.generated.statuses import RedetectCause
    from homovis.images.tracking import NO_PARALLAX_RETRY_GAPS

    target = render(WORLD, CAMERA, np.zeros(3), grayscale=True)
    tracker = PlaneTracker(target, CAMERA.alpha_x, options=TrackerOptions(parallax_gap=2))
    retry = 2 * NO_PARALLAX_RETRY_GAPS

    def wanted(had_parallax: bool, frames_since: int) -> RedetectCause:
        state = SimpleNamespace(since_detection=frames_since - 1)
        return tracker._wanted(180, 10, had_parallax, state, periodic=False)

    assert wanted(True, 2) == RedetectCause.PARALLAX
    assert wanted(False, retry - 1) == RedetectCause.NONE
    assert wanted(False, retry) == RedetectCause.PARALLAX


def test_the_tracker_counts_what_it_decides():
    target = render(WORLD, CAMERA, np.zeros(3), grayscale=True)
    tracker = PlaneTracker(target, CAMERA.alpha_x)
    poses = np.array([[-5.0, -15.0, 0.087], [-5.0, -14.98, 0.087], [-5.0, -14.96, 0.088]])
    frames = [tracker.measure(render(WORLD, CAMERA, p, grayscale=True)) for p in poses]
    assert [f.track.state for f in frames] == [TrackState.DETECTED] + [TrackState.TRACKED] * 2
    record = frames[-1].record()
    assert record["track_state"] == "tracked" and record["redetections"] == 0
    assert record["inliers"] >= TrackerOptions().min_inliers and record["residual_px"] < 0.5
    assert record["status"] == "ok" and record["offplane_points"] > 8
    assert record["angles_from"] == "homography_and_epipoles"  # phi from H, phi_t from e


def test_a_real_time_run_drops_the_frames_that_arrive_while_the_front_end_is_busy():
    settings = SimulationSettings(
        measurement="exact", duration_s=2.0, realtime=True, frame_cost_s=0.25
    )
    run = simulate(np.asarray(loops.FIG4_START), settings)
    processed = np.flatnonzero(np.isfinite(run.front_end["cost_ms"][:, 0]))
    assert processed.tolist() == list(range(0, 21, 3))  # ceil(0.25 / 0.1) = 3 frames apart
    changes = np.flatnonzero(np.diff(run.v[:, 0]) != 0) + 1
    assert set(changes) <= set(processed[1:])  # commands change only when a result arrives
    assert np.all(run.v[:3, 0] == 0)  # nothing applied before the first result
    again = simulate(np.asarray(loops.FIG4_START), settings)
    assert np.array_equal(run.pose, again.pose)  # a fixed cost is reproducible


def test_grey_rendering_matches_colour_converted_and_takes_grey_noise():
    import cv2

    for pose in ([0.0, 0.0, 0.0], [-5.0, -15.0, 0.087], [3.0, -6.0, -0.4]):
        colour = cv2.cvtColor(render(WORLD, CAMERA, np.array(pose)), cv2.COLOR_RGB2GRAY)
        grey = render(WORLD, CAMERA, np.array(pose), grayscale=True)
        assert np.abs(grey.astype(int) - colour).max() <= 1
    draws = np.random.default_rng(0).standard_normal((CAMERA.height, CAMERA.width))
    clean = render(WORLD, CAMERA, np.zeros(3), grayscale=True).astype(float)
    noisy = render(WORLD, CAMERA, np.zeros(3), 0.0, 10.0, grayscale=True, noise_draws=draws)
    away = (clean > 40) & (clean < 215)  # away from clipping at 0 and 255
    spread = np.std((noisy - clean)[away])
    assert abs(spread - 10.0 * GREY_NOISE_SCALE) < 0.1


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"window_px": 20}, "window_px must be odd"),
        ({"min_inliers": 300}, "min_inliers (300) must not exceed plane_corners"),
        ({"levels": 9}, "levels"),
        ({"adopt_after_s": -1.0}, "adopt_after_s"),
    ],
)
def test_bad_tracker_options_are_refused_by_name(options, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        TrackerOptions(**options)


def test_bad_real_time_settings_are_refused():
    with pytest.raises(InputError, match="frame_cost_s"):
        SimulationSettings(realtime=True, frame_cost_s=-1.0)
    with pytest.raises(InputError, match="latency_frames must be 0 with realtime"):
        SimulationSettings(realtime=True, latency_frames=2)
    with pytest.raises(InputError, match="image faults"):
        SimulationSettings(faults=(("black", 1.0, 0.5),))
    with pytest.raises(InputError, match="fault kind"):
        SimulationSettings(measurement="rendered", faults=(("smoke", 1.0, 0.5),))


def test_the_open_loop_replay_of_a_tracked_run_measures_what_the_run_measured():
    # the drift study compares the tracker with the detection path on a replay of the run's
    # poses; the replay is only the same images if it gives back the run's own measurements
    settings = SimulationSettings(
        controller=make_controller("extended"), measurement="rendered", duration_s=2.0
    )
    result = simulate(np.asarray(loops.FIG4_START), settings)
    replayed = errors_along(settings, result.pose[:, 0], result.seeds[0], result.scene)
    for name, value in errors(result).items():
        np.testing.assert_array_equal(replayed[name], value, err_msg=name)


def test_a_detection_replay_that_starts_late_sees_the_images_of_a_replay_from_the_start():
    # the drift table replays only a loop's last 10 s through the detection path; the frames
    # before are passed over by drawing their noise, so the window's images are the run's
    settings = SimulationSettings(measurement="rendered", front_end="detect", duration_s=0.6)
    pose = np.linspace([-5.0, -15.0, 0.1], [-4.9, -14.7, 0.1], 7)
    whole = errors_along(settings, pose)
    late = errors_along(settings, pose[4:], first_frame=4)
    for name, value in whole.items():
        np.testing.assert_array_equal(late[name], value[4:], err_msg=name)
    tracked = replace(settings, front_end="track")
    with pytest.raises(ValueError, match="detection-path"):
        errors_along(tracked, pose[4:], first_frame=4)

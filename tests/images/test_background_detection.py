"""Re-detections off the control path (issue 29): a re-detection wanted while the plane is
still tracked runs on a worker thread and is adopted a fixed number of frames later, so the
frame that wants it is tracked as usual and the sequence's measurements do not depend on how
fast the worker is."""

from __future__ import annotations

import time

import numpy as np
import pytest

from homovis.core.validation import InputError
from homovis.generated.statuses import RedetectCause, Status, TrackState
from homovis.images.rendering import default_world, render
from homovis.images.tracking import PlaneTracker, TrackerOptions, TrackRecord
from homovis.model.camera import Camera
from homovis.model.truth import target_bearing
from homovis.sim.rendered_source import background_charge_s

CAMERA, WORLD = Camera.from_focal_length(), default_world()
# Ten frames driving forward 5 cm a frame while turning, the panels off the plane in view.
POSES = np.array([[-5.0, -15.0 + 0.05 * k, 0.087 + 0.001 * k] for k in range(10)])
PERIODIC = {"redetect_every": 4, "adopt_after_s": 0.2}  # wanted on frames 4 and 8, adopted on 6


@pytest.fixture(scope="module")
def sequence():
    rng = np.random.default_rng(3)
    target = render(WORLD, CAMERA, np.zeros(3), 0.5, 1.0, rng=rng, grayscale=True)
    frames = [render(WORLD, CAMERA, p, 0.5, 1.0, rng=rng, grayscale=True) for p in POSES]
    return target, frames


def _tracked(sequence, **options):
    target, frames = sequence
    tracker = PlaneTracker(target, CAMERA.alpha_x, options=TrackerOptions(**options))
    return [tracker.measure(f, np.random.default_rng(k)) for k, f in enumerate(frames)]


def test_a_wanted_redetection_is_tracked_through_and_adopted_two_frames_later(sequence):
    frames = _tracked(sequence, **PERIODIC)
    states = [f.track.state for f in frames]
    assert states == [TrackState.DETECTED] + [TrackState.TRACKED] * 9
    started = [k for k, f in enumerate(frames) if f.track.cause != RedetectCause.NONE]
    assert started == [4, 8] and frames[4].track.cause == RedetectCause.PERIODIC
    assert [k for k, f in enumerate(frames) if f.track.adopted] == [6]
    assert frames[-1].track.redetections == 2
    adopted = frames[6]
    assert adopted.track.detection_ms > 0 and adopted.record()["adopted_detection"] is True
    assert adopted.measurement.status == Status.OK
    assert adopted.track.offplane >= 16  # the detection's parallax points, carried over
    error_deg = np.degrees(abs(adopted.measurement.phi_t - target_bearing(POSES[6:7])[0]))
    assert error_deg < 0.3, error_deg  # issue 29's phi_t target, on the carried points


def test_on_the_control_path_the_same_frame_is_redetected(sequence):
    frames = _tracked(sequence, redetect_every=4, adopt_after_s=0.0)
    assert frames[4].track.state == TrackState.REDETECTED
    assert frames[4].track.cause == RedetectCause.PERIODIC
    assert not any(f.track.adopted for f in frames)


def test_the_measurements_do_not_depend_on_how_fast_the_worker_is(sequence, monkeypatch):
    quick = _tracked(sequence, **PERIODIC)
    original = PlaneTracker._timed_detection

    def slow(self, *arguments):
        time.sleep(0.3)
        return original(self, *arguments)

    monkeypatch.setattr(PlaneTracker, "_timed_detection", slow)
    slowed = _tracked(sequence, **PERIODIC)
    for a, b in zip(quick, slowed, strict=True):
        assert np.array_equal(a.measurement.H, b.measurement.H)
        assert (a.measurement.phi_t, a.track.offplane) == (b.measurement.phi_t, b.track.offplane)
    assert slowed[6].track.waited_ms > 100  # the adopting frame waited for the slow worker


def test_the_adopting_frame_is_charged_the_detection_beyond_its_periods():
    record = TrackRecord(TrackState.TRACKED, adopted=True, detection_ms=250.0, waited_ms=40.0)
    assert background_charge_s(record, 2, 0.1) == pytest.approx(0.05 - 0.04)
    assert background_charge_s(record, 3, 0.1) == pytest.approx(-0.04)


def test_a_bad_frame_period_is_refused_by_name(sequence):
    with pytest.raises(InputError, match="period_s"):
        PlaneTracker(sequence[0], CAMERA.alpha_x, period_s=0.0)

"""A run depends only on its inputs and its own seed; the first valid frame starts the clock."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from homovis.controllers.paper_law import Status
from homovis.experiments.closed_loop import FIG4_START, PAPER_STARTS, starts_array
from homovis.experiments.sensitivity import QUICK, sweep_points
from homovis.sim.simulation import SimulationSettings, simulate

# module-scoped fixtures: keep this file on one xdist worker (--dist loadgroup)
pytestmark = pytest.mark.xdist_group("test_reproducibility")

START = np.asarray(FIG4_START)
BLIND_START = (5.0, -15.0, math.radians(-60.0))  # sees none of the scene
FIVE_STARTS = np.vstack([starts_array(PAPER_STARTS), [[3.0, -12.0, math.radians(-10.0)]]])


@pytest.fixture(scope="module")
def fault_free():
    return simulate(START, SimulationSettings())


@pytest.mark.parametrize("bad", [(0,), (0, 1, 2), tuple(range(10))], ids=["0", "0-2", "0-9"])
def test_bad_first_frames_only_delay_the_start(fault_free, bad):
    faulty = simulate(START, SimulationSettings(bad_frames=bad))
    frames = list(bad)
    assert (faulty.status[frames, 0] == Status.BAD_HOMOGRAPHY).all()
    assert (faulty.v[frames, 0] == 0).all() and (faulty.omega[frames, 0] == 0).all()
    np.testing.assert_array_equal(faulty.pose[len(bad), 0], START)  # stood still until then
    gap = np.hypot(*(faulty.final_pose[0, :2] - fault_free.final_pose[0, :2]))
    assert gap < 0.01, gap


def test_the_trajectories_start_at_the_first_valid_frame_and_count_t1_from_it():
    faulty = simulate(START, SimulationSettings(bad_frames=(0, 1, 2), measurement="image"))
    clean = simulate(START, SimulationSettings(measurement="image"))
    # frame 3 of the faulty run is frame 0 of a run started at the same pose
    assert faulty.h13_d[3, 0] == pytest.approx(clean.h13_d[0, 0], abs=1e-12)
    assert faulty.h33_d[3, 0] == pytest.approx(clean.h33_d[0, 0], abs=1e-12)
    # h33_d reaches 1 at T2 = 80 s after the run's own start (t = 80.3 s), not before
    t = faulty.t
    assert faulty.h33_d[np.searchsorted(t, 80.2), 0] != 1.0
    assert faulty.h33_d[np.searchsorted(t, 80.4), 0] == 1.0


def _assert_same_run(batch, i, alone, j=0):
    np.testing.assert_allclose(batch.pose[:, i], alone.pose[:, j], rtol=0, atol=1e-12)
    np.testing.assert_allclose(batch.h13[:, i], alone.h13[:, j], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(batch.status[:, i], alone.status[:, j])


@pytest.mark.parametrize(
    "settings",
    [
        SimulationSettings(sigma_px=0.3, seed=7, duration_s=30.0),
        SimulationSettings(
            sigma_px=0.3, seed=7, duration_s=8.0, estimator="robust", outlier_fraction=0.2
        ),
        SimulationSettings(sigma_px=0.3, seed=7, duration_s=8.0, observer="ekf"),
    ],
    ids=["dlt", "robust-with-wrong-matches", "observer"],
)
def test_a_run_of_a_batch_is_the_same_run_alone(settings):
    batch = simulate(FIVE_STARTS, settings)
    assert batch.seeds == tuple(range(7, 12))
    for i, start in enumerate(FIVE_STARTS):
        alone = simulate(start, replace(settings, seed=settings.seed + i))
        _assert_same_run(batch, i, alone)
    backwards = simulate(FIVE_STARTS[::-1], settings, seeds=list(range(11, 6, -1)))
    for i in range(5):
        _assert_same_run(batch, i, backwards, 4 - i)
    beside_a_blind_run = simulate(
        np.vstack([BLIND_START, FIVE_STARTS]), settings, seeds=[99, *range(7, 12)]
    )
    assert (beside_a_blind_run.status[:, 0] == Status.TOO_FEW_POINTS).all()
    for i in range(5):
        _assert_same_run(batch, i, beside_a_blind_run, i + 1)


def test_runs_with_different_seeds_see_different_noise():
    batch = simulate(np.broadcast_to(START, (2, 3)), SimulationSettings(sigma_px=0.3, seed=3))
    assert batch.seeds == (3, 4)
    assert not np.array_equal(batch.h13[:, 0], batch.h13[:, 1])


def test_bad_seeds_are_rejected():
    with pytest.raises(ValueError, match="seeds must have one entry per run"):
        simulate(np.broadcast_to(START, (2, 3)), SimulationSettings(), seeds=[1])
    with pytest.raises(ValueError, match="seeds"):
        simulate(START, SimulationSettings(), seeds=[-1])
    with pytest.raises(ValueError, match="seed"):
        SimulationSettings(seed=-3)


def test_the_calibration_sweeps_image_one_fixed_scene():
    points = [p for p in sweep_points(QUICK) if p.sweep in ("focal_length", "principal_point")]
    assert len({p.settings.camera for p in points}) > 2
    scenes = [simulate(START, replace(p.settings, duration_s=0.1)).scene for p in points]
    for scene in scenes[1:]:
        np.testing.assert_array_equal(scene.plane_points, scenes[0].plane_points)
        np.testing.assert_array_equal(scene.offplane_points, scenes[0].offplane_points)


def test_a_run_that_ends_a_full_turn_round_has_no_orientation_error():
    result = simulate(
        np.array([0.0, -1.0, 2 * math.pi]), SimulationSettings(measurement="exact", duration_s=0.1)
    )
    assert result.final_orientation_error_deg[0] == pytest.approx(0.0, abs=0.01)
    wrapped = simulate(
        np.array([0.0, -1.0, math.radians(-359.5)]),
        SimulationSettings(measurement="exact", duration_s=0.1),
    )
    assert wrapped.final_orientation_error_deg[0] == pytest.approx(0.5, abs=0.01)

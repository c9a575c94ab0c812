"""A camera off the axle: the world images from the camera; the rederived law may know it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homovis.cli.main import main
from homovis.controllers.paper_law import Controller
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.model.camera import Camera, rotation
from homovis.model.scene import Plane
from homovis.model.truth import camera_pose, homography_of_pose
from homovis.model.world import step
from homovis.sim.simulation import SimulationSettings, simulate

FORWARD = (0.3, 0.0)  # (l_z, l_x) [m]


def test_the_camera_is_the_axle_plus_the_turned_offset():
    rng = np.random.default_rng(4)
    poses = np.column_stack(
        [rng.uniform(-5, 5, 50), rng.uniform(-20, -2, 50), rng.uniform(-1, 1, 50)]
    )
    forward, lateral = 0.3, -0.1
    offset = np.array([lateral, 0.0, forward])
    turned = np.einsum("kji,j->ki", rotation(poses[:, 2]), offset) - offset  # R^T offset - offset
    expected = np.column_stack(
        [poses[:, 0] + turned[:, 0], poses[:, 1] + turned[:, 2], poses[:, 2]]
    )
    np.testing.assert_allclose(camera_pose(poses, (forward, lateral)), expected, atol=1e-12)


def _outputs(pose, offset):
    H = homography_of_pose(camera_pose(pose, offset), Camera.from_focal_length(), Plane())
    return np.array([H[..., 0, 2], H[..., 2, 2]])


@pytest.mark.parametrize(("assumed", "exact"), [(FORWARD, True), ((0.0, 0.0), False)])
def test_the_aware_law_linearizes_the_offset_camera_and_the_unaware_does_not(assumed, exact):
    pose = np.array([[-3.0, -9.0, math.radians(12.0)]])
    h13, h33 = _outputs(pose, FORWARD)
    nu = np.array([4.0, -0.02])  # the auxiliary inputs asked for, eq. (10)
    law = Controller(law="rederived", camera_offset=assumed)
    v, omega, _ = law.command(h13, h33, pose[:, 2], nu[0], nu[1])
    dt = 1e-5
    rate = (_outputs(step("rigid", pose, v, omega, dt), FORWARD) - _outputs(pose, FORWARD)) / dt
    gap = np.abs(rate[:, 0] - nu)
    if exact:
        np.testing.assert_allclose(rate[:, 0], nu, rtol=1e-4, atol=1e-6)
    else:
        assert gap.max() > 1e-3  # the axle model misreads how the camera moves


# Measured final position errors [m] from the paper's four starts, exact measurements, 100 s,
# camera 0.3 m ahead of the axle (docs/adding-a-model.md quotes them); bounded within 2x.
AWARE = (1.39e-3, 1.04e-3, 3.1e-5, 2.5e-3)  # the axle's bearing held within 10 cm (default)
AWARE_NO_HOLD = (1.8e-4, 1.68e-2, 3e-5, 2.65e-3)
UNAWARE = (2.84e-2, 3.17e-2, 0.524, 4.31e-2)


@pytest.mark.parametrize(
    ("assumed", "hold_m", "measured"),
    [(None, 0.1, AWARE), (None, 0.0, AWARE_NO_HOLD), ((0.0, 0.0), 0.1, UNAWARE)],
    ids=["aware", "aware-no-hold", "unaware"],
)
def test_a_30_cm_forward_offset_with_and_without_the_law_knowing_it(assumed, hold_m, measured):
    """Aware (the offset model's L, the axle's bearing, held within 10 cm): every start within
    2.5 mm; without the hold one start stays 1.7 cm off; unaware (the axle-camera law):
    2.8-4.3 cm, and 0.52 m from (5, -15, 35 deg)."""
    law = Controller(law="rederived", camera_offset=assumed, axle_bearing_hold_m=hold_m)
    settings = SimulationSettings(
        controller=law,
        measurement="exact",
        camera_offset=FORWARD,
    )
    error = simulate(starts_array(PAPER_STARTS), settings).final_position_error_m
    for got, expected in zip(error, measured, strict=True):
        assert expected / 2 < got < 2 * expected


def test_on_the_axle_nothing_changes():
    starts = starts_array(PAPER_STARTS)
    plain = simulate(
        starts, SimulationSettings(controller=Controller(law="rederived"), measurement="exact")
    )
    zero = simulate(
        starts,
        SimulationSettings(
            controller=Controller(law="rederived", camera_offset=(0.0, 0.0)),
            measurement="exact",
            camera_offset=(0.0, 0.0),
        ),
    )
    np.testing.assert_array_equal(plain.pose, zero.pose)


def test_the_cli_takes_the_true_and_the_assumed_offsets(capsys):
    common = ["simulate", "--start", "-5", "-15", "5", "--measurement", "exact", "--duration", "5"]
    aware = ["--controller", "rederived", "--assumed-camera-offset", "0.3", "0"]
    assert main([*common, "--camera-offset", "0.3", *aware]) == 0
    assert main([*common, "--camera-offset", "0.3", "0", "1"]) == 2
    assert "takes LZ [LX]" in capsys.readouterr().err
    assert main([*common, "--controller", "published", "--assumed-camera-offset", "0.3"]) == 2

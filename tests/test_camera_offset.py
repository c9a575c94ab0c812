"""A camera off the axle: the world images from the camera; the rederived law may know it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homovis.camera import Camera, rotation
from homovis.cli import main
from homovis.controller import Controller
from homovis.experiments.closed_loop import PAPER_STARTS, starts_array
from homovis.scene import Plane
from homovis.simulation import SimulationSettings, simulate
from homovis.truth import camera_pose, homography_of_pose
from homovis.world import step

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


def test_a_30_cm_forward_offset_defeats_the_papers_design_even_when_the_law_knows_it():
    """One measured fact (exact measurements, 100 s): with the camera 0.3 m ahead of the axle
    the loop stops 2.8-4.3 cm from the target from three paper starts and fails from
    (5, -15, 35 deg), whether or not the law knows the offset; the trajectories steer the
    camera's bearing, but it is the axle that moves along the heading."""
    starts = starts_array(PAPER_STARTS)
    aware = simulate(
        starts,
        SimulationSettings(
            controller=Controller(law="rederived"), measurement="exact", camera_offset=FORWARD
        ),
    )
    error = aware.final_position_error_m
    near = [0, 1, 3]
    assert (error[near] > 0.028 / 2).all() and (error[near] < 0.043 * 2).all()
    assert error[2] > 0.5  # (5, -15, 35 deg): 1.86 m
    on_axle = simulate(
        starts, SimulationSettings(controller=Controller(law="rederived"), measurement="exact")
    )
    assert on_axle.final_position_error_m.max() < 1e-3


def test_the_cli_takes_the_true_and_the_assumed_offsets(capsys):
    common = ["simulate", "--start", "-5", "-15", "5", "--measurement", "exact", "--duration", "5"]
    aware = ["--controller", "rederived", "--assumed-camera-offset", "0.3", "0"]
    assert main([*common, "--camera-offset", "0.3", *aware]) == 0
    assert main([*common, "--camera-offset", "0.3", "0", "1"]) == 2
    assert "takes LZ [LX]" in capsys.readouterr().err
    assert main([*common, "--controller", "published", "--assumed-camera-offset", "0.3"]) == 2

"""Section IV-B's claim that det L does not vanish in the field of work, on a dense grid."""

from __future__ import annotations

import numpy as np
import pytest

from homovis import generated
from homovis.controllers.singularity import FIELD_OF_WORK, TARGET_BEHIND, scan


@pytest.mark.parametrize("model", ["printed", "rigid"])
def test_det_l_keeps_its_sign_in_the_field_of_work(model):
    result = scan(model, FIELD_OF_WORK)
    assert result.points > 1_000_000
    assert result.opposite_sign == 0, result
    assert result.min_relative_det > 0.5, result


@pytest.mark.parametrize("model", ["printed", "rigid"])
def test_det_l_crosses_zero_with_the_target_behind(model):
    """The paper's argument does not extend to z > 0: det L vanishes on the way to the plane.

    Recorded, not hidden: the crossing needs large headings and lies past half of the
    plane's depth on the target axis; the README quotes the full table.
    """
    result = scan(model, TARGET_BEHIND)
    assert result.opposite_sign > 0
    assert 0.5 < result.first_crossing < 1.0, result


def test_the_scan_counts_only_poses_in_front_of_the_plane():
    """Poses behind the plane are masked out; they must not inflate the denominator."""
    small = {"resolution": 9, "planes": [(-1.0, 5.0), (-0.3, 30.0)]}
    ahead, behind = scan("rigid", FIELD_OF_WORK, **small), scan("rigid", TARGET_BEHIND, **small)
    assert ahead.points == 2 * 18 * 9 * 9  # z < 0: every pose is in front
    z = np.linspace(*TARGET_BEHIND.z_m, 18)
    in_front = sum(int(np.count_nonzero(n_z * z + d > 0)) for n_z, d in small["planes"])
    assert behind.points == in_front * 9 * 9 < ahead.points


@pytest.mark.parametrize("model", ["printed", "rigid"])
def test_condition_11_has_the_sign_of_det_l(model):
    module = generated.MODELS[model]
    rng = np.random.default_rng(11)
    z = rng.uniform(-30, 20, 20000)
    phi, phi_t = rng.uniform(-0.7, 0.7, (2, 20000))
    n_z, d = -0.69, 15.0
    det = module.decoupling_determinant_pose(-z * np.tan(phi_t), z, phi, 600.0, n_z, d)
    condition = module.singularity_condition(z, phi, phi_t, n_z, d)
    # (11) is det L * cos(phi_t) * d / (-alpha_x n_z): same sign for |phi_t| < 90 deg.
    np.testing.assert_allclose(condition, det * np.cos(phi_t) * d / (-600.0 * n_z), rtol=1e-12)
    assert np.any(condition < 0) and np.any(condition > 0)

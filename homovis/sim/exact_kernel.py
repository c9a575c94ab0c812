"""One frame of ``ExactMeasurement`` compiled for a batch (Numba): every run's H and
epipoles from its camera pose in one call.

For each run the kernel evaluates the generated eq. (1) (``homovis.generated.homography
.homography_matrix``, compiled as it is) and the true epipoles (e_c = K (-R c) and e_t = K c,
unit norm, NaN where the norm is zero: at the target).  phi_t = -arctan(x / z) stays in NumPy
(``truth.target_bearing``, one vectorized call): Numba's arctan differs from NumPy's in the
last bit, and diverging runs of the paper's law amplify that into other failures and largest
commands in the report.  The NumPy twin is ``ExactMeasurement(compiled=False)``
(``homovis.model.truth``), which ``tests/sim/test_exact_kernel.py`` holds this to; the NumPy
path makes dozens of array temporaries per entry of H (what that cost, and what this saves:
docs/benchmarks.md, "The exact source, compiled").
"""

from __future__ import annotations

import numpy as np

from homovis.core.compiled import jit
from homovis.generated import homography

_homography_matrix = jit(homography.homography_matrix)


@jit
def _unit_into(v0: float, v1: float, v2: float, out: np.ndarray) -> None:
    """(v0, v1, v2) scaled to unit norm into ``out`` (3,); NaN where the norm is zero."""
    norm = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if norm > 0:
        out[0], out[1], out[2] = v0 / norm, v1 / norm, v2 / norm
    else:
        out[0] = out[1] = out[2] = np.nan


@jit
def _imaged_into(K: np.ndarray, v0: float, v2: float, out: np.ndarray) -> None:
    """K (v0, 0, v2), unit norm, into ``out`` (the epipoles of planar motion have y = 0)."""
    _unit_into(
        K[0, 0] * v0 + K[0, 2] * v2, K[1, 0] * v0 + K[1, 2] * v2, K[2, 0] * v0 + K[2, 2] * v2, out
    )


@jit
def exact_frame(
    runs: tuple[int, int], pose: np.ndarray, K: np.ndarray, plane: np.ndarray, out: tuple
) -> None:
    """Into ``out``: every run's exact outputs of this frame.

    Parameters
    ----------
    runs : tuple of int
        (first, stop) the runs this call fills.
    pose : numpy.ndarray
        (R, 3) camera poses: x [m], z [m], phi [rad].
    K : numpy.ndarray
        (3, 3) the true intrinsics [px].
    plane : numpy.ndarray
        (4,) n_x, n_y, n_z [-], d [m].
    out : tuple of numpy.ndarray
        (H (R, 3, 3), e_c (R, 3), e_t (R, 3)), written.
    """
    H, e_c, e_t = out
    intrinsics = (K[0, 0], K[1, 1], K[0, 2], K[1, 2], K[0, 1])
    for r in range(runs[0], runs[1]):
        x, z, phi = pose[r, 0], pose[r, 1], pose[r, 2]
        entries = _homography_matrix(x, z, phi, *intrinsics, plane[0], plane[1], plane[2], plane[3])
        h11, h12, h13, h21, h22, h23, h31, h32, h33 = entries  # a tuple: h22 is the literal 1
        H[r, 0, 0], H[r, 0, 1], H[r, 0, 2] = h11, h12, h13
        H[r, 1, 0], H[r, 1, 1], H[r, 1, 2] = h21, h22, h23
        H[r, 2, 0], H[r, 2, 1], H[r, 2, 2] = h31, h32, h33
        c, s = np.cos(phi), np.sin(phi)
        _imaged_into(K, -(c * x + s * z), -(c * z - s * x), e_c[r])  # -R c
        _imaged_into(K, x, z, e_t[r])

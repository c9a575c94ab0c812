"""The polar-coordinate regulator of ``decomposition`` and ``pose-oracle`` compiled for a batch
(Numba): every run's (v, omega) from its pose in one call.

The polar coordinates and the law are the generated ones (``homovis.generated.baselines``),
compiled as they are (``homovis.core.compiled``); this module adds the loop and the two limits
of ``PoseRegulator.command``, which stays the NumPy reference: at the target (rho = 0) psi is
taken as 0 and alpha as the wrapped -phi, and alpha = 0 exactly becomes the smallest positive
float, where sin(alpha) / alpha has its limit 1.  ``tests/controllers/test_compiled_steps.py``
holds the two to 1e-12 on recorded frames.
"""

from __future__ import annotations

import numpy as np

from homovis.core.compiled import jit
from homovis.generated import baselines

SETTINGS = ("k_rho", "k_alpha", "h_psi", "v_max")
K_RHO, K_ALPHA, H_PSI, V_MAX = range(len(SETTINGS))
TINY = float(np.finfo(float).tiny)

_polar = jit(baselines.polar_coordinates)
_law = jit(baselines.aicardi_law)


@jit
def regulate(pose: np.ndarray, s: np.ndarray, out: np.ndarray) -> None:
    """(v, omega) of the regulator at every run's pose, in place.

    Parameters
    ----------
    pose : numpy.ndarray
        (R, 3) axle poses x [m], z [m], phi [rad].
    s : numpy.ndarray
        The gains, in the order of ``SETTINGS``.
    out : numpy.ndarray
        (2, R) written: v [m/s], omega [rad/s].
    """
    for r in range(pose.shape[0]):
        rho, alpha, psi = _polar(pose[r, 0], pose[r, 1], pose[r, 2])
        if rho == 0.0:  # at the target: the target's axis, turn to the heading only
            psi = 0.0
            alpha = np.pi - np.mod(np.pi + pose[r, 2], 2.0 * np.pi)
        bounded = s[V_MAX] / rho  # inf at rho = 0 (IEEE division)
        gain = bounded if (bounded < s[K_RHO] or bounded != bounded) else s[K_RHO]
        if alpha == 0.0:
            alpha = TINY
        out[0, r], out[1, r] = _law(rho, alpha, psi, gain, s[K_ALPHA], s[H_PSI])

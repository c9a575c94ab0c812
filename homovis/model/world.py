"""The simulated robot: a unicycle that moves by the rigid or the printed model (Section III).

``rigid`` (default) is a real camera fixed on a real robot, looking along its
heading: x' = -v sin(phi).  ``printed`` is eq. (4) as printed: x' = +v sin(phi).
Both kinematics come from ``homovis.generated``.

Each control period the command (v, omega) is held (zero-order hold) and the
pose is advanced exactly: for both models the velocity is v times a fixed
rotation of (sin phi, cos phi), so over a step of length dt the displacement is
dt times the velocity evaluated at the mid-step heading phi + omega dt / 2, with
v scaled by sinc(omega dt / 2).
"""

from __future__ import annotations

import numpy as np

from homovis import generated
from homovis.core.validation import require_choice

# The worlds simulated: the models with the camera on the axle (no model constants).
WORLDS = tuple(name for name, constants in generated.MODEL_PARAMETERS.items() if not constants)


def step(world: str, pose: np.ndarray, v: np.ndarray, omega: np.ndarray, dt: float) -> np.ndarray:
    """The pose after ``dt`` seconds of constant (v, omega), exactly (zero-order hold: arcs).

    Parameters
    ----------
    world : str
        The kinematic model the robot moves by (``WORLDS``: ``rigid`` or ``printed``).
    pose : numpy.ndarray
        (..., 3) axle poses (x [m], z [m], phi [rad]).
    v : numpy.ndarray
        (...) speed [m/s].
    omega : numpy.ndarray
        (...) turn rate [rad/s].
    dt : float
        Duration [s].

    Returns
    -------
    numpy.ndarray
        (..., 3) the new poses.
    """
    require_choice("world", world, WORLDS)
    half_turn = 0.5 * omega * dt
    mid_heading = pose[..., 2] + half_turn
    x_dot, z_dot, phi_dot = generated.MODELS[world].state_derivative(
        mid_heading, v * np.sinc(half_turn / np.pi), omega
    )
    return pose + dt * np.stack(np.broadcast_arrays(x_dot, z_dot, phi_dot), -1)

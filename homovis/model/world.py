"""The simulated robot: a unicycle that moves by the rigid or the printed model (Section III).

``rigid`` (default) is a real camera fixed on a real robot, looking along its
heading: x' = -v sin(phi).  ``printed`` is eq. (4) as printed: x' = +v sin(phi).
Both kinematics come from ``homovis.generated``.

Each control period the command (v, omega) is held (zero-order hold) and the
pose is advanced exactly: for both models the velocity is v times a fixed
rotation of (sin phi, cos phi), so over a step of length dt the displacement is
dt times the velocity evaluated at the mid-step heading phi + omega dt / 2, with
v scaled by sinc(omega dt / 2).

The step is one compiled call (``_arcs``; NumPy's per-call overhead made the loop's pose update
cost about 20 times the arithmetic for one run), with the models' generated
``state_derivative`` and NumPy's ``sinc`` formula: the poses are those of the same arc written
in NumPy, to rounding (bit for bit on the project's machine; ``tests/sim/test_simulation.py``).
"""

from __future__ import annotations

import numpy as np

from homovis import generated
from homovis.core.compiled import jit, kernel_array
from homovis.core.validation import require_choice

# The worlds simulated: the models with the camera on the axle (no model constants).
WORLDS = tuple(name for name, constants in generated.MODEL_PARAMETERS.items() if not constants)
# The kernel's index of each world (a model added without constants must be added here).
_WORLD_INDEX = {"rigid": 0, "printed": 1}
if set(WORLDS) != set(_WORLD_INDEX):
    raise RuntimeError(f"the compiled step knows the worlds {sorted(_WORLD_INDEX)}, not {WORLDS}")
_rigid = jit(generated.rigid.state_derivative)
_printed = jit(generated.printed.state_derivative)


@jit
def _arcs(world: int, pose, v, omega, dt: float, out) -> None:
    """``step`` for (N, 3) poses and (N,) commands, into ``out`` (N, 3): the mid-step heading's
    velocity times sinc(omega dt / 2), as ``numpy.sinc`` computes it."""
    for r in range(pose.shape[0]):
        half_turn = 0.5 * omega[r] * dt
        mid_heading = pose[r, 2] + half_turn
        x = half_turn / np.pi
        y = np.pi * (1.0e-20 if x == 0 else x)  # numpy.sinc's guard of x = 0
        speed = v[r] * (np.sin(y) / y)
        if world == 0:
            x_dot, z_dot, phi_dot = _rigid(mid_heading, speed, omega[r])
        else:
            x_dot, z_dot, phi_dot = _printed(mid_heading, speed, omega[r])
        out[r, 0] = pose[r, 0] + dt * x_dot
        out[r, 1] = pose[r, 1] + dt * z_dot
        out[r, 2] = pose[r, 2] + dt * phi_dot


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
    pose = np.asarray(pose, dtype=float)
    leading = pose.shape[:-1]
    flat = kernel_array(pose.reshape(-1, 3))

    def per_pose(value) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.shape != leading:  # a scalar or a broadcast command (the loop's are per pose)
            array = np.broadcast_to(array, leading)
        return kernel_array(array.reshape(-1))

    moved = np.empty_like(flat)
    _arcs(_WORLD_INDEX[world], flat, per_pose(v), per_pose(omega), float(dt), moved)
    return moved.reshape(pose.shape)

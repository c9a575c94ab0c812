"""The continuous exact loop as python-control systems: robot and controller interconnected.

``phase_by_input_output_response`` is a phase solver for ``homovis.sim.casadi_loop.integrate``:
the robot is an ``nlsys`` with the world's generated kinematics (NumPy), the
controller a static ``nlsys`` that evaluates the phase's controller (eqs. 9-10 with
the desired trajectories, the same graph CasADi integrates), and
``input_output_response`` (SciPy's ``solve_ivp``) integrates their interconnection.
Agreement with CVODES is a check of both integrations
(``tests/controllers/test_sampled_design.py``).
"""

from __future__ import annotations

import control as ct
import numpy as np

from homovis import generated
from homovis.sim.casadi_loop import TOLERANCE, Phase

SOLVE_IVP_METHOD = "LSODA"


def robot_system(world: str) -> ct.NonlinearIOSystem:
    """The unicycle of ``world`` as a python-control system.

    Parameters
    ----------
    world : str
        The kinematic model.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs (v, omega); states = outputs (x, z, phi).
    """
    model = generated.MODELS[world]

    def rate(t, pose, command, params):
        return np.array(model.state_derivative(pose[2], command[0], command[1], xp=np), dtype=float)

    return ct.nlsys(
        rate,
        None,
        inputs=["v", "omega"],
        outputs=["x", "z", "phi"],
        states=["x", "z", "phi"],
        name="robot",
    )


def controller_system(phase: Phase) -> ct.NonlinearIOSystem:
    """A phase's controller as a static python-control system.

    Parameters
    ----------
    phase : Phase

    Returns
    -------
    control.NonlinearIOSystem
        The pose in, (v, omega) out.
    """

    def command(t, state, pose, params):
        # Non-finite commands become a stop, as in ``Controller.command``.  This also matters
        # to interconnect: it first evaluates the controller at a zero pose, where
        # phi_t = -atan(0 / 0), and 0 * NaN in its connection map would poison every signal.
        value = np.asarray(phase.command(t, pose, phase.values), dtype=float).ravel()
        return np.where(np.isfinite(value), value, 0.0)

    return ct.nlsys(
        None, command, inputs=["x", "z", "phi"], outputs=["v", "omega"], name="controller"
    )


def closed_loop_system(phase: Phase) -> ct.InterconnectedSystem:
    """Robot and controller connected by signal name; no external inputs.

    Parameters
    ----------
    phase : Phase

    Returns
    -------
    control.InterconnectedSystem
    """
    return ct.interconnect(
        [robot_system(phase.world), controller_system(phase)], inputs=[], outputs=["x", "z", "phi"]
    )


def phase_by_input_output_response(
    phase: Phase, grid: np.ndarray, pose: np.ndarray
) -> tuple[np.ndarray, str | None]:
    """Poses on ``grid`` from ``input_output_response``; a failed solve is reported, not hidden.

    Parameters
    ----------
    phase : Phase
        The phase to integrate.
    grid : numpy.ndarray
        Output times [s].
    pose : numpy.ndarray
        (3,) the pose at ``grid[0]``.

    Returns
    -------
    poses : numpy.ndarray
        (len(grid), 3).
    failure : str or None
    """
    try:
        response = ct.input_output_response(
            closed_loop_system(phase),
            grid,
            0,
            X0=pose,
            solve_ivp_method=SOLVE_IVP_METHOD,
            solve_ivp_kwargs={"rtol": TOLERANCE, "atol": TOLERANCE},
        )
    except (RuntimeError, ValueError) as error:
        return pose[None, :], f"input_output_response failed in phase {phase.number}: {error}"
    path = np.asarray(response.states).T
    finite = np.all(np.isfinite(path), axis=1)
    if not finite.all():
        cut = int(np.argmin(finite))
        return path[:cut], f"input_output_response diverged after t = {grid[cut - 1]:.2f} s"
    return path, None

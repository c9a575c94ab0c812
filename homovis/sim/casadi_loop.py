"""The exact-measurement closed loop in continuous time, as one CasADi ODE, and its Lyapunov check.

The controller sits inside the graph: h13, h33 from the generated eq. (1) of the
pose (true camera and plane), phi and phi_t = -arctan(x / z) from the pose, the
desired trajectories of ``homovis.generated.trajectories``, eq. (10), eq. (9),
and the world's kinematics.  ``casadi.integrator`` (CVODES) integrates it
piecewise over the three phases: the values the trajectories capture at t = 0 and
t = T1 become the next phase's parameters.  Only ``phi_t_rate = "none"`` has a
continuous-time counterpart (the other options filter sampled measurements).

Along the solution, V (eq. 12) and dV/dt (eq. 13, generated for the world's model)
are evaluated by CasADi.  For t <= T1 the references z_d, phi_d are the project's
definition (``derivation/trajectories.py``: the pose on the robot's current line to
the target where eq. 3 takes the desired values), with their rates by automatic
differentiation along the flow; for t > T1 they are 0, as in Table I.

A camera off the axle (``camera_offset``): the state stays the axle's pose; h13 and h33 are
eq. (1) at the camera's centre (generated ``offset.camera_centre``), and phi_t is the bearing
the controller steers by, as in the sampled loop: the camera's (measured from the epipoles),
or for the rederived law, which knows the offset, the axle's read from H (generated
``offset.state_from_outputs``).  The sampled loop holds that bearing within
``axle_bearing_hold_m`` of the target; this loop has no frames to hold it over.  V and dV/dt
are those of the axle's pose; phase 1's references are derived for a camera on the axle only,
so with an offset V and dV/dt are NaN there (``lyapunov_summary`` counts the rest).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace

import casadi
import numpy as np

from homovis import generated
from homovis.controllers.paper_law import Controller
from homovis.core.backends import call_named
from homovis.core.validation import InputError
from homovis.generated import trajectories as formulas
from homovis.generated.phase_logic import PHASES, PhaseSpec
from homovis.model.truth import homography_entries
from homovis.sim.simulation import SimulationSettings

TOLERANCE = 1e-10
# dV/dt above this counts as an increase of V; below it is integration noise.  V adds (z - z_d)^2
# [m^2] and (phi - phi_d)^2 [rad^2] as plain SI numbers (eq. 12), so dV/dt is in those units per s.
V_DOT_TOLERANCE = 1e-9
MAX_STEPS = 100_000  # per output interval; phi_t = -atan(x / z) turns fast near the target


@dataclass(frozen=True)
class ContinuousResult:
    """The continuous loop's solution on the output grid (K times).

    Parameters
    ----------
    t : numpy.ndarray
        (K,) [s].
    pose : numpy.ndarray
        (K, 3) x [m], z [m], phi [rad].
    v, omega : numpy.ndarray
        (K,) [m/s], [rad/s].
    V, V_dot : numpy.ndarray
        (K,) the Lyapunov function (12) and dV/dt along the flow (13).
    phase : numpy.ndarray of int
        (K,) the trajectory phase.
    failure : str or None
        Why the integration stopped before the end, if it did.
    """

    t: np.ndarray
    pose: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    V: np.ndarray
    V_dot: np.ndarray
    phase: np.ndarray
    failure: str | None = None  # why the integration stopped before the end, if it did

    def lyapunov_summary(self) -> dict[str, float | list[tuple[float, float]]]:
        """How V behaves along the run.

        Returns
        -------
        dict
            The fraction of output times where V does not increase (dV/dt <= V_DOT_TOLERANCE), the
            largest dV/dt, and the intervals where it increases.
        """
        checked = np.isfinite(self.V_dot)  # NaN: no references (module docstring)
        positive = checked & (self.V_dot > V_DOT_TOLERANCE)
        intervals, start = [], None
        for k, flag in enumerate(positive):
            if flag and start is None:
                start = self.t[k]
            if not flag and start is not None:
                intervals.append((float(start), float(self.t[k - 1])))
                start = None
        if start is not None:
            intervals.append((float(start), float(self.t[-1])))
        V_dot = np.where(checked, self.V_dot, -np.inf)
        return {
            "fraction_not_increasing": float(np.mean(~positive[checked])),
            "max_V_dot": float(V_dot.max()),
            "t_of_max_V_dot": float(self.t[int(V_dot.argmax())]),
            "positive_intervals_s": intervals,
        }


class _Loop:
    """The symbolic closed loop for one settings object."""

    def __init__(self, settings: SimulationSettings) -> None:
        if not isinstance(settings.controller, Controller):
            raise InputError(
                "the CasADi loop models the paper's laws only (published, rederived), got "
                f"{settings.controller.name!r}"
            )
        if settings.measurement != "exact":
            raise InputError("the CasADi loop models exact measurements only (measurement='exact')")
        if settings.trajectory.phi_t_rate != "none":
            raise InputError("the CasADi loop supports phi_t_rate='none' only")
        controller = settings.controller
        if controller.camera_offset is None and controller.law == "rederived":
            controller = replace(controller, camera_offset=settings.camera_offset)  # as start()
        self.settings, self.controller = settings, controller
        self.state = casadi.SX.sym("pose", 3)
        self.time = casadi.SX.sym("t")
        x, z, phi = (self.state[i] for i in range(3))
        camera, plane = settings.camera, settings.plane
        forward, lateral = settings.camera_offset
        self.offset = (forward, lateral) != (0.0, 0.0)
        c_x, c_z = x, z
        if self.offset:
            c_x, c_z = generated.offset.camera_centre(x, z, phi, lateral, forward, xp=casadi)
        entries = homography_entries(c_x, c_z, phi, camera, plane, xp=casadi)
        self.h13, self.h33, self.phi = entries[2], entries[8], phi
        self.phi_t = -casadi.atan(c_x / c_z)  # the camera's bearing, as the epipoles give it
        if controller.parameters:  # the axle's, read from H by the law that knows the offset
            x_hat, z_hat = controller.module.state_from_outputs(
                self.h13,
                self.h33,
                phi,
                controller.alpha_x,
                controller.n_z,
                controller.d,
                *controller.parameters,
                xp=casadi,
            )
            self.phi_t = -casadi.atan(x_hat / z_hat)
        self.model = generated.MODELS[settings.world]

    def phase(self, spec: PhaseSpec, captured: dict[str, casadi.SX], fallback: bool = False):
        """(h13_d, h33_d, h13_d_dot, h33_d_dot) of a phase of ``homovis.generated.phase_logic``:
        SX in t, the state and the ``captured`` parameters (the phi_t rate is left out)."""
        if spec.function is None:  # hold H = I
            return casadi.SX(0.0), casadi.SX(1.0), 0.0, 0.0
        o, alpha = self.settings.trajectory, self.controller.alpha_x
        namespace = {**captured, "t": self.time, "phi_t": self.phi_t, "T1": o.T1, "T2": o.T2}
        if o.g_t_source == "current":
            namespace["g_t"] = formulas.path_gain(self.phi_t, alpha, o.k_t, xp=casadi)[0]
        outputs = call_named(getattr(formulas, spec.function), namespace, xp=casadi)
        if fallback and spec.fallback is not None:  # see homovis.controllers.trajectories
            alternative = call_named(getattr(formulas, spec.fallback.function), namespace, casadi)
            outputs.update({name: alternative[name] for name in spec.fallback.replaces})
        return outputs["h13_d"], outputs["h33_d"], outputs.get("h13_d_dt", 0.0), outputs["h33_d_dt"]

    def closed_loop(self, desired):
        """(v, omega, pose rate) for the desired values of a phase."""
        controller = self.controller
        nu13, nu33 = controller.auxiliary_inputs(self.h13, self.h33, *desired[:2], *desired[2:])
        v, omega = controller.unguarded(self.h13, self.h33, self.phi, nu13, nu33, xp=casadi)
        rate = casadi.vertcat(*self.model.state_derivative(self.phi, v, omega, xp=casadi))
        return v, omega, rate

    def lyapunov(self, number: int, desired, rate, v, omega):
        """(V, dV/dt) as SX; references per the module docstring."""
        z, phi = self.state[1], self.state[2]
        camera, plane = self.settings.camera, self.settings.plane
        if number == 1 and self.offset:  # no phase-1 references for an offset camera
            return casadi.SX(np.nan), casadi.SX(np.nan)
        if number == 1:
            z_d, phi_d = formulas.lyapunov_references(
                desired[0], desired[1], self.phi_t, camera.alpha_x, plane.n_z, plane.d, xp=casadi
            )
            flow = casadi.vertcat(1.0, rate)
            arguments = casadi.vertcat(self.time, self.state)
            z_d_dot = casadi.mtimes(casadi.jacobian(z_d, arguments), flow)
            phi_d_dot = casadi.mtimes(casadi.jacobian(phi_d, arguments), flow)
        else:
            z_d = phi_d = z_d_dot = phi_d_dot = casadi.SX(0.0)
        V = generated.homography.lyapunov_function(z, phi, z_d, phi_d, xp=casadi)
        V_dot = self.model.lyapunov_rate(
            z, phi, v, omega, z_d, phi_d, z_d_dot, phi_d_dot, xp=casadi
        )
        return V, V_dot


@dataclass(frozen=True)
class Phase:
    """One phase of the continuous loop, ready for an integrator.

    Parameters
    ----------
    number : int
        The phase (``homovis.generated.phase_logic``).
    world : str
        The kinematic model.
    values : list of float
        Numeric values of the phase's parameters.
    dae : dict
        ``x`` (pose and time), ``p`` (parameters), ``ode`` (their rates): for
        ``casadi.integrator``.
    command : casadi.Function
        (t, pose, parameters) -> (v, omega): the controller alone.
    """

    number: int
    world: str
    values: list[float]  # numeric values of the phase's parameters
    dae: dict  # {"x": pose and time, "p": parameters, "ode": their rates}: for casadi.integrator
    command: casadi.Function  # (t, pose, parameters) -> (v, omega): the controller alone


def cvodes_phase(phase: Phase, grid: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, str | None]:
    """Poses on ``grid`` by CVODES in one call; if CVODES fails, again one output interval per
    call, to keep what was solved and say where it stopped.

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
        Why it stopped early, if it did.
    """
    options = {
        "abstol": TOLERANCE,
        "reltol": TOLERANCE,
        "max_num_steps": MAX_STEPS,
        "disable_internal_warnings": True,
    }
    whole = casadi.integrator(
        f"phase_{phase.number}", "cvodes", phase.dae, 0.0, grid[1:] - grid[0], options
    )
    try:
        solved = np.asarray(whole(x0=np.append(pose, grid[0]), p=phase.values)["xf"])
        return np.vstack([pose, solved[:3].T]), None
    except RuntimeError:
        pass
    solver = casadi.integrator(
        f"phase_{phase.number}", "cvodes", phase.dae, 0.0, grid[1] - grid[0], options
    )
    path = [pose]
    for t_begin in grid[:-1]:
        try:
            final = solver(x0=np.append(path[-1], t_begin), p=phase.values)["xf"]
        except RuntimeError as error:  # CVODES gave up: report where, keep what was solved
            code = re.search(r"CV_[A-Z_]+", str(error))
            reason = code.group(0) if code else "error"
            return np.array(
                path
            ), f"CVODES stopped ({reason}) after t = {t_begin:.2f} s in phase {phase.number}"
        path.append(np.asarray(final).ravel()[:3])
    return np.array(path), None


PhaseSolver = Callable[[Phase, np.ndarray, np.ndarray], tuple[np.ndarray, "str | None"]]


def integrate(
    start: np.ndarray | tuple[float, float, float],
    settings: SimulationSettings | None = None,
    output_period_s: float = 0.1,
    solve_phase: PhaseSolver = cvodes_phase,
) -> ContinuousResult:
    """Integrate the continuous exact-measurement loop from ``start``.

    The phases and what each captures on entering come from
    ``homovis.generated.phase_logic``.

    Parameters
    ----------
    start : array_like
        (3,) x [m], z [m], phi [rad].
    settings : SimulationSettings, optional
        The controller (the paper's law), trajectory options, world and duration.
    output_period_s : float
        Spacing of the output grid [s].
    solve_phase : callable
        Integrates one phase: CVODES (default), or ``homovis.sim.nlsys_loop``'s
        python-control ``input_output_response``.

    Returns
    -------
    ContinuousResult
    """
    settings = settings or SimulationSettings(measurement="exact")
    loop = _Loop(settings)
    o = settings.trajectory
    pose = np.asarray(start, dtype=float)
    duration = settings.duration_s
    h_of_pose = casadi.Function("outputs", [loop.state], [loop.h13, loop.h33, loop.phi_t])
    captured: dict[str, float] = {}
    pieces, failure, begin = [], None, 0.0
    for spec in PHASES:
        if spec.number > 1 and not duration > begin:
            break
        end = min(getattr(o, spec.until), duration) if spec.until else duration
        h13, h33, phi_t = (float(h) for h in h_of_pose(pose))
        measured = {"h13": h13, "h33": h33, "phi_t": phi_t}
        captured.update({name: measured[source] for name, source in spec.captures})
        if spec.number == 1:  # g_t from phi_t(0), as the sampled loop's default
            path = formulas.path_gain(captured["phi_t_0"], loop.controller.alpha_x, o.k_t)
            captured["g_t"] = float(path[0])
        phase, along = _phase(loop, spec, captured)
        grid = _grid(begin, end, output_period_s)
        path, failure = solve_phase(phase, grid, pose)
        grid = grid[: len(path)]
        evaluated = np.array(
            [[float(a) for a in along(t, p, phase.values)] for t, p in zip(grid, path, strict=True)]
        )
        pieces.append((grid, path, evaluated, spec.number))
        pose = path[-1]
        if failure:
            break
        begin = end
    return _joined(pieces, failure)


def _phase(loop: _Loop, spec: PhaseSpec, captured: dict[str, float]):
    """The phase's ODE and command with the captured values as parameters, and the function
    giving (v, omega, V, dV/dt) along it."""
    o = loop.settings.trajectory
    names, values = list(captured), list(captured.values())
    parameters = casadi.SX.sym("p", len(values))
    fallback = spec.fallback is not None and bool(
        abs(captured[spec.fallback.captured]) < getattr(o, spec.fallback.below)
    )
    desired = loop.phase(spec, {name: parameters[i] for i, name in enumerate(names)}, fallback)
    v, omega, rate = loop.closed_loop(desired)
    V, V_dot = loop.lyapunov(spec.number, desired, rate, v, omega)
    arguments = [loop.time, loop.state, parameters]
    phase = Phase(
        spec.number,
        loop.settings.world,
        values,
        {
            "x": casadi.vertcat(loop.state, loop.time),
            "p": parameters,
            "ode": casadi.vertcat(rate, 1.0),
        },
        casadi.Function("command", arguments, [v, omega]),
    )
    return phase, casadi.Function("along", arguments, [v, omega, V, V_dot])


def _joined(pieces: list, failure: str | None) -> ContinuousResult:
    """One result from the phases' pieces (each piece's first sample is the previous last)."""
    t = np.concatenate([g if i == 0 else g[1:] for i, (g, _, _, _) in enumerate(pieces)])
    paths = np.concatenate([p if i == 0 else p[1:] for i, (_, p, _, _) in enumerate(pieces)])
    series = np.concatenate([e if i == 0 else e[1:] for i, (_, _, e, _) in enumerate(pieces)])
    phase_of = np.concatenate(
        [np.full(len(g) - (i > 0), n) for i, (g, _, _, n) in enumerate(pieces)]
    )
    return ContinuousResult(
        t, paths, series[:, 0], series[:, 1], series[:, 2], series[:, 3], phase_of, failure
    )


def _grid(begin: float, end: float, period: float) -> np.ndarray:
    count = max(1, int(round((end - begin) / period)))
    return np.linspace(begin, end, count + 1)

"""The exact closed loop over 100 s: CasADi (CVODES) vs scipy solve_ivp vs python-control.

Run: ``python benchmarks/bench_closed_loop_integrators.py``.  Same system (the rederived
law from (-5, -15, 5 deg), phases as in ``homovis.sim.casadi_loop``), same tolerance (1e-10),
same output grid (0.1 s); only the time spent integrating is counted, medians of 5 runs,
and each result is compared with CVODES's.
"""

from __future__ import annotations

import platform
import statistics
import time

import casadi
import control
import numpy as np
import scipy
from scipy.integrate import solve_ivp

from homovis.controllers.paper_law import Controller
from homovis.experiments.closed_loop import FIG4_START
from homovis.sim.casadi_loop import TOLERANCE, Phase, cvodes_phase, integrate
from homovis.sim.nlsys_loop import SOLVE_IVP_METHOD, phase_by_input_output_response
from homovis.sim.simulation import SimulationSettings


def phase_by_solve_ivp(phase: Phase, grid: np.ndarray, pose: np.ndarray):
    """The phase's CasADi right-hand side, integrated by SciPy directly."""
    rate = casadi.Function("rate", [phase.dae["x"], phase.dae["p"]], [phase.dae["ode"]])

    def rhs(t, state):
        return np.asarray(rate(np.append(state, t), phase.values)).ravel()[:3]

    solution = solve_ivp(
        rhs,
        (grid[0], grid[-1]),
        pose,
        method=SOLVE_IVP_METHOD,
        t_eval=grid,
        rtol=TOLERANCE,
        atol=TOLERANCE,
    )
    return solution.y.T, None if solution.success else solution.message


def timed(solver):
    spent = [0.0]

    def wrapper(phase, grid, pose):
        began = time.perf_counter()
        result = solver(phase, grid, pose)
        spent[0] += time.perf_counter() - began
        return result

    return wrapper, spent


def main() -> None:
    settings = SimulationSettings(controller=Controller(law="rederived"), measurement="exact")
    solvers = {
        "CasADi integrator (CVODES)": cvodes_phase,
        f"scipy solve_ivp ({SOLVE_IVP_METHOD})": phase_by_solve_ivp,
        f"python-control input_output_response ({SOLVE_IVP_METHOD})": (
            phase_by_input_output_response
        ),
    }
    reference = integrate(FIG4_START, settings)
    rows = []
    for name, solver in solvers.items():
        times = []
        for _ in range(5):
            wrapped, spent = timed(solver)
            result = integrate(FIG4_START, settings, solve_phase=wrapped)
            times.append(spent[0])
        gap = float(np.abs(result.pose - reference.pose).max())
        rows.append((name, statistics.median(times), gap))
    base = rows[0][1]
    print(
        f"# Closed-loop integrators\n\n{platform.machine()}, Python {platform.python_version()}, "
        f"CasADi {casadi.__version__}, SciPy {scipy.__version__}, "
        f"python-control {control.__version__}\n"
    )
    print("| integrator | time for 100 s | ratio to CasADi | largest pose difference to CVODES |")
    print("|---|---|---|---|")
    for name, seconds, gap in rows:
        print(f"| {name} | {seconds * 1e3:.1f} ms | {seconds / base:.1f} | {gap:.1e} m |")


if __name__ == "__main__":
    main()

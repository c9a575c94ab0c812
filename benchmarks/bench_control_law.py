"""Generated control law (eq. 9) against sympy.lambdify of the unsimplified expressions.

Run: ``python benchmarks/bench_control_law.py``.  Both sides are timed in the same
run on the same inputs; the table reports medians over repeats and the ratio.
Needs the ``derive`` extra (SymPy) for the lambdify side only.
"""

from __future__ import annotations

import math
import platform
import statistics
import timeit

import numpy as np
import sympy as sp

from derivation import linearization as lin
from derivation.kinematics import MODELS
from derivation.perception import controlled_outputs
from derivation.symbols import alpha_x, d, h13, h33, n_z, nu13, nu33, omega, phi, v, x, z
from homovis import generated

ARGS = (h13, h33, phi, nu13, nu33, alpha_x, n_z, d)
N_VECTOR = 1_000_000


def unsimplified_control_law(model):
    """(v, omega) = L^-1 nu built without any simplification: chain rule, solve, inverse."""
    rates = sp.Matrix(controlled_outputs()).jacobian(sp.Matrix([x, z, phi])) * sp.Matrix(
        model.state_derivative
    )
    L = rates.jacobian(sp.Matrix([v, omega])).subs(lin.pose_from_outputs())
    return list(L.inv(method="ADJ") * sp.Matrix([nu13, nu33]))


def generated_control_law(module, xp):
    parts = module.control_law_parts

    def control(*args):
        det_l, v_scaled, omega_scaled = parts(*args, xp=xp)
        return v_scaled / det_l, omega_scaled / det_l

    return control


def median_time(statement, number, repeat=7):
    return statistics.median(timeit.repeat(statement, number=number, repeat=repeat)) / number


def main() -> None:
    rng = np.random.default_rng(0)
    scalar = (120.0, 1.1, 0.1, 0.8, 0.02, 600.0, -0.69, 15.0)
    vector = (
        rng.uniform(-300, 300, N_VECTOR),
        rng.uniform(0.5, 1.5, N_VECTOR),
        rng.uniform(-0.6, 0.6, N_VECTOR),
        rng.uniform(-5, 5, N_VECTOR),
        rng.uniform(-0.1, 0.1, N_VECTOR),
        600.0,
        -0.69,
        15.0,
    )
    print(
        f"# Control-law benchmark ({platform.processor() or platform.machine()}, "
        f"numpy {np.__version__}, sympy {sp.__version__})\n"
    )
    print("| model | case | generated | lambdify (unsimplified) | speed-up |")
    print("|---|---|---|---|---|")
    for model in (m for m in MODELS if m.in_paper):  # the laws the runtime compares
        module = generated.MODELS[model.name]
        exprs = unsimplified_control_law(model)
        lambdified_math = sp.lambdify(ARGS, exprs, modules="math")
        lambdified_numpy = sp.lambdify(ARGS, exprs, modules="numpy")
        ours_math = generated_control_law(module, math)
        ours_numpy = generated_control_law(module, np)
        # Same answer first, then time.
        assert np.allclose(ours_math(*scalar), lambdified_math(*scalar), rtol=1e-10)
        assert np.allclose(
            np.array(ours_numpy(*vector)), np.array(lambdified_numpy(*vector)), rtol=1e-8
        )
        t_ours = median_time(lambda f=ours_math: f(*scalar), 20000)
        t_lamb = median_time(lambda f=lambdified_math: f(*scalar), 20000)
        print(
            f"| {model.name} | one scalar call | {t_ours * 1e6:.2f} µs | {t_lamb * 1e6:.2f} µs |"
            f" {t_lamb / t_ours:.1f}x |"
        )
        t_ours = median_time(lambda f=ours_numpy: f(*vector), 1, repeat=5) / N_VECTOR
        t_lamb = median_time(lambda f=lambdified_numpy: f(*vector), 1, repeat=5) / N_VECTOR
        print(
            f"| {model.name} | 10^6 states, per state | {t_ours * 1e9:.1f} ns |"
            f" {t_lamb * 1e9:.1f} ns | {t_lamb / t_ours:.1f}x |"
        )


if __name__ == "__main__":
    main()

"""Shared fixtures: random points in the paper's field of work, the command line run in the
test's own process."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Sequence

import numpy as np
import pytest

# Sampling ranges per argument name of the generated functions (SI units, px).
FIELD_OF_WORK = {
    "x": (-10.0, 10.0),
    # the observer's state: (n_z / d) x, (n_z / d) z with n_z / d < 0 and z < 0, and one period
    "x_s": (-0.5, 0.5),
    "z_s": (0.05, 1.4),
    "c_s": (-0.2, -0.02),
    "chord": (-0.1, 0.1),
    "turn": (-0.05, 0.05),
    "z": (-30.0, -1.0),
    "phi": (-np.deg2rad(40), np.deg2rad(40)),
    "phi_t": (-np.deg2rad(40), np.deg2rad(40)),
    "v": (-1.0, 1.0),
    "l_x": (-0.3, 0.3),  # camera offset from the axle [m]
    "l_z": (-0.2, 0.6),
    "omega": (-0.5, 0.5),
    "alpha_x": (300.0, 1200.0),
    "alpha_y": (300.0, 1200.0),
    "x0": (-50.0, 50.0),
    "y0": (-50.0, 50.0),
    "skew": (-2.0, 2.0),
    "n_x": (-0.5, 0.5),
    "n_y": (-0.5, 0.5),
    "n_z": (-1.0, -0.3),
    "d": (5.0, 30.0),
    "h13": (-600.0, 600.0),
    "h33": (0.3, 2.0),
    "nu13": (-20.0, 20.0),
    "nu33": (-0.5, 0.5),
    "z_d": (-30.0, 0.0),
    "phi_d": (-0.7, 0.7),
    "z_d_dot": (-1.0, 1.0),
    "phi_d_dot": (-0.2, 0.2),
    "t": (0.0, 100.0),
    "T1": (20.0, 50.0),
    "T2": (60.0, 100.0),
    "h13_0": (-600.0, 600.0),
    "h33_0": (0.3, 2.0),
    "g_t": (-400.0, 400.0),
    "k_t": (0.5, 3.0),
    "h13_T1": (-300.0, 300.0),
    "phi_t_T1": (0.05, 0.7),
    # acos in the Lyapunov references needs |sin phi_t| <= sqrt((h13_d/alpha_x)^2 + h33_d^2)
    "h13_d": (-300.0, 300.0),
    "h33_d": (0.8, 2.0),
    # the baselines (derivation/baselines.py): polar coordinates, epipole angles, gains
    "rho": (0.01, 30.0),
    "alpha": (-np.pi, np.pi),
    "psi": (-np.pi, np.pi),
    "k_rho": (0.01, 1.0),
    "k_alpha": (0.01, 1.0),
    "h_psi": (0.1, 5.0),
    "a_c": (-np.deg2rad(80), np.deg2rad(80)),
    "a_t": (-np.deg2rad(80), np.deg2rad(80)),
    "k_c": (0.1, 2.0),
    "k_s": (0.1, 2.0),
    "lambda_t": (0.2, 3.0),
    "k_v": (0.1, 3.0),
    "k_phi": (0.1, 2.0),
    # the extended controller (derivation/extended.py)
    "v_max": (0.1, 1.0),
    "omega_f": (0.05, 0.3),
    "omega_c": (0.05, 0.3),
    "ell": (1.0, 5.0),
    "phi_max": (0.2, 1.2),
    "kappa": (0.2, 2.0),
    "phi_lim": (0.2, 1.2),
    "k_z": (0.1, 1.0),
    "k_13": (0.1, 1.0),
    "k_33": (0.05, 0.5),
    "k_h": (0.2, 2.0),
    # the car (derivation/car.py) and its controller (derivation/extended_car.py)
    "delta": (-np.deg2rad(35), np.deg2rad(35)),
    "wheelbase": (0.5, 3.0),
    "curvature": (-0.6, 0.6),
    "curvature_max": (0.1, 0.6),
    "direction": (-1.0, 1.0),
    "k_e": (0.1, 0.6),
    "k_psi": (0.2, 2.0),
    "x_hat": (-10.0, 10.0),
    "z_hat": (-30.0, 30.0),
    "view_margin": (0.2, 0.8),
}


def sample(names, n, seed):
    """n random values for each argument name, uniform over FIELD_OF_WORK."""
    rng = np.random.default_rng(seed)
    return {name: rng.uniform(*FIELD_OF_WORK[name], size=n) for name in names}


@pytest.fixture
def field_sample():
    return sample


def _run_homovis(argv: Sequence[str]) -> tuple[int, str]:
    """The exit code of ``homovis ARGV`` run through ``main`` in this process and what it wrote
    to standard error (standard output is dropped); any exception other than argparse's
    SystemExit propagates (a traceback: the test fails)."""
    from homovis.cli.main import main

    error = io.StringIO()
    with contextlib.redirect_stderr(error), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(list(argv))
        except SystemExit as stop:
            code = stop.code if isinstance(stop.code, int) else 2
    return code, error.getvalue()


@pytest.fixture(scope="session")
def run_homovis():
    """``homovis ARGV`` in this process: (exit code, standard error)."""
    return _run_homovis


# The derivation's caches live in one process and deriving everything costs about 25 s: every
# test of the derivation runs on one xdist worker (--dist loadgroup), which derives once.
DERIVATION_TESTS = "tests/derivation/"

# The longest files first.  With two workers the long studies then start at once and the short
# tests fill in around them; collected in name order, a long group that starts last leaves the
# other worker idle at the end of the run.
LONG_FIRST = (
    "tests/end_to_end/test_reproduce.py",
    "tests/end_to_end/test_docs.py",
    DERIVATION_TESTS,  # one group: the derivation and every test of it
    "tests/end_to_end/test_notebooks.py",
    "tests/images/test_tracking.py",
)


def pytest_collection_modifyitems(config, items):
    def rank(item) -> int:
        return next(
            (k for k, p in enumerate(LONG_FIRST) if item.nodeid.startswith(p)), len(LONG_FIRST)
        )

    items.sort(key=rank)  # stable: the rest keeps its order
    for item in items:
        if item.nodeid.startswith(DERIVATION_TESTS):
            item.add_marker(pytest.mark.xdist_group("derivation"))

"""Every bad-input and run-time fault case, run for real; ``python -m homovis.experiments.faults``
prints the Markdown table quoted in docs/reliability.md (the behaviour column is what happened)."""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Callable, Sequence

import numpy as np

from homovis.controllers.paper_law import Controller, Status
from homovis.controllers.trajectories import TrajectoryOptions
from homovis.experiments.closed_loop import FIG4_START
from homovis.model.camera import Camera
from homovis.model.scene import Plane, make_scene
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import SimulationSettings, simulate
from homovis.vision.homography import dlt, normalize_by_h22


def _raises(action: Callable[[], object]) -> str:
    try:
        action()
    except ValueError as error:  # InputError and DegenerateMatchesError are ValueErrors
        return f"`{type(error).__name__}`: {error}"
    return "no error (unexpected)"


CliRunner = Callable[[Sequence[str]], tuple[int, str]]
"""Runs ``homovis`` with these arguments: (exit code, what it wrote to standard error)."""


def run_in_a_new_process(arguments: Sequence[str]) -> tuple[int, str]:
    """``python -m homovis.cli.main ARGUMENTS`` as a user would run it (about 1.5 s each).

    Parameters
    ----------
    arguments : sequence of str
        The command line after ``homovis``.

    Returns
    -------
    tuple
        (exit code, standard error).
    """
    done = subprocess.run(
        [sys.executable, "-m", "homovis.cli.main", *arguments], capture_output=True, text=True
    )
    return done.returncode, done.stderr


def _described(outcome: tuple[int, str]) -> str:
    returncode, stderr = outcome
    lines = stderr.strip().splitlines()
    return f"exit {returncode}, {len(lines)} line: `{lines[-1] if lines else ''}`"


def _statuses(result, run: int = 0) -> str:
    codes = result.status[:, run]
    counts = {Status(c).name: int((codes == c).sum()) for c in np.unique(codes) if c != Status.OK}
    return ", ".join(f"{name} × {n}" for name, n in counts.items()) or "none"


def bad_input_cases(
    command_line: bool = True, run_cli: CliRunner = run_in_a_new_process
) -> list[tuple[str, str]]:
    """Configuration errors at the Python and CLI boundaries, and what happens.

    Parameters
    ----------
    command_line : bool
        Include the command-line cases.
    run_cli : callable
        How each command line is run (default: a new Python process each, as a user would;
        the test suite runs them in its own process).

    Returns
    -------
    list of tuple of str
        (case, observed behaviour).
    """
    cases = [
        ("T2 <= T1", _raises(lambda: TrajectoryOptions(T1=40.0, T2=30.0))),
        ("T1 <= 0", _raises(lambda: TrajectoryOptions(T1=0.0))),
        ("gain k13 <= 0", _raises(lambda: Controller(k13=0.0))),
        ("k_t <= 0", _raises(lambda: TrajectoryOptions(k_t=-1.0))),
        ("velocity limit <= 0", _raises(lambda: Controller(v_max=0.0))),
        ("focal length <= 0", _raises(lambda: Camera.from_focal_length(0.0))),
        ("focal length 1e9 mm", _raises(lambda: Camera.from_focal_length(1e9))),
        ("gain k13 = 1e9", _raises(lambda: Controller(k13=1e9))),
        ("image width <= 0", _raises(lambda: Camera(600.0, 600.0, width=0))),
        ("|n| != 1", _raises(lambda: Plane((0.0, 0.0, -0.5), 15.0))),
        ("d <= 0", _raises(lambda: Plane(d=0.0))),
        ("sigma < 0", _raises(lambda: SimulationSettings(sigma_px=-0.1))),
        ("3 plane points", _raises(lambda: make_scene(Camera.from_focal_length(), plane_points=3))),
        ("start pose with NaN", _raises(lambda: simulate((1.0, math.nan, 0.0)))),
        ("start pose of 2 numbers", _raises(lambda: simulate((1.0, 2.0)))),  # type: ignore[arg-type]
        ("wheelbase 0", _raises(lambda: Vehicle("car", wheelbase_m=0.0))),
    ]
    return cases + _command_line_cases(run_cli) if command_line else cases


def _command_line_cases(run_cli: CliRunner) -> list[tuple[str, str]]:
    """The bad inputs of ``homovis simulate``, each run by ``run_cli``."""

    def _cli(*arguments: str) -> str:
        return _described(run_cli(arguments))

    return [
        ("CLI: `--start 1 2`", _cli("simulate", "--start", "1", "2")),
        ("CLI: `--start a b c`", _cli("simulate", "--start", "a", "b", "c")),
        ("CLI: `--noise -1`", _cli("simulate", "--start", "-5", "-15", "5", "--noise", "-1")),
        (
            "CLI: `--plane-points 100000000`",
            _cli("simulate", "--start", "-5", "-15", "5", "--plane-points", "100000000"),
        ),
        (
            "CLI: `--gains 0 0.2`",
            _cli("simulate", "--start", "-5", "-15", "5", "--gains", "0", "0.2"),
        ),
        (
            "CLI: `--switch-times 40 30`",
            _cli("simulate", "--start", "-5", "-15", "5", "--switch-times", "40", "30"),
        ),
        (
            "CLI: `--settings missing.json`",
            _cli("simulate", "--start", "-5", "-15", "5", "--settings", "missing.json"),
        ),
        (
            "CLI: `--json missing/run.json`",
            _cli("simulate", "--start", "-5", "-15", "5", "--json", "missing/run.json"),
        ),
        (
            "CLI: `--plot run.xyz`",
            _cli("simulate", "--start", "-5", "-15", "5", "--plot", "run.xyz"),
        ),
        (
            "CLI: `--record run.db3`",
            _cli("simulate", "--start", "-5", "-15", "5", "--record", "run.db3"),
        ),
        (
            "CLI: `--camera missing.yaml`",
            _cli("simulate", "--start", "-5", "-15", "5", "--camera", "missing.yaml"),
        ),
        (
            "CLI: `--wrong-matches 2`",
            _cli("simulate", "--start", "-5", "-15", "5", "--wrong-matches", "2"),
        ),
        (
            "CLI: `--vehicle car` (the paper's law)",
            _cli("simulate", "--start", "-5", "-15", "5", "--vehicle", "car"),
        ),
        (
            "CLI: `--vehicle car --max-steer 90`",
            _cli(
                "simulate",
                *("--start", "-5", "-15", "5", "--controller", "extended-car"),
                *("--vehicle", "car", "--max-steer", "90"),
            ),
        ),
        (
            "CLI: `--observer ekf --camera-offset 0.3`",
            _cli(
                "simulate",
                "--start",
                "-5",
                "-15",
                "5",
                "--observer",
                "ekf",
                "--camera-offset",
                "0.3",
            ),
        ),
    ]


def fault_cases() -> list[tuple[str, str]]:
    """Faults while running, and what happens.

    Returns
    -------
    list of tuple of str
        (case, observed behaviour).
    """
    controller = Controller()
    v, omega, status = controller.command(
        np.array([10.0, np.nan]), np.array([0.0, 1.0]), 0.0, 1.0, 0.01
    )
    rows = [
        (
            "det L = 0 (h33 = 0)",
            f"status {Status(status[0]).name}, command ({v[0]:g}, {omega[0]:g})",
        ),
        ("NaN measurement", f"status {Status(status[1]).name}, command ({v[1]:g}, {omega[1]:g})"),
        (
            "3 matches for the DLT",
            _raises(lambda: dlt(np.zeros((3, 2)) + [[0, 0], [1, 0], [0, 1]], np.eye(3)[:, :2])),
        ),
        (
            "collinear matches",
            _raises(
                lambda: dlt(
                    np.outer(np.arange(6.0), [1.0, 1.0]), np.outer(np.arange(6.0), [2.0, 1.0])
                )
            ),
        ),
        ("H with h22 = 0", _raises(lambda: normalize_by_h22(np.diag([1.0, 0.0, 1.0])))),
    ]
    start = np.asarray(FIG4_START)
    bad = simulate(start, SimulationSettings(bad_frames=(100, 101, 102)))
    rows.append(
        (
            "3 frames of all-wrong matches (t = 10.0-10.2 s)",
            f"{_statuses(bad)}; robot stops for those frames, then goes on: final error "
            f"{bad.final_position_error_m[0] * 100:.2f} cm ({bad.final_status[0]})",
        )
    )
    away = simulate(np.array([5.0, -15.0, math.radians(-60.0)]), SimulationSettings())
    rows.append(
        (
            "scene out of view (start heading -60° at x = 5 m)",
            f"{_statuses(away)}; fraction of points in view at start "
            f"{away.fraction_in_view[0, 0]:.2f}; "
            f"robot never moves: final status {away.final_status[0]}",
        )
    )
    noisy = simulate(start, SimulationSettings(sigma_px=0.3, seed=1))
    rows.append(
        (
            "too little parallax near the target (sigma 0.3 px)",
            f"{_statuses(noisy)} (phi from H's first column, phi_t held; the command goes on); "
            "final error "
            f"{noisy.final_position_error_m[0] * 100:.2f} cm",
        )
    )
    reached = simulate(start, SimulationSettings(target_tolerance=(0.5, 1e-3)))
    rows.append(
        (
            "target reached (|h13| < 0.5 px, |h33 - 1| < 1e-3 after T2)",
            f"{_statuses(reached)}; stops at {reached.final_position_error_m[0] * 100:.2f} cm",
        )
    )
    limited = simulate(
        start, SimulationSettings(controller=Controller(v_max=0.2, omega_max=math.radians(2.0)))
    )
    free = simulate(start, SimulationSettings())
    rows.append(
        (
            "velocity limits v_max = 0.2 m/s, omega_max = 2 deg/s",
            f"largest |v| {np.abs(limited.v).max():.3f} m/s (unlimited "
            f"{np.abs(free.v).max():.3f}), largest |omega| "
            f"{math.degrees(np.abs(limited.omega).max()):.2f} deg/s (unlimited "
            f"{math.degrees(np.abs(free.omega).max()):.2f}); final error "
            f"{limited.final_position_error_m[0] * 100:.2f} cm",
        )
    )
    return rows


def markdown(rows: list[tuple[str, str]]) -> str:
    """A two-column Markdown table.

    Parameters
    ----------
    rows : list of tuple of str
        (case, observed behaviour).

    Returns
    -------
    str
    """
    lines = ["| case | observed behaviour |", "|---|---|"]
    for case, behaviour in rows:
        cells = [text.replace("|", "\\|") for text in (case, behaviour)]
        lines.append(f"| {cells[0]} | {cells[1]} |")
    return "\n".join(lines)


def main() -> None:
    """Print both tables (``python -m homovis.experiments.faults``; docs/reliability.md)."""
    print(
        "Bad input:\n\n"
        + markdown(bad_input_cases())
        + "\n\nRun-time faults:\n\n"
        + markdown(fault_cases())
    )


if __name__ == "__main__":
    main()

"""Command line: ``homovis simulate`` (one closed loop), ``homovis reproduce`` (the figures).

Bad input exits with code 2 and a one-line message naming the parameter, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from homovis.camera import Camera
from homovis.controller import Controller
from homovis.desired_trajectories import TrajectoryOptions
from homovis.simulation import SimulationResult, SimulationSettings, simulate
from homovis.validation import InputError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) instead of usage text."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def _simulate_parser(commands) -> None:
    parser = commands.add_parser("simulate", help="run one closed loop and print the final pose")
    parser.add_argument(
        "--start",
        nargs=3,
        type=float,
        metavar=("X", "Z", "PHI_DEG"),
        required=True,
        help="start pose: x [m], z [m], heading [deg]",
    )
    parser.add_argument(
        "--noise", type=float, default=0.0, metavar="PX", help="pixel noise sigma [px]"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the image noise")
    parser.add_argument("--controller", choices=("published", "rederived"), default="published")
    parser.add_argument("--world", choices=("rigid", "printed"), default="rigid")
    parser.add_argument("--measurement", choices=("exact", "image"), default="image")
    parser.add_argument("--duration", type=float, default=100.0, metavar="S", help="duration [s]")
    parser.add_argument(
        "--period",
        type=float,
        default=None,
        metavar="S",
        help="control period [s] (default 0.1: 10 frames per second)",
    )
    parser.add_argument(
        "--gains",
        nargs=2,
        type=float,
        metavar=("K13", "K33"),
        default=(1.0, 0.2),
        help="tracking gains of eq. (10) [1/s]",
    )
    parser.add_argument(
        "--switch-times",
        nargs=2,
        type=float,
        metavar=("T1", "T2"),
        default=(40.0, 80.0),
        help="phase switch times of Section IV-C [s]",
    )
    parser.add_argument("--kt", type=float, default=1.5, help="path curvature k_t")
    parser.add_argument(
        "--focal-length",
        type=float,
        default=6.0,
        metavar="MM",
        help="true focal length [mm] (the controller assumes 6 mm)",
    )
    parser.add_argument("--plane-points", type=int, default=100, metavar="N")
    parser.add_argument("--offplane-points", type=int, default=40, metavar="N")
    parser.add_argument(
        "--vmax", type=float, default=math.inf, metavar="M_PER_S", help="speed limit [m/s]"
    )
    parser.add_argument(
        "--wmax", type=float, default=math.inf, metavar="DEG_PER_S", help="turn-rate limit [deg/s]"
    )
    parser.add_argument(
        "--latency", type=int, default=0, metavar="FRAMES", help="frames of latency"
    )
    parser.add_argument("--json", type=Path, metavar="FILE", help="write the result as JSON")
    parser.add_argument("--plot", type=Path, metavar="FILE", help="write Fig. 4-style panels (PNG)")


def _reproduce_parser(commands) -> None:
    parser = commands.add_parser(
        "reproduce", help="run the paper's experiments, write figures and report"
    )
    parser.add_argument("--out", type=Path, default=Path("results"), metavar="DIR")
    parser.add_argument("--quick", action="store_true", help="fewer seeds and sweep points")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="homovis", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _simulate_parser(commands)
    _reproduce_parser(commands)
    return parser


def run_simulate(arguments: argparse.Namespace) -> dict:
    x, z, phi_deg = arguments.start
    if not all(math.isfinite(value) for value in arguments.start):
        raise InputError(f"--start must be three finite numbers, got {arguments.start}")
    options = {"period_s": arguments.period} if arguments.period is not None else {}
    k13, k33 = arguments.gains
    T1, T2 = arguments.switch_times
    settings = SimulationSettings(
        controller=Controller(
            law=arguments.controller,
            k13=k13,
            k33=k33,
            v_max=arguments.vmax,
            omega_max=math.radians(arguments.wmax),
        ),
        trajectory=TrajectoryOptions(T1=T1, T2=T2, k_t=arguments.kt),
        camera=Camera.from_focal_length(arguments.focal_length),
        plane_points=arguments.plane_points,
        offplane_points=arguments.offplane_points,
        latency_frames=arguments.latency,
        world=arguments.world,
        measurement=arguments.measurement,
        sigma_px=arguments.noise,
        seed=arguments.seed,
        duration_s=arguments.duration,
        **options,
    )
    result = simulate(np.array([x, z, math.radians(phi_deg)]), settings)
    summary = summarize_run(result)
    print(
        f"final pose: x = {summary['final_state']['x']:+.4f} m, "
        f"z = {summary['final_state']['z']:+.4f} m, "
        f"phi = {summary['final_state']['phi_deg']:+.4f} deg; position error "
        f"{summary['final_position_error_m']:.4f} m, orientation error "
        f"{summary['final_orientation_error_deg']:.4f} deg; {summary['status']}"
    )
    if arguments.json:
        arguments.json.write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    if arguments.plot:
        from homovis.figures.closed_loop import run_panels_figure

        run_panels_figure([("run", result, 0)]).savefig(arguments.plot, dpi=110)
    return summary


def summarize_run(result: SimulationResult, run: int = 0) -> dict:
    """The JSON record of one run: final state, errors, convergence, status and settings."""
    x, z, phi = (float(value) for value in result.final_pose[run])
    tracking_h13, tracking_h33 = result.tracking_error()
    settings = result.settings.describe()
    return {
        "final_state": {"x": x, "z": z, "phi_deg": math.degrees(phi)},
        "start_state": {
            "x": float(result.pose[0, run, 0]),
            "z": float(result.pose[0, run, 1]),
            "phi_deg": math.degrees(float(result.pose[0, run, 2])),
        },
        "final_position_error_m": float(result.final_position_error_m[run]),
        "final_orientation_error_deg": float(result.final_orientation_error_deg[run]),
        "converged": bool(result.converged[run]),
        "status": result.final_status[run],
        "max_tracking_error_h13_px": float(tracking_h13[run]),
        "max_tracking_error_h33": float(tracking_h33[run]),
        "min_fraction_in_view": float(result.fraction_in_view[:, run].min()),
        "settings": _json_safe(settings),
    }


def _json_safe(value):
    """Settings as strict JSON: infinite limits become the string "inf"."""
    if isinstance(value, dict):
        return {key: _json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    arguments = parser.parse_args(argv)
    try:
        if arguments.command == "simulate":
            run_simulate(arguments)
        else:
            from homovis.reproduce import reproduce

            reproduce(arguments.out, quick=arguments.quick)
    except ValueError as error:
        print(f"homovis {arguments.command}: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The generated C controller, compiled with the system compiler and checked against Python."""

from __future__ import annotations

import ctypes
import math
import os
import re
import shutil
import subprocess
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
from conftest import sample

from homovis import generated
from homovis.controllers.extended import ExtendedControl
from homovis.controllers.extended_car import ExtendedCarControl
from homovis.controllers.paper_law import Controller, Status
from homovis.experiments.closed_loop import FIG4_START, PAPER_STARTS
from homovis.generated.statuses import RedetectCause, TrackState
from homovis.model.vehicle import Vehicle
from homovis.sim.simulation import SimulationSettings, simulate

ROOT = Path(__file__).resolve().parents[2]
C_DIR = ROOT / "homovis" / "generated" / "c"
EXAMPLE = ROOT / "examples" / "c" / "closed_loop.c"
COMPILER = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
FLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror"]

# Without a compiler these tests are skipped on a developer's machine; in CI (CI=true) they
# run, and fail, so that a missing compiler cannot pass unnoticed.  (Like every test of the
# derivation, these run on one xdist worker: tests/conftest.py.)
pytestmark = pytest.mark.skipif(
    COMPILER is None and os.environ.get("CI") != "true",
    reason="no C compiler (cc, gcc or clang) on PATH",
)


def _struct_fields(header: str, name: str) -> list[tuple[str, type]]:
    """ctypes fields of the generated C struct ``name``, read from the header itself."""
    body = header.split(f"}} {name};", 1)[0].rsplit("typedef struct {", 1)[1]
    kinds = {"double": ctypes.c_double, "int": ctypes.c_int}
    fields = []
    for line in body.splitlines():
        declaration = re.sub(r"/\*.*?\*/", "", line).strip().rstrip(";")
        if declaration:
            kind, names = declaration.split(None, 1)
            fields += [(n.strip(), kinds[kind]) for n in names.split(",")]
    return fields


class Gains(ctypes.Structure):
    _fields_ = _struct_fields((C_DIR / "homovis_controller.h").read_text(), "homovis_gains")


class TrajectoryState(ctypes.Structure):
    _fields_ = _struct_fields(
        (C_DIR / "homovis_controller.h").read_text(), "homovis_trajectory_state"
    )


class ExtendedCarGains(ctypes.Structure):
    _fields_ = _struct_fields(
        (C_DIR / "homovis_controller.h").read_text(), "homovis_extended_car_gains"
    )


class ExtendedCarState(ctypes.Structure):
    _fields_ = [
        ("phase", ctypes.c_int),
        ("manoeuvres", ctypes.c_int),
        ("toward", ctypes.c_double),
        ("x_average", ctypes.c_double),
        ("z_average", ctypes.c_double),
        ("phi_average", ctypes.c_double),
    ]


class ExtendedGains(ctypes.Structure):
    _fields_ = _struct_fields(
        (C_DIR / "homovis_controller.h").read_text(), "homovis_extended_gains"
    )


class ExtendedState(ctypes.Structure):
    _fields_ = [
        ("phase", ctypes.c_int),
        ("has_axle_bearing", ctypes.c_int),
        ("axle_bearing", ctypes.c_double),
    ]


def compile_c(output: Path, *arguments: str) -> None:
    """Compile the generated controller (plus ``arguments``) into ``output``, strict flags."""
    assert COMPILER is not None, "CI=true but no C compiler (cc, gcc or clang) on PATH"
    subprocess.run(
        [
            COMPILER,
            *FLAGS,
            *arguments,
            str(C_DIR / "homovis_controller.c"),
            "-lm",
            "-o",
            str(output),
        ],
        check=True,
        capture_output=True,
        text=True,
    )


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    out = tmp_path_factory.mktemp("c") / "libhomovis_controller.so"
    compile_c(out, "-fPIC", "-shared")
    lib = ctypes.CDLL(str(out))
    double, pointer = ctypes.c_double, ctypes.POINTER(ctypes.c_double)
    lib.homovis_command.argtypes = [
        ctypes.POINTER(Gains),
        ctypes.c_int,
        *[double] * 5,
        pointer,
        pointer,
    ]
    lib.homovis_control.argtypes = [
        ctypes.POINTER(Gains),
        ctypes.POINTER(TrajectoryState),
        ctypes.c_int,
        *[double] * 5,
        pointer,
        pointer,
    ]
    lib.homovis_trajectory_init.argtypes = [ctypes.POINTER(TrajectoryState), *[double] * 4]
    lib.homovis_extended_control.argtypes = [
        ctypes.POINTER(ExtendedGains),
        ctypes.POINTER(ExtendedState),
        *[double] * 4,
        ctypes.c_int,
        pointer,
        pointer,
    ]
    lib.homovis_extended_car_control.argtypes = [
        ctypes.POINTER(ExtendedCarGains),
        ctypes.POINTER(ExtendedCarState),
        *[double] * 3,
        pointer,
        pointer,
        pointer,
    ]
    return lib


def gains_of(controller: Controller) -> Gains:
    lateral, forward = controller.parameters or (0.0, 0.0)  # the rederived law's offset only
    return Gains(
        controller.k13,
        controller.k33,
        controller.alpha_x,
        controller.n_z,
        controller.d,
        controller.det_relative_threshold,
        lateral,
        forward,
        controller.axle_bearing_hold_m,
    )


def measured(result, k: int, run: int) -> tuple[float, float, float, float]:
    """(h13, h33, phi, phi_t) that frame ``k`` of ``run`` gave its controller."""
    series = (result.h13, result.h33, result.phi_measured, result.phi_t_measured)
    return tuple(float(s[k, run]) for s in series)  # type: ignore[return-value]


def close(a: np.ndarray, b: np.ndarray) -> bool:
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-300)
    return bool(np.all(np.abs(a - b) <= 1e-12 * scale + 1e-300))


@pytest.mark.parametrize("law", ["published", "rederived"])
def test_c_command_equals_python_on_random_inputs(library, law):
    rng = np.random.default_rng(7)
    n = 10_000
    h13, h33 = rng.uniform(-600, 600, n), rng.uniform(0.3, 2.0, n)
    phi, nu13, nu33 = rng.uniform(-0.7, 0.7, n), rng.uniform(-20, 20, n), rng.uniform(-0.5, 0.5, n)
    h13[:20], h33[20:40] = np.nan, 0.0  # non-finite inputs and a singular L
    controller = Controller(law=law)
    v_py, omega_py, status_py = controller.command(h13, h33, phi, nu13, nu33)
    gains = gains_of(controller)
    v_c, omega_c, status_c = np.empty(n), np.empty(n), np.empty(n, int)
    v, omega = ctypes.c_double(), ctypes.c_double()
    for i in range(n):
        status_c[i] = library.homovis_command(
            ctypes.byref(gains),
            int(law == "rederived"),
            h13[i],
            h33[i],
            phi[i],
            nu13[i],
            nu33[i],
            ctypes.byref(v),
            ctypes.byref(omega),
        )
        v_c[i], omega_c[i] = v.value, omega.value
    assert (status_c == status_py).all()
    assert {Status.NON_FINITE, Status.SINGULAR} <= set(status_c.tolist())
    assert close(v_c, v_py) and close(omega_c, omega_py)


@pytest.mark.parametrize(
    ("law", "camera_offset"),
    [
        ("published", (0.0, 0.0)),
        ("rederived", (0.0, 0.0)),
        ("published", (0.3, 0.1)),  # the world's offset, which this law does not know
        # the offset model's law and the axle's bearing, held within 0.1 m of the target
        ("rederived", (0.3, 0.1)),
    ],
)
def test_c_controller_replays_the_python_closed_loop(library, law, camera_offset):
    offset = camera_offset if law == "rederived" and camera_offset != (0.0, 0.0) else None
    controller = Controller(law=law, camera_offset=offset)
    result = simulate(
        np.asarray(list(PAPER_STARTS.values())),
        SimulationSettings(controller=controller, measurement="exact", camera_offset=camera_offset),
    )
    gains = gains_of(controller)
    v, omega = ctypes.c_double(), ctypes.c_double()
    for run in range(result.pose.shape[1]):
        state = TrajectoryState()
        assert library.homovis_trajectory_init(ctypes.byref(state), 40.0, 80.0, 1.5, 1e-3) == 0
        commands = []
        for k, t in enumerate(result.t):
            status = library.homovis_control(
                ctypes.byref(gains),
                ctypes.byref(state),
                int(law == "rederived"),
                t,
                *measured(result, k, run),
                ctypes.byref(v),
                ctypes.byref(omega),
            )
            assert status == result.status[k, run]
            commands.append((v.value, omega.value))
        commands = np.array(commands)
        # 1e-12 of the run's largest command: omega ~ (h13 - h13_d) / alpha_x cancels, so
        # a rounding difference in h13_d of 1e-16 * 300 px is large relative to a small omega.
        for column, python in ((0, result.v[:, run]), (1, result.omega[:, run])):
            assert np.abs(commands[:, column] - python).max() <= 1e-12 * np.abs(python).max()


@pytest.mark.parametrize(
    ("measurement", "sigma_px", "offset"),
    [("exact", 0.0, (0.0, 0.0)), ("image", 1.0, (0.0, 0.0)), ("exact", 0.0, (0.3, 0.0)),
     ("image", 1.0, (0.3, 0.1))],
)  # fmt: skip
def test_c_extended_controller_replays_the_python_closed_loop(
    library, measurement, sigma_px, offset
):
    """Every frame of runs from the paper's starts, a start behind the target and the one
    where the paper's law runs away, exact and with 1 px image noise (where the front end
    holds phi_t on many frames and the step reads the bearing from H on some), with the camera
    on the axle and off it (the offset-aware laws, the axle's bearing held near the target):
    the C phase and command equal Python's (1e-12), and the runs together pass through every
    phase."""
    control = ExtendedControl(camera_offset=offset)
    starts = np.vstack(
        [list(PAPER_STARTS.values()), [[-5.0, 10.0, math.radians(15)], [-10, -13.89, 0.26]]]
    )
    settings = SimulationSettings(
        controller=control,
        measurement=measurement,
        sigma_px=sigma_px,
        duration_s=150.0,
        camera_offset=offset,
    )
    result = simulate(starts, settings)
    held = result.status == Status.PHI_T_HELD
    from_h = result.diagnostics["bearing_from_h"]
    if offset == (0.0, 0.0):
        assert from_h.any() == (measurement == "image")
    else:  # read on every frame but those held near the target
        assert from_h.any() and not from_h.all()
    gains = ExtendedGains(**{name: getattr(control, name) for name, _ in ExtendedGains._fields_})
    assert (gains.l_z, gains.l_x) == offset
    v, omega, state = ctypes.c_double(), ctypes.c_double(), ExtendedState()
    visited = set()
    for run in range(len(starts)):
        state.phase, state.has_axle_bearing = 0, 0
        commands, phases = np.empty((len(result.t), 2)), np.empty(len(result.t), int)
        for k in range(len(result.t)):
            status = library.homovis_extended_control(
                ctypes.byref(gains),
                ctypes.byref(state),
                *measured(result, k, run),
                int(held[k, run]),
                ctypes.byref(v),
                ctypes.byref(omega),
            )
            assert status == Status.OK
            commands[k], phases[k] = (v.value, omega.value), state.phase
        assert (phases == result.diagnostics["phase"][:, run]).all()
        assert {2, 3} <= set(phases) <= {1, 2, 3, 4}  # every run homes and ends in final
        visited |= set(phases)
        python = np.stack([result.v[:, run], result.omega[:, run]], -1)
        scale = np.abs(python).max(0)
        assert (np.abs(commands - python) <= 1e-12 * scale).all()
    assert visited == {1, 2, 3, 4}  # every phase's law replayed, align included


@pytest.mark.parametrize(("wheelbase", "offset"), [(1.0, (0.0, 0.0)), (2.5, (0.5, 0.1))])
def test_c_car_controller_replays_the_python_closed_loop(library, wheelbase, offset):
    """Every frame of exact runs of both cars (one with the camera 0.5 m ahead of the rear
    axle and 0.1 m aside), from the paper's starts and starts behind and beside the target
    that need manoeuvres: the C phase, manoeuvre count, command and steering angle equal
    Python's (1e-12)."""
    control = ExtendedCarControl()
    starts = np.vstack(
        [list(PAPER_STARTS.values()), [[-5.0, 10.0, math.radians(15)], [10.0, -5.0, -0.26]]]
    )
    car = Vehicle("car", wheelbase)
    settings = SimulationSettings(
        controller=control, measurement="exact", vehicle=car, camera_offset=offset
    )
    result = simulate(starts, replace(settings, duration_s=control.default_duration_s))
    k_e = float(control.k_e(car))
    fixed = {"l_z": offset[0], "l_x": offset[1], "wheelbase": wheelbase, "k_e": k_e}
    fixed["curvature_max"] = car.curvature_max
    fixed["check_weight"] = min(1.0, settings.period_s / control.check_time_s)
    gains = ExtendedCarGains(
        **{
            name: fixed.get(name, getattr(control, name, None))
            for name, _ in ExtendedCarGains._fields_
        }
    )
    v, omega, steer = ctypes.c_double(), ctypes.c_double(), ctypes.c_double()
    for run in range(len(starts)):
        state = ExtendedCarState()
        commands = np.empty((len(result.t), 3))
        phases, counts = np.empty(len(result.t), int), np.empty(len(result.t), int)
        for k in range(len(result.t)):
            status = library.homovis_extended_car_control(
                ctypes.byref(gains),
                ctypes.byref(state),
                *measured(result, k, run)[:3],
                ctypes.byref(v),
                ctypes.byref(omega),
                ctypes.byref(steer),
            )
            assert status == Status.OK
            commands[k] = v.value, omega.value, steer.value
            phases[k], counts[k] = state.phase, state.manoeuvres
        assert (phases == result.diagnostics["phase"][:, run]).all()
        assert (counts == result.diagnostics["manoeuvres"][:, run]).all()
        python = np.stack([result.v[:, run], result.omega[:, run], result.steer[:, run]], -1)
        scale = np.abs(python).max(0)
        frames = np.flatnonzero((np.abs(commands - python) > 1e-12 * scale).any(-1))
        assert not frames.size, f"run {run} frame {frames[0]}: C {commands[frames[0]]}, " + (
            f"Python {python[frames[0]]}, z_hat {result.diagnostics['z_hat'][frames[0], run]}"
        )
    assert result.diagnostics["manoeuvres"][-1].max() >= 1  # the manoeuvres are exercised


def test_bad_trajectory_settings_are_refused(library):
    state = TrajectoryState()
    code = library.homovis_trajectory_init(ctypes.byref(state), 40.0, 30.0, 1.5, 1e-3)
    assert code == Status.BAD_ARGUMENT


@pytest.mark.parametrize("law", [0, 1])
def test_c_example_reaches_the_python_final_pose(tmp_path, law):
    binary = tmp_path / "closed_loop"
    compile_c(binary, "-I", str(C_DIR), str(EXAMPLE))
    printed = subprocess.run(
        [str(binary), "-5", "-15", "5", str(law)], check=True, capture_output=True, text=True
    ).stdout
    final = np.array([float(value) for value in printed.split()])
    python = simulate(
        np.asarray(FIG4_START),
        SimulationSettings(
            measurement="exact", controller=Controller(law="rederived" if law else "published")
        ),
    )
    np.testing.assert_allclose(final, python.final_pose[0], rtol=0, atol=1e-9)


def test_c_phase_2_fallback_equals_python(library):
    """|phi_t(T1)| below phi_t_min: both decay h13_d with the generated fallback phase."""
    from homovis.controllers.trajectories import DesiredTrajectories, TrajectoryOptions

    controller = Controller(law="rederived")
    desired = DesiredTrajectories(TrajectoryOptions(), controller.alpha_x)
    state = TrajectoryState()
    library.homovis_trajectory_init(ctypes.byref(state), 40.0, 80.0, 1.5, 1e-3)
    gains, v, omega = gains_of(controller), ctypes.c_double(), ctypes.c_double()
    frames = [
        (0.0, 50.0, 1.5, 0.1, 0.1),
        (40.0, 3.0, 1.2, 0.02, 1e-5),
        (60.0, 2.0, 1.1, 0.01, -0.3),
    ]
    for t, h13, h33, phi, phi_t in frames:
        goal = desired.update(t, np.array([h13]), np.array([h33]), np.array([phi_t]), 0.1)
        nu13, nu33 = controller.auxiliary_inputs(
            h13, h33, goal.h13, goal.h33, goal.h13_dot, goal.h33_dot
        )
        v_py, omega_py, _ = controller.command(np.array([h13]), h33, phi, nu13, nu33)
        library.homovis_control(
            ctypes.byref(gains),
            ctypes.byref(state),
            1,
            t,
            h13,
            h33,
            phi,
            phi_t,
            ctypes.byref(v),
            ctypes.byref(omega),
        )
        assert close(np.array([v.value, omega.value]), np.array([v_py[0], omega_py[0]]))
    assert state.fallback_2 == 1 and desired.fallback_active[2].tolist() == [True]


@pytest.mark.parametrize(
    ("enum_type", "prefix", "table"),
    [
        ("homovis_status", "HOMOVIS_", Status),
        ("homovis_track_state", "HOMOVIS_TRACK_", TrackState),
        ("homovis_redetect_cause", "HOMOVIS_REDETECT_", RedetectCause),
    ],
)
def test_python_and_c_share_one_status_table(enum_type, prefix, table):
    header = (C_DIR / "homovis_controller.h").read_text()
    before = header.split(f"}} {enum_type};", 1)[0]
    enum = before.rsplit("typedef enum {", 1)[1]
    c_codes = {name: int(code) for name, code in re.findall(rf"{prefix}([A-Z_]+) = (\d+)", enum)}
    assert c_codes == {status.name: int(status) for status in table}


@dataclass(frozen=True)
class Kernel:
    """One expression kernel of the generated header: arguments by value, outputs through
    pointers, every one a double."""

    name: str
    arguments: tuple[str, ...]
    outputs: tuple[str, ...]


def _header_kernels(header: str) -> list[Kernel]:
    """Every prototype of ``header`` whose parameters are all ``double`` or ``double *``."""
    kernels = []
    for name, parameters in re.findall(r"^void (homovis_\w+)\(([^)]*)\);", header, re.M):
        declared = [p.strip() for p in parameters.split(",")]
        if all(re.fullmatch(r"double \*?\w+", p) for p in declared):
            arguments = tuple(p.split()[1] for p in declared if "*" not in p)
            outputs = tuple(p.split("*")[1] for p in declared if "*" in p)
            kernels.append(Kernel(name, arguments, outputs))
    return kernels


def _model_kernels():
    """Every C kernel of a kinematic model, a baseline, the car or a controller's expressions
    (``WHOLE_MODULES``), with its Python counterpart, read from the generated header (so that
    collecting these tests derives nothing)."""
    from derivation.c_codegen import WHOLE_MODULES

    pairs = []
    for kernel in _header_kernels((C_DIR / "homovis_controller.h").read_text()):
        for model in generated.MODELS:
            prefix = f"homovis_{model}_"
            if kernel.name.startswith(prefix):
                python = getattr(generated.MODELS[model], kernel.name[len(prefix) :])
                pairs.append(pytest.param(kernel, python, id=kernel.name))
        name = kernel.name.removeprefix("homovis_")
        for module in (getattr(generated, m) for m in WHOLE_MODULES):
            if name in module.__all__:
                pairs.append(pytest.param(kernel, getattr(module, name), id=kernel.name))
    return pairs


def test_the_kernels_read_from_the_header_are_the_derived_ones():
    from derivation.c_codegen import c_functions
    from derivation.codegen import module_specs, spec_table

    derived = {
        Kernel(f.name, f.arguments, f.outputs) for f in c_functions(spec_table(module_specs()))
    }
    assert set(_header_kernels((C_DIR / "homovis_controller.h").read_text())) == derived


@pytest.mark.parametrize(("function", "python"), _model_kernels())
def test_every_model_kernel_in_c_equals_the_generated_python(library, function, python):
    """Any model or baseline added to the derivation is checked here with no new test code."""
    points = sample(list(function.arguments), 200, seed=5)
    kernel = getattr(library, function.name)
    kernel.argtypes = [ctypes.c_double] * len(function.arguments) + [
        ctypes.POINTER(ctypes.c_double)
    ] * len(function.outputs)
    for i in range(200):
        arguments = [points[a][i] for a in function.arguments]
        outputs = [ctypes.c_double() for _ in function.outputs]
        kernel(*arguments, *[ctypes.byref(o) for o in outputs])
        expected = np.atleast_1d(np.array(python(*arguments, xp=math), dtype=float))
        np.testing.assert_allclose([o.value for o in outputs], expected, rtol=1e-12, atol=1e-12)

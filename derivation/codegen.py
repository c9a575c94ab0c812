"""Emit ``homovis/generated/`` from the derivation.

Each generated function is pure arithmetic over its arguments, with common
subexpressions eliminated, and takes the elementary-function namespace ``xp``
as its last argument (``numpy`` by default; ``math`` or ``casadi`` also work).
Several outputs are returned as a tuple, a single one as itself; outputs that
are constants come back as Python numbers, which broadcast against the others.

``generate()`` returns {relative path: file text} without touching the disk, so
the same code path serves ``--update`` (write) and ``--check`` (compare).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from derivation import linearization as lin
from derivation.c_codegen import generate_c
from derivation.kinematics import MODELS, KinematicModel
from derivation.lyapunov import lyapunov_function, lyapunov_rate
from derivation.perception import ENTRY_NAMES, controlled_outputs, homography
from derivation.printer import to_source
from derivation.symbols import (
    T1,
    T2,
    alpha_x,
    alpha_y,
    d,
    g_t,
    h13,
    h13_0,
    h13_d,
    h13_T1,
    h33,
    h33_0,
    h33_d,
    k_t,
    n_x,
    n_y,
    n_z,
    nu13,
    nu33,
    omega,
    phi,
    phi_d,
    phi_d_dot,
    phi_t,
    phi_t_T1,
    skew,
    t,
    v,
    x,
    x0,
    y0,
    z,
    z_d,
    z_d_dot,
)
from derivation.trajectories import (
    lyapunov_references,
    path_gain,
    phase_1,
    phase_2,
    phase_2_fallback,
)

DERIVATION_DIR = Path(__file__).resolve().parent
GENERATED_PACKAGE = "homovis/generated"

ARGUMENT_DOCS: dict[sp.Symbol, str] = {
    x: "lateral position of the current camera in the target frame [m]",
    z: "depth position of the current camera in the target frame [m]",
    phi: "heading of the current camera relative to the target [rad]",
    phi_t: "angle of the line from the robot to the target [rad]",
    v: "linear velocity [m/s]",
    omega: "angular velocity [rad/s]",
    alpha_x: "horizontal focal length [px]",
    alpha_y: "vertical focal length [px]",
    x0: "principal point, horizontal [px]",
    y0: "principal point, vertical [px]",
    skew: "skew of K [px]",
    n_x: "scene-plane normal, x component (unit normal)",
    n_y: "scene-plane normal, y component",
    n_z: "scene-plane normal, z component (< 0 for a plane in front)",
    d: "scene-plane distance from the target optical centre [m]",
    h13: "homography entry h13 [px]",
    h33: "homography entry h33 [-]",
    nu13: "auxiliary input nu13 of eq. (10) [px/s]",
    nu33: "auxiliary input nu33 of eq. (10) [1/s]",
    z_d: "Lyapunov reference depth z_d [m]",
    phi_d: "Lyapunov reference heading phi_d [rad]",
    z_d_dot: "rate of z_d [m/s]",
    phi_d_dot: "rate of phi_d [rad/s]",
    t: "time since the start of the motion [s]",
    T1: "end of phase 1 [s]",
    T2: "end of phase 2 [s]",
    h13_0: "h13 measured at t = 0 [px]",
    h33_0: "h33 measured at t = 0 [-]",
    g_t: "phase-1 goal of h13, alpha_x sin(k_t phi_t) [px]",
    k_t: "path curvature parameter k_t [-]",
    h13_T1: "h13 measured at the switch t = T1 [px]",
    phi_t_T1: "phi_t measured at the switch t = T1 [rad]",
    h13_d: "desired h13 [px]",
    h33_d: "desired h33 [-]",
}


@dataclass(frozen=True)
class FunctionSpec:
    """One emitted function: name, ordered arguments, named outputs, docstring."""

    name: str
    summary: str
    arguments: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]

    def __post_init__(self) -> None:
        used = set().union(*(sp.sympify(e).free_symbols for _, e in self.outputs))
        missing = used - set(self.arguments)
        if missing:
            raise ValueError(f"{self.name}: outputs use {missing}, not in the argument list")


@dataclass(frozen=True)
class ModuleSpec:
    name: str
    summary: str
    sources: tuple[str, ...]
    functions: tuple[FunctionSpec, ...]


def _emit_function(spec: FunctionSpec) -> str:
    exprs = [sp.sympify(e) for _, e in spec.outputs]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("tmp"), order="canonical")
    signature = ", ".join(s.name for s in spec.arguments)
    lines = [
        f"def {spec.name}({signature}, xp=_numpy):",
        f'    """{spec.summary}',
        "",
        "    Arguments:",
    ]
    lines += [f"        {s.name}: {ARGUMENT_DOCS[s]}" for s in spec.arguments]
    lines += ["        xp: namespace of sin/cos/... (numpy, math or casadi)", "", "    Returns:"]
    returned = ", ".join(name for name, _ in spec.outputs)
    lines += [
        f"        ({returned})" if len(spec.outputs) > 1 else f"        {returned}",
        '    """',
    ]
    lines += [f"    {symbol.name} = {to_source(value)}" for symbol, value in replacements]
    lines += [
        f"    {name} = {to_source(value)}"
        for (name, _), value in zip(spec.outputs, reduced, strict=True)
    ]
    names = ", ".join(name for name, _ in spec.outputs)
    lines.append(f"    return {names}")
    return "\n".join(lines) + "\n"


def _header(module: ModuleSpec) -> str:
    sources = ", ".join(f"derivation/{s}" for s in module.sources)
    return (
        f"# Generated by `python -m derivation` from {sources}.\n"
        "# Do not edit: change the derivation and regenerate (see README).\n"
        f"# SymPy {sp.__version__}.\n"
    )


def emit_module(module: ModuleSpec) -> str:
    """The Python source of one generated module."""
    outputs = "".join(
        f"    {f.name!r}: {tuple(name for name, _ in f.outputs)!r},\n" for f in module.functions
    )
    preamble = (
        f'{_header(module)}"""{module.summary}"""\n\n'
        "import numpy as _numpy\n\n"
        f"__all__ = {tuple(f.name for f in module.functions)!r}\n\n"
        "# Output names of each function, in the order it returns them.\n"
        f"OUTPUTS = {{\n{outputs}}}\n"
    )
    return "\n\n".join([preamble, *(_emit_function(f) for f in module.functions)])


def _homography_module() -> ModuleSpec:
    H = homography(centred=False)
    h13_of_pose, h33_of_pose = controlled_outputs()
    return ModuleSpec(
        name="homography",
        summary="Model-independent functions: the homography (1)-(3) and the Lyapunov "
        "function (12).",
        sources=("perception.py", "lyapunov.py"),
        functions=(
            FunctionSpec(
                "homography_matrix",
                "The nine entries of H, eq. (1) normalized by h22, for a general K "
                "(eq. 3 when x0 = y0 = skew = 0).",
                (x, z, phi, alpha_x, alpha_y, x0, y0, skew, n_x, n_y, n_z, d),
                tuple((name, H[i // 3, i % 3]) for i, name in enumerate(ENTRY_NAMES)),
            ),
            FunctionSpec(
                "controlled_outputs",
                "The controlled outputs (h13, h33) of eq. (3), principal point at the origin.",
                (x, z, phi, alpha_x, n_z, d),
                (("h13", h13_of_pose), ("h33", h33_of_pose)),
            ),
            FunctionSpec(
                "lyapunov_function",
                "Lyapunov candidate V of eq. (12).",
                (z, phi, z_d, phi_d),
                (("V", lyapunov_function()),),
            ),
        ),
    )


def model_module(model: KinematicModel) -> ModuleSpec:
    """Everything generated for one kinematic model: eqs. (4), (6), (8), (9), det L, (11), (13)."""
    L = lin.decoupling_matrix(model)
    det_l, v_scaled, omega_scaled = lin.control_law_parts(model)
    return ModuleSpec(
        name=model.name,
        summary=f"Functions of the {model.name} kinematic model: {model.description}.",
        sources=("kinematics.py", "linearization.py", "lyapunov.py"),
        functions=(
            FunctionSpec(
                "state_derivative",
                "Unicycle kinematics (x', z', phi') of this model (eq. 4 or its rigid "
                "counterpart).",
                (phi, v, omega),
                tuple(zip(("x_dot", "z_dot", "phi_dot"), model.state_derivative, strict=True)),
            ),
            FunctionSpec(
                "output_rates",
                "Time derivatives (h13', h33') along this model, eq. (6), in pose coordinates.",
                (x, z, phi, v, omega, alpha_x, n_z, d),
                tuple(zip(("h13_dot", "h33_dot"), lin.output_rates(model), strict=True)),
            ),
            FunctionSpec(
                "decoupling_matrix",
                "Decoupling matrix L of eq. (8), row-major, in measured quantities.",
                (h13, h33, phi, alpha_x, n_z, d),
                tuple(zip(("L11", "L12", "L21", "L22"), L, strict=True)),
            ),
            FunctionSpec(
                "decoupling_determinant_pose",
                "det L as a function of the pose (Section IV-B).",
                (x, z, phi, alpha_x, n_z, d),
                (("det_l", lin.decoupling_determinant_pose(model)),),
            ),
            FunctionSpec(
                "control_law_parts",
                "(det L, det L * v, det L * omega) of eq. (9): v = v_scaled / det_l, "
                "omega = omega_scaled / det_l.\n\n"
                "    Divide only after checking |det_l| (the singularity guard).",
                (h13, h33, phi, nu13, nu33, alpha_x, n_z, d),
                (("det_l", det_l), ("v_scaled", v_scaled), ("omega_scaled", omega_scaled)),
            ),
            FunctionSpec(
                "singularity_condition",
                "Left side of condition (11); L is singular where it vanishes.",
                (z, phi, phi_t, n_z, d),
                (("condition", lin.singularity_condition(model)),),
            ),
            FunctionSpec(
                "lyapunov_rate",
                "dV/dt of eq. (13) along this model, references allowed to move.",
                (z, phi, v, omega, z_d, phi_d, z_d_dot, phi_d_dot),
                (("V_dot", lyapunov_rate(model)),),
            ),
        ),
    )


def _trajectories_module() -> ModuleSpec:
    gain = path_gain()
    first, second, fallback = phase_1(), phase_2(), phase_2_fallback()
    z_ref, phi_ref = lyapunov_references()
    return ModuleSpec(
        name="trajectories",
        summary="Desired trajectories of Section IV-C and the Lyapunov references of "
        "Section IV-D (model-independent).",
        sources=("trajectories.py",),
        functions=(
            FunctionSpec(
                "path_gain",
                "g_t = alpha_x sin(k_t phi_t) and its derivative in phi_t (Section IV-C).",
                (phi_t, alpha_x, k_t),
                (("g_t", gain), ("g_t_dphi_t", sp.diff(gain, phi_t))),
            ),
            FunctionSpec(
                "phase_1",
                "Desired (h13, h33) for 0 <= t <= T1, their explicit time derivatives, and "
                "the sensitivity of h13_d to g_t.",
                (t, h13_0, h33_0, g_t, T1),
                (
                    ("h13_d", first.h13),
                    ("h33_d", first.h33),
                    ("h13_d_dt", first.h13_dt),
                    ("h33_d_dt", first.h33_dt),
                    ("h13_d_dg_t", sp.diff(first.h13, g_t)),
                ),
            ),
            FunctionSpec(
                "phase_2",
                "Desired (h13, h33) for T1 < t <= T2, the sensitivity of h13_d to phi_t, and "
                "the time derivative of h33_d (h13_d has no explicit time dependence).",
                (t, h13_T1, phi_t, phi_t_T1, h33_0, T1, T2),
                (
                    ("h13_d", second.h13),
                    ("h33_d", second.h33),
                    ("h13_d_dphi_t", sp.diff(second.h13, phi_t)),
                    ("h33_d_dt", second.h33_dt),
                ),
            ),
            FunctionSpec(
                "phase_2_fallback",
                "Phase 2 when |phi_t(T1)| is too small for the ratio: h13_d decays to 0 like "
                "h33_d; values and time derivatives.",
                (t, h13_T1, h33_0, T1, T2),
                (
                    ("h13_d", fallback.h13),
                    ("h33_d", fallback.h33),
                    ("h13_d_dt", fallback.h13_dt),
                    ("h33_d_dt", fallback.h33_dt),
                ),
            ),
            FunctionSpec(
                "lyapunov_references",
                "(z_d, phi_d): the pose on the line x = -z tan(phi_t) where eq. (3) equals "
                "(h13_d, h33_d) (the project's definition for eq. 12, t <= T1).",
                (h13_d, h33_d, phi_t, alpha_x, n_z, d),
                (("z_d", z_ref), ("phi_d", phi_ref)),
            ),
        ),
    )


def module_specs() -> tuple[ModuleSpec, ...]:
    return (_homography_module(), *(model_module(m) for m in MODELS), _trajectories_module())


def derivation_sources_hash() -> str:
    """SHA-256 over the derivation's own Python sources, in a fixed order."""
    digest = hashlib.sha256()
    for path in sorted(DERIVATION_DIR.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def _package_init(modules: tuple[ModuleSpec, ...]) -> str:
    header = ModuleSpec("__init__", "", ("codegen.py",), ())
    names = [m.name for m in modules]
    models = [m.name for m in MODELS]
    return (
        _header(header)
        + '"""Generated numeric functions of the derivation; see MANIFEST.json."""\n\n'
        + "".join(f"from homovis.generated import {n}\n" for n in names)
        + f"\nMODELS = {{{', '.join(f'{m!r}: {m}' for m in models)}}}\n"
        + f"\n__all__ = {[*names, 'MODELS']!r}\n"
    )


def generate() -> dict[str, str]:
    """All generated files, {path relative to the repository root: text}."""
    modules = module_specs()
    files = {f"{GENERATED_PACKAGE}/{m.name}.py": emit_module(m) for m in modules}
    files[f"{GENERATED_PACKAGE}/__init__.py"] = _package_init(modules)
    c_sources = "derivation/c_codegen.py and the modules it prints"
    for name, text in generate_c(c_sources).items():
        files[f"{GENERATED_PACKAGE}/c/{name}"] = text
    manifest = {
        "generator": "python -m derivation",
        "sympy_version": sp.__version__,
        "derivation_sources_sha256": derivation_sources_hash(),
        "files": {
            path: hashlib.sha256(text.encode()).hexdigest() for path, text in sorted(files.items())
        },
    }
    files[f"{GENERATED_PACKAGE}/MANIFEST.json"] = json.dumps(manifest, indent=2) + "\n"
    return files

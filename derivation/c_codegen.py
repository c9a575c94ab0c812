"""Emit a dependency-free C99 controller (``homovis/generated/c/``) from the same derivation.

The expression bodies (eq. 3's h13 and h33, the kinematics, eq. 9 in closed form, the
Section IV-C trajectories, the baselines and the ``extended`` laws) are the functions the
Python emitter lists (``derivation.codegen.module_specs``), selected by name here and
printed from the same SymPy expressions with common subexpressions eliminated.  Around them
the Jinja2 templates of ``derivation/templates/`` add what a robot needs: the status enum, a
documented trajectory-state struct with the values captured at t = 0 and t = T1, the phase
logic of ``derivation/phases.py``, eq. (10), the singularity guard, the ``extended`` step and
its switching rules.  No allocation, no globals, ``double`` throughout.  The C trajectories
implement the package defaults (g_t from phi_t(0); the phi_t-driven part of dh13_d/dt left
out).  No C source is written in this file: it computes data, the templates hold the C.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import jinja2
import sympy as sp
from sympy.printing.c import C99CodePrinter

from derivation import extended_car_phases, extended_phases
from derivation.kinematics import MODELS
from derivation.phases import PHASES
from derivation.statuses import REDETECT_CAUSES, STATUSES, TRACK_STATES
from derivation.symbols import SYMBOL_DOCS, SYMBOLS

HEADER_NAME = "homovis_controller.h"
SOURCE_NAME = "homovis_controller.c"
TEMPLATES = Path(__file__).resolve().parent / "templates"


class _Spec(Protocol):
    """What the C emitter reads of one of ``derivation.codegen``'s function specs."""

    @property
    def name(self) -> str: ...

    @property
    def summary(self) -> str: ...

    @property
    def arguments(self) -> tuple[sp.Symbol, ...]: ...

    @property
    def outputs(self) -> tuple[tuple[str, sp.Expr], ...]: ...


class _Printer(C99CodePrinter):
    """C99 with x*x for squares (what the Python printer's x**2 evaluates to)."""

    def _print_Pow(self, expr):  # noqa: N802 - SymPy's printer protocol
        if expr.exp == 2:
            base = self.parenthesize(expr.base, 100)
            return f"({base}*{base})"
        return super()._print_Pow(expr)


@dataclass(frozen=True)
class CFunction:
    """One emitted C function, as the templates render it: outputs through pointers."""

    name: str
    summary: str
    arguments: tuple[str, ...]
    outputs: tuple[str, ...]
    unused: tuple[str, ...]  # arguments the expressions do not use (cast to void)
    temporaries: tuple[tuple[str, str], ...]  # common subexpressions, in order
    results: tuple[tuple[str, str], ...]  # each output's C expression


# Which Python functions the C library carries, under which C name and comment, with which
# of their outputs (None: all).  The expressions and the argument order are the Python
# spec's.  (module, function, C name, outputs, comment):
C_FUNCTIONS: tuple[tuple[str, str, str, tuple[str, ...] | None, str], ...] = (
    (
        "offset",
        "state_from_outputs",
        "homovis_offset_state_from_outputs",
        None,
        "(x, z) of the axle from (h13, h33, phi): identities (7) of the offset camera.",
    ),
    (
        "homography",
        "controlled_outputs",
        "homovis_outputs",
        None,
        "h13, h33 of eq. (3) from the pose (principal point at the origin).",
    ),
    (
        "trajectories",
        "path_gain",
        "homovis_path_gain",
        ("g_t",),
        "g_t = alpha_x sin(k_t phi_t), Section IV-C.",
    ),
    (
        "trajectories",
        "phase_1",
        "homovis_phase_1",
        ("h13_d", "h33_d", "h13_d_dt", "h33_d_dt"),
        "Desired (h13, h33) and their time derivatives for t <= T1.",
    ),
    (
        "trajectories",
        "phase_2",
        "homovis_phase_2",
        ("h13_d", "h33_d", "h33_d_dt"),
        "Desired (h13, h33) and dh33_d/dt for T1 < t <= T2.",
    ),
    (
        "trajectories",
        "phase_2_fallback",
        "homovis_phase_2_fallback",
        None,
        "Phase 2 when |phi_t(T1)| < phi_t_min: h13_d decays to 0 like h33_d.",
    ),
    (
        "observer",
        "observer_prediction",
        "homovis_observer_prediction",
        None,
        "The observer's state after one period and its Jacobian F (row-major).",
    ),
    (
        "observer",
        "observer_measurement",
        "homovis_observer_measurement",
        None,
        "(h13, h33, phi, phi_t) of the observer's state and its Jacobian M (row-major).",
    ),
)
# The same for each kinematic model's module, ``{model}`` its name: (function, C name,
# outputs, comment).
MODEL_C_FUNCTIONS: tuple[tuple[str, str, tuple[str, ...] | None, str], ...] = (
    (
        "state_derivative",
        "homovis_{model}_state_derivative",
        None,
        "(x', z', phi') of the {model} model.",
    ),
    (
        "target_determinant",
        "homovis_{model}_target_determinant",
        None,
        "det L at the target (H = I), {model} model: the guard's scale.",
    ),
    (
        "control_law_parts",
        "homovis_{model}_control_law_parts",
        None,
        "(det L, det L v, det L omega) of eq. (9), {model} model.",
    ),
)
# Every function of these Python modules is carried as homovis_<name>, with its own summary.
WHOLE_MODULES = ("baselines", "extended", "car", "extended_car")

EXTENDED_GAINS = (
    ("alpha_x", "focal length the controller assumes [px]"),
    ("n_z", "plane normal estimate, < 0"),
    ("d", "plane distance estimate [m], > 0"),
    ("v_max", "largest |v| [m/s]"),
    ("omega_max", "largest |omega| [rad/s]; omega_f = v_max / ell must be below it"),
    ("ell", "shortest look-ahead of the cross phase [m]"),
    ("phi_max", "cross phase's heading bound [rad]"),
    ("phi_ahead", "home phase's heading bound, driving forward [rad]"),
    ("phi_behind", "home phase's heading bound, reversing [rad]"),
    ("k_h", "heading-tracking gain [1/s]"),
    ("k_z", "home phase's depth gain [1/s]"),
    ("kappa", "home phase's bearing gain [-]"),
    ("k_13", "final phase's gain on h13 [1/s]"),
    ("k_33", "final phase's gain on h33 - 1 [1/s]"),
    ("ell_align", "align phase's look-ahead 1 / k_e [m]"),
    ("phi_align", "align phase's heading bound [rad]"),
    *((s.name, extended_phases.ARGUMENT_DOCS[s.name]) for s in extended_phases.THRESHOLDS),
    ("bearing_from_h_m", "distance beyond which a held phi_t gives way to H's bearing [m]"),
    ("l_x", "lateral camera offset from the axle it assumes [m] (0: on the axle)"),
    ("l_z", "forward camera offset from the axle it assumes [m] (0: on the axle)"),
)

EXTENDED_CAR_GAINS = (
    ("alpha_x", "focal length the controller assumes [px]"),
    ("n_z", "plane normal estimate, < 0"),
    ("d", "plane distance estimate [m], > 0"),
    ("l_x", "lateral camera offset from the rear axle it assumes [m]"),
    ("l_z", "forward camera offset from the rear axle it assumes [m]"),
    ("wheelbase", "the car's wheelbase [m]"),
    ("curvature_max", "largest curvature tan(delta_max) / wheelbase [1/m]"),
    ("v_max", "largest |v| [m/s]"),
    ("k_e", "lateral gain of the heading reference before any manoeuvre [1/m]"),
    ("heading_ratio", "k_psi / k_e [-]"),
    ("room_lengths", "z_room = room_lengths / k_e [-]"),
    ("halvings", "how many manoeuvres halve k_e, at most [-]"),
    ("room_doublings", "how many manoeuvres double z_room, at most [-]"),
    ("max_manoeuvres", "how many times at most a car backs off [-]"),
    ("check_weight", "weight of a new frame in the averages the alignment check reads [-]"),
    ("flip_m", "|z_hat| beyond which the goal's side (ahead, behind) may change [m]"),
    ("k_z", "approach phase's depth gain [1/s]"),
    ("phi_ahead", "heading bound driving forward [rad]"),
    ("phi_behind", "heading bound reversing [rad]"),
    ("view_margin", "largest angle between the heading reference and the scene's bearing [rad]"),
    *((s.name, extended_car_phases.ARGUMENT_DOCS[s.name]) for s in extended_car_phases.THRESHOLDS),
)


def _emit(name: str, summary: str, spec: _Spec, outputs: Sequence[str] | None) -> CFunction:
    """The C function ``name`` of ``spec``'s expressions (those of ``outputs``), with CSE."""
    chosen = [(n, e) for n, e in spec.outputs if outputs is None or n in outputs]
    exprs = [sp.sympify(e) for _, e in chosen]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("tmp"), order="canonical")
    used = set().union(*(e.free_symbols for e in exprs))
    printer = _Printer()
    return CFunction(
        name,
        summary,
        tuple(s.name for s in spec.arguments),
        tuple(n for n, _ in chosen),
        tuple(s.name for s in spec.arguments if s not in used),
        tuple((s.name, printer.doprint(e)) for s, e in replacements),
        tuple((n, printer.doprint(e)) for (n, _), e in zip(chosen, reduced, strict=True)),
    )


def c_functions(modules: Mapping[str, Mapping[str, _Spec]]) -> list[CFunction]:
    """The C library's expression kernels, picked from the Python emitter's specs
    (``modules[module][function]``) by ``C_FUNCTIONS``, ``MODEL_C_FUNCTIONS`` and
    ``WHOLE_MODULES``."""
    functions = [
        _emit(c_name, summary, modules[module][function], outputs)
        for module, function, c_name, outputs, summary in C_FUNCTIONS
    ]
    for model in MODELS:
        for function, c_name, outputs, summary in MODEL_C_FUNCTIONS:
            name, text = c_name.format(model=model.name), summary.format(model=model.name)
            functions.append(_emit(name, text, modules[model.name][function], outputs))
    for module in WHOLE_MODULES:
        for spec in modules[module].values():
            functions.append(_emit(f"homovis_{spec.name}", spec.summary, spec, None))
    return functions


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        undefined=jinja2.StrictUndefined,
        autoescape=False,  # C, not HTML
    )


def generate_c(sources_note: str, modules: Mapping[str, Mapping[str, _Spec]]) -> dict[str, str]:
    """{file name: text} of the C header and source, rendered from the templates.

    Parameters
    ----------
    sources_note : str
        What the banner says the files were generated from.
    modules : dict
        The Python emitter's function specs, ``{module name: {function name: spec}}``.
    """
    functions = c_functions(modules)
    context = {
        "sources_note": sources_note,
        "sympy_version": sp.__version__,
        "statuses": STATUSES,
        "track_states": TRACK_STATES,
        "redetect_causes": REDETECT_CAUSES,
        "phases": PHASES,
        "symbol_docs": {name: SYMBOL_DOCS[symbol] for name, symbol in SYMBOLS.items()},
        "functions": functions,
        "functions_by_name": {f.name: f for f in functions},
        "extended_gains": EXTENDED_GAINS,
        "extended_car_gains": EXTENDED_CAR_GAINS,
        "switching": [
            {
                "controller": rules.name.removesuffix("_phases"),
                "phases": rules.phases,
                "measured": [s.name for s in rules.measured],
                "rules": rules.c_rules(_Printer()),
            }
            for rules in (extended_phases.SWITCHING, extended_car_phases.SWITCHING)
        ],
    }
    environment = _environment()
    return {
        name: environment.get_template(f"{name}.j2").render(context)
        for name in (HEADER_NAME, SOURCE_NAME)
    }

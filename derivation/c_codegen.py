"""Emit a dependency-free C99 controller (``homovis/generated/c/``) from the same derivation.

The expression bodies (eq. 3's h13 and h33, the kinematics, eq. 9 in closed form,
the Section IV-C trajectories) are printed from the SymPy expressions with common
subexpressions eliminated, exactly as for Python.  Around them a fixed template adds
what a robot needs: a documented trajectory-state struct with the values captured at
t = 0 and t = T1, the phase logic, eq. (10), the singularity guard and a status code.
No allocation, no globals, ``double`` throughout.  The C trajectories implement the
package defaults (g_t from phi_t(0); the phi_t-driven part of dh13_d/dt left out).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.printing.c import C99CodePrinter

from derivation import baselines, extended, extended_phases
from derivation import linearization as lin
from derivation.kinematics import MODELS
from derivation.perception import controlled_outputs
from derivation.phases import PHASES
from derivation.statuses import c_enum
from derivation.symbols import (
    SYMBOL_DOCS,
    SYMBOLS,
    T1,
    T2,
    alpha_x,
    d,
    g_t,
    h13,
    h13_0,
    h13_T1,
    h33,
    h33_0,
    k_t,
    n_z,
    nu13,
    nu33,
    omega,
    phi,
    phi_t,
    phi_t_T1,
    t,
    v,
    x,
    z,
)
from derivation.trajectories import path_gain, phase_1, phase_2, phase_2_fallback

HEADER_NAME = "homovis_controller.h"
SOURCE_NAME = "homovis_controller.c"


class _Printer(C99CodePrinter):
    """C99 with x*x for squares (what the Python printer's x**2 evaluates to)."""

    def _print_Pow(self, expr):  # noqa: N802 - SymPy's printer protocol
        if expr.exp == 2:
            base = self.parenthesize(expr.base, 100)
            return f"({base}*{base})"
        return super()._print_Pow(expr)


@dataclass(frozen=True)
class CFunction:
    """One emitted C function: outputs written through pointers."""

    name: str
    summary: str
    arguments: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]


def _emit(function: CFunction, printer: _Printer) -> tuple[str, str]:
    """(prototype, definition) of one function."""
    exprs = [sp.sympify(e) for _, e in function.outputs]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("tmp"), order="canonical")
    arguments = ", ".join(f"double {s.name}" for s in function.arguments)
    outputs = ", ".join(f"double *{name}" for name, _ in function.outputs)
    signature = f"void {function.name}({arguments}, {outputs})"
    used = set().union(*(e.free_symbols for e in exprs))
    body = [
        f"    (void){s.name}; /* not used by this model */"
        for s in function.arguments
        if s not in used
    ]
    body += [f"    const double {s.name} = {printer.doprint(e)};" for s, e in replacements]
    body += [
        f"    *{name} = {printer.doprint(e)};"
        for (name, _), e in zip(function.outputs, reduced, strict=True)
    ]
    prototype = f"/* {function.summary} */\n{signature};"
    return prototype, signature + "\n{\n" + "\n".join(body) + "\n}"


def _functions() -> list[CFunction]:
    h13_of_pose, h33_of_pose = controlled_outputs()
    first, second, fallback = phase_1(), phase_2(), phase_2_fallback()
    gain = path_gain()
    functions = [
        CFunction(
            "homovis_outputs",
            "h13, h33 of eq. (3) from the pose (principal point at the origin).",
            (x, z, phi, alpha_x, n_z, d),
            (("h13", h13_of_pose), ("h33", h33_of_pose)),
        ),
        CFunction(
            "homovis_path_gain",
            "g_t = alpha_x sin(k_t phi_t), Section IV-C.",
            (phi_t, alpha_x, k_t),
            (("g_t", gain),),
        ),
        CFunction(
            "homovis_phase_1",
            "Desired (h13, h33) and their time derivatives for t <= T1.",
            (t, h13_0, h33_0, g_t, T1),
            (
                ("h13_d", first.h13),
                ("h33_d", first.h33),
                ("h13_d_dt", first.h13_dt),
                ("h33_d_dt", first.h33_dt),
            ),
        ),
        CFunction(
            "homovis_phase_2",
            "Desired (h13, h33) and dh33_d/dt for T1 < t <= T2.",
            (t, h13_T1, phi_t, phi_t_T1, h33_0, T1, T2),
            (("h13_d", second.h13), ("h33_d", second.h33), ("h33_d_dt", second.h33_dt)),
        ),
        CFunction(
            "homovis_phase_2_fallback",
            "Phase 2 when |phi_t(T1)| < phi_t_min: h13_d decays to 0 like h33_d.",
            (t, h13_T1, h33_0, T1, T2),
            (
                ("h13_d", fallback.h13),
                ("h33_d", fallback.h33),
                ("h13_d_dt", fallback.h13_dt),
                ("h33_d_dt", fallback.h33_dt),
            ),
        ),
    ]
    for model in MODELS:
        det_l, v_scaled, omega_scaled = lin.control_law_parts(model)
        functions += [
            CFunction(
                f"homovis_{model.name}_state_derivative",
                f"(x', z', phi') of the {model.name} model.",
                (phi, v, omega),
                tuple(zip(("x_dot", "z_dot", "phi_dot"), model.state_derivative, strict=True)),
            ),
            CFunction(
                f"homovis_{model.name}_target_determinant",
                f"det L at the target (H = I), {model.name} model: the guard's scale.",
                (alpha_x, n_z, d, *model.parameters),
                (("det_l_target", lin.target_determinant(model)),),
            ),
            CFunction(
                f"homovis_{model.name}_control_law_parts",
                f"(det L, det L v, det L omega) of eq. (9), {model.name} model.",
                (h13, h33, phi, nu13, nu33, alpha_x, n_z, d, *model.parameters),
                (("det_l", det_l), ("v_scaled", v_scaled), ("omega_scaled", omega_scaled)),
            ),
        ]
    functions += [
        CFunction(f"homovis_{name}", summary, arguments, outputs)
        for name, summary, arguments, outputs in [
            *baselines.emitted_functions(),
            *extended.emitted_functions(),
        ]
    ]
    return functions


_HEADER_TOP = """\
#ifndef HOMOVIS_CONTROLLER_H
#define HOMOVIS_CONTROLLER_H

@STATUS_ENUM@
/* Gains and model knowledge (Section IV-B): n_z / d is the user's estimate. */
typedef struct {
    double k13;                    /* [1/s], paper: 1 */
    double k33;                    /* [1/s], paper: 0.2 */
    double alpha_x;                /* focal length the controller assumes [px] */
    double n_z;                    /* plane normal estimate, < 0 */
    double d;                      /* plane distance estimate [m], > 0 */
    double det_relative_threshold; /* guard: |det L| <= this * alpha_x |n_z| / d stops */
} homovis_gains;

@TRAJECTORY_STATE@"""


def _trajectory_state() -> str:
    """The trajectory-state struct: the switch times and options, then per phase of
    ``derivation/phases.py`` a captured flag (and a fallback flag), then the captured values."""
    flags = [
        f"    int captured_{spec.number};  /* 1 once phase {spec.number}'s values are captured */"
        for spec in PHASES
    ]
    flags += [
        f"    int fallback_{spec.number};  /* 1 if |{spec.fallback.captured}| < "
        f"{spec.fallback.below}: {spec.fallback.function} */"
        for spec in PHASES
        if spec.fallback
    ]
    values = [
        f"    double {name};  /* {SYMBOL_DOCS[SYMBOLS[name]]} */"
        for spec in PHASES
        for name, _ in spec.captures
    ]
    return (
        "/* Desired-trajectory state (Section IV-C, derivation/phases.py), one per robot.\n"
        "   Initialize with homovis_trajectory_init; homovis_desired fills the rest. */\n"
        "typedef struct {\n"
        "    double T1, T2;        /* switch times [s], 0 < T1 < T2 (paper: 40, 80) */\n"
        "    double k_t;           /* path curvature (paper: 1.5) */\n"
        "    double phi_t_min_rad; /* below this |phi_t(T1)| phase 2 decays h13_d instead */\n"
        + "\n".join(flags + values)
        + "\n} homovis_trajectory_state;\n"
    )


def _call(function: CFunction, prefix: str) -> tuple[list[str], str]:
    """(local declarations, call) of a generated C function, outputs into ``prefix_name``."""
    known = {"t": "t", "phi_t": "phi_t", "alpha_x": "alpha_x", "g_t": "g_t"}
    known.update({"T1": "state->T1", "T2": "state->T2"})
    arguments = [known.get(a.name, f"state->{a.name}") for a in function.arguments]
    outputs = [f"&{prefix}_{name}" for name, _ in function.outputs]
    declarations = [f"double {prefix}_{name};" for name, _ in function.outputs]
    return declarations, f"{function.name}({', '.join(arguments + outputs)});"


def _desired_body(functions: list[CFunction]) -> str:
    """homovis_desired after its argument checks: the captures and the phase chain, from
    ``derivation/phases.py`` (the rules are in its docstring)."""
    by_name = {f.name: f for f in functions}
    lines, begins = ["    double g_t;"], "0.0"
    for spec in PHASES:
        flag = f"state->captured_{spec.number}"
        lines.append(f"    if (t >= {begins} && !{flag}) {{")
        lines.append(f"        {flag} = 1;")
        lines += [f"        state->{name} = {source};" for name, source in spec.captures]
        if spec.fallback:
            fb = spec.fallback
            lines.append(
                f"        state->fallback_{spec.number} = "
                f"fabs(state->{fb.captured}) < state->{fb.below};"
            )
        lines.append("    }")
        begins = f"state->{spec.until}" if spec.until else begins
    lines.append("    homovis_path_gain(state->phi_t_0, alpha_x, state->k_t, &g_t);")
    slots = {"h13_d": 0, "h33_d": 1, "h13_d_dt": 2, "h33_d_dt": 3}
    for index, spec in enumerate(PHASES):
        keyword = "if" if index == 0 else "} else if"
        condition = f"t <= state->{spec.until}" if spec.until else None
        lines.append(f"    {keyword} ({condition}) {{" if condition else "    } else {")
        if spec.function is None:
            lines += [
                f"        desired[{i}] = {v};" for i, v in enumerate(("0.0", "1.0", "0.0", "0.0"))
            ]
            continue
        declarations, call = _call(by_name[f"homovis_{spec.function}"], "out")
        lines += [f"        {d}" for d in declarations] + [f"        {call}"]
        produced = {name for name, _ in by_name[f"homovis_{spec.function}"].outputs}
        for name, slot in slots.items():
            value = f"out_{name}" if name in produced else "0.0 /* no image gives this rate */"
            lines.append(f"        desired[{slot}] = {value};")
        if spec.fallback:
            fb = spec.fallback
            declarations, call = _call(by_name[f"homovis_{fb.function}"], "alt")
            lines.append(f"        if (state->fallback_{spec.number}) {{")
            lines += [f"            {d}" for d in declarations] + [f"            {call}"]
            lines += [f"            desired[{slots[name]}] = alt_{name};" for name in fb.replaces]
            lines.append("        }")
    lines.append("    }")
    return "\n".join(lines) + "\n"


_HEADER_BOTTOM = """
/* Set the switch times and clear the captured values.  Returns HOMOVIS_BAD_ARGUMENT
   unless 0 < T1 < T2, k_t > 0 and phi_t_min > 0. */
homovis_status homovis_trajectory_init(homovis_trajectory_state *state, double T1, double T2,
                                       double k_t, double phi_t_min);

/* Desired h13, h33 and their rates at time t from the measured h13, h33, phi_t. */
homovis_status homovis_desired(homovis_trajectory_state *state, double t, double h13, double h33,
                               double phi_t, double alpha_x, double desired[4]);

/* One control step (eqs. 9-10): measured h13, h33, phi, phi_t at time t -> (v, omega).
   ``rigid`` selects the rederived law (1) or the published law (0). */
homovis_status homovis_control(const homovis_gains *gains, homovis_trajectory_state *state,
                               int rigid, double t, double h13, double h33, double phi,
                               double phi_t, double *v, double *omega);

/* The guarded inverse of L alone: (nu13, nu33) -> (v, omega). */
homovis_status homovis_command(const homovis_gains *gains, int rigid, double h13, double h33,
                               double phi, double nu13, double nu33, double *v, double *omega);

@EXTENDED_PROTOTYPES@

#endif /* HOMOVIS_CONTROLLER_H */
"""

_SOURCE_LOGIC = """
static int is_finite_value(double value) { return isfinite(value) != 0; }

homovis_status homovis_trajectory_init(homovis_trajectory_state *state, double T1, double T2,
                                       double k_t, double phi_t_min)
{
    if (state == NULL || !(T1 > 0.0) || !(T2 > T1) || !(k_t > 0.0) || !(phi_t_min > 0.0)) {
        return HOMOVIS_BAD_ARGUMENT;
    }
    memset(state, 0, sizeof *state);
    state->T1 = T1;
    state->T2 = T2;
    state->k_t = k_t;
    state->phi_t_min_rad = phi_t_min;
    return HOMOVIS_OK;
}

homovis_status homovis_desired(homovis_trajectory_state *state, double t, double h13, double h33,
                               double phi_t, double alpha_x, double desired[4])
{
    if (state == NULL || desired == NULL) {
        return HOMOVIS_BAD_ARGUMENT;
    }
    if (!is_finite_value(t) || !is_finite_value(h13) || !is_finite_value(h33)
        || !is_finite_value(phi_t) || !is_finite_value(alpha_x)) {
        return HOMOVIS_NON_FINITE;
    }
@DESIRED_BODY@    return HOMOVIS_OK;
}

homovis_status homovis_command(const homovis_gains *gains, int rigid, double h13, double h33,
                               double phi, double nu13, double nu33, double *v, double *omega)
{
    double det_l, v_scaled, omega_scaled, det_l_target;
    if (gains == NULL || v == NULL || omega == NULL) {
        return HOMOVIS_BAD_ARGUMENT;
    }
    *v = 0.0;
    *omega = 0.0;
    if (!is_finite_value(h13) || !is_finite_value(h33) || !is_finite_value(phi)
        || !is_finite_value(nu13) || !is_finite_value(nu33)) {
        return HOMOVIS_NON_FINITE;
    }
    if (rigid) {
        homovis_rigid_control_law_parts(h13, h33, phi, nu13, nu33, gains->alpha_x, gains->n_z,
                                        gains->d, &det_l, &v_scaled, &omega_scaled);
        homovis_rigid_target_determinant(gains->alpha_x, gains->n_z, gains->d, &det_l_target);
    } else {
        homovis_printed_control_law_parts(h13, h33, phi, nu13, nu33, gains->alpha_x, gains->n_z,
                                          gains->d, &det_l, &v_scaled, &omega_scaled);
        homovis_printed_target_determinant(gains->alpha_x, gains->n_z, gains->d, &det_l_target);
    }
    if (!is_finite_value(det_l)) {
        return HOMOVIS_NON_FINITE;
    }
    if (!(fabs(det_l) > gains->det_relative_threshold * fabs(det_l_target))) {
        return HOMOVIS_SINGULAR;
    }
    if (!is_finite_value(v_scaled / det_l) || !is_finite_value(omega_scaled / det_l)) {
        return HOMOVIS_NON_FINITE; /* overflow of huge inputs */
    }
    *v = v_scaled / det_l;
    *omega = omega_scaled / det_l;
    return HOMOVIS_OK;
}

homovis_status homovis_control(const homovis_gains *gains, homovis_trajectory_state *state,
                               int rigid, double t, double h13, double h33, double phi,
                               double phi_t, double *v, double *omega)
{
    double desired[4];
    homovis_status status;
    if (gains == NULL || state == NULL || v == NULL || omega == NULL) {
        return HOMOVIS_BAD_ARGUMENT;
    }
    *v = 0.0;
    *omega = 0.0;
    status = homovis_desired(state, t, h13, h33, phi_t, gains->alpha_x, desired);
    if (status != HOMOVIS_OK) {
        return status;
    }
    return homovis_command(gains, rigid, h13, h33, phi,
                           desired[2] - gains->k13 * (h13 - desired[0]),
                           desired[3] - gains->k33 * (h33 - desired[1]), v, omega);
}
"""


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
    *((s.name, extended_phases.ARGUMENT_DOCS[s.name]) for s in extended_phases.THRESHOLDS),
)

_EXTENDED_STEP = """
homovis_status homovis_extended_control(const homovis_extended_gains *g, int *phase, double h13,
                                        double h33, double phi, double phi_t, double *v,
                                        double *omega)
{
    double x_hat, z_hat, heading, scale, omega_f, omega_c, bound;
    if (g == NULL || phase == NULL || v == NULL || omega == NULL) {
        return HOMOVIS_BAD_ARGUMENT;
    }
    *v = 0.0;
    *omega = 0.0;
    omega_f = g->v_max / g->ell;
    omega_c = g->omega_max - omega_f;
    homovis_offsets_from_entries(h13, h33, phi, g->alpha_x, g->n_z, g->d, &x_hat, &z_hat);
    *phase = homovis_extended_next_phase(g, *phase, h13, phi_t, z_hat);
    if (*phase == 1) {
        homovis_extended_cross(h13, h33, phi, g->alpha_x, g->n_z, g->d, g->v_max, g->ell,
                               g->phi_max, omega_c, g->k_h, v, omega, &heading);
    } else if (*phase == 2) {
        bound = z_hat < 0.0 ? g->phi_ahead : g->phi_behind;
        homovis_extended_home(h13, h33, phi, phi_t, g->alpha_x, g->n_z, g->d, g->v_max, omega_f,
                              omega_c, g->k_h, g->k_z, g->kappa, bound, v, omega, &heading);
    } else {
        homovis_extended_final(h13, h33, g->alpha_x, g->n_z, g->d, g->k_13, g->k_33, v, omega);
    }
    if (!is_finite_value(*v) || !is_finite_value(*omega)) {
        *v = 0.0;
        *omega = 0.0;
        return HOMOVIS_NON_FINITE;
    }
    scale = fmax(1.0, fmax(fabs(*v) / g->v_max, fabs(*omega) / g->omega_max));
    *v /= scale;
    *omega /= scale;
    return HOMOVIS_OK;
}
"""


def _extended_prototypes(next_phase_prototype: str) -> str:
    """The extended controller's gains struct and entry points (homovis/controllers/extended.py)."""
    fields = "".join(f"    double {name};  /* {doc} */\n" for name, doc in EXTENDED_GAINS)
    return (
        "/* The wide-basin controller `extended` (homovis.controllers.extended), field for field\n"
        "   its settings (angles in rad). */\n"
        f"typedef struct {{\n{fields}}} homovis_extended_gains;\n\n"
        + next_phase_prototype
        + "\n\n/* One step of the extended controller: the phase (0 before the first valid frame)\n"
        "   is updated in place; (v, omega) bounded by (v_max, omega_max). */\n"
        "homovis_status homovis_extended_control(const homovis_extended_gains *g, int *phase, "
        "double h13,\n                                        double h33, double phi, double "
        "phi_t, double *v,\n                                        double *omega);\n"
    )


def generate_c(sources_note: str) -> dict[str, str]:
    """{file name: text} of the C header and source."""
    printer = _Printer()
    functions = _functions()
    emitted = [_emit(f, printer) for f in functions]
    next_phase_prototype, next_phase = extended_phases.c_source(printer)
    banner = (
        f"/* Generated by `python -m derivation` from {sources_note}.\n"
        " * Do not edit: change the derivation and regenerate (see README).\n"
        f" * SymPy {sp.__version__}. C99, no allocation, no globals. */\n"
    )
    header = (
        banner
        + _HEADER_TOP.replace("@STATUS_ENUM@", c_enum()).replace(
            "@TRAJECTORY_STATE@", _trajectory_state()
        )
        + "\n/* Expression kernels, generated from SymPy with CSE. */\n"
        + "\n\n".join(p for p, _ in emitted)
        + "\n"
        + _HEADER_BOTTOM.replace(
            "@EXTENDED_PROTOTYPES@", _extended_prototypes(next_phase_prototype)
        )
    )
    source = (
        banner
        + f'#include "{HEADER_NAME}"\n\n'
        + "#include <math.h>\n#include <stddef.h>\n#include <string.h>\n\n"
        + "\n\n".join(definition for _, definition in emitted)
        + "\n"
        + _SOURCE_LOGIC.replace("@DESIRED_BODY@", _desired_body(functions))
        + "\n"
        + next_phase
        + "\n"
        + _EXTENDED_STEP
    )
    return {HEADER_NAME: header, SOURCE_NAME: source}

"""Every derived equation set beside the paper's printed one.

``comparisons()`` lists them; each ``Comparison`` knows its equation number,
the kinematic model it was derived under (if any) and both expressions.  The
verdicts are computed, never stored: the tests and the report decide what they
mean.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cache, cached_property

import sympy as sp

from derivation import linearization as lin
from derivation import paper
from derivation.equality import Verdict, compare
from derivation.kinematics import MODELS, KinematicModel
from derivation.lyapunov import lyapunov_function, lyapunov_rate
from derivation.perception import (
    ENTRY_NAMES,
    homography_centre_form,
    homography_entries,
    homography_translation_form,
    normalized_homography,
)
from derivation.symbols import alpha_x, d, n_z, phi_d_dot, phi_t, x, y0, z, z_d_dot


@dataclass(frozen=True)
class Comparison:
    """A derived expression and the printed one it should (or should not) equal."""

    key: str  # stable identifier used by the tests, e.g. "eq6.h13.rigid"
    title: str
    derived: sp.Expr | sp.Matrix
    printed: sp.Expr | sp.Matrix
    model: str | None = None

    @cached_property
    def verdict(self) -> Verdict:
        if isinstance(self.derived, sp.MatrixBase):
            return _entrywise(self.derived, sp.Matrix(self.printed))
        return compare(self.derived, self.printed)


def _entrywise(derived: sp.MatrixBase, printed: sp.MatrixBase) -> Verdict:
    """Compare matrices entry by entry; the verdict says how each entry was decided."""
    methods = []
    for index, (a, b) in enumerate(zip(derived, printed, strict=True)):
        row, column = divmod(index, derived.cols)
        verdict = compare(a, b)
        if not (verdict.decided and verdict.equal):
            return replace(verdict, method=f"entry ({row}, {column}): {verdict.method}")
        methods.append(f"({row}, {column}) {verdict.method}")
    return Verdict(equal=True, method="entrywise: " + "; ".join(methods))


def _in_output_space(expr: sp.Expr) -> sp.Expr:
    return expr.subs(lin.pose_from_outputs())


def _model_comparisons(model: KinematicModel) -> list[Comparison]:
    m = model.name
    h13_rate, h33_rate = lin.output_rates(model)
    return [
        Comparison(
            f"eq6.h13.{m}", "h13' (eq. 6)", _in_output_space(h13_rate), paper.EQ6_OUTPUT_RATES[0], m
        ),
        Comparison(
            f"eq6.h33.{m}", "h33' (eq. 6)", _in_output_space(h33_rate), paper.EQ6_OUTPUT_RATES[1], m
        ),
        Comparison(
            f"eq8.{m}",
            "decoupling matrix L (eq. 8)",
            lin.decoupling_matrix(model),
            paper.EQ8_DECOUPLING,
            m,
        ),
        Comparison(
            f"eq9.{m}",
            "control matrix L^-1 (eq. 9)",
            lin.control_matrix(model),
            paper.EQ9_CONTROL_MATRIX,
            m,
        ),
        Comparison(
            f"eq9.identity.{m}",
            "L L^-1 = I",
            lin.decoupling_matrix(model) * lin.control_matrix(model),
            sp.eye(2),
            m,
        ),
        Comparison(
            f"detL.{m}",
            "det L in (h13, h33, phi)",
            lin.decoupling_determinant(model),
            paper.DET_L,
            m,
        ),
        Comparison(
            f"detL.pose.{m}",
            "det L in (x, z, phi), up to -alpha_x n_z / d",
            lin.decoupling_determinant_pose(model),
            -alpha_x * n_z / d * paper.DET_L_POSE,
            m,
        ),
        Comparison(
            f"eq11.{m}",
            "invertibility condition (11)",
            lin.singularity_condition(model),
            paper.EQ11_CONDITION,
            m,
        ),
        Comparison(
            f"eq13.{m}",
            "Lyapunov rate (13), constant references",
            lyapunov_rate(model).subs({z_d_dot: 0, phi_d_dot: 0}),
            paper.EQ13_LYAPUNOV_RATE,
            m,
        ),
    ]


@cache
def comparisons() -> tuple[Comparison, ...]:
    """All comparisons, model-independent ones first."""
    entries = homography_entries()
    on_line = {x: -z * sp.tan(phi_t)}
    items = [
        Comparison(
            "eq1.forms",
            "the two forms of eq. (1), general K",
            homography_translation_form(),
            homography_centre_form(),
        ),
        Comparison(
            "eq2.row2.y0=0",
            "row 2 of H is (0, 1, 0) when y0 = 0 (any alpha, x0, skew)",
            normalized_homography()[1, :].subs(y0, 0),
            sp.Matrix([[0, 1, 0]]),
        ),
        Comparison(
            "eq2.row2.general",
            "row 2 of H is (0, 1, 0) for a general K",
            normalized_homography()[1, :],
            sp.Matrix([[0, 1, 0]]),
        ),
        *(
            Comparison(f"eq3.{name}", f"{name} (eq. 3)", entries[name], paper.EQ3_ENTRIES[name])
            for name in ENTRY_NAMES
        ),
        *(
            Comparison(f"eq7.{i}", f"identity {i} of (7)", _in_output_space(lhs), rhs)
            for i, (lhs, rhs) in enumerate(paper.EQ7_IDENTITIES, start=1)
        ),
        Comparison("eq12", "Lyapunov function (12)", lyapunov_function(), paper.EQ12_LYAPUNOV),
        Comparison(
            "stability.h13_on_line",
            "h13 at x = -z tan(phi_t) (Section IV-D)",
            entries["h13"].subs(on_line),
            paper.STABILITY_H13,
        ),
        Comparison(
            "stability.h33_on_line",
            "h33 at x = -z tan(phi_t) (Section IV-D)",
            entries["h33"].subs(on_line),
            paper.STABILITY_H33,
        ),
    ]
    for model in (m for m in MODELS if m.in_paper):  # the paper prints no offset model
        items.append(
            Comparison(
                f"eq4.{model.name}",
                "state derivative vs eq. (4) as printed",
                sp.Matrix(model.state_derivative),
                sp.Matrix(paper.EQ4_STATE_DERIVATIVE),
                model.name,
            )
        )
        items.extend(_model_comparisons(model))
    return tuple(items)


def by_key() -> dict[str, Comparison]:
    return {c.key: c for c in comparisons()}


def markdown_table(items: tuple[Comparison, ...] | list[Comparison]) -> str:
    """The comparisons as a Markdown table (key, what, model, verdict), for notebooks."""
    lines = ["| key | what | model | verdict |", "|---|---|---|---|"]
    for item in items:
        verdict = str(item.verdict).replace("|", "\\|")
        lines.append(f"| `{item.key}` | {item.title} | {item.model or '—'} | {verdict} |")
    return "\n".join(lines)

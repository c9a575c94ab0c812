"""SymPy expression -> backend-neutral Python source.

The emitted code calls elementary functions as ``xp.<name>``, where ``xp`` is
a namespace passed at call time: ``math`` for fast scalars, ``numpy`` (>= 2,
which has the array-API names ``atan``/``atan2``/``acos``) for arrays with broadcasting,
``casadi`` for SX/MX graphs.  The tree walk uses an explicit table and raises
on any node it does not know, so an unsupported expression fails at
generation time, never at run time.
"""

from __future__ import annotations

import sympy as sp

# SymPy function class -> name shared by math, numpy>=2 and casadi.
FUNCTION_NAMES: dict[type, str] = {
    sp.sin: "sin",
    sp.cos: "cos",
    sp.tan: "tan",
    sp.atan: "atan",
    sp.tanh: "tanh",
    sp.atan2: "atan2",
    sp.acos: "acos",
    sp.exp: "exp",
    sp.log: "log",
}

# Binding strength used to decide parentheses.
_ATOM, _POW, _UNARY, _MUL, _ADD = 5, 4, 3, 2, 1


class UnsupportedExpression(TypeError):
    """Raised for a SymPy node the printer has no rule for."""


def to_source(expr: sp.Expr) -> str:
    """Python source for ``expr`` (see module docstring)."""
    return _print(sp.sympify(expr))[0]


def _wrap(printed: tuple[str, int], level: int) -> str:
    text, strength = printed
    return f"({text})" if strength < level else text


def _number(value: sp.Number) -> tuple[str, int]:
    if value.is_Integer:
        text = str(int(value))
    elif value.is_Rational:
        return (f"({int(value.p)}/{int(value.q)})", _ATOM)
    elif value.is_Float:
        text = repr(float(value))
    else:
        raise UnsupportedExpression(f"number {value!r}")
    return (text, _UNARY if text.startswith("-") else _ATOM)


def _print(expr: sp.Expr) -> tuple[str, int]:
    if expr.is_Symbol:
        return (expr.name, _ATOM)
    if expr.is_Number:
        return _number(expr)
    if expr is sp.pi:
        return ("3.141592653589793", _ATOM)
    if isinstance(expr, sp.Add):
        return _add(expr)
    if isinstance(expr, sp.Mul):
        return _mul(expr)
    if isinstance(expr, sp.Pow):
        return _pow(expr)
    if type(expr) in FUNCTION_NAMES:
        args = ", ".join(_print(a)[0] for a in expr.args)
        return (f"xp.{FUNCTION_NAMES[type(expr)]}({args})", _ATOM)
    raise UnsupportedExpression(f"no rule for {type(expr).__name__}: {expr}")


def _add(expr: sp.Add) -> tuple[str, int]:
    terms = sorted(expr.args, key=sp.default_sort_key)
    text = _wrap(_print(terms[0]), _ADD)
    for term in terms[1:]:
        if term.as_coeff_Mul()[0].is_negative:
            text += " - " + _wrap(_print(-term), _MUL)
        else:
            text += " + " + _wrap(_print(term), _ADD + 1)
    return (text, _ADD)


def _mul(expr: sp.Mul) -> tuple[str, int]:
    coefficient, _ = expr.as_coeff_Mul()
    if coefficient.is_negative:
        return ("-" + _wrap(_print(-expr), _UNARY), _UNARY)
    numerator, denominator = [], []
    for factor in sorted(expr.args, key=sp.default_sort_key):
        base, exponent = factor.as_base_exp()
        if exponent.is_Number and exponent.is_negative:
            denominator.append(base if exponent == -1 else sp.Pow(base, -exponent))
        elif factor.is_Rational and factor.q != 1:
            if factor.p != 1:
                numerator.append(sp.Integer(factor.p))
            denominator.append(sp.Integer(factor.q))
        else:
            numerator.append(factor)
    top = " * ".join(_wrap(_print(f), _MUL) for f in numerator) or "1"
    if not denominator:
        return (top, _MUL)
    bottom = " * ".join(_wrap(_print(f), _MUL) for f in denominator)
    if len(denominator) > 1:
        bottom = f"({bottom})"
    return (f"{top} / {bottom}", _MUL)


def _pow(expr: sp.Pow) -> tuple[str, int]:
    base, exponent = expr.args
    if exponent == sp.Rational(1, 2):
        return (f"xp.sqrt({_print(base)[0]})", _ATOM)
    if exponent == -sp.Rational(1, 2):
        return (f"1 / xp.sqrt({_print(base)[0]})", _MUL)
    if exponent == -1:
        return (f"1 / {_wrap(_print(base), _POW)}", _MUL)
    if exponent.is_Integer and exponent < 0:
        return (f"1 / {_wrap(_print(base), _POW)}**{int(-exponent)}", _MUL)
    if exponent.is_Integer:
        return (f"{_wrap(_print(base), _POW + 1)}**{int(exponent)}", _POW)
    if exponent.is_Rational and exponent.q == 2:  # b**(p/2) = sqrt(b)**p
        root = f"xp.sqrt({_print(base)[0]})"
        if exponent < 0:
            return (f"1 / {root}**{int(-exponent.p)}", _MUL)
        return (f"{root}**{int(exponent.p)}", _POW)
    raise UnsupportedExpression(f"power with exponent {exponent}: {expr}")

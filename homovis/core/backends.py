"""Calling the generated functions from NumPy and CasADi.

The functions in ``homovis.generated`` return a plain tuple (or a single value
when they have one output), with constant outputs as Python numbers.  These
helpers turn them into what each ecosystem expects: a NumPy array with the
outputs on the last axis, or a ``casadi.Function`` with named inputs and outputs.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Any

import numpy as np

from homovis.core.validation import InputError


@functools.cache
def argument_names(function: Callable[..., Any]) -> tuple[str, ...]:
    """A generated function's arguments in their fixed order, without ``xp``.

    Parameters
    ----------
    function : callable
        A function of ``homovis.generated``.

    Returns
    -------
    tuple of str
        The argument names.
    """
    return tuple(p for p in inspect.signature(function).parameters if p != "xp")


@functools.cache
def output_names(function: Callable[..., Any]) -> tuple[str, ...]:
    """The names of a generated function's outputs, from its module's ``OUTPUTS`` table.

    Parameters
    ----------
    function : callable
        A function of ``homovis.generated``.

    Returns
    -------
    tuple of str
        The output names, in the order the function returns them.
    """
    module = inspect.getmodule(function)
    if module is None or not hasattr(module, "OUTPUTS"):
        raise InputError(f"{function!r} is not a function of homovis.generated")
    return module.OUTPUTS[function.__name__]


def as_tuple(outputs: Any) -> tuple:
    """A generated function's return value as a tuple of outputs.

    Parameters
    ----------
    outputs : object
        What the function returned: one value or a tuple of them.

    Returns
    -------
    tuple
        The outputs.
    """
    return outputs if isinstance(outputs, tuple) else (outputs,)


def call_named(function: Callable[..., Any], values: dict[str, Any], xp: Any = np) -> dict:
    """Call a generated function with its arguments taken by name.

    Parameters
    ----------
    function : callable
        A function of ``homovis.generated``.
    values : dict
        At least every argument of ``function`` by name (extra entries are ignored).
    xp : module
        ``numpy``, ``math`` or ``casadi``: the elementary functions to evaluate with.

    Returns
    -------
    dict
        The outputs by name.
    """
    outputs = function(*[values[name] for name in argument_names(function)], xp=xp)
    return dict(zip(output_names(function), as_tuple(outputs), strict=True))


def evaluate(function: Callable[..., Any], *args: Any) -> np.ndarray:
    """Evaluate a generated function on broadcastable arrays (NumPy).

    Parameters
    ----------
    function : callable
        A function of ``homovis.generated``.
    *args : array_like
        Its arguments in their fixed order (``argument_names``), broadcastable together.

    Returns
    -------
    numpy.ndarray
        Shape ``broadcast(args) + (number of outputs,)``.
    """
    arrays = [np.asarray(a, dtype=float) for a in args]
    outputs = as_tuple(function(*arrays, xp=np))
    return np.stack(np.broadcast_arrays(*arrays, *outputs)[len(arrays) :], axis=-1)


def casadi_function(function: Callable[..., Any], name: str | None = None):
    """A generated function as a ``casadi.Function`` of SX scalars.

    Parameters
    ----------
    function : callable
        A function of ``homovis.generated``.
    name : str, optional
        The CasADi function's name; the generated function's by default.

    Returns
    -------
    casadi.Function
        Inputs and outputs named as the generated function's.
    """
    import casadi

    inputs = [casadi.SX.sym(a) for a in argument_names(function)]
    outputs = [casadi.SX(o) for o in as_tuple(function(*inputs, xp=casadi))]
    return casadi.Function(
        name or function.__name__,
        inputs,
        outputs,
        list(argument_names(function)),
        list(output_names(function)),
    )

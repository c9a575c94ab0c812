"""Checks at the user boundary: a failure names the parameter, its value and the allowed range."""

from __future__ import annotations

import math
from dataclasses import MISSING, fields, is_dataclass
from typing import Any

import numpy as np


class InputError(ValueError):
    """Bad input from a user: a parameter outside its allowed range, named in the message.

    Only this error means "the user asked for something invalid" (the CLI exits 2 with one
    line); any other exception is a bug and keeps its traceback.

    Parameters
    ----------
    message : str
        What was wrong: the parameter's name, the allowed range and the value given.
    """


def require_finite(name: str, value: Any) -> np.ndarray:
    """``value`` as a float array, checked finite.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : array_like
        Numbers of any shape.

    Returns
    -------
    numpy.ndarray
        ``value`` as float.

    Raises
    ------
    InputError
        If ``value`` is not numeric, or an entry is NaN or infinite.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numbers, got {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name} must be finite, got {_show(value)}")
    return array


def require_positive(name: str, value: float) -> float:
    """A finite number > 0.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : float
        The number, in the parameter's own unit.

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    InputError
        If ``value`` is not a finite number > 0.
    """
    number = _scalar(name, value)
    if not number > 0:
        raise InputError(f"{name} must be > 0, got {number!r}")
    return number


def require_nonnegative(name: str, value: float) -> float:
    """A finite number >= 0.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : float
        The number, in the parameter's own unit.

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    InputError
        If ``value`` is not a finite number >= 0.
    """
    number = _scalar(name, value)
    if not number >= 0:
        raise InputError(f"{name} must be >= 0, got {number!r}")
    return number


def require_in_range(name: str, value: float, low: float, high: float) -> float:
    """A finite number in the closed interval [low, high].

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : float
        The number, in the parameter's own unit.
    low, high : float
        The allowed interval, same unit.

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    InputError
        If ``value`` is not finite or lies outside [low, high].
    """
    number = _scalar(name, value)
    if not low <= number <= high:
        raise InputError(f"{name} must be in [{low}, {high}], got {number!r}")
    return number


def require_count(name: str, value: int, minimum: int) -> int:
    """An integer >= ``minimum`` (booleans are not counts).

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : int
        The count.
    minimum : int
        The smallest allowed count.

    Returns
    -------
    int
        ``value``.

    Raises
    ------
    InputError
        If ``value`` is not an integer, or is below ``minimum``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def require_within(name: str, value: Any, bound: tuple[float, float]) -> float | int:
    """A value within its documented bound: an integer if both ends are integers, else a
    finite number in the closed interval.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : object
        The value, in the parameter's own unit.
    bound : tuple
        (low, high), same unit; integers for a count.

    Returns
    -------
    float or int
        ``value``.

    Raises
    ------
    InputError
        If ``value`` is of the wrong type or outside the bound.
    """
    low, high = bound
    if isinstance(low, int) and isinstance(high, int):
        count = require_count(name, value, low)
        if count > high:
            raise InputError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
        return count
    return require_in_range(name, value, low, high)


def require_choice(name: str, value: Any, allowed: list[str] | tuple[str, ...]) -> str:
    """One of a fixed set of names.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : object
        What was given.
    allowed : list of str or tuple of str
        The names accepted, shown in the message as given (sort a set or a dict's keys first).

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    InputError
        If ``value`` is not one of ``allowed``; the message names the parameter, the names
        allowed and the value given.
    """
    if not isinstance(value, str) or value not in allowed:
        raise InputError(f"{name} must be one of {allowed}, got {value!r}")
    return value


def require_bounds(
    settings: Any, bounds: dict[str, tuple[float, float]], optional: tuple[str, ...] = ()
) -> None:
    """Check every field named in ``bounds`` (``require_within``): the one bound check of the
    settings classes, whose ``BOUNDS`` tables the reliability page lists.

    Parameters
    ----------
    settings : object
        A settings instance.
    bounds : dict
        Field name -> (low, high).
    optional : tuple of str
        Fields that may also be None.

    Raises
    ------
    InputError
        Naming the first field of the wrong type or outside its bound.
    """
    for name, bound in bounds.items():
        value = getattr(settings, name)
        if not (value is None and name in optional):
            require_within(name, value, bound)


def require_known_fields(name: str, record: dict[str, Any], settings_type: type) -> None:
    """A record of a settings dataclass has only that class's fields, and every field without
    a default (a record read back from JSON, say); a type that is not a dataclass checks its
    own arguments.

    Parameters
    ----------
    name : str
        What the record is, for the message.
    record : dict
        Field name -> value.
    settings_type : type
        The class the record will construct.

    Raises
    ------
    InputError
        Naming the unknown entries, or the missing ones.
    """
    if not is_dataclass(settings_type):
        return
    unknown = set(record) - {f.name for f in fields(settings_type)}
    if unknown:
        raise InputError(f"{name} has unknown entries {sorted(unknown)}")
    missing = [
        f.name
        for f in fields(settings_type)
        if f.init and f.name not in record and f.default is MISSING and f.default_factory is MISSING
    ]
    if missing:
        raise InputError(f"{name} misses entries {missing}")


def require_offset(name: str, value: Any) -> tuple[float, float]:
    """A camera offset on the robot: two finite numbers, each within 5 m.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : sequence of float
        (forward l_z, lateral l_x) from the axle [m].

    Returns
    -------
    tuple of float
        (forward, lateral) [m].

    Raises
    ------
    InputError
        If ``value`` is not two finite numbers within 5 m.
    """
    array = require_finite(name, value)
    if array.shape != (2,) or np.any(np.abs(array) > 5.0):
        raise InputError(
            f"{name} must be (forward, lateral) in metres, each in [-5, 5], got {value!r}"
        )
    return float(array[0]), float(array[1])


def require_points(name: str, value: Any) -> np.ndarray:
    """Pixel coordinates, checked.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : array_like
        (..., n, 2) pixel coordinates [px].

    Returns
    -------
    numpy.ndarray
        ``value`` as float, shape (..., n, 2).

    Raises
    ------
    InputError
        If the shape is not (..., n, 2) or an entry is not finite.
    """
    array = require_finite(name, value)
    if array.ndim < 2 or array.shape[-1] != 2:
        raise InputError(f"{name} must have shape (..., n, 2), got shape {array.shape}")
    return array


def _scalar(name: str, value: Any) -> float:
    if isinstance(value, (str, bytes, bool, np.bool_)):  # float() would take "0.3" and True
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise InputError(f"{name} must be finite, got {number!r}")
    return number


def _show(value: Any) -> str:
    array = np.asarray(value)
    return (
        repr(value)
        if array.size <= 6
        else f"an array of shape {array.shape} with non-finite entries"
    )

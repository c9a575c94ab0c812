"""Numba compilation for the runtime's kernels: one decorator, cached on disk.

``jit`` compiles in nopython mode without the GIL and caches the machine code beside the
module (the first import on a fresh checkout compiles; later imports load).  Arithmetic
follows NumPy's IEEE rules (``error_model="numpy"``): a division by zero gives inf or NaN,
which the kernels' finite checks turn into a status, never an exception half-way through a
batch (Numba's default raises ``ZeroDivisionError``).  Numba keys its cache on the source
file of each kernel, not on these options: after changing them, delete the ``*.nbi`` and
``*.nbc`` files under ``homovis/`` (a fresh clone has none).  The functions of
``homovis.generated`` compile as they are: their ``xp`` argument defaults to NumPy, whose
scalar functions Numba provides, so a kernel calls ``jit(generated.module.function)`` and the
expressions are never written a second time.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba
import numpy as np

_Function = TypeVar("_Function", bound=Callable[..., Any])


def jit(function: _Function) -> _Function:
    """``function`` compiled in nopython mode, cached on disk.

    Parameters
    ----------
    function : callable
        A module-level function of scalars and NumPy arrays.

    Returns
    -------
    callable
        The compiled dispatcher (callable from Python and from other compiled functions).
    """
    compiled = numba.njit(cache=True, nogil=True, error_model="numpy")
    return compiled(function)  # type: ignore[return-value]


def field_vector(settings: Any, names: tuple[str, ...]) -> np.ndarray:
    """The fields ``names`` of a settings object as one float vector (a kernel's settings).

    Parameters
    ----------
    settings : object
        A settings dataclass (e.g. ``ExtendedControl``).
    names : tuple of str
        The attributes, in the kernel's order.

    Returns
    -------
    numpy.ndarray
        (len(names),) the values as floats.
    """
    return np.array([float(getattr(settings, name)) for name in names])

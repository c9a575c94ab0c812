"""Numba compilation for the runtime's kernels: one decorator, cached on disk.

``jit`` compiles in nopython mode without the GIL and caches the machine code beside the
module (the first import on a fresh checkout compiles; later imports load).  Arithmetic
follows NumPy's IEEE rules (``error_model="numpy"``): a division by zero gives inf or NaN,
which the kernels' finite checks turn into a status, never an exception half-way through a
batch (Numba's default raises ``ZeroDivisionError``).  Numba keys its cache on the source
file of each kernel, not on these options: after changing them, delete the ``*.nbi`` and
``*.nbc`` files under ``homovis/`` (a fresh clone has none); a change in ``homovis.generated``
deletes them by itself (``homovis.core.kernel_cache``).  A kernel compiled without the GIL
can share a batch among threads: ``over_runs`` splits the runs into one contiguous range per
thread, one thread per core unless ``set_threads`` says otherwise (a process pool's workers
share the cores out: ``shared_cores``).  The functions of
``homovis.generated`` compile as they are: their ``xp`` argument defaults to NumPy, whose
scalar functions Numba provides, so a kernel calls ``jit(generated.module.function)`` and the
expressions are never written a second time.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from functools import cache
from typing import Any, TypeVar

import numba
import numpy as np

from homovis.core.kernel_cache import drop_stale_caches
from homovis.core.validation import require_in_range

# Before any kernel loads: cached kernels compiled from other code are deleted (Numba's cache
# sees neither a change in homovis.generated nor one in another kernel's file; kernel_cache).
drop_stale_caches()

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


@jit
def copy_into(destination: np.ndarray, source: np.ndarray) -> None:
    """``destination[...] = source`` for two arrays of one shape, element by element, in a kernel.

    Numba compiles an assignment of one array to another through its broadcasting machinery
    and that machinery's error messages, which costs seconds of compile time where this loop
    costs a tenth (docs/benchmarks.md, "Compile time", has the figures).

    Parameters
    ----------
    destination : numpy.ndarray
        Written.
    source : numpy.ndarray
        Of ``destination``'s shape.
    """
    if destination.shape != source.shape:
        raise ValueError("copy_into: the two arrays' shapes differ")
    for index in np.ndindex(source.shape):
        destination[index] = source[index]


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


def kernel_array(array: np.ndarray) -> np.ndarray:
    """``array`` as a kernel argument: C-contiguous and writable, copied only if it is not.

    Numba compiles one machine-code version per argument layout and write flag: a strided
    view or a read-only broadcast would compile a kernel anew (about 7 s for the front end's
    ``frame_batch``, on a fresh checkout).  Passing every array through here keeps one
    version per kernel.

    Parameters
    ----------
    array : numpy.ndarray
        Any layout, any dtype (kept).

    Returns
    -------
    numpy.ndarray
        ``array`` itself when already C-contiguous and writable, else a copy.
    """
    flags = array.flags
    if flags.c_contiguous and flags.writeable:  # the usual case, without np.require's cost
        return array
    return np.require(array, requirements=("C", "W"))


# Below this many runs a batch is one call: handing a range to a thread costs tens of µs.
THREADED_FROM_RUNS = 8
# the cores this process may use (platforms without sched_getaffinity: all of them)
CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
_threads = {"count": CORES}  # what over_runs uses in this process (set_threads)


@cache
def _pool(workers: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=workers)


def set_threads(count: int) -> None:
    """How many threads ``over_runs`` shares a batch among in this process (1: one call).

    A pool of worker processes gives each ``shared_cores(processes)`` (as its initializer), so
    that processes times threads does not exceed the cores.

    Parameters
    ----------
    count : int
        Threads, at least 1 (default: the cores this process may use).
    """
    _threads["count"] = int(require_in_range("threads", count, 1, 1024))


def shared_cores(processes: int) -> int:
    """The threads each of ``processes`` worker processes may use: the cores shared out.

    Parameters
    ----------
    processes : int
        Worker processes on this machine.

    Returns
    -------
    int
        max(1, cores // processes).
    """
    return max(1, CORES // max(1, processes))


def process_pool(workers: int = CORES) -> ProcessPoolExecutor:
    """A pool of worker processes that share the cores out: each runs ``set_threads`` with
    ``shared_cores(workers)`` as its initializer.

    Parameters
    ----------
    workers : int
        Worker processes (default: the cores).

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    threads = (shared_cores(workers),)
    return ProcessPoolExecutor(workers, initializer=set_threads, initargs=threads)


def over_runs(kernel: Callable[..., Any], runs: int, *args: Any) -> None:
    """``kernel((first, stop), *args)`` over ranges that cover ``runs``, one per core, on
    threads (one call below ``THREADED_FROM_RUNS``).

    The kernel must hold no GIL (``jit`` compiles so) and write only its range's rows; the
    result is then the same however the runs are split.

    Parameters
    ----------
    kernel : callable
        A compiled kernel whose first argument is the (first, stop) range of runs.
    runs : int
        The batch's size.
    *args
        The kernel's other arguments.
    """
    workers = _threads["count"]
    if runs < THREADED_FROM_RUNS or workers == 1:
        kernel((0, runs), *args)
        return
    bounds = [round(runs * k / workers) for k in range(workers + 1)]
    ranges = [(a, b) for a, b in zip(bounds, bounds[1:], strict=False) if b > a]
    for done in [_pool(workers).submit(kernel, chunk, *args) for chunk in ranges]:
        done.result()

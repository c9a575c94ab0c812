"""The runtime's one Numba decorator (NumPy's IEEE arithmetic, no exceptions mid-batch) and
the threads a batch is shared among."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homovis.core import compiled
from homovis.core.compiled import jit
from homovis.core.validation import InputError


def _ratios(numerators: np.ndarray, denominators: np.ndarray) -> np.ndarray:
    out = np.empty(len(numerators))
    for k in range(len(numerators)):
        out[k] = numerators[k] / denominators[k]
    return out


def test_a_division_by_zero_gives_what_numpy_gives_instead_of_raising():
    numerators, denominators = np.array([1.0, -1.0, 0.0, 2.0]), np.array([0.0, 0.0, 0.0, 4.0])
    got = jit(_ratios)(numerators, denominators)
    with np.errstate(divide="ignore", invalid="ignore"):
        expected = numerators / denominators
    np.testing.assert_array_equal(got, expected)  # inf, -inf, NaN, 0.5
    assert math.isnan(got[2]) and got[0] == math.inf


def test_a_batch_is_shared_among_the_threads_set_and_one_thread_makes_one_call():
    spans = []

    def kernel(span):  # records the ranges it is given
        spans.append(span)

    try:
        compiled.set_threads(2)
        compiled.over_runs(kernel, 20)
        assert sorted(spans) == [(0, 10), (10, 20)]
        spans.clear()
        compiled.over_runs(kernel, compiled.THREADED_FROM_RUNS - 1)  # a small batch: one call
        assert spans == [(0, compiled.THREADED_FROM_RUNS - 1)]
        spans.clear()
        compiled.set_threads(1)
        compiled.over_runs(kernel, 20)
        assert spans == [(0, 20)]
    finally:
        compiled.set_threads(compiled.CORES)


def test_worker_processes_share_the_cores_out():
    assert compiled.shared_cores(1) == compiled.CORES
    assert compiled.shared_cores(compiled.CORES) == 1
    assert compiled.shared_cores(4 * compiled.CORES) == 1
    with pytest.raises(InputError, match="threads"):
        compiled.set_threads(0)


def _threads_in_this_process() -> int:
    return compiled._threads["count"]


def test_the_process_pool_tells_each_worker_its_share():
    with compiled.process_pool(2) as pool:
        shares = {pool.submit(_threads_in_this_process).result() for _ in range(4)}
    assert shares == {compiled.shared_cores(2)}


@pytest.mark.parametrize("shape", [(3,), (4, 2), (2, 3, 3)], ids=["1-D", "2-D", "3-D"])
def test_copy_into_copies_every_element_and_refuses_another_shape(shape):
    source = np.arange(np.prod(shape), dtype=float).reshape(shape) - 2.5
    destination = np.full(shape, np.nan)
    compiled.copy_into(destination, source)
    np.testing.assert_array_equal(destination, source)
    with pytest.raises(ValueError, match="shapes differ"):
        compiled.copy_into(np.empty(shape[:-1] + (shape[-1] + 1,)), source)

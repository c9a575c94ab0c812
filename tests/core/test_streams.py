"""Per-run random streams: a run's draws depend only on its seed, its purpose and the frame."""

from __future__ import annotations

import numpy as np
import pytest

from homovis.core.streams import PURPOSES, RunStreams, require_seeds
from homovis.core.validation import InputError


def _frames(streams: RunStreams, purpose: str, frames: int, shape=(5, 2)) -> np.ndarray:
    draws = streams.frame_draws(purpose, "normal", shape)
    return np.stack([draws.next() for _ in range(frames)], axis=1)  # (runs, frames, ...)


def test_a_run_draws_the_same_alone_or_anywhere_in_a_batch():
    alone = _frames(RunStreams([7]), "frames", 60)
    batch = _frames(RunStreams([3, 7, 11]), "frames", 60)
    np.testing.assert_array_equal(batch[1], alone[0])
    assert not np.array_equal(batch[0], batch[1])


def test_the_block_size_changes_no_draw():
    """60 frames cross two block boundaries (25 frames a block); one long draw from the
    same child stream gives the same numbers in the same order."""
    drawn = _frames(RunStreams([5]), "frames", 60)[0]
    child = np.random.SeedSequence(5).spawn(len(PURPOSES))[PURPOSES.index("frames")]
    reference = np.random.default_rng(child).standard_normal((60, 5, 2))
    np.testing.assert_array_equal(drawn, reference)


def test_purposes_are_independent_streams():
    streams = RunStreams([1])
    frames = _frames(streams, "frames", 3)
    outliers = _frames(streams, "outliers", 3)
    assert not np.array_equal(frames, outliers)
    # using another purpose first does not shift this one
    np.testing.assert_array_equal(_frames(RunStreams([1]), "outliers", 3), outliers)


@pytest.mark.parametrize("seeds", [[-1], [1.5], [True], ["3"]])
def test_seeds_must_be_non_negative_integers(seeds):
    with pytest.raises(InputError, match="seeds must be integers"):
        require_seeds(seeds, 1)


def test_one_seed_per_run():
    with pytest.raises(InputError, match="one entry per run"):
        require_seeds([1, 2], 3)

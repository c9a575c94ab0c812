"""Random numbers per run: what a run draws depends only on its own seed and the frame index.

Each run of a batch owns one ``numpy.random.SeedSequence(seed)``, spawned into one
independent stream per purpose (``PURPOSES``): the target image's noise, every
current frame's noise, the wrong matches, the epipole fit's random hypotheses (and the
same for rendered images: their sensor noise and the epipole fit's seed).
Every frame draws the same amount from each stream, for every point of the scene
whether it is in view or not, so frame k's draws are a fixed stretch of the stream:
they do not depend on the batch the run is in, on its position there, on whether
another run failed, nor on where the run's controller has taken it.  Running run i
of a batch alone with its seed replays it exactly.

Draws are taken in blocks of frames (one call per run and block, not per frame);
NumPy's generators fill an array in the order of single draws, so the block size
changes nothing (``tests/sim/test_reproducibility.py``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from homovis.core.validation import InputError, require_choice

# Appending a purpose leaves the streams before it unchanged (SeedSequence children by index).
PURPOSES = (
    "target",
    "frames",
    "outliers",
    "epipoles",
    "rendered_target",
    "rendered_frames",
    "rendered_epipoles",
)
BLOCK_FRAMES = 25
# Numbers buffered per block at most (8 bytes each); fewer frames per block for big batches.
BLOCK_NUMBERS = 4_000_000


def require_seeds(seeds: Sequence[int], runs: int) -> tuple[int, ...]:
    """One non-negative integer seed per run, checked.

    Parameters
    ----------
    seeds : sequence of int
        The runs' noise seeds.
    runs : int
        How many runs there are.

    Returns
    -------
    tuple of int
        The seeds.

    Raises
    ------
    InputError
        If the count differs from ``runs`` or a seed is not an integer >= 0.
    """
    values = tuple(seeds)
    if len(values) != runs:
        raise InputError(f"seeds must have one entry per run ({runs}), got {len(values)}")
    for value in values:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise InputError(f"seeds must be integers >= 0, got {value!r}")
    return tuple(int(value) for value in values)


class RunStreams:
    """The per-purpose random generators of every run of a batch (module docstring).

    Parameters
    ----------
    seeds : sequence of int
        One seed per run; run i's draws depend on ``seeds[i]`` alone.
    """

    def __init__(self, seeds: Sequence[int]) -> None:
        self.seeds = tuple(seeds)
        self._children = [np.random.SeedSequence(seed).spawn(len(PURPOSES)) for seed in self.seeds]
        self._generators: dict[str, list[np.random.Generator]] = {}

    def generators(self, purpose: str) -> list[np.random.Generator]:
        """Every run's generator for ``purpose``, made when first asked for (a simulation pays
        only for the streams it uses).

        Parameters
        ----------
        purpose : str
            One of ``PURPOSES``.

        Returns
        -------
        list of numpy.random.Generator
            One per run.
        """
        if purpose not in self._generators:
            index = PURPOSES.index(purpose)
            self._generators[purpose] = [
                np.random.default_rng(child[index]) for child in self._children
            ]
        return self._generators[purpose]

    def frame_draws(self, purpose: str, kind: str, shape: tuple[int, ...]) -> FrameDraws:
        """Successive per-frame draws for every run.

        Parameters
        ----------
        purpose : str
            One of ``PURPOSES``.
        kind : str
            ``normal`` (standard normals), ``normal32`` (the same in single precision) or
            ``uniform`` (in [0, 1)).
        shape : tuple of int
            The shape of one run's draws per frame.

        Returns
        -------
        FrameDraws
            ``next()`` gives the next frame's draws.
        """
        return FrameDraws(self.generators(purpose), kind, shape)

    def once(self, purpose: str, kind: str, shape: tuple[int, ...]) -> np.ndarray:
        """One draw per run from a stream used for nothing else.

        Parameters
        ----------
        purpose, kind, shape
            As for ``frame_draws``.

        Returns
        -------
        numpy.ndarray
            Shape ``(runs, *shape)``.
        """
        return self.frame_draws(purpose, kind, shape).next()


# ``normal32``: standard normals in single precision (twice as fast to draw: a rendered
# frame's sensor noise is 307 200 of them).
KINDS = ("normal", "uniform", "normal32")


class FrameDraws:
    """Standard normals or uniforms in [0, 1) of a fixed shape per run and frame, drawn in
    blocks of frames (the block size changes no number).

    Parameters
    ----------
    generators : list of numpy.random.Generator
        One per run.
    kind : str
        One of ``KINDS``.
    shape : tuple of int
        One run's draws per frame.
    """

    def __init__(
        self, generators: list[np.random.Generator], kind: str, shape: tuple[int, ...]
    ) -> None:
        require_choice("kind", kind, KINDS)
        self.generators, self.kind, self.shape = generators, kind, tuple(shape)
        per_frame = max(1, len(generators) * int(np.prod(self.shape, dtype=int)))
        self.block = int(np.clip(BLOCK_NUMBERS // per_frame, 1, BLOCK_FRAMES))
        self._buffer = np.empty((len(generators), 0) + self.shape)
        self._next = 0

    def next(self) -> np.ndarray:
        """The next frame's draws.

        Returns
        -------
        numpy.ndarray
            Shape ``(runs, *shape)``.
        """
        if self._next == self._buffer.shape[1]:
            size = (self.block,) + self.shape
            draw = "random" if self.kind == "uniform" else "standard_normal"
            dtype = np.float32 if self.kind == "normal32" else np.float64
            self._buffer = np.stack([getattr(g, draw)(size, dtype=dtype) for g in self.generators])
            self._next = 0
        self._next += 1
        return self._buffer[:, self._next - 1]

"""Numba's on-disk kernel caches, kept in step with the code they were compiled from.

Numba keys a kernel's cached machine code on the kernel's own source file only, while the
machine code also holds every compiled function the kernel calls, from other files.  A kernel
that compiles a function of ``homovis.generated`` (``jit(generated.module.function)``) would
therefore keep running the old expressions after ``python -m derivation`` rewrote them, and
``homovis.sim.image_kernel.image_frame`` would keep the old DLT of
``homovis.vision.kernels`` after an edit or a ``git pull`` that changed only that file: the
compiled loop and the NumPy reference would then disagree without a word (on 2026-12-25 a
change of the DLT's normal matrix left them 5e-12 apart until the cache was dropped).
``drop_stale_caches`` prevents that: the cache folders carry a fingerprint of the generated
modules and of every module that defines compiled functions (``KERNEL_MARKERS``), and a
different fingerprint deletes every cached kernel of the package before the first one loads.

Where the caches are: beside each module (``__pycache__``, Numba's default for a writable
checkout) or under ``NUMBA_CACHE_DIR`` when that is set (then every ``*.nbi``/``*.nbc`` file
there goes: Numba names those folders after the modules' directories, not the package).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
STAMP_NAME = "kernel-sources.sha256"
CACHE_SUFFIXES = (".nbi", ".nbc")


# A module whose text holds one of these defines compiled functions (or how they compile)
KERNEL_MARKERS = ("jit(", "@jit", "numba.vectorize")


def kernel_fingerprint(package: Path = PACKAGE) -> str:
    """SHA-256 over the generated modules and the kernel modules, by path and content.

    Parameters
    ----------
    package : pathlib.Path
        The package's folder: its ``generated`` modules, and every other module whose text
        holds one of ``KERNEL_MARKERS``.

    Returns
    -------
    str
        Hex digest (of nothing, when there are no such modules).
    """
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        text = path.read_bytes()
        generated = path.parent == package / "generated"
        if generated or any(marker.encode() in text for marker in KERNEL_MARKERS):
            name = path.relative_to(package).as_posix()
            digest.update(name.encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def cache_files(cache_root: Path | None, package: Path = PACKAGE) -> list[Path]:
    """The cached kernels: every ``*.nbi``/``*.nbc`` under ``cache_root``, or under the
    package's ``__pycache__`` folders when ``cache_root`` is None.

    Parameters
    ----------
    cache_root : pathlib.Path or None
        ``NUMBA_CACHE_DIR``, if set.
    package : pathlib.Path
        The package's folder.

    Returns
    -------
    list of pathlib.Path
    """
    folders = [cache_root] if cache_root is not None else package.rglob("__pycache__")
    return [
        path
        for folder in folders
        if folder.is_dir()
        for path in folder.rglob("*")
        if path.suffix in CACHE_SUFFIXES
    ]


def drop_stale_caches(cache_root: Path | None = None, package: Path = PACKAGE) -> int:
    """Delete the cached kernels if they were compiled from other code (``kernel_fingerprint``).

    Parameters
    ----------
    cache_root : pathlib.Path or None
        Numba's cache folder (default: ``NUMBA_CACHE_DIR`` if set, else beside the modules).
    package : pathlib.Path
        The package's folder.

    Returns
    -------
    int
        How many cache files were deleted (0 when the fingerprint matched, or nothing can be
        written there: a read-only install, whose kernels Numba caches elsewhere and whose
        code cannot change under them).
    """
    if cache_root is None and os.environ.get("NUMBA_CACHE_DIR"):
        cache_root = Path(os.environ["NUMBA_CACHE_DIR"])
    stamp = (cache_root if cache_root is not None else package / "__pycache__") / STAMP_NAME
    fingerprint = kernel_fingerprint(package)
    try:
        if stamp.read_text() == fingerprint:
            return 0
    except OSError:
        pass  # no stamp yet: caches from before the stamp existed count as stale
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        deleted = 0
        for path in cache_files(cache_root, package):
            path.unlink(missing_ok=True)  # another process may have deleted it first
            deleted += 1
        scratch = stamp.with_name(f"{STAMP_NAME}.{os.getpid()}")
        scratch.write_text(fingerprint)
        os.replace(scratch, stamp)  # atomic: a reader sees the old stamp or the new one
    except OSError:
        return 0
    return deleted

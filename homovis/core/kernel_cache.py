"""Numba's on-disk kernel caches, kept in step with the generated code.

Numba keys a kernel's cached machine code on the kernel's own source file only.  A kernel
that compiles a function of ``homovis.generated`` (``jit(generated.module.function)``) would
therefore keep running the old expressions after ``python -m derivation`` rewrote them, or
after a ``git pull`` that changed the generated code but not the kernel: the compiled loop and
the NumPy reference would then disagree without a word.  ``drop_stale_caches`` prevents that:
the cache folders carry a fingerprint of the generated Python modules, and a different
fingerprint deletes every cached kernel of the package before the first one loads.

Where the caches are: beside each module (``__pycache__``, Numba's default for a writable
checkout) or under ``NUMBA_CACHE_DIR`` when that is set (then every ``*.nbi``/``*.nbc`` file
there goes: Numba names those folders after the modules' directories, not the package).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
GENERATED = PACKAGE / "generated"
STAMP_NAME = "generated-code.sha256"
CACHE_SUFFIXES = (".nbi", ".nbc")


def generated_fingerprint(generated: Path = GENERATED) -> str:
    """SHA-256 over the generated Python modules, by name and content.

    Parameters
    ----------
    generated : pathlib.Path
        The folder of the generated modules.

    Returns
    -------
    str
        Hex digest (of nothing, when the folder has no modules).
    """
    digest = hashlib.sha256()
    for path in sorted(generated.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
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
    """Delete the cached kernels if they were compiled against other generated code.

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
        generated code cannot change under them).
    """
    if cache_root is None and os.environ.get("NUMBA_CACHE_DIR"):
        cache_root = Path(os.environ["NUMBA_CACHE_DIR"])
    stamp = (cache_root if cache_root is not None else package / "__pycache__") / STAMP_NAME
    fingerprint = generated_fingerprint(package / "generated")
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

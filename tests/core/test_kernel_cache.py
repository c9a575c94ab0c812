"""Cached kernels follow their code: a change in ``homovis.generated`` or in any module that
defines compiled functions deletes them; a change elsewhere keeps them."""

from __future__ import annotations

from pathlib import Path

from homovis.core.kernel_cache import STAMP_NAME, drop_stale_caches, kernel_fingerprint


def _package(root: Path) -> Path:
    """A package folder with one generated module, one kernel module, one plain module and one
    cached kernel beside a module."""
    (root / "generated").mkdir(parents=True)
    (root / "generated" / "law.py").write_text("def v(x):\n    return 2 * x\n")
    (root / "controllers" / "__pycache__").mkdir(parents=True)
    (root / "controllers" / "kernel.py").write_text(KERNEL_MODULE)
    (root / "controllers" / "plain.py").write_text("def twice(x):\n    return 2 * x\n")
    for suffix in ("nbi", "1.nbc"):
        (root / "controllers" / "__pycache__" / f"kernel.step-10.py311.{suffix}").write_bytes(b"x")
    return root


KERNEL_MODULE = "from homovis.core.compiled import jit\n\n\n@jit\ndef step(x):\n    return 2 * x\n"


def _cached(root: Path) -> list[str]:
    return sorted(p.name for p in root.rglob("*.nb[ic]"))


def test_a_change_in_the_generated_code_deletes_the_cached_kernels(tmp_path, monkeypatch):
    # the caches beside the modules (with NUMBA_CACHE_DIR set, the caller's own cache would be
    # the one inspected, and deleted)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    package = _package(tmp_path / "homovis")
    assert drop_stale_caches(package=package) == 2  # no stamp yet: compiled against unknown code
    stamp = package / "__pycache__" / STAMP_NAME
    assert stamp.read_text() == kernel_fingerprint(package)
    (package / "controllers" / "__pycache__" / "kernel.step-10.py311.nbi").write_bytes(b"x")
    assert drop_stale_caches(package=package) == 0  # same generated code: the cache stays
    assert _cached(package) == ["kernel.step-10.py311.nbi"]
    (package / "generated" / "law.py").write_text("def v(x):\n    return 3 * x\n")
    assert drop_stale_caches(package=package) == 1
    assert _cached(package) == []


def test_with_numba_cache_dir_the_stamp_and_the_caches_are_there(tmp_path, monkeypatch):
    package = _package(tmp_path / "homovis")
    elsewhere = tmp_path / "numba-cache" / "controllers_0123abcd"
    elsewhere.mkdir(parents=True)
    (elsewhere / "kernel.step-10.py311.nbi").write_bytes(b"x")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba-cache"))
    assert drop_stale_caches(package=package) == 1
    assert (tmp_path / "numba-cache" / STAMP_NAME).exists()
    assert not (package / "__pycache__" / STAMP_NAME).exists()
    assert len(_cached(package)) == 2  # the folders beside the modules are not Numba's now


def test_the_fingerprint_sees_names_and_contents(tmp_path):
    package = _package(tmp_path / "homovis")
    first = kernel_fingerprint(package)
    (package / "generated" / "law.py").rename(package / "generated" / "other.py")
    assert kernel_fingerprint(package) != first


def test_a_change_in_a_kernel_module_deletes_the_cached_kernels_and_other_modules_do_not(
    tmp_path, monkeypatch
):
    # a kernel's cached machine code holds the functions it calls from other files, which
    # Numba's own cache key does not see
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    package = _package(tmp_path / "homovis")
    assert drop_stale_caches(package=package) == 2
    (package / "controllers" / "__pycache__" / "kernel.step-10.py311.nbi").write_bytes(b"x")
    (package / "controllers" / "plain.py").write_text("def twice(x):\n    return x + x\n")
    assert drop_stale_caches(package=package) == 0  # no compiled function there
    (package / "controllers" / "kernel.py").write_text(KERNEL_MODULE.replace("2 * x", "x + x"))
    assert drop_stale_caches(package=package) == 1
    assert _cached(package) == []

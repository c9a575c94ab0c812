"""Cached kernels follow the generated code: a change in ``homovis.generated`` deletes them."""

from __future__ import annotations

from pathlib import Path

from homovis.core.kernel_cache import STAMP_NAME, drop_stale_caches, generated_fingerprint


def _package(root: Path) -> Path:
    """A package folder with one generated module and one cached kernel beside a module."""
    (root / "generated").mkdir(parents=True)
    (root / "generated" / "law.py").write_text("def v(x):\n    return 2 * x\n")
    (root / "controllers" / "__pycache__").mkdir(parents=True)
    for suffix in ("nbi", "1.nbc"):
        (root / "controllers" / "__pycache__" / f"kernel.step-10.py311.{suffix}").write_bytes(b"x")
    return root


def _cached(root: Path) -> list[str]:
    return sorted(p.name for p in root.rglob("*.nb[ic]"))


def test_a_change_in_the_generated_code_deletes_the_cached_kernels(tmp_path, monkeypatch):
    # the caches beside the modules (with NUMBA_CACHE_DIR set, the caller's own cache would be
    # the one inspected, and deleted)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    package = _package(tmp_path / "homovis")
    assert drop_stale_caches(package=package) == 2  # no stamp yet: compiled against unknown code
    stamp = package / "__pycache__" / STAMP_NAME
    assert stamp.read_text() == generated_fingerprint(package / "generated")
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
    first = generated_fingerprint(package / "generated")
    (package / "generated" / "law.py").rename(package / "generated" / "other.py")
    assert generated_fingerprint(package / "generated") != first

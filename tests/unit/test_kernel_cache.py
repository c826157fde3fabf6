"""The stale-cache guard: numba files beside impl/ kernels go when any impl/ source changes."""

from pathlib import Path

import pytest

from partflow.kernel_cache import STAMP_NAME, discard_stale_kernel_caches, kernel_source_digest


@pytest.fixture(autouse=True)
def _no_user_cache_dir(monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)


def _tree(root: Path) -> tuple[Path, Path]:
    for package in ("a/impl", "b/impl"):
        (root / package / "__pycache__").mkdir(parents=True)
        (root / package / "kernels.py").write_text("def f():\n    return 1\n")
    (root / "a" / "solver.py").write_text("x = 1\n")  # not a kernel file
    cached = root / "a/impl/__pycache__/kernels.f-1.py311.nbi"
    other = root / "b/impl/__pycache__/kernels.f-1.py311.1.nbc"
    return cached, other


def test_first_run_records_the_digest_and_clears_unrecorded_caches(tmp_path):
    cached, other = _tree(tmp_path)
    cached.write_bytes(b"index")
    other.write_bytes(b"code")
    (tmp_path / "b/impl/__pycache__/kernels.cpython-311.pyc").write_bytes(b"pyc")
    assert sorted(discard_stale_kernel_caches(tmp_path)) == sorted([cached, other])
    assert (tmp_path / "b/impl/__pycache__/kernels.cpython-311.pyc").exists()  # only numba's files
    digest = kernel_source_digest(tmp_path)
    for package in ("a", "b"):
        assert (tmp_path / package / "impl/__pycache__" / STAMP_NAME).read_text().strip() == digest


def test_an_edit_in_one_impl_file_clears_the_caches_of_every_impl_package(tmp_path):
    cached, other = _tree(tmp_path)
    discard_stale_kernel_caches(tmp_path)
    cached.write_bytes(b"index")
    other.write_bytes(b"code")
    assert discard_stale_kernel_caches(tmp_path) == []  # unchanged sources: caches kept
    (tmp_path / "a/solver.py").write_text("x = 2\n")
    assert discard_stale_kernel_caches(tmp_path) == []  # not a kernel source
    (tmp_path / "a/impl/kernels.py").write_text("def f():\n    return 2\n")
    assert sorted(discard_stale_kernel_caches(tmp_path)) == sorted([cached, other])
    assert not cached.exists() and not other.exists()


def test_impl_packages_without_a_cache_get_their_stamp(tmp_path):
    (tmp_path / "c/impl").mkdir(parents=True)
    (tmp_path / "c/impl/k.py").write_text("y = 0\n")
    assert discard_stale_kernel_caches(tmp_path) == []
    assert (tmp_path / "c/impl/__pycache__" / STAMP_NAME).is_file()


def test_a_numba_cache_dir_is_cleared_under_numba_s_own_name_for_the_sources(tmp_path, monkeypatch):
    from numba.core.caching import _CacheLocator

    cached, _ = _tree(tmp_path / "src")
    user = tmp_path / "numba-cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(user))
    source = tmp_path / "src/a/impl/kernels.py"
    elsewhere = user / _CacheLocator.get_suitable_cache_subpath(str(source)) / "kernels.f-1.py311.nbi"
    elsewhere.parent.mkdir(parents=True)
    elsewhere.write_bytes(b"index")
    assert elsewhere in discard_stale_kernel_caches(tmp_path / "src")
    assert not elsewhere.exists()
    assert (elsewhere.parent / STAMP_NAME).read_text().strip() == kernel_source_digest(tmp_path / "src")

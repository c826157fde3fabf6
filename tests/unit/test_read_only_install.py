"""Read-only installs: when numba can write none of its cache places (the package folder, NUMBA_CACHE_DIR,
the user-wide cache under HOME) importing partflow still works, with one line on stderr: the kernels are
cached in a private folder of the temporary directory, or, where that fails too, compiled without a cache.

The subprocess tests run a copy of the package whose ``impl/__pycache__`` are plain files, with HOME a
read-only folder whose ``.cache`` is a plain file and NUMBA_CACHE_DIR under a plain file: places that
cannot be written even by root (the tests may run as root, for whom permission bits are no obstacle)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import partflow
from partflow import kernel_cache
from partflow.kernel_cache import FALLBACK_PREFIX, ensure_kernel_cache

PACKAGE = Path(partflow.__file__).parent


def _blocked_environment(root: Path) -> tuple[dict[str, str], Path]:
    """A copy of partflow under ``root/site`` that numba cannot cache beside, and an environment in
    which HOME and NUMBA_CACHE_DIR cannot be written either; returns the environment and TMPDIR."""
    site = root / "site"
    shutil.copytree(PACKAGE, site / "partflow", ignore=shutil.ignore_patterns("__pycache__"))
    for impl in (site / "partflow").glob("**/impl"):
        (impl / "__pycache__").write_text("not a folder")
    home = root / "home"
    home.mkdir()
    (home / ".cache").write_text("not a folder")
    home.chmod(0o555)
    (root / "blocker").write_text("not a folder")
    temporary = root / "tmp"
    temporary.mkdir()
    environment = {key: value for key, value in os.environ.items() if key not in ("XDG_CACHE_HOME", "PYTHONPATH")}
    environment.update(HOME=str(home), NUMBA_CACHE_DIR=str(root / "blocker" / "numba"), TMPDIR=str(temporary),
                       PYTHONPATH=str(site), NUMBA_NUM_THREADS="1", MPLBACKEND="Agg")
    return environment, temporary


def _notes(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("partflow: note:")]


def test_import_and_a_tiny_run_fall_back_to_a_private_temporary_cache(tmp_path):
    environment, temporary = _blocked_environment(tmp_path)
    fallback = temporary / f"{FALLBACK_PREFIX}-{os.getuid()}"
    imported = subprocess.run([sys.executable, "-c", "import partflow, partflow.mppm.impl.diffusion"],
                              env=environment, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert imported.returncode == 0, imported.stderr
    notes = _notes(imported.stderr)
    assert len(notes) == 1 and str(fallback) in notes[0], imported.stderr
    command = "import sys; from partflow.cli import main; sys.exit(main(sys.argv[1:]))"
    ran = subprocess.run([sys.executable, "-c", command, "run", "burgers", "--case", "step", "--size", "9",
                          "--method", "cpm", "--out", str(tmp_path / "out")],
                         env=environment, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert ran.returncode == 0, ran.stderr
    assert len(_notes(ran.stderr)) == 1 and "L1" in ran.stdout
    assert list(fallback.glob("*/*.nbi")), "the kernels were not cached in the fallback folder"
    assert (fallback.stat().st_mode & 0o777) == 0o700


def test_without_any_writable_place_kernels_compile_without_a_cache(tmp_path):
    environment, _ = _blocked_environment(tmp_path)
    script = (f"import tempfile; tempfile.tempdir = {str(tmp_path / 'blocker')!r}\n"
              "import numpy as np\n"
              "from partflow.cpm.impl.interpolation import interpolate_nodes\n"
              "x = np.array([0.0, 1.0]); v = np.array([0.0, 2.0])\n"
              "print(interpolate_nodes(x, v, v, 2, np.array([0.25]))[0])\n")
    ran = subprocess.run([sys.executable, "-c", script], env=environment, cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert ran.returncode == 0, ran.stderr
    assert float(ran.stdout) == 0.5
    notes = _notes(ran.stderr)
    assert len(notes) == 1 and "compile afresh in every process" in notes[0], ran.stderr


def _tree(root: Path) -> Path:
    (root / "pkg" / "impl").mkdir(parents=True)
    (root / "pkg" / "impl" / "k.py").write_text("x = 1\n")
    return root / "pkg"


@pytest.fixture
def user_places(tmp_path, monkeypatch):
    """NUMBA_CACHE_DIR and HOME blocked (restored after the test, with numba's CACHE_DIR)."""
    from numba.core import config

    (tmp_path / "blocker").write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "blocker" / "numba"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "blocker" / "xdg"))
    monkeypatch.setattr(config, "CACHE_DIR", config.CACHE_DIR)
    monkeypatch.setattr(kernel_cache, "_compile_without_cache", lambda: None)
    return tmp_path


def test_a_writable_package_folder_changes_nothing(user_places, capsys):
    assert ensure_kernel_cache(_tree(user_places), fallback_root=user_places) is None
    assert capsys.readouterr().err == ""
    assert os.environ["NUMBA_CACHE_DIR"] == str(user_places / "blocker" / "numba")


def test_a_blocked_package_folder_falls_back_and_tells_numba(user_places, capsys):
    from numba.core import config

    package = _tree(user_places)
    (package / "impl" / "__pycache__").write_text("")
    chosen = ensure_kernel_cache(package, fallback_root=user_places)
    assert chosen == user_places / f"{FALLBACK_PREFIX}-{os.getuid()}"
    assert os.environ["NUMBA_CACHE_DIR"] == config.CACHE_DIR == str(chosen)
    assert len(capsys.readouterr().err.splitlines()) == 1


def test_a_fallback_folder_others_can_write_is_refused(user_places, capsys):
    package = _tree(user_places)
    (package / "impl" / "__pycache__").write_text("")
    shared = user_places / f"{FALLBACK_PREFIX}-{os.getuid()}"
    shared.mkdir()
    shared.chmod(0o777)
    assert ensure_kernel_cache(package, fallback_root=user_places) is None
    assert "compile afresh" in capsys.readouterr().err
    assert os.environ["NUMBA_CACHE_DIR"] == str(user_places / "blocker" / "numba")

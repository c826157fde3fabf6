"""partflow installed from its wheel (issue 17, build item 1): the harness and its reference tables ship under
the partflow namespace, nothing generic lands in site-packages, and ``partflow verify`` runs from any directory.

The wheel is built from a copy of the package's sources (nothing is written into the tree) with ``pip wheel
--no-deps --no-build-isolation --no-index`` (this environment's setuptools, no download) and installed with
``pip install --no-deps --no-index`` into a fresh venv that reaches this environment's numpy, scipy, numba, ...
through a path file: a path file's folders are put on ``sys.path`` without reading the ``.pth`` files in
them, so an editable install of partflow here (the finder of another tree) is not seen. Everything then runs
with no ``PYTHON*`` variable, from a temporary directory outside the tree, and the test checks that the
modules imported are the venv's copies. Without the fix, the wheel held a top-level ``verification``
package and no reference tables, and the verify ended in a ``FileNotFoundError``.

The second half checks the same names in a checkout: ``partflow.verification`` is the checkout's own
top-level ``verification/`` folder (:mod:`partflow.source_tree`).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import venv
import zipfile
from importlib import metadata, resources
from importlib.util import find_spec
from pathlib import Path

import pytest

import partflow
import partflow.verification
from partflow import source_tree

ROOT = Path(__file__).resolve().parents[2]
#: What building the wheel reads: the package, the harness, its tables and the files pyproject.toml names.
BUILD_INPUTS = ("src", "verification", "reference_data", "pyproject.toml", "README.md", "LICENSE")
#: Folder of the checkout -> where the wheel puts its files.
SHIPPED = {"src/partflow": "partflow", "verification": "partflow/verification",
           "reference_data": "partflow/reference_data"}


def _cannot_build() -> str | None:
    """Why no wheel can be built here without a download (None when it can)."""
    if find_spec("pip") is None or find_spec("setuptools") is None:
        return "pip and setuptools are needed to build the wheel (pip wheel --no-build-isolation)"
    major, minor = (int(part) for part in metadata.version("setuptools").split(".")[:2])
    if find_spec("wheel") is None and (major, minor) < (70, 1):
        return "the package 'wheel' (or setuptools >= 70.1) is needed for setuptools to build a wheel"
    if not all((ROOT / name).exists() for name in BUILD_INPUTS):
        return "not a source checkout: " + ", ".join(name for name in BUILD_INPUTS if not (ROOT / name).exists())
    return None


def _clean_environment() -> dict[str, str]:
    """This environment without any ``PYTHON*`` variable (no PYTHONPATH to the tree), numba on one thread."""
    env = {key: value for key, value in os.environ.items() if not key.startswith("PYTHON")}
    return {**env, "NUMBA_NUM_THREADS": "1", "OMP_WAIT_POLICY": "PASSIVE", "MPLBACKEND": "Agg"}


def _run(command: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command, cwd=cwd, env=_clean_environment(), capture_output=True, text=True,
                          timeout=timeout)


def _site_packages_of_this_environment() -> list[str]:
    return [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages") and Path(p).is_dir()]


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Build the wheel, install it into a fresh venv; the wheel, the venv's python, its site-packages and a
    working directory outside the tree."""
    reason = _cannot_build()
    if reason is not None:
        pytest.skip(reason)
    base = tmp_path_factory.mktemp("wheel")
    sources, dist, prefix, work = base / "sources", base / "dist", base / "venv", base / "work"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "build")
    for name in BUILD_INPUTS:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, sources / name, ignore=ignore)
        else:
            shutil.copy2(ROOT / name, sources / name)
    built = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-q",
                  "-w", str(dist), str(sources)], base, 300)
    assert built.returncode == 0, built.stdout + built.stderr
    (wheel,) = dist.glob("partflow-*.whl")
    venv.create(prefix, with_pip=False)
    python = prefix / ("Scripts" if os.name == "nt" else "bin") / "python"
    site = Path(_run([str(python), "-I", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                     base, 60).stdout.strip())
    (site / "_partflow_test_dependencies.pth").write_text("\n".join(_site_packages_of_this_environment()) + "\n")
    done = _run([str(python), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)], base, 300)
    assert done.returncode == 0, done.stdout + done.stderr
    work.mkdir()
    return {"wheel": wheel, "python": python, "site": site, "work": work}


def test_the_wheel_ships_every_source_file_under_partflow(installed: dict[str, Path]) -> None:
    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    top = {name.split("/")[0] for name in names}
    assert {t for t in top if not t.endswith(".dist-info")} == {"partflow"}
    for folder, target in SHIPPED.items():
        for path in (ROOT / folder).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix not in (".pyc", ".nbi", ".nbc"):
                shipped = f"{target}/{path.relative_to(ROOT / folder).as_posix()}"
                assert shipped in names, f"{path.relative_to(ROOT)} is missing from the wheel (pyproject.toml: " \
                                         "[tool.setuptools] packages and package-data)"


def test_site_packages_holds_no_generic_package(installed: dict[str, Path]) -> None:
    site = installed["site"]
    assert (site / "partflow" / "verification" / "framework.py").is_file()
    assert (site / "partflow" / "reference_data" / "conduction.csv").is_file()
    for generic in ("verification", "reference_data"):
        assert not (site / generic).exists(), f"site-packages holds a top-level {generic}"


def test_the_wheel_copy_is_imported(installed: dict[str, Path]) -> None:
    probe = ("import partflow, partflow.verification.framework as f; from importlib import resources; "
             "print(partflow.__file__); print(f.__file__); "
             "print(resources.files(f.REFERENCE_PACKAGE).joinpath('conduction.csv'))")
    done = _run([str(installed["python"]), "-I", "-c", probe], installed["work"], 120)
    assert done.returncode == 0, done.stderr
    site = installed["site"].resolve()
    files = done.stdout.split()
    assert len(files) == 3
    for file in files:
        assert Path(file).resolve().is_relative_to(site), f"{file} is not the wheel's copy in {site}"


def test_verify_runs_from_another_directory(installed: dict[str, Path]) -> None:
    script = installed["python"].parent / "partflow"
    done = _run([str(script), "verify", "--study", "operators_1d", "--out", "o"], installed["work"], 600)
    lines = done.stdout.strip().splitlines()
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert lines and lines[-1].startswith("verification: ") and lines[-1].endswith("-> PASS"), lines[-1:]
    assert " 0 failed;" in lines[-1]
    report = installed["work"] / "o" / "operators.md"
    assert report.is_file() and "Traceback" not in report.read_text(encoding="utf-8")


def test_a_checkout_maps_the_harness_onto_its_own_folders() -> None:
    package = Path(partflow.__file__).resolve().parent
    root = source_tree.checkout_root(package)
    assert root is not None and (root / "src" / "partflow") == package
    assert Path(partflow.verification.__file__).resolve() == root / "verification" / "__init__.py"
    tables = resources.files("partflow.reference_data")
    assert Path(str(tables.joinpath("conduction.csv"))).resolve() == root / "reference_data" / "conduction.csv"
    assert any(isinstance(finder, source_tree.CheckoutFinder) for finder in sys.meta_path)


def test_an_installed_package_maps_nothing(tmp_path: Path) -> None:
    site = tmp_path / "lib" / "site-packages"
    (site / "partflow").mkdir(parents=True)
    assert source_tree.checkout_root(site / "partflow") is None
    # a src/ folder without the harness beside it (another project's layout) is no checkout of partflow
    (tmp_path / "src" / "partflow").mkdir(parents=True)
    (tmp_path / "pyproject.toml").write_text("[project]\nname = 'other'\n")
    assert source_tree.checkout_root(tmp_path / "src" / "partflow") is None
    finder = source_tree.CheckoutFinder(tmp_path)
    assert finder.find_spec("partflow.cli") is None and finder.find_spec("verification") is None


def test_a_missing_harness_is_named_in_one_line(monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    from partflow.cli import main

    monkeypatch.setitem(sys.modules, "partflow.verification", None)
    with pytest.raises(SystemExit) as stop:
        main(["verify", "--study", "operators_1d"])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "module partflow.verification is missing; reinstall partflow" in err[-1] and "Traceback" not in err

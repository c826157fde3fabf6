"""Project conventions: one version source (``partflow.__version__``, which pyproject reads), ``--version``
and ``python -m partflow``, the licence, citation and changelog, the typed-package marker in the wheel's
package data, the noxfile's Pythons, and the docs configuration's generated pieces."""

import ast
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import partflow
from partflow.cli import main

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_pyproject_reads_the_one_version_source():
    project = PYPROJECT["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "partflow.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+", partflow.__version__)


def test_version_flag_prints_the_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out == f"partflow {partflow.__version__}\n"


def test_python_dash_m_partflow_runs_the_command_line():
    done = subprocess.run([sys.executable, "-m", "partflow", "--version"], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"partflow {partflow.__version__}"


def test_licence_citation_and_changelog_agree_with_pyproject():
    licence = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert licence.startswith("MIT License") and "partflow developers" in licence
    assert PYPROJECT["project"]["license"] == {"text": "MIT"}
    assert "License :: OSI Approved :: MIT License" in PYPROJECT["project"]["classifiers"]
    citation = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert re.search(r"^version: (\S+)$", citation, re.MULTILINE).group(1) == partflow.__version__
    assert "family-names: Hwang" in citation and "given-names: Yao-Hsin" in citation
    assert "doi" not in citation.lower()
    assert f"## {partflow.__version__}" in (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")


def test_typed_marker_is_package_data():
    assert (Path(partflow.__file__).parent / "py.typed").is_file()
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["partflow"]


def _noxfile_assignments() -> dict[str, object]:
    tree = ast.parse((ROOT / "noxfile.py").read_text(encoding="utf-8"))
    values = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant | ast.List):
            values[ast.unparse(node.targets[0])] = ast.literal_eval(node.value)
    return values


def test_noxfile_skips_missing_pythons_of_the_classifiers():
    values = _noxfile_assignments()
    assert values["nox.options.error_on_missing_interpreters"] is False
    classified = [c.rsplit(" ", 1)[1] for c in PYPROJECT["project"]["classifiers"]
                  if re.fullmatch(r"Programming Language :: Python :: 3\.\d+", c)]
    assert values["PYTHONS"] == classified == ["3.11", "3.12", "3.13"]
    assert "@nox.session(python=PYTHONS)\ndef tests(" in (ROOT / "noxfile.py").read_text(encoding="utf-8")


def test_docs_tool_is_an_optional_dependency_only():
    project = PYPROJECT["project"]
    assert any(d.startswith("sphinx") for d in project["optional-dependencies"]["docs"])
    assert not any(d.startswith("sphinx") for d in project["dependencies"])


def _docs_configuration():
    import runpy

    return runpy.run_path(str(ROOT / "docs" / "conf.py"))


def test_docs_api_pages_cover_every_module_but_the_kernels():
    conf = _docs_configuration()
    modules = conf["package_modules"]("partflow")
    assert "partflow.mppm.solver" in modules and "partflow.cli" in modules
    assert not [name for name in modules if ".impl" in name]
    pages = " ".join(p.read_text(encoding="utf-8") for p in (ROOT / "docs" / "api").glob("*.rst"))
    for package in {name.split(".")[1] for name in modules if name.count(".") >= 2}:
        assert f".. partflow-modules:: partflow.{package}" in pages, package


def test_docs_show_indented_equations_as_literal_blocks():
    conf = _docs_configuration()
    lines = ["The shear,", "", "    tau_w / nu = du/dn |_wall,", "", "with n the normal.", "", "- a list", "",
             "  continued"]
    conf["equations_as_literal_blocks"](None, "module", "m", None, {}, lines)
    assert lines == ["The shear,", "", "::", "", "    tau_w / nu = du/dn |_wall,", "", "with n the normal.", "",
                     "- a list", "", "  continued"]


def test_no_name_in_the_package_reads_as_the_reynolds_number_and_the_radius():
    """The influence radius is ``r_e`` (the seed's symbol); ``re`` would read as the Reynolds number,
    which the package calls ``reynolds`` (``--re`` on the command line)."""
    offenders = []
    for path in sorted((ROOT / "src" / "partflow").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.arg):
                names = [node.arg]
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                names = [node.id]
            elif isinstance(node, ast.Attribute):
                names = [node.attr]
            elif isinstance(node, ast.keyword) and node.arg:
                names = [node.arg]
            offenders += [f"{path.relative_to(ROOT)}:{node.lineno}" for name in names if name == "re"]
    assert not offenders, offenders


def test_docstrings_name_hwangs_slides_not_the_seed_file():
    """A reader without the seed file learns whose slides a docstring cites (issue 17 item 7)."""
    offenders = [f"{path.relative_to(ROOT)}:{number}"
                 for path in sorted((ROOT / "src" / "partflow").rglob("*.py"))
                 for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
                 if re.search(r"\bseed(?:'s)? slides?\b|\b[Ss]eed [\"'][A-Z]", line)]
    assert not offenders, offenders

"""The command line and the verification runner: exit codes, reports and the summary table."""

import json

import pytest

from partflow.cli import main
from verification import framework, runner


def test_verify_one_study_writes_reports(tmp_path, capsys):
    assert main(["verify", "--study", "stencil", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| stencil |" in out and "PASS" in out
    assert (tmp_path / "operators.md").exists()
    index = (tmp_path / "index.md").read_text()
    assert "stencil" in index and "numba" in index and "revision" in index
    summary = json.loads((tmp_path / "sections" / "stencil.json").read_text())
    assert all(c["passed"] for c in summary["checks"])


def test_failed_check_gives_non_zero_exit(tmp_path, monkeypatch, capsys):
    def failing(ctx):
        return framework.StudyResult(name="always_fails", report="scratch", title="t", markdown="m",
                                     checks=[framework.Check("always_fails", "x", 2.0, 0.0, 1.0, "test")])

    def missed_target(ctx):
        return framework.StudyResult(name="target_only", report="scratch", title="t", markdown="m",
                                     checks=[framework.Check("target_only", "x", 2.0, 0.0, 1.0, "t", target=True)])

    monkeypatch.setitem(framework.STUDIES, "always_fails", ("scratch", failing))
    monkeypatch.setitem(framework.STUDIES, "target_only", ("scratch", missed_target))
    assert runner.run(["always_fails"], False, tmp_path) == 1
    assert runner.run(["target_only"], False, tmp_path) == 0
    out = capsys.readouterr().out
    assert "FAIL" in out and "target NOT met" in out


def test_unknown_study_is_an_error(tmp_path, capsys):
    assert main(["verify", "--study", "no_such_study", "--out", str(tmp_path)]) == 2
    assert "unknown study name(s): no_such_study" in capsys.readouterr().err


def test_studies_lists_registered_studies(capsys):
    assert main(["studies"]) == 0
    out = capsys.readouterr().out
    for name in ("operators_1d", "operators_2d", "stencil", "conduction"):
        assert name in out


def test_run_requires_a_case():
    with pytest.raises(SystemExit):
        main(["run"])

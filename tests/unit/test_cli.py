"""The command line and the verification runner: exit codes, reports and the summary table."""

import json

import pytest

from partflow.cli import main
from partflow.verification import framework, runner


def test_verify_one_study_writes_reports(tmp_path, capsys):
    assert main(["verify", "--study", "stencil", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| stencil |" in out and "PASS" in out
    assert (tmp_path / "operators.md").exists()
    index = (tmp_path / "index.md").read_text()
    assert "stencil" in index and "numba" in index and "revision" in index
    summary = json.loads((tmp_path / "sections" / "stencil.json").read_text())
    assert all(c["passed"] for c in summary["checks"])


def _study(monkeypatch, name, checks):
    def study(ctx):
        return framework.StudyResult(name=name, report="scratch", title="t", markdown="m", checks=checks)

    monkeypatch.setitem(framework.STUDIES, name, ("scratch", study))


def test_failed_check_gives_non_zero_exit(tmp_path, monkeypatch, capsys):
    _study(monkeypatch, "always_fails", [framework.Check("always_fails", "x", 2.0, 0.0, 1.0, "test")])
    assert runner.run(["always_fails"], False, tmp_path) == 1
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("verification: 0 checks passed, 1 failed; 0 observations; 0 targets not met")
    assert last.endswith("-> FAIL")


def test_missed_target_fails_and_observation_does_not(tmp_path, monkeypatch, capsys):
    kind = framework.Kind
    _study(monkeypatch, "target_missed", [framework.Check("target_missed", "x", 2.0, 0.0, 1.0, "t", kind.TARGET)])
    _study(monkeypatch, "observed", [framework.Check("observed", "ok", 0.5, 0.0, 1.0, "band"),
                                     framework.observation("observed", "wall time", 99.0, "a timing")])
    assert runner.run(["target_missed"], False, tmp_path) == 1
    out = capsys.readouterr().out
    assert "target NOT MET" in out and out.strip().splitlines()[-1].endswith("1 targets not met (of 1) -> FAIL")
    assert runner.run(["observed"], False, tmp_path) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == "verification: 1 checks passed, 0 failed; 1 observations; 0 targets not met (of 0) -> PASS"


def test_study_without_a_check_fails(tmp_path, monkeypatch, capsys):
    _study(monkeypatch, "only_observes", [framework.observation("only_observes", "x", 1.0, "nothing to judge")])
    assert runner.run(["only_observes"], False, tmp_path) == 1
    assert "studies with no check: only_observes -> FAIL" in capsys.readouterr().out


def test_nan_never_passes(tmp_path):
    assert not framework.Check("s", "x", float("nan"), -1.0, 1.0, "band").passed
    assert not framework.Check("s", "x", 0.5, 0.0, 0.1 + float("nan"), "an undefined GCI band").passed
    with pytest.raises(ValueError, match="no reason"):
        framework.Check("s", "x", 0.0, 0.0, 1.0, " ")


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


def test_a_whole_run_leaves_no_earlier_section_and_the_index_names_one_revision(tmp_path, monkeypatch, capsys):
    sections = tmp_path / "sections"
    sections.mkdir()
    (sections / "gone.json").write_text(json.dumps({"name": "gone", "report": "scratch", "title": "t", "mode": "quick",
                                                    "seconds": 0, "revision": "0000000", "parameters": {},
                                                    "checks": []}))
    (sections / "gone.md").write_text("old")
    _study(monkeypatch, "only", [framework.Check("only", "x", 0.5, 0.0, 1.0, "band")])
    monkeypatch.setattr(framework, "STUDIES", {"only": framework.STUDIES["only"]})
    monkeypatch.setattr(runner, "STUDIES", framework.STUDIES)
    monkeypatch.setattr(runner, "load_studies", lambda: [])
    assert runner.run(["only"], False, tmp_path) == 0
    assert "from 2 revisions" in (tmp_path / "index.md").read_text()
    assert runner.run([], False, tmp_path) == 0
    assert not (sections / "gone.json").exists()
    index = (tmp_path / "index.md").read_text()
    assert "All sections were computed at revision" in index and "min wall time" in index


def test_committed_reports_come_from_committed_code():
    from pathlib import Path

    reports = Path(__file__).resolve().parents[2] / "reports"
    dirty = [str(p.relative_to(reports)) for p in reports.rglob("*.md") if "+local changes" in p.read_text()]
    assert not dirty, f"reports computed from uncommitted code: {dirty}"


def test_fail_fast_stops_at_the_first_failing_study(tmp_path, monkeypatch, capsys):
    _study(monkeypatch, "first_fails", [framework.Check("first_fails", "x", 2.0, 0.0, 1.0, "band")])
    _study(monkeypatch, "second", [framework.Check("second", "x", 0.5, 0.0, 1.0, "band")])
    assert runner.run(["first_fails", "second"], False, tmp_path, fail_fast=True) == 1
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.endswith("stopped at the first failing study, not run: second -> FAIL")
    assert runner.run(["second", "first_fails"], False, tmp_path, fail_fast=True) == 1
    assert "not run" not in capsys.readouterr().out


def test_a_study_that_exits_is_a_crash(tmp_path, monkeypatch, capsys):
    def exits(ctx):
        raise SystemExit(0)

    monkeypatch.setitem(framework.STUDIES, "exits", ("scratch", exits))
    assert runner.run(["exits"], False, tmp_path) == 1
    assert "crashed: exits" in capsys.readouterr().out


def test_a_package_whose_commands_fail_to_load_does_not_hide_the_verdict(tmp_path, monkeypatch, capsys):
    import builtins

    real_import = builtins.__import__

    def broken(name, *args, **kwargs):
        if name == "partflow.cli_cpm":
            raise ValueError("a case table could not be built")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", broken)
    assert main(["verify", "--study", "stencil", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "warning: the commands of partflow.cli_cpm failed to load (ValueError: a case table" in captured.err
    assert captured.out.strip().splitlines()[-1].endswith("-> PASS")

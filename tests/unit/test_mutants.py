"""The mutation test of the harness (verification/mutants.py): the catalogue matches today's sources,
and the runner kills, keeps or marks STALE mutants of a tiny fake tree with a fake study."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from partflow.verification import mutants
from partflow.verification.mutants import CATALOGUE, KILLED, STALE, SURVIVED, Mutant, Outcome

#: A fake study: imports the copy's ``fakepkg.solver`` and records one check, value() in [0.9, 1.1];
#: exits 1 when it fails, like ``partflow verify``.
FAKE_STUDY = """
import json, sys
from pathlib import Path
from fakepkg.solver import value
out = Path(sys.argv[1]) / "sections"
out.mkdir(parents=True, exist_ok=True)
observed = value()
passed = 0.9 <= observed <= 1.1
check = {"name": "value near 1", "observed": observed, "low": 0.9, "high": 1.1, "passed": passed, "kind": "check"}
(out / "fake.json").write_text(json.dumps({"name": "fake", "checks": [check]}))
sys.exit(0 if passed else 1)
"""


def fake_command(copy: Path, reports: Path, studies: list[str]) -> list[str]:
    return [sys.executable, str(copy / "verification" / "fake_study.py"), str(reports)]


@pytest.fixture
def fake_tree(tmp_path: Path) -> Path:
    root = tmp_path / "tree"
    (root / "src" / "fakepkg").mkdir(parents=True)
    (root / "src" / "fakepkg" / "__init__.py").write_text("")
    (root / "src" / "fakepkg" / "solver.py").write_text("def value():\n    return 1.0  # the answer\n")
    (root / "verification").mkdir()
    (root / "verification" / "fake_study.py").write_text(FAKE_STUDY)
    (root / "reference_data").mkdir()
    (root / "pyproject.toml").write_text("[project]\nname = 'fake'\n")
    (root / "runs").mkdir()
    (root / "runs" / "stale.npz").write_text("old result")
    return root


FAKE_MUTANTS = (
    Mutant("breaks", "src/fakepkg/solver.py", "return 1.0", "return 2.0", "wrong value"),
    Mutant("harmless", "src/fakepkg/solver.py", "# the answer", "# an answer", "comment only"),
    Mutant("moved", "src/fakepkg/solver.py", "return 3.0", "return 4.0", "snippet no longer in the code"),
)


def test_catalogue_snippets_occur_exactly_once_in_the_tree() -> None:
    assert len(CATALOGUE) >= 14
    assert len({m.name for m in CATALOGUE}) == len(CATALOGUE)
    for mutant in CATALOGUE:
        assert mutants.occurrences(mutants.ROOT, mutant) == 1, (
            f"mutant {mutant.name}: its snippet no longer occurs exactly once in {mutant.path}; update the catalogue")
        assert mutant.replacement != mutant.snippet
        assert mutant.description.strip()


def test_catalogue_first_studies_are_registered() -> None:
    from partflow.verification.framework import STUDIES
    from partflow.verification.runner import load_studies

    load_studies()
    for mutant in CATALOGUE:
        assert mutant.first and set(mutant.first) <= set(STUDIES), mutant.name


def test_copy_tree_takes_the_sources_only(fake_tree: Path, tmp_path: Path) -> None:
    mutants.copy_tree(fake_tree, tmp_path / "copy")
    assert sorted(p.name for p in (tmp_path / "copy").iterdir()) == sorted(mutants.COPIED)


def test_runner_kills_keeps_and_marks_stale(fake_tree: Path, tmp_path: Path) -> None:
    report = tmp_path / "mutants.md"
    code = mutants.run_catalogue(FAKE_MUTANTS, source=fake_tree, out=report, command=fake_command,
                                 log=lambda _: None)
    assert code == 1
    text = report.read_text()
    assert "Kill rate: 1 of 3 run" in text
    assert "| breaks |" in text and "**KILLED**" in text and "fake: value near 1" in text
    assert "**SURVIVED**" in text and "**STALE**" in text
    assert "Control (unmutated copy): passed" in text
    # the source tree itself is never patched
    assert "return 1.0" in (fake_tree / "src" / "fakepkg" / "solver.py").read_text()


def test_runner_exits_zero_when_every_mutant_is_killed(fake_tree: Path, tmp_path: Path) -> None:
    code = mutants.run_catalogue(FAKE_MUTANTS[:1], source=fake_tree, out=tmp_path / "m.md", command=fake_command,
                                 log=lambda _: None, jobs=2, keep=tmp_path / "kept")
    assert code == 0
    kept = json.loads((tmp_path / "kept" / "breaks" / "fake.json").read_text())
    assert kept["checks"][0]["observed"] == 2.0
    assert (tmp_path / "kept" / "control" / "fake.json").is_file()


def test_run_mutant_outcomes(fake_tree: Path, tmp_path: Path) -> None:
    outcomes = [mutants.run_mutant(m, fake_tree, tmp_path / m.name, (), 60.0, None, fake_command)
                for m in FAKE_MUTANTS]
    assert [o.status for o in outcomes] == [KILLED, SURVIVED, STALE]
    assert outcomes[0].exit_code == 1 and outcomes[0].caught_by == ["fake: value near 1"]
    assert outcomes[2].exit_code is None and "occurs 0 times" in outcomes[2].failures[0]


def test_a_failure_the_control_shares_does_not_kill() -> None:
    control = Outcome("control", "control", 1, ["a: known failure"])
    mutant = FAKE_MUTANTS[0]
    assert mutants.judge(mutant, 1, ["a: known failure"], control) == (SURVIVED, [])
    assert mutants.judge(mutant, 1, ["a: known failure", "b: new"], control) == (KILLED, ["b: new"])
    assert mutants.judge(mutant, 0, [], None) == (SURVIVED, [])


def test_timeout_is_reported_apart_from_kills(fake_tree: Path, tmp_path: Path) -> None:
    def slow(copy: Path, reports: Path, studies: list[str]) -> list[str]:
        return [sys.executable, "-c", "import time; time.sleep(30)"]

    outcome = mutants.run_mutant(FAKE_MUTANTS[1], fake_tree, tmp_path / "slow", (), 0.5, None, slow)
    assert outcome.status == mutants.TIMED_OUT and outcome.exit_code is None
    assert outcome.caught_by == ["(timed out after 0.5 s)"]


def test_failed_entries_reads_sections(tmp_path: Path) -> None:
    sections = tmp_path / "sections"
    sections.mkdir()
    checks = [{"name": "ok", "passed": True, "kind": "check"}, {"name": "bad", "passed": False, "kind": "target"},
              {"name": "seen", "passed": False, "kind": "observation"}]
    (sections / "s.json").write_text(json.dumps({"name": "s", "checks": checks}))
    (sections / "t.json").write_text(json.dumps({"name": "t", "checks": [checks[2]]}))
    assert mutants.failed_entries(tmp_path) == ["s: bad", "t: (no check)"]


@pytest.mark.parametrize("argv, message", [
    (["--mutant", "nope"], "--mutant nope is not in the catalogue"),
    (["--jobs", "0"], "--jobs = 0 is outside the allowed range"),
    (["--timeout", "-1"], "--timeout = -1 is outside the allowed range"),
    (["--first", "--study", "stencil"], "--first and --study exclude each other"),
    (["--study", "nope"], "--study nope is not a study"),
])
def test_bad_arguments_give_one_line(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        mutants.main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_list_prints_the_catalogue(capsys: pytest.CaptureFixture[str]) -> None:
    assert mutants.main(["--list"]) == 0
    assert capsys.readouterr().out.count("\n") == len(CATALOGUE)


def test_fail_fast_command_passes_the_flag(tmp_path: Path) -> None:
    command = mutants.fail_fast_command(tmp_path, tmp_path / "reports", ["stencil"])
    assert command[-1] == "--fail-fast" and command[:-1] == mutants.verify_command(tmp_path, tmp_path / "reports",
                                                                                  ["stencil"])

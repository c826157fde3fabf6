"""Every error of the command line reaches stderr under one prefix, ``partflow: error:``: argparse's
own errors (under a sub-command argparse would write ``partflow run burgers: error:``), the MPPM and
CPM commands' errors and the verification runner's."""

import pytest

from partflow.cli import main
from partflow.cli_common import ERROR_PREFIX


def _error_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if "error" in line.lower()]


@pytest.mark.parametrize("argv", [["bogus"], ["run", "burgers", "--size", "x"], ["run", "cavity", "--mesh", "x"],
                                  ["verify", "--no-such-flag"]])
def test_argument_errors_use_the_one_prefix(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    lines = _error_lines(capsys.readouterr().err)
    assert lines and all(line.startswith(f"{ERROR_PREFIX} ") for line in lines), lines


@pytest.mark.parametrize("argv", [["run", "burgers", "--size", "0", "--method", "cpm"],
                                  ["run", "valve", "--v0", "-1", "--method", "cpm"],
                                  ["run", "cavity", "--t-end", "-1"]])
def test_command_errors_use_the_one_prefix(argv, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    lines = _error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and lines[0].startswith(f"{ERROR_PREFIX} "), lines


def test_an_unknown_study_uses_the_one_prefix(tmp_path, capsys):
    assert main(["verify", "--study", "no_such_study", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith(f"{ERROR_PREFIX} unknown study name(s): no_such_study")


def test_cpm_blow_up_uses_the_one_prefix(capsys):
    from partflow.cli_cpm import _guarded
    from partflow.errors import SimulationBlowUpError

    def blows_up() -> int:
        raise SimulationBlowUpError("non-finite state", step=7, time=0.5)

    assert _guarded(blows_up) == 3
    assert capsys.readouterr().err == f"{ERROR_PREFIX} blow-up at step 7, t = 0.5: non-finite state\n"

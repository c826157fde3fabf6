"""``partflow run cavity`` sub-command (through add_mppm_commands, as partflow.cli wires it)."""

import argparse

import numpy as np
import pytest

from partflow.cli_mppm import add_mppm_commands
from partflow.io import load_checkpoint


def parse(argv):
    parser = argparse.ArgumentParser(prog="partflow")
    run = parser.add_subparsers(dest="command").add_parser("run")
    add_mppm_commands(run.add_subparsers(dest="case"))
    return parser.parse_args(argv)


def main(argv):
    args = parse(argv)
    return args.handler(args)


def test_run_writes_vtk_npz_history_and_resumes(tmp_path, capsys):
    out = tmp_path / "cavity"
    common = ["run", "cavity", "--re", "100", "--mesh", "8", "--out", str(out), "--no-progress"]
    assert main(common + ["--t-end", "1.0", "--checkpoint-every", "4", "--output-every", "0.5"]) == 0
    for name in ("checkpoint.npz", "history.csv", "particles_0000.vtu", "mesh_0002.vtu", "run.pvd", "fields_0002.npz"):
        assert (out / name).exists(), name
    arrays, meta = load_checkpoint(out / "checkpoint.npz")
    assert meta["state"]["time"] == pytest.approx(1.0) and meta["case"]["cells"] == 8
    assert main(common + ["--t-end", "1.5", "--resume"]) == 0
    arrays, meta = load_checkpoint(out / "checkpoint.npz")
    assert meta["state"]["time"] == pytest.approx(1.5)
    history = np.loadtxt(out / "history.csv", delimiter=",", skiprows=1)
    assert history[-1, 0] == pytest.approx(1.5) and np.all(np.diff(history[:, 0]) > 0)
    assert "t = 1.5" in capsys.readouterr().out


@pytest.mark.parametrize("bad", [["--re", "0"], ["--re", "-10"], ["--mesh", "3"], ["--t-end", "0"],
                                 ["--t-end", "-1"], ["--dt", "5"], ["--cfl", "3"], ["--checkpoint-every", "0"],
                                 ["--checkpoint-seconds", "0"], ["--checkpoint-seconds", "nan"], ["--resume-previous"]])
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, bad):
    argv = ["run", "cavity", "--re", "100", "--mesh", "8", "--t-end", "0.2", "--out", str(tmp_path), "--no-progress"]
    assert main(argv + bad) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("partflow: error:")


def test_resume_without_checkpoint_is_an_error(tmp_path, capsys):
    assert main(["run", "cavity", "--out", str(tmp_path / "none"), "--resume", "--no-progress"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_step_runs_and_resumes(tmp_path, capsys):
    out = tmp_path / "step"
    common = ["run", "step", "--re", "100", "--mesh", "6", "--downstream", "6", "--out", str(out), "--no-progress"]
    assert main(common + ["--t-end", "0.5", "--checkpoint-every", "4", "--output-every", "0.25"]) == 0
    for name in ("checkpoint.npz", "history.csv", "particles_0000.vtu", "mesh_0002.vtu", "run.pvd", "fields_0002.npz"):
        assert (out / name).exists(), name
    _, meta = load_checkpoint(out / "checkpoint.npz")
    assert meta["case"]["inlet_cells"] == 6 and meta["case"]["downstream"] == 6.0
    assert main(common + ["--t-end", "0.8", "--resume"]) == 0
    assert "step Re=100" in capsys.readouterr().out
    history = np.loadtxt(out / "history.csv", delimiter=",", skiprows=1)
    assert history[-1, 0] == pytest.approx(0.8)


def test_step_jitter_and_seed_reach_the_case(tmp_path):
    out = tmp_path / "jittered"
    argv = ["run", "step", "--mesh", "6", "--downstream", "6", "--t-end", "0.05", "--jitter", "0.3", "--seed", "7",
            "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    _, meta = load_checkpoint(out / "checkpoint.npz")
    assert meta["case"]["jitter"] == 0.3 and meta["case"]["seed"] == 7


@pytest.mark.parametrize("bad", [["--re", "0"], ["--mesh", "3"], ["--downstream", "1"], ["--upstream", "-1"],
                                 ["--t-end", "0"], ["--dt", "5"], ["--jitter", "1"], ["--seed", "-2"]])
def test_step_bad_arguments_exit_2(tmp_path, capsys, bad):
    argv = ["run", "step", "--mesh", "6", "--t-end", "0.2", "--out", str(tmp_path), "--no-progress"]
    assert main(argv + bad) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("partflow: error:")

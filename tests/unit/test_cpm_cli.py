"""``partflow run burgers|shocktube|valve``: outputs and exit codes."""

import argparse

import numpy as np

from partflow.cli_cpm import add_cpm_commands


def _run(argv):
    parser = argparse.ArgumentParser()
    add_cpm_commands(parser.add_subparsers(dest="case", required=True))
    args = parser.parse_args(argv)
    return args.handler(args)


def test_burgers_writes_figures_and_npz(tmp_path, capsys):
    assert _run(["burgers", "--case", "step", "--size", "9", "--cells", "40", "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"step_profile.png", "step_xt.png", "step.npz"}
    data = np.load(tmp_path / "step.npz")
    assert data["cpm_solution"].shape == data["cpm_exact"].shape
    assert "L1" in capsys.readouterr().out


def test_shocktube_and_valve(tmp_path):
    assert _run(["shocktube", "--states", "1", "0", "1", "-1", "--size", "6", "--method", "cpm",
                 "--out", str(tmp_path)]) == 0
    assert _run(["valve", "--t-end", "4.5", "--size", "6", "--method", "upwind", "--cells", "20",
                 "--out", str(tmp_path)]) == 0
    assert (tmp_path / "valve_head.png").exists()


def test_bad_arguments_exit_with_status_2(tmp_path, capsys):
    assert _run(["valve", "--closure-time", "-1", "--out", str(tmp_path)]) == 2
    assert "--closure-time" in capsys.readouterr().err
    assert _run(["burgers", "--size", "1", "--out", str(tmp_path)]) == 2


def test_interaction_and_ramp_shocktube(tmp_path, capsys):
    assert _run(["interaction", "--case", "closed_end", "--size", "11", "--method", "cpm",
                 "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"closed_end_profile.png", "closed_end_xt.png", "closed_end.npz"}
    assert _run(["shocktube", "--ramp", "--size", "11", "--method", "cpm", "--out", str(tmp_path)]) == 0
    assert "L1" in capsys.readouterr().out

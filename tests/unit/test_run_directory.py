"""Run directories of ``partflow run cavity|step`` that lose nothing, and outputs a user opens
(issue 17 items 4 and 6): the last two checkpoints verified on load and the fall-back to the previous
one, SIGINT/SIGTERM, checkpoints by wall time, ``--resume`` to a time already reached, the VTU files
and the ParaView series, the headline figure, and the metadata of every ``.npz``."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from partflow import __version__
from partflow.cli import main
from partflow.io import load_checkpoint
from partflow.mppm import controller
from partflow.mppm.cavity import CavityCase, setup
from partflow.mppm.solver import Settings
from partflow.vtk_files import read_pvd

CAVITY = ["run", "cavity", "--re", "100", "--mesh", "6", "--no-progress"]


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("partflow: error:"), err
    return err[0]


def test_corrupt_newest_checkpoint_falls_back_to_the_previous_only_when_asked(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.3", "--checkpoint-every", "2"]) == 0
    newest = out / "checkpoint.npz"
    previous_time = load_checkpoint(out / "checkpoint_previous.npz")[1]["state"]["time"]
    assert previous_time < load_checkpoint(newest)[1]["state"]["time"]
    newest.write_bytes(newest.read_bytes()[:-200])  # cut short, as by a full disk
    capsys.readouterr()
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.4", "--resume"]) == 2
    line = _one_error_line(capsys)
    assert str(newest) in line and "truncated or corrupt" in line and "add --resume-previous" in line
    assert f"t = {previous_time:.6g}" in line
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.4", "--resume", "--resume-previous"]) == 0
    assert "continuing from checkpoint_previous.npz" in capsys.readouterr().err
    assert (out / "checkpoint_corrupt.npz").exists()
    assert load_checkpoint(newest)[1]["state"]["time"] == pytest.approx(0.4)
    (out / "checkpoint_previous.npz").write_bytes(b"junk")
    newest.write_bytes(b"junk")
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.5", "--resume", "--resume-previous"]) == 2
    assert "checkpoint_previous.npz is unreadable too" in _one_error_line(capsys)


def test_a_missing_newest_checkpoint_falls_back_to_the_previous_only_when_asked(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.3", "--checkpoint-every", "2"]) == 0
    previous_time = load_checkpoint(out / "checkpoint_previous.npz")[1]["state"]["time"]
    (out / "checkpoint.npz").unlink()
    capsys.readouterr()
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.4", "--resume"]) == 2
    line = _one_error_line(capsys)
    assert "checkpoint.npz is missing" in line and "add --resume-previous" in line
    assert f"t = {previous_time:.6g}" in line
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.4", "--resume", "--resume-previous"]) == 0
    assert "checkpoint.npz is missing; continuing from checkpoint_previous.npz" in capsys.readouterr().err
    assert not (out / "checkpoint_corrupt.npz").exists()
    assert load_checkpoint(out / "checkpoint.npz")[1]["state"]["time"] == pytest.approx(0.4)


def test_checkpoints_by_wall_time_as_well_as_by_steps(monkeypatch, tmp_path):
    saved = []
    save_state = controller.save_state
    monkeypatch.setattr(controller, "save_state", lambda *a, **k: saved.append(a[1].step) or save_state(*a, **k))
    stepper, state = setup(CavityCase(reynolds=100.0, cells=6), Settings())
    controller.run(stepper, state, 0.05, checkpoint_path=tmp_path / "c.npz", checkpoint_seconds=1e-9)
    assert saved == list(range(1, state.step + 1))  # after every step (the last one is the final state)
    saved.clear()
    stepper, state = setup(CavityCase(reynolds=100.0, cells=6), Settings())
    controller.run(stepper, state, 0.05, checkpoint_path=tmp_path / "c.npz", checkpoint_seconds=1e9)
    assert saved == [state.step]


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_writes_a_checkpoint_and_exits_with_128_plus_its_number(tmp_path, signum, status):
    out = tmp_path / "run"
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root / "src"), str(root)])}
    command = [sys.executable, "-m", "partflow", *CAVITY, "--t-end", "1000", "--checkpoint-seconds", "0.000001",
               "--out", str(out)]
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240
        while not (out / "checkpoint_previous.npz").exists():  # two checkpoints: the steps are under way
            assert process.poll() is None and time.monotonic() < deadline, process.communicate()
            time.sleep(0.05)
        reached = load_checkpoint(out / "checkpoint.npz")[1]["state"]["step"]
        process.send_signal(signum)
        stdout, stderr = process.communicate(timeout=120)
    finally:
        process.kill()
    lines = [line for line in stderr.splitlines() if line.startswith("partflow:")]
    assert process.returncode == status, stderr
    assert len(lines) == 1 and f"stopped by {signal.Signals(signum).name}" in lines[0], stderr
    assert f"checkpoint written to {out / 'checkpoint.npz'}" in lines[0]
    meta = load_checkpoint(out / "checkpoint.npz")[1]
    assert meta["state"]["step"] >= reached and f"step {meta['state']['step']})" in lines[0]
    assert (out / "history.csv").exists()


def test_resume_to_a_time_reached_says_so_in_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.05"]) == 0
    capsys.readouterr()
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.05", "--resume"]) == 0
    said = capsys.readouterr().out.strip().splitlines()
    assert said == [f"partflow: the run in {out} is already at t = 0.05 = --t-end; nothing to do "
                    "(pass a larger --t-end to continue it)"]
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.01", "--resume"]) == 2
    assert "--t-end 0.01 is before the checkpoint's t = 0.05" in _one_error_line(capsys)
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def _series(out: Path) -> list[tuple[float, int, str]]:
    entries = read_pvd(out / "run.pvd")
    listed = {name for _, _, name in entries}
    on_disk = {p.name for p in out.glob("*_[0-9][0-9][0-9][0-9].vtu")}
    assert listed == on_disk  # every file listed, none left out
    times = [t for t, part, _ in entries if part == 0]
    assert times == sorted(set(times)) == [t for t, part, _ in entries if part == 1]
    return entries


def test_a_short_run_writes_the_start_and_the_final_state_and_meshio_reads_them(tmp_path):
    meshio = pytest.importorskip("meshio")
    out = tmp_path / "run"
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.05", "--output-every", "10"]) == 0
    entries = _series(out)
    assert [(t, part) for t, part, _ in entries] == [(0.0, 0), (0.0, 1), (pytest.approx(0.05), 0),
                                                    (pytest.approx(0.05), 1)]
    arrays, meta = load_checkpoint(out / "fields_0001.npz")
    particles = meshio.read(out / "particles_0001.vtu")
    assert np.array_equal(particles.points[:, :2], arrays["positions"])
    assert np.array_equal(particles.point_data["velocity"][:, :2], arrays["velocities"])
    mesh = meshio.read(out / "mesh_0001.vtu")
    assert np.array_equal(mesh.cell_data["pressure"][0].ravel(), arrays["pressure"].T.ravel())


def test_the_series_follows_the_run_on_resume(tmp_path):
    out = tmp_path / "run"
    common = [*CAVITY, "--out", str(out), "--output-every", "0.04", "--checkpoint-every", "3", "--dt", "0.01"]
    assert main([*common, "--t-end", "0.1"]) == 0
    assert [t for t, part, _ in _series(out) if part == 0] == pytest.approx([0.0, 0.04, 0.08, 0.1])
    # A run that died after an output but before its next checkpoint: resume from an earlier checkpoint.
    earlier = load_checkpoint(out / "checkpoint_previous.npz")[1]["state"]["time"]
    os.replace(out / "checkpoint_previous.npz", out / "checkpoint.npz")
    assert main([*common, "--t-end", "0.2", "--resume"]) == 0
    times = [t for t, part, _ in _series(out) if part == 0]
    assert times == pytest.approx([t for t in (0.0, 0.04, 0.08, 0.1) if t <= earlier] + [0.12, 0.16, 0.2])


def test_the_summary_prints_the_headline_figure(tmp_path, capsys):
    assert main([*CAVITY, "--out", str(tmp_path / "a"), "--t-end", "0.05"]) == 0
    line = capsys.readouterr().out
    assert "deviation from Ghia et al. (1982) centreline profiles: max|u - u_Ghia| = " in line
    assert "residual inf" not in line and "monitor" not in line and "steady residual" not in line
    assert main(["run", "cavity", "--re", "150", "--mesh", "6", "--no-progress", "--out", str(tmp_path / "b"),
                 "--t-end", "0.05"]) == 0
    assert "no reference profile at Re 150 (Ghia et al. 1982 tabulate Re 100, 400, 1000" in capsys.readouterr().out
    assert main(["run", "step", "--mesh", "6", "--downstream", "6", "--no-progress", "--out", str(tmp_path / "c"),
                 "--t-end", "0.3"]) == 0
    line = capsys.readouterr().out
    assert ("reattachment length x1/S = " in line or "no reattachment on the lower wall" in line) and (
        "upper-wall separation from x4/S = " in line or "no upper-wall separation" in line)


def test_the_steady_residual_is_printed_once_finite_and_explained(tmp_path, capsys):
    assert main([*CAVITY, "--out", str(tmp_path / "a"), "--t-end", "1.2"]) == 0
    assert "steady residual max|du|/dt = " in capsys.readouterr().out


def test_every_npz_carries_case_settings_version_and_provenance(tmp_path):
    out = tmp_path / "run"
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.05"]) == 0
    for name in ("checkpoint.npz", "fields_0000.npz", "fields_0001.npz"):
        _, meta = load_checkpoint(out / name)
        assert meta["case"]["cells"] == 6 and meta["case"]["reynolds"] == 100.0, name
        assert meta["settings"]["diffusion"] == "sd", name
        assert meta["written_by"]["partflow"] == __version__ and meta["written_by"]["revision"], name
        assert isinstance(meta["provenance"], list), name
    assert load_checkpoint(out / "fields_0001.npz")[1]["provenance"][0]["partflow"] == __version__


def test_resume_keeps_the_runs_output_interval_unless_told_and_says_so(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.04", "--output-every", "0.02"]) == 0
    assert load_checkpoint(out / "checkpoint.npz")[1]["output_every"] == 0.02
    capsys.readouterr()
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.08", "--resume"]) == 0
    assert "--output-every" not in capsys.readouterr().err
    assert load_checkpoint(out / "checkpoint.npz")[1]["output_every"] == 0.02
    assert main([*CAVITY, "--out", str(out), "--t-end", "0.1", "--resume", "--output-every", "0.05"]) == 0
    err = capsys.readouterr().err
    assert "--output-every 0.05: the run wrote its outputs every 0.02 time units until now" in err

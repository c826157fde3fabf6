"""VTK XML writers (read back with meshio), the ParaView series, and npz checkpoints verified on load."""

import zipfile

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.io import CorruptCheckpointError, load_checkpoint, save_checkpoint
from partflow.vtk_files import read_pvd, write_mesh_vtu, write_particles_vtu, write_pvd


def test_particle_vtu_reads_back_in_meshio(tmp_path):
    meshio = pytest.importorskip("meshio")  # in the test extras: an independent VTK reader
    pos = np.random.default_rng(0).random((5, 2))
    vel = np.arange(10.0).reshape(5, 2)
    path = write_particles_vtu(tmp_path / "p.vtu", pos, {"velocity": vel, "speed": np.ones(5)}, time=1.5)
    mesh = meshio.read(path)
    assert np.array_equal(mesh.points[:, :2], pos) and np.all(mesh.points[:, 2] == 0)
    assert [block.type for block in mesh.cells] == ["vertex"]
    assert np.array_equal(mesh.cells[0].data.ravel(), np.arange(5))
    assert np.array_equal(mesh.point_data["velocity"][:, :2], vel) and np.all(mesh.point_data["velocity"][:, 2] == 0)
    assert np.array_equal(mesh.point_data["speed"].ravel(), np.ones(5))
    assert mesh.field_data["TimeValue"].ravel().tolist() == [1.5]


def test_mesh_vtu_orders_cells_x_fastest(tmp_path):
    meshio = pytest.importorskip("meshio")
    field = np.arange(6.0).reshape(3, 2)  # (nx, ny)
    velocity = np.stack([field, -field], axis=-1)
    path = write_mesh_vtu(tmp_path / "m.vtu", (1.0, 2.0), (0.5, 0.25), (3, 2),
                          {"pressure": field, "velocity": velocity})
    mesh = meshio.read(path)
    assert mesh.points.shape == (12, 3) and [block.type for block in mesh.cells] == ["quad"]
    corners = mesh.points[mesh.cells[0].data][:, :, :2]  # (cells, 4, 2)
    centres = corners.mean(axis=1)
    i, j = np.meshgrid(np.arange(3), np.arange(2))  # x fastest
    assert np.allclose(centres, np.c_[1.0 + 0.5 * (i.ravel() + 0.5), 2.0 + 0.25 * (j.ravel() + 0.5)])
    assert np.array_equal(mesh.cell_data["pressure"][0].ravel(), field.T.ravel())
    assert np.array_equal(mesh.cell_data["velocity"][0][:, 1], -field.T.ravel())


def test_pvd_round_trip(tmp_path):
    entries = [(0.0, 0, "mesh_0000.vtu"), (0.0, 1, "particles_0000.vtu"), (2.5, 0, "mesh_0001.vtu")]
    write_pvd(tmp_path / "run.pvd", entries)
    assert read_pvd(tmp_path / "run.pvd") == entries
    assert read_pvd(tmp_path / "none.pvd") == []
    (tmp_path / "bad.pvd").write_text("<VTKFile")
    with pytest.raises(InvalidArgumentError, match="bad.pvd"):
        read_pvd(tmp_path / "bad.pvd")


def test_checkpoint_roundtrip_and_atomic_write(tmp_path):
    path = tmp_path / "c.npz"
    arrays = {"a": np.arange(4.0), "b": np.eye(2)}
    save_checkpoint(path, arrays, {"time": 1.5, "name": "x"})
    loaded, meta = load_checkpoint(path)
    assert meta == {"time": 1.5, "name": "x"}
    assert all(np.array_equal(loaded[k], arrays[k]) for k in arrays)
    assert not list(tmp_path.glob("*.tmp.npz"))


def test_checkpoint_keeps_the_previous_one(tmp_path):
    path, previous = tmp_path / "checkpoint.npz", tmp_path / "checkpoint_previous.npz"
    for time in (1.0, 2.0, 3.0):
        save_checkpoint(path, {"a": np.full(3, time)}, {"time": time}, previous=previous)
    assert load_checkpoint(path)[1]["time"] == 3.0 and load_checkpoint(previous)[1]["time"] == 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint.npz", "checkpoint_previous.npz"]


def _one_line_naming(error, path):
    message = str(error.value)
    assert "\n" not in message and str(path) in message, message


def test_truncated_and_bit_flipped_checkpoints_are_one_line_errors(tmp_path):
    path = tmp_path / "c.npz"
    save_checkpoint(path, {"a": np.arange(1000.0)}, {"time": 1.0})
    whole = path.read_bytes()
    for damaged in (whole[: len(whole) // 2], whole[:20], b""):
        path.write_bytes(damaged)
        with pytest.raises(CorruptCheckpointError) as error:
            load_checkpoint(path)
        _one_line_naming(error, path)
    flipped = bytearray(whole)
    flipped[len(whole) // 3] ^= 0x10
    path.write_bytes(bytes(flipped))
    with pytest.raises(CorruptCheckpointError) as error:
        load_checkpoint(path)
    _one_line_naming(error, path)


def test_checksum_catches_data_changed_behind_the_zip_crc(tmp_path):
    """A member rewritten with a valid zip CRC (a tool that repacks the file, or a copy of another run's
    array) passes zip's check; only the checksum stored with the data finds it."""
    path = tmp_path / "c.npz"
    save_checkpoint(path, {"a": np.arange(4.0), "b": np.ones(2)}, {"time": 1.0})
    with zipfile.ZipFile(path) as source:
        members = {name: source.read(name) for name in source.namelist()}
    other = tmp_path / "other.npz"
    np.savez(other, a=np.arange(4.0) + 1e-12)
    with zipfile.ZipFile(other) as source:
        members["a.npy"] = source.read("a.npy")
    with zipfile.ZipFile(path, "w") as target:
        for name, data in members.items():
            target.writestr(name, data)
    with pytest.raises(CorruptCheckpointError, match="do not match the SHA-256 checksum") as error:
        load_checkpoint(path)
    _one_line_naming(error, path)


def test_io_errors(tmp_path):
    with pytest.raises(InvalidArgumentError):
        save_checkpoint(tmp_path / "c.txt", {}, {})
    with pytest.raises(InvalidArgumentError):
        load_checkpoint(tmp_path / "missing.npz")
    np.savez(tmp_path / "plain.npz", a=np.zeros(2))
    with pytest.raises(InvalidArgumentError, match="not a partflow checkpoint"):
        load_checkpoint(tmp_path / "plain.npz")
    with pytest.raises(InvalidArgumentError):
        write_particles_vtu(tmp_path / "p.vtu", np.zeros((3, 2)), {"bad name": np.zeros(3)})
    with pytest.raises(InvalidArgumentError):
        write_particles_vtu(tmp_path / "p.vtu", np.zeros((3, 2)), {"v": np.zeros(4)})
    with pytest.raises(InvalidArgumentError):
        write_mesh_vtu(tmp_path / "m.vtu", (0, 0), (1, 1), (2, 2), {"p": np.zeros((3, 2))})

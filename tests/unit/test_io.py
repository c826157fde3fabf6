"""VTK writers and npz checkpoints."""

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.io import load_checkpoint, save_checkpoint, write_mesh_vtk, write_particles_vtk


def read_vtk_header(path):
    data = path.read_bytes()
    return data, data.split(b"\n")


def test_particle_vtk_layout(tmp_path):
    pos = np.random.default_rng(0).random((5, 2))
    vel = np.arange(10.0).reshape(5, 2)
    path = write_particles_vtk(tmp_path / "p.vtk", pos, {"velocity": vel, "speed": np.ones(5)})
    data, lines = read_vtk_header(path)
    assert lines[0] == b"# vtk DataFile Version 3.0" and lines[2] == b"BINARY"
    assert lines[3] == b"DATASET POLYDATA" and lines[4] == b"POINTS 5 double"
    start = data.index(b"POINTS 5 double\n") + len(b"POINTS 5 double\n")
    xyz = np.frombuffer(data[start:start + 5 * 3 * 8], dtype=">f8").reshape(5, 3)
    assert np.array_equal(xyz[:, :2], pos) and np.all(xyz[:, 2] == 0)
    assert b"VERTICES 5 10" in data and b"POINT_DATA 5" in data
    assert b"VECTORS velocity double" in data and b"SCALARS speed double 1" in data


def test_mesh_vtk_orders_cells_x_fastest(tmp_path):
    field = np.arange(6.0).reshape(3, 2)  # (nx, ny)
    path = write_mesh_vtk(tmp_path / "m.vtk", (0.0, 0.0), (0.5, 0.5), (3, 2), {"pressure": field})
    data, _ = read_vtk_header(path)
    assert b"DIMENSIONS 4 3 1" in data and b"CELL_DATA 6" in data
    start = data.index(b"LOOKUP_TABLE default\n") + len(b"LOOKUP_TABLE default\n")
    values = np.frombuffer(data[start:start + 48], dtype=">f8")
    assert np.array_equal(values, field.T.ravel())


def test_checkpoint_roundtrip_and_atomic_write(tmp_path):
    path = tmp_path / "c.npz"
    arrays = {"a": np.arange(4.0), "b": np.eye(2)}
    save_checkpoint(path, arrays, {"time": 1.5, "name": "x"})
    loaded, meta = load_checkpoint(path)
    assert meta == {"time": 1.5, "name": "x"}
    assert all(np.array_equal(loaded[k], arrays[k]) for k in arrays)
    assert not list(tmp_path.glob("*.tmp.npz"))


def test_io_errors(tmp_path):
    with pytest.raises(InvalidArgumentError):
        save_checkpoint(tmp_path / "c.txt", {}, {})
    with pytest.raises(InvalidArgumentError):
        load_checkpoint(tmp_path / "missing.npz")
    np.savez(tmp_path / "plain.npz", a=np.zeros(2))
    with pytest.raises(InvalidArgumentError, match="not a partflow checkpoint"):
        load_checkpoint(tmp_path / "plain.npz")
    with pytest.raises(InvalidArgumentError):
        write_particles_vtk(tmp_path / "p.vtk", np.zeros((3, 2)), {"bad name": np.zeros(3)})
    with pytest.raises(InvalidArgumentError):
        write_particles_vtk(tmp_path / "p.vtk", np.zeros((3, 2)), {"v": np.zeros(4)})
    with pytest.raises(InvalidArgumentError):
        write_mesh_vtk(tmp_path / "m.vtk", (0, 0), (1, 1), (2, 2), {"p": np.zeros((3, 2))})

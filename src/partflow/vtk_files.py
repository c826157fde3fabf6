"""VTK XML files that ParaView and meshio open, and the ParaView time series of a run.

* :func:`write_particles_vtu` - particles as a VTK XML ``UnstructuredGrid`` (``.vtu``) of one
  ``VTK_VERTEX`` cell per particle, with point data (scalars ``(n,)`` or 2-/3-component vectors
  ``(n, 2|3)``, stored with 3 components).
* :func:`write_mesh_vtu` - the uniform pressure mesh as an ``UnstructuredGrid`` of ``VTK_QUAD``
  cells (x fastest) with cell data ``(nx, ny)`` or ``(nx, ny, 2|3)``.
* :func:`write_pvd` / :func:`read_pvd` - the ``.pvd`` collection ParaView opens as one time
  series: ``(time, part, file)`` per data set.

Arrays are written ``format="binary"`` (base64 of a ``UInt64`` byte count and the little-endian
data), the time as the field ``TimeValue``; every file is written to a temporary name and renamed
(:func:`partflow.io.atomic_write_bytes`).
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.io import atomic_write_bytes
from partflow.validation import check_finite_array

VTK_VERTEX = 1
VTK_QUAD = 9
_TYPES = {"f8": "Float64", "i8": "Int64", "u1": "UInt8"}


def _data_array(values: np.ndarray, name: str | None = None, count: str = "NumberOfComponents") -> str:
    """One ``<DataArray>``; ``count``: the attribute of the column count (``NumberOfTuples`` for field data)."""
    data = np.ascontiguousarray(values)
    data = data.astype(data.dtype.newbyteorder("<"), copy=False)
    components = 1 if data.ndim == 1 else data.shape[1]
    raw = data.tobytes()
    encoded = base64.b64encode(np.uint64(len(raw)).astype("<u8").tobytes() + raw).decode("ascii")
    label = f' Name="{name}"' if name else ""
    return (f'<DataArray type="{_TYPES[data.dtype.str[1:]]}"{label} {count}="{components}" '
            f'format="binary">{encoded}</DataArray>\n')


def _fields(kind: str, fields: dict[str, np.ndarray], count: int) -> str:
    """``<PointData>``/``<CellData>`` of ``fields``, each ``(count,)`` or ``(count, 2|3)`` and finite."""
    arrays = []
    for name, values in fields.items():
        if not name or any(c in name for c in ' "<>&'):
            raise InvalidArgumentError(f"field name {name!r} must be non-empty, without spaces or XML characters")
        data = check_finite_array(f"fields[{name!r}]", values).astype("f8")
        if data.shape[0] != count or data.ndim > 2 or (data.ndim == 2 and data.shape[1] not in (2, 3)):
            raise InvalidArgumentError(f"fields[{name!r}] has shape {data.shape}, "
                                       f"expected ({count},) or ({count}, 2|3)")
        if data.ndim == 2:
            data = np.c_[data, np.zeros((count, 3 - data.shape[1]))]
        arrays.append(_data_array(data, name))
    return f"<{kind}>\n{''.join(arrays)}</{kind}>\n"


def _write_vtu(path: str | Path, points: np.ndarray, connectivity: np.ndarray, offsets: np.ndarray,
               cell_type: int, point_fields: dict[str, np.ndarray], cell_fields: dict[str, np.ndarray],
               time: float | None) -> Path:
    n, cells = points.shape[0], offsets.size
    xyz = np.zeros((n, 3))
    xyz[:, :points.shape[1]] = points
    field_data = "" if time is None else (
        f"<FieldData>\n{_data_array(np.array([float(time)]), 'TimeValue', 'NumberOfTuples')}"
        "</FieldData>\n")
    text = ('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
            f'header_type="UInt64">\n<UnstructuredGrid>\n{field_data}'
            f'<Piece NumberOfPoints="{n}" NumberOfCells="{cells}">\n'
            f"<Points>\n{_data_array(xyz)}</Points>\n<Cells>\n"
            f"{_data_array(connectivity.astype('i8'), 'connectivity')}{_data_array(offsets.astype('i8'), 'offsets')}"
            f"{_data_array(np.full(cells, cell_type, dtype='u1'), 'types')}</Cells>\n"
            f"{_fields('PointData', point_fields, n)}{_fields('CellData', cell_fields, cells)}"
            "</Piece>\n</UnstructuredGrid>\n</VTKFile>\n")
    return atomic_write_bytes(path, text.encode("ascii"))


def write_particles_vtu(path: str | Path, positions: np.ndarray, fields: dict[str, np.ndarray],
                        time: float | None = None) -> Path:
    """Particles ``(n, 2)`` or ``(n, 3)`` and their point ``fields`` as ``VTK_VERTEX`` cells in a ``.vtu``."""
    points = check_finite_array("positions", positions, ndim=2)
    if points.shape[1] not in (2, 3):
        raise InvalidArgumentError(f"positions has shape {points.shape}, expected (n, 2) or (n, 3)")
    n = points.shape[0]
    return _write_vtu(path, points, np.arange(n), np.arange(1, n + 1), VTK_VERTEX, fields, {}, time)


def write_mesh_vtu(path: str | Path, origin: tuple[float, float], spacing: tuple[float, float],
                   shape: tuple[int, int], cell_fields: dict[str, np.ndarray], time: float | None = None) -> Path:
    """The uniform ``shape = (nx, ny)`` cell mesh from ``origin`` with ``spacing`` as ``VTK_QUAD``
    cells (x fastest), with cell fields ``(nx, ny)`` or ``(nx, ny, 2|3)``."""
    nx, ny = shape
    flat = {}
    for name, values in cell_fields.items():
        data = np.asarray(values, dtype=float)
        if data.shape[:2] != (nx, ny):
            raise InvalidArgumentError(f"cell_fields[{name!r}] has shape {data.shape}, expected ({nx}, {ny}[, k])")
        flat[name] = np.swapaxes(data, 0, 1).reshape(nx * ny, *data.shape[2:])  # (i, j) -> x fastest
    gx, gy = np.meshgrid(origin[0] + spacing[0] * np.arange(nx + 1), origin[1] + spacing[1] * np.arange(ny + 1))
    points = np.c_[gx.ravel(), gy.ravel()]
    corner = (np.arange(ny)[:, None] * (nx + 1) + np.arange(nx)[None, :]).ravel()
    quads = np.stack([corner, corner + 1, corner + nx + 2, corner + nx + 1], axis=1)
    return _write_vtu(path, points, quads.ravel(), 4 * np.arange(1, nx * ny + 1), VTK_QUAD, {}, flat, time)


def write_pvd(path: str | Path, entries: list[tuple[float, int, str]]) -> Path:
    """The ParaView collection ``path`` of ``entries``: ``(time, part, file)``, ``file`` relative to
    the collection's directory; part 0 and 1 of one time are shown as one multiblock."""
    lines = "".join(f'<DataSet timestep="{time:.17g}" group="" part="{part}" file="{name}"/>\n'
                    for time, part, name in entries)
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"<Collection>\n{lines}</Collection>\n</VTKFile>\n")
    return atomic_write_bytes(path, text.encode("ascii"))


def read_pvd(path: str | Path) -> list[tuple[float, int, str]]:
    """The entries of a collection written by :func:`write_pvd` (empty when there is no file);
    an unreadable one raises :class:`InvalidArgumentError` naming it."""
    source = Path(path)
    if not source.is_file():
        return []
    try:
        root = ElementTree.parse(source).getroot()
        return [(float(item.get("timestep", "nan")), int(item.get("part", "0")), str(item.get("file")))
                for item in root.iter("DataSet")]
    except (ElementTree.ParseError, ValueError, OSError) as error:
        raise InvalidArgumentError(f"{str(source)!r} is not a readable ParaView collection ({error})") from None

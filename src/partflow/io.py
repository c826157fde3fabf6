"""Files of partflow runs: compressed numpy checkpoints that are verified on load, and atomic writes.

* :func:`save_checkpoint` / :func:`load_checkpoint` - ``.npz`` (``numpy.savez_compressed``) holding
  arrays, a JSON metadata string and a SHA-256 checksum of both (:func:`checksum`: each array's
  name, dtype, shape and bytes, then the metadata string). A file is written to a temporary name
  and renamed, so a run killed while writing keeps its previous checkpoint; with ``previous``, the
  checkpoint it replaces is kept under that name (the last two checkpoints, each replaced by a
  rename, so at every moment both names hold complete files).
* :func:`load_checkpoint` checks the checksum: a truncated, corrupt or altered file raises
  :class:`CorruptCheckpointError`, one line that names the file (never a ``BadZipFile`` or
  ``EOFError`` traceback). A checkpoint written before checksums were kept (no checksum member)
  loads unverified.
* :func:`atomic_write_bytes` - write a whole file under a temporary name, then rename it.

The VTK files a run writes are :mod:`partflow.vtk_files`.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile
import zlib
from pathlib import Path

import numpy as np

from partflow.errors import InvalidArgumentError

_META_KEY = "__meta_json__"
_CHECKSUM_KEY = "__sha256__"


class CorruptCheckpointError(InvalidArgumentError):
    """A checkpoint file that cannot be read back whole: truncated, not a zip file, damaged, or
    holding data that do not match its checksum. ``path`` is the file."""

    def __init__(self, message: str, *, path: Path) -> None:
        super().__init__(message)
        self.path = path


def checksum(arrays: dict[str, np.ndarray], meta_json: str) -> str:
    """SHA-256 (hex) of the arrays (sorted by name: name, dtype, shape, C-order bytes) and the metadata string."""
    digest = hashlib.sha256()
    for name in sorted(arrays):
        data = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}\0{data.dtype.str}\0{data.shape}\0".encode())
        digest.update(data.tobytes())
    digest.update(meta_json.encode())
    return digest.hexdigest()


def _temporary(target: Path) -> Path:
    handle, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}")
    os.close(handle)
    os.chmod(name, 0o644)
    return Path(name)


def _flush(stream) -> None:
    """Put an open file's bytes on the disk before it is renamed into place: a rename is atomic for a
    process killed meanwhile, but after a power loss only data that reached the disk survives."""
    stream.flush()
    os.fsync(stream.fileno())


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same directory and a rename: a
    reader (or a run killed meanwhile) sees the old file or the new one, never half of one."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = _temporary(target)
    try:
        with open(temporary, "wb") as stream:
            stream.write(data)
            _flush(stream)
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return target


def _keep_as(current: Path, previous: Path) -> None:
    """Give the complete file ``current`` the second name ``previous`` (a hard link, or a copy where
    the file system has none), replacing ``previous`` by a rename."""
    temporary = _temporary(previous)
    try:
        temporary.unlink()
        try:
            os.link(current, temporary)
        except OSError:
            temporary.write_bytes(current.read_bytes())
        os.replace(temporary, previous)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def save_checkpoint(path: str | Path, arrays: dict[str, np.ndarray], meta: dict[str, object],
                    previous: str | Path | None = None) -> Path:
    """Atomically write ``arrays`` and JSON-serialisable ``meta``, with their :func:`checksum`, to the
    ``.npz`` file ``path``; with ``previous``, the file ``path`` held is kept as ``previous`` first."""
    target = Path(path)
    if target.suffix != ".npz":
        raise InvalidArgumentError(f"checkpoint path {str(target)!r} must end in '.npz'")
    for reserved in (_META_KEY, _CHECKSUM_KEY):
        if reserved in arrays:
            raise InvalidArgumentError(f"array name {reserved!r} is reserved")
    target.parent.mkdir(parents=True, exist_ok=True)
    meta_json = json.dumps(meta)
    temporary = _temporary(target)
    try:
        with open(temporary, "wb") as stream:
            np.savez_compressed(stream, **arrays, **{_META_KEY: np.array(meta_json),
                                                     _CHECKSUM_KEY: np.array(checksum(arrays, meta_json))})
            _flush(stream)
        if previous is not None and target.is_file():
            _keep_as(target, Path(previous))
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return target


#: What reading a damaged ``.npz`` raises, besides :class:`OSError`: a file that is no zip (or cut
#: short), a member whose bytes fail its CRC or decompression, a cut ``.npy`` header, bad metadata text.
_READ_ERRORS = (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, ValueError, KeyError,
                UnicodeError)


def load_checkpoint(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """Read a checkpoint written by :func:`save_checkpoint`: ``(arrays, meta)``, its checksum verified.

    Raises :class:`InvalidArgumentError` when ``path`` is no file or holds no partflow metadata, and
    :class:`CorruptCheckpointError` (one line naming the file) when it cannot be read whole or its
    data do not match the checksum."""
    source = Path(path)
    if not source.is_file():
        raise InvalidArgumentError(f"checkpoint {str(source)!r} does not exist")
    try:
        with np.load(source, allow_pickle=False) as data:
            if _META_KEY not in data.files:
                raise InvalidArgumentError(f"{str(source)!r} is not a partflow checkpoint (no metadata)")
            arrays = {key: data[key] for key in data.files if key not in (_META_KEY, _CHECKSUM_KEY)}
            meta_json = str(data[_META_KEY])
            stored = str(data[_CHECKSUM_KEY]) if _CHECKSUM_KEY in data.files else None
        meta = json.loads(meta_json)
    except InvalidArgumentError:
        raise
    except _READ_ERRORS as error:
        reason = str(error).splitlines()[0] if str(error) else "cut short"
        raise CorruptCheckpointError(f"checkpoint {str(source)!r} is truncated or corrupt "
                                     f"({type(error).__name__}: {reason})", path=source) from None
    if stored is not None and checksum(arrays, meta_json) != stored:
        raise CorruptCheckpointError(f"checkpoint {str(source)!r} is corrupt: its data do not match the SHA-256 "
                                     "checksum stored with them", path=source)
    if not isinstance(meta, dict):
        raise InvalidArgumentError(f"{str(source)!r} is not a partflow checkpoint (metadata is no mapping)")
    return arrays, meta

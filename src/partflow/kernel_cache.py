"""Guard against stale numba caches of partflow's kernels.

Numba's on-disk cache (``@njit(cache=True)``) keys a compiled function on the modification time and
size of its *own* source file. A kernel that inlines or calls a kernel of another file (the operator
kernels call :func:`partflow.operators.impl.neighbour_kernels.gather_neighbours`, for instance) is
not recompiled when only that other file changes: it keeps running the old callee. After a
``git checkout`` of another revision or an edit of one ``impl/`` file this silently gives wrong
results, or a confusing error far from the edit.

:func:`discard_stale_kernel_caches` runs when :mod:`partflow` is imported: it hashes the sources of
all ``impl/`` packages together and, where the hash differs from the one recorded beside a cache,
deletes that ``__pycache__``'s numba files (``*.nbi``, ``*.nbc``), so every kernel compiles afresh
once. A cache directory named by ``NUMBA_CACHE_DIR`` is treated the same way (numba keeps the files
of a source directory ``D`` in ``$NUMBA_CACHE_DIR/<name of D>_<sha1 of D>``). Numba's user-wide
cache, used when the package directory is read-only (a wheel installed for all users, whose files
all change together on an upgrade), is left alone.

One gap remains: a process that imported partflow before an edit keeps the old kernels in memory,
and a kernel it compiles for the first time after a newer process recorded the new digest is saved
under the new digest. Do not edit ``impl/`` sources while a long run compiles new signatures.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

STAMP_NAME = "partflow-kernels.sha256"
NUMBA_SUFFIXES = (".nbi", ".nbc")


def files_digest(root: Path, paths: Iterable[Path]) -> str:
    """SHA-256 (hex) over the paths relative to ``root`` and the contents of ``paths``, in their order."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def kernel_source_digest(root: Path) -> str:
    """:func:`files_digest` of every ``impl/*.py`` file under ``root``."""
    return files_digest(root, sorted(root.glob("**/impl/*.py")))


def _cache_directories(impl: Path) -> list[Path]:
    """Where numba caches the kernels of the source directory ``impl``: its ``__pycache__`` and, with
    ``NUMBA_CACHE_DIR`` set, the directory numba derives from the source path there."""
    directories = [impl / "__pycache__"]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        source = str(impl.resolve())
        directories.append(Path(user) / f"{impl.name}_{hashlib.sha1(source.encode()).hexdigest()}")
    return directories


def discard_stale_kernel_caches(root: Path | None = None) -> list[Path]:
    """Delete the numba cache files of each ``impl/`` cache directory under ``root`` (default: the
    partflow package) whose recorded source digest is missing or differs; return the files deleted.

    Directories that cannot be written are skipped (numba does not cache there either)."""
    package = Path(__file__).parent if root is None else Path(root)
    current = kernel_source_digest(package)
    deleted: list[Path] = []
    for impl in sorted({path.parent for path in package.glob("**/impl/*.py")}):
        for cache in _cache_directories(impl):
            stamp = cache / STAMP_NAME
            try:
                if stamp.is_file() and stamp.read_text().strip() == current:
                    continue
                cache.mkdir(parents=True, exist_ok=True)
                stale = [path for path in cache.iterdir() if path.suffix in NUMBA_SUFFIXES]
                for path in stale:
                    path.unlink(missing_ok=True)
                deleted.extend(stale)
                partial = cache / f"{STAMP_NAME}.{os.getpid()}.tmp"
                partial.write_text(current + "\n")
                os.replace(partial, stamp)  # atomic: a concurrent import never reads half a digest
            except OSError:
                continue
    return deleted

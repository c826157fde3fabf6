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

Read-only installs (a wheel in a read-only site-packages, a container whose HOME cannot be written):
numba refuses to decorate a ``cache=True`` kernel for which none of its cache places can be written
(``RuntimeError: cannot cache function ...: no locator available``), so importing partflow would
crash. :func:`ensure_kernel_cache` runs first when :mod:`partflow` is imported: where numba's own
places fail it points ``NUMBA_CACHE_DIR`` at a private folder in the temporary directory, and where
that fails too the kernels compile without a cache; either way one line on stderr says so.

One gap remains: a process that imported partflow before an edit keeps the old kernels in memory,
and a kernel it compiles for the first time after a newer process recorded the new digest is saved
under the new digest. Do not edit ``impl/`` sources while a long run compiles new signatures.
"""

from __future__ import annotations

import hashlib
import os
import stat
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path

STAMP_NAME = "partflow-kernels.sha256"
NUMBA_SUFFIXES = (".nbi", ".nbc")
FALLBACK_PREFIX = "partflow-numba-cache"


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


def _subfolder(impl: Path) -> str:
    """The folder numba gives the kernels of the source directory ``impl`` under a cache root."""
    return f"{impl.name}_{hashlib.sha1(str(impl.resolve()).encode()).hexdigest()}"


def _cache_directories(impl: Path) -> list[Path]:
    """Where numba caches the kernels of the source directory ``impl``: its ``__pycache__`` and, with
    ``NUMBA_CACHE_DIR`` set, the directory numba derives from the source path there."""
    directories = [impl / "__pycache__"]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        directories.append(Path(user) / _subfolder(impl))
    return directories


def user_wide_cache_root() -> Path:
    """Numba's user-wide cache root on POSIX: ``$XDG_CACHE_HOME/numba``, else ``~/.cache/numba``."""
    return Path(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")) / "numba"


def numba_cache_places(impl: Path) -> list[Path]:
    """The folders numba tries for the kernels of ``impl``, in its order (``numba.core.caching``'s
    locators): under ``NUMBA_CACHE_DIR`` when set, ``impl/__pycache__``, then the user-wide cache."""
    user = os.environ.get("NUMBA_CACHE_DIR")
    return ([Path(user) / _subfolder(impl)] if user else []) + [impl / "__pycache__",
                                                                user_wide_cache_root() / _subfolder(impl)]


def writable_directory(directory: Path) -> bool:
    """Whether ``directory`` exists or can be made, and takes a new file (numba's own test of a cache place)."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=directory).close()
    except OSError:
        return False
    return True


def _user_id() -> int:
    """This process's user id (0 where the system has none, as on Windows)."""
    return os.getuid() if hasattr(os, "getuid") else 0


def _private_directory(directory: Path) -> bool:
    """Whether ``directory`` (made with mode 0700 if missing) is a real folder of this user that no one
    else can write: numba's cache files are pickles, which another user must not be able to plant."""
    try:
        directory.mkdir(mode=0o700, exist_ok=True)
        info = directory.lstat()
    except OSError:
        return False
    return (stat.S_ISDIR(info.st_mode) and info.st_uid == _user_id() and not info.st_mode & 0o022
            and writable_directory(directory))


def _compile_without_cache() -> None:
    """Let ``cache=True`` kernels that numba finds no cache place for compile in memory (numba's
    ``NullCache``, which a dispatcher holds until caching is enabled) instead of failing to decorate."""
    from numba.core.dispatcher import Dispatcher

    enable = Dispatcher.enable_caching
    if getattr(enable, "tolerates_no_cache", False):
        return

    def enable_caching_where_possible(self: Dispatcher) -> None:
        try:
            enable(self)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            pass

    enable_caching_where_possible.tolerates_no_cache = True  # type: ignore[attr-defined]
    Dispatcher.enable_caching = enable_caching_where_possible  # type: ignore[method-assign]


def ensure_kernel_cache(root: Path | None = None, fallback_root: Path | None = None) -> Path | None:
    """Make sure numba can decorate the ``cache=True`` kernels of every ``impl/`` package under ``root``
    (default: the partflow package); return the cache folder chosen here, or None.

    Where numba can write one of its own places (:func:`numba_cache_places`) for every ``impl/``
    package nothing changes (None). Else ``NUMBA_CACHE_DIR`` (the environment, so child processes
    share it, and numba's loaded configuration) points at ``fallback_root/partflow-numba-cache-UID``
    (default: the temporary directory), a folder of this user only, which is returned; where that
    cannot be had either, kernels compile without a cache (None). Both cases print one line on stderr.
    """
    package = Path(__file__).parent if root is None else Path(root)
    impls = sorted({path.parent for path in package.glob("**/impl/*.py")})
    if all(any(writable_directory(place) for place in numba_cache_places(impl)) for impl in impls):
        return None
    user = os.environ.get("NUMBA_CACHE_DIR")
    tried = ", ".join([str(package), *([f"NUMBA_CACHE_DIR={user}"] if user else []), str(user_wide_cache_root())])
    fallback = Path(tempfile.gettempdir() if fallback_root is None else fallback_root)
    fallback = fallback / f"{FALLBACK_PREFIX}-{_user_id()}"
    if _private_directory(fallback):
        os.environ["NUMBA_CACHE_DIR"] = str(fallback)
        numba_config = sys.modules.get("numba.core.config")
        if numba_config is not None:
            numba_config.CACHE_DIR = str(fallback)  # type: ignore[attr-defined]
        print(f"partflow: note: numba cannot write its kernel cache ({tried}); caching kernels in {fallback}",
              file=sys.stderr)
        return fallback
    _compile_without_cache()
    print(f"partflow: note: numba cannot write its kernel cache ({tried}, {fallback}); kernels compile "
          "afresh in every process", file=sys.stderr)
    return None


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

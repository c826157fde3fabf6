"""Which code computed a result: partflow's version, the git revision of its sources and a digest of
the solver sources.

MPPM checkpoints record it for every stretch of steps (:mod:`partflow.mppm.controller`), so a report
that reloads a long run can say which revision computed it, even when the run is older than the
report.
"""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path

from partflow.kernel_cache import files_digest

PACKAGE = Path(__file__).resolve().parent
#: The sub-packages whose sources decide an MPPM result bit for bit.
MPPM_SOURCES = ("mppm", "operators")


def git_revision(directory: Path, exclude: tuple[str, ...] = ()) -> str:
    """Short git revision of the checkout holding ``directory``, with "+local changes" when files
    under ``directory`` (less the ``exclude`` paths) differ from it; "unknown" outside git, or when
    git tracks no file under ``directory`` (an install into an ignored or unrelated tree)."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "--no-optional-locks", *args], cwd=directory, capture_output=True, text=True,
                              check=True, timeout=30).stdout.strip()

    try:
        if not git("ls-files", "--", "."):
            return "unknown"
        rev = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", ".",
                    *(f":(exclude){path}" for path in exclude))
        return rev + ("+local changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError, subprocess.TimeoutExpired):
        return "unknown"


def source_digest(packages: tuple[str, ...] = MPPM_SOURCES) -> str:
    """First 12 hex digits of :func:`~partflow.kernel_cache.files_digest` over the ``*.py`` files of
    partflow's ``packages``."""
    paths = [path for package in packages for path in sorted((PACKAGE / package).rglob("*.py"))]
    return files_digest(PACKAGE, paths)[:12]


@functools.cache
def _code() -> dict[str, str]:
    """The fixed part of :func:`code_provenance`."""
    import llvmlite
    import numba
    import numpy
    import scipy

    from partflow import __version__

    libraries = ", ".join(f"{module.__name__} {module.__version__}" for module in (numba, llvmlite, numpy, scipy))
    return {"partflow": __version__, "revision": git_revision(PACKAGE), "solver": source_digest(),
            "libraries": libraries}


def code_provenance() -> dict[str, str | int]:
    """``{"partflow": version, "revision": git revision of the package sources, "solver": digest of
    the MPPM sources, "libraries": numba, llvmlite, numpy and scipy versions, "threads": numba's
    thread count now}`` of this process (all but the thread count computed once, at the first call:
    the first step of a run). The thread count does not change a result (the kernels are bit for bit
    the same on any count) but it does change the run's speed."""
    import numba

    return {**_code(), "threads": int(numba.get_num_threads())}

"""The package's numba kernels: which are in numba's cache, and a visible first compile.

A ``cache=True`` kernel compiles at its first call with new argument types, or loads from numba's
on-disk cache. A first run (or the first after an edit of an ``impl/`` source, which discards every
kernel cache: :mod:`partflow.kernel_cache`) spends tens of seconds compiling before its first step.
:func:`compile_visibly` wraps a command: when a kernel package the command uses has nothing in the
cache, the first compile prints ``compiling kernels (first run only, about N s)`` on stderr, N the JIT
time measured at the last such compile (recorded beside the cache), else :data:`ESTIMATE_SECONDS`.

Kernel groups (:data:`GROUPS`) name the ``impl`` packages a kind of run calls: ``mppm`` (the
operators and the MPPM step) and ``cpm``; ``fv`` holds the finite-volume references' kernels and
``transport`` the prescribed-velocity particle paths.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import pkgutil
import sys
from collections.abc import Iterator
from pathlib import Path

from numba.core import event
from numba.core.dispatcher import Dispatcher
from tqdm import tqdm

from partflow.timing import compile_seconds

GROUPS: dict[str, tuple[str, ...]] = {
    "mppm": ("partflow.operators.impl", "partflow.mppm.impl"),
    "cpm": ("partflow.cpm.impl",),
    "fv": ("partflow.fv.impl",),
    "transport": ("partflow.transport.impl",),
}
#: JIT seconds of a group's first compile where none was measured on this machine yet, measured on
#: the 2-core development machine with another job running: a cold ``partflow run cavity --mesh 8``
#: 61.9 s; a cold ``partflow warmup`` mppm 71.8 s, cpm 8.2 s, fv 0.8 s, transport 2.5 s.
ESTIMATE_SECONDS = {"mppm": 60.0, "cpm": 10.0, "fv": 1.0, "transport": 2.5}
RECORD_NAME = "partflow-compile-seconds.json"


def package_kernels(package: str) -> list[Dispatcher]:
    """The numba kernels defined in the modules of the ``impl`` package ``package``, in module order;
    kernels that are only ever inlined into others (``inline="always"``) are left out."""
    imported = importlib.import_module(package)
    kernels = []
    for info in sorted(pkgutil.iter_modules(imported.__path__), key=lambda info: info.name):
        module = importlib.import_module(f"{package}.{info.name}")
        kernels += [value for value in vars(module).values() if isinstance(value, Dispatcher)
                    and value.py_func.__module__ == module.__name__
                    and value.targetoptions.get("inline", "never") != "always"]
    return kernels


def group_kernels(group: str) -> list[Dispatcher]:
    """The kernels of every package of the group ``group`` (:data:`GROUPS`)."""
    return [kernel for package in GROUPS[group] for kernel in package_kernels(package)]


def is_cached(kernel: Dispatcher) -> bool:
    """Whether numba's cache holds a compiled version of ``kernel`` for its current source."""
    cache_file = getattr(kernel._cache, "_cache_file", None)
    if cache_file is None:  # numba's NullCache: caching is off (partflow.kernel_cache)
        return False
    try:
        return bool(cache_file._load_index())
    except Exception:  # noqa: BLE001 - an unreadable index is a missing one: numba recompiles
        return False


def cold_packages(group: str) -> list[str]:
    """The packages of ``group`` none of whose kernels is in the cache (their first call compiles)."""
    return [package for package in GROUPS[group] if not any(is_cached(k) for k in package_kernels(package))]


def _record_path(group: str) -> Path | None:
    """The compile-time record beside the cache of the group's first kernel (None without a cache)."""
    cache_path = getattr(group_kernels(group)[0]._cache, "_cache_path", None)
    return None if cache_path is None else Path(cache_path) / RECORD_NAME


def recorded_seconds(group: str) -> float | None:
    """The JIT seconds of the group's last measured compile, or None."""
    path = _record_path(group)
    try:
        value = json.loads(path.read_text(encoding="utf-8"))[group] if path is not None else None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return float(value) if isinstance(value, int | float) and value > 0 else None


def record_seconds(group: str, seconds: float) -> None:
    """Record ``seconds`` as the group's compile time (silently skipped where it cannot be written)."""
    path = _record_path(group)
    if path is None:
        return
    try:
        saved = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
        saved = saved if isinstance(saved, dict) else {}
        saved[group] = round(seconds, 3)  # a warm process compiles a small kernel in hundredths of a second
        path.write_text(json.dumps(saved) + "\n", encoding="utf-8")
    except (OSError, ValueError):
        return


def compile_notice(group: str) -> str:
    """``compiling kernels (first run only, about N s)``, N measured (if recorded) or estimated."""
    seconds = recorded_seconds(group)
    about = (f"about {seconds:.0f} s, as last measured" if seconds is not None
             else f"about {ESTIMATE_SECONDS[group]:.0f} s, estimated")
    if _record_path(group) is None:
        return f"compiling kernels (no kernel cache: every run, {about})"
    return f"compiling kernels (first run only, {about})"


class _FirstCompile(event.Listener):
    """Prints a notice when numba starts its first compile inside the block."""

    def __init__(self, notice: str) -> None:
        self.notice = notice
        self.fired = False

    def on_start(self, event_: event.Event) -> None:
        if not self.fired:
            self.fired = True
            with tqdm.external_write_mode(file=sys.stderr):  # on a line of its own above a progress bar
                print(self.notice, file=sys.stderr, flush=True)

    def on_end(self, event_: event.Event) -> None:
        pass


@contextlib.contextmanager
def compile_visibly(group: str) -> Iterator[None]:
    """``with compile_visibly("mppm"): run()``: where a package of ``group`` has nothing in the cache,
    announce the first compile (:func:`compile_notice`) on stderr and record the block's JIT seconds
    as the group's measured compile time. Nothing is printed when the kernels are cached, nor before
    any kernel runs (a command that stops at a bad argument says nothing about compiling)."""
    if not cold_packages(group):
        yield
        return
    listener = _FirstCompile(compile_notice(group))
    with event.install_listener("numba:compile", listener), compile_seconds() as jit:
        yield
    if listener.fired:
        record_seconds(group, jit.seconds)

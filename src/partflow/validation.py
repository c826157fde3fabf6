"""Argument checks shared by the public entry points.

Each helper raises :class:`partflow.errors.InvalidArgumentError` with a message naming the
argument, its value and the allowed range, so no NumPy traceback or silent NaN reaches a user.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from partflow.errors import InvalidArgumentError


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_integer(name: str, value: object, *, minimum: int | None = None,
                  maximum: int | None = None) -> int:
    """Return ``value`` as an ``int`` after checking ``minimum <= value <= maximum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidArgumentError(f"{name} must be an integer, got {_short(value)}")
    ivalue = int(value)
    if (minimum is not None and ivalue < minimum) or (maximum is not None and ivalue > maximum):
        low = "-inf" if minimum is None else str(minimum)
        high = "inf" if maximum is None else str(maximum)
        raise InvalidArgumentError(f"{name} = {ivalue} is outside the allowed range [{low}, {high}]")
    return ivalue


def check_real(name: str, value: object, *, low: float | None = None, high: float | None = None,
               low_open: bool = False, high_open: bool = False) -> float:
    """Return ``value`` as a finite ``float`` inside the interval given by ``low`` and ``high``.

    ``low_open``/``high_open`` make the corresponding end of the interval exclusive.
    """
    if isinstance(value, bool | str | bytes):
        raise InvalidArgumentError(f"{name} must be a real number, got {_short(value)}")
    try:
        fvalue = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"{name} must be a real number, got {_short(value)}") from None
    if not math.isfinite(fvalue):
        raise InvalidArgumentError(f"{name} must be finite, got {fvalue}")
    bad_low = low is not None and (fvalue <= low if low_open else fvalue < low)
    bad_high = high is not None and (fvalue >= high if high_open else fvalue > high)
    if bad_low or bad_high:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise InvalidArgumentError(f"{name} = {fvalue:g} is outside the allowed range {left}{lo}, {hi}{right}")
    return fvalue


def check_choice(name: str, value: object, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidArgumentError(f"{name} = {_short(value)} is not one of {', '.join(map(repr, choices))}")
    return str(value)


def check_finite_array(name: str, value: object, *, ndim: int | None = None,
                       shape: tuple[int | None, ...] | None = None,
                       dtype: type = np.float64) -> np.ndarray:
    """Return ``value`` as a C-contiguous array of ``dtype`` after checking shape and finiteness.

    ``shape`` entries that are ``None`` match any length.
    """
    if isinstance(value, str | bytes) or np.iscomplexobj(value):
        raise InvalidArgumentError(f"{name} must be an array of real numbers, got {_short(value)}")
    try:
        array = np.ascontiguousarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"{name} must be an array of real numbers, got {_short(value)}") from None
    if ndim is not None and array.ndim != ndim:
        raise InvalidArgumentError(f"{name} must have {ndim} dimension(s), got shape {array.shape}")
    if shape is not None:
        if array.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, array.shape, strict=True)):
            wanted = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
            raise InvalidArgumentError(f"{name} has shape {array.shape}, expected {wanted}")
    if array.size and not np.all(np.isfinite(array)):
        bad = np.flatnonzero(~np.isfinite(array.ravel()))
        raise InvalidArgumentError(
            f"{name} must be finite: {bad.size} non-finite entr{'y' if bad.size == 1 else 'ies'}, "
            f"first at flat index {int(bad[0])} (value {array.ravel()[bad[0]]})")
    return array


def check_output_directory(name: str, value: object) -> Path:
    """Return ``value`` as a directory path that exists or can be made, and that is writable: not a
    file, not under a file, not in a read-only place (checked before any computing)."""
    if not isinstance(value, str | os.PathLike):
        raise InvalidArgumentError(f"{name} must be a directory path, got {_short(value)}")
    path = Path(value)
    if path.exists() and not path.is_dir():
        raise InvalidArgumentError(f"{name} {str(path)!r} is a file, not a directory")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InvalidArgumentError(f"{name} {str(path)!r} lies under the file {str(existing)!r}")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InvalidArgumentError(f"{name} {str(path)!r}: {str(existing.resolve())!r} is not writable")
    return path


#: Fraction of the available memory (:func:`available_memory`) that one allocation estimated by
#: :func:`check_memory` may take; the rest is left to the arrays around it and to other processes.
MEMORY_FRACTION = 0.5


def available_memory() -> int:
    """Bytes of memory available to a new allocation: ``MemAvailable`` of ``/proc/meminfo`` (free plus
    reclaimable page cache) where the system has it, else the free physical pages of ``os.sysconf``
    (``SC_AVPHYS_PAGES * SC_PAGE_SIZE``), else the physical memory (``SC_PHYS_PAGES``)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as info:
            for line in info:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    for pages in ("SC_AVPHYS_PAGES", "SC_PHYS_PAGES"):
        try:
            return int(os.sysconf(pages)) * int(os.sysconf("SC_PAGE_SIZE"))
        except (AttributeError, OSError, ValueError):
            continue
    return 2**63 - 1  # unknown: no limit


def _bytes(count: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= size:
            return f"{count / size:.3g} {unit}"
    return f"{count:.0f} B"


def check_memory(name: str, value: object, needed_bytes: float, what: str) -> None:
    """Refuse, before anything is allocated, an argument ``name = value`` whose run is estimated to need
    ``needed_bytes`` for ``what`` (e.g. "4.1e9 operator entries"), more than :data:`MEMORY_FRACTION` of
    :func:`available_memory`; the one-line message names the argument, its value, the estimate and the
    limit."""
    limit = MEMORY_FRACTION * available_memory()
    if not needed_bytes <= limit:  # also refuses a NaN estimate
        raise InvalidArgumentError(
            f"{name} = {_short(value) if not isinstance(value, float) else f'{value:g}'} needs about "
            f"{_bytes(needed_bytes)} for {what}; the limit is {_bytes(limit)} ({MEMORY_FRACTION:g} of the "
            "available memory)")


def check_inside(name: str, values: np.ndarray, low: float, high: float, where: str) -> None:
    """Refuse entries of ``values`` (a checked finite array) outside ``[low, high]`` (``where`` names the
    interval, e.g. "the domain [x_left, x_right]"), naming the first one."""
    outside = np.flatnonzero((values < low) | (values > high))
    if outside.size:
        first = int(outside[0])
        raise InvalidArgumentError(
            f"{name}[{first}] = {values[first]:g} lies outside {where} = [{low:g}, {high:g}]"
            + (f" ({outside.size} entries do)" if outside.size > 1 else ""))

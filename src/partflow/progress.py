"""Progress of the long 1-D runs (CPM and the FV baselines) for whoever shows it.

The solvers call :func:`report` with their time as they go (the system CPM after every step, the FV
schemes after every step, the scalar CPM after each call of its kernel); a caller that wants to show it
wraps the run in :func:`reporting` with a function of that time (``partflow run`` draws a bar on a
terminal). Without one, :func:`report` does nothing, so the solvers carry no display code and no
argument for it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar

_REPORTER: ContextVar[Callable[[float], None] | None] = ContextVar("partflow_progress", default=None)


def report(time: float) -> None:
    """Tell the reporter of the enclosing :func:`reporting` (if any) that the run reached ``time``."""
    reporter = _REPORTER.get()
    if reporter is not None:
        reporter(time)


@contextmanager
def reporting(callback: Callable[[float], None]) -> Iterator[None]:
    """Within the block, every :func:`report` calls ``callback(time)``."""
    token = _REPORTER.set(callback)
    try:
        yield
    finally:
        _REPORTER.reset(token)

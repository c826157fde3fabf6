"""Thread settings of a ``partflow`` command: numba's thread count and how idle OpenMP workers wait.

Why they matter: on a machine shared with other work, numba's OpenMP workers under libgomp's own
wait policy (spin for a while after each parallel loop, then sleep) burn the cores the other jobs
need and are descheduled in turn, so a parallel loop waits for a worker that is not running, and even
sleeping (passive) workers add a wake-up to every parallel loop. ``benchmarks/threading_table.py``
measures each configuration idle and beside two busy processes (``reports/threading.md``); the
defaults are the configuration whose worst case was best there: one thread, passive wait. A large run
on an idle machine gains from more threads (``--threads N``; the full MPPM steps in
``reports/benchmarks.md``).

Where each setting comes from, first match wins:

* thread count: ``--threads N``, then :data:`THREADS_VARIABLE` (``PARTFLOW_THREADS``), then numba's
  own ``NUMBA_NUM_THREADS``, then :func:`default_threads` (one); a count given to
  partflow must lie between 1 and the usable cores (:func:`usable_cores`);
* wait policy: ``--wait-policy``, then ``OMP_WAIT_POLICY``, then :data:`DEFAULT_WAIT_POLICY`
  (passive: idle workers sleep at once);
* numba's threading layer: ``NUMBA_THREADING_LAYER`` as numba reads it (partflow sets none; without
  TBB numba picks ``omp``, the layer the wait policy applies to; ``workqueue`` workers always sleep).

Order matters: numba fixes its pool size from ``NUMBA_NUM_THREADS`` when it is imported and picks its
threading layer at the first parallel launch, and libgomp reads ``OMP_WAIT_POLICY`` once, when numba's
``omp`` layer loads it. :func:`apply` therefore writes the settings into the environment (where
child processes inherit them too), and :func:`partflow.cli.main` calls it before it imports any
module that imports numba. In a process that has imported numba already (``main`` called from
Python), :func:`apply` sets the count with ``numba.set_num_threads``, up to the size of numba's pool.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, MutableMapping, Sequence
from dataclasses import dataclass

from partflow.errors import InvalidArgumentError

THREADS_VARIABLE = "PARTFLOW_THREADS"
#: The values of ``--wait-policy`` and the ``OMP_WAIT_POLICY`` each one sets (None: left unset, so
#: libgomp's built-in default applies).
WAIT_POLICIES: dict[str, str | None] = {"passive": "PASSIVE", "active": "ACTIVE", "libgomp": None}
DEFAULT_WAIT_POLICY = "passive"
#: The global options this module reads from the command line (before the sub-command).
OPTIONS = ("--threads", "--wait-policy")


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


#: The thread count where none is given: the count whose worst case on a machine shared with other
#: work was the best measured (``benchmarks/threading_table.py``, ``reports/threading.md``).
DEFAULT_THREADS = 1


def default_threads(cores: int) -> int:
    """:data:`DEFAULT_THREADS`, at most the ``cores`` this process may use."""
    return min(DEFAULT_THREADS, max(cores, 1))


@dataclass(frozen=True)
class ThreadSettings:
    """A command's thread count and OpenMP wait policy (a key of :data:`WAIT_POLICIES`), each with where
    it came from (an option, an environment variable, or "default")."""

    threads: int
    threads_from: str
    wait_policy: str
    wait_policy_from: str

    def describe(self) -> str:
        """``2 threads (default), wait policy passive (default)``."""
        return (f"{self.threads} thread{'s' if self.threads != 1 else ''} ({self.threads_from}), "
                f"wait policy {self.wait_policy} ({self.wait_policy_from})")


def parse_threads(source: str, text: str, cores: int) -> int:
    """The thread count ``text`` given by ``source`` (``--threads`` or ``PARTFLOW_THREADS=``), which must
    be a whole number from 1 to ``cores``; else an :class:`InvalidArgumentError` naming both."""
    allowed = f"give a whole number from 1 to {cores}, the usable cores of this machine"
    try:
        threads = int(text.strip())
    except ValueError:
        raise InvalidArgumentError(f"{source}{text}: not a whole number; {allowed}") from None
    if threads < 1:
        raise InvalidArgumentError(f"{source}{text}: fewer than 1 thread; {allowed}")
    if threads > cores:
        raise InvalidArgumentError(f"{source}{text}: more threads than the {cores} usable cores; {allowed}")
    return threads


def global_options(argv: Sequence[str]) -> dict[str, str]:
    """The values of :data:`OPTIONS` given before the sub-command in ``argv`` (``--threads 2`` or
    ``--threads=2``); an option without its value is left to the argument parser to report."""
    found: dict[str, str] = {}
    tokens = list(argv)
    index = 0
    while index < len(tokens):
        token = tokens[index]
        name, equals, value = token.partition("=")
        if name in OPTIONS and equals:
            found[name] = value
        elif token in OPTIONS and index + 1 < len(tokens):
            found[token] = tokens[index + 1]
            index += 1
        elif token == "--" or not token.startswith("-"):
            break  # the sub-command: what follows is its own
        index += 1
    return found


def resolve(options: Mapping[str, str], environ: Mapping[str, str], cores: int | None = None) -> ThreadSettings:
    """The :class:`ThreadSettings` from the command line's :func:`global_options` and the environment
    (precedence in the module docstring); ``cores`` defaults to :func:`usable_cores`."""
    cores = usable_cores() if cores is None else cores
    if "--threads" in options:
        threads, threads_from = parse_threads("--threads ", options["--threads"], cores), "--threads"
    elif environ.get(THREADS_VARIABLE, "").strip():
        text = environ[THREADS_VARIABLE]
        threads, threads_from = parse_threads(f"{THREADS_VARIABLE}=", text, cores), THREADS_VARIABLE
    elif environ.get("NUMBA_NUM_THREADS", "").strip():
        # numba's own variable obeys the same range as ours: oversubscribing the cores is what the
        # default avoids, and a run must not quietly take more threads than --threads would allow
        text = environ["NUMBA_NUM_THREADS"]
        threads, threads_from = parse_threads("NUMBA_NUM_THREADS=", text, cores), "NUMBA_NUM_THREADS"
    else:
        threads, threads_from = default_threads(cores), "default"
    if "--wait-policy" in options:
        policy = options["--wait-policy"]
        if policy not in WAIT_POLICIES:
            raise InvalidArgumentError(f"--wait-policy {policy}: not one of {', '.join(WAIT_POLICIES)}")
        wait_policy, wait_from = policy, "--wait-policy"
    elif environ.get("OMP_WAIT_POLICY", "").strip():
        wait_policy, wait_from = environ["OMP_WAIT_POLICY"].strip().lower(), "OMP_WAIT_POLICY"
    else:
        wait_policy, wait_from = DEFAULT_WAIT_POLICY, "default"
    return ThreadSettings(threads, threads_from, wait_policy, wait_from)


def apply(settings: ThreadSettings, environ: MutableMapping[str, str] | None = None) -> None:
    """Put ``settings`` into effect for this process and its children: ``NUMBA_NUM_THREADS`` and
    ``OMP_WAIT_POLICY`` in ``environ`` (default: ``os.environ``) while numba is not imported yet;
    once it is, the count through ``numba.set_num_threads``, which cannot exceed numba's pool (an
    :class:`InvalidArgumentError` names both). An ``OMP_WAIT_POLICY`` from the environment is kept as
    the user wrote it (libgomp reads it)."""
    environ = os.environ if environ is None else environ
    if settings.wait_policy_from != "OMP_WAIT_POLICY":
        value = WAIT_POLICIES[settings.wait_policy]
        if value is None:
            environ.pop("OMP_WAIT_POLICY", None)
        else:
            environ["OMP_WAIT_POLICY"] = value
    if "numba" not in sys.modules:
        environ["NUMBA_NUM_THREADS"] = str(settings.threads)
        return
    import numba

    pool = int(numba.config.NUMBA_NUM_THREADS)
    if settings.threads > pool:
        raise InvalidArgumentError(f"{settings.threads_from} {settings.threads}: numba was started in this process "
                                   f"with {pool} thread(s) (NUMBA_NUM_THREADS); run partflow as a new process")
    numba.set_num_threads(settings.threads)

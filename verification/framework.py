"""The verification harness: study registry, checks, report sections and the index.

A study is a function ``study(ctx: StudyContext) -> StudyResult`` registered with
:func:`register`. It computes its tables with partflow's public API only, saves PNGs under
``ctx.figure_dir``, and returns Markdown plus a list of :class:`Check` (observed value,
expected band, PASS/FAIL, and the reason for the band; or an observation with the reason it
cannot be a check). The runner (``partflow.verification.runner``) groups sections by report file, writes
``reports/<report>.md`` and ``reports/index.md``, and exits non-zero when any check or target
fails, or when a study returns no check at all.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import TypeVar

import pandas as pd

from partflow.reference_tables import REFERENCE_PACKAGE, read_reference  # noqa: F401 (the studies' reader)

T = TypeVar("T")


class Kind(StrEnum):
    """What a :class:`Check` entry is, and whether it can fail ``partflow verify``."""

    #: Behaviour the theory or the seed demands; outside its band it fails the exit code.
    CHECK = "check"
    #: An issue's accuracy target, at the size the issue states it for; NOT MET fails the exit code too.
    TARGET = "target"
    #: A figure that cannot be a check (``why`` says why: a timing on a shared machine, a size at
    #: which no band can be derived, ...); printed, never failing.
    OBSERVATION = "observation"


@dataclass
class Check:
    """One verdict entry: ``observed`` must lie in ``[low, high]``; ``why`` justifies the band.

    A ``Kind.CHECK`` states behaviour the theory or the seed demands and a ``Kind.TARGET`` an issue's
    target: either fails ``partflow verify`` (non-zero exit) when ``observed`` is outside the band or
    not a number. A ``Kind.OBSERVATION`` is printed with its figure and the reason it is not a check
    (its band, if any, is shown for reference only) and never changes the exit code.
    """

    study: str
    name: str
    observed: float
    low: float
    high: float
    why: str
    kind: Kind = Kind.CHECK

    def __post_init__(self) -> None:
        self.kind = Kind(self.kind)
        self.observed = float(self.observed)
        if not self.why.strip():
            raise ValueError(f"check {self.name!r} of study {self.study!r} gives no reason for its band")
        if self.low > self.high:  # a NaN end (an undefined band) is no error: such a check fails
            raise ValueError(f"check {self.name!r} of study {self.study!r}: band [{self.low}, {self.high}] is empty")

    @property
    def passed(self) -> bool:
        """Inside the band (a NaN value never is, nor is any value in a band with a NaN end)."""
        return bool(self.low <= self.observed <= self.high)

    @property
    def counts(self) -> bool:
        """Whether this entry can fail the exit code (checks and targets, not observations)."""
        return self.kind is not Kind.OBSERVATION

    def mark(self) -> str:
        """PASS / FAIL, target MET / NOT MET, or observation."""
        if self.kind is Kind.OBSERVATION:
            return "observation"
        if self.kind is Kind.TARGET:
            return "target MET" if self.passed else "target NOT MET"
        return "PASS" if self.passed else "FAIL"

    def band(self) -> str:
        if self.kind is Kind.OBSERVATION and math.isinf(self.low) and math.isinf(self.high):
            return "-"
        lo = "-inf" if self.low == float("-inf") else f"{self.low:g}"
        hi = "inf" if self.high == float("inf") else f"{self.high:g}"
        return f"[{lo}, {hi}]"


#: Appended to a target's reason when it is printed at quick size, where it is only an observation.
QUICK_NOTE = ("; the target is stated for the full-size meshes, so at quick size this is an observation "
              "(run --full to judge it)")


def target_kind(full: bool) -> Kind:
    """An issue target stated for the full-size runs: a target there, an observation at quick size."""
    return Kind.TARGET if full else Kind.OBSERVATION


def observation(study: str, name: str, observed: float, why: str) -> Check:
    """A figure printed beside the checks that cannot be one; ``why`` gives the reason."""
    return Check(study, name, observed, -math.inf, math.inf, why, Kind.OBSERVATION)


@dataclass
class StudyResult:
    """What a study hands back to the runner."""

    name: str
    report: str
    title: str
    markdown: str
    checks: list[Check] = field(default_factory=list)
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    parameters: dict[str, object] = field(default_factory=dict)


@dataclass
class StudyContext:
    """Where a study writes and at which size it runs."""

    out_dir: Path
    full: bool
    progress: Callable[[Iterable[T], str], Iterator[T]] | None = None

    @property
    def figure_dir(self) -> Path:
        path = self.out_dir / "figures"
        path.mkdir(parents=True, exist_ok=True)
        return path

    @property
    def table_dir(self) -> Path:
        path = self.out_dir / "tables"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def cases(self, items: Iterable[T], description: str) -> Iterator[T]:
        """Iterate over ``items`` with the runner's progress bar."""
        if self.progress is None:
            yield from items
        else:
            yield from self.progress(items, description)

    def figure_link(self, path: Path) -> str:
        """Relative Markdown link from a report in ``out_dir`` to a figure."""
        return path.relative_to(self.out_dir).as_posix()


StudyFunction = Callable[[StudyContext], StudyResult]
STUDIES: dict[str, tuple[str, StudyFunction]] = {}


def register(name: str, report: str) -> Callable[[StudyFunction], StudyFunction]:
    """Decorator that registers a study under ``name`` for report file ``reports/<report>.md``."""

    def decorate(function: StudyFunction) -> StudyFunction:
        if name in STUDIES:
            raise RuntimeError(f"study {name!r} registered twice")
        STUDIES[name] = (report, function)
        return function

    return decorate


def markdown_table(frame: pd.DataFrame, float_format: str = "{:.4e}") -> str:
    """Render ``frame`` as a GitHub Markdown table (no extra dependency)."""
    def cell(value: object) -> str:
        if isinstance(value, float):
            if value != value:
                return "—"
            if value == 0.0 or (1e-3 <= abs(value) < 1e5 and value == round(value, 3)):
                return f"{value:g}"
            return float_format.format(value)
        return str(value)

    columns = [str(c) for c in frame.columns]
    lines = ["| " + " | ".join(columns) + " |", "|" + "|".join("---" for _ in columns) + "|"]
    for row in frame.itertuples(index=False):
        lines.append("| " + " | ".join(cell(v) for v in row) + " |")
    return "\n".join(lines)


def checks_table(checks: list[Check]) -> str:
    """Markdown table of checks with PASS/FAIL marks."""
    lines = ["| check | observed | expected band | result | why this band |", "|---|---|---|---|---|"]
    for c in checks:
        mark = c.mark() if c.passed or not c.counts else f"**{c.mark()}**"
        lines.append(f"| {c.name} | {c.observed:.4g} | {c.band()} | {mark} | {c.why} |")
    return "\n".join(lines)

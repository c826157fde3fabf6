"""The verification harness: study registry, checks, report sections and the index.

A study is a function ``study(ctx: StudyContext) -> StudyResult`` registered with
:func:`register`. It computes its tables with partflow's public API only, saves PNGs under
``ctx.figure_dir``, and returns Markdown plus a list of :class:`Check` (observed value,
expected band, PASS/FAIL, and the reason for the band). The runner (``verification.runner``)
groups sections by report file, writes ``reports/<report>.md`` and ``reports/index.md``, and
exits non-zero when any check fails.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import pandas as pd

T = TypeVar("T")

REFERENCE_DIR = Path(__file__).resolve().parent.parent / "reference_data"


@dataclass
class Check:
    """One PASS/FAIL check: ``observed`` must lie in ``[low, high]``; ``why`` justifies the band.

    A verification check (``target=False``) states behaviour the theory or the seed demands; a
    failed one makes ``partflow verify`` exit non-zero. A ``target=True`` entry is an issue's
    accuracy or speed target: it is reported as MET or NOT MET with the measured figure, and does
    not change the exit code.
    """

    study: str
    name: str
    observed: float
    low: float
    high: float
    why: str
    target: bool = False

    @property
    def passed(self) -> bool:
        return bool(self.low <= self.observed <= self.high)

    def band(self) -> str:
        lo = "-inf" if self.low == float("-inf") else f"{self.low:g}"
        hi = "inf" if self.high == float("inf") else f"{self.high:g}"
        return f"[{lo}, {hi}]"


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


def read_reference(filename: str) -> tuple[pd.DataFrame, list[str]]:
    """Read ``reference_data/<filename>``; return the table and its ``#`` comment header lines."""
    path = REFERENCE_DIR / filename
    with path.open(encoding="utf-8") as handle:
        header = [line.rstrip("\n") for line in handle if line.startswith("#")]
    return pd.read_csv(path, comment="#"), header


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
        if c.target:
            mark = "target MET" if c.passed else "**target NOT MET**"
        else:
            mark = "PASS" if c.passed else "**FAIL**"
        lines.append(f"| {c.name} | {c.observed:.4g} | {c.band()} | {mark} | {c.why} |")
    return "\n".join(lines)

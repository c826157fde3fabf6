"""The overview figure at the top of ``reports/index.md``: every order check of the run, its observed
order against its band, pass/fail coloured, one row per check grouped by study. Drawn from the
sections' check records (``<out>/sections/<study>.json``), never typed."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from partflow.plotting import save  # noqa: E402

#: A check is an order check when its name speaks of an order ("observed order", "order of SD_phi_x",
#: "temporal order") and it can fail (a check or a target; observations are left out).
ORDER_NAME = re.compile(r"\border\b", re.IGNORECASE)
PASS_COLOUR, FAIL_COLOUR = "tab:green", "tab:red"
FIGURE = "overview_orders.png"


@dataclass(frozen=True)
class OrderRow:
    """One order check: where it comes from, what it observed, the band it had to fall in."""

    study: str
    name: str
    observed: float
    low: float
    high: float
    passed: bool


def order_rows(summaries: list[dict]) -> list[OrderRow]:
    """The order checks of ``summaries`` (the sections' JSON records), in study order."""
    rows = []
    for summary in summaries:
        for check in summary["checks"]:
            if check.get("kind", "check") in ("check", "target") and ORDER_NAME.search(check["name"]):
                rows.append(OrderRow(summary["name"], check["name"], float(check["observed"]), float(check["low"]),
                                     float(check["high"]), bool(check["passed"])))
    return rows


#: The check the harness gives a study that raised or whose stored runs are stale (verification.runner).
NOT_RUN_CHECKS = ("study ran to completion", "stored runs current (STALE)")


def crashed_studies(summaries: list[dict]) -> list[str]:
    """The studies of ``summaries`` that did not run to the end (their only check is a failed
    :data:`NOT_RUN_CHECKS`): the figure cannot show their orders."""
    return [summary["name"] for summary in summaries
            if any(c["name"] in NOT_RUN_CHECKS and not c["passed"] for c in summary["checks"])]


def _short(text: str, width: int = 64) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


def plot_orders(rows: list[OrderRow], path: Path) -> Path:
    """Observed order (dot: passed, cross: failed) over its band (grey bar; a grey arrowhead at the
    axis where the band is open) for each row, studies separated by lines and named on the left."""
    finite = [v for r in rows for v in (r.observed, r.low, r.high) if math.isfinite(v)]
    lo, hi = min(finite, default=0.0), max(finite, default=3.0)
    pad = 0.08 * (hi - lo or 1.0)
    lo, hi = lo - pad, hi + pad
    fig, ax = plt.subplots(figsize=(10.0, 1.4 + 0.2 * len(rows)))
    labels = []
    for k, row in enumerate(rows):
        y = len(rows) - 1 - k
        left, right = max(row.low, lo), min(row.high, hi)
        ax.barh(y, right - left, left=left, height=0.6, color="0.85", zorder=1)
        for end, bound, marker in ((row.low, lo, "<"), (row.high, hi, ">")):
            if not math.isfinite(end):  # an open band runs on past the axis
                ax.plot(bound, y, marker, color="0.55", ms=6, zorder=2, clip_on=False)
        colour = PASS_COLOUR if row.passed else FAIL_COLOUR
        shown = row.observed if math.isfinite(row.observed) else lo
        ax.plot(shown, y, "o" if row.passed else "X", color=colour, ms=6 if row.passed else 8, zorder=3)
        labels.append(_short(row.name) + ("" if math.isfinite(row.observed) else " (NaN)"))
        if k and rows[k - 1].study != row.study:
            ax.axhline(y + 0.5, color="0.3", lw=0.8)
        if not k or rows[k - 1].study != row.study:
            ax.annotate(row.study, (1.005, y + 0.25), xycoords=("axes fraction", "data"), fontsize=8,
                        fontweight="bold", va="center")
    ax.set_yticks(range(len(rows) - 1, -1, -1), labels, fontsize=7)
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.set_xlim(lo, hi)
    ax.set_xlabel("order of convergence, observed (dot) in its band [low, high] (grey) (-)")
    ax.set_ylabel("order check")
    passed = sum(r.passed for r in rows)
    ax.set_title(f"Observed against expected order\n{passed} of {len(rows)} order checks passed "
                 f"(green passed, red failed)")
    ax.grid(axis="x", alpha=0.3)
    return save(fig, path)


def overview(out: Path, summaries: list[dict]) -> str:
    """Write :func:`plot_orders` of the order checks of ``summaries`` to ``<out>/figures`` and return
    the Markdown that shows it (empty when the run has no order check)."""
    rows = order_rows(summaries)
    if not rows:
        return ""
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    plot_orders(rows, figures / FIGURE)
    failed = [r for r in rows if not r.passed]
    text = (f"Every order check of these sections ({len(rows)}, from {len({r.study for r in rows})} studies): the "
            f"observed order against its band; {len(rows) - len(failed)} passed, {len(failed)} failed"
            + (" (" + "; ".join(f"{r.study}: {r.name}" for r in failed) + ")" if failed else "") + ".")
    crashed = crashed_studies(summaries)
    if crashed:
        text += (f" **{len(crashed)} studies have no orders in the figure because they did not run to the end** "
                 f"({', '.join(crashed)}): their orders are not known, not passed.")
    return f"{text}\n\n![observed against expected order](figures/{FIGURE})"

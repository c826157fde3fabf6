"""Helpers shared by the studies: norms, fitted orders, plots and seed-comparison tables."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow import store  # noqa: E402
from partflow.convergence import observed_order, pairwise_orders  # noqa: E402
from partflow.errors import SimulationBlowUpError  # noqa: E402
from partflow.fv.mac import MACResult  # noqa: E402
from partflow.io import save_checkpoint  # noqa: E402
from partflow.mppm.controller import describe_provenance, load_state  # noqa: E402
from partflow.mppm.solver import State, Stepper  # noqa: E402
from partflow.plotting import (  # noqa: E402
    add_order_lines,
    legend,
    order_anchors,
    plot_series,
    save,
    series_style,
    tidy_log_axes,
)
from partflow.provenance import code_provenance  # noqa: E402


def relative_l2(approx: np.ndarray, exact: np.ndarray) -> float:
    """Discrete relative L2 norm ``||approx - exact||_2 / ||exact||_2`` over all particles."""
    return float(np.linalg.norm(approx - exact) / np.linalg.norm(exact))


def fitted_orders(frame: pd.DataFrame, size_column: str, columns: list[str], finest: int) -> dict[str, float]:
    """Least-squares order of each error column over the ``finest`` levels (h = 1/size)."""
    h = 1.0 / frame[size_column].to_numpy(dtype=float)
    return {c: observed_order(h, frame[c].to_numpy(dtype=float), finest=finest) for c in columns}


def pairwise_order_row(frame: pd.DataFrame, size_column: str, columns: list[str]) -> pd.DataFrame:
    """Orders between consecutive levels, one row per level pair."""
    h = 1.0 / frame[size_column].to_numpy(dtype=float)
    rows = {size_column: [f"{a}->{b}" for a, b in zip(frame[size_column][:-1], frame[size_column][1:], strict=True)]}
    for c in columns:
        rows[c] = pairwise_orders(h, frame[c].to_numpy(dtype=float))
    return pd.DataFrame(rows)


def side_by_side(ours: pd.DataFrame, seed: pd.DataFrame, key: str, columns: list[str]) -> pd.DataFrame:
    """Interleave our columns with the seed's (suffix ' seed') on the rows the seed has."""
    merged = ours[[key, *columns]].merge(seed[[key, *columns]], on=key, how="left", suffixes=("", " seed"))
    order = [key]
    for c in columns:
        order += [c, f"{c} seed"]
    return merged[order]


def loglog_plot(path: Path, x: np.ndarray, series: dict[str, np.ndarray], *, xlabel: str, ylabel: str,
                title: str, reference: dict[str, np.ndarray] | None = None, logx: bool = True,
                orders: Mapping[float, Sequence[str]] | None = None) -> Path:
    """Error-versus-size plot; ``reference`` series (the seed's) are drawn in their series' colour with
    star markers, finely dotted. Every series has its own marker and dash pattern, and a series lying on an earlier
    one says so in the legend. ``orders`` (theoretical order -> the series checked for it) adds a
    reference-slope line per order through the finest point of the first of those series
    (:func:`partflow.plotting.add_order_lines`)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    lines = plot_series(ax, x, series)
    for label, values in (reference or {}).items():
        if label in lines:
            ax.plot(x[: len(values)], values, marker="*", ls=(0, (1, 2)), ms=7, lw=1.0, zorder=1.8,
                    color=lines[label].get_color(), label=f"{label} (seed)")
    if orders:
        add_order_lines(ax, order_anchors(x, series, orders))
    if logx:
        ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    tidy_log_axes(ax)
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    ax.grid(True, which="both", alpha=0.3)
    legend(ax, limit=8)
    return save_figure(fig, path)


def save_figure(fig: plt.Figure, path: Path, dpi: int = 110) -> Path:
    """Lay out, write and close ``fig``; return ``path``."""
    return save(fig, path, dpi)


def plot_history(path: Path, histories: dict[str, np.ndarray], column: int, label: str, title: str,
                 hide: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None, hidden_label: str = "") -> Path:
    """One column of MPPM histories (``partflow.mppm.solver.HISTORY_COLUMNS``) against the time ``t (-)``;
    ``hide(t, values)`` marks samples drawn as small grey crosses (``hidden_label`` in the legend)
    instead of joined to the curve."""
    fig, ax = plt.subplots(figsize=(6.8, 3.8))
    hidden_shown = False
    for k, (key, history) in enumerate(histories.items()):
        style = series_style(k)
        t, values = history[:, 0], history[:, column]
        mask = np.zeros(values.shape, dtype=bool) if hide is None else hide(t, values)
        ax.plot(t, np.where(mask, np.nan, values), lw=0.9, ls=style["ls"], color=style["color"],
                zorder=style["zorder"], label=key)
        if mask.any():
            ax.plot(t[mask], values[mask], "x", ms=3, color="0.4", zorder=1.5,
                    label=None if hidden_shown else hidden_label)
            hidden_shown = True
    ax.set(xlabel="t (-)", ylabel=label, title=title)
    ax.grid(alpha=0.3)
    legend(ax, limit=8)
    return save_figure(fig, path)


def run_or_last_checkpoint(run: Callable[[], tuple[Stepper, State]], setup: Callable[[], tuple[Stepper, State]]
                           ) -> tuple[Stepper, State, str]:
    """``run()`` an MPPM case; on a blow-up return the last checkpoint (or the initial state from
    ``setup()``) with a note naming the step and time, so a study can report the failure."""
    try:
        stepper, state = run()
        return stepper, state, ""
    except SimulationBlowUpError as error:
        stepper, state = setup()
        if error.checkpoint is not None:
            state, _ = load_state(error.checkpoint)
        return stepper, state, (f"blew up at step {error.step}, t = {error.time:.4g} "
                                f"(last checkpoint t = {state.time:.4g})")


def provenance_note(runs: dict[str, State]) -> str:
    """A paragraph naming the code that computed each MPPM run (from its checkpoint; runs reloaded
    from earlier sessions may predate this report's revision), runs with the same code grouped."""
    groups: dict[str, list[str]] = {}
    for label, state in runs.items():
        groups.setdefault(describe_provenance(state, steps=False), []).append(label)
    text = "; ".join(f"{', '.join(labels)}: {code}" for code, labels in groups.items())
    current = code_provenance()
    return ("Code that computed the MPPM runs (recorded in their checkpoints; 'not recorded' for steps written "
            f"before checkpoints kept it): {text}. This report's code: revision {current['revision']}, solver "
            f"sources {current['solver']}.\n")


MAC_FIELDS = ("u_face", "v_face", "pressure")
MAC_SCALARS = ("time", "steps", "dt", "steady", "residual")
#: Modules whose sources decide an FV (MAC) result.
FV_MODULES = ("partflow.fv",)


def stored_result(path: Path, settings: dict[str, object], modules: tuple[str, ...],
                  compute: Callable[[], tuple[dict[str, np.ndarray], dict[str, object]]]
                  ) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """``(arrays, scalars)`` of a long run kept in the npz file ``path`` under its provenance key: the
    file name, ``settings`` (everything the caller sets that changes the result) and
    :func:`partflow.store.code_key` of ``modules``. The stored run when the file carries that key, else
    ``compute()`` (or, under ``--cached-only``, a :class:`~partflow.store.StaleResultError`), saved
    there with its key and the code's provenance. A run by other code or settings is never reused."""
    key = {"case": path.stem, "settings": settings, **store.code_key(modules)}
    current = store.load_current(path, key)
    if current is not None:
        arrays, meta = current
        return arrays, meta["scalars"]
    arrays, scalars = compute()
    save_checkpoint(path, arrays, {"scalars": scalars, "key": key, "provenance": code_provenance()})
    return arrays, scalars


def cached_mac_run(path: Path, compute: Callable[[], MACResult],
                   build: Callable[[dict[str, np.ndarray], list[tuple[float, ...]], dict], MACResult], *,
                   settings: dict[str, object], modules: tuple[str, ...] = FV_MODULES) -> MACResult:
    """A finite-volume (MAC) run kept by :func:`stored_result`: ``build(fields, history, scalars)`` of the
    stored run, or the result of ``compute()``."""
    computed: list[MACResult] = []

    def run() -> tuple[dict[str, np.ndarray], dict[str, object]]:
        computed.append(compute())
        result = computed[0]
        return ({**{k: getattr(result, k) for k in MAC_FIELDS}, "history": np.asarray(result.history, dtype=float)},
                {k: getattr(result, k) for k in MAC_SCALARS})

    arrays, scalars = stored_result(path, settings, modules, run)
    if computed:
        return computed[0]
    return build({k: arrays[k] for k in MAC_FIELDS}, [tuple(row) for row in arrays["history"].tolist()], scalars)

"""Figures people can read (issue 17 item 8): labelled axes, reference slopes on convergence plots,
no hidden curves, tick labels that do not collide, the step's corner samples, the index's overview."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from partflow.cases.cpm_plotting import plot_convergence, plot_head_history, plot_profiles, plot_trajectory  # noqa: E402
from partflow.cases.cpm_scalar import CaseResult  # noqa: E402
from partflow.cpm.scalar import Trajectory  # noqa: E402
from partflow.plotting import (  # noqa: E402
    add_order_lines,
    coincidences,
    legend_labels,
    order_anchors,
    tidy_log_axes,
    unlabelled_axes,
)
from partflow.verification.overview import FIGURE, order_rows, plot_orders  # noqa: E402
from partflow.verification.studies.common import loglog_plot, plot_history  # noqa: E402
from partflow.verification.studies.step_common import corner_note, corner_samples  # noqa: E402


@pytest.fixture
def saved(monkeypatch) -> list[Figure]:
    """The figures written while the test runs, drawn and kept open for inspection."""
    figures: list[Figure] = []
    original = Figure.savefig

    def keep(self, *args, **kwargs):
        figures.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    monkeypatch.setattr(plt, "close", lambda *_: None)
    yield figures
    for fig in figures:
        plt.close(fig)


def _overlapping_ticks(fig: Figure) -> list[str]:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    bad = []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in axis.get_ticklabels(which="both")
                     if t.get_visible() and t.get_text()]
            for k, (a, box_a) in enumerate(boxes):
                bad += [f"{a} / {b}" for b, box_b in boxes[k + 1:] if box_a.overlaps(box_b)]
    return bad


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _slope(line) -> float:
    x, y = line.get_data()
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


@pytest.mark.parametrize("refine, sign", [("size", -1.0), ("spacing", 1.0)])
def test_order_lines_have_the_theoretical_slope_through_the_finest_point(refine, sign):
    fig, ax = plt.subplots()
    x = np.array([8.0, 16.0, 32.0, 64.0])
    series = {"first": 3.0 * x**-1.0, "second": 5.0 * x**-2.0}
    if refine == "spacing":
        x = 1.0 / x
    anchors = order_anchors(x, series, {1: ["first"], 2: ["second"]}, refine=refine)
    lines = add_order_lines(ax, anchors, refine=refine)
    assert [line.get_label() for line in lines] == ["order 1", "order 2"]
    for line, order, label in zip(lines, (1, 2), ("first", "second"), strict=True):
        assert _slope(line) == pytest.approx(sign * order)
        xs, ys = line.get_data()
        finest = np.argmax(x) if refine == "size" else np.argmin(x)
        assert np.any(np.isclose(xs, x[finest])) and np.isclose(np.interp(x[finest], np.sort(xs), ys[np.argsort(xs)]),
                                                                 series[label][finest])
        assert xs.min() == pytest.approx(x.min()) and xs.max() == pytest.approx(x.max())
    plt.close(fig)


def test_order_anchors_skip_round_off_and_take_the_next_series():
    x = np.array([10.0, 20.0, 40.0])
    anchors = order_anchors(x, {"exact": np.array([1e-16, 1e-17, 0.0]), "other": np.array([1e-2, 4e-3, 1e-3])},
                            {2: ["exact", "other"]}, floor=1e-12)
    assert anchors == {2: (40.0, 1e-3, 10.0)}


def test_coincident_series_are_named_in_the_legend_only_at_the_same_abscissae():
    a = np.array([1.0, 0.5, 0.25])
    series = {"PS": a, "SD": a / 10.0, "PS spatial": a * 1.01}
    assert coincidences(series) == {"PS spatial": "PS"}
    assert legend_labels(series)["PS spatial"] == "PS spatial (coincides with PS)"
    assert coincidences(series, x={"PS": [1, 2, 3], "SD": [1, 2, 3], "PS spatial": [2, 4, 6]}) == {}


def test_log_axis_with_few_decades_labels_no_minor_tick():
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    ax.loglog([17, 29, 53, 50, 100, 200, 400, 800], [1e-2, 8e-3, 5e-3, 4e-2, 2e-2, 1e-2, 5e-3, 2.5e-3], "o")
    tidy_log_axes(ax)
    assert isinstance(ax.xaxis.get_minor_formatter(), NullFormatter)
    assert not _overlapping_ticks(fig)
    plt.close(fig)


def test_cpm_convergence_plot_has_units_slopes_and_readable_ticks(tmp_path, saved):
    """The shock-tube L1 plot of reports/figures/cpm_tube1_l1.png: CPM at round-off beside FV."""
    rows = {"cpm": (np.array([17, 29, 53]), np.array([0.0, 1.4e-16, 3e-16])),
            "upwind": (np.array([50, 100, 200, 400, 800]), 2.0 / np.array([50, 100, 200, 400, 800]) ** 0.8),
            "vanleer": (np.array([50, 100, 200, 400, 800]), 1.0 / np.array([50, 100, 200, 400, 800]) ** 0.9)}
    plot_convergence(rows, tmp_path / "l1.png", title="shock tube")
    (fig,) = saved
    assert not unlabelled_axes(fig)
    assert not _overlapping_ticks(fig)
    legend = _legend(fig.axes[0])
    assert "order 1" in legend and "order 2" in legend
    assert "CPM (at round-off: exact)" in legend
    assert "L1 error against N" in fig.axes[0].get_title()
    order_lines = {line.get_label(): line for line in fig.axes[0].lines if line.get_label().startswith("order")}
    assert _slope(order_lines["order 1"]) == pytest.approx(-1.0)
    assert order_lines["order 2"].get_data()[0].min() == pytest.approx(50.0)  # Van Leer's sizes: CPM is round-off


def _result(method: str, size: int, offset: float) -> CaseResult:
    x = np.linspace(0.0, 1.0, 21)
    exact = np.sin(np.pi * x)[None, :]
    return CaseResult("demo", method, size, 0.0, 0.0, x, exact + offset, exact)


def test_cpm_profiles_head_and_trajectory_are_labelled_and_show_a_curve_on_the_exact_one(tmp_path, saved):
    results = [_result("cpm", 11, 0.0), _result("upwind", 100, 0.1)]
    plot_profiles(results, tmp_path / "profile.png", title="demo")
    plot_head_history(results, tmp_path / "head.png", title="demo", scale=1.0)
    trajectory = Trajectory([0.0, 0.5], [np.array([0.1, 0.5]), np.array([0.2, 0.6])],
                            [np.array([False, True]), np.array([False, True])])
    plot_trajectory(trajectory, tmp_path / "xt.png", title="demo")
    for fig in saved:
        assert not unlabelled_axes(fig), fig
    assert "CPM (11) (coincides with exact)" in _legend(saved[0].axes[0])
    assert all("(-)" in ax.get_xlabel() and "(-)" in ax.get_ylabel() for fig in saved for ax in fig.axes)


def test_loglog_plot_keeps_coincident_series_visible_and_draws_the_checked_orders(tmp_path, saved):
    n = np.array([8, 16, 32, 64])
    series = {"PS": 1.0 / n, "SD": 1.0 / n**2, "PS spatial": 1.0 / n, "SD spatial": 0.5 / n**2}
    loglog_plot(tmp_path / "c.png", n, series, xlabel="n_C (-)", ylabel="error (-)", title="t",
                reference={"PS": 2.0 / n}, orders={2: ["SD spatial"], 1: ["PS spatial"]})
    (fig,) = saved
    ax = fig.axes[0]
    legend = _legend(ax)
    assert "PS spatial (coincides with PS)" in legend and "PS (seed)" in legend
    assert {"order 1", "order 2"} <= set(legend)
    drawn = {line.get_label(): line for line in ax.lines}
    ps, spatial = drawn["PS"], drawn["PS spatial (coincides with PS)"]
    assert spatial.get_zorder() > ps.get_zorder()
    assert (spatial.get_marker(), spatial.get_linestyle()) != (ps.get_marker(), ps.get_linestyle())
    assert not unlabelled_axes(fig) and not _overlapping_ticks(fig)


def test_corner_samples_are_the_dips_of_a_growing_bubble_only():
    t = np.linspace(0.0, 30.0, 301)
    x1 = 4.0 * (1.0 - np.exp(-t / 5.0)) + 0.05
    dips = (t > 12.0) & (t < 13.0)
    x1[dips] = 0.06
    x1[t > 25.0] *= 0.9  # a 10 % fall is the flow, not a corner patch
    assert np.array_equal(corner_samples(t, x1), dips)
    history = np.zeros((t.size, 7))
    history[:, 0], history[:, 3] = t, x1
    note = corner_note({"SD n_h 17": history})
    assert f"{int(dips.sum())} of {t.size} steps" in note and "t = 12.1..12.9" in note
    assert corner_note({"SD n_h 17": history[t < 12.0]}) == ""


def test_history_plot_draws_hidden_samples_apart_from_the_curve(tmp_path, saved):
    t = np.linspace(0.0, 20.0, 201)
    history = np.zeros((t.size, 7))
    history[:, 0], history[:, 3] = t, np.where((t > 12) & (t < 13), 0.05, np.minimum(t, 4.0) + 0.1)
    plot_history(tmp_path / "h.png", {"SD": history}, 3, "x1/S (-)", "x1", hide=corner_samples,
                 hidden_label="corner patch")
    (fig,) = saved
    curve, crosses = fig.axes[0].lines
    assert np.isnan(curve.get_ydata()[(t > 12) & (t < 13)]).all()
    assert crosses.get_label() == "corner patch" and np.all(crosses.get_ydata() == 0.05)
    assert fig.axes[0].get_xlabel() == "t (-)" and not unlabelled_axes(fig)


def _summary(name: str, checks: list[tuple[str, float, float, float, bool, str]]) -> dict:
    return {"name": name, "checks": [{"name": c, "observed": o, "low": lo, "high": hi, "passed": p, "kind": k}
                                     for c, o, lo, hi, p, k in checks]}


SUMMARIES = [_summary("operators_1d", [("order of SD_phi_x, alpha = 0.3", 1.99, 1.7, 2.3, True, "check"),
                                       ("SD_phi_x error ratio", 1.2, 0.8, 2.5, True, "check")]),
             _summary("cpm", [("tube1: CPM (ramp start) observed order", 0.5, 0.8, float("inf"), False, "check"),
                              ("median apparent order at the points", 2.0, -np.inf, np.inf, True, "observation")])]


def test_overview_takes_every_order_check_and_colours_it_by_its_verdict(tmp_path, saved):
    rows = order_rows(SUMMARIES)
    assert [(r.study, r.name, r.passed) for r in rows] == [
        ("operators_1d", "order of SD_phi_x, alpha = 0.3", True), ("cpm", "tube1: CPM (ramp start) observed order",
                                                                   False)]
    plot_orders(rows, tmp_path / "o.png")
    (fig,) = saved
    ax = fig.axes[0]
    points = {line.get_marker(): line for line in ax.lines if line.get_marker() in ("o", "X")}
    assert points["o"].get_color() == "tab:green" and points["X"].get_color() == "tab:red"
    assert points["X"].get_xdata()[0] == 0.5
    assert {t.get_text() for t in ax.get_yticklabels()} == {r.name for r in rows}
    assert "1 of 2 order checks passed" in ax.get_title() and not unlabelled_axes(fig)


def test_index_opens_with_the_overview_of_the_run(tmp_path):
    from partflow.verification import runner

    sections = tmp_path / "sections"
    sections.mkdir()
    for summary in SUMMARIES:
        record = {**summary, "report": "operators", "title": summary["name"], "mode": "quick", "seconds": 1.0,
                  "revision": "abc", "date": "today", "parameters": {}}
        (sections / f"{summary['name']}.json").write_text(json.dumps(record))
        (sections / f"{summary['name']}.md").write_text("## x\n")
    runner._write_index(tmp_path, runner._assemble(tmp_path), [], 1.0)
    index = (tmp_path / "index.md").read_text()
    link = f"![observed against expected order](figures/{FIGURE})"
    assert link in index and index.index(link) < index.index("| report |")
    assert "1 passed, 1 failed (cpm: tube1: CPM (ramp start) observed order)" in index
    assert Path(tmp_path / "figures" / FIGURE).is_file()


def test_overview_names_the_studies_that_did_not_run_to_the_end(tmp_path, saved):
    from partflow.verification.overview import crashed_studies, overview

    crashed = _summary("step_mppm", [("study ran to completion", 0.0, 1.0, 1.0, False, "check")])
    assert crashed_studies([*SUMMARIES, crashed]) == ["step_mppm"]
    text = overview(tmp_path, [*SUMMARIES, crashed])
    assert "did not run to the end** (step_mppm)" in text and "not known, not passed" in text


def test_step_field_figure_is_in_step_heights_with_particles_coloured_by_speed(tmp_path, saved):
    from types import SimpleNamespace

    from partflow.mppm.step import StepGeometry
    from partflow.verification.studies.step_common import plot_streamlines

    mesh = StepGeometry(9).mesh()
    u_face, v_face = np.ones((mesh.nx + 1, mesh.ny)), np.zeros((mesh.nx, mesh.ny + 1))
    rng = np.random.default_rng(0)
    positions = np.c_[rng.uniform(0.0, mesh.upper[0], 500), rng.uniform(mesh.upper[1] - 1.0, mesh.upper[1], 500)]
    velocities = np.c_[rng.uniform(0.0, 1.5, 500), np.zeros(500)]
    plot_streamlines(SimpleNamespace(figure_dir=tmp_path), mesh, u_face, v_face, "demo", "fields",
                     positions=positions, velocities=velocities)
    (fig,) = saved
    assert not unlabelled_axes(fig)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in panels] == [("x/S (-)", "y/S (-)")] * 2
    assert all(ax.get_aspect() == 1.0 for ax in panels)
    (dots,) = [c for c in panels[1].collections if c.get_array() is not None]
    assert dots.get_rasterized() and np.allclose(dots.get_array(), np.hypot(*velocities[positions[:, 0] < 12.0].T))
    assert any(ax.get_label() == "<colorbar>" and "U_b" in ax.get_ylabel() for ax in fig.axes)
    step = mesh.upper[1] - 1.0
    assert panels[0].get_xlim() == pytest.approx((mesh.lower[0] / step, 12.0 / step))

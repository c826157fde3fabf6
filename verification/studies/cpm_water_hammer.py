"""Verification studies of the CPM for water hammer (Hwang's slides "Sudden Valve Closure (1)-(3)",
"Valve Closure Over Finite Time", "Valve Action (3)", "Start-up and Evolution to Steady State" and
"Periodic Forcing"): valve closure against the exact linear solution, and the reservoir cases with
friction against their exact steady or periodic states."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import pandas as pd  # noqa: E402

from partflow.cases.cpm_plotting import plot_head_history, plot_trajectory  # noqa: E402
from partflow.cases.cpm_water_hammer import run_forced, run_startup, run_valve, valve_table  # noqa: E402
from partflow.verification.framework import Check, StudyContext, StudyResult, checks_table, markdown_table, register  # noqa: E402
from partflow.verification.studies.cpm_common import (  # noqa: E402
    FV_NOTE,
    case_section,
    fv_order_checks,
    independent_rh_check,
    shock_residual_checks,
)


@register("cpm_valve", report="cpm")
def valve_study(ctx: StudyContext) -> StudyResult:
    """Seed "Sudden Valve Closure (1)-(3)", "Valve Closure Over Finite Time", "Valve Action (3)"."""
    name = "cpm_valve"
    t_end = 12.5 if not ctx.full else 16.5
    v0 = 1e-3
    md = [(f"Set-up: [0, 1], h(x, 0) = 0, v(x, 0) = v0; reservoir h(0, t) = 0; valve v(1, t) = v0 for "
           f"t < t0 = 0.1, then 0 (sudden) or the seed's cosine law over t_c; no friction; t_end = {t_end}. "
           "Linear water hammer (h_t + v_x = 0, v_t + h_x = 0) against its exact piecewise solution "
           "(characteristics traced through the reflections). CPM: N particles per family, add_spacing = "
           "1/(N-1), CFL 0.5, wall particles emitted at add_spacing and a coincident pair at each jump of "
           "the wall value; UD/Van Leer: N cells, characteristic ghost cells (w- from the first cell at "
           "the reservoir, w+ from the last at the valve). Head sampled at the valve every 0.01 at "
           "t = (k + 1/2) 0.01; L1 = mean |h - h_exact| / v0; rise = mean h/v0 on (0.3, 1.9); period = "
           "mean spacing of the upward crossings of h = 0. " + FV_NOTE)]
    checks: list[Check] = []
    runs = [("cpm", 11), ("cpm", 41), ("upwind", 100), ("vanleer", 100), ("upwind", 400), ("vanleer", 400)]
    frame, results = valve_table(ctx.cases(runs, "valve sudden"), v0=v0, t_end=t_end)
    md.append("### Sudden closure, linear water hammer, v0 = 1e-3\n\n" + markdown_table(frame))
    fig = plot_head_history([results[("cpm", 11)], results[("upwind", 100)], results[("vanleer", 100)]],
                            ctx.figure_dir / "cpm_valve_sudden_head.png",
                            title="valve head, sudden closure (linear)", scale=v0)
    traj_run = run_valve("cpm", 11, v0=v0, t_end=3.0, sample_interval=0.05, record=600)
    traj = plot_trajectory(traj_run.trajectory, ctx.figure_dir / "cpm_valve_xt.png",
                           title="CPM particles, sudden valve closure (t < 3)")
    md.append(f"![head]({ctx.figure_link(fig)}) ![x-t]({ctx.figure_link(traj)})")
    cpm = frame[(frame.method == "cpm") & (frame.N == 11)].iloc[0]
    checks += [
        Check(name, "linear sudden: CPM max head error / v0", float(cpm["max error/v0"]), 0.0, 1e-3,
              "issue target 0.1 %: jumps travel as coincident pairs at the exact speeds +-1"),
        Check(name, "linear sudden: CPM Joukowsky rise / v0", float(cpm["rise/v0"]), 0.999, 1.001,
              "Joukowsky: dh = a dv / g, i.e. rise = v0 in these units; target 0.1 %"),
        Check(name, "linear sudden: CPM period", float(cpm["period"]), 4.0 * 0.999, 4.0 * 1.001,
              "period 4L/a = 4; target 0.1 %"),
        Check(name, "linear sudden: CPM front width (time)", float(cpm["front width (time)"]), 0.0, 0.0101,
              "a sharp front spans at most one sampling interval (0.01)"),
    ]
    for method in ("upwind", "vanleer"):
        fv = frame[(frame.method == method) & (frame.N == 400)].iloc[0]
        checks.append(Check(name, f"linear sudden: {method} (400 cells) front width (time)",
                            float(fv["front width (time)"]), 0.0101, float("inf"),
                            "the FV schemes smear the front over several cells (numerical diffusion)"))
    md.append(_nonlinear_valve(ctx, t_end, checks, name))
    md.append(_finite_closure(ctx, checks, name, v0, t_end))
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM water hammer: valve closure", "\n\n".join(md), checks,
                       {"sudden": frame}, {"t_end": t_end, "v0": v0})


def _nonlinear_valve(ctx: StudyContext, t_end: float, checks: list[Check], name: str) -> str:
    links = []
    frames = []
    runs = []
    for v0 in ctx.cases([1e-3, 1e-1], "valve isothermal"):
        frame, results = valve_table([("cpm", 21)], v0=v0, t_end=t_end, system="isothermal")
        frames.append(frame.assign(v0=v0))
        runs += list(results.values())
        path = plot_head_history(list(results.values()), ctx.figure_dir / f"cpm_valve_isothermal_{v0:g}.png",
                                 title=f"valve head, seed system, v0 = {v0:g}", scale=v0)
        links.append(f"![head]({ctx.figure_link(path)})")
    shock_run = run_valve("cpm", 11, v0=1e-1, system="isothermal", t_end=3.0, sample_interval=0.05, record=600)
    path = plot_trajectory(shock_run.trajectory, ctx.figure_dir / "cpm_valve_isothermal_xt.png",
                           title="CPM particles, seed system, v0 = 0.1 (t < 3)")
    links.append(f"![x-t]({ctx.figure_link(path)})")
    residuals = shock_residual_checks(name, runs + [shock_run], "isothermal valve")
    residuals += independent_rh_check(name, runs + [shock_run], "isothermal valve")
    checks += residuals
    return ("### Sudden closure, the seed's (nonlinear) system, CPM N = 21\n\nCompared with the linear exact "
            "solution; the deviation is the nonlinearity (speeds v +- 1, a 1-shock at closure, fans at the "
            "reservoir), O(v0). No accuracy check: there is no exact nonlinear solution; the shock particles "
            f"are checked for Rankine-Hugoniot and Lax after every step ({len(residuals)} checks).\n\n"
            + markdown_table(pd.concat(frames)) + "\n\n" + " ".join(links))


def _finite_closure(ctx: StudyContext, checks: list[Check], name: str, v0: float, t_end: float) -> str:
    frames = []
    figs = []
    columns = ["method", "N", "L1/v0", "max error/v0", "max error/v0, t < t0 + 2", "max head/v0",
               "exact max head/v0", "CPU s"]
    for tc in ctx.cases([1.0, 3.0, 5.0], "valve finite closure"):
        frame, results = valve_table([("cpm", 21), ("upwind", 200), ("vanleer", 200)], v0=v0, t_end=t_end,
                                     closure_time=tc)
        frames.append(frame[columns].assign(t_c=tc))
        figs.append(plot_head_history(list(results.values()), ctx.figure_dir / f"cpm_valve_tc{tc:g}.png",
                                      title=f"valve head, cosine closure t_c = {tc:g}", scale=v0))
        cpm = frame.iloc[0]
        spacing = 1.5 / (21 - 1)  # emission spacing: add_spacing plus at most one CFL-0.5 step
        bound = spacing ** 2 / 8.0 * math.pi ** 2 / (2.0 * tc ** 2)  # per wall passage, in units of v0
        passes = math.ceil(t_end - 0.1)
        checks.append(Check(name, f"cosine closure t_c = {tc:g}: CPM max head error / bound, first passage",
                            float(cpm["max error/v0, t < t0 + 2"]) / bound, 0.0, 1.0,
                            "before the first reflection returns (t < t0 + 2L/a) the only error is the linear "
                            "interpolation between wall particles emitted at most 1.5/(N-1) apart: "
                            "bound = d^2/8 max|v_B''|, max|v_B''| = pi^2 v0/(2 t_c^2)"))
        checks.append(Check(name, f"cosine closure t_c = {tc:g}: CPM max head error / (passages x bound)",
                            float(cpm["max error/v0"]) / (passes * bound), 0.0, 1.0,
                            f"every wall passage re-interpolates the wave once more ({passes} passages by "
                            "t_end), so the interpolation errors add up at most linearly"))
    links = " ".join(f"![head]({ctx.figure_link(f)})" for f in figs)
    growth, _ = valve_table(ctx.cases([("cpm", 11), ("cpm", 21), ("cpm", 41)], "valve accumulation"), v0=v0,
                            t_end=t_end, closure_time=1.0)
    return ("### Valve closure over finite time (cosine law), linear water hammer\n\n"
            "Exact solution from the same characteristic tracing with the cosine valve law; for t_c > 2 "
            "(= 2L/a) the head rise is reduced below the Joukowsky value.\n\n" + markdown_table(pd.concat(frames))
            + "\n\n" + links + "\n\nCPM error growth, t_c = 1 (a first version of the check bounded the "
            "whole run by the single-passage bound and failed: the interpolation error is renewed at every "
            "wall passage and accumulates, while converging as O(h^2) at fixed t):\n\n"
            + markdown_table(growth[["N", "max error/v0, t < t0 + 2", "max error/v0"]]))


@register("cpm_reservoirs", report="cpm")
def reservoir_study(ctx: StudyContext) -> StudyResult:
    """Seed "Start-up and Evolution to Steady State" and "Periodic Forcing" (linear, with friction)."""
    name = "cpm_reservoirs"
    cpm_sizes = [21, 41, 81] + ([161] if ctx.full else [])
    fv_sizes = [50, 100, 200] + ([400] if ctx.full else [])
    sizes = {"cpm": cpm_sizes, "upwind": fv_sizes, "vanleer": fv_sizes}
    md = [("Set-up: linear water hammer with friction lambda = 1 on [0, 1], t_end = 30 (transients decay "
           "as e^{-lambda t/2} = 3e-7). Start-up: h(x, 0) = 1, v = 0, h(0, t) = 1, h(1, t) = 1 for t < 0.1 "
           "and 0 after; reference: the steady state h = 1 - x, v = 1. Periodic forcing: h(x, 0) = 1 - x, "
           "v = 1, h(0, t) = 1 + 0.1 sin(pi t), h(1, t) = 0; reference: the exact periodic state "
           "h = 1 - x + Im(H e^{i omega t}), H = a0 sinh(k(1-x))/sinh k, k^2 = i omega (i omega + lambda). "
           "CPM: N particles per family, add_spacing = 1/(N-1), CFL 0.5, the seed's exponential friction "
           "update with the other invariant averaged over the Heun step; L1 of h and v on 4000 midpoints. "
           "FV: wall states from the interior extrapolated to the wall. " + FV_NOTE)]
    checks: list[Check] = []
    tables = {}
    for case, runner in (("startup", run_startup), ("forced", run_forced)):
        frame, orders, text = case_section(ctx, case, f"{case}, t = 30", lambda m, n, r=runner, **kw: r(m, n, **kw),
                                           sizes, labels=("h", "v"), fit_fv=case == "forced", record_size=11,
                                           record_options={"t_end": 4.0})
        tables[case] = frame
        md.append(f"### {case}\n\n{text}")
        checks.append(Check(name, f"{case}: CPM observed order", orders["cpm"], 1.6, 2.4,
                            "second order: linear interpolation, Heun paths and the trapezoidal source"))
        if case == "forced":
            checks += fv_order_checks(name, "forced", orders, "smooth", frame=frame)
        else:
            md.append("The FV schemes reproduce the linear steady state exactly (their error is the decayed "
                      "transient), so no FV order is fitted; CPM re-interpolates the profile at the walls "
                      "and keeps an O(h^2) error.")
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM water hammer with friction: start-up and periodic forcing",
                       "\n\n".join(md), checks, tables, {"cpm_sizes": cpm_sizes, "fv_sizes": fv_sizes})

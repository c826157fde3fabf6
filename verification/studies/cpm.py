"""Verification studies of the characteristic particle method (seed slides from
"Characteristic particle method (CPM)" on): scalar laws, shock tubes and valve closure, each
against its exact solution and against the UD and Van Leer finite-volume schemes."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow.convergence import observed_order  # noqa: E402
from partflow.cpm.cases import (  # noqa: E402
    SCALAR_CASES,
    SHOCK_TUBES,
    ramp_table,
    run_scalar_case,
    run_shock_tube,
    sine_mass_drift,
    sweep,
)
from partflow.cpm.plotting import (  # noqa: E402
    plot_convergence,
    plot_head_history,
    plot_profiles,
    plot_trajectory,
)
from partflow.cpm.water_hammer_cases import run_forced, run_startup, run_valve, valve_table  # noqa: E402
from partflow.exact import burgers_sine, isothermal_riemann  # noqa: E402
from verification.framework import Check, StudyContext, StudyResult, checks_table, markdown_table, register  # noqa: E402

FV_NOTE = ("FV: N uniform cells, CFL 0.8, Godunov (Burgers) / Roe (systems) upwind flux; UD with forward "
           "Euler, Van Leer = MUSCL on the primitive variables with the Van Leer limiter and SSP-RK2.")


def _sweep(ctx: StudyContext, runner, sizes: dict[str, list[int]], label: str) -> tuple[pd.DataFrame, dict]:
    return sweep(runner, sizes, lambda items: ctx.cases(items, label))


def _orders(frame: pd.DataFrame, finest: int = 3) -> dict[str, float]:
    out = {}
    for method, group in frame.groupby("method"):
        errors = group["L1"].to_numpy()
        if np.all(errors > 1e-13) and errors.size >= 2:
            out[method] = observed_order(1.0 / group["N (initial)"].to_numpy(dtype=float), errors,
                                         finest=min(finest, errors.size))
        else:
            out[method] = float("nan")
    return out


def _fewer_particles_checks(study: str, frame: pd.DataFrame, case: str) -> tuple[list[Check], str]:
    """Target: CPM reaches Van Leer's finest L1 with >= 10x fewer particles, in less CPU time."""
    vl = frame[frame.method == "vanleer"].sort_values("N (initial)").iloc[-1]
    cpm = frame[(frame.method == "cpm") & (frame.L1 <= vl.L1)].sort_values("size (final)")
    if cpm.empty:
        ratio, cpu_ratio, size = 0.0, float("inf"), float("nan")
    else:
        best = cpm.iloc[0]
        ratio = float(vl["N (initial)"] / best["size (final)"])
        cpu_ratio = float(best["CPU s"] / vl["CPU s"])
        size = int(best["size (final)"])
    text = (f"{case}: Van Leer's finest L1 = {vl.L1:.3e} with {int(vl['N (initial)'])} cells "
            f"({vl['CPU s']:.3g} s); CPM reaches it with {size} particles (final count, shock "
            f"particles included), ratio {ratio:.1f}, CPU ratio CPM/Van Leer {cpu_ratio:.3g}.")
    checks = [
        Check(study, f"{case}: Van Leer cells / CPM particles at equal L1", ratio, 10.0, float("inf"),
              "issue target: at least 10x fewer particles than Van Leer's cells"),
        Check(study, f"{case}: CPU time CPM / Van Leer at equal L1", cpu_ratio, 0.0, 1.0,
              "issue target: lower CPU time than Van Leer (single thread)"),
    ]
    return checks, text


def _shock_check(study: str, frame: pd.DataFrame, case: str, length: float) -> Check:
    cpm = frame[frame.method == "cpm"].sort_values("N (initial)")
    return Check(study, f"{case}: CPM shock position error / L (finest)",
                 float(cpm["shock position error"].iloc[-1]) / length, 0.0, 1e-3,
                 "issue target: below 1e-3 of the domain length")


def _section(ctx: StudyContext, stem: str, title: str, runner, sizes: dict[str, list[int]], *,
             labels: tuple[str, ...] = ("u",), fit_cpm: bool = True, record_size: int | None = None,
             record_options: dict | None = None) -> tuple[pd.DataFrame, dict[str, float], str]:
    """Sweep one case; table, observed orders, L1 plot, profiles and an x-t trajectory plot."""
    frame, finest = _sweep(ctx, runner, sizes, stem)
    orders = _orders(frame)
    shown = {k: v for k, v in orders.items() if fit_cpm or k != "cpm"}
    groups = {m: (g["size (final)"].to_numpy(), g["L1"].to_numpy()) for m, g in frame.groupby("method")}
    conv = plot_convergence(groups, ctx.figure_dir / f"cpm_{stem}_l1.png", title=title)
    prof = plot_profiles(list(finest.values()), ctx.figure_dir / f"cpm_{stem}_profile.png", title=title,
                         labels=labels)
    size = record_size or sizes["cpm"][0]
    traj = plot_trajectory(runner("cpm", size, record=40, **(record_options or {})).trajectory,
                           ctx.figure_dir / f"cpm_{stem}_xt.png", title=f"CPM particles, {title} (N = {size})")
    text = (markdown_table(frame) + "\n\nObserved orders (least squares over the 3 finest levels, h = 1/N): "
            + ", ".join(f"{k} {v:.2f}" for k, v in shown.items()) + f"\n\n![L1]({ctx.figure_link(conv)}) "
            f"![profiles]({ctx.figure_link(prof)}) ![x-t]({ctx.figure_link(traj)})")
    return frame, orders, text


@register("cpm_burgers", report="cpm")
def burgers_study(ctx: StudyContext) -> StudyResult:
    """Seed "Linear Problem" and "Burger's Equation (1)-(2)": advection, u0 = -x, step, sine."""
    name = "cpm_burgers"
    fv_sizes = [50, 100, 200, 400, 800] + ([1600, 3200] if ctx.full else [])
    cases = {
        "advection": ({"cpm": [32, 64, 128, 256] + ([512, 1024] if ctx.full else []),
                       "upwind": fv_sizes, "vanleer": fv_sizes}, 1.0),
        "linear": ({"cpm": [5, 9, 17], "upwind": fv_sizes, "vanleer": fv_sizes}, 2.0),
        "step": ({"cpm": [5, 9, 17, 33], "upwind": fv_sizes, "vanleer": fv_sizes}, 2.0),
        "sine": ({"cpm": [32, 64, 128, 256] + ([512, 1024] if ctx.full else []),
                  "upwind": fv_sizes, "vanleer": fv_sizes}, 1.0),
    }
    md = [("CPM set-up: N uniform initial particles, add a midpoint particle where a gap exceeds "
           "2L/N, merge neighbours closer than L/(5N) whose values differ by at most 1 % of the data "
           "range (conservative merge), dt_max = L/(N max|f'|), steps cut at the first collision of "
           "two neighbours (shock formation); L1 norm of the interpolant on 20 000 midpoints. " + FV_NOTE)]
    checks: list[Check] = []
    tables = {}
    for case, (sizes, length) in cases.items():
        frame, orders, text = _section(ctx, f"burgers_{case}", f"{case}, t = {SCALAR_CASES[case].t_end:g}",
                                       lambda m, n, c=case, **kw: run_scalar_case(c, m, n, **kw), sizes)
        tables[case] = frame
        md.append(f"### {case}\n\n{SCALAR_CASES[case].description}\n\n{text}")
        if case == "advection":
            checks.append(Check(name, "advection: CPM observed order", orders["cpm"], 1.8, 2.2,
                                "particles translate exactly; the only error is linear interpolation of "
                                "the smooth part (order 2), jumps are carried by coincident pairs"))
            checks.append(Check(name, "advection: UD observed order", orders["upwind"], 0.3, 1.05,
                                "first-order scheme, below 1 with discontinuous data (theory 1/2 for jumps)"))
        if case == "linear":
            cpm = frame[frame.method == "cpm"]
            checks.append(Check(name, "u0 = -x: CPM max L1 over N", float(cpm.L1.max()), 0.0, 1e-12,
                                "linear data stay linear under Burgers and particles move exactly, so "
                                "the interpolant is exact up to round-off"))
            checks.append(Check(name, "u0 = -x: Van Leer observed order", orders["vanleer"], 1.6, 2.4,
                                "second-order MUSCL on smooth data"))
        if case == "step":
            c, text = _fewer_particles_checks(name, frame, "step")
            checks += c + [_shock_check(name, frame, "step", length)]
            md.append(text)
        if case == "sine":
            checks.append(Check(name, "sine: CPM observed order", orders["cpm"], 1.8, 2.3,
                                "exact characteristics + exact shock states from the ghost lines; the "
                                "error is the O(h^2) interpolation of the initial data"))
            checks.append(_shock_check(name, frame, "sine", length))
            mass = sine_mass_drift(sizes["cpm"][-1])
            jump = 2.0 * float(burgers_sine(np.array([0.5 - 1e-12]), 0.3)[0])
            checks.append(Check(name, "sine: |mass(t) - mass(0)| / ([u] x 1e-3)", mass / (jump * 1e-3),
                                0.0, 1.0, "a shock displaced by d changes the mass by [u] d; the target "
                                "d < 1e-3 thus bounds the drift by [u] 1e-3"))
            md.append(f"Mass drift of CPM (N = {sizes['cpm'][-1]}): |int u(t) - int u(0)| = {mass:.3e}.")
    md.append("Results table columns: size (final) counts all particles at the final time (shock particles "
              "included) for CPM and the cells for FV. CPU times: one thread, wall time of the solve "
              "(numba compiled beforehand).")
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM for scalar laws: advection and Burgers", "\n\n".join(md), checks,
                       tables, {"fv_sizes": fv_sizes})


@register("cpm_shocktubes", report="cpm")
def shock_tube_study(ctx: StudyContext) -> StudyResult:
    """Seed "Shock Tube Problem (1)-(3)" for the isothermal system."""
    name = "cpm_shocktubes"
    fv_sizes = [50, 100, 200, 400, 800] + ([1600, 3200] if ctx.full else [])
    sizes = {"cpm": [6, 11, 21], "upwind": fv_sizes, "vanleer": fv_sizes}
    md = [("Set-up: h_t + v h_x + v_x = 0, v_t + v v_x + h_x = 0 on [0, 1], jump at x = 0.5, t = 0.25 "
           "(no wave reaches an end), free ends. CPM: N particles per family on a uniform grid, "
           "add_spacing = 1/(N-1), merge_spacing = add_spacing/10 (equal values only), Heun steps at CFL 0.5 "
           "on add_spacing; the initial jump is split into one wave per family with the Riemann middle "
           "state (shock particle if Lax holds, otherwise a coincident pair that opens into the fan); "
           "after that, shock states come from the incoming invariants and Rankine-Hugoniot (Newton), "
           "and fans fill by midpoint additions. L1 = int |h - h_e| + |v - v_e| dx. " + FV_NOTE),
          ("Caveat: because the initial jump is split with the exact middle state and both invariants "
           "are piecewise linear in every wave, CPM is exact up to round-off on these Riemann problems; "
           "its errors below are round-off, so no CPM order is fitted.")]
    checks: list[Check] = []
    tables = {}
    for tube, states in SHOCK_TUBES.items():
        label = "({:g}, {:g} | {:g}, {:g})".format(*states)
        frame, orders, text = _section(ctx, tube, f"shock tube {label}, t = 0.25",
                                       lambda m, n, t=tube, **kw: run_shock_tube(t, m, n, **kw), sizes,
                                       labels=("h", "v"), fit_cpm=False, record_size=11)
        tables[tube] = frame
        md.append(f"### {tube} {label}\n\n{text}")
        c, text = _fewer_particles_checks(name, frame, tube)
        checks += c
        if any(s is not None for s in isothermal_riemann(*states, 0.5).shock_speeds):
            checks.append(_shock_check(name, frame, tube, 1.0))
        r = run_shock_tube(tube, "cpm", sizes["cpm"][-1])
        jump = abs(math.exp(states[0]) - math.exp(states[2])) + 1.0
        checks.append(Check(name, f"{tube}: CPM mass balance error / ([rho] 1e-3)",
                            abs(r.extra["mass_balance"]) / (jump * 1e-3), 0.0, 1.0,
                            "with constant end states d/dt int e^h = F_L - F_R exactly; a shock displaced "
                            "by d < 1e-3 (the position target) changes the mass by at most [rho] d"))
        checks.append(Check(name, f"{tube}: CPM momentum balance error / ([rho v] + [rho]) 1e-3",
                            abs(r.extra["momentum_balance"]) / (jump * 1e-3 * 2.0), 0.0, 1.0,
                            "same argument for the momentum e^h v (jump bounded by [rho] + [rho v])"))
        md.append(text + f" CPM mass balance {r.extra['mass_balance']:.2e}, momentum balance "
                  f"{r.extra['momentum_balance']:.2e} (N = {sizes['cpm'][-1]}).")
        ramp_sizes = [21, 41, 81] + ([161, 321] if ctx.full else [])
        ramp = ramp_table(tube, ctx.cases(ramp_sizes, f"shock {tube} ramp"))
        ramp_order = observed_order(1.0 / ramp["N (initial)"].to_numpy(dtype=float), ramp["L1"].to_numpy(), finest=3)
        md.append("Without the exact split (jump replaced by a linear ramp over 0.5 +- 1/(N-1); CPM must "
                  "form its shocks where particles cross; CPM transports invariants and is not conservative by "
                  "construction, so the mass balance is shown): observed order "
                  + f"{ramp_order:.2f}\n\n" + markdown_table(ramp))
        checks.append(Check(name, f"{tube}: CPM (ramp start) observed order", ramp_order, 0.8, float("inf"),
                            "the ramp data are O(h) from the Riemann data in L1 and the CPM adds no "
                            "larger error, so at least first order"))
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM for the isothermal system: shock tubes", "\n\n".join(md), checks,
                       tables, {"fv_sizes": fv_sizes})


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
    md.append(_nonlinear_valve(ctx, t_end))
    md.append(_finite_closure(ctx, checks, name, v0, t_end))
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM water hammer: valve closure", "\n\n".join(md), checks,
                       {"sudden": frame}, {"t_end": t_end, "v0": v0})


def _nonlinear_valve(ctx: StudyContext, t_end: float) -> str:
    links = []
    frames = []
    for v0 in ctx.cases([1e-3, 1e-1], "valve isothermal"):
        frame, results = valve_table([("cpm", 21)], v0=v0, t_end=t_end, system="isothermal")
        frames.append(frame.assign(v0=v0))
        path = plot_head_history(list(results.values()), ctx.figure_dir / f"cpm_valve_isothermal_{v0:g}.png",
                                 title=f"valve head, seed system, v0 = {v0:g}", scale=v0)
        links.append(f"![head]({ctx.figure_link(path)})")
    shock_run = run_valve("cpm", 11, v0=1e-1, system="isothermal", t_end=3.0, sample_interval=0.05, record=600)
    path = plot_trajectory(shock_run.trajectory, ctx.figure_dir / "cpm_valve_isothermal_xt.png",
                           title="CPM particles, seed system, v0 = 0.1 (t < 3)")
    links.append(f"![x-t]({ctx.figure_link(path)})")
    return ("### Sudden closure, the seed's (nonlinear) system, CPM N = 21\n\nCompared with the linear exact "
            "solution; the deviation is the nonlinearity (speeds v +- 1, a 1-shock at closure, fans at the "
            "reservoir), O(v0). No check: there is no exact nonlinear solution.\n\n"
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
        frame, orders, text = _section(ctx, case, f"{case}, t = 30", lambda m, n, r=runner, **kw: r(m, n, **kw),
                                       sizes, labels=("h", "v"), record_size=11, record_options={"t_end": 4.0})
        tables[case] = frame
        md.append(f"### {case}\n\n{text}")
        checks.append(Check(name, f"{case}: CPM observed order", orders["cpm"], 1.6, 2.4,
                            "second order: linear interpolation, Heun paths and the trapezoidal source"))
        if case == "forced":
            checks.append(Check(name, "forced: Van Leer observed order", orders["vanleer"], 1.6, 2.4,
                                "second-order MUSCL with second-order wall states on smooth data"))
            checks.append(Check(name, "forced: UD observed order", orders["upwind"], 0.8, 1.2,
                                "first-order upwind on smooth data"))
        else:
            md.append("The FV schemes reproduce the linear steady state exactly (their error is the decayed "
                      "transient), so no FV order is fitted; CPM re-interpolates the profile at the walls "
                      "and keeps an O(h^2) error.")
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM water hammer with friction: start-up and periodic forcing",
                       "\n\n".join(md), checks, tables, {"cpm_sizes": cpm_sizes, "fv_sizes": fv_sizes})

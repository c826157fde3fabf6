"""Verification study of the CPM for the isothermal system: the seed's shock tubes (Hwang's slides "Shock
Tube Problem (1)-(3)") against the exact Riemann solution and the UD and Van Leer schemes, from the
exactly split jump and from ramp data, where CPM has to form its shocks itself.

Ramp start: the jump is replaced by a linear ramp over ``0.5 +- w``. Those data are ``O(w)`` from the
Riemann data in L1, and by the L1 stability of the system so is their exact solution: its shock is
displaced (the ramp carries a different mass and momentum than the jump, ``int e^h`` of a ramp in
``h`` is not that of the jump) and its fan is not centred at 0.5. Against the Riemann solution any
solver of the ramp data is therefore at best first order in ``w``, whatever its own accuracy; the
study measures this offset with a reference of the same data (Van Leer on many cells) and compares
CPM with both.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow.cases.cpm_smooth import HUMP, HUMP_LAST_TIME, hump_breaking, hump_reference, run_hump  # noqa: E402
from partflow.cases.cpm_systems import SHOCK_TUBES, ramp_table, run_shock_tube  # noqa: E402
from partflow.convergence import observed_order  # noqa: E402
from partflow.exact import isothermal_riemann  # noqa: E402
from partflow.exact.independent import isothermal_riemann_by_velocity  # noqa: E402
from partflow.verification.framework import (  # noqa: E402
    Check,
    Kind,
    StudyContext,
    StudyResult,
    checks_table,
    markdown_table,
    observation,
    register,
)
from partflow.verification.studies.cpm_common import (  # noqa: E402
    FV_NOTE,
    case_section,
    fewer_particles_checks,
    fv_order_checks,
    independent_rh_check,
    shock_check,
    shock_residual_checks,
)

FIXED_WIDTH = 0.05


def _reference_cells(ctx: StudyContext) -> int:
    return 8000 if ctx.full else 1600


#: Split jumps: CPM is exact up to round-off (the caveat above); a band of 1e4 eps (1 + max|state|)
#: covers the round-off of the states, speeds and the piecewise quadrature over a few hundred steps.
SPLIT_ROUND_OFF = 1e4 * float(np.finfo(float).eps)
SPLIT_WHY = ("the jump is split with the exact middle state, kinds and speeds and every invariant is piecewise linear "
             "in each wave, so CPM is exact up to round-off: 1e4 eps (1 + max|state|) covers the ulps of states, "
             "speeds and the Gauss-Legendre pieces over the run; a shock displaced by d adds [h] d + [v] d")


@register("cpm_shocktubes", report="cpm")
def shock_tube_study(ctx: StudyContext) -> StudyResult:
    """Seed "Shock Tube Problem (1)-(3)" for the isothermal system."""
    name = "cpm_shocktubes"
    fv_sizes = [50, 100, 200, 400, 800] + ([1600, 3200] if ctx.full else [])
    sizes = {"cpm": [6, 11, 21], "upwind": fv_sizes, "vanleer": fv_sizes}
    md = [("Set-up: h_t + v h_x + v_x = 0, v_t + v v_x + h_x = 0 on [0, 1], jump at x = 0.5, t = 0.25 "
           "(no wave reaches an end), free ends. CPM: N particles per family on a uniform grid, "
           "add_spacing = 1/(N-1), merge_spacing = add_spacing/10 (equal values only), Heun steps at CFL 0.5 "
           "on add_spacing; the initial jump is split into one wave per family with the exact Riemann "
           "solution's middle state, wave kinds and shock speeds (a shock particle for a shock, a coincident "
           "pair that opens into the fan for a rarefaction); after that, shock states come from the incoming "
           "invariants and Rankine-Hugoniot (Newton), and fans fill by midpoint additions. L1 = int |h - h_e| "
           "+ |v - v_e| dx, for CPM integrated piecewise (Gauss-Legendre) between the break points of both "
           "solutions (every particle and shock, every exact shock and fan edge), so that a shock displaced "
           "by d counts [h] d + [v] d however small d is. " + FV_NOTE),
          ("Caveat: because the initial jump is split with the exact middle state and both invariants "
           "are piecewise linear in every wave, CPM is exact up to round-off on these Riemann problems; "
           "its errors below are round-off, so no CPM order is fitted. The exact solution is not circular: "
           "it is checked below against a second solver built differently (partflow.exact.independent: "
           "middle velocity by bisection, wave kinds by Lax's test, speeds from the mass balance), and "
           "tests/property/test_exact_independent.py sweeps h in [-5, 50], v in [-5, 5].")]
    checks: list[Check] = []
    tables = {}
    runs: list = []
    for tube, states in SHOCK_TUBES.items():
        checks.append(_independent_exact_check(name, tube, states))
        label = "({:g}, {:g} | {:g}, {:g})".format(*states)
        frame, orders, text = case_section(ctx, tube, f"shock tube {label}, t = 0.25",
                                           lambda m, n, t=tube, **kw: run_shock_tube(t, m, n, **kw), sizes,
                                           labels=("h", "v"), fit_cpm=False, record_size=11, collect=runs)
        tables[tube] = frame
        md.append(f"### {tube} {label}\n\n{text}")
        cpm = frame[frame.method == "cpm"]
        bound = SPLIT_ROUND_OFF * (1.0 + max(abs(x) for x in states))
        checks.append(Check(name, f"{tube}: CPM max L1 over N (split jump)", float(cpm.L1.max()), 0.0, bound,
                            SPLIT_WHY))
        smooth_part = "rarefaction" in isothermal_riemann(*states).wave_kinds  # else shocks only: no ratio
        checks += fv_order_checks(name, tube, orders, "jumps", frame=frame if smooth_part else None)
        c, text = fewer_particles_checks(name, frame, tube)
        checks += c
        if any(s is not None for s in isothermal_riemann(*states, 0.5).shock_speeds):
            checks.append(shock_check(name, frame, tube, 1.0))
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
        md.append(_ramp_section(ctx, name, tube, checks, runs))
    md.append(_fixed_width_section(ctx, runs))
    md.append(_hump_section(ctx, name, checks, runs))
    checks += shock_residual_checks(name, runs, "shock tubes (split and ramp starts)")
    checks += independent_rh_check(name, runs, "shock tubes (split and ramp starts)")
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM for the isothermal system: shock tubes", "\n\n".join(md), checks,
                       tables, {"fv_sizes": fv_sizes})


def _independent_exact_check(name: str, tube: str, states: tuple[float, float, float, float]) -> Check:
    """The exact middle state against the second solver, in units of its round-off."""
    first = isothermal_riemann(*states)
    second = isothermal_riemann_by_velocity(*states)
    tol = 64 * float(np.finfo(float).eps) * (1.0 + sum(abs(s) for s in states))
    gap = max(abs(first.h_star - second["h_star"]), abs(first.v_star - second["v_star"]))
    kinds = first.wave_kinds == second["kinds"]
    return Check(name, f"{tube}: exact middle state vs independent solver / (64 eps (1 + |data|)), kinds agree",
                 gap / tol if kinds else float("inf"), 0.0, 1.0,
                 "two solvers that share no part (head by Brent vs velocity by bisection; kinds by the heads vs "
                 "Lax's test) agree to round-off, or the exact reference CPM is judged by is wrong")


def _ramp_section(ctx: StudyContext, name: str, tube: str, checks: list[Check], runs: list) -> str:
    """Ramp start with half-width 1/(N-1): errors against the Riemann solution and against the
    reference of the same data; the first-order check and the shock-position targets."""
    cells = _reference_cells(ctx)
    sizes = [21, 41, 81] + ([161, 321] if ctx.full else [])
    ramp = ramp_table(tube, ctx.cases(sizes, f"shock {tube} ramp"), reference_cells=cells, collect=runs)
    order = observed_order(1.0 / ramp["N (initial)"].to_numpy(dtype=float), ramp["L1"].to_numpy(), finest=3)
    last = ramp.iloc[-1]
    n = int(last["N (initial)"])
    own = run_shock_tube(tube, "vanleer", cells).l1  # the reference scheme's own error on the jump data
    ratio = last["reference L1"] / last["L1 vs reference"]
    text = (f"Ramp start (jump replaced by a linear ramp over 0.5 +- 1/(N-1); CPM forms its shocks where "
            f"particles of one family cross; reference: Van Leer on {cells} cells from the same ramp data, whose "
            f"own L1 error on the jump data is {own:.3e}; CPM transports invariants and is not conservative by "
            f"construction, so the balances are shown): observed order against the Riemann solution {order:.2f}. "
            f"At N = {n} the reference differs from the Riemann solution by L1 = {last['reference L1']:.3e} (the "
            f"data offset, plus the reference's own error) and CPM differs from the reference by "
            f"{last['L1 vs reference']:.3e} (CPM's error plus the reference's): the data offset is {ratio:.2g} "
            "times that" + (", so the first order against the Riemann solution is the data's." if ratio > 3.0
                            else "; the reference is too coarse to separate the two here."))
    if last["shocks"]:
        text += (f" The reference's shock lies {last['reference shock offset']:.3e} from the Riemann shock, "
                 f"CPM's {last['shock position error']:.3e} from it and {last['shock error vs reference']:.3e} "
                 "from the reference's.")
    checks.append(Check(name, f"{tube}: CPM (ramp start) observed order", order, 0.8, float("inf"),
                        "the ramp data are O(h) from the Riemann data in L1 and the CPM adds no "
                        "larger error, so at least first order"))
    if last["shocks"]:
        offset = float(last["reference shock offset"])
        checks.append(observation(
            name, f"{tube}: CPM (ramp start) shock position error vs Riemann / L (finest)",
            float(last["shock position error"]),
            "not a check of CPM: the Riemann solution is not the solution of the ramp data, whose shock lies "
            f"{offset:.3g} from the Riemann shock at N = {n} (the reference's offset, O(ramp width) = O(1/N)); "
            "whether this distance is below 1e-3 measures the ramp width, not CPM. The issue's 1e-3 target is "
            "judged in the next row against the solution of the data CPM was given"))
        checks.append(Check(name, f"{tube}: CPM (ramp start) shock position error vs reference / L (finest)",
                            float(last["shock error vs reference"]), 0.0, 1e-3,
                            f"issue target against the solution of the data CPM was given, approximated by Van "
                            f"Leer on {cells} cells, which locates its shock to about half a cell "
                            f"({0.5 / cells:.2g}, below the band, so the reference can judge it)",
                            kind=Kind.TARGET))
    return text + "\n\n" + markdown_table(ramp)


def _fixed_width_section(ctx: StudyContext, runs: list) -> str:
    """tube1 from a ramp of fixed half-width: CPM against the reference of those data as N grows."""
    cells = _reference_cells(ctx)
    sizes = [21, 41, 81] + ([161, 321] if ctx.full else [])
    frame = ramp_table("tube1", ctx.cases(sizes, "shock tube1 fixed ramp"), reference_cells=cells,
                       fixed_width=FIXED_WIDTH, collect=runs)
    columns = ["N (initial)", "size (final)", "L1", "shock position error", "L1 vs reference",
               "shock error vs reference", "mass balance", "momentum balance", "CPU s"]
    return (f"### tube1 from a ramp of fixed half-width {FIXED_WIDTH:g}\n\nWith the data fixed, the error "
            "against the Riemann solution stalls at the data offset while CPM approaches the reference "
            f"(Van Leer, {cells} cells, same data) until the reference's own error dominates:\n\n"
            + markdown_table(frame[columns]))


def _hump_section(ctx: StudyContext, name: str, checks: list[Check], runs: list) -> str:
    """A smooth hump that steepens into a 2-shock: CPM against the exact simple wave before breaking
    (order check), against a fine Van Leer reference after it (order check when the reference is
    sharp enough)."""
    t_b = hump_breaking()
    t_before = 0.7 * t_b
    fv_sizes = [100, 200, 400] + ([800] if ctx.full else [])
    sizes = {"cpm": [21, 41, 81] + ([161, 321] if ctx.full else []), "upwind": fv_sizes, "vanleer": fv_sizes}
    frame, orders, text = case_section(ctx, "hump_smooth", f"hump, t = {t_before:.4g} (before breaking)",
                                       lambda m, n, **kw: run_hump(m, n, t_end=t_before, **kw), sizes,
                                       labels=("h", "v"), record_size=21, collect=runs)
    checks.append(Check(name, "hump before breaking: CPM observed order", orders["cpm"], 1.6, 2.4,
                        "w- stays 0 and the w+ particles move on the exact straight characteristics, so the "
                        "only error is the linear interpolation of the smooth w+ between particles (and the "
                        "midpoint additions, which freeze an O(h^2) interpolation error): order 2"))
    checks += fv_order_checks(name, "hump before breaking", orders, "smooth", frame=frame)
    cells = 12_800 if ctx.full else 6400
    reference = hump_reference(cells, HUMP_LAST_TIME)
    coarse = hump_reference(cells // 2, HUMP_LAST_TIME)
    grid = (np.arange(200_000) + 0.5) / 200_000
    uncertainty = float(np.mean(np.abs(np.array(reference(grid, 0.0)) - np.array(coarse(grid, 0.0))).sum(axis=0)))
    after = []
    for n in ctx.cases([16, 21, 41, 81] + ([161] if ctx.full else []), "hump after breaking"):
        r = run_hump("cpm", n, t_end=HUMP_LAST_TIME, reference=reference)
        runs.append(r)
        after.append({"N (initial)": n, "size (final)": r.size, "L1 vs reference": r.l1,
                      "shocks": len(r.shock_positions), "CPU s": r.cpu_seconds})
    table = pd.DataFrame(after)
    # only the levels whose difference from the reference exceeds 3x the reference's uncertainty can
    # tell CPM's error; the order is fitted over the 3 finest of those
    usable = table[table["L1 vs reference"] > 3.0 * uncertainty]
    order = (observed_order(1.0 / usable["N (initial)"].to_numpy(dtype=float), usable["L1 vs reference"].to_numpy(),
                            finest=3) if len(usable) >= 2 else float("nan"))
    levels = ", ".join(str(n) for n in usable["N (initial)"].tail(3))
    why = ("after breaking the 2-shock forms where w+ particles cross and takes its states from Rankine-Hugoniot; "
           "its position is then O(h) (a jump [u] displaced by O(h) costs O(h) in L1) and the smooth parts stay "
           "O(h^2), so at least first order against the solution; the reference (Van Leer, "
           f"{cells} cells) differs from the one on {cells // 2} cells by {uncertainty:.2e} in L1, its "
           "uncertainty")
    if len(usable) >= 3:
        checks.append(Check(name, "hump after breaking: CPM observed order against the reference", order, 0.8,
                            float("inf"), why + f"; fitted over N = {levels}, the finest levels whose difference "
                            "exceeds 3x that uncertainty"))
    else:
        checks.append(observation(name, "hump after breaking: CPM observed order against the reference", order,
                                  why + "; fewer than 3 levels differ from it by more than 3x that uncertainty "
                                  "(the reference is too coarse to judge the order)"))
    return (f"### Smooth hump steepening into a shock\n\nData h = v = w+ = A (1 - ((x - c)/s)^2)^4 on "
            f"|x - c| < s (0 outside), A = {HUMP['amplitude']}, c = {HUMP['centre']}, s = {HUMP['half_width']}, "
            f"so w- = 0: a 2-simple wave, exact before it breaks at t_b = {t_b:.5g} "
            "(partflow.exact.simple_wave, characteristics solved by bisection). Before breaking, t = "
            f"{t_before:.4g}:\n\n{text}\n\nAfter breaking, t = {HUMP_LAST_TIME}: CPM against Van Leer on "
            f"{cells} cells (uncertainty {uncertainty:.2e}, its difference from {cells // 2} cells); observed "
            f"order {order:.2f} over N = {levels}.\n\n" + markdown_table(table))

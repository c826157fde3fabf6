"""Verification study of CPM for the LWR traffic model (Hwang's slide "Traffic flow (LWR model)", issue 19 item 3):
the seed's sine density before and after it breaks, red to green (queue release and clearing time) and green to
red (a shock running upstream), against the exact solutions of :mod:`partflow.exact.traffic` (characteristics and
Lax-Oleinik, no CPM or Burgers code) and beside the UD and Van Leer finite-volume schemes; and two junctions (a
diverge with a split ratio, a merge) against the node's closed-form fluxes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow.cases.cpm_traffic import (  # noqa: E402
    LAW,
    LIGHT,
    RED,
    SINE,
    TRAFFIC_CASES,
    light_clearing,
    run_traffic_case,
    sine_breaking,
    sine_particle_error,
    traffic_cpm,
)
from partflow.cases.cpm_traffic_junctions import JUNCTION_CASES, T_END, run_junction  # noqa: E402
from partflow.convergence import observed_order  # noqa: E402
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
from partflow.verification.studies.cpm_common import FV_NOTE, case_section, fv_order_checks  # noqa: E402

STUDY = "cpm_traffic"
ROUND_OFF = 1e-12
ROUND_OFF_WHY = ("piecewise-constant data: every particle and the shock move on straight lines at speeds computed "
                 "from constant states, so CPM is exact up to round-off (1e-12 on densities of order 1 and domains of "
                 "length 3 to 8)")


def mapping_check() -> Check:
    """Rankine-Hugoniot speed of density jumps against the Burgers speed of the mapped states, over a grid."""
    rho = np.linspace(0.0, LAW.rho_max, 41)
    worst = 0.0
    for left in rho:
        for right in rho[rho != left]:
            w_left, w_right = LAW.characteristic_speed(np.array([left, right]))
            worst = max(worst, abs(LAW.shock_speed(left, right) - 0.5 * (w_left + w_right)))
    return Check(STUDY, "max |(f(rho_L) - f(rho_R))/(rho_L - rho_R) - (w_L + w_R)/2| over 41^2 - 41 jumps", worst,
                 0.0, 1e-14, "w = f'(rho) is affine in rho and the LWR law is -(rho_max/(2 u_max)) times Burgers' law "
                 "for w, so both speeds are u_max (1 - (rho_L + rho_R)/rho_max); round-off of a few ulps of u_max")


def sine_before_breaking(ctx: StudyContext, sizes: list[int]) -> tuple[list[Check], str]:
    """Exactness at the particles before t_b, t_b and its place to one step, and the default merge's effect."""
    t_b, x_b = SINE.breaking()
    times = [0.5 * t_b, 0.9 * t_b, 0.99 * t_b]
    errors = {n: sine_particle_error(n, times) for n in ctx.cases(sizes, "traffic sine before t_b")}
    breaks = {n: sine_breaking(n) for n in sizes}
    merged = sine_particle_error(sizes[-1], times, merge_jump=None)
    rows = [{"N": n, "max particle error": errors[n], "t_b CPM": breaks[n]["t_b"],
             "(t_b CPM - t_b)/dt_max": (breaks[n]["t_b"] - t_b) / breaks[n]["dt_max"],
             "(x_b CPM - x_b)/h": (breaks[n]["x_b"] - x_b) / breaks[n]["h"]} for n in sizes]
    checks = [
        Check(STUDY, "sine: max |rho_p - rho(x_p, t)| at the particles, t = 0.5, 0.9, 0.99 t_b, all N",
              max(errors.values()), 0.0, 1e-8, "issue target: below 1e-8 before t_b; measured at the particles, "
              "whose values CPM carries exactly along exact paths (x += w dt with w constant) while no gap opens past "
              "the addition spacing and no merge averages two values", Kind.TARGET),
        Check(STUDY, "sine: max |t_b CPM - t_b| / dt_max over N",
              max(abs(b["t_b"] - t_b) / b["dt_max"] for b in breaks.values()), 0.0, 1.0,
              "issue target: t_b to one step; CPM's first shock forms where its first two particles meet (the step "
              "is cut there), at t_b (pi h/sin(pi h)) for the pair at x_L, x_L + h", Kind.TARGET),
        Check(STUDY, "sine: max |x_b CPM - x_b| / h over N",
              max(abs(b["x_b"] - x_b) / b["h"] for b in breaks.values()), 0.0, 1.0,
              "the first shock particle is put midway between the two particles that meet, which straddle the "
              "breaking place: within one initial spacing h of it"),
        observation(STUDY, f"sine: max particle error before t_b with the default merges (1 % of the range), "
                           f"N = {sizes[-1]}", merged,
                    "the set-up merges only equal values; with the Burgers studies' 1 % merge criterion neighbours in "
                    "the steepening front merge before t_b (their mean is not the exact value), shown for the record"),
    ]
    text = (f"Breaking: t_b = {t_b:.15g} at x_b = {x_b:.15g} (foot x_L). Particle errors before t_b and CPM's "
            "breaking time (creation of its first shock particle, found by bisection of the step in which it "
            "appears; dt_max = h/u_max):\n\n" + markdown_table(pd.DataFrame(rows)))
    return checks, text


def shock_convergence(sizes: list[int]) -> tuple[list[Check], str]:
    """The sine's shock after breaking (t = 0.5) against the Lax-Oleinik position, and its fitted order."""
    case = TRAFFIC_CASES["sine"]
    exact = SINE.shock_position(case.t_end)
    errors = []
    for n in sizes:
        solver = traffic_cpm(case, n)
        solver.advance(case.t_end)
        errors.append(min(abs(x - exact) for x, _, _ in solver.shocks()))
    h = np.array([1.0 / (n - 1) for n in sizes])
    order = observed_order(h, np.array(errors), finest=3)
    text = (f"Shock of the sine at t = {case.t_end:g}: exact x_s = {exact:.15g} (Lax-Oleinik); CPM errors "
            + ", ".join(f"N = {n}: {e:.3e}" for n, e in zip(sizes, errors, strict=True))
            + f"; least-squares order over the 3 finest: {order:.2f}.")
    return [Check(STUDY, "sine: CPM shock position order after breaking (3 finest N)", order, 1.0, float("inf"),
                  "issue target: the shock position converges at least at first order", Kind.TARGET)], text


def fan_integral(low: float, high: float, t: float) -> float:
    """``int_low^high rho_max/2 (1 - x/(u_max t)) dx``, the queue's fan between two places."""
    def primitive(x: float) -> float:
        return 0.5 * LAW.rho_max * (x - x * x / (2.0 * LAW.u_max * t))
    return primitive(high) - primitive(low)


def light_checks(sizes: list[int]) -> tuple[list[Check], str]:
    """Clearing time two ways, and the vehicle balance of the release."""
    t_c = LIGHT.clearing_time
    runs = {n: light_clearing(n) for n in sizes}
    finest = runs[sizes[-1]]
    t_end = TRAFFIC_CASES["light"].t_end
    exact_tail = LIGHT.tail(t_end)
    residual = max(abs(r["vehicles_end"] - r["vehicles_start"] - fan_integral(r["tail_end"], exact_tail, t_end))
                   for r in runs.values())
    checks = [
        Check(STUDY, f"light: |t_c CPM (tail at the light) / t_c - 1|, N = {sizes[-1]}",
              abs(finest["by_tail"] / t_c - 1.0), 0.0, 0.01,
              "issue target: clearing time within 1 %; t_c = 4 L/u_max, the last car (the queue's tail, a shock) "
              "reaches the light", Kind.TARGET),
        Check(STUDY, f"light: |t_c CPM (vehicle counts) / t_c - 1|, N = {sizes[-1]}",
              abs(finest["by_count"] / t_c - 1.0), 0.0, 0.01,
              "issue target: clearing time within 1 %, here from the vehicles still behind the light and the flux "
              "through it", Kind.TARGET),
        Check(STUDY, "light: max |N(t) - N(0) - (fan between CPM's and the exact tail)| over N", residual, 0.0,
              ROUND_OFF, "no vehicle enters (rho = 0 at x_L) or leaves (the fan's front stays inside); the CPM "
              "interpolant is exact (constant states, the linear fan) except between its tail and the exact one, so "
              "the count changes by the fan's vehicles there and by round-off otherwise"),
        Check(STUDY, "light: vehicles at t = 0 / (rho_max L)", runs[sizes[-1]]["vehicles_start"] / LIGHT.vehicles,
              1.0 - ROUND_OFF, 1.0 + ROUND_OFF, "the queue's particles start exactly on its ends"),
    ]
    rows = [{"N": n, "t_c by tail": r["by_tail"], "t_c by counts": r["by_count"], "tail at t = 5": r["tail_end"],
             "N(t) - N(0)": r["vehicles_end"] - r["vehicles_start"], "particles (final)": r["particles"]}
            for n, r in runs.items()]
    text = (f"Clearing time t_c = 4 L/u_max = {t_c:g} (the issue's target is judged at the finest N; the table "
            f"shows every N); exact tail at t = {t_end:g}: {exact_tail:.15g}.\n\n"
            + markdown_table(pd.DataFrame(rows)))
    return checks, text


def junction_checks(sizes: list[int]) -> tuple[list[Check], str]:
    """Node fluxes of CPM (from its vehicle counts) against the closed-form Riemann solver, and the balances."""
    checks, rows = [], []
    for name, case in JUNCTION_CASES.items():
        runs = [run_junction(name, n) for n in sizes]
        gamma = runs[0]["gamma"]
        incoming = len(case.incoming)
        checks += [
            Check(STUDY, f"junction {name}: max |Gamma CPM - Gamma| over roads and N", max(
                float(np.max(np.abs(r["gamma_cpm"] - r["gamma"]))) for r in runs), 0.0, ROUND_OFF,
                "issue target: fluxes to 1e-12 of the closed-form values; CPM's flux through the node is read from "
                "its vehicle count on each road, exact because every road holds one Riemann problem of constant "
                "states", Kind.TARGET),
            Check(STUDY, f"junction {name}: |sum Gamma_in - sum Gamma_out| (closed form)",
                  abs(float(gamma[:incoming].sum() - gamma[incoming:].sum())), 0.0, 1e-15,
                  "the node's fluxes conserve vehicles by construction (split ratios summing to 1; a merge's outflow "
                  "the sum of its inflows); round-off of a few ulps of the capacity 0.25"),
            Check(STUDY, f"junction {name}: max |total vehicles change - t (outer inflow - outflow)| over N",
                  max(abs(float(r["total"][0])) for r in runs), 0.0, ROUND_OFF,
                  "issue target: total vehicles conserved to 1e-12 (the node terms cancel; the far ends keep their "
                  "initial states up to t = 0.5)", Kind.TARGET),
        ]
        rows += [{"case": name, "road": k + 1, "in/out": "in" if k < incoming else "out", "Gamma": gamma[k],
                  "rho at node": runs[-1]["rho_node"][k], "Gamma CPM - Gamma": runs[-1]["gamma_cpm"][k] - gamma[k]}
                 for k in range(gamma.size)]
    text = ("Junctions (Coclite, Garavello & Piccoli 2005; partflow.systems.traffic_junctions), roads of length 1, "
            f"t = {T_END:g}, N = {', '.join(map(str, sizes))} particles per road: "
            + "; ".join(c.description for c in JUNCTION_CASES.values()) + ".\n\n" + markdown_table(pd.DataFrame(rows)))
    return checks, text


@register("cpm_traffic", report="cpm")
def traffic_study(ctx: StudyContext) -> StudyResult:
    """Seed "Traffic flow (LWR model)": sine density (breaking, shock), red-to-green queue, green-to-red shock,
    a diverge and a merge."""
    fv_sizes = [100, 200, 400, 800] + ([1600, 3200] if ctx.full else [])
    cpm_sizes = [17, 33, 65, 129] + ([257, 513] if ctx.full else [])
    shock_sizes = [129, 257, 513, 1025] + ([2049, 4097] if ctx.full else [])
    t_b, _ = SINE.breaking()
    md = [("Greenshields flux f = u_max rho (1 - rho/rho_max), u_max = rho_max = 1. CPM: the Burgers CPM on "
           "w = f'(rho) (same shocks: the derivation is in partflow.systems.traffic), N uniform initial particles "
           "(spacing h = L/(N-1)), a midpoint particle where a gap exceeds 2h, merges only of equal values (within "
           "h/5), dt_max = h/u_max, steps cut where two particles meet; boundaries: a density entering at an end "
           "becomes a Burgers inflow of w, otherwise free. L1 of the density: CPM interpolant integrated "
           "piecewise between the break points of both solutions; FV on cell centres. " + FV_NOTE
           + " Boundary densities enter the FV runs as Dirichlet ghosts, otherwise transmissive."), ]
    checks: list[Check] = [mapping_check()]
    tables = {}
    c, text = sine_before_breaking(ctx, sorted({*cpm_sizes, 257, 1025}))
    checks += c
    md.append("### sine before breaking\n\n" + TRAFFIC_CASES["sine"].description + "\n\n" + text)
    sections = {
        "sine_before": ("sine", 0.9 * t_b, f"sine, t = 0.9 t_b = {0.9 * t_b:.4g}"),
        "sine": ("sine", None, "sine, t = 0.5 (after breaking)"),
        "light": ("light", None, "red to green, t = 5"),
        "red": ("red", None, "green to red, t = 2"),
    }
    for stem, (case, t_end, title) in sections.items():
        sizes = {"cpm": cpm_sizes, "upwind": fv_sizes, "vanleer": fv_sizes}
        frame, orders, text = case_section(
            ctx, f"traffic_{stem}", title,
            lambda m, n, c=case, t=t_end, **kw: run_traffic_case(c, m, n, t_end=t, **kw), sizes,
            labels=("rho",), fit_cpm=stem != "red")
        tables[stem] = frame
        md.append(f"### {title}\n\n{TRAFFIC_CASES[case].description}\n\n{text}")
        if stem == "sine_before":
            checks.append(Check(STUDY, "sine before t_b: CPM L1 order", orders["cpm"], 1.6, 2.4,
                                "exact values at the particles; the error is the O(h^2) linear interpolation between "
                                "them (20 % allowance for a three-level fit)"))
            # the exact density has a kink on the first characteristic x = u_max t (slope 0 of the empty road
            # entering at x_L against the sine's pi u_max): the FV orders of a kink
            checks += fv_order_checks(STUDY, "sine before t_b", orders, "kink", frame=frame)
        if stem == "sine":
            checks.append(observation(STUDY, "sine after t_b: CPM L1 order", orders["cpm"],
                                      "dominated by the shock's displacement times its jump, judged through the "
                                      "shock position order below"))
            checks += fv_order_checks(STUDY, "sine after t_b", orders, "jumps", frame=frame)
            c, text = shock_convergence(shock_sizes)
            checks += c
            md.append(text)
        if stem == "light":
            checks.append(Check(STUDY, "light: CPM L1 order", orders["cpm"], 1.6, 2.4,
                                "the fan and the constant states are exact; only the tail's path is integrated "
                                "(Heun, second order, dt proportional to h), and the L1 error is the fan's density "
                                "times the tail's displacement"))
            checks += fv_order_checks(STUDY, "light", orders, "jumps", frame=frame)
            c, text = light_checks(cpm_sizes)
            checks += c
            md.append(text)
        if stem == "red":
            cpm = frame[frame.method == "cpm"]
            checks.append(Check(STUDY, "red: CPM max L1 over N", float(cpm.L1.max()), 0.0, ROUND_OFF, ROUND_OFF_WHY))
            checks.append(Check(STUDY, "red: CPM max shock position error over N",
                                float(cpm["shock position error"].max()), 0.0, ROUND_OFF, ROUND_OFF_WHY))
            checks += fv_order_checks(STUDY, "red", orders, "jumps")  # shocks only: no accuracy ratio
            balance = []
            for n in cpm_sizes:
                r = run_traffic_case("red", "cpm", n)
                balance.append(abs(r.extra["vehicles_end"] - r.extra["vehicles_start"]
                                   - TRAFFIC_CASES["red"].t_end * float(LAW.flux(np.array([RED.rho_0]))[0])))
            checks.append(Check(STUDY, "red: max |N(t) - N(0) - t f(rho_0)| over N", max(balance), 0.0, ROUND_OFF,
                                "vehicles enter at x_L with the flux f(rho_0) and none pass the red light (f(rho_max) "
                                "= 0), so the count grows by t f(rho_0); " + ROUND_OFF_WHY))
    c, text = junction_checks(cpm_sizes)
    checks += c
    md.append("### junctions\n\n" + text)
    md.append("Results table columns: size (final) counts all particles at the final time (shock particles included) "
              "for CPM and the cells for FV.")
    md.append(checks_table(checks))
    return StudyResult(STUDY, "cpm", "CPM for LWR traffic: sine, red to green, green to red", "\n\n".join(md), checks,
                       tables, {"fv_sizes": fv_sizes, "cpm_sizes": cpm_sizes, "shock_sizes": shock_sizes})

"""Verification study of the characteristic particle method for scalar laws (Hwang's slides "Linear
Problem" and "Burger's Equation (1)-(2)"): advection, u0 = -x, the step and the sine against their
exact solutions and against the UD and Van Leer finite-volume schemes, plus two shocks that merge
(``u0 = 2 | 1.6 | 0``, exact solution from the Rankine-Hugoniot speeds). The system studies are in
``cpm_shocktubes``, ``cpm_water_hammer`` and ``cpm_interactions``; shared helpers in ``cpm_common``."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from partflow.cases.cpm_scalar import SCALAR_CASES, run_scalar_case, sine_mass_drift  # noqa: E402
from partflow.exact import burgers_sine  # noqa: E402
from partflow.verification.framework import Check, StudyContext, StudyResult, checks_table, register  # noqa: E402
from partflow.verification.studies.cpm_common import (  # noqa: E402
    FV_NOTE,
    case_section,
    fewer_particles_checks,
    fv_order_checks,
    shock_check,
    shock_residual_checks,
)

MERGE_WHY = ("piecewise-constant data: every particle and shock moves on a straight line, the two shocks merge "
             "where their paths cross (the step is cut there) and go on with the Rankine-Hugoniot speed of the "
             "outer states, so CPM is exact up to round-off (1e-12 on values of order 1 and a domain of length 3)")


def merge_checks(study: str, frame, runs: list) -> list[Check]:
    """The merging shocks: CPM's L1, shock position and mass balance at every N are exact to round-off."""
    case = SCALAR_CASES["merge"]
    cpm = frame[frame.method == "cpm"]
    inflow, outflow = case.initial(np.array([case.x_left, case.x_right]))
    # the ends keep their initial states up to t_end (the merged shock is at 1.35 < x_right); f = u^2/2
    expected = case.t_end * 0.5 * (inflow ** 2 - outflow ** 2)
    balance = max(abs(r.extra["mass_change"] - expected) for r in runs)
    return [
        Check(study, "merge: CPM max L1 over N", float(cpm.L1.max()), 0.0, 1e-12, MERGE_WHY),
        Check(study, "merge: CPM max shock position error over N", float(cpm["shock position error"].max()),
              0.0, 1e-12, MERGE_WHY),
        Check(study, "merge: CPM max |mass(t) - mass(0) - t (f(u_in) - f(u_out))| over N", balance, 0.0, 1e-12,
              "conservation: the mass changes only by the boundary fluxes f(2) = 2 in and f(0) = 0 out; "
              + MERGE_WHY),
    ]


@register("cpm_burgers", report="cpm")
def burgers_study(ctx: StudyContext) -> StudyResult:
    """Seed "Linear Problem" and "Burger's Equation (1)-(2)": advection, u0 = -x, step, merging shocks, sine."""
    name = "cpm_burgers"
    fv_sizes = [50, 100, 200, 400, 800] + ([1600, 3200] if ctx.full else [])
    cases = {
        "advection": ({"cpm": [32, 64, 128, 256] + ([512, 1024] if ctx.full else []),
                       "upwind": fv_sizes, "vanleer": fv_sizes}, 1.0),
        "linear": ({"cpm": [5, 9, 17], "upwind": fv_sizes, "vanleer": fv_sizes}, 2.0),
        "step": ({"cpm": [5, 9, 17, 33], "upwind": fv_sizes, "vanleer": fv_sizes}, 2.0),
        "merge": ({"cpm": [5, 9, 17, 33, 65, 129], "upwind": fv_sizes, "vanleer": fv_sizes}, 3.0),
        "sine": ({"cpm": [32, 64, 128, 256] + ([512, 1024] if ctx.full else []),
                  "upwind": fv_sizes, "vanleer": fv_sizes}, 1.0),
    }
    md = [("CPM set-up: N uniform initial particles, add a midpoint particle where a gap exceeds "
           "2L/N, merge neighbours closer than L/(5N) whose values differ by at most 1 % of the data "
           "range (conservative merge), dt_max = L/(N max|f'|), steps cut at the first meeting of "
           "two regular neighbours (shock formation) or of two adjacent shocks (merge at the crossing of "
           "their paths; a shock passing a regular particle absorbs it without a cut); L1 norm of the "
           "interpolant integrated piecewise (Gauss-Legendre) between the break points of both solutions "
           "(particles, exact shocks and jumps). " + FV_NOTE)]
    checks: list[Check] = []
    tables = {}
    runs: list = []
    for case, (sizes, length) in cases.items():
        frame, orders, text = case_section(ctx, f"burgers_{case}", f"{case}, t = {SCALAR_CASES[case].t_end:g}",
                                           lambda m, n, c=case, **kw: run_scalar_case(c, m, n, **kw), sizes,
                                           collect=runs)
        tables[case] = frame
        md.append(f"### {case}\n\n{SCALAR_CASES[case].description}\n\n{text}")
        if case == "advection":
            checks.append(Check(name, "advection: CPM observed order", orders["cpm"], 1.8, 2.2,
                                "particles translate exactly; the only error is linear interpolation of "
                                "the smooth part (order 2), jumps are carried by coincident pairs"))
            checks.append(Check(name, "advection: UD observed order", orders["upwind"], 0.3, 1.05,
                                "first-order scheme, below 1 with discontinuous data (theory 1/2 for jumps)"))
            checks += fv_order_checks(name, "advection", orders, "jumps", skip=("upwind",), frame=frame)
        if case == "linear":
            cpm = frame[frame.method == "cpm"]
            checks.append(Check(name, "u0 = -x: CPM max L1 over N", float(cpm.L1.max()), 0.0, 1e-12,
                                "linear data stay linear under Burgers and particles move exactly, so "
                                "the interpolant is exact up to round-off"))
            checks += fv_order_checks(name, "u0 = -x", orders, "smooth", frame=frame)
        if case == "step":
            c, text = fewer_particles_checks(name, frame, "step")
            checks += c + [shock_check(name, frame, "step", length)]
            checks += fv_order_checks(name, "step", orders, "jumps")  # shocks only: no accuracy ratio
            md.append(text)
        if case == "merge":
            checks += merge_checks(name, frame, [r for r in runs if r.case == "merge" and r.method == "cpm"])
            checks += [shock_check(name, frame, "merge", length)]
            checks += fv_order_checks(name, "merge", orders, "jumps")  # shocks only: no accuracy ratio
        if case == "sine":
            checks.append(Check(name, "sine: CPM observed order", orders["cpm"], 1.8, 2.3,
                                "exact characteristics + exact shock states from the ghost lines; the "
                                "error is the O(h^2) interpolation of the initial data"))
            checks.append(shock_check(name, frame, "sine", length))
            checks += fv_order_checks(name, "sine", orders, "jumps", frame=frame)
            mass = sine_mass_drift(sizes["cpm"][-1])
            jump = 2.0 * float(burgers_sine(np.array([0.5 - 1e-12]), 0.3)[0])
            checks.append(Check(name, "sine: |mass(t) - mass(0)| / ([u] x 1e-3)", mass / (jump * 1e-3),
                                0.0, 1.0, "a shock displaced by d changes the mass by [u] d; the target "
                                "d < 1e-3 thus bounds the drift by [u] 1e-3"))
            md.append(f"Mass drift of CPM (N = {sizes['cpm'][-1]}): |int u(t) - int u(0)| = {mass:.3e}.")
    checks += shock_residual_checks(name, runs, "Burgers shock particles at the output time")
    md.append("Results table columns: size (final) counts all particles at the final time (shock particles "
              "included) for CPM and the cells for FV. CPU times: one thread, wall time of the solve "
              "(numba compiled beforehand).")
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM for scalar laws: advection and Burgers", "\n\n".join(md), checks,
                       tables, {"fv_sizes": fv_sizes})

"""Verification study of the CPM's shock interactions (front tracking, Hwang's slides "Shock Particle (1)"
and "Particle Trajectory"): a head-on collision of two shocks, a shock overtaking another, and the
reflection of a shock at a closed end and at a reservoir, against their exact solutions
(:mod:`partflow.exact.interactions`) and against the UD and Van Leer schemes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow.cases.cpm_interactions import INTERACTION_CASES, run_interaction  # noqa: E402
from partflow.verification.framework import Check, StudyContext, StudyResult, checks_table, markdown_table, register  # noqa: E402
from partflow.verification.studies.cpm_common import (  # noqa: E402
    FV_NOTE,
    case_section,
    fewer_particles_checks,
    fv_order_checks,
    independent_rh_check,
    shock_check,
    shock_residual_checks,
)

EXACT_WHY = ("every initial jump is split exactly, shocks move at their Rankine-Hugoniot speeds, the time step "
             "ends where two shocks (or a shock and the wall) meet and the Riemann problem of the states that "
             "remain (or the boundary Riemann problem) is solved exactly; the solution stays piecewise constant, "
             "or linear in the invariants inside a fan, which the particles carry exactly: round-off")


EVENT_COLUMNS = ("event_time_error", "event_position_error", "state_error", "speed_error", "collisions",
                 "reflections")


@register("cpm_interactions", report="cpm")
def interaction_study(ctx: StudyContext) -> StudyResult:
    """Shock-shock and shock-wall interactions of the isothermal system."""
    name = "cpm_interactions"
    fv_sizes = [100, 200, 400, 800] + ([1600, 3200] if ctx.full else [])
    sizes = {"cpm": [11, 21, 41], "upwind": fv_sizes, "vanleer": fv_sizes}
    md = [("Set-up: the isothermal system (seed \"Governing Equations (2)\", no friction) on [0, 1], free ends "
           "except the wall at x = 1. Each initial jump lies on a shock curve, so it emits one shock. CPM: N "
           "particles per family, add_spacing = 1/(N-1), Heun steps at CFL 0.5 on add_spacing, ending where two "
           "shock particles meet or a shock reaches the wall; there the two shocks (or the shock) are replaced "
           "by the waves of the Riemann problem of the outer states (kinds, states and speeds from the exact "
           "solution: shock particles for shocks, a coincident pair that opens into the fan for a rarefaction), "
           "at a wall by the reflected wave of the boundary Riemann "
           "problem (wall state on the entering family's wave curve through the interior state: for the "
           "closed end the mirrored problem (h, v) | (h, -v)). L1 = int |h - h_e| + |v - v_e| dx (CPM: "
           "integrated piecewise between the break points of both solutions, so that any shock offset "
           "counts). FV walls: "
           "characteristic ghost states (the leaving invariant from the interior). " + FV_NOTE)]
    checks: list[Check] = []
    tables = {}
    every_run: list = []
    for case_name, case in INTERACTION_CASES.items():
        runs: list = []
        frame, orders, text = case_section(ctx, f"interaction_{case_name}", f"{case_name}, t = {case.t_end:g}",
                                      lambda m, n, c=case_name, **kw: run_interaction(c, m, n, **kw), sizes,
                                      labels=("h", "v"), fit_cpm=False, record_size=11, record=60, collect=runs)
        tables[case_name] = frame
        exact = case.exact
        events = pd.DataFrame([{"N": r.extra["initial_particles"] // 2, **{k: r.extra[k] for k in EVENT_COLUMNS}}
                               for r in runs if r.method == "cpm"])
        md.append(f"### {case_name}\n\n{case.description}. Exact event at t = {exact.event_time:.6g}, x = "
                  f"{exact.event_position:.6g}; outgoing waves {exact.after.wave_kinds} (1-wave, 2-wave), middle "
                  f"state (h, v) = ({exact.after.h_star:.6g}, {exact.after.v_star:.6g}); t_end = {case.t_end:g}."
                  f"\n\n{text}\n\nCPM against the exact event (time, position), the states on both sides of its "
                  "shock particles and their speeds:\n\n" + markdown_table(events))
        cpm = frame[frame.method == "cpm"]
        checks.append(Check(name, f"{case_name}: CPM max L1 over N", float(cpm.L1.max()), 0.0, 1e-12, EXACT_WHY))
        worst_event = float(events[["event_time_error", "event_position_error"]].to_numpy().max())
        checks.append(Check(name, f"{case_name}: CPM event time and position error (max over N)", worst_event,
                            0.0, 1e-12, EXACT_WHY))
        if exact.shock_positions(case.t_end):
            worst = float(np.nanmax(events[["state_error", "speed_error"]].to_numpy()))
            checks.append(Check(name, f"{case_name}: CPM shock states and speeds vs exact (max over N)", worst,
                                0.0, 1e-12, EXACT_WHY))
            checks.append(shock_check(name, frame, case_name, 1.0))
        smooth_part = "rarefaction" in exact.after.wave_kinds  # else shocks only: no accuracy ratio
        checks += fv_order_checks(name, case_name, orders, "jumps", frame=frame if smooth_part else None)
        c, text = fewer_particles_checks(name, frame, case_name)
        checks += c
        md.append(text)
        every_run += runs
    checks += shock_residual_checks(name, every_run, "interactions")
    checks += independent_rh_check(name, every_run, "interactions")
    md.append(checks_table(checks))
    return StudyResult(name, "cpm", "CPM shock interactions: collisions and wall reflections", "\n\n".join(md),
                       checks, tables, {"fv_sizes": fv_sizes})

"""Backward-facing step (Hwang's slides "Backward facing step flow") against Armaly et al. (1983).

Studies (``step_fv``, the finite-volume reference with its GCI, is in ``partflow.verification.studies.step_fv``):
``step_mppm`` (MPPM with SD and PS: reattachment, particle count, streamlines, the CPU time of the
diffusion operator beside the seed's table) and ``step_sweep`` (x1/S over Re = 100..400 against
Armaly's points).

Armaly's points are a third-party digitisation of a figure (see the header of
``reference_data/armaly1983_bfs_primary_reattachment_digitized.csv``, copied into the report); the
experiment is 2-D up to about Re = 400 only. MPPM runs checkpoint under ``runs/step/`` and resume
from there, so a long ``--full`` run may be continued.
"""

from __future__ import annotations

import math
import os
import platform

import numpy as np
import pandas as pd

from partflow.verification.framework import (
    QUICK_NOTE,
    Check,
    Kind,
    StudyContext,
    StudyResult,
    markdown_table,
    read_reference,
    register,
    target_kind,
)
from partflow.verification.studies.common import plot_history, provenance_note, save_figure
from partflow.verification.studies.step_common import (
    BAND,
    CORNER_LABEL,
    FV_FULL_MESHES,
    FV_QUICK_MESHES,
    MESH_CHANGE,
    MONITOR,
    PARTICLES,
    SETUP_GEOMETRY,
    SETUP_MPPM,
    START_TIME,
    STEADY_END,
    armaly,
    armaly_at,
    armaly_kind,
    corner_note,
    corner_samples,
    count_drift,
    fv_not_steady,
    fv_run,
    late_statistics,
    mppm_case,
    mppm_face_separation,
    mppm_run,
    mppm_separation,
    plot_streamlines,
    reached_check,
    relative_change,
    run_root,
    whole_run_rate,
)
from partflow.verification.studies.step_measures import fv_convergence, mppm_measures

MPPM_SWEEP = (100, 200, 300, 389)
#: Re -> {n_h: methods}. Full size: n_h 34 (25 min to t = 100) at Re 389 only, to fit the full verify in 2 h.
MPPM_QUICK = {100: {9: ("sd", "ps")}}
MPPM_FULL = {100: {17: ("sd", "ps")}, 389: {17: ("sd", "ps"), 34: ("sd",)}}
QUICK_END = 30.0
X1_NOTE = ("x1 from the particle velocities sampled by the quadratic least-squares interpolation (radius r_e, wall "
           "particles included) at the first row of x-face points (y = dy/2), the row where FV measures it; 'x1/S from "
           "faces': the same rule on MPPM's projected face field, the seed's weighted average, which is biased towards "
           "the faster interior next to a wall (the x1/S history uses it); 'faces, mean/std last 1/4': that history's "
           "mean and standard deviation over the last quarter of the run (where no reattachment is found, left out): "
           "in a run that has reached its steady state, the size of the unsteadiness that the moving cloud leaves; "
           "otherwise it includes the remaining drift. The mesh-change target is checked on the end values and on "
           "these late means: an end value is one sample of a fluctuating x1 (study step_ensemble measures the "
           "spread between realizations that differ only in the initial lattice and tests the target on the "
           "ensemble means with a Student-t interval).")
END_NOTE = (f"the MPPM runs end at the seed's t = {START_TIME:g} (not continued to the steady state: that does not fit "
            "the full verify's 2 h); where the FV reference on the same mesh is not steady by then, a comparison "
            "with Armaly's steady experiment is shown but not judged, and MPPM is judged against FV at the same time")
_PS_MESHES = sorted({n for runs in MPPM_FULL.values() for n, methods in runs.items() if "ps" in methods})
PS_NOTE = (f" (PS is run on n_h = {', '.join(map(str, _PS_MESHES))} only, to "
           "keep the full run within its time; it is compared with SD there)")
MEASURES_NOTE = ("Measured balances (each checked; none is imposed by the code): 'count balance' = particles at the "
                 "end - at the start - (injected - removed), from the run's management totals; 'outflow factor - "
                 "1': the zero-gradient outflow of the interpolated faces of the end cloud against the inflow, the "
                 "rescaling the outlet needs; 'recirc. density ratio': particles per cell under the dividing "
                 "streamline over particles per cell in the whole fluid; 'outlet removals / carried': particles "
                 "removed at the outlet over the run over mean density x inflow x t (an observation).")


def _accuracy_checks(re: float, values: dict[tuple[str, int], float], meshes: tuple[int, ...], reference,
                     fv_same: dict[int, float], full: bool, armaly: tuple[Kind, str]) -> list[Check]:
    """x1/S of SD against the FV limit at the same time (a check at both sizes), SD against PS (the seed's
    claim), against FV on the same mesh (an issue target, an observation at quick size) and against Armaly
    (``armaly``: its kind and note from :func:`armaly_kind`)."""
    finest = meshes[-1]
    limit, gci = reference.extrapolated, reference.band
    error = {key: abs(relative_change(x1, limit)) for key, x1 in values.items()}
    fv_text = (f"the FV reference (own discretisation) extrapolated from n_h = {', '.join(map(str, reference.meshes))} "
               f"with its GCI_fine ({gci:.2%})")
    checks = [Check("step_mppm", f"SD Re {re}: |x1/S - FV extrapolated| / FV extrapolated on n_h = {finest}",
                    error["sd", finest], 0.0, BAND + gci,
                    f"against {fv_text}: issue 4's {BAND:.0%} accuracy target for x1/S widened by the reference's "
                    "uncertainty; on a coarse quick mesh SD's own mesh error must fit in it too")]
    for n in meshes:
        if ("ps", n) in error:
            checks.append(Check("step_mppm", f"Re {re} n_h {n}: x1/S error SD / error PS (against the FV limit)",
                                error["sd", n] / error["ps", n] if error["ps", n] > 0 else math.inf, 0.0,
                                float(np.nextafter(1.0, 0.0)),
                                f"the seed's claim: SD is more accurate than PS (a ratio below 1; equal errors, "
                                f"as when PS runs where SD is asked, fail); errors against {fv_text}"))
    checks.append(Check("step_mppm", f"SD Re {re}: |x1/S - Armaly| / Armaly on n_h = {finest}",
                        abs(relative_change(values["sd", finest], armaly_at(re))), 0.0, BAND + gci,
                        f"issue 4 target ({BAND:.0%}) for SD on the finest mesh; Armaly's header states no measurement "
                        "uncertainty, so the band adds the FV GCI_fine as the mesh's uncertainty" + armaly[1],
                        kind=armaly[0]))
    checks.append(Check("step_mppm", f"SD Re {re}: |x1/S - FV same mesh and t| / FV on n_h = {finest}",
                        abs(relative_change(values["sd", finest], fv_same[finest])), 0.0, BAND,
                        f"issue 4's {BAND:.0%} target against the FV reference on the same mesh and end time"
                        + QUICK_NOTE * (not full), kind=target_kind(full)))
    return checks


@register("step_mppm", report="step")
def study_mppm(ctx: StudyContext) -> StudyResult:
    """MPPM with SD and PS: reattachment length, measured balances, streamlines and CPU time."""
    plans = MPPM_FULL if ctx.full else MPPM_QUICK
    t_end = START_TIME if ctx.full else QUICK_END
    root = run_root(ctx)
    rows, checks, parts, cpu, runs, references = [], [], [], [], {}, []
    for re in ctx.cases(tuple(plans), "step MPPM"):
        plan = plans[re]
        meshes = tuple(plan)
        histories = {}
        values: dict[tuple[str, int], float] = {}
        late: dict[tuple[str, int], tuple[float, float]] = {}
        fv_same: dict[int, float] = {}
        for n in meshes:
            fv_same[n] = fv_run(root, n, re, t_end=t_end).separation.x1
            for method in plan[n]:
                stepper, state, note = mppm_run(root, re, method, n, t_end)
                label = f"{method.upper()} Re {re} n_h {n}"
                runs[f"{label} to t = {state.time:.4g}"] = state
                sep = mppm_separation(stepper, state, n)
                face = mppm_face_separation(stepper, state, n)
                history = state.history_array()
                values[method, n] = sep.x1
                late[method, n] = late_statistics(history, MONITOR)
                measured, columns = mppm_measures("step_mppm", label, mppm_case(re, n), stepper, state)
                rows.append({"Re": re, "method": method.upper(), "n_h": n, "x1/S": sep.x1,
                             "Armaly": armaly_at(re), "rel. diff.": relative_change(sep.x1, armaly_at(re)),
                             "FV same mesh and t": fv_same[n], "x1/S from faces": face.x1,
                             "faces, mean last 1/4": late[method, n][0], "faces, std last 1/4": late[method, n][1],
                             "x4/S": sep.x4, "x5/S": sep.x5, "t reached": state.time,
                             "particles (end)": state.positions.shape[0], "count drift, last 1/4": count_drift(history),
                             **columns, "M particle-steps/s (whole run)": whole_run_rate(state), "note": note})
                cpu.append({"Re": re, "method": method.upper(), "n_h": n, "t": state.time,
                            "diffusion CPU s": state.diffusion_seconds, "total run s": state.wall_seconds,
                            "steps": state.step})
                histories[f"{method.upper()} n_h {n}"] = history
                checks.append(reached_check("step_mppm", label, state, t_end))
                checks.append(Check("step_mppm", f"{label}: particle-count drift, last 1/4", count_drift(history),
                                    0.0, 0.05, "inflow injection and outlet removal must keep the count bounded: once "
                                    "the cloud is in equilibrium it varies by a few per cent (issue 4)"))
                checks.extend(measured)
                if n == max(m for m in meshes if method in plan[m]):
                    path = plot_streamlines(ctx, stepper.problem.mesh, state.u_face, state.v_face,
                                            f"MPPM {method.upper()}, Re = {re}, n_h = {n}, t = {state.time:.4g}",
                                            f"step_mppm_fields_re{re}_{method}_n{n}", positions=state.positions,
                                            velocities=state.velocities)
                    parts.append(f"Re = {re}, {method.upper()}, n_h = {n}: ![fields]({ctx.figure_link(path)})\n")
        reference = fv_convergence(root, FV_FULL_MESHES if ctx.full else FV_QUICK_MESHES, re, t_end)
        references.append({"Re": re, "FV meshes": ", ".join(map(str, reference.meshes)),
                           "FV x1/S extrapolated": reference.extrapolated, "GCI_fine": reference.band,
                           "observed order": reference.gci.order if reference.gci else math.nan,
                           "note": reference.note})
        checks.extend(_accuracy_checks(re, values, meshes, reference, fv_same, ctx.full,
                                       armaly_kind(ctx.full, fv_not_steady(root, meshes[-1], re, t_end))))
        finest = meshes[-1]
        if len(meshes) >= 2:
            coarse = meshes[-2]
            checks.append(Check("step_mppm", f"SD Re {re}: x1/S change n_h {coarse} -> {finest}",
                                abs(relative_change(values["sd", finest], values["sd", coarse])), 0.0, MESH_CHANGE,
                                f"issue 4 target: below {MESH_CHANGE:.0%} between the two finest meshes"
                                + QUICK_NOTE * (not ctx.full), kind=target_kind(ctx.full)))
            mean, std = late["sd", finest]
            checks.append(Check("step_mppm", f"SD Re {re}: time mean of x1/S from faces, last 1/4, change "
                                f"n_h {coarse} -> {finest}",
                                abs(relative_change(mean, late["sd", coarse][0])), 0.0, MESH_CHANGE,
                                f"the same {MESH_CHANGE:.0%} target on a statistic that the cloud's unsteadiness does "
                                f"not blur: x1 fluctuates in time (std {std / mean:.2%} of its mean over the last "
                                f"quarter on n_h = {finest}), so two end values differ by that noise as well as by the "
                                "mesh" + QUICK_NOTE * (not ctx.full), kind=target_kind(ctx.full)))
        x1_plot = plot_history(ctx.figure_dir / f"step_x1_history_re{re}.png", histories, MONITOR,
                               "x1/S from the face velocity (-)", f"MPPM reattachment length x1/S, Re = {re}",
                               hide=corner_samples, hidden_label=CORNER_LABEL)
        count_plot = plot_history(ctx.figure_dir / f"step_particles_history_re{re}.png", histories, PARTICLES,
                                  "fluid particles (-)", f"MPPM particle count, Re = {re}")
        parts.append(f"**Re = {re}** x1/S history: ![x1]({ctx.figure_link(x1_plot)}) particle count: "
                     f"![count]({ctx.figure_link(count_plot)}) {corner_note(histories)}\n")
    parts.append(provenance_note(runs))
    cpu_frame = pd.DataFrame(cpu)
    seed, _ = read_reference("cpu_time_diffusion.csv")
    if ctx.full:
        finest = max(plans[389])
        worst = cpu_frame[(cpu_frame.Re == 389) & (cpu_frame.method == "SD") & (cpu_frame.n_h == finest)
                          & (np.abs(cpu_frame.t - START_TIME) <= 1e-9 * START_TIME)]
        minutes = float(worst["total run s"].iloc[0]) / 60.0 if len(worst) else math.nan
        checks.append(Check("step_mppm", f"SD Re 389 n_h {finest} to t = {START_TIME:g}: total run minutes",
                            minutes, 0.0, 45.0,
                            "issue 4 target: under 45 minutes on this 2-core machine; a wall time on a shared "
                            "machine, so an observation", kind=Kind.OBSERVATION))
    machine = f"{platform.machine()}, {os.cpu_count()} cores, shared with other jobs while the runs were made"
    runs_text = "; ".join(f"Re {re}, n_h = {n}: {', '.join(m.upper() for m in methods)}"
                          for re, plan in plans.items() for n, methods in plan.items())
    ends = f"end time t = {t_end:g}; {END_NOTE}" if ctx.full else f"end time t = {t_end:g}"
    markdown = (f"Geometry and flow: {SETUP_GEOMETRY}. MPPM: {SETUP_MPPM}; {ends}; runs {runs_text}"
                f"{PS_NOTE if ctx.full else ''}. {X1_NOTE} FV column: the FV reference on the same mesh, run to the "
                f"same end time or to its steady state if that comes first. {MEASURES_NOTE}\n\n"
                f"{markdown_table(pd.DataFrame(rows), '{:.4g}')}\n\n"
                "FV reference for the accuracy checks (study step_fv's meshes, one geometry, to the MPPM end time "
                f"at quick size; Celik et al. 2008 GCI):\n\n{markdown_table(pd.DataFrame(references), '{:.4g}')}\n\n"
                f"CPU time (this machine: {machine}; resumed runs add up their parts):\n\n"
                f"{markdown_table(cpu_frame, '{:.4g}')}\n\nThe seed's table (its machine, t = {START_TIME:g}):\n\n"
                f"{markdown_table(seed[seed['case'] != 'cavity'], '{:.4g}')}\n\n"
                + "\n".join(parts))
    return StudyResult(name="step_mppm", report="step", title="Backward-facing step: MPPM with SD and PS",
                       markdown=markdown, checks=checks,
                       tables={"mppm": pd.DataFrame(rows), "cpu": cpu_frame, "reference": pd.DataFrame(references)},
                       parameters={"runs": {re: dict(plan) for re, plan in plans.items()}, "t_end": t_end})


def armaly_slope_band(reynolds: np.ndarray) -> tuple[float, float, float]:
    """``(slope, low, high)``: the least-squares slope of Armaly's x1/S (interpolated) over ``reynolds``, and
    the least and greatest slopes of curves that stay within issue 4's BAND of Armaly at every point
    (``(1 -+ BAND) x1`` below and ``(1 +- BAND) x1`` above the mean Re: the worst tilts)."""
    res = np.asarray(reynolds, dtype=float)
    x1 = np.array([armaly_at(r) for r in res])
    tilt = np.sign(res - res.mean())
    fit = [float(np.polyfit(res, x1 * (1.0 + sign * BAND * tilt), 1)[0]) for sign in (0.0, -1.0, 1.0)]
    return fit[0], fit[1], fit[2]


@register("step_sweep", report="step")
def study_sweep(ctx: StudyContext) -> StudyResult:
    """x1/S over Re with FV (and MPPM SD in --full) against Armaly's digitised points."""
    import matplotlib.pyplot as plt

    n = 17 if ctx.full else 9
    reynolds = MPPM_SWEEP if ctx.full else (100, 200)  # full: 4 Re (8 did not fit the full verify's 2 h)
    root = run_root(ctx)
    rows, checks = [], []
    for re in ctx.cases(reynolds, "step sweep"):
        result = fv_run(root, n, re, t_end=STEADY_END)
        row = {"Re": re, "FV x1/S": result.separation.x1, "FV t": result.time, "Armaly": armaly_at(re),
               "FV rel. diff.": relative_change(result.separation.x1, armaly_at(re)), "FV x4/S": result.separation.x4,
               "FV x5/S": result.separation.x5}
        if ctx.full and re in MPPM_SWEEP:
            stepper, state, note = mppm_run(root, re, "sd", n, START_TIME)
            row["MPPM SD x1/S"] = mppm_separation(stepper, state, n).x1
            row["MPPM t"] = state.time
            row["FV steady at MPPM t"] = not fv_not_steady(root, n, re, START_TIME)
            row["note"] = note
        rows.append(row)
    frame = pd.DataFrame(rows)
    armaly_slope, low, high = armaly_slope_band(frame["Re"].to_numpy(float))
    slope_why = (f"Armaly's points (interpolated at these Re) rise by {armaly_slope:.4f} per unit Re (least squares); "
                 f"[{low:.4f}, {high:.4f}] are the slopes of the most tilted curves that stay within issue 4's "
                 f"{BAND:.0%} of Armaly at every Re: a slope outside means the wrong growth of x1 with Re")
    columns = ["FV x1/S"] + (["MPPM SD x1/S"] if "MPPM SD x1/S" in frame else [])
    for column in columns:
        data = frame[["Re", column]].dropna()
        slope = float(np.polyfit(data["Re"], data[column], 1)[0]) if len(data) >= 2 else math.nan
        unsteady = column.startswith("MPPM") and not frame["FV steady at MPPM t"].dropna().astype(bool).all()
        checks.append(Check("step_sweep", f"{column.split(' x1')[0]} d(x1/S)/dRe, n_h {n}", slope, low, high,
                            slope_why + ("; shown, not judged: at some Re the MPPM runs end (t = "
                                         f"{START_TIME:g}) before the steady state (column 'FV steady at MPPM "
                                         "t'), and Armaly's points are steady" if unsteady else ""),
                            kind=Kind.OBSERVATION if unsteady else Kind.CHECK))
        rise = float(np.diff(data[column].to_numpy()).min()) if len(data) >= 2 else math.nan
        checks.append(Check("step_sweep", f"{column.split(' x1')[0]}: least rise of x1/S between consecutive Re, "
                            f"n_h {n}", rise, 0.0, math.inf,
                            "x1 grows with Re throughout the laminar 2-D regime (Armaly's points rise monotonically "
                            "over 100..400): a fall between two Re means the wrong physics"
                            + ("; shown, not judged: the steady flow's property, and some MPPM runs end before "
                               "the steady state" if unsteady else ""),
                            kind=Kind.OBSERVATION if unsteady else Kind.CHECK))
    res, x1, _ = armaly()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(res, x1, "ko", label="Armaly et al. (1983), digitised")
    ax.plot(frame["Re"], frame["FV x1/S"], "s-", label=f"FV n_h = {n}")
    if "MPPM SD x1/S" in frame:
        ax.plot(frame["Re"], frame["MPPM SD x1/S"], "^-", label=f"MPPM SD n_h = {n}")
    ax.set_xlim(0, 450)
    ax.set_ylim(0, 12)
    ax.set_xlabel("Re = U_b 2h / nu (-)")
    ax.set_ylabel("x1/S, reattachment length (-)")
    ax.set_title("Reattachment length against Re")
    ax.grid(alpha=0.3)
    ax.legend()
    path = save_figure(fig, ctx.figure_dir / "step_sweep.png")
    markdown = (f"FV to the steady state or t = {STEADY_END:g} (and in --full MPPM SD to t = {START_TIME:g}, the "
                f"seed's end time; {END_NOTE}; 'MPPM t' is the end time reached) on n_h = {n}; {SETUP_GEOMETRY}.\n\n"
                f"{markdown_table(frame, '{:.4g}')}\n\n![sweep]({ctx.figure_link(path)})\n")
    return StudyResult(name="step_sweep", report="step", title="Backward-facing step: reattachment over Re",
                       markdown=markdown, checks=checks, tables={"sweep": frame},
                       parameters={"mesh": n, "reynolds": reynolds})

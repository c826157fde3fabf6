"""Lid-driven cavity (Hwang's slides "Lid-driven cavity", "Cavity flow"): FV and MPPM against the reference.

Studies: ``cavity_fv`` (the time-marching finite-volume solver) and ``cavity_mppm`` (MPPM with PS
and SD, mesh refinement), each judged against the extrapolated steady reference of
``cavity_reference`` (:mod:`partflow.verification.studies.cavity_reference`) with its GCI band, and shown
beside Ghia et al. (1982). The particle-cloud studies are in :mod:`partflow.verification.studies.cavity_cloud`.

Ghia points: the wall points (coordinate 0 or 1) are boundary conditions and are left out of the
deviations; entries of ``ghia1982_flagged_entries.csv`` whose issue says "exclude" or "probably
wrong" are left out, the other flagged entries (copy disagreements settled by majority) are kept
and marked with a dagger in the tables. MPPM runs checkpoint under ``runs/cavity/`` and resume
from there, so a long ``--full`` run may be continued.
"""

from __future__ import annotations

from collections.abc import Callable

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow.convergence import observed_order  # noqa: E402
from partflow.fv.cavity import FVCavityResult  # noqa: E402
from partflow.mppm.diagnostics import primary_vortex, stream_function  # noqa: E402
from partflow.mppm.solver import State, Stepper  # noqa: E402
from partflow.verification.framework import (  # noqa: E402
    Check,
    Kind,
    StudyContext,
    StudyResult,
    markdown_table,
    observation,
    register,
    target_kind,
)
from partflow.verification.studies.cavity_cloud import sd_better_check  # noqa: E402
from partflow.verification.studies.cavity_common import (  # noqa: E402
    FV_TOLERANCE,
    REYNOLDS,
    SAMPLING_NOTE,
    SETUP_FV,
    SETUP_MPPM,
    CavityPlan,
    GhiaProfile,
    centreline_points,
    deviation_row,
    fv_run,
    fv_sizes,
    fv_velocity,
    ghia,
    ghia_samples,
    marks_note,
    mppm_plan,
    mppm_row,
    mppm_run,
    mppm_velocity,
    plot_fields,
    plot_profiles,
    profile_curves_fv,
    profile_curves_mppm,
    run_root,
    steady_drift,
)
from partflow.verification.studies.cavity_reference import (  # noqa: E402
    ORDER_BAND,
    UNPROVEN_SAFETY,
    Reference,
    excess_over_band,
    own_error,
    reference_at,
)
from partflow.verification.studies.common import plot_history, provenance_note  # noqa: E402

#: Issue 3's target for MPPM with SD on the 128^2 pressure mesh (max deviation at Ghia's points).
SD_TARGET = 0.03
SD_TARGET_MESH = 128
#: Band of the observed order of MPPM with SD, set from theory before the run.
SD_ORDER_BAND = (0.7, 2.4)
SD_ORDER_WHY = ("MPPM moves particles by explicit Euler with dt = 0.5 h_p/|u| (first order in h) and uses "
                "second-order SD operators and interpolations: order 1 to 2 in the asymptotic range; -0.3 below "
                "first order and +0.4 above second allow pre-asymptotic drift on a factor-4 ladder")


def _fv_samples(result: FVCavityResult) -> Callable[[GhiaProfile, GhiaProfile], tuple[np.ndarray, np.ndarray]]:
    return lambda ug, vg: (fv_velocity(result, centreline_points(ug.coord, True))[0],
                           fv_velocity(result, centreline_points(vg.coord, False))[1])


def reference_error(samples: np.ndarray, reference: Reference) -> dict[str, float]:
    """``max|f - ref|`` and ``max(|f - ref| - band)`` at Ghia's kept points."""
    return {"max|f-ref|": float(np.abs(samples - reference.value).max()),
            "outside ref band": excess_over_band(samples, reference)}


def _order_check(study: str, label: str, meshes: list[int], errors: list[float], band: tuple[float, float] | None,
                 why: str) -> Check:
    """The least-squares order of ``errors`` over the finest three ``meshes``: a check in ``band``, or an
    observation when ``band`` is None (``why`` then says why no order is predicted)."""
    h = 1.0 / np.asarray(meshes, dtype=float)
    order = observed_order(h, np.asarray(errors), finest=min(3, len(meshes)))
    name = f"{label}: observed order of max|f - ref| over {', '.join(f'{n}^2' for n in meshes)}"
    return observation(study, name, order, why) if band is None else Check(study, name, order, *band, why)


@register("cavity_fv", report="cavity")
def study_fv(ctx: StudyContext) -> StudyResult:
    """Finite-volume solver against the extrapolated reference (and beside Ghia) at each mesh."""
    rows, checks, parts = [], [], []
    for re in ctx.cases([r for r in REYNOLDS if fv_sizes(ctx, r)], "cavity FV"):
        reference = reference_at(ctx, re)
        errors, curves = {}, {}
        u_g, v_g = ghia(re)
        for n in fv_sizes(ctx, re):
            result = fv_run(run_root(ctx), n, re)
            u = fv_velocity(result, centreline_points(u_g.coord, True))[0]
            v = fv_velocity(result, centreline_points(v_g.coord, False))[1]
            errors[n] = reference_error(ghia_samples(re, _fv_samples(result)), reference)
            vortex = primary_vortex(result.mesh, stream_function(result.mesh, result.u_face))
            rows.append({"Re": re, "mesh": f"{n}^2", **errors[n], **deviation_row(u_g, v_g, u, v),
                         "psi_min": vortex.psi, "x_c": vortex.x, "y_c": vortex.y, "t_end": result.time,
                         "steps": result.steps,
                         "steady": "yes" if result.steady else f"no ({result.residual:.2g})"})
            curves[f"FV {n}^2"] = profile_curves_fv(result)
        path = plot_profiles(ctx, re, curves, f"cavity_fv_profiles_re{re}")
        sizes = list(errors)
        finest = sizes[-1]
        band = UNPROVEN_SAFETY * own_error(reference, finest)
        checks.append(Check(
            "cavity_fv", f"Re {re}: FV max(|f - ref| - GCI band) at {finest}^2", errors[finest]["outside ref band"],
            -np.inf, band, "FV (MAC, central differences) and the reference solver are both second order on the "
            f"same {finest}^2 mesh, so FV's error there is of the size of the reference solver's own error "
            f"max|phi_{finest} - phi_ext| = {own_error(reference, finest):.2e}; times Roache's Fs = 3 for a "
            "different error constant"))
        if len(sizes) >= 2:
            checks.append(_order_check("cavity_fv", f"Re {re}: FV", sizes, [errors[n]["max|f-ref|"] for n in sizes],
                                       ORDER_BAND, "FV is second order (central differences on the MAC mesh); "
                                       "the band of the reference's own ladder order"))
        if ctx.full:
            target = 0.02 if re == 1000 else 0.01
            frame = pd.DataFrame([r for r in rows if r["Re"] == re])
            worst = float(np.maximum(frame["max|u-uG|"], frame["max|v-vG|"]).to_numpy()[-1])
            checks.append(Check("cavity_fv", f"FV max deviation from Ghia at 128^2, Re {re}", worst, 0.0, target,
                                "issue 3 target: a second-order FV on 128^2 should match Ghia's 129^2 multigrid",
                                kind=Kind.TARGET))
        listed = ", ".join(f"{n}^2: {errors[n]['max|f-ref|']:.2e}" for n in sizes)
        parts.append(f"**Re = {re}.** max|f - ref| at {listed}. "
                     f"{marks_note(re)}\n\n![FV profiles Re {re}]({ctx.figure_link(path)})\n")
    table = markdown_table(pd.DataFrame(rows), "{:.4f}")
    meshes = {re: fv_sizes(ctx, re) for re in REYNOLDS}
    markdown = (f"Set-up: {SETUP_FV}; meshes per Re {meshes} ({'full' if ctx.full else 'quick'} size); 'ref' is the "
                "extrapolated steady reference of `cavity_reference` at Ghia's kept points (its GCI band subtracted "
                "in 'outside ref band'); the Ghia columns are deviations from Ghia's tables (no random numbers "
                f"involved).\n\n{table}\n\n" + "\n".join(parts))
    return StudyResult(name="cavity_fv", report="cavity", title="Finite-volume solver (seed column 'FV')",
                       markdown=markdown, checks=checks, tables={"fv": pd.DataFrame(rows)},
                       parameters={"meshes": meshes, "tolerance": FV_TOLERANCE})


def _mppm_samples(stepper: Stepper, state: State) -> Callable[[GhiaProfile, GhiaProfile],
                                                             tuple[np.ndarray, np.ndarray]]:
    return lambda ug, vg: (mppm_velocity(stepper, state, centreline_points(ug.coord, True))[:, 0],
                           mppm_velocity(stepper, state, centreline_points(vg.coord, False))[:, 1])


def mppm_checks(re: int, plan: CavityPlan, errors: dict[str, dict[int, dict]], resolution: float) -> list[Check]:
    """SD better than PS at each mesh where both run (``resolution``: the reference's largest GCI band), SD
    against the reference at the finest mesh, observed orders."""
    checks, meshes = [], plan.meshes
    for n in plan.ps_meshes:
        checks.append(sd_better_check("cavity_mppm", f"Re {re}, {n}^2: PS/SD max|f - ref|",
                                      errors["ps"][n]["max|f-ref|"], errors["sd"][n]["max|f-ref|"], resolution))
    finest = meshes[-1]
    band = SD_TARGET * SD_TARGET_MESH / finest
    transient = "" if plan.full else (f"; the run ends at t = {plan.t_end(re):g}, a few per cent before the steady "
                                      "state, and that start-up error counts against it")
    why = (f"issue 3's target {SD_TARGET:g} at {SD_TARGET_MESH}^2, judged against the reference beyond its GCI band"
           + ("" if finest == SD_TARGET_MESH else
              f", carried to {finest}^2 at first order (explicit particle advection, dt ~ h): "
              f"{SD_TARGET:g} x {SD_TARGET_MESH}/{finest}") + transient)
    checks.append(Check("cavity_mppm", f"Re {re}: SD max(|f - ref| - GCI band) at {finest}^2",
                        errors["sd"][finest]["outside ref band"], -np.inf, band, why,
                        kind=Kind.TARGET if finest == SD_TARGET_MESH else Kind.CHECK))
    if len(meshes) >= 2:
        checks.append(_order_check("cavity_mppm", f"Re {re}: SD", list(meshes),
                                   [errors["sd"][n]["max|f-ref|"] for n in meshes], SD_ORDER_BAND, SD_ORDER_WHY))
    if len(plan.ps_meshes) >= 2:
        checks.append(_order_check("cavity_mppm", f"Re {re}: PS", list(plan.ps_meshes),
                                   [errors["ps"][n]["max|f-ref|"] for n in plan.ps_meshes], None,
                                   "PS is inconsistent on irregular clouds (O(1/delta)): no order is predicted"))
    return checks


STEADY_DRIFT = 0.01


def _steady_check(label: str, state: State, full: bool) -> Check:
    """The trimmed end time is only valid at a steady state: the recirculation flow rate's mean over the last 10
    time units may differ from the 10 before by at most :data:`STEADY_DRIFT` (a check at full size; quick runs
    end in the start-up and show it as an observation)."""
    drift = steady_drift(state.history_array())
    name = f"{label}: drift of mean Q, last two 10-time-unit windows"
    why = ("the reference is the steady flow: a run compared with it must have reached its steady state; a 1 % drift "
           "of the flow rate moves the centreline velocities by about 0.01, the size of the accuracy bands")
    if full:
        return Check("cavity_mppm", name, drift, 0.0, STEADY_DRIFT, why)
    return observation("cavity_mppm", name, drift, why + "; the quick run ends in the start-up, so it is shown only")


@register("cavity_mppm", report="cavity")
def study_mppm(ctx: StudyContext) -> StudyResult:
    """MPPM with PS and SD against the reference, beside FV on the same mesh and Ghia; mesh refinement."""
    plan = mppm_plan(ctx)
    meshes = plan.meshes
    root = run_root(ctx)
    rows, checks, parts, runs = [], [], [], {}
    for re in ctx.cases(plan.reynolds, "cavity MPPM"):
        t_end = plan.t_end(re)
        reference = reference_at(ctx, re)
        errors: dict[str, dict[int, dict]] = {"ps": {}, "sd": {}}
        histories, curves = {}, {}
        for n in meshes:
            fv = fv_run(root, n, re)
            u_g, v_g = ghia(re)
            fv_u = fv_velocity(fv, centreline_points(u_g.coord, True))[0]
            fv_v = fv_velocity(fv, centreline_points(v_g.coord, False))[1]
            rows.append({"Re": re, "method": "FV", "mesh": f"{n}^2",
                         **reference_error(ghia_samples(re, _fv_samples(fv)), reference),
                         **deviation_row(u_g, v_g, fv_u, fv_v),
                         "t reached": fv.time, "note": "steady" if fv.steady else "t = 100"})
            for method in plan.methods(n):
                stepper, state, note = mppm_run(root, re, method, n, t_end)
                runs[f"{method.upper()} Re {re} {n}^2"] = state
                row = mppm_row(stepper, state, re)
                errors[method][n] = reference_error(ghia_samples(re, _mppm_samples(stepper, state)), reference)
                rows.append({"Re": re, "method": method.upper(), "mesh": f"{n}^2", **errors[method][n],
                             **{k: row[k] for k in ("max|u-uG|", "rms|u-uG|", "max|v-vG|", "rms|v-vG|",
                                                    "max (weighted sampling)")},
                             "t reached": state.time, "note": note or (
                                 f"psi_min {row['psi_min']:.4f} at ({row['x_c']:.3f}, {row['y_c']:.3f}); "
                                 f"{state.positions.shape[0]} particles")})
                histories[f"{method.upper()} {n}^2"] = state.history_array()
                checks.append(Check("cavity_mppm", f"{method.upper()} Re {re} {n}^2 reached t_end", state.time / t_end,
                                    1.0 - 1e-9, 1.0 + 1e-9, "long runs must stay stable (issue 3: every Re, both "
                                    "operators, to the end time)"))
                checks.append(_steady_check(f"{method.upper()} Re {re} {n}^2", state, plan.full))
                if n == max(m for m in meshes if method in plan.methods(m)):
                    curves[f"MPPM {method.upper()} {n}^2"] = profile_curves_mppm(stepper, state)
                    path = plot_fields(ctx, stepper, state, f"cavity_fields_re{re}_{method}_n{n}")
                    parts.append(f"Re = {re}, {method.upper()} on {n}^2 at t = {state.time:.4g}: "
                                 f"![fields]({ctx.figure_link(path)})\n")
            curves[f"FV {n}^2"] = profile_curves_fv(fv)
        path = plot_profiles(ctx, re, curves, f"cavity_mppm_profiles_re{re}")
        flow = plot_history(ctx.figure_dir / f"cavity_flow_rate_re{re}.png", histories, 3,
                            "Q = int max(-u(0.5, y), 0) dy, over U L (-)",
                            f"MPPM recirculation flow rate, Re = {re}")
        parts.append(f"**Re = {re}** profiles: ![profiles]({ctx.figure_link(path)}) "
                     f"recirculation flow rate: ![Q(t)]({ctx.figure_link(flow)})\n")
        checks += mppm_checks(re, plan, errors, float(reference.band.max()))
        if meshes[-1] == SD_TARGET_MESH:
            frame = pd.DataFrame([r for r in rows if r["Re"] == re and r["mesh"] == f"{meshes[-1]}^2"])
            sd = frame[frame.method == "SD"].iloc[0]
            checks.append(Check("cavity_mppm", f"SD max deviation from Ghia at 128^2, Re {re}",
                                max(sd["max|u-uG|"], sd["max|v-vG|"]), 0.0, SD_TARGET,
                                "issue 3 target for MPPM with SD on the 128^2 pressure mesh",
                                kind=target_kind(ctx.full)))
        parts.append(marks_note(re) + "\n")
    parts.append(provenance_note(runs))
    markdown = (f"Set-up: {SETUP_MPPM}; {plan.describe()}. "
                f"{SAMPLING_NOTE}; FV from the {SETUP_FV}. 'ref' is the extrapolated steady reference of "
                "`cavity_reference` at Ghia's kept points ('outside ref band' subtracts its GCI band point by point); "
                f"the Ghia columns are deviations from Ghia's tables.\n\n"
                f"{markdown_table(pd.DataFrame(rows), '{:.4f}')}\n\n" + "\n".join(parts))
    return StudyResult(name="cavity_mppm", report="cavity", title="MPPM cavity: PS and SD against the reference",
                       markdown=markdown, checks=checks, tables={"mppm": pd.DataFrame(rows)},
                       parameters={"reynolds": plan.reynolds, "meshes": meshes, "PS meshes": plan.ps_meshes,
                                   "end times": plan.end_times})

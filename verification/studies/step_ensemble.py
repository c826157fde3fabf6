"""Backward-facing step: an ensemble of MPPM realizations per mesh (Hwang's slides "Backward facing step flow").

Study ``step_ensemble``. The reattachment length of an MPPM run is not a steady number: the moving
cloud (particles added into holes, merged, removed at the outlet) leaves x1 fluctuating in time by
about 1 % of x1 on n_h = 17 at Re 389, and two runs whose pressure solves differ only in round-off
end about 1 % apart. One run per mesh cannot tell a 3 % mesh change from that noise. This study
runs several realizations per mesh that differ only in the initial lattice (each fluid particle moved
within its lattice cell by up to ``ENSEMBLE_JITTER / 2`` spacings, ``numpy.random.default_rng(seed)``,
seeds 1, 2, ...; the flow starts from rest in every member) and reports the ensemble mean, its
standard error, and the mesh change of the means with a Student-t interval.

Full size: Re 389 (the seed's case where the end value was in doubt), SD, n_h = 17 (8 members: its
end values scatter about ten times more than the fine mesh's, so its members set the width of the
interval; each run takes about 4 minutes) and 34 (3 members: each run to t = 300 takes 30-45 minutes
on this machine's two cores, depending on the host's load), to the same end time as ``step_mppm``.
Quick size: Re 100, SD, n_h = 9, 3 members to t = 30.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from partflow.verification.framework import (
    QUICK_NOTE,
    Check,
    StudyContext,
    StudyResult,
    markdown_table,
    register,
    target_kind,
)
from partflow.verification.studies.common import plot_history, provenance_note
from partflow.verification.studies.step_common import (
    BAND,
    CORNER_LABEL,
    ENSEMBLE_JITTER,
    MESH_CHANGE,
    MONITOR,
    SETUP_GEOMETRY,
    SETUP_MPPM,
    START_TIME,
    armaly_at,
    armaly_kind,
    corner_note,
    corner_samples,
    count_drift,
    fv_not_steady,
    late_statistics,
    mppm_case,
    mppm_face_separation,
    mppm_run,
    mppm_separation,
    reached_check,
    relative_change,
    run_root,
    run_threads,
    whole_run_rate,
)
from partflow.verification.studies.step_measures import mppm_measures

#: Full size: 6 members on n_h = 17 only, to the seed's t = 100. Three more on n_h = 34 would take 25 min each and
#: do not fit ``nox -s verify -- --full`` in 2 h; the mesh change n_h 17 -> 34 is judged in ``step_mppm`` on the
#: lattice runs and on the time mean of x1, a statistic the cloud's noise does not blur.
FULL = (389, {17: (1, 2, 3, 4, 5, 6)})
QUICK = (100, {9: (1, 2, 3)})
QUICK_END = 30.0
CONFIDENCE = 0.95


def _mean_and_error(values: list[float]) -> tuple[float, float, float, int]:
    """Mean, sample standard deviation (ddof 1), standard error of the mean and count of the finite ``values``."""
    data = np.asarray(values, dtype=float)
    data = data[np.isfinite(data)]
    if not data.size:
        return math.nan, math.nan, math.nan, 0
    std = float(data.std(ddof=1)) if data.size > 1 else math.nan
    return float(data.mean()), std, std / math.sqrt(data.size), int(data.size)


def _welch_half_width(fine: tuple[float, float, float, int], coarse: tuple[float, float, float, int]
                      ) -> tuple[float, float, float]:
    """``(standard error, Welch-Satterthwaite degrees of freedom, half-width of the CONFIDENCE
    interval)`` of the relative change ``fine_mean / coarse_mean - 1`` of two independent ensembles
    (delta method: ``se^2 = (se_f^2 + (f/c)^2 se_c^2) / c^2``; Student's t with Welch's degrees of freedom)."""
    (f, _, se_f, n_f), (c, _, se_c, n_c) = fine, coarse
    a, b = se_f ** 2, (f / c) ** 2 * se_c ** 2
    error = math.sqrt(a + b) / abs(c)
    dof = (a + b) ** 2 / (a ** 2 / (n_f - 1) + b ** 2 / (n_c - 1)) if n_f > 1 and n_c > 1 else math.nan
    quantile = float(stats.t.ppf(0.5 + CONFIDENCE / 2, dof)) if math.isfinite(dof) else math.nan
    return error, dof, quantile * error


def _prediction_half_width(std: float, count: int) -> float:
    """Half-width of the CONFIDENCE prediction interval of one more draw, ``t_(n-1) std sqrt(1 + 1/n)``."""
    if count < 2 or not math.isfinite(std):
        return math.nan
    return float(stats.t.ppf(0.5 + CONFIDENCE / 2, count - 1)) * std * math.sqrt(1.0 + 1.0 / count)


@register("step_ensemble", report="step")
def study_ensemble(ctx: StudyContext) -> StudyResult:
    """MPPM SD realizations from jittered lattices: ensemble means of x1/S and their mesh change."""
    re, plan = FULL if ctx.full else QUICK
    root = run_root(ctx)
    rows, summary, checks, runs, histories = [], [], [], {}, {}
    means: dict[int, dict[str, tuple[float, float, float, int]]] = {}
    for n in ctx.cases(tuple(plan), "step ensemble"):
        end = START_TIME if ctx.full else QUICK_END
        members: dict[str, list[float]] = {"x1/S": [], "x1/S from faces": [], "faces, mean last 1/4": []}
        for seed in plan[n]:
            stepper, state, note = mppm_run(root, re, "sd", n, end, seed=seed)
            label = f"SD Re {re} n_h {n} seed {seed}"
            runs[f"{label} to t = {state.time:.4g}"] = state
            history = state.history_array()
            late_mean, late_std = late_statistics(history, MONITOR)
            measured, columns = mppm_measures("step_ensemble", label, mppm_case(re, n, seed=seed), stepper, state)
            checks.extend(measured)
            row = {"n_h": n, "seed": seed, "x1/S": mppm_separation(stepper, state, n).x1,
                   "x1/S from faces": mppm_face_separation(stepper, state, n).x1, "faces, mean last 1/4": late_mean,
                   "faces, std last 1/4": late_std, "t reached": state.time,
                   "particles (end)": state.positions.shape[0], "count drift, last 1/4": count_drift(history),
                   **columns, "M particle-steps/s (whole run)": whole_run_rate(state), "threads": run_threads(state),
                   "note": note}
            rows.append(row)
            for key, values in members.items():  # a member that blew up is left out of the statistics
                values.append(math.nan if note else row[key])
            histories[f"n_h {n} seed {seed}"] = history
            checks.append(reached_check("step_ensemble", label, state, end))
        means[n] = {key: _mean_and_error(values) for key, values in members.items()}
        lattice = mppm_run(root, re, "sd", n, end)
        lattice_x1 = mppm_separation(*lattice[:2], n).x1
        mean, std, _, count = means[n]["x1/S"]
        half = _prediction_half_width(std, count)
        summary.append({"n_h": n, "members": 1, "quantity": "x1/S, regular lattice (seed 0)",
                        "ensemble mean": lattice_x1, "Armaly": armaly_at(re),
                        "mean rel. diff.": relative_change(lattice_x1, armaly_at(re))})
        checks.append(Check("step_ensemble", f"SD Re {re} n_h {n}: x1/S of the regular lattice - ensemble mean",
                            lattice_x1 - mean, -half, half,
                            f"the members differ from the regular-lattice run (step_mppm's) only in the initial "
                            f"lattice, so that run is one more draw of the same x1: it lies in the {CONFIDENCE:.0%} "
                            f"prediction interval of {count} members, t_(n-1) std sqrt(1 + 1/n); a lattice-locked "
                            "result (a defect that the regular lattice hides or causes) leaves it"))
        for key, (mean, std, error, count) in means[n].items():
            summary.append({"n_h": n, "members": count, "quantity": key, "ensemble mean": mean,
                            "std between members": std, "standard error of the mean": error,
                            "std / mean": std / mean, "Armaly": armaly_at(re),
                            "mean rel. diff.": relative_change(mean, armaly_at(re))})
    meshes = tuple(plan)
    finest = meshes[-1]
    kind, note = armaly_kind(ctx.full, fv_not_steady(root, finest, re, START_TIME if ctx.full else QUICK_END))
    checks.append(Check("step_ensemble", f"SD Re {re}: |ensemble-mean x1/S - Armaly| / Armaly on n_h = {finest}",
                        abs(relative_change(means[finest]["x1/S"][0], armaly_at(re))), 0.0, BAND,
                        "issue 4 target (10 %) for SD on the finest mesh, on the ensemble mean" + note, kind=kind))
    changes = []
    if len(meshes) >= 2:
        coarse = meshes[-2]
        level = f"{100 * CONFIDENCE:g} %"
        for key in ("x1/S", "faces, mean last 1/4"):
            change = relative_change(means[finest][key][0], means[coarse][key][0])
            error, dof, half = _welch_half_width(means[finest][key], means[coarse][key])
            changes.append({"quantity": key, f"mean n_h {coarse}": means[coarse][key][0],
                            f"mean n_h {finest}": means[finest][key][0], "change": change,
                            "standard error": error, "Welch dof": dof, f"{level} low": change - half,
                            f"{level} high": change + half})
            checks.append(Check("step_ensemble", f"SD Re {re}: ensemble-mean {key} change n_h {coarse} -> {finest}",
                                abs(change), 0.0, MESH_CHANGE,
                                "issue 4 target: below 3 % between the two finest meshes, on the means of "
                                f"{means[coarse][key][3]} and {means[finest][key][3]} realizations (the {level} "
                                "interval is in the table)" + QUICK_NOTE * (not ctx.full),
                                kind=target_kind(ctx.full)))
            checks.append(Check("step_ensemble", f"SD Re {re}: {key}, half-width of the {level} interval of the "
                                "mesh change", half, 0.0, MESH_CHANGE,
                                "the ensemble must be large enough to resolve the 3 % target: an interval wider "
                                "than the target cannot tell a mesh change of 3 % from none"))
    plot = plot_history(ctx.figure_dir / f"step_ensemble_x1_history_re{re}.png", histories, MONITOR,
                        "x1/S from the face velocity (-)", f"MPPM SD ensemble: reattachment length x1/S, Re = {re}",
                        hide=corner_samples, hidden_label=CORNER_LABEL)
    meshes_text = " and ".join(str(n) for n in plan)
    size = (f"Re {re}, n_h = {meshes_text}, to the end time of step_mppm (trimmed to one mesh to fit the full run in "
            "2 h: the mesh change is judged in step_mppm on the lattice runs and on the time mean of x1)"
            if ctx.full else f"Re {re}, n_h = {meshes_text}, to t = {QUICK_END:g}")
    markdown = (f"Geometry and flow: {SETUP_GEOMETRY}. MPPM SD: {SETUP_MPPM}, except the initial lattice: each "
                f"member moves every fluid particle within its lattice cell by jitter = {ENSEMBLE_JITTER:g} "
                "spacings times (xi - 1/2), xi uniform from numpy.random.default_rng(seed); the flow starts from "
                "rest and renews the cloud long before the end time, so the members differ only in the noise the "
                f"moving cloud leaves. {size}. x1/S: the particle velocities sampled by the quadratic least-squares "
                "interpolation at y = dy/2 at the end time (as in step_mppm); 'from faces': the projected face "
                "field; 'faces, mean last 1/4': the time mean of the face-x1 history over the last quarter of the "
                "run; 'M particle-steps/s (whole run)': mean particle count x steps / the run's stepping seconds "
                "(checkpoint writes left out), with the numba thread count its checkpoint recorded (this machine is "
                "shared: a run's rate includes the slow stretches of the host). Ensemble statistics: mean over "
                "members (a member that blew up is left out), std with ddof 1, standard error std/sqrt(members); "
                "the mesh change of the means has the delta-method standard error of a ratio of two independent "
                f"means and a {100 * CONFIDENCE:g} % Student-t interval with Welch's degrees of freedom (with "
                f"{min(map(len, plan.values()))}-{max(map(len, plan.values()))} members per mesh a normal interval "
                "would be too narrow).\n\nMembers:\n\n"
                f"{markdown_table(pd.DataFrame(rows), '{:.4g}')}\n\nEnsemble statistics:\n\n"
                f"{markdown_table(pd.DataFrame(summary), '{:.4g}')}\n\n"
                + (f"Mesh change of the ensemble means:\n\n{markdown_table(pd.DataFrame(changes), '{:.4g}')}\n\n"
                   if changes else "")
                + f"x1/S history of every member: ![x1]({ctx.figure_link(plot)}) {corner_note(histories)}\n\n"
                f"{provenance_note(runs)}")
    tables = {"members": pd.DataFrame(rows), "statistics": pd.DataFrame(summary)}
    if changes:
        tables["changes"] = pd.DataFrame(changes)
    return StudyResult(name="step_ensemble", report="step", title="Backward-facing step: ensemble of MPPM runs",
                       markdown=markdown, checks=checks, tables=tables,
                       parameters={"reynolds": re, "seeds": {str(n): list(s) for n, s in plan.items()},
                                   "jitter": ENSEMBLE_JITTER})

"""Cavity studies on the particle cloud (Hwang's slides "Cavity flow", "CPU time"): ``cavity_stability``
(conditioning and stable diffusion numbers on evolved clouds), ``cavity_seed_observation`` (the seed's
"weird consequences" of PS) and ``cavity_cpu_time`` (the seed's CPU-time table; in ``reports/cavity.md``
because ``reports/benchmarks.md`` is written by ``nox -s benchmarks`` from pytest-benchmark JSON).

Set-up and Ghia's points as in :mod:`partflow.verification.studies.cavity`.
"""

from __future__ import annotations

import os
import platform

import numba
import numpy as np
import pandas as pd
import scipy.linalg
from scipy.spatial import cKDTree

from partflow.mppm.solver import State, Stepper
from partflow.verification.framework import (
    Check,
    StudyContext,
    StudyResult,
    markdown_table,
    observation,
    read_reference,
    register,
)
from partflow.verification.studies.cavity_common import (
    SETUP_MPPM,
    centreline_points,
    ghia_samples,
    mppm_plan,
    mppm_row,
    mppm_run,
    mppm_velocity,
    run_root,
)
from partflow.verification.studies.cavity_reference import reference_at


def spectrum_row(stepper: Stepper, state: State) -> dict[str, float]:
    """Conditioning, closest pair and the spectrum of the fluid block L_ff of an evolved cloud."""
    from partflow.operators import build_operators

    problem = stepper.problem
    cloud = np.concatenate([state.positions, problem.walls.positions])
    nf = state.positions.shape[0]
    ops = build_operators(cloud, problem.influence_radius, method=stepper.settings.diffusion, box=stepper.box,
                          gradient=False, max_condition=stepper.settings.max_condition)
    block = ops.laplacian[:nf, :nf].toarray()
    eig = scipy.linalg.eigvals(block)
    h2 = problem.spacing**2
    stable = 2.0 * -eig.real / np.abs(eig) ** 2
    d_max = float(stable.min() / h2) if eig.real.max() < 0 else 0.0
    nearest = cKDTree(state.positions).query(state.positions, 2)[0][:, 1].min() / problem.spacing
    row_abs = np.asarray(np.abs(ops.laplacian[:nf]).sum(axis=1)).ravel()
    kappa = ops.condition_number[:nf] if ops.condition_number is not None else None
    return {"particles": nf, "min pair distance / h_p": nearest,
            "SD kappa median": float(np.median(kappa)) if kappa is not None else float("nan"),
            "SD kappa max": float(kappa.max()) if kappa is not None else float("nan"),
            "max Re(lambda) h_p^2": float(eig.real.max() * h2), "max |lambda| h_p^2": float(np.abs(eig).max() * h2),
            "max |Im lambda| h_p^2": float(np.abs(eig.imag).max() * h2),
            "largest stable D (explicit Euler)": d_max, "Gershgorin D": float(2.0 / row_abs.max() / h2)}


@register("cavity_stability", report="cavity")
def study_stability(ctx: StudyContext) -> StudyResult:
    """SD conditioning and the largest stable diffusion number on evolved clouds, with and without the safeguard."""
    root = run_root(ctx)
    plan = mppm_plan(ctx)
    n = 32
    t_extra = plan.t_end(100) if ctx.full else 10.0
    rows, checks = [], []
    runs = [(re, m, True, "implicit", plan.t_end(re)) for re in plan.reynolds for m in ("ps", "sd")]
    runs += [(100, m, False, "implicit", t_extra) for m in ("sd", "ps")]
    runs += [(100, m, True, "explicit", t_extra) for m in ("sd", "ps")]
    for re, method, safeguard, scheme, t_run in ctx.cases(runs, "cavity stability"):
        stepper, state, note = mppm_run(root, re, method, n, t_run, safeguard=safeguard, scheme=scheme)
        row = {"Re": re, "method": method.upper(), "safeguard": "yes" if safeguard else "no (0.25 h_p, 3 per cell)",
               "diffusion": scheme, "cloud at t": state.time, "run": note or f"reached t = {t_run:g}"}
        row.update(spectrum_row(stepper, state) if state.step > 0 else {})
        rows.append(row)
        if safeguard and scheme == "implicit":
            checks.append(Check("cavity_stability", f"{method.upper()} Re {re}: max Re(lambda) h_p^2 of L_ff",
                                row["max Re(lambda) h_p^2"], -np.inf, 0.0,
                                "an eigenvalue with positive real part grows under explicit and implicit Euler "
                                "alike, at any dt: the evolved cloud must keep the Laplacian dissipative"))
    frame = pd.DataFrame(rows)
    markdown = (f"Set-up: {SETUP_MPPM}; mesh {n}^2; clouds taken at the end of each run ({plan.describe()}; the "
                f"runs without safeguard or with explicit diffusion to t = {t_extra:g}) or, for a run "
                "that blew up, at its last checkpoint. 'No safeguard' keeps particles only 0.25 h_p from walls and "
                "from each other and allows 3 per lattice cell. The spectrum is that of the fluid block L_ff of the "
                "assembled Laplacian (dense eigenvalues); the largest stable diffusion number of explicit Euler is "
                "D = min over eigenvalues of 2 |Re lambda| / |lambda|^2 / h_p^2 (0 if some Re lambda > 0); "
                "'Gershgorin D' is the rule used by the explicit scheme (2 / max row sum of |L| / h_p^2, a guarantee "
                "for PS only). kappa is the 1-norm condition number of the scaled SD moment matrix.\n\n"
                f"{markdown_table(frame, '{:.4g}')}\n")
    return StudyResult(name="cavity_stability", report="cavity",
                       title="Conditioning and stable diffusion numbers on evolved clouds", markdown=markdown,
                       checks=checks, tables={"stability": frame},
                       parameters={"mesh": n, "end times": plan.end_times, "t_extra": t_extra})


def flow_rate_variation(history: np.ndarray, window: float = 5.0) -> float:
    """``std(Q) / mean(Q)`` over the last ``window`` time units of a run (the seed shows t = 100 - 105)."""
    last = history[history[:, 0] >= history[-1, 0] - window, 3]
    return float(np.std(last) / np.mean(last))


def reference_deviation(stepper: Stepper, state: State, re: int, ctx: StudyContext) -> float:
    """``max |f - f_ref|`` of the MPPM velocities at Ghia's kept points against the extrapolated reference."""
    samples = ghia_samples(re, lambda ug, vg: (
        mppm_velocity(stepper, state, centreline_points(ug.coord, True))[:, 0],
        mppm_velocity(stepper, state, centreline_points(vg.coord, False))[:, 1]))
    return float(np.abs(samples - reference_at(ctx, re).value).max())


def sd_better_check(study: str, name: str, ps_error: float, sd_error: float, resolution: float) -> Check:
    """'SD better than PS' as the ratio ``PS/SD`` of ``max|f - ref|``, which must exceed
    ``1 + 2 resolution / SD`` (``resolution``: the reference's largest GCI band; each error is measured
    against the same uncertain reference, so each maximum may move by up to the band)."""
    return Check(study, name, ps_error / sd_error, 1.0 + 2.0 * resolution / sd_error, np.inf,
                 "the seed's claim 'SD better than PS' (Hwang's slide 'Cavity flow'): SD is consistent on irregular "
                 "clouds, PS carries an O(1/delta) error; both errors are measured against one reference whose band "
                 f"({resolution:.2e}) may move each maximum, so PS's must exceed SD's by more than twice that band, "
                 "the smallest gap this reference resolves")


def density_checks(density: pd.DataFrame, resolution: float) -> tuple[list[Check], list[str]]:
    """From rows (method, particles per cell, max|f-ref|): 'SD better than PS' at each density (checks,
    :func:`sd_better_check`) and the change of each method's deviation with density (observations),
    with one sentence per method."""
    checks, verdicts = [], []
    for count in sorted(density["particles per cell"].unique()):
        at = density[density["particles per cell"] == count].set_index("method")["max|f-ref|"]
        checks.append(sd_better_check("cavity_seed_observation", f"PS/SD max|f - ref|, {count} particle(s) per cell",
                                      at["PS"], at["SD"], resolution))
    for method in ("PS", "SD"):
        sub = density[density.method == method].sort_values("particles per cell")["max|f-ref|"].to_numpy()
        trend = "grows" if np.all(np.diff(sub) > 0) else "decreases" if np.all(np.diff(sub) < 0) else "is not monotone"
        verdicts.append(f"{method}: max|f - ref| {' -> '.join(f'{v:.4f}' for v in sub)} as the particles get denser "
                        f"(it {trend})")
        checks.append(observation("cavity_seed_observation", f"{method}: max|f - ref| densest / coarsest particles",
                                  sub[-1] / sub[0], "the seed reports PS worsening with denser particles as an "
                                  "observation of an inconsistent operator; no theory gives its size or sign at a "
                                  "fixed pressure mesh, so the ratio is printed, not judged"))
    return checks, verdicts


@register("cavity_seed_observation", report="cavity")
def study_seed_observation(ctx: StudyContext) -> StudyResult:
    """The seed's 'weird consequences' of PS: variations at low Re, worse results with denser particles."""
    root = run_root(ctx)
    plan = mppm_plan(ctx)
    n, t_end, densities = (32, plan.t_end(100), (1, 2)) if ctx.full else (16, 10.0, (1, 2))
    rows = []
    for ppc, method in ctx.cases([(p, m) for p in densities for m in ("ps", "sd")], "cavity particle density"):
        stepper, state, note = mppm_run(root, 100, method, n, t_end, particles_per_cell=ppc)
        row = mppm_row(stepper, state, 100)
        rows.append({"method": method.upper(), "particles per cell": ppc * ppc, "h_p": 1.0 / (n * ppc),
                     "max|f-ref|": reference_deviation(stepper, state, 100, ctx),
                     "max|u-uG|": row["max|u-uG|"], "max|v-vG|": row["max|v-vG|"], "note": note})
    density = pd.DataFrame(rows)
    checks, verdicts = density_checks(density, float(reference_at(ctx, 100).band.max()))
    ps_grows = bool(np.all(np.diff(density[density.method == "PS"]["max|f-ref|"].to_numpy()) > 0))
    reynolds, mesh = plan.reynolds, plan.compared
    variation = []
    for re in reynolds:
        for method in ("ps", "sd"):
            _, state, _ = mppm_run(root, re, method, mesh, plan.t_end(re))
            variation.append({"Re": re, "method": method.upper(), "mesh": f"{mesh}^2", "t_end": state.time,
                              "std(Q)/mean(Q), last 5 time units": flow_rate_variation(state.history_array())})
    var = pd.DataFrame(variation)
    column = "std(Q)/mean(Q), last 5 time units"
    ps = var[var.method == "PS"].set_index("Re")[column]
    sd = var[var.method == "SD"].set_index("Re")[column]
    low = min(reynolds)
    why = ("the seed's 'pronounced solution variations in low-Reynolds-number flows' with PS: at steady state the "
           "flow rate of a consistent operator stays put, so PS must vary more than SD at the lowest Re")
    if ctx.full:
        checks.append(Check("cavity_seed_observation", f"PS/SD variation of Q at Re {low}", ps.loc[low] / sd.loc[low],
                            1.0, np.inf, why))
    else:
        checks.append(observation("cavity_seed_observation", f"PS/SD variation of Q at Re {low}",
                                  ps.loc[low] / sd.loc[low],
                                  why + f"; at quick size the run ends at t = {plan.t_end(low):g}, before the "
                                  "steady state, so the start-up trend dominates std(Q)"))
    low_re_largest = bool(ps.idxmax() == low) if len(reynolds) > 1 else None
    variation_verdict = (
        f"PS varies {ps.loc[low] / sd.loc[low]:.2g}x as much as SD at Re = {low}"
        + ("" if low_re_largest is None else
           f"; PS's variation is {'largest' if low_re_largest else 'not largest'} at the lowest Re, so the seed's "
           f"'pronounced solution variations in low-Reynolds-number flows' is "
           f"**{'reproduced' if low_re_largest else 'not reproduced'}** (in relative size: all are below "
           f"{var[column].max():.1e})"))
    markdown = (f"Set-up: {SETUP_MPPM}, but with {', '.join(str(p * p) for p in densities)} particles per cell "
                f"(pressure mesh fixed at {n}^2, so only the particle spacing h_p changes); Re = 100; "
                f"t = {t_end:g}. 'ref' is the extrapolated steady reference of the study `cavity_reference` at "
                f"Ghia's kept points.\n\n"
                f"{markdown_table(density, '{:.4f}')}\n\n*Denser particles:* {'; '.join(verdicts)}. The seed's "
                "observation 'inaccurate results with denser particle distribution' for PS is "
                f"**{'reproduced' if ps_grows else 'not reproduced'}** "
                "by these numbers.\n\n*Variations in time* of the recirculation flow rate over the last 5 time units "
                f"of the main runs ({plan.describe()}):\n\n{markdown_table(var, '{:.2e}')}\n\n{variation_verdict}.\n")
    return StudyResult(name="cavity_seed_observation", report="cavity", title="The seed's observation on PS",
                       markdown=markdown, checks=checks, tables={"density": density, "variation": var},
                       parameters={"mesh": n, "t_end": t_end, "densities": densities})


#: Rounds of the alternating operator timing (after one warm-up round of each method).
TIMING_ROUNDS = 7
#: The SD Laplacian reproduces the Laplacian of a quadratic to round-off: eps times the moment matrix's
#: condition number (at most the solver's max_condition, 1e8) times the field scale (4 here).
QUADRATIC_BAND = 1e-6


def operator_timing(stepper: Stepper, state: State) -> tuple[dict[str, float], dict[str, float]]:
    """Median seconds of assembling the PS and the SD Laplacian of one evolved cloud (fluid and wall
    particles), timed after a warm-up of each, in alternating order (PS first in even rounds, SD first
    in odd ones), :data:`TIMING_ROUNDS` rounds; and each operator's max error on ``f = x^2 + y^2``
    (``lap f = 4``) over the fluid particles."""
    import time

    from partflow.operators import build_operators

    problem = stepper.problem
    cloud = np.concatenate([state.positions, problem.walls.positions])
    nf = state.positions.shape[0]

    def assemble(method: str):
        return build_operators(cloud, problem.influence_radius, method=method, box=stepper.box, gradient=False,
                               max_condition=stepper.settings.max_condition).laplacian

    errors = {}
    for method in ("ps", "sd"):
        laplacian = assemble(method)  # warm-up: compiles or loads the kernels
        errors[method] = float(np.abs(laplacian[:nf] @ (cloud ** 2).sum(axis=1) - 4.0).max())
    seconds: dict[str, list[float]] = {"ps": [], "sd": []}
    for k in range(TIMING_ROUNDS):
        for method in ("ps", "sd") if k % 2 == 0 else ("sd", "ps"):
            started = time.perf_counter()
            assemble(method)
            seconds[method].append(time.perf_counter() - started)
    return {m: float(np.median(v)) for m, v in seconds.items()}, errors


@register("cavity_cpu_time", report="cavity")
def study_cpu_time(ctx: StudyContext) -> StudyResult:
    """The seed's CPU-time table for the cavity: diffusion-operator time and total time to the end time."""
    seed, _ = read_reference("cpu_time_diffusion.csv")
    seed = seed[seed.case == "cavity"].set_index("Re")
    plan = mppm_plan(ctx)
    mesh = plan.compared
    root = run_root(ctx)
    rows, checks = [], []
    for re in ctx.cases(plan.reynolds, "cavity CPU time"):
        timing = {}
        t_end = plan.t_end(re)
        for method in ("ps", "sd"):
            stepper, state, _ = mppm_run(root, re, method, mesh, t_end)
            timing[method] = state
        medians, errors = operator_timing(stepper, timing["sd"])
        ratio = timing["sd"].diffusion_seconds / timing["ps"].diffusion_seconds
        rows.append({"Re": re, "mesh": f"{mesh}^2", "t_end": t_end,
                     "PS diffusion s": timing["ps"].diffusion_seconds, "SD diffusion s": timing["sd"].diffusion_seconds,
                     "SD/PS": ratio, "PS total s": timing["ps"].wall_seconds, "SD total s": timing["sd"].wall_seconds,
                     "JIT s (PS, SD)": f"{timing['ps'].compile_seconds:.3g}, {timing['sd'].compile_seconds:.3g}",
                     "assembly median ms PS": 1e3 * medians["ps"], "assembly median ms SD": 1e3 * medians["sd"],
                     "assembly SD/PS": medians["sd"] / medians["ps"],
                     "steps (SD)": timing["sd"].step, "particles at end (SD)": timing["sd"].positions.shape[0],
                     "seed PS s": float(seed.loc[re, "PS_seconds"]), "seed SD s": float(seed.loc[re, "SD_seconds"]),
                     "seed SD/PS": float(seed.loc[re, "SD_seconds"] / seed.loc[re, "PS_seconds"])})
        checks.append(Check("cavity_cpu_time", f"SD Laplacian of x^2 + y^2 on the timed cloud, max |L f - 4|, Re {re}",
                            errors["sd"], 0.0, QUADRATIC_BAND,
                            "the timed SD operator must be the consistent one its cost buys: SD is exact for "
                            "quadratics, so it reproduces lap f = 4 to round-off (eps x condition <= 1e8 x 4)"))
        checks.append(observation("cavity_cpu_time", f"PS Laplacian of x^2 + y^2 on the timed cloud, max |L f - 4|, "
                                  f"Re {re}", errors["ps"], "PS is not consistent on irregular clouds (O(1) errors "
                                  "near walls and crowded particles): no band from theory, shown beside SD's"))
        checks.append(observation("cavity_cpu_time", f"SD/PS diffusion time of the runs, Re {re}", ratio,
                                  "issue 3 target: SD's operator within 1.5x of PS (the seed's ratio is "
                                  f"{rows[-1]['seed SD/PS']:.3g}x); a "
                                  "timing on a shared machine, so an observation (JIT time left out; benchmarks.md "
                                  "times the steps warm, alternating)"))
        checks.append(observation("cavity_cpu_time", f"SD/PS assembly time, median of {TIMING_ROUNDS} alternating "
                                  f"rounds, Re {re}", medians["sd"] / medians["ps"],
                                  "the same target on the operator alone, warmed up and alternated in one run; "
                                  "still a timing on a shared machine"))
        if ctx.full and re == 1000 and plan.meshes[-1] == 128 and t_end == 100.0:
            _, finest, _ = mppm_run(root, re, "sd", 128, t_end)
            checks.append(observation("cavity_cpu_time", "Re 1000 SD 128^2 to t = 100, minutes",
                                      finest.wall_seconds / 60, "issue 3 target: under 30 minutes on this "
                                      "2-core machine; a wall time on a shared machine, so an observation"))
    frame = pd.DataFrame(rows)
    machine = (f"{platform.processor() or platform.machine()}, {os.cpu_count()} logical CPUs, numba threads "
               f"{numba.get_num_threads()}, load average {', '.join(f'{v:.2f}' for v in os.getloadavg())}; the "
               "machine is shared, so wall times include contention")
    markdown = (f"Set-up: {SETUP_MPPM}; mesh {mesh}^2 (the finest with both PS and SD); "
                f"{plan.describe()} (the seed measured to t = 100; the SD/PS ratio is a rate, so a shorter run "
                "measures it too). 'Diffusion' is the time in the "
                "intermediate step: assembling the PS/SD Laplacian of the moved cloud (neighbour search included) "
                "and the semi-implicit solve, numba's JIT work (cache load, compilation) left out and shown apart. "
                "'Assembly': the PS and SD Laplacian of the final SD cloud assembled after a warm-up, "
                f"{TIMING_ROUNDS} rounds in alternating order, medians. Machine: {machine}. Runs resumed from "
                f"checkpoints add up the time of each part.\n\n{markdown_table(frame, '{:.4g}')}\n")
    return StudyResult(name="cavity_cpu_time", report="cavity", title="CPU time of the diffusion operator (cavity)",
                       markdown=markdown, checks=checks, tables={"cpu_time": frame},
                       parameters={"mesh": mesh, "end times": plan.end_times, "timing rounds": TIMING_ROUNDS})

"""Shared pieces of the CPM studies: sweeps, fitted orders, the issue's particle/CPU targets, shock
position checks and one report section per case (table, orders, L1 plot, profiles, x-t plot).

The studies are in ``partflow.verification.studies.cpm`` (scalar laws), ``cpm_shocktubes``, ``cpm_water_hammer``,
``cpm_interactions`` and ``cpm_traffic``; this module registers none.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow.cases.cpm_plotting import plot_convergence, plot_profiles, plot_trajectory  # noqa: E402
from partflow.cases.cpm_scalar import sweep  # noqa: E402
from partflow.convergence import observed_order  # noqa: E402
from partflow.verification.framework import Check, Kind, StudyContext, markdown_table  # noqa: E402

FV_NOTE = ("FV: N uniform cells, CFL 0.8, Godunov (Burgers) / Roe (systems) upwind flux; UD with forward "
           "Euler, Van Leer = MUSCL on the primitive variables with the Van Leer limiter and SSP-RK2.")


def run_sweep(ctx: StudyContext, runner, sizes: dict[str, list[int]], label: str,
              collect: list | None = None) -> tuple[pd.DataFrame, dict]:
    """:func:`partflow.cases.cpm_scalar.sweep` with the runner's progress bar."""
    return sweep(runner, sizes, lambda items: ctx.cases(items, label), collect)


def fitted_orders(frame: pd.DataFrame, finest: int = 3) -> dict[str, float]:
    """Least-squares L1 order per method over the ``finest`` levels (``nan`` if an error is at round-off)."""
    out = {}
    for method, group in frame.groupby("method"):
        errors = group["L1"].to_numpy()
        if np.all(errors > 1e-13) and errors.size >= 2:
            out[method] = observed_order(1.0 / group["N (initial)"].to_numpy(dtype=float), errors,
                                         finest=min(finest, errors.size))
        else:
            out[method] = float("nan")
    return out


#: Theory for the L1 order of the FV baselines by the kind of exact solution: (lowest, highest, reason).
FV_ORDER_THEORY = {
    "smooth": {"upwind": (1.0, 1.0, "first-order upwind on smooth data"),
               "vanleer": (2.0, 2.0, "second-order MUSCL on smooth data")},
    "kink": {"upwind": (1.0, 1.0, "a first-order scheme on a continuous solution with a kink travelling on a "
                                  "characteristic: L1 order 2p/(p+1) = 1 for p = 1 (a jump in the first derivative is "
                                  "smeared over a zone that grows like sqrt(t h))"),
             "vanleer": (4.0 / 3.0, 4.0 / 3.0, "a second-order scheme on a continuous solution with a kink travelling "
                                               "on a characteristic: L1 order 2p/(p+1) = 4/3 for p = 2 (the smeared "
                                               "zone grows like h^(2/3))")},
    "jumps": {"upwind": (0.5, 1.0, "a monotone first-order scheme on a solution with jumps: L1 order 1/2 at "
                                   "linear jumps (Kuznetsov's rate; the smeared zone grows like sqrt(t h)) up to 1 "
                                   "at shocks, which it keeps a fixed number of cells wide"),
              "vanleer": (0.5, 2.0, "a TVD MUSCL scheme on a solution with jumps: at least the monotone rate 1/2 "
                                    "at jumps, 1 at shocks, and at most its formal order 2 where the smooth part's "
                                    "error still dominates")},
}
#: Relative allowance of a least-squares order over the three finest levels in the pre-asymptotic range, the
#: same as every order band of the CPM studies (order 2 in [1.6, 2.4]).
ORDER_ALLOWANCE = 0.2


def fv_order_checks(study: str, case: str, orders: dict[str, float], solution: str,
                    skip: tuple[str, ...] = (), frame: pd.DataFrame | None = None) -> list[Check]:
    """A check of each FV baseline's observed L1 order (``orders``) against :data:`FV_ORDER_THEORY`
    [``solution``] widened by :data:`ORDER_ALLOWANCE` (``skip``: methods the study judges with a band of its
    own), and with the sweep's ``frame``, Van Leer's L1 below upwind's at their finest common size: the orders
    alone cannot tell a Van Leer fallen back to first order from upwind where the solution has shocks. Pass
    ``frame`` only where the solution has smooth parts, rarefactions or linear jumps, where the reconstruction
    pays: a solution of shocks only is held in a few cells by both schemes (a discrete travelling wave), so
    Van Leer need not beat upwind there (the merging shocks at 3200 cells: 1.14e-3 against 1.06e-3)."""
    checks = []
    for method, (low, high, why) in FV_ORDER_THEORY[solution].items():
        if method in skip:
            continue
        if method not in orders:
            raise ValueError(f"{study} {case}: no observed order of {method} to judge (was it run?)")
        label = "UD" if method == "upwind" else "Van Leer"
        checks.append(Check(study, f"{case}: {label} observed order", orders[method], (1.0 - ORDER_ALLOWANCE) * low,
                            (1.0 + ORDER_ALLOWANCE) * high, f"{why} (theory [{low:g}, {high:g}], "
                            f"{ORDER_ALLOWANCE:.0%} allowance for a three-level fit)"))
    if frame is not None:
        sizes = sorted(set(frame[frame.method == "upwind"]["N (initial)"]) & set(frame[frame.method == "vanleer"]
                                                                                ["N (initial)"]))
        at = frame[frame["N (initial)"] == sizes[-1]].set_index("method")["L1"]
        checks.append(Check(study, f"{case}: Van Leer L1 / UD L1 at {sizes[-1]} cells", at["vanleer"] / at["upwind"],
                            0.0, float(np.nextafter(1.0, 0.0)),
                            "at equal cells the limited second-order reconstruction is more accurate than first-order "
                            "upwind (it smears a jump over fewer cells and has a smaller error where the solution is "
                            "smooth); a Van Leer that falls back to upwind gives 1"))
    return checks


def fewer_particles_checks(study: str, frame: pd.DataFrame, case: str) -> tuple[list[Check], str]:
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
              "issue target: lower CPU time than Van Leer (single thread); a timing on a shared machine "
              "(one run, JIT warmed), so an observation: benchmarks.md times both side by side",
              kind=Kind.OBSERVATION),
    ]
    return checks, text


def shock_check(study: str, frame: pd.DataFrame, case: str, length: float) -> Check:
    """Issue target: the finest CPM shock position error below 1e-3 of the domain length."""
    cpm = frame[frame.method == "cpm"].sort_values("N (initial)")
    return Check(study, f"{case}: CPM shock position error / L (finest)",
                 float(cpm["shock position error"].iloc[-1]) / length, 0.0, 1e-3,
                 "issue target: below 1e-3 of the domain length")


#: relative Rankine-Hugoniot residual allowed per unit of ``1 + max(|h|, |v|)`` beside the shock
RH_ROUND_OFF = 64 * float(np.finfo(float).eps)
#: smallest relative Lax margin that round-off cannot produce
LAX_ROUND_OFF = 16 * float(np.finfo(float).eps)
RH_WHY = ("states and speed satisfy sigma [U] = [F(U)] up to the round-off of evaluating it: each of the four terms "
          "carries a few ulps, and the states are stored as invariants (h = w+ + w-, so an ulp of h is a relative "
          "error eps |h| of U = e^h) and the Newton solve stops at 4e-16 relative; band 64 eps (1 + max|h|, |v|), "
          "the residual divided by that is shown")
LAX_WHY = ("every shock particle must satisfy Lax lambda_k(L) > sigma > lambda_k(R) by more than the round-off of the "
           "speeds (16 eps relative), or it could not be told from a characteristic")


def shock_residual_checks(study: str, results: list, label: str) -> list[Check]:
    """Lax and Rankine-Hugoniot checks over every shock particle of every CPM run in ``results``: for the
    systems after every step (:func:`partflow.cases.cpm_systems.shock_diagnostics` in ``extra``), for
    Burgers Lax at the output time (its kernel moves shocks at the Rankine-Hugoniot speed itself);
    none without a shock."""
    runs = [r for r in results if r.method == "cpm" and r.extra.get("shock_checks", 0) > 0]
    if not runs:
        return []
    count = sum(int(r.extra["shock_checks"]) for r in runs)
    lax = min(r.extra["lax_margin"] for r in runs)
    checks = [Check(study, f"{label}: min relative Lax margin ({count} shock states in {len(runs)} runs)", lax,
                    LAX_ROUND_OFF, float("inf"), LAX_WHY)]
    if all("rh_residual" in r.extra for r in runs):  # the system runs record RH after every step
        rh = max(r.extra["rh_residual"] / (RH_ROUND_OFF * (1.0 + r.extra["shock_state"])) for r in runs)
        checks.append(Check(study, f"{label}: max RH residual / (64 eps (1 + |state|)), every shock particle and "
                                   "step", rh, 0.0, 1.0, RH_WHY))
    return checks


INDEPENDENT_RH_WHY = ("Rankine-Hugoniot rebuilt here from the shock particles' stored invariants and speed with the "
                      "isothermal flux written in this study (w+- = (h +- v)/2, U = (e^h, e^h v), F = (e^h v, "
                      "e^h v^2 + e^h)), sharing no function with the solver's shock solve: round-off band as above")


def isothermal_rh_residual(shock: tuple[float, ...]) -> tuple[float, float]:
    """``(relative RH residual, max |h|, |v|)`` of one stored shock ``(sigma, w-_L, w+_L, w-_R, w+_R)``
    with the isothermal relations written out here (independent of :mod:`partflow.systems.characteristic`)."""
    sigma, wl0, wl1, wr0, wr1 = shock
    states = []
    for w_minus, w_plus in ((wl0, wl1), (wr0, wr1)):
        h, v = w_plus + w_minus, w_plus - w_minus
        rho = math.exp(h)
        states.append((h, v, np.array([rho, rho * v]), np.array([rho * v, rho * v * v + rho])))
    (hl, vl, ul, fl), (hr, vr, ur, fr) = states
    residual = np.abs(sigma * (ul - ur) - (fl - fr))
    scale = abs(sigma) * (np.abs(ul) + np.abs(ur)) + np.abs(fl) + np.abs(fr)
    return float(np.max(residual / scale)), max(abs(hl), abs(vl), abs(hr), abs(vr))


def independent_rh_check(study: str, results: list, label: str) -> list[Check]:
    """Rankine-Hugoniot of every shock particle at the end of every isothermal CPM run in ``results``,
    recomputed by :func:`isothermal_rh_residual`; none without a shock."""
    shocks = [shock for r in results if r.method == "cpm" and r.extra.get("system") == "isothermal"
              for shock in r.extra.get("final_shocks", [])]
    if not shocks:
        return []
    worst = max(residual / (RH_ROUND_OFF * (1.0 + state)) for residual, state in map(isothermal_rh_residual, shocks))
    return [Check(study, f"{label}: max RH residual / (64 eps (1 + |state|)), flux written independently, "
                         f"{len(shocks)} final shock particles", worst, 0.0, 1.0, INDEPENDENT_RH_WHY)]


def case_section(ctx: StudyContext, stem: str, title: str, runner, sizes: dict[str, list[int]], *,
                 labels: tuple[str, ...] = ("u",), fit_cpm: bool = True, fit_fv: bool = True,
                 record_size: int | None = None,
                 record_options: dict | None = None, record: int = 40,
                 collect: list | None = None) -> tuple[pd.DataFrame, dict[str, float], str]:
    """Sweep one case; table, observed orders (``fit_cpm``/``fit_fv``: shown for CPM/the FV baselines; a study
    shows only orders it judges), L1 plot, profiles and an x-t trajectory plot (``record``
    frames of the CPM run with ``record_size`` particles, Hwang's slide "Particle Trajectory"); every run's
    result is appended to ``collect`` if given."""
    frame, finest = run_sweep(ctx, runner, sizes, stem, collect)
    orders = fitted_orders(frame)
    shown = {k: v for k, v in orders.items() if (fit_cpm if k == "cpm" else fit_fv)}
    groups = {m: (g["size (final)"].to_numpy(), g["L1"].to_numpy()) for m, g in frame.groupby("method")}
    conv = plot_convergence(groups, ctx.figure_dir / f"cpm_{stem}_l1.png", title=title)
    prof = plot_profiles(list(finest.values()), ctx.figure_dir / f"cpm_{stem}_profile.png", title=title,
                         labels=labels)
    size = record_size or sizes["cpm"][0]
    traj = plot_trajectory(runner("cpm", size, record=record, **(record_options or {})).trajectory,
                           ctx.figure_dir / f"cpm_{stem}_xt.png", title=f"CPM particles, {title} (N = {size})")
    fitted = ", ".join(f"{k} {v:.2f}" for k, v in shown.items())
    text = (markdown_table(frame) + "\n\nObserved orders (least squares over the 3 finest levels, h = 1/N): "
            + fitted + f"\n\n![L1]({ctx.figure_link(conv)}) "
            f"![profiles]({ctx.figure_link(prof)}) ![x-t]({ctx.figure_link(traj)})")
    return frame, orders, text

"""A cavity reference sharper than Ghia (issue 16, build item 3): Newton on a mesh ladder, Richardson, GCI.

The reference is :mod:`partflow.fv.steady_cavity` (stream-function form, second-order central
differences, Newton with a sparse direct solve: no pressure, no projection, nothing of MPPM or of
the time-marching FV). At each point the three finest meshes of the ladder give the Richardson
extrapolation and its Grid Convergence Index (Celik et al. 2008, :mod:`partflow.convergence`),
with the factor-of-safety rule of Roache (1998) as stated by Oberkampf & Roy (2010, sec. 8.7):
where the apparent order of a point lies within 10 % of the formal order 2, Celik's
``phi_ext`` and ``GCI_fine`` (``Fs = 1.25``); elsewhere the order limited to ``[0.5, 2]`` and
``Fs = 3``; an undefined apparent order takes the most cautious ``p = 0.5``. ``GCI_fine |phi_1|`` is
the band around the finest value ``phi_1`` that holds the exact one; the reference value is the
extrapolated ``phi_ext``, so the band of a point around it is ``GCI_fine |phi_1| + |phi_ext - phi_1|``.

Solutions are kept on disk under ``runs/cavity/`` by :func:`steady_solution` (the one place that
reads and writes them).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from partflow.convergence import grid_convergence_index, observed_order  # noqa: E402
from partflow.errors import InvalidArgumentError  # noqa: E402
from partflow.fv.steady_cavity import (  # noqa: E402
    SteadyCavityResult,
    continue_in_reynolds,
    manufactured_error,
    prolong,
    solve_steady_cavity,
)
from partflow.verification.framework import Check, StudyContext, StudyResult, markdown_table, observation, register  # noqa: E402
from partflow.verification.studies.cavity_common import GhiaProfile, ghia, marks_note, run_root  # noqa: E402
from partflow.verification.studies.common import save_figure, stored_result  # noqa: E402

#: The scalars of a stored steady solution, and the modules that compute it.
STEADY_SCALARS = ("n", "reynolds", "lid_speed_at_centre", "residual", "newton_steps", "seconds")
STEADY_MODULES = ("partflow.fv.steady_cavity",)

NEWTON_TOLERANCE = 1e-10
FORMAL_ORDER = 2.0
#: Ghia's tables are printed to five decimals: half a unit of the last digit.
GHIA_ROUNDING = 5e-6
#: Roache's factor of safety for an uncertainty whose order is not established (Oberkampf & Roy 2010).
UNPROVEN_SAFETY = 3.0
#: Band of the observed order of the ladder, set from theory before the run.
ORDER_BAND = (1.6, 2.4)
ORDER_WHY = ("formal order 2 (central differences, 5-point Laplacian twice, Thom-type ghost walls); +-0.4 allows a "
             "pre-asymptotic change of the error constant by 2^0.4 = 1.3 between mesh pairs and excludes first "
             "order (a wall closure one order short) and third")
SETUP = ("steady stream-function form nu lap^2 psi - psi_y (lap psi)_x + psi_x (lap psi)_y = 0 on the (n+1)^2 nodes "
         "of the unit square, 5-point Laplacian applied twice, central first differences, walls psi = 0 with "
         "mirrored ghost nodes (lid: psi_ghost = psi_mirror + 2 h), Newton with the exact Jacobian and a sparse "
         f"LU (SuperLU) per step to a relative residual < {NEWTON_TOLERANCE:g}; Re continuation from the Stokes "
         "solution on meshes up to 64^2, finer meshes started from the next coarser one (bicubic); velocities at "
         "Ghia's points by central differences of psi at the nodes and a cubic spline along the centreline")


def ladder(ctx: StudyContext) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(Reynolds numbers, meshes): full Re 100/400/1000 on 32^2-512^2 (the report's cost table gives the
    time of each solve; 512^2 dominates, minutes in all, well inside the 2-hour full verify); quick
    Re 100 and 400 on 16^2-128^2 (seconds). 32^2 and 64^2 stay in the full ladder because FV and MPPM
    run there and their bands use this solver's own error on their mesh."""
    return ((100, 400, 1000), (32, 64, 128, 256, 512)) if ctx.full else ((100, 400), (16, 32, 64, 128))


def _compute(root: str, n: int, re: int) -> SteadyCavityResult:
    if n <= 64:
        return continue_in_reynolds(n, [float(re)], tolerance=NEWTON_TOLERANCE)[float(re)]
    coarse = steady_solution(root, n // 2, re)
    return solve_steady_cavity(n, float(re), initial=prolong(coarse, n), tolerance=NEWTON_TOLERANCE)


@functools.cache
def steady_solution(root: str, n: int, re: int) -> SteadyCavityResult:
    """The steady reference on ``n x n`` cells at ``Re = re``, kept in ``root/steady_*.npz`` under its
    provenance key (:func:`partflow.verification.studies.common.stored_result`: recomputed when other code or
    settings made it)."""
    path = Path(root) / f"steady_re{re}_n{n}_tol{NEWTON_TOLERANCE:g}.npz"

    def compute() -> tuple[dict[str, np.ndarray], dict[str, object]]:
        result = _compute(root, n, re)
        return {"psi": result.psi}, {k: getattr(result, k) for k in STEADY_SCALARS}

    arrays, scalars = stored_result(path, {"n": n, "reynolds": re, "tolerance": NEWTON_TOLERANCE,
                                           "continuation": "Stokes, then Re and mesh continuation"},
                                    STEADY_MODULES, compute)
    return SteadyCavityResult(psi=arrays["psi"], **scalars)


@dataclass(frozen=True)
class Reference:
    """Extrapolated values at points, their absolute GCI band, the apparent order and safety factor
    of each point, and the values on every mesh of the ladder (``{n: values}``)."""

    value: np.ndarray
    band: np.ndarray
    order: np.ndarray
    safety: np.ndarray
    on_mesh: dict[int, np.ndarray]


def extrapolate(meshes: tuple[int, ...], on_mesh: dict[int, np.ndarray]) -> Reference:
    """Richardson extrapolation and GCI band at each point from the three finest meshes (module docstring)."""
    n1, n2, n3 = sorted(meshes)[-1:-4:-1]
    h = (1.0 / n1, 1.0 / n2, 1.0 / n3)
    value, band, order, safety = [], [], [], []
    for phi in zip(on_mesh[n1], on_mesh[n2], on_mesh[n3], strict=True):
        try:
            gci = grid_convergence_index(h, phi)
            p = gci.order
        except InvalidArgumentError:
            gci, p = None, float("nan")
        r = h[1] / h[0]
        if gci is not None and abs(p - FORMAL_ORDER) <= 0.1 * FORMAL_ORDER:
            value.append(gci.extrapolated)
            band.append(gci.gci_fine * abs(phi[0]) + abs(gci.extrapolated - phi[0]))
            safety.append(1.25)
        else:
            p_used = 0.5 if not np.isfinite(p) else min(max(p, 0.5), FORMAL_ORDER)
            step = (phi[0] - phi[1]) / (r**p_used - 1.0)
            value.append(phi[0] + step)
            band.append((UNPROVEN_SAFETY + 1.0) * abs(step))
            safety.append(UNPROVEN_SAFETY)
        order.append(p)
    return Reference(np.array(value), np.array(band), np.array(order), np.array(safety), on_mesh)


def _samples(result: SteadyCavityResult, u_at: np.ndarray, v_at: np.ndarray) -> np.ndarray:
    return np.r_[result.centreline_u(u_at), result.centreline_v(v_at)]


def reference_at(ctx: StudyContext, re: int, *, grid: bool = False) -> Reference:
    """The reference at Ghia's kept points of ``Re = re`` (u on x = 0.5, then v on y = 0.5, the order
    of :func:`partflow.verification.studies.cavity_common.ghia_samples`): at the printed coordinates, where the
    studies sample MPPM and FV, or with ``grid`` at the exact nodes of Ghia's 129-point grid."""
    _, meshes = ladder(ctx)
    u_g, v_g = ghia(re)
    u_at, v_at = ((g.grid if grid else g.coord)[g.keep] for g in (u_g, v_g))
    root = run_root(ctx)
    return extrapolate(meshes, {n: _samples(steady_solution(root, n, re), u_at, v_at) for n in meshes})


def excess_over_band(samples: np.ndarray, reference: Reference) -> float:
    """``max_k (|f_k - ref_k| - band_k)``: how far ``samples`` lie outside the reference's band."""
    return float(np.max(np.abs(samples - reference.value) - reference.band))


def own_error(reference: Reference, n: int) -> float:
    """``max_k |phi_n - phi_ext|``: the reference solver's own error on ``n x n`` cells at the points."""
    return float(np.max(np.abs(reference.on_mesh[n] - reference.value)))


def _point_table(re: int, u_g: GhiaProfile, v_g: GhiaProfile, reference: Reference, finest: int) -> pd.DataFrame:
    rows = []
    count_u = int(u_g.keep.sum())
    labels = [("u(0.5, y)", "y", c, g, m) for c, g, m in zip(u_g.grid[u_g.keep], u_g.value[u_g.keep],
                                                            u_g.marked[u_g.keep], strict=True)]
    labels += [("v(x, 0.5)", "x", c, g, m) for c, g, m in zip(v_g.grid[v_g.keep], v_g.value[v_g.keep],
                                                             v_g.marked[v_g.keep], strict=True)]
    for k, (quantity, axis, coord, ghia_value, marked) in enumerate(labels):
        rows.append({"Re": re, "quantity": quantity, "at": f"{axis} = {coord:.4f}" + (" †" if marked else ""),
                     f"{finest}^2": reference.on_mesh[finest][k], "reference (extrapolated)": reference.value[k],
                     "GCI band": reference.band[k], "apparent order": reference.order[k],
                     "Fs": reference.safety[k], "Ghia": ghia_value, "Ghia - reference": ghia_value - reference.value[k],
                     "outside band": max(abs(ghia_value - reference.value[k]) - reference.band[k], 0.0)})
    assert len(rows) == count_u + int(v_g.keep.sum())
    return pd.DataFrame(rows)


#: Band of the manufactured-solution order (smooth polynomial solution, no corner singularity).
MANUFACTURED_BAND = (1.8, 2.2)


def solver_checks(ctx: StudyContext) -> tuple[list[Check], str]:
    """Checks of the reference solver that need no reference: the order on a manufactured solution
    (Re 100, nonlinear terms active) and the mirror symmetry of a reversed lid."""
    meshes = (32, 64, 128) if ctx.full else (16, 32, 64)
    errors = np.array([manufactured_error(n, 100.0) for n in meshes])
    order = observed_order(1.0 / np.array(meshes, dtype=float), errors)
    forward = solve_steady_cavity(32, 100.0, tolerance=NEWTON_TOLERANCE)
    backward = solve_steady_cavity(32, 100.0, lid=-1.0, tolerance=NEWTON_TOLERANCE)
    asymmetry = float(np.abs(backward.psi + forward.psi[::-1]).max() / np.abs(forward.psi).max())
    checks = [
        Check("cavity_reference", f"manufactured solution: order of max|psi - psi_e| over "
              f"{', '.join(f'{n}^2' for n in meshes)}", order, *MANUFACTURED_BAND,
              "formal order 2 on a smooth polynomial solution (no corner singularity): +-0.2 for the "
              "higher-order terms on a factor-4 ladder"),
        Check("cavity_reference", "reversed lid: max|psi(-U) + psi(U) mirrored| / max|psi|, 32^2, Re 100",
              asymmetry, 0.0, 1e-8, "x -> 1 - x with psi -> -psi maps the discrete equations onto themselves, so "
              f"the two solutions agree to the Newton tolerance {NEWTON_TOLERANCE:g} amplified by the conditioning"),
    ]
    text = ("*Solver checks.* Manufactured solution psi_e = 16 x^2 (1 - x)^2 y^2 (y - 1) (lid profile U(x) = "
            "16 x^2 (1 - x)^2, body force from the continuous operator, Re 100): max|psi - psi_e| = "
            f"{', '.join(f'{e:.2e}' for e in errors)} on {', '.join(f'{n}^2' for n in meshes)}; "
            f"reversed-lid asymmetry {asymmetry:.1e}.\n")
    return checks, text


def plot_ghia_deviation(ctx: StudyContext, re: int, u_g: GhiaProfile, v_g: GhiaProfile,
                        reference: Reference) -> Path:
    """Ghia minus the reference at Ghia's points, with the reference's GCI band as error bars."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    count = int(u_g.keep.sum())
    ghia_values = np.r_[u_g.value[u_g.keep], v_g.value[v_g.keep]]
    for ax, part, g, label, what in ((axes[0], slice(0, count), u_g, "y / L (-)", "u on x = 0.5"),
                                     (axes[1], slice(count, None), v_g, "x / L (-)", "v on y = 0.5")):
        ax.errorbar(g.grid[g.keep], ghia_values[part] - reference.value[part], yerr=reference.band[part], fmt="o",
                    ms=3, capsize=2)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set(xlabel=label, ylabel=f"{what.split()[0]}: Ghia - reference, over U (-)", title=f"Re = {re}: {what}")
    fig.suptitle("Ghia et al. minus the FV reference at Ghia's points (bars: the reference's GCI band)")
    return save_figure(fig, ctx.figure_dir / f"cavity_reference_ghia_re{re}.png")


@register("cavity_reference", report="cavity")
def study_reference(ctx: StudyContext) -> StudyResult:
    """The steady Newton reference on the ladder, extrapolated at Ghia's points, beside Ghia."""
    reynolds, meshes = ladder(ctx)
    root = run_root(ctx)
    checks, solver_text = solver_checks(ctx)
    tables, cost_rows, summary, parts = [], [], [], []
    for re in ctx.cases(reynolds, "cavity reference"):
        for n in meshes:
            result = steady_solution(root, n, re)
            cost_rows.append({"Re": re, "mesh": f"{n}^2", "unknowns": (n - 1) ** 2, "Newton steps": result.newton_steps,
                              "relative residual": result.residual, "solve s": result.seconds,
                              "min psi (nodes)": float(result.psi.min())})
        reference = reference_at(ctx, re, grid=True)
        u_g, v_g = ghia(re)
        ghia_values = np.r_[u_g.value[u_g.keep], v_g.value[v_g.keep]]
        pairs = list(zip(meshes[:-1], meshes[1:], strict=True))
        changes = np.array([np.abs(reference.on_mesh[a] - reference.on_mesh[b]).max() for a, b in pairs])
        coarse_h = 1.0 / np.array([a for a, _ in pairs], dtype=float)
        order = observed_order(coarse_h, changes, finest=2)
        checks.append(Check("cavity_reference", f"Re {re}: observed order of max|f_n - f_2n|, "
                            f"{meshes[-3]}^2-{meshes[-1]}^2", order, *ORDER_BAND, ORDER_WHY))
        finest_band = float(reference.band.max())
        ghia_grid_error = own_error(reference, 128)
        excess = excess_over_band(ghia_values, reference)
        stand_in = UNPROVEN_SAFETY * ghia_grid_error + GHIA_ROUNDING
        checks.append(observation(
            "cavity_reference", f"Re {re}: max(|Ghia - ref| - GCI band) at Ghia's points", excess,
            "Ghia et al. state no uncertainty for Tables I/II (the reference_data headers record none; values to "
            "five decimals), so no band can be derived and this is no check. Stand-in written before the run: a "
            "second-order solution on Ghia's 129-point grid errs by about this solver's own error on 128^2 "
            f"({ghia_grid_error:.2e}), times Roache's Fs = 3, plus rounding: {stand_in:.2e}, which Ghia "
            f"{'meets' if excess <= stand_in else 'exceeds'} here"))
        checks.append(observation("cavity_reference", f"Re {re}: largest GCI band of the reference", finest_band,
                                  "the reference's uncertainty (Celik et al. 2008); no band of its own to meet"))
        checks.append(observation("cavity_reference", f"Re {re}: median apparent order at the points",
                                  float(np.nanmedian(reference.order)),
                                  "per-point orders scatter where f_n - f_2n changes sign or nearly vanishes; "
                                  "the ladder's order (a least-squares fit of the max change) is the check"))
        deviation = ghia_values - reference.value
        summary.append({"Re": re, "max|Ghia - ref|": float(np.abs(deviation).max()),
                        "rms(Ghia - ref)": float(np.sqrt(np.mean(deviation**2))),
                        "max(|Ghia - ref| - band)": excess, "largest GCI band": finest_band,
                        "stand-in band (3 x own 128^2 error + rounding)": stand_in,
                        "ladder order": order})
        table = _point_table(re, u_g, v_g, reference, meshes[-1])
        figure = plot_ghia_deviation(ctx, re, u_g, v_g, reference)
        tables.append(table)
        steps = ", ".join(f"{a}->{b}: {c:.2e}" for (a, b), c in zip(pairs, changes, strict=True))
        unproven = int((reference.safety > 1.25).sum())
        parts.append(f"**Re = {re}.** Max change between meshes {steps} (least-squares order over the finest three "
                     f"meshes {order:.2f}); {unproven} of {reference.value.size} points have an apparent order "
                     f"outside 2 +- 10 % (Fs = 3). Largest |Ghia - reference| "
                     f"{np.abs(ghia_values - reference.value).max():.2e}, largest GCI band {finest_band:.2e}. "
                     f"{marks_note(re)}\n\n![Ghia - reference, Re {re}]({ctx.figure_link(figure)})\n\n"
                     f"{markdown_table(table, '{:.5f}')}\n")
    cost = pd.DataFrame(cost_rows)
    markdown = (f"Set-up: {SETUP}. Ladder {', '.join(f'{n}^2' for n in meshes)} ({'full' if ctx.full else 'quick'} "
                f"size) at Re {', '.join(str(r) for r in reynolds)}; Richardson extrapolation and GCI at each point "
                f"from {meshes[-3]}^2, {meshes[-2]}^2, {meshes[-1]}^2 (Celik et al. 2008, Fs = 1.25 where the "
                "apparent order is within 10 % of 2, else the order limited to [0.5, 2] and Fs = 3). Ghia's points "
                "are compared at the exact nodes (pt - 1)/128 of their grid (the printed four-decimal coordinates "
                "are rounded). No random numbers.\n\nCost of each solve (wall time of the Newton steps when the "
                f"solution was computed; reloaded solutions keep it):\n\n{markdown_table(cost, '{:.3g}')}\n\n"
                f"{solver_text}\n*Ghia's deviations from the reference* (at their kept interior points; Ghia et "
                f"al. state no uncertainty of their own):\n\n{markdown_table(pd.DataFrame(summary), '{:.2e}')}\n\n"
                + "\n".join(parts))
    return StudyResult(name="cavity_reference", report="cavity",
                       title="A steady cavity reference: Richardson extrapolation with GCI bands, beside Ghia",
                       markdown=markdown, checks=checks,
                       tables={"cost": cost, "ghia": pd.DataFrame(summary),
                               "points": pd.concat(tables, ignore_index=True)},
                       parameters={"reynolds": reynolds, "meshes": meshes, "tolerance": NEWTON_TOLERANCE})

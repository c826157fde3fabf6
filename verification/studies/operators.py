"""Operator error studies of the seed (Hwang's slides "Analysis of Laplacian operator", "Three-point stencil").

Set-up (the slides give none of it; these are our choices, stated in the report):
* periodic unit interval / square, particles x_i = ((i-1) + alpha (xi_i - 0.5)) / n_C with
  xi ~ U[0, 1) from ``numpy.random.default_rng(seed)`` (2-D: the same in each direction, an
  independent xi per particle and direction), wrapped into the box;
* test function phi = sin(2 pi x) (1-D), phi = sin(2 pi x) sin(2 pi y) (2-D);
* influence radius r_e = 3.1 / n_C (about 30 neighbours in 2-D), sensitivity over 2.1 and 4.1;
* norm: discrete relative L2 over all particles, ||approx - exact||_2 / ||exact||_2.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from partflow.arrangements import perturbed_lattice
from partflow.convergence import observed_order
from partflow.operators import Box, build_operators
from partflow.verification.framework import (
    Check,
    StudyContext,
    StudyResult,
    checks_table,
    markdown_table,
    read_reference,
    register,
)
from partflow.verification.studies.common import (
    fitted_orders,
    loglog_plot,
    pairwise_order_row,
    relative_l2,
    side_by_side,
)

R_E_FACTOR = 3.1
SENSITIVITY_RE = (2.1, 3.1, 4.1)
MAIN_SEED = 1
LEVELS = (8, 16, 32, 64, 128, 256)
FINEST = 4
ALPHAS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)


def _columns(dimension: int) -> list[str]:
    if dimension == 1:
        return ["PS_phi_x", "PS_phi_xx", "SD_phi_x", "SD_phi_xx"]
    return ["PS_phi_x", "PS_phi_y", "PS_lap", "SD_phi_x", "SD_phi_y", "SD_lap"]


def operator_errors(dimension: int, n_cells: int, alpha: float, seed: int, r_e_factor: float) -> dict[str, float]:
    """Relative L2 errors of the PS and SD gradient and Laplacian of the test function."""
    pts = perturbed_lattice(n_cells, alpha, seed, dimension)
    box = Box.unit(dimension, periodic=True)
    kx = 2 * np.pi * pts[:, 0]
    sy = np.sin(2 * np.pi * pts[:, 1]) if dimension == 2 else 1.0
    cy = np.cos(2 * np.pi * pts[:, 1]) if dimension == 2 else 0.0
    phi = np.sin(kx) * sy
    exact = {"phi_x": 2 * np.pi * np.cos(kx) * sy, "phi_y": 2 * np.pi * np.sin(kx) * cy,
             "lap": -dimension * (2 * np.pi) ** 2 * phi}
    out: dict[str, float] = {}
    for method in ("ps", "sd"):
        ops = build_operators(pts, r_e_factor / n_cells, method=method, box=box)
        grad = ops.apply_gradient(phi)
        lap_name = "phi_xx" if dimension == 1 else "lap"
        out[f"{method.upper()}_phi_x"] = relative_l2(grad[:, 0], exact["phi_x"])
        if dimension == 2:
            out[f"{method.upper()}_phi_y"] = relative_l2(grad[:, 1], exact["phi_y"])
        out[f"{method.upper()}_{lap_name}"] = relative_l2(ops.apply_laplacian(phi), exact["lap"])
    return out


def _bands(dimension: int) -> dict[str, tuple[float, float, str]]:
    """Expected order bands at alpha > 0, each with its justification."""
    sd_grad = (1.7, 2.3, "SD is exact for quadratics; the cubic Taylor remainder gives O(h^2) (seed: 1.99)")
    sd_lap = (0.7, 1.3, "SD Laplacian rows drop cubic terms: O(h^3)/h^2 = O(h), the seed's O(delta) (seed: 0.92-1.0)")
    ps_lap = (-1.3, -0.7, "PS Laplacian keeps phi_x sum(dx w/r^2)/sum(w) = O(1/delta) on scattered particles "
                          "(seed: -1.0)")
    bands = {"SD_phi_x": sd_grad}
    if dimension == 1:
        bands |= {"SD_phi_xx": sd_lap, "PS_phi_xx": ps_lap,
                  "PS_phi_x": (0.5, 1.5, "PS gradient drops the phi_xx sum(dx^3 w/r^2) term: first order at best, "
                                         "with the scatter of a random sum (seed: 0.88-1.39)")}
    else:
        bands |= {"SD_phi_y": sd_grad, "SD_lap": sd_lap, "PS_lap": ps_lap,
                  "PS_phi_x": (-0.3, 0.3, "in 2-D the PS gradient's O(1) moment error sum(dx dy w/r^2) stalls it "
                                          "(seed: 4.1e-2 at every n_C >= 32)"),
                  "PS_phi_y": (-0.3, 0.3, "as PS_phi_x")}
    return bands


def _level_table(dimension: int, levels: tuple[int, ...], alpha: float, seed: int, r_e_factor: float,
                 ctx: StudyContext, label: str) -> pd.DataFrame:
    rows = [{"n_C": n, **operator_errors(dimension, n, alpha, seed, r_e_factor)}
            for n in ctx.cases(levels, label)]
    return pd.DataFrame(rows)


def _operator_study(ctx: StudyContext, dimension: int) -> StudyResult:
    name = f"operators_{dimension}d"
    cols = _columns(dimension)
    seed_nc, _ = read_reference(f"operators_{dimension}d_vs_nc.csv")
    seed_alpha, _ = read_reference(f"operators_{dimension}d_vs_alpha.csv")
    seeds = (1, 2, 3, 4, 5) if ctx.full else (1, 2)
    checks: list[Check] = []

    nc = _level_table(dimension, LEVELS, 0.3, MAIN_SEED, R_E_FACTOR, ctx, f"{dimension}-D vs n_C")
    orders = fitted_orders(nc, "n_C", cols, FINEST)
    seed_orders = fitted_orders(seed_nc, "n_C", cols, FINEST)
    for col, (low, high, why) in _bands(dimension).items():
        checks.append(Check(name, f"order of {col}, alpha = 0.3", orders[col], low, high, why))

    if dimension == 2:
        stall = float(nc.PS_phi_x.iloc[-1])
        checks.append(Check(name, "PS_phi_x stall level at n_C = 256 (alpha = 0.3)", stall, 1e-2, 2e-1,
                            "the stalled PS gradient error is the O(alpha) moment error times phi_x: O(1e-2..1e-1) "
                            "for alpha = 0.3 (seed: 4.07e-2, within a factor of 4 either way)"))
    uniform = _level_table(dimension, LEVELS, 0.0, MAIN_SEED, R_E_FACTOR, ctx, f"{dimension}-D uniform")
    uniform_orders = fitted_orders(uniform, "n_C", cols, FINEST)
    for col in cols:
        checks.append(Check(name, f"order of {col}, alpha = 0", uniform_orders[col], 1.7, 2.3,
                            "on a uniform lattice odd moments vanish by symmetry: every operator is second order"))

    alpha_rows = [{"alpha": a, **operator_errors(dimension, 128, a, MAIN_SEED, R_E_FACTOR)}
                  for a in ctx.cases(ALPHAS, f"{dimension}-D vs alpha")]
    by_alpha = pd.DataFrame(alpha_rows)
    lap = "PS_phi_xx" if dimension == 1 else "PS_lap"
    positive = by_alpha[by_alpha.alpha > 0]
    growth = observed_order(positive.alpha.to_numpy(), positive[lap].to_numpy())
    checks.append(Check(name, f"growth exponent of {lap} in alpha (n_C = 128)", growth, 0.7, 1.3,
                        "the inconsistent term is proportional to the perturbation, so error ~ alpha "
                        "(seed: 0.94)"))
    ratio = float(by_alpha.SD_phi_x.iloc[-1] / by_alpha.SD_phi_x.iloc[0])
    checks.append(Check(name, "SD_phi_x error ratio alpha = 0.5 / alpha = 0", ratio, 0.8, 2.5,
                        "SD gradient stays second order for any alpha; only its constant grows (seed: 1.39 in 1-D, "
                        "1.46 in 2-D)"))

    sens_rows = []
    bands = _bands(dimension)
    for factor in ctx.cases(SENSITIVITY_RE, f"{dimension}-D sensitivity"):
        levels = tuple(n for n in LEVELS if factor / n < 0.5)
        for seed in seeds:
            table = _level_table(dimension, levels, 0.3, seed, factor, ctx, f"r_e = {factor}, seed {seed}")
            o = fitted_orders(table, "n_C", cols, FINEST)
            inside = all(bands[c][0] <= o[c] <= bands[c][1] for c in bands)
            sens_rows.append({"r_e*n_C": factor, "seed": seed, **{f"p({c})": o[c] for c in cols},
                              **{f"{c} @128": float(table.loc[table.n_C == 128, c].iloc[0]) for c in cols},
                              "bands hold": "yes" if inside else "no"})
    sens = pd.DataFrame(sens_rows)
    failing = int((sens["bands hold"] == "no").sum())
    checks.append(Check(name, "sensitivity cases (r_e, seed) outside the alpha = 0.3 bands", failing, 0, 0,
                        "the seed's behaviour must not hinge on our choice of r_e or random seed"))

    theory: dict[float, list[str]] = {}
    for col, (low, high, _) in bands.items():  # each band is centred on its theoretical order
        theory.setdefault(round(0.5 * (low + high)), []).append(col)
    fig_nc = loglog_plot(ctx.figure_dir / f"{name}_vs_nc.png", nc.n_C.to_numpy(),
                         {c: nc[c].to_numpy() for c in cols}, xlabel="n_C, particles per unit length (-)",
                         ylabel="relative L2 error (-)",
                         title=f"{dimension}-D operator error against n_C, alpha = 0.3, r_e = {R_E_FACTOR}/n_C",
                         reference={c: seed_nc[c].to_numpy() for c in cols}, orders=theory)
    fig_alpha = loglog_plot(ctx.figure_dir / f"{name}_vs_alpha.png", by_alpha.alpha.to_numpy(),
                            {c: by_alpha[c].to_numpy() for c in cols}, xlabel="alpha, lattice perturbation (-)",
                            ylabel="relative L2 error (-)",
                            title=f"{dimension}-D operator error against alpha, n_C = 128",
                            reference={c: seed_alpha[c].to_numpy() for c in cols}, logx=False)

    ratios = np.concatenate([(nc[cols].to_numpy() / seed_nc[cols].to_numpy()).ravel(),
                             (by_alpha[cols].to_numpy() / seed_alpha[cols].to_numpy()).ravel()])
    ratio_low, ratio_high, ratio_median = float(ratios.min()), float(ratios.max()), float(np.median(ratios))
    lap_col = cols[-1]
    alpha0_gap = float(np.max(np.abs(uniform[[c for c in cols if c.startswith("PS")]].to_numpy()
                                     - uniform[[c for c in cols if c.startswith("SD")]].to_numpy())
                              / uniform[[c for c in cols if c.startswith("SD")]].to_numpy()))
    alpha0_note = f" (largest relative difference {alpha0_gap:.1e})"
    seed_alpha0_gap = float(seed_alpha[f"PS{lap_col[2:]}"].iloc[0] / seed_alpha[lap_col].iloc[0])
    order_table = pd.DataFrame([{"fit": "ours, alpha = 0.3", **orders}, {"fit": "seed, alpha = 0.3", **seed_orders},
                                {"fit": "ours, alpha = 0", **uniform_orders}])
    md = [
        f"Set-up: periodic unit {'interval' if dimension == 1 else 'square'}; x_i = ((i-1) + alpha (xi_i - 0.5))/n_C, "
        f"xi ~ U[0,1) from numpy `default_rng({MAIN_SEED})`{' independently per direction' if dimension == 2 else ''}; "
        f"phi = sin(2 pi x){' sin(2 pi y)' if dimension == 2 else ''}; r_e = {R_E_FACTOR}/n_C; "
        "error = relative discrete L2 norm over all particles; minimum-image distances (no boundary).",
        "", "### Error versus n_C (alpha = 0.3), ours beside the seed's", "",
        markdown_table(side_by_side(nc, seed_nc, "n_C", cols)), "",
        "Pairwise orders (ours):", "", markdown_table(pairwise_order_row(nc, "n_C", cols), "{:.2f}"), "",
        f"Least-squares orders over the {FINEST} finest levels (n_C = 32..256):", "",
        markdown_table(order_table, "{:.2f}"), "",
        f"![error vs n_C]({ctx.figure_link(fig_nc)})", "",
        "### Error versus alpha (n_C = 128), ours beside the seed's", "",
        markdown_table(side_by_side(by_alpha, seed_alpha, "alpha", cols)), "",
        f"![error vs alpha]({ctx.figure_link(fig_alpha)})", "",
        f"### Sensitivity to r_e and the random seed (alpha = 0.3, orders over the finest {FINEST} levels "
        "with r_e < 1/2)", "", markdown_table(sens, "{:.3g}"), "",
        "### Checks", "", checks_table(checks), "",
        f"Comparison with the seed: the orders (the behaviour) are reproduced. The magnitudes are not: over "
        f"both tables our errors lie between {ratio_low:.2g} and {ratio_high:.2g} times the seed's (median "
        f"{ratio_median:.2g}). At alpha = 0 our PS and SD rows are identical{alpha0_note}, as they must be on a "
        "periodic symmetric lattice (the odd moments vanish, so the SD system decouples into the PS formulas); "
        f"the seed's alpha = 0 PS and SD {'Laplacian' if dimension == 2 else 'phi_xx'} entries differ "
        f"{seed_alpha0_gap:.0f}-fold, so its set-up is not a periodic lattice - most likely a bounded interval "
        "with one-sided neighbourhoods near the ends, or another test function and norm. The slides state none "
        "of these, which is why only the behaviour is checked.",
    ]
    return StudyResult(name=name, report="operators", title=f"{dimension}-D operator errors (PS vs SD)",
                       markdown="\n".join(md), checks=checks, tables={"vs_nc": nc, "vs_alpha": by_alpha,
                                                                        "sensitivity": sens},
                       parameters={"r_e_factor": R_E_FACTOR, "seed": MAIN_SEED, "seeds": seeds, "alpha": 0.3})


@register("operators_1d", report="operators")
def operators_1d(ctx: StudyContext) -> StudyResult:
    """1-D operator errors versus n_C and alpha, beside the seed's table."""
    return _operator_study(ctx, 1)


@register("operators_2d", report="operators")
def operators_2d(ctx: StudyContext) -> StudyResult:
    """2-D operator errors versus n_C and alpha, beside the seed's table."""
    return _operator_study(ctx, 2)

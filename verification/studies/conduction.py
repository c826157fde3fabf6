"""Pure conduction on a fixed particle cloud (Hwang's slide "Pure conduction").

phi_t = lap(phi) on the periodic unit square, phi(x, y, 0) = sin(2 pi x) sin(2 pi y), exact
phi = exp(-8 pi^2 t) sin(2 pi x) sin(2 pi y). Particles: the perturbed lattice of the operator
studies (seed 1), r_e = 3.1/n_C. Time stepping: forward Euler, phi^{n+1} = phi^n + dt L phi^n
with the assembled PS or SD Laplacian L (the seed's explicit intermediate step), dt = C_D dx^2
with dx = 1/n_C, shortened so that an integer number of steps ends at t = 0.1. Space and time
are refined separately: the spatial error alone comes from the semi-discrete solution
phi(t) = exp(t L) phi0 (``scipy.sparse.linalg.expm_multiply``, exact in time), and the
temporal error of forward Euler is ||phi_FE - exp(t L) phi0||. Error norm: discrete L2 at
t = 0.1 divided by that of phi0 (the exact field decays to 3.7e-4 of phi0 by then, so a norm
relative to it would amplify every error 2700-fold). Errors are geometric means over the
random seeds listed in the report.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd
from scipy.sparse.linalg import expm_multiply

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
    side_by_side,
)

T_END = 0.1
R_E_FACTOR = 3.1
#: A run counts as unstable when its error exceeds the size of the initial field.
UNSTABLE_ERROR = 1.0


def _laplacian(n_cells: int, alpha: float, method: str, seed: int):
    pts = perturbed_lattice(n_cells, alpha, seed, 2)
    ops = build_operators(pts, R_E_FACTOR / n_cells, method=method, box=Box.unit(2, True), gradient=False)
    return pts, ops.laplacian


def _exact(pts: np.ndarray, t: float) -> np.ndarray:
    return np.exp(-8 * np.pi**2 * t) * np.sin(2 * np.pi * pts[:, 0]) * np.sin(2 * np.pi * pts[:, 1])


#: Seed of NumPy's global generator while expm_multiply runs (see :func:`_semi_discrete`).
EXPM_SEED = 20261215


@lru_cache(maxsize=64)
def _semi_discrete(n_cells: int, alpha: float, method: str, seed: int):
    """Positions, Laplacian and the semi-discrete solution exp(0.1 L) phi0 (cached per cloud)."""
    pts, lap = _laplacian(n_cells, alpha, method, seed)
    # expm_multiply estimates norms of matrix powers with random sign vectors drawn from NumPy's
    # global generator, and those estimates pick its Taylor degree and step count, so the result
    # varied in the last digits from run to run; a fixed seed (global state restored) makes it repeat.
    saved = np.random.get_state()  # noqa: NPY002 (scipy draws from the legacy global generator)
    np.random.seed(EXPM_SEED)  # noqa: NPY002
    try:
        semi = expm_multiply(T_END * lap, _exact(pts, 0.0))
    finally:
        np.random.set_state(saved)  # noqa: NPY002
    return pts, lap, semi


def conduction_errors(n_cells: int, alpha: float, diffusion_number: float, method: str,
                      seed: int) -> dict[str, float]:
    """Errors at t = 0.1 relative to ||phi0||: forward Euler (``inf`` on blow-up), semi-discrete, temporal."""
    pts, lap, semi = _semi_discrete(n_cells, alpha, method, seed)
    phi0 = _exact(pts, 0.0)
    scale = np.linalg.norm(phi0)
    steps = int(np.ceil(T_END / (diffusion_number / n_cells**2)))
    dt = T_END / steps
    phi = phi0
    for _ in range(steps):
        phi = phi + dt * (lap @ phi)
        if not np.isfinite(phi).all() or np.abs(phi).max() > 1e6:
            phi = None
            break
    exact = _exact(pts, T_END)
    euler = float("inf") if phi is None else float(np.linalg.norm(phi - exact) / scale)
    temporal = float("inf") if phi is None else float(np.linalg.norm(phi - semi) / scale)
    return {"euler": euler, "spatial": float(np.linalg.norm(semi - exact) / scale), "temporal": temporal}


def spectral_stability_limit(n_cells: int, alpha: float, method: str, seed: int) -> float:
    """Largest C_D with |1 + C_D lambda dx^2| <= 1 for every eigenvalue lambda of L (dense eig)."""
    _, lap = _laplacian(n_cells, alpha, method, seed)
    lam = np.linalg.eigvals(lap.toarray()) / n_cells**2
    lam = lam[np.abs(lam) > 1e-12 * np.abs(lam).max()]
    if np.any(lam.real >= 0):
        return 0.0
    return float(np.min(-2.0 * lam.real / np.abs(lam) ** 2))


def _uniform_limit(r_e_factor: float, n_cells: int = 16) -> float:
    """Forward-Euler C_D limit of the PS Laplacian on a uniform periodic lattice with r_e = r_e_factor dx."""
    pts = perturbed_lattice(n_cells, 0.0, 0, 2)
    lap = build_operators(pts, r_e_factor / n_cells, method="ps", box=Box.unit(2, True), gradient=False).laplacian
    lam = np.linalg.eigvals(lap.toarray()).real / n_cells**2
    return float(2.0 / -lam.min())


def _geometric_mean(values: list[float]) -> float:
    return float(np.exp(np.mean(np.log(values))))


def _row(n: int, alpha: float, cd: float, seeds: tuple[int, ...]) -> dict[str, float]:
    row: dict[str, float] = {}
    for method in ("ps", "sd"):
        runs = [conduction_errors(n, alpha, cd, method, s) for s in seeds]
        tag = method.upper()
        row[tag] = _geometric_mean([r["euler"] for r in runs])
        row[f"{tag} spatial"] = _geometric_mean([r["spatial"] for r in runs])
        row[f"{tag} temporal"] = _geometric_mean([r["temporal"] for r in runs])
    return row


@register("conduction", report="conduction")
def conduction(ctx: StudyContext) -> StudyResult:
    """The seed's three conduction studies, and the largest stable diffusion number."""
    seed_table, _ = read_reference("conduction.csv")
    checks: list[Check] = []
    cd_main = 0.25
    levels = (8, 16, 32, 64, 128) if ctx.full else (8, 16, 32, 64)
    seeds = (1, 2, 3, 4, 5) if ctx.full else (1, 2, 3)

    a = pd.DataFrame([{"n_C": n, **_row(n, 0.3, cd_main, seeds)} for n in ctx.cases(levels, "conduction vs n_C")])
    orders = fitted_orders(a, "n_C", ["PS", "SD", "PS spatial", "SD spatial"], 3)
    seed_orders = fitted_orders(seed_table[seed_table.study == "a"], "n_C", ["PS", "SD"], 3)
    seed_finest = seed_table[seed_table.study == "a"].sort_values("n_C").iloc[-1]
    checks += [
        Check("conduction", "spatial order of SD, alpha = 0.3", orders["SD spatial"], 1.5, 3.0,
              "the SD Laplacian is O(h) pointwise, but that error is random with zero mean and averages out of "
              "a smooth solution; the seed observes 1.5-2.6"),
        Check("conduction", "spatial order of PS, alpha = 0.3", orders["PS spatial"], 0.5, 2.5,
              "PS converges although its Laplacian diverges: the O(1/delta) term is a sum of antisymmetric pair "
              "terms, a discrete divergence whose projection on smooth modes vanishes as h -> 0 (the seed's PS "
              "converges at 0.70-1.0); no operator here exceeds the second order it has at alpha = 0"),
        Check("conduction", "PS/SD spatial error ratio at the finest n_C",
              float(a["PS spatial"].iloc[-1] / a["SD spatial"].iloc[-1]), 10.0, np.inf,
              "SD is consistent and PS is not; the seed's ratio at its finest n_C is "
              f"{seed_finest.PS / seed_finest.SD:.3g}"),
    ]
    alphas = (0.0, 0.1, 0.2, 0.3, 0.4)
    b = pd.DataFrame([{"alpha": al, **_row(32, al, cd_main, seeds)}
                      for al in ctx.cases(alphas, "conduction vs alpha")])
    checks.append(Check("conduction", "PS/SD spatial error ratio, alpha = 0 (n_C = 32)",
                        float(b["PS spatial"].iloc[0] / b["SD spatial"].iloc[0]), 0.999, 1.001,
                        "on a uniform lattice PS and SD give the same Laplacian"))

    cds = (0.05, 0.1, 0.2, 0.25, 0.3, 0.4, 0.5, 0.75, 1.0, 2.0)
    c = pd.DataFrame([{"C_D": cd, **_row(32, 0.3, cd, seeds)} for cd in ctx.cases(cds, "conduction vs C_D")])
    for method in ("PS", "SD"):
        stable = c[np.isfinite(c[f"{method} temporal"]) & (c.C_D <= 0.3)]
        p_time = observed_order(stable.C_D.to_numpy(), stable[f"{method} temporal"].to_numpy())
        checks.append(Check("conduction", f"temporal order of {method} in dt (C_D <= 0.3)", p_time, 0.8, 1.2,
                            "forward Euler is first order in dt"))

    limits = []
    for n, alpha in ctx.cases([(16, 0.0), (16, 0.3), (32, 0.3)], "stability limits"):
        limits.append({"n_C": n, "alpha": alpha, "PS C_D max": spectral_stability_limit(n, alpha, "ps", seeds[0]),
                       "SD C_D max": spectral_stability_limit(n, alpha, "sd", seeds[0])})
    lim = pd.DataFrame(limits)
    wide_support = pd.Series({factor: _uniform_limit(factor) for factor in (2.1, 6.1)})
    for method in ("PS", "SD"):
        bound = float(lim.loc[(lim.n_C == 32) & (lim.alpha == 0.3), f"{method} C_D max"].iloc[0])
        below = conduction_errors(32, 0.3, 0.95 * bound, method.lower(), seeds[0])["euler"]
        checks.append(Check("conduction", f"{method} error at 0.95 x spectral limit ({0.95 * bound:.3f})",
                            below, 0.0, UNSTABLE_ERROR, "forward Euler is stable inside |1 + C_D lambda dx^2| <= 1"))
        above = conduction_errors(32, 0.3, 1.5 * bound, method.lower(), seeds[0])["euler"]
        checks.append(Check("conduction", f"{method} error at 1.5 x spectral limit ({1.5 * bound:.3f})",
                            min(above, 1e300), UNSTABLE_ERROR, np.inf,
                            "beyond the limit the highest mode is amplified every step and the run must blow up"))

    fig_a = loglog_plot(ctx.figure_dir / "conduction_vs_nc.png", a.n_C.to_numpy(),
                        {k: a[k].to_numpy() for k in ("PS", "SD", "PS spatial", "SD spatial")},
                        xlabel="n_C, particles per unit length (-)", ylabel="L2 error at t = 0.1 / ||phi0|| (-)",
                        title=f"Pure conduction: error against n_C, alpha = 0.3, C_D = {cd_main}",
                        reference={k: seed_table[seed_table.study == "a"][k].to_numpy() for k in ("PS", "SD")},
                        orders={2: ["SD spatial"], 1: ["PS spatial"]})

    def seed_rows(study: str, key: str) -> pd.DataFrame:
        return seed_table[seed_table.study == study].rename(columns={"n_C": "n_C"})[[key, "PS", "SD"]]

    def show(frame: pd.DataFrame) -> pd.DataFrame:
        return frame.replace(np.inf, np.nan)

    cols = ["PS", "SD"]
    md = [
        "Problem: phi_t = lap(phi) on the periodic unit square, phi0 = sin(2 pi x) sin(2 pi y), exact "
        "phi = exp(-8 pi^2 t) phi0. Particles fixed on the perturbed lattice x = ((i-1) + alpha(xi - 0.5))/n_C "
        f"(numpy `default_rng(seed)`, seeds {seeds}; errors are geometric means over them), r_e = {R_E_FACTOR}/n_C; "
        "forward Euler with the assembled Laplacian, dt = C_D / n_C^2 rounded down to end exactly at t = 0.1. "
        "Error = discrete L2 norm at t = 0.1 divided by that of phi0. Columns PS and SD are the forward-Euler "
        "errors (the seed's quantity); 'spatial' is the semi-discrete error (exact time integration by "
        f"scipy's expm_multiply, NumPy's global generator seeded {EXPM_SEED} for its norm estimates) and "
        "'temporal' the distance between forward Euler and the semi-discrete solution. "
        "A blank entry is a run that blew up (a non-finite value or |phi| > 1e6 during the run).", "",
        f"**Why C_D = {cd_main} and not the seed's 1.0.** With dt = C_D dx^2 and dx the particle spacing, forward "
        "Euler with these Laplacians is stable only below the limits in the last table (at r_e = 3.1 dx: "
        f"{lim['PS C_D max'].min():.2f}-{lim['SD C_D max'].max():.2f}; "
        "on a uniform lattice "
        f"{wide_support.iloc[0]:.2f} at r_e = 2.1 dx and {wide_support.iloc[-1]:.2f} at 6.1 dx). "
        "The seed's runs at C_D = 1 and 2 are therefore not forward Euler with dt = C_D dx^2 at any usual r_e; "
        "the slides do not say which length or integrator defines their C_D. Studies a and b use C_D = 0.25, "
        "inside every limit; study c crosses it. The slides give neither the initial field nor the norm, "
        "so only the trends are comparable "
        "with the seed's numbers.", "",
        "### (a) versus n_C (alpha = 0.3)", "",
        markdown_table(side_by_side(show(a), seed_rows("a", "n_C"), "n_C", cols).join(
            a[["PS spatial", "SD spatial", "PS temporal", "SD temporal"]])), "",
        markdown_table(pairwise_order_row(a, "n_C", ["PS", "SD", "PS spatial", "SD spatial"]), "{:.2f}"), "",
        "Least-squares orders over the 3 finest levels: "
        + ", ".join(f"{k} {v:.2f}" for k, v in orders.items())
        + f"; the seed's (n_C = 16..64): PS {seed_orders['PS']:.2f}, SD {seed_orders['SD']:.2f}. "
        "Our PS converges faster than the seed's while our SD error is larger: with unstated initial data, "
        "norm and r_e the magnitudes are not comparable, but the qualitative finding holds - SD's error is "
        f"{a['PS spatial'].iloc[-1] / a['SD spatial'].iloc[-1]:.0f} times smaller than PS's at n_C = "
        f"{int(a.n_C.iloc[-1])}, and from alpha = 0.1 to 0.4 (table b) PS's spatial error grows "
        f"{b['PS spatial'].iloc[-1] / b['PS spatial'].iloc[1]:.1f}-fold against SD's "
        f"{b['SD spatial'].iloc[-1] / b['SD spatial'].iloc[1]:.1f}-fold.", "",
        f"![conduction vs n_C]({ctx.figure_link(fig_a)})", "",
        "### (b) versus alpha (n_C = 32)", "",
        markdown_table(side_by_side(show(b), seed_rows("b", "alpha"), "alpha", cols).join(
            b[["PS spatial", "SD spatial"]])), "",
        "### (c) versus the diffusion number C_D (n_C = 32, alpha = 0.3)", "",
        markdown_table(side_by_side(show(c), seed_rows("c", "C_D"), "C_D", cols).join(
            show(c)[["PS temporal", "SD temporal"]])), "",
        "### Largest stable C_D (spectral: max C_D with |1 + C_D lambda dx^2| <= 1 over all eigenvalues, "
        f"seed {seeds[0]})", "",
        markdown_table(lim, "{:.3f}"), "",
        "### Checks", "", checks_table(checks),
    ]
    return StudyResult(name="conduction", report="conduction", title="Pure conduction (PS vs SD)",
                       markdown="\n".join(md), checks=checks,
                       tables={"vs_nc": a, "vs_alpha": b, "vs_cd": c, "stability": lim},
                       parameters={"r_e_factor": R_E_FACTOR, "seeds": seeds, "C_D": cd_main, "t_end": T_END})

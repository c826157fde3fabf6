"""The seed's three-point stencil analysis (Hwang's slide "Three-point stencil").

Particles at x = 0, delta, 1 with Phi(0) = 0, Phi(1) = 1 and Phi(delta) = phi*; the PS and SD
gradient and Laplacian at the middle particle are plotted against delta. Two data sets:
linear data phi* = delta (exact gradient 1, Laplacian 0) and quadratic data phi* = delta^2
(exact gradient 2 delta, Laplacian 2). r_e = 1.5 so both outer particles are neighbours.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from partflow.operators import Box, build_operators
from partflow.plotting import plot_series, save
from partflow.verification.framework import Check, StudyContext, StudyResult, checks_table, markdown_table, register

R_E = 1.5
DELTAS = np.round(np.linspace(0.05, 0.95, 19), 4)


def three_point_operators(delta: float, phi_star: float, method: str) -> tuple[float, float]:
    """(gradient, Laplacian) at the particle x = delta of the cloud {0, delta, 1}."""
    pts = np.array([[0.0], [delta], [1.0]])
    ops = build_operators(pts, R_E, method=method, box=Box((0.0,), (1.0,), (False,)))
    values = np.array([0.0, phi_star, 1.0])
    return float(ops.apply_gradient(values)[1, 0]), float(ops.apply_laplacian(values)[1])


@register("stencil", report="operators")
def stencil(ctx: StudyContext) -> StudyResult:
    """PS and SD on the three-point stencil as functions of delta."""
    rows = []
    for delta in ctx.cases(DELTAS, "three-point stencil"):
        for data, phi_star, grad_exact, lap_exact in (("linear", delta, 1.0, 0.0),
                                                      ("quadratic", delta**2, 2 * delta, 2.0)):
            row = {"delta": delta, "data": data, "grad exact": grad_exact, "lap exact": lap_exact}
            for method in ("ps", "sd"):
                g, lap = three_point_operators(delta, phi_star, method)
                row[f"{method.upper()} grad"] = g
                row[f"{method.upper()} lap"] = lap
            rows.append(row)
    table = pd.DataFrame(rows)

    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    for col, data in enumerate(("linear", "quadratic")):
        part = table[table.data == data]
        for row, (quantity, exact) in enumerate((("grad", "grad exact"), ("lap", "lap exact"))):
            ax = axes[row, col]
            what = "gradient" if quantity == "grad" else "Laplacian"
            plot_series(ax, part.delta.to_numpy(), {"exact": part[exact].to_numpy(),
                                                    "PS": part[f"PS {quantity}"].to_numpy(),
                                                    "SD": part[f"SD {quantity}"].to_numpy()}, log=False)
            ax.set_title(f"{what} at x = 0, {data} data")
            ax.set(xlabel="delta, position of the third particle (-)", ylabel=f"{what} (-)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle(f"Three-point stencil: Phi(0)=0, Phi(1)=1, Phi(delta)=phi*, r_e = {R_E}")
    figure = save(fig, ctx.figure_dir / "stencil_three_point.png")

    lin = table[table.data == "linear"]
    quad = table[table.data == "quadratic"]
    sd_dev = float(np.max(np.abs(np.r_[quad["SD lap"] - quad["lap exact"], quad["SD grad"] - quad["grad exact"],
                                       lin["SD lap"], lin["SD grad"] - 1.0])))
    ps_lin_lap = lin["PS lap"].abs()
    near = ps_lin_lap[lin.delta == DELTAS.min()].iloc[0]
    mid = ps_lin_lap[np.isclose(lin.delta, 0.5)].iloc[0]
    small = lin[lin.delta <= 0.2]
    blowup = -np.polyfit(np.log(small.delta), np.log(small["PS lap"].abs()), 1)[0]
    checks = [
        Check("stencil", "max |SD - exact| over delta, both data sets", sd_dev, 0.0, 1e-9,
              "with two neighbours the 1-D SD system interpolates the parabola through the three points exactly"),
        Check("stencil", "|PS Laplacian| of linear data at delta = 0.5", float(mid), 0.0, 1e-9,
              "a symmetric stencil cancels the phi_x term"),
        Check("stencil", f"|PS Laplacian| of linear data at delta = {DELTAS.min()}", float(near), 1.0, np.inf,
              "the seed's inconsistency: a non-zero Laplacian of a linear function"),
        Check("stencil", "exponent of |PS Laplacian| of linear data as delta -> 0", float(blowup), 0.7, 1.3,
              "the seed's O(1/delta) inconsistency"),
    ]
    md = [
        "Particles at x = 0, delta, 1 (bounded interval, no periodicity), Phi(0) = 0, Phi(1) = 1, "
        f"Phi(delta) = phi*; operators evaluated at the middle particle with r_e = {R_E}.",
        "Linear data phi* = delta has gradient 1 and Laplacian 0; quadratic data phi* = delta^2 has "
        "gradient 2 delta and Laplacian 2.", "",
        f"![three-point stencil]({ctx.figure_link(figure)})", "",
        markdown_table(table[table.delta.isin(DELTAS[::3])], "{:.4g}"), "",
        checks_table(checks),
    ]
    return StudyResult(name="stencil", report="operators", title="Three-point stencil", markdown="\n".join(md),
                       checks=checks, tables={"stencil": table}, parameters={"r_e": R_E})

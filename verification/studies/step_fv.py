"""Backward-facing step, study ``step_fv``: the finite-volume reference (Hwang's slides "Backward facing
step flow", the "Hwang (numerical)" curve) on three meshes of one geometry, its grid convergence
(Richardson extrapolation and GCI of Celik et al. 2008), measured mass balances and the outlet-length test.

Full size: n_h = 17, 34, 51 (S/h = 16/17 on all three), Re 100 and 389. Quick size: n_h = 9, 18, 27
with S/h = 8/9 on all three (the cheapest three meshes of one geometry: each run takes seconds), Re 100.
"""

from __future__ import annotations

import pandas as pd

from partflow.mppm.step import ARMALY_STEP_RATIO
from partflow.verification.framework import (
    QUICK_NOTE,
    Check,
    StudyContext,
    StudyResult,
    markdown_table,
    observation,
    register,
    target_kind,
)
from partflow.verification.studies.step_common import (
    BAND,
    DOWNSTREAM,
    FV_FULL_END,
    FV_FULL_MESHES,
    FV_QUICK_MESHES,
    MESH_CHANGE,
    SETUP_FV,
    SETUP_GEOMETRY,
    START_TIME,
    STEADY_END,
    armaly_at,
    armaly_header,
    armaly_kind,
    fv_run,
    plot_streamlines,
    relative_change,
    run_root,
)
from partflow.verification.studies.step_measures import (
    divergence_check,
    fv_convergence,
    fv_mass_balance_check,
    order_check,
)

OUTLET_CHANGE = 0.01
ARMALY_WHY = ("Armaly's header states no measurement uncertainty (the points are a third-party digitisation of a "
              "figure that 'will differ by a few per cent'), so the band is issue 4's {band:.0%} target widened by "
              "this mesh's GCI_fine ({gci:.2%}), the FV discretisation uncertainty")


def _gci_row(re: float, convergence) -> dict[str, object]:
    gci = convergence.gci
    row: dict[str, object] = {"Re": re, **{f"x1/S n_h {n}": x for n, x in zip(convergence.meshes, convergence.x1,
                                                                                strict=True)}}
    if gci is None:
        return {**row, "note": convergence.note}
    return {**row, "observed order": gci.order, "x1/S extrapolated": gci.extrapolated, "GCI_fine": gci.gci_fine,
            "GCI_coarse": gci.gci_coarse, "r21": gci.refinement_ratio_21, "r32": gci.refinement_ratio_32,
            "oscillatory": gci.oscillatory, "Armaly": armaly_at(re),
            "extrapolated rel. diff.": relative_change(gci.extrapolated, armaly_at(re))}


@register("step_fv", report="step")
def study_fv(ctx: StudyContext) -> StudyResult:
    """FV reference: three meshes, GCI of x1/S, x1/S against Armaly, measured mass balances, outlet length."""
    meshes = FV_FULL_MESHES if ctx.full else FV_QUICK_MESHES
    reynolds = (100, 389) if ctx.full else (100,)
    root = run_root(ctx)
    rows, gci_rows, checks = [], [], []
    for re in ctx.cases(reynolds, "step FV"):
        end = FV_FULL_END[re] if ctx.full else STEADY_END
        convergence = fv_convergence(root, meshes, re, end)
        for n, cells in zip(meshes, convergence.step_cells, strict=True):
            at_100 = fv_run(root, n, re, step_cells=cells)
            result = fv_run(root, n, re, t_end=end, step_cells=cells)
            label = f"Re {re} n_h {n}"
            checks.append(divergence_check("step_fv", label, result.mesh, result.u_face, result.v_face))
            balance, imbalance = fv_mass_balance_check("step_fv", label, result)
            checks.append(balance)
            sep = result.separation
            rows.append({"Re": re, "n_h": n, "n_s": cells, "S/h": result.geometry.step_height,
                         "cells": int(result.mesh.fluid.sum()), f"x1/S at t = {START_TIME:g}": at_100.separation.x1,
                         "x1/S": sep.x1, "Armaly x1/S": armaly_at(re), "rel. diff.": relative_change(sep.x1,
                                                                                                   armaly_at(re)),
                         "x4/S": sep.x4, "x5/S": sep.x5, "t reached": result.time, "steady": result.steady,
                         "residual": result.residual, "mass imbalance": imbalance})
        gci_rows.append(_gci_row(re, convergence))
        checks.append(order_check("step_fv", f"Re {re}", convergence))
        finest, coarse = meshes[-1], meshes[-2]
        x1 = dict(zip(meshes, convergence.x1, strict=True))
        geometry_note = "" if ctx.full else (f"; the quick meshes keep S/h = {convergence.step_cells[0]}/{meshes[0]}, "
                                             f"not Armaly's {ARMALY_STEP_RATIO:g}")
        kind, note = armaly_kind(ctx.full, "" if rows[-1]["steady"] else (
            f"the FV run on n_h = {finest} ends at t = {end:g} before its steady state"))
        checks.append(Check("step_fv", f"Re {re}: |x1/S - Armaly| / Armaly on n_h = {finest}",
                            abs(relative_change(x1[finest], armaly_at(re))), 0.0, BAND + convergence.band,
                            ARMALY_WHY.format(band=BAND, gci=convergence.band) + geometry_note + note, kind=kind))
        checks.append(observation("step_fv", f"Re {re}: |x1/S extrapolated - Armaly| / Armaly",
                                  abs(relative_change(convergence.extrapolated, armaly_at(re))),
                                  "Armaly's figure carries no stated uncertainty to check the limit against; the "
                                  "finest mesh's value is checked above with the GCI band"))
        checks.append(Check("step_fv", f"Re {re}: x1/S change n_h {coarse} -> {finest}",
                            abs(relative_change(x1[finest], x1[coarse])), 0.0, MESH_CHANGE,
                            f"issue 4 target: below {MESH_CHANGE:.0%} between the two finest meshes"
                            + QUICK_NOTE * (not ctx.full), kind=target_kind(ctx.full)))
    outlet_n, outlet_re = (17, 389) if ctx.full else (9, 100)
    short, long = fv_run(root, outlet_n, outlet_re), fv_run(root, outlet_n, outlet_re, downstream=1.5 * DOWNSTREAM)
    outlet_change = abs(relative_change(long.separation.x1, short.separation.x1))
    checks.append(Check("step_fv", f"outlet length {DOWNSTREAM:g} h -> {1.5 * DOWNSTREAM:g} h: x1/S change "
                        f"(Re {outlet_re}, n_h {outlet_n})", outlet_change, 0.0, OUTLET_CHANGE,
                        f"the outlet must not move the reattachment point (issue 4): a change below {OUTLET_CHANGE:.0%}"
                        f", a third of the {MESH_CHANGE:.0%} mesh-change target, shows the outlet is far enough"))
    fields = fv_run(root, meshes[-1], reynolds[-1], step_cells=convergence.step_cells[-1])
    path = plot_streamlines(ctx, fields.mesh, fields.u_face, fields.v_face,
                            f"FV, Re = {reynolds[-1]}, n_h = {meshes[-1]}, t = {fields.time:.4g}",
                            f"step_fv_streamlines_re{reynolds[-1]}_n{meshes[-1]}")
    markdown = (f"Geometry and flow: {SETUP_GEOMETRY}; here the three meshes n_h = {', '.join(map(str, meshes))} all "
                f"have S/h = {convergence.step_cells[0]}/{meshes[0]} (n_s = "
                f"{', '.join(map(str, convergence.step_cells))}), so that they discretise one geometry. "
                f"FV: {SETUP_FV}; "
                f"a run that is not steady at t = {START_TIME:g} (the seed's end time) is continued to t = "
                f"{STEADY_END:g}: the column x1/S is the steady value (or the value at t = {STEADY_END:g})"
                + ("; at full size the Re 389 runs end at t = 100 (FV_FULL_END: n_h 51 to its steady state does not "
                   "fit the full verify's 2 h), so their GCI is that of the flow at t = 100, and their comparison "
                   "with Armaly is shown, not judged" if ctx.full else "") + ". "
                "'mass imbalance': |outflow - inflow| / inflow of the final field, measured (FV's pressure outlet "
                "rescales nothing).\n\n"
                f"{markdown_table(pd.DataFrame(rows), '{:.4g}')}\n\n"
                "Grid convergence of x1/S (Celik et al. 2008, J. Fluids Eng. 130:078001: apparent order by fixed-point "
                "iteration, Richardson extrapolation, GCI with safety factor 1.25; h = 1/n_h):\n\n"
                f"{markdown_table(pd.DataFrame(gci_rows), '{:.4g}')}\n\n"
                f"Outlet-length test (Re {outlet_re}, n_h {outlet_n}): x1/S = {short.separation.x1:.4f} with L_d = "
                f"{DOWNSTREAM:g} h and {long.separation.x1:.4f} with L_d = {1.5 * DOWNSTREAM:g} h "
                f"(change {100 * outlet_change:.2f} %).\n\n![streamlines]({ctx.figure_link(path)})\n\n"
                f"Reference data:\n\n{armaly_header()}\n")
    return StudyResult(name="step_fv", report="step", title="Backward-facing step: finite-volume reference",
                       markdown=markdown, checks=checks,
                       tables={"fv": pd.DataFrame(rows), "gci": pd.DataFrame(gci_rows)},
                       parameters={"meshes": meshes, "reynolds": reynolds, "downstream": DOWNSTREAM})

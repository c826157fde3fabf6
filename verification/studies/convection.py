"""Pure convection in 2-D (Hwang's slides "Pure convection"; issue 20 item 1): a scalar carried by particles
along the paths of a prescribed divergence-free field, against exact solutions, beside a second-order
upwind finite-volume advection on the same mesh.

Cases: Smith-Hutton without diffusion (``u = 2y(1 - x^2)``, ``v = -2x(1 - y^2)`` on ``[-1, 1] x [0, 1]``,
inlet ``phi = 1 + tanh(10 (2x + 1))``, exact outlet ``1 + tanh(10 (1 - 2x))``) and Zalesak's slotted disk in
solid-body rotation (period 1 about (0.5, 0.5); one turn returns the initial field). Exact references in
closed form (:mod:`partflow.exact.convection`): the path from the inlet point ``x_0`` leaves at ``-x_0``
after the time ``K(x_0^2)`` (complete elliptic integral of the first kind: on the streamline
``dt = dx / (2 sqrt((1 - x^2)(x_0^2 - x^2)))``, and ``x = |x_0| sin(theta)`` gives ``K``); a turn maps every
point to itself.

Orders (least-squares over the three finest steps, :func:`partflow.convergence.observed_order`): the
position after one turn and the exit time converge at the integrator's order ``p``. The exit *point* is a
cross-stream error, the change of ``psi`` along the computed path; the field is reversible
(``R(x, y) = (-x, y)`` maps ``u`` to ``-u``) and each path from ``x_0`` to ``-x_0`` is its own mirror image,
so the leading local-error term (elementary differentials with ``p + 1`` factors of ``u``, odd under ``R``
when ``p + 1`` is odd) integrates to zero along the path for even ``p``: the exit point converges at order
``p`` for Euler and ``p + 1`` for Heun (3) and RK4 (5). (The first runs showed 3 and 5; this derivation
explains them and sets the bands.)
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy.special import ellipk  # noqa: E402

from partflow.convergence import observed_order  # noqa: E402
from partflow.exact.convection import (  # noqa: E402
    BUMP_CENTRE,
    BUMP_RADIUS,
    SMITH_HUTTON_ALPHA,
    slotted_disk,
    smooth_bump,
)
from partflow.transport import INTEGRATORS  # noqa: E402
from partflow.verification.framework import (  # noqa: E402
    Check,
    StudyContext,
    StudyResult,
    checks_table,
    markdown_table,
    register,
)
from partflow.verification.studies.convection_plots import disk_figure, outlet_figure, slope_plot  # noqa: E402
from partflow.verification.studies.convection_runs import (  # noqa: E402
    COURANT,
    DISK_SAMPLES_ACROSS,
    SMITH_HUTTON_T,
    disk_particles,
    path_sweep,
    rotation_fv,
    rotation_same_mesh,
    rotation_turn,
    smith_hutton_inlet_points,
    smith_hutton_paths,
    smith_hutton_same_mesh,
)

STUDY = "convection"
#: Relative allowance of a three-level least-squares order, as in every order band of the project.
ORDER_ALLOWANCE = 0.2
#: "Clearly larger": the FV error at least ten times the particles' on the same mesh and step.
RATIO_BAND = (0.0, 0.1)
RATIO_WHY = ("the particles carry the value exactly, so their only error is the path error of the integrator at "
             "the FV's dt (Heun: O(dt^2) in time, with dt ~ h), while MUSCL adds its O(h^2) convection-term "
             "(reconstruction and limiter) error, which no time step removes; 'clearly larger' is taken as one "
             "order of magnitude")
BOOKKEEPING_WHY = ("bookkeeping, not accuracy: a particle's value is never changed, so after any removal of exits "
                   "each value must still equal the initial or inlet value at the particle's own recorded start "
                   "point (a mix-up of particles gives O(1)); the study's runs seed their particles once, so "
                   "joining inlet rows is covered by the unit tests only")
#: Particles per cell side of the same-mesh rotation runs and per inlet face of the Smith-Hutton runs.
PER_SIDE = 2
COMPARISON_INTEGRATOR = "heun"
#: The inlet values that count as varying: more than this from the limits 0 and 2 (sets the FV run time's reason).
VARIES = 1e-3


def _steps(full: bool) -> tuple[dict[str, tuple[float, ...]], dict[str, tuple[float, ...]]]:
    """Steps per turn (rotation) and dt (Smith-Hutton) of each integrator; full size adds a finer level."""
    rotation = {"euler": (400, 800, 1600, 3200), "heun": (50, 100, 200, 400), "rk4": (25, 50, 100, 200)}
    smith = {"euler": (0.02, 0.01, 0.005, 0.0025), "heun": (0.04, 0.02, 0.01, 0.005), "rk4": (0.08, 0.04, 0.02, 0.01)}
    if full:
        rotation = {k: (*v, 2 * v[-1]) for k, v in rotation.items()}
        smith = {k: (*v, v[-1] / 2) for k, v in smith.items()}
    return rotation, smith


def _order(frame: pd.DataFrame, name: str, column: str) -> float:
    rows = frame[frame.integrator == name]
    return observed_order(rows.dt.to_numpy(dtype=float), rows[column].to_numpy(dtype=float), finest=3)


def _order_check(label: str, order: float, expected: int, why: str) -> Check:
    """``expected`` within the project's 20 % allowance, narrowed to half an order where that would reach a
    neighbouring order (from order 3 on), so that the band always excludes both neighbours."""
    half_width = min(ORDER_ALLOWANCE * expected, 0.5)
    return Check(STUDY, label, order, expected - half_width, expected + half_width,
                 f"{why}; {ORDER_ALLOWANCE:.0%} allowance for a three-level fit (at most half an order), excluding "
                 "the neighbouring orders")


@register(STUDY, report="axisymmetric")
def convection(ctx: StudyContext) -> StudyResult:
    """Particle paths at the integrators' orders, exact carried values, and MUSCL's convection-term error."""
    checks: list[Check] = []
    rotation_steps, smith_steps = _steps(ctx.full)
    orbit_x, orbit_y = disk_particles(32, 2)
    on_disk = slotted_disk(orbit_x, orbit_y) > 0.0
    orbit_x, orbit_y = orbit_x[on_disk], orbit_y[on_disk]
    turns = path_sweep(lambda name, n: rotation_turn(name, int(n), orbit_x, orbit_y), rotation_steps,
                       ("position error", "quarter-turn error", "exits"))
    turns.insert(1, "steps per turn", turns["dt"].astype(int))
    turns["dt"] = 1.0 / turns["dt"]
    inlet_count = 128 if ctx.full else 64
    inlet = smith_hutton_inlet_points(inlet_count)
    smith = path_sweep(lambda name, dt: smith_hutton_paths(name, dt, inlet), smith_steps,
                       ("exit error", "time error", "not at the outlet"))
    for name, method in INTEGRATORS.items():
        p = method.order
        checks.append(_order_check(f"rotation: order of the position error after one turn, {name}",
                                   _order(turns, name, "position error"), p,
                                   f"{name} is of order {p}: the phase error of a turn is O(dt^{p})"))
        checks.append(_order_check(f"rotation: order of the position error after a quarter turn against the exact "
                                   f"rotation, {name}", _order(turns, name, "quarter-turn error"), p,
                                   f"{name} is of order {p}; a quarter turn, unlike a whole one, tells a field that "
                                   "turns at the wrong rate or the wrong way (its error would not converge)"))
        checks.append(_order_check(f"Smith-Hutton: order of the exit-time error, {name}",
                                   _order(smith, name, "time error"), p,
                                   f"{name} is of order {p}: the along-path error (exit time against K(x0^2))"))
        cross = p if p % 2 else p + 1
        checks.append(_order_check(f"Smith-Hutton: order of the exit-point error, {name}",
                                   _order(smith, name, "exit error"), cross,
                                   f"cross-stream error of an order-{p} method on a reversible field with mirror-"
                                   f"symmetric paths: order p for odd p, p + 1 for even p (module docstring)"))
    checks.append(Check(STUDY, "Smith-Hutton: particles that left elsewhere than the outlet or stayed (path sweep)",
                        float(smith["not at the outlet"].max()), 0.0, 0.0,
                        "every path from the inlet ends at the outlet within t = 10 (K(x0^2) < 10); a path "
                        "crossing a wall would be a particle lost through a no-flux boundary"))
    rotation_meshes = (32, 64, 128, 256) if ctx.full else (32, 64, 128)
    smith_meshes = (16, 32, 64, 128, 256) if ctx.full else (32, 64, 128)
    rot_runs = [rotation_same_mesh(n, PER_SIDE, COMPARISON_INTEGRATOR)
                for n in ctx.cases(rotation_meshes, "slotted disk, FV and particles")]
    bump_runs = [rotation_same_mesh(n, PER_SIDE, COMPARISON_INTEGRATOR, smooth_bump)
                 for n in ctx.cases(rotation_meshes, "smooth bump, FV and particles")]
    fromm = [rotation_fv(n, smooth_bump, "none")[2] for n in ctx.cases(rotation_meshes, "smooth bump, Fromm")]
    sh_runs = [smith_hutton_same_mesh(n, PER_SIDE, COMPARISON_INTEGRATOR)
               for n in ctx.cases(smith_meshes, "Smith-Hutton, FV and particles")]
    rot = pd.DataFrame([r.row for r in rot_runs])
    bump = pd.DataFrame([r.row for r in bump_runs])
    bump.insert(4, "Fromm L1", fromm)
    sh = pd.DataFrame([r.row for r in sh_runs])
    bookkeeping = max(frame.bookkeeping.max() for frame in (turns, smith, rot, bump, sh))
    checks.append(Check(STUDY, "bookkeeping: max |phi_p(t) - phi_0(start of p)| over every run", bookkeeping,
                        0.0, 0.0, BOOKKEEPING_WHY))

    def mesh_order(frame: pd.DataFrame, column: str) -> float:
        return observed_order(1.0 / frame.N.to_numpy(dtype=float), frame[column].to_numpy(dtype=float), finest=3)

    checks.append(_order_check("smooth bump: Fromm (MUSCL unlimited) order of the L1 error after one turn",
                               mesh_order(bump, "Fromm L1"), 2, "the scheme without its limiter is linear and "
                               "second order in space and in time (SSP-RK2, dt ~ h at a fixed Courant number)"))
    checks.append(Check(STUDY, "Smith-Hutton: MUSCL (van Leer) order of the outlet L1 error in h",
                        mesh_order(sh, "FV outlet L1"), (1 - ORDER_ALLOWANCE) * 2, np.inf,
                        "at least the formal order 2, less the 20 % allowance (the profile is monotone, so the "
                        "limiter clips no extremum); no upper bound: the outlet error is the outflow face's "
                        "reconstruction, O(h^2), plus the error carried along the paths, whose O(h^2) part cancels "
                        "under the mirror R(x, y) = (-x, y), so the fit over these meshes lies between 2 and 3 "
                        "before the face term takes over"))
    checks.append(Check(STUDY, "smooth bump: MUSCL (van Leer) order of the L1 error after one turn",
                        mesh_order(bump, "FV L1"), -np.inf, np.inf, "second order away from the extremum, where the "
                        "limiter clips the slope each step (TVD schemes are first order there in the max norm), so "
                        "theory gives no sharper L1 band than [1, 2]", kind="observation"))
    checks.append(Check(STUDY, "slotted disk: MUSCL (van Leer) order of the field L1 error in h",
                        mesh_order(rot, "FV L1"), -np.inf, np.inf,
                        "a discontinuous field: no band from theory (a second-order scheme gives about 2/3 for a "
                        "linear jump in 1-D, less where the slot's corners are clipped)", kind="observation"))
    finest_sh, finest_rot, finest_bump = sh.iloc[-1], rot.iloc[-1], bump.iloc[-1]
    checks += [
        Check(STUDY, f"Smith-Hutton: particle / MUSCL outlet L1, {2 * int(finest_sh.N)}x{int(finest_sh.N)}, same dt",
              float(finest_sh["particle outlet L1"] / finest_sh["FV outlet L1"]), *RATIO_BAND, RATIO_WHY),
        Check(STUDY, f"smooth bump: particle / MUSCL field L1 after one turn, {int(finest_bump.N)}^2, same dt",
              float(finest_bump["particle L1"] / finest_bump["FV L1"]), *RATIO_BAND, RATIO_WHY),
        Check(STUDY, f"slotted disk: particle / MUSCL field L1 after one turn, {int(finest_rot.N)}^2, same dt",
              float(finest_rot["particle L1"] / finest_rot["FV L1"]), -np.inf, np.inf,
              "printed, not judged: the particles' path errors never carry one across the disk's edge, so their "
              "error is 0 at every mesh and the ratio cannot fail", kind="observation"),
    ]
    steady = float(sh["FV outlet L1 change, last 20 % of t"].max())
    checks.append(Check(STUDY, "Smith-Hutton: MUSCL outlet L1 relative change over the last 20 % of the run",
                        steady, -np.inf, np.inf, "shows the FV run has reached its steady state (it starts from "
                        "the exact field); printed, not judged", kind="observation"))

    # the outermost inlet point whose value 1 + tanh(10 (2 x0 + 1)) is more than VARIES from 0
    far = 0.5 * (1.0 + np.arctanh(1.0 - VARIES) / SMITH_HUTTON_ALPHA)
    figs = ctx.figure_dir
    fig_paths = slope_plot(figs / "convection_path_orders.png", {
        **{f"one turn, {n}": (turns[turns.integrator == n].dt.to_numpy(), turns[turns.integrator == n]
                              ["position error"].to_numpy(), m.order) for n, m in INTEGRATORS.items()},
        **{f"SH exit time, {n}": (smith[smith.integrator == n].dt.to_numpy(), smith[smith.integrator == n]
                                  ["time error"].to_numpy(), m.order) for n, m in INTEGRATORS.items()},
    }, xlabel="time step dt", ylabel="max path error", title="Particle path errors (rotation: position; "
       "Smith-Hutton: exit time)")
    fig_exit = slope_plot(figs / "convection_exit_point.png", {
        n: (smith[smith.integrator == n].dt.to_numpy(), smith[smith.integrator == n]["exit error"].to_numpy(),
            m.order if m.order % 2 else m.order + 1) for n, m in INTEGRATORS.items()},
        xlabel="time step dt", ylabel="max |x_exit + x_0|", title="Smith-Hutton exit-point error")
    fig_mesh = slope_plot(figs / "convection_same_mesh.png", {
        "MUSCL, SH outlet L1": (1.0 / sh.N.to_numpy(), sh["FV outlet L1"].to_numpy(), 2),
        "particles, SH outlet L1": (1.0 / sh.N.to_numpy(), sh["particle outlet L1"].to_numpy(), 3),
        "MUSCL, bump L1": (1.0 / bump.N.to_numpy(), bump["FV L1"].to_numpy(), 2),
        "particles, bump L1": (1.0 / bump.N.to_numpy(), bump["particle L1"].to_numpy(), 2),
        "MUSCL, disk L1": (1.0 / rot.N.to_numpy(), rot["FV L1"].to_numpy(), 2 / 3),
    }, xlabel="mesh size h", ylabel="L1 error", title="Same mesh and dt: MUSCL against particles (Heun)")
    fig_disk = disk_figure(figs / "convection_slotted_disk.png", rot_runs[-1], int(finest_rot.N), COMPARISON_INTEGRATOR)
    fig_outlet = outlet_figure(figs / "convection_outlet.png", sh_runs[0].outlet, int(sh.N.iloc[0]))

    md = [
        "**Set-up.** Fields: solid-body rotation u = -2 pi (y - 0.5), v = 2 pi (x - 0.5) on the unit square "
        "(period 1) carrying Zalesak's slotted disk (radius 0.15 at (0.5, 0.75), slot width 0.05, length 0.25); "
        "Smith-Hutton u = 2y(1 - x^2), v = -2x(1 - y^2) on [-1, 1] x [0, 1], inlet y = 0, -1 <= x <= 0 with "
        "phi = 1 + tanh(10 (2x + 1)), outlet y = 0, 0 <= x <= 1, no diffusion. Particles carry their value "
        "unchanged along paths integrated by explicit Euler, Heun (RK2) or RK4 with a fixed dt; a step that "
        "leaves the box is cut by bisection so the particle stops on the boundary and leaves (its exit point and "
        "time kept). Exact references in closed form (module docstring): one turn maps every point to itself; "
        "the path from (x0, 0) leaves at (-x0, 0) after K(x0^2).", "",
        f"*Path orders.* Rotation: the {orbit_x.size} sub-cell centres (2 per side of a 32^2 mesh) that lie on "
        "the disk; error = max distance from the start after one turn; steps per turn in the table (dt = "
        f"1/steps). Smith-Hutton: {inlet_count} particles at the midpoints of equal parts of the inlet, traced "
        "until all left; errors = max |x_exit + x0| and max |t_exit - K(x0^2)|. Orders are least-squares slopes "
        f"over the three finest dt.", "",
        f"*Same mesh.* MUSCL (van Leer limiter, SSP-RK2, Courant number max(|u|/dx + |v|/dy) dt = {COURANT}) on "
        "N x N cells (rotation; inflow value 0 on the boundary) or 2N x N cells (Smith-Hutton; inflow faces take "
        "the inlet value, outflow faces the upwind reconstruction, the walls carry no flux). The rotation carries "
        f"the slotted disk and a smooth bump (1 - r^2/{BUMP_RADIUS}^2)^4 about {BUMP_CENTRE}; on the bump the same "
        "scheme also runs without its limiter (Fromm's central slope) to show the formal order 2. The particles use "
        f"{COMPARISON_INTEGRATOR} with the FV's dt. Rotation: MUSCL starts from the exact cell averages "
        f"({DISK_SAMPLES_ACROSS} midpoint samples across the square) and is compared with them after one turn "
        f"(L1 = sum h^2 |error|); the particles start at {PER_SIDE}x{PER_SIDE} sub-cell centres per cell inside "
        "r < 0.5 (every rotating path stays there and the field outside is 0 at all times), with L1 = sum of "
        f"(cell area / {PER_SIDE ** 2}) |phi_p - phi_exact(x_p)|. Smith-Hutton: MUSCL starts from the exact "
        "steady field (cell averages, 8x8 samples) and runs to t = "
        f"{SMITH_HUTTON_T} (past the transit time K({far:.3f}^2) = {ellipk(far**2):.3f} of every path whose inlet "
        f"value differs from 0 and 2 by more than {VARIES}); outlet L1 = sum over outlet faces of "
        f"h |phi_face - phi_exact(x_face)|. The particles: {PER_SIDE} per inlet face, L1 = sum (1 / ({PER_SIDE} N)) "
        "|phi_p - phi_exact(x_exit)|.", "",
        "### Particle paths: one turn of the rotation", "",
        markdown_table(turns.drop(columns=["bookkeeping"])), "",
        "### Particle paths: Smith-Hutton from the inlet to the outlet", "",
        markdown_table(smith.drop(columns=["bookkeeping"])), "",
        f"![path orders]({ctx.figure_link(fig_paths)})", "",
        f"![exit point]({ctx.figure_link(fig_exit)})", "",
        "### Same mesh: slotted disk after one turn", "", markdown_table(rot.drop(columns=["bookkeeping"])), "",
        f"![slotted disk]({ctx.figure_link(fig_disk)})", "",
        f"### Same mesh: smooth bump (1 - r^2/{BUMP_RADIUS}^2)^4 about {BUMP_CENTRE} after one turn", "",
        markdown_table(bump.drop(columns=["bookkeeping"])), "",
        "### Same mesh: Smith-Hutton outlet", "", markdown_table(sh.drop(columns=["bookkeeping"])), "",
        f"![same mesh]({ctx.figure_link(fig_mesh)})", "",
        f"![outlet]({ctx.figure_link(fig_outlet)})", "",
        "### Checks", "", checks_table(checks),
    ]
    return StudyResult(name=STUDY, report="axisymmetric", title="Pure convection (2-D): particles and MUSCL",
                       markdown="\n".join(md), checks=checks,
                       tables={"rotation_paths": turns, "smith_hutton_paths": smith, "rotation_mesh": rot,
                               "bump_mesh": bump, "smith_hutton_mesh": sh},
                       parameters={"courant": COURANT, "per_side": PER_SIDE, "integrator": COMPARISON_INTEGRATOR,
                                   "smith_hutton_t": SMITH_HUTTON_T, "inlet_particles": inlet_count})

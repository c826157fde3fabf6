"""The mutation test's catalogue (:mod:`partflow.verification.mutants`): plausible solver defects, each one exact
snippet of the current source and its replacement, with the studies that should catch it first."""

from __future__ import annotations

from dataclasses import dataclass

OPS = "src/partflow/operators/impl/operator_kernels.py"
CELLS = "src/partflow/operators/impl/neighbour_kernels.py"
SOLVER = "src/partflow/mppm/solver.py"
SYSTEMS = "src/partflow/systems/characteristic.py"
FV1D = "src/partflow/fv/hyperbolic1d.py"
CAVITY = ("cavity_mppm",)
CAVITY_STEP = ("cavity_mppm", "step_mppm")


@dataclass(frozen=True)
class Mutant:
    """A defect: replace ``snippet`` (which must occur exactly once in ``path``, relative to the tree
    root) by ``replacement``. ``first``: the studies that should catch it first (``--first``)."""

    name: str
    path: str
    snippet: str
    replacement: str
    description: str
    first: tuple[str, ...] = ()


CATALOGUE: tuple[Mutant, ...] = (
    Mutant("sd_laplacian_sign", OPS, "_emit_sd_row(laplacian, base, count, coef, tests, inv_r_e * inv_r_e)",
           "_emit_sd_row(laplacian, base, count, coef, tests, -inv_r_e * inv_r_e)",
           "SD Laplacian rows with the wrong sign (anti-diffusion)", ("operators_2d", "conduction")),
    Mutant("ps_weight_exponent", OPS, "w = inv_rho - 1.0", "w = inv_rho * inv_rho - 1.0",
           "PS kernel weight w = (r_e/r)^2 - 1 instead of the seed's r_e/r - 1", ("operators_2d", "conduction")),
    Mutant("sd_laplacian_drops_yy", OPS,
           "_sd_coefficients(inverse, d, 2 if d == 2 else 1, 4 if d == 2 else -1, coef)",
           "_sd_coefficients(inverse, d, 2 if d == 2 else 1, -1, coef)",
           "2-D SD Laplacian row takes phi_xx only (the phi_yy component of q dropped)", ("operators_2d",)),
    Mutant("cell_list_columns", CELLS, "for a in range(-kx, kx + 1):", "for a in range(-kx, kx):",
           "off-by-one in the cell-list scan: the last column of cells to the right is never scanned",
           ("operators_2d", "stencil")),
    Mutant("cell_list_rows", CELLS, "ranges[count, 1] = start[base + hi + 1]", "ranges[count, 1] = start[base + hi]",
           "off-by-one in the bounded cell-list scan: each column's run of rows stops one row short",
           ("stencil", "cavity_mppm")),
    Mutant("ps_where_sd", SOLVER, "method=self.settings.diffusion,", 'method="ps",',
           "MPPM assembles the PS Laplacian whatever diffusion operator is asked for", CAVITY_STEP),
    Mutant("wall_term_dropped", SOLVER, "values = np.concatenate([velocities, self.problem.walls.velocities])",
           "values = np.concatenate([velocities, 0.0 * self.problem.walls.velocities])",
           "MPPM diffusion without the wall term L_fw u_w (wall and lid velocities lost)", CAVITY),
    Mutant("viscous_term_dropped", SOLVER, "a = dt * self.problem.viscosity", "a = 0.0 * dt * self.problem.viscosity",
           "MPPM intermediate step without the viscous term nu lap(u)", CAVITY),
    Mutant("face_interpolation_shifted", "src/partflow/mppm/interpolation.py",
           "kernel(points[part], sorted_values[:, k:k + 1], radius, cells, normal[part])",
           "kernel(points[part] + 0.5 * mesh.dx, sorted_values[:, k:k + 1], radius, cells, normal[part])",
           "face velocities interpolated half a cell off the face centres (shifted by dx/2 in x and y)",
           (*CAVITY, "cavity_seed_observation")),
    Mutant("pressure_gradient_shifted", "src/partflow/mppm/impl/kernels.py",
           "sx = (points[m, 0] - lower[0]) / dx + 0.5", "sx = (points[m, 0] - lower[0]) / dx",
           "bilinear pressure gradient sampled half a cell off in x (ghost-layer offset forgotten)",
           (*CAVITY, "mppm_step")),
    Mutant("position_correction_dropped", SOLVER, "positions = r_star - dt * dt / settings.rho * gradient",
           "positions = r_star", "MPPM final step without the position correction -dt^2 grad(p)/rho",
           (*CAVITY_STEP, "mppm_step")),
    Mutant("isothermal_sound_speed", SYSTEMS, "return np.array([v - 1.0, v + 1.0])",
           "return np.array([v - math.sqrt(1.4), v + math.sqrt(1.4)])",
           "isothermal CPM characteristic speeds v -+ sqrt(1.4) (an adiabatic sound speed) instead of v -+ 1",
           ("cpm_shocktubes",)),
    Mutant("friction_dropped", SYSTEMS, "return (own - other) * math.exp(-0.5 * self.friction * dt) + other",
           "return own", "water hammer CPM: friction update e^(-lambda dt/2) along the paths dropped",
           ("cpm_reservoirs",)),
    Mutant("rankine_hugoniot_speed", SYSTEMS, "return sigma * (ul - ur) - (system.flux(ul) - system.flux(ur))",
           "return sigma * (ul - ur) - 0.5 * (system.flux(ul) - system.flux(ur))",
           "system shock particles solve sigma [U] = [F]/2: half the Rankine-Hugoniot speed",
           ("cpm_shocktubes", "cpm_interactions")),
    Mutant("burgers_shock_speed", "src/partflow/cpm/impl/scalar_kernels.py",
           "return a if law == 0 else 0.5 * (ul + ur)", "return a if law == 0 else ul + ur",
           "Burgers shock particles move with sigma = u_L + u_R (the flux's 1/2 dropped)", ("cpm_burgers",)),
    Mutant("fv_upwind_sign", FV1D, "return self.law.speed * (ul if self.law.speed >= 0 else ur)",
           "return self.law.speed * (ur if self.law.speed >= 0 else ul)",
           "FV upwind flux of linear advection takes the downwind state", ("cpm_burgers",)),
    Mutant("fv_time_step_factor", FV1D, "dt = min(cfl * dx / max(law.max_speed(u), 1e-12), t_end - t)",
           "dt = min(2.0 * cfl * dx / max(law.max_speed(u), 1e-12), t_end - t)",
           "FV time step twice the CFL rule's", ("cpm_burgers",)),
    Mutant("lwr_density_map", "src/partflow/systems/traffic.py",
           "return self.rho_max * (self.u_max - np.asarray(w, dtype=float)) / (2.0 * self.u_max)",
           "return self.rho_max * (self.u_max - np.asarray(w, dtype=float)) / (1.9 * self.u_max)",
           "LWR CPM: the density read back from w = f'(rho) 5 % too large (a wrong inverse map)", ("cpm_traffic",)),
    Mutant("greenshields_supply", "src/partflow/systems/traffic.py",
           "self.flux(np.maximum(rho_right, rho_c))", "self.flux(np.minimum(rho_right, rho_c))",
           "LWR Godunov flux: the supply of a congested cell is the capacity (traffic runs through a red light)",
           ("cpm_traffic",)),
    Mutant("rotation_clockwise", "src/partflow/transport/impl/paths.py",
           "return -params[2] * (y - params[1]), params[2] * (x - params[0])",
           "return params[2] * (y - params[1]), -params[2] * (x - params[0])",
           "pure convection: the solid-body rotation turns the wrong way (a whole turn cannot tell)",
           ("convection",)),
    Mutant("fv_outlet_weight", "src/partflow/fv/projection.py",
           "np.where(outlet_x, OUTLET_WEIGHT, 1.0)", "np.where(outlet_x, 1.0, 1.0)",
           "FV projection: the pressure outlet's half-cell distance forgotten (weight 1 instead of 2 on outlet "
           "faces)", ("step_fv",)),
    Mutant("steady_lid_vorticity", "src/partflow/fv/steady_cavity.py",
           "w0[node_number[shifted]] += 2.0 * h * lid_profile", "w0[node_number[shifted]] += 1.0 * h * lid_profile",
           "steady reference: the lid's ghost node carries half the lid speed (Thom's wall vorticity wrong)",
           ("cavity_reference", "cavity_fv")),
    Mutant("exact_1_shock_curve", "src/partflow/exact/isothermal.py",
           "return v_left - 2.0 * math.sinh(0.5 * (h - h_left))", "return v_left - 2.0 * math.sinh(0.6 * (h - h_left))",
           "exact isothermal Riemann solver: a wrong Hugoniot locus for 1-shocks (CPM splits jumps with it too)",
           ("cpm_shocktubes",)),
)

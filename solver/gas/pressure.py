"""Pressure-correction equation and its matrix-free preconditioned CG solve.

Continuity, discretised per gas cell c with the face mass fluxes m = A rho_f eps_f u::

    V (eps_c^{n+1} rho_c^{n+1} - eps_c^n rho_c^n) / dt + sum_faces m_out^{n+1} = 0

With rho^{n+1} = rho^n + p'/(R_s T) (exact for an ideal gas at fixed T; where an effect
changes T or the molar mass, rho^{n+1} = p^n/RT^{n+1} + p'/RT^{n+1} and the accumulation
term compares it with the transported rho^n, so heated gas is pushed out) and
u^{n+1} = u* - d_coef grad p', this is the symmetric positive-definite system

    V eps_c p'_c / (R_s T dt) + sum_f C_f (p'_c - p'_nb) = -[V (eps_c - eps_c^n) rho_c / dt + sum_f m*_out]

with C_f = A rho_f eps_f d_coef / h (h / 2 toward an outlet face, where p' = 0). The solve
stops on the mass residual, not an iteration count: sum_c |r_c| <= tol * R_ref, with R_ref
the scene's mass-flow scale (inflow + displacement by the solids + gas inventory per
second), so the per-step mass ledger closes to ``tol`` of the throughput. The recursive CG
residual is confirmed against the true residual before stopping.

Preconditioners: ``jacobi`` and ``mg`` (a V-cycle of aggregation multigrid,
``solver.gas.multigrid``: 2x2x2 cell aggregation, the Galerkin coarse operator P^T A P,
symmetric damped-Jacobi smoothing), both symmetric so CG stays CG.
"""

import taichi as ti

from ..grid import INTERIOR, INLET, OUTLET
from ..linear_system import FaceSystem

f64 = ti.f64


@ti.data_oriented
class PressureSolver(FaceSystem):
    def __init__(self, fields, tolerance: float = 1e-8, max_iterations: int = 500, preconditioner: str = "mg"):
        super().__init__(fields, max_iterations, preconditioner)
        self.tolerance = float(tolerance)

    # ------------------------------------------------------------------ assembly
    @ti.kernel
    def face_coefficients(self, a: ti.template()):
        f = self.f
        h = ti.static(f.h[a])
        area = ti.static(f.face_area[a])
        ti.loop_config(serialize=self.serial)
        for I in ti.grouped(ti.ndrange(*self.cf[a].shape)):
            kind = f.face_kind[a][I]
            c = 0.0
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            if kind == INTERIOR:
                L, _ = f.wrap_cell(I - ea)
                R, _ = f.wrap_cell(I)
                eps = 0.5 * (f.eps_g[L] + f.eps_g[R])
                rho = 0.5 * (f.rho[L] + f.rho[R])
                c = area * rho * eps * f.d_coef[a][I] / h
            elif kind == OUTLET:
                C = I - ea
                if f.is_fluid(I) == 1:
                    C = I
                C, _ = f.wrap_cell(C)
                c = area * f.rho[C] * f.eps_g[C] * f.d_coef[a][I] / (0.5 * h)
            self.cf[a][I] = c

    @ti.func
    def face_mass_flux(self, a: ti.template(), I, vel):
        """Mass flux (kg/s, along +axis) through face I of axis a carrying velocity ``vel``."""
        f = self.f
        kind = f.face_kind[a][I]
        area = ti.static(f.face_area[a])
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        m = 0.0
        if kind == INTERIOR:
            L, _ = f.wrap_cell(I - ea)
            R, _ = f.wrap_cell(I)
            m = area * 0.5 * (f.rho[L] + f.rho[R]) * 0.5 * (f.eps_g[L] + f.eps_g[R]) * vel
        elif kind == OUTLET or kind == INLET:
            C, side = f.boundary_cell(a, I)
            if kind == OUTLET:
                m = area * f.rho[C] * f.eps_g[C] * vel
            else:
                m = -side * area * f.patch_mass_flux[f.face_patch[a][I]]
        return m

    @ti.kernel
    def assemble(self, dt: ti.f64) -> ti.f64:
        """Diagonal and right-hand side; returns the displacement mass-flow scale (kg/s)."""
        f = self.f
        V = ti.static(f.cell_volume)
        c_comp = V / (f.R_specific * f.T0 * dt)
        disp = 0.0
        ti.loop_config(serialize=self.serial)
        for I in ti.grouped(ti.ndrange(*self.diag.shape)):
            if f.fluid[I]:
                dg = 0.0
                b = 0.0
                if ti.static(f.variable_eos):
                    # density the cell's new temperature and composition give at the old
                    # pressure: the gas that heated up leaves through the fluxes
                    dg = V / (f.RT[I] * dt) * f.eps_g[I]
                    b = -V * (f.eps_g[I] * f.eos_density(I) - f.eps_g_prev[I] * f.rho[I]) / dt
                else:
                    dg = c_comp * f.eps_g[I]
                    b = -V * (f.eps_g[I] - f.eps_g_prev[I]) * f.rho[I] / dt
                disp += ti.abs(b)
                for a in ti.static(range(3)):
                    ea = ti.Vector([0, 0, 0])
                    ea[a] = 1
                    lo, _ = f.wrap_face(a, I)
                    hi, _ = f.wrap_face(a, I + ea)
                    dg += self.cf[a][lo] + self.cf[a][hi]
                    b += self.face_mass_flux(a, lo, f.u_star[a][lo]) - self.face_mass_flux(a, hi, f.u_star[a][hi])
                self.diag[I] = dg
                self.rhs[I] = b
            else:
                self.diag[I] = 1.0
                self.rhs[I] = 0.0
        return disp

    def solve(self, dt: float, reference_flow_kg_s: float) -> int:
        """Assemble and solve for p' (in ``self.x``). Returns the iteration count.

        ``reference_flow_kg_s``: the inflow plus the gas inventory per second; the
        displacement flow of the solids is added here.
        """
        for a in range(3):
            self.face_coefficients(a)
        disp = self.assemble(dt)
        return self.solve_system(self.tolerance * (reference_flow_kg_s + disp))

"""Pressure-correction equation and its matrix-free preconditioned CG solve.

Continuity, discretised per gas cell c with the face mass fluxes m = A rho_f eps_f u::

    V (eps_c^{n+1} rho_c^{n+1} - eps_c^n rho_c^n) / dt + sum_faces m_out^{n+1} = 0

With rho^{n+1} = rho^n + p'/(R_s T) (exact for an ideal gas at fixed T) and
u^{n+1} = u* - d_coef grad p', this is the symmetric positive-definite system

    V eps_c p'_c / (R_s T dt) + sum_f C_f (p'_c - p'_nb) = -[V (eps_c - eps_c^n) rho_c / dt + sum_f m*_out]

with C_f = A rho_f eps_f d_coef / h (h / 2 toward an outlet face, where p' = 0). The solve
stops on the mass residual, not an iteration count: sum_c |r_c| <= tol * R_ref, with R_ref
the scene's mass-flow scale (inflow + displacement by the solids + gas inventory per
second), so the per-step mass ledger closes to ``tol`` of the throughput. The recursive CG
residual is confirmed against the true residual before stopping.

Preconditioners: ``jacobi`` and ``mg`` (a V-cycle of aggregation multigrid: 2x2x2
cell aggregation, coarse face coefficients C' = sum(C)/2 and coarse diagonal from the
aggregated compressibility term, symmetric damped-Jacobi smoothing), both symmetric so CG
stays CG.
"""

import numpy as np
import taichi as ti

from ..grid import INTERIOR, INLET, OUTLET
from .multigrid import Multigrid

f64 = ti.f64


@ti.data_oriented
class PressureSolver:
    def __init__(self, fields, tolerance: float = 1e-8, max_iterations: int = 500, preconditioner: str = "mg"):
        self.f = fields
        n = fields.shape
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.diag = ti.field(f64, shape=n)
        self.rhs = ti.field(f64, shape=n)
        self.x = ti.field(f64, shape=n)
        self.r = ti.field(f64, shape=n)
        self.z = ti.field(f64, shape=n)
        self.d = ti.field(f64, shape=n)
        self.q = ti.field(f64, shape=n)
        fshape = [tuple(n[b] + (1 if b == a else 0) for b in range(3)) for a in range(3)]
        self.cf = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        self.preconditioner = preconditioner
        self.mg = Multigrid(fields, self) if preconditioner == "mg" else None
        self.last_iterations = 0
        self.last_residual = 0.0

    # ------------------------------------------------------------------ assembly
    @ti.kernel
    def face_coefficients(self, a: ti.template()):
        f = self.f
        h = ti.static(f.h[a])
        area = ti.static(f.face_area[a])
        for I in ti.grouped(self.cf[a]):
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
            side = 1.0
            C = I - ea
            if f.is_fluid(I) == 1:
                side = -1.0
                C = I
            C, _ = f.wrap_cell(C)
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
        for I in ti.grouped(self.diag):
            if f.fluid[I]:
                dg = c_comp * f.eps_g[I]
                b = -V * (f.eps_g[I] - f.eps_g_prev[I]) * f.rho[I] / dt
                disp += ti.abs(V * (f.eps_g[I] - f.eps_g_prev[I]) * f.rho[I] / dt)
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

    # ------------------------------------------------------------------ operator
    @ti.kernel
    def apply(self, src: ti.template(), dst: ti.template()):
        """dst = A src on gas cells (zero elsewhere)."""
        f = self.f
        for I in ti.grouped(src):
            if f.fluid[I]:
                acc = self.diag[I] * src[I]
                for a in ti.static(range(3)):
                    ea = ti.Vector([0, 0, 0])
                    ea[a] = 1
                    lo, _ = f.wrap_face(a, I)
                    hi, _ = f.wrap_face(a, I + ea)
                    if f.face_kind[a][lo] == INTERIOR:
                        J, _ = f.wrap_cell(I - ea)
                        acc -= self.cf[a][lo] * src[J]
                    if f.face_kind[a][hi] == INTERIOR:
                        J, _ = f.wrap_cell(I + ea)
                        acc -= self.cf[a][hi] * src[J]
                dst[I] = acc
            else:
                dst[I] = 0.0

    @ti.kernel
    def true_residual(self) -> ti.f64:
        """r = b - A x from scratch (call after ``apply(x, q)``); returns sum |r|."""
        s = 0.0
        for I in ti.grouped(self.r):
            if self.f.fluid[I]:
                self.r[I] = self.rhs[I] - self.q[I]
                s += ti.abs(self.r[I])
        return s

    @ti.kernel
    def jacobi(self):
        for I in ti.grouped(self.r):
            self.z[I] = self.r[I] / self.diag[I]

    @ti.kernel
    def dot(self, a: ti.template(), b: ti.template()) -> ti.f64:
        s = 0.0
        for I in ti.grouped(a):
            s += a[I] * b[I]
        return s

    @ti.kernel
    def update_xr(self, alpha: ti.f64) -> ti.f64:
        s = 0.0
        for I in ti.grouped(self.x):
            self.x[I] += alpha * self.d[I]
            self.r[I] -= alpha * self.q[I]
            s += ti.abs(self.r[I])
        return s

    @ti.kernel
    def update_d(self, beta: ti.f64):
        for I in ti.grouped(self.d):
            self.d[I] = self.z[I] + beta * self.d[I]

    @ti.kernel
    def copy(self, src: ti.template(), dst: ti.template()):
        for I in ti.grouped(src):
            dst[I] = src[I]

    def precondition(self):
        if self.mg is not None:
            self.mg.vcycle()
        else:
            self.jacobi()

    def solve(self, dt: float, reference_flow_kg_s: float) -> int:
        """Assemble and solve for p' (in ``self.x``). Returns the iteration count.

        ``reference_flow_kg_s``: the inflow plus the gas inventory per second; the
        displacement flow of the solids is added here.
        """
        for a in range(3):
            self.face_coefficients(a)
        disp = self.assemble(dt)
        target = self.tolerance * (reference_flow_kg_s + disp)
        self.x.fill(0.0)
        self.copy(self.rhs, self.r)
        res = self.dot_abs_r()
        it = 0
        if res > target:
            if self.mg is not None:
                self.mg.setup()
            self.precondition()
            self.copy(self.z, self.d)
            rz = self.dot(self.r, self.z)
            while it < self.max_iterations:
                self.apply(self.d, self.q)
                dq = self.dot(self.d, self.q)
                if dq <= 0.0:
                    break
                alpha = rz / dq
                res = self.update_xr(alpha)
                it += 1
                if res <= target:
                    self.apply(self.x, self.q)
                    res = self.true_residual()
                    if res <= target:
                        break
                self.precondition()
                rz_new = self.dot(self.r, self.z)
                self.update_d(rz_new / rz)
                rz = rz_new
        self.last_iterations = it
        self.last_residual = res
        self.last_target = target
        return it

    @ti.kernel
    def dot_abs_r(self) -> ti.f64:
        s = 0.0
        for I in ti.grouped(self.r):
            s += ti.abs(self.r[I])
        return s

    def converged(self) -> bool:
        return self.last_residual <= self.last_target

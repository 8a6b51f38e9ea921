"""Aggregation multigrid V-cycle used as the preconditioner of the pressure CG.

Levels aggregate 2 cells per axis (1 where an axis is too short, or periodic with an odd
count). The coarse operator is Galerkin, A_c = P^T A P with piecewise-constant P: coarse
face coefficients are sums of the fine ones crossing the coarse face, the coarse diagonal
is the aggregate's sum of fine diagonals less twice its internal couplings. Smoothing is
damped Jacobi, the same number of sweeps before and after, and the coarsest level takes a
fixed number of symmetric Gauss-Seidel sweeps (serial, it is tiny), so the preconditioner is a fixed symmetric positive operator and
CG remains valid. Works unchanged on masked (vessel-shaped) and periodic grids.
"""

import taichi as ti

from ..grid import INTERIOR

f64 = ti.f64


class _Level:
    def __init__(self, shape, periodic):
        self.shape = tuple(shape)
        self.periodic = tuple(periodic)
        self.x = ti.field(f64, shape=shape)
        self.b = ti.field(f64, shape=shape)
        self.t = ti.field(f64, shape=shape)
        self.diag = ti.field(f64, shape=shape)
        fshape = [tuple(shape[b] + (1 if b == a else 0) for b in range(3)) for a in range(3)]
        self.cf = [ti.field(f64, shape=fshape[a]) for a in range(3)]


@ti.data_oriented
class Multigrid:
    def __init__(self, fields, psolver, nu: int = 2, omega: float = 0.7, coarse_sweeps: int = 8,
                 min_cells: int = 64):
        self.f = fields
        self.ps = psolver
        self.nu = nu
        self.omega = omega
        self.coarse_sweeps = coarse_sweeps
        self.levels = []
        self.factors = []
        shape = fields.shape
        periodic = fields.periodic
        self.level0 = _Level(shape, periodic)   # fine-level couplings (interior faces only)
        self.levels.append(self.level0)
        while shape[0] * shape[1] * shape[2] > min_cells:
            fac = []
            for a in range(3):
                n = shape[a]
                ok = n >= 2 and (not periodic[a] or n % 2 == 0)
                fac.append(2 if ok else 1)
            if fac == [1, 1, 1]:
                break
            shape = tuple((shape[a] + fac[a] - 1) // fac[a] for a in range(3))
            self.factors.append(tuple(fac))
            self.levels.append(_Level(shape, periodic))

    # ------------------------------------------------------------------ set-up
    @ti.kernel
    def _fine_couplings(self, a: ti.template(), cf: ti.template(), out: ti.template()):
        for I in ti.grouped(cf):
            c = 0.0
            if self.f.face_kind[a][I] == INTERIOR:
                c = cf[I]
            out[I] = c

    @ti.kernel
    def _coarse_diag(self, fine_diag: ti.template(), coarse_diag: ti.template(), fx: ti.i32, fy: ti.i32, fz: ti.i32):
        for I in ti.grouped(coarse_diag):
            coarse_diag[I] = 0.0
        for I in ti.grouped(fine_diag):
            J = ti.Vector([I[0] // fx, I[1] // fy, I[2] // fz])
            coarse_diag[J] += fine_diag[I]

    @ti.kernel
    def _coarse_faces(self, a: ti.template(), fine_cf: ti.template(), coarse_cf: ti.template(),
                      coarse_diag: ti.template(), fx: ti.i32, fy: ti.i32, fz: ti.i32, n_fine_a: ti.i32,
                      periodic_a: ti.i32):
        fvec = ti.Vector([fx, fy, fz])
        for I in ti.grouped(coarse_cf):
            coarse_cf[I] = 0.0
        for I in ti.grouped(fine_cf):
            c = fine_cf[I]
            if c != 0.0:
                J = ti.Vector([I[0] // fx, I[1] // fy, I[2] // fz])
                if I[a] % fvec[a] == 0:
                    coarse_cf[J] += c
                else:
                    # coupling inside one aggregate: drops out of P^T A P's diagonal twice
                    Jc = J
                    coarse_diag[Jc] -= 2.0 * c

    def setup(self):
        ps = self.ps
        L0 = self.level0
        for a in range(3):
            self._fine_couplings(a, ps.cf[a], L0.cf[a])
        self._active_diag(ps.diag, L0.diag)
        for lvl in range(1, len(self.levels)):
            fine, coarse = self.levels[lvl - 1], self.levels[lvl]
            fx, fy, fz = self.factors[lvl - 1]
            self._coarse_diag(fine.diag, coarse.diag, fx, fy, fz)
            for a in range(3):
                self._coarse_faces(a, fine.cf[a], coarse.cf[a], coarse.diag, fx, fy, fz,
                                   fine.shape[a], int(fine.periodic[a]))
        for lv in self.levels:
            self._fix_empty(lv.diag)

    @ti.kernel
    def _active_diag(self, src: ti.template(), dst: ti.template()):
        for I in ti.grouped(src):
            dst[I] = src[I] if self.f.fluid[I] else 0.0

    @ti.kernel
    def _fix_empty(self, diag: ti.template()):
        for I in ti.grouped(diag):
            if diag[I] <= 0.0:
                diag[I] = 1.0

    # ------------------------------------------------------------------ cycle kernels
    @ti.func
    def _wrap(self, I, shape: ti.template(), periodic: ti.template(), a: ti.template(), step: ti.template()):
        J = I
        J[a] += step
        inside = True
        if ti.static(periodic[a]):
            if J[a] < 0:
                J[a] += shape[a]
            elif J[a] >= shape[a]:
                J[a] -= shape[a]
        elif J[a] < 0 or J[a] >= shape[a]:
            inside = False
        return J, inside

    @ti.func
    def _offdiag(self, lv: ti.template(), src: ti.template(), I):
        s = 0.0
        for a in ti.static(range(3)):
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            Jm, inm = self._wrap(I, lv.shape, lv.periodic, a, -1)
            Jp, inp = self._wrap(I, lv.shape, lv.periodic, a, 1)
            if inm:
                s += lv.cf[a][I] * src[Jm]
            if inp:
                s += lv.cf[a][I + ea] * src[Jp]
        return s

    @ti.kernel
    def _jacobi_sweep(self, lv: ti.template(), src: ti.template(), dst: ti.template(), first: ti.i32):
        """dst = src + omega D^-1 (b - A src); with ``first`` src is taken as zero."""
        w = ti.static(self.omega)
        for I in ti.grouped(dst):
            if first:
                dst[I] = w * lv.b[I] / lv.diag[I]
            else:
                r = lv.b[I] - lv.diag[I] * src[I] + self._offdiag(lv, src, I)
                dst[I] = src[I] + w * r / lv.diag[I]

    @ti.kernel
    def _restrict_residual(self, lv: ti.template(), coarse: ti.template(), fx: ti.i32, fy: ti.i32, fz: ti.i32):
        for I in ti.grouped(coarse.b):
            coarse.b[I] = 0.0
        for I in ti.grouped(lv.x):
            r = lv.b[I] - lv.diag[I] * lv.x[I] + self._offdiag(lv, lv.x, I)
            coarse.b[ti.Vector([I[0] // fx, I[1] // fy, I[2] // fz])] += r

    @ti.kernel
    def _prolong_add(self, lv: ti.template(), coarse: ti.template(), fx: ti.i32, fy: ti.i32, fz: ti.i32):
        for I in ti.grouped(lv.x):
            lv.x[I] += coarse.x[ti.Vector([I[0] // fx, I[1] // fy, I[2] // fz])]

    @ti.kernel
    def _copy(self, src: ti.template(), dst: ti.template()):
        for I in ti.grouped(src):
            dst[I] = src[I]

    @ti.kernel
    def _coarse_solve(self, lv: ti.template(), sweeps: ti.i32):
        """Symmetric Gauss-Seidel sweeps from zero, serial (the coarsest level is tiny)."""
        for I in ti.grouped(lv.x):
            lv.x[I] = 0.0
        nx, ny, nz = ti.static(lv.shape)
        ti.loop_config(serialize=True)
        for s in range(sweeps):
            for ii in range(nx * ny * nz):
                idx = ii if s % 2 == 0 else nx * ny * nz - 1 - ii
                I = ti.Vector([idx // (ny * nz), (idx // nz) % ny, idx % nz])
                lv.x[I] = (lv.b[I] + self._offdiag(lv, lv.x, I)) / lv.diag[I]

    def _smooth(self, lv, sweeps, from_zero):
        """Damped Jacobi, ping-ponging between x and t (an even count ends in x)."""
        for s in range(sweeps):
            src, dst = (lv.x, lv.t) if s % 2 == 0 else (lv.t, lv.x)
            self._jacobi_sweep(lv, src, dst, 1 if (from_zero and s == 0) else 0)
        if sweeps % 2 == 1:
            self._copy(lv.t, lv.x)

    def _cycle(self, lvl):
        lv = self.levels[lvl]
        if lvl == len(self.levels) - 1:
            # an even number of sweeps (forward then backward) keeps the operator symmetric
            self._coarse_solve(lv, 2 * (self.coarse_sweeps // 2))
            return
        coarse = self.levels[lvl + 1]
        fx, fy, fz = self.factors[lvl]
        self._smooth(lv, self.nu, True)
        self._restrict_residual(lv, coarse, fx, fy, fz)
        self._cycle(lvl + 1)
        self._prolong_add(lv, coarse, fx, fy, fz)
        self._smooth(lv, self.nu, False)

    def vcycle(self):
        """z = M^-1 r for the pressure solver's r and z."""
        L0 = self.level0
        self._copy(self.ps.r, L0.b)
        self._cycle(0)
        self._copy(L0.x, self.ps.z)

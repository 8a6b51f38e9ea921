"""Matrix-free symmetric positive-definite systems on the grid's gas cells.

``FaceSystem`` holds a diagonal per cell and one coupling coefficient per face (the
off-diagonal is ``-cf`` across interior faces), and solves ``A x = rhs`` with conjugate
gradients preconditioned by Jacobi or by the aggregation multigrid of
``solver.gas.multigrid``. The stopping test is ``sum |r| <= target`` (the caller states the
target in its own units, e.g. kg/s of mass residual), checked on the true residual. The gas
pressure correction and the implicit solids packing both assemble into one.
"""
import taichi as ti

from .grid import INTERIOR

f64 = ti.f64


@ti.data_oriented
class FaceSystem:
    def __init__(self, fields, max_iterations: int = 500, preconditioner: str = "mg"):
        from .gas.multigrid import Multigrid
        self.f = fields
        n = fields.shape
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
        self.last_target = 0.0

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

    def solve_system(self, target: float) -> int:
        """CG from x = 0 until sum |b - A x| <= target (or the iteration limit)."""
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

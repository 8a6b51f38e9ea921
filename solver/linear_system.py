"""Matrix-free symmetric positive-definite systems on the grid's gas cells.

``FaceSystem`` holds a diagonal per cell and one coupling coefficient per face (the
off-diagonal is ``-cf`` across interior faces), and solves ``A x = rhs`` with conjugate
gradients preconditioned by Jacobi or by the aggregation multigrid of
``solver.gas.multigrid``. The stopping test is ``sum |r| <= target`` (the caller states the
target in its own units, e.g. kg/s of mass residual), checked on the true residual. The gas
pressure correction and the implicit solids packing both assemble into one.

A CG iteration is two kernel launches (``cg_step``; ``precondition_and_direction``, the
V-cycle inside) and the scalars of the recurrence stay on the device, so that a small grid
is not paid for in launches; loops of a small grid run on one thread
(``runtime.serial_loops``). A system built with ``stiff_coupling`` (the implicit packing's)
solves its cells coupled above it exactly around the V-cycle (``solver.stiff_block``): while
it has such cells, the preconditioner and the direction take five launches and two small
host solves instead of one launch.
"""
import taichi as ti

from . import runtime
from .cell_loops import for_cells, sum_cells
from .grid import INTERIOR

f64 = ti.f64


def _scratch(fields):
    """The CG's work fields for the grid of ``fields``: r, z, d, q (per cell), r.z of the last
    direction, the new r.z, d.A d, and the chunks' partial sums (``sum_cells``). Nothing in
    them outlives a solve (it starts from ``x`` and ``rhs``, which each system keeps), and a
    grid's systems solve one at a time (the pressure, then the packing), so they share one
    set, kept on ``fields`` (32 bytes a cell saved for each system after the first)."""
    key = "cg"
    if key not in fields.solve_scratch:
        n = fields.shape
        fields.solve_scratch[key] = (
            ti.field(f64, shape=n), ti.field(f64, shape=n), ti.field(f64, shape=n), ti.field(f64, shape=n),
            ti.field(f64, shape=()), ti.field(f64, shape=()), ti.field(f64, shape=()),
            ti.field(f64, shape=runtime.grid_row_chunks()))
    return fields.solve_scratch[key]


@ti.data_oriented
class FaceSystem:
    def __init__(self, fields, max_iterations: int = 500, preconditioner: str = "mg",
                 stiff_coupling: float | None = None):
        from .gas.multigrid import Multigrid
        from .stiff_block import StiffBlock
        self.f = fields
        n = fields.shape
        self.shape = tuple(n)
        self.serial = runtime.serial_loops(n[0] * n[1] * n[2])   # small grids: one thread is faster
        self.max_iterations = int(max_iterations)
        self.diag = ti.field(f64, shape=n)
        self.rhs = ti.field(f64, shape=n)
        self.x = ti.field(f64, shape=n)
        # the CG's residual, preconditioned residual, direction and A d, and its scalars:
        # scratch of one solve, shared by the systems of a grid (``_scratch``)
        (self.r, self.z, self.d, self.q, self.rz, self.rz_new, self.dq,
         self.partial) = _scratch(fields)
        fshape = [tuple(n[b] + (1 if b == a else 0) for b in range(3)) for a in range(3)]
        self.cf = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        self.preconditioner = preconditioner
        self.mg = Multigrid(fields, self) if preconditioner == "mg" else None
        self.use_mg = self.mg is not None       # a plain bool for the kernels
        # the cells coupled above ``stiff_coupling`` solved exactly inside the preconditioner
        # (``solver.stiff_block``; the implicit packing's close-pack islands)
        self.block = StiffBlock(self, stiff_coupling) if stiff_coupling is not None else None
        self.last_iterations = 0
        self.last_residual = 0.0
        self.last_target = 0.0

    # ------------------------------------------------------------------ operator
    @ti.func
    def _face(self, I, a: ti.template(), side: ti.template()):
        """The cell across the low (``side`` 0) or high (1) face of axis ``a`` from cell
        ``I`` (wrapped on a periodic axis), the face's coupling, and whether the face is
        interior (the coupling is 0 where it is not)."""
        f = self.f
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        F, _ = f.wrap_face(a, I + ea * side)
        J, _ = f.wrap_cell(I + ea * (2 * side - 1))
        ok = f.face_kind[a][F] == INTERIOR
        c = 0.0
        if ok:
            c = self.cf[a][F]
        return J, c, ok

    @ti.func
    def _row(self, I, src: ti.template()):
        """(A src)[I] for gas cell ``I``: the diagonal, minus the coupling times the
        neighbour across each interior face."""
        acc = self.diag[I] * src[I]
        for a in ti.static(range(3)):
            for side in ti.static(range(2)):
                J, c, ok = self._face(I, a, side)
                if ok:
                    acc -= c * src[J]
        return acc

    @ti.func
    def _apply_cell(self, I, ctx: ti.template()):
        src, dst = ti.static(ctx)
        if self.f.fluid[I]:
            dst[I] = self._row(I, src)
        else:
            dst[I] = 0.0

    @ti.func
    def _apply(self, src: ti.template(), dst: ti.template()):
        """dst = A src on gas cells (zero elsewhere); a top-level loop."""
        for_cells(self.shape, self.serial, self._apply_cell, ti.static((src, dst)))

    @ti.kernel
    def apply(self, src: ti.template(), dst: ti.template()):
        """dst = A src on gas cells (zero elsewhere)."""
        self._apply(src, dst)

    # ------------------------------------------------------------------ CG
    @ti.func
    def _start_cell(self, I, ctx: ti.template()):
        self.x[I] = 0.0
        self.r[I] = self.rhs[I]
        return ti.abs(self.r[I])

    @ti.kernel
    def start(self) -> ti.f64:
        """x = 0, r = b; returns sum |r|."""
        s = sum_cells(self.shape, self.serial, self._start_cell, 0, self.partial)
        return s

    @ti.func
    def _dot_cell(self, I, ctx: ti.template()):
        u, v = ti.static(ctx)
        return u[I] * v[I]

    @ti.kernel
    def cg_step(self) -> ti.f64:
        """q = A d, alpha = r.z / d.q, x += alpha d, r -= alpha q; returns sum |r|, or -1
        (and changes nothing) where d.q <= 0."""
        self._apply(self.d, self.q)
        self.dq[None] = sum_cells(self.shape, self.serial, self._dot_cell, ti.static((self.d, self.q)), self.partial)
        # the update and its norm as one flat loop: measured faster than by rows (a reduction
        # with stores; the rows' form runs it at about half the speed). Plain loads and
        # stores: Taichi makes a field's ``+=`` in a parallel loop an atomic add, which made
        # this loop 3x slower (0.9-1.2 against 0.3 ms on the 1e6 bench box's 37 x 37 x 73
        # cells, 2 threads)
        s = 0.0
        ti.loop_config(serialize=self.serial)
        for I in ti.grouped(ti.ndrange(*self.shape)):
            if self.dq[None] > 0.0:
                alpha = self.rz[None] / self.dq[None]
                r_new = self.r[I] - alpha * self.q[I]
                self.x[I] = self.x[I] + alpha * self.d[I]
                self.r[I] = r_new
                s += ti.abs(r_new)
        out = s
        if self.dq[None] <= 0.0:
            out = -1.0
        return out

    @ti.func
    def _residual_cell(self, I, ctx: ti.template()):
        res = 0.0
        if self.f.fluid[I]:
            self.r[I] = self.rhs[I] - self.q[I]
            res = ti.abs(self.r[I])
        return res

    @ti.kernel
    def true_residual(self) -> ti.f64:
        """r = b - A x from scratch on gas cells; returns sum |r|."""
        self._apply(self.x, self.q)
        s = sum_cells(self.shape, self.serial, self._residual_cell, 0, self.partial)
        return s

    @ti.func
    def _precondition(self):
        """z = M^-1 r: the V-cycle, or Jacobi (top-level loops)."""
        if ti.static(self.use_mg):
            self.mg.vcycle()
        else:
            ti.loop_config(serialize=self.serial)
            for I in ti.grouped(ti.ndrange(*self.shape)):
                self.z[I] = self.r[I] / self.diag[I]

    @ti.func
    def _direction(self, first):
        """d = z + (r.z / rz) d (d = z on the first iteration); rz = r.z (top-level loops)."""
        self.rz_new[None] = sum_cells(self.shape, self.serial, self._dot_cell, ti.static((self.r, self.z)), self.partial)
        for_cells(self.shape, self.serial, self._direction_cell, first)
        self.rz[None] = self.rz_new[None]

    @ti.kernel
    def precondition_and_direction(self, first: ti.i32):
        """z = M^-1 r; d = z + (r.z / rz) d (d = z on the first iteration); rz = r.z."""
        self._precondition()
        self._direction(first)

    @ti.kernel
    def precondition(self):
        """z = M^-1 r alone (the stiff block's path)."""
        self._precondition()

    def _precondition_and_direction(self, first: int):
        """As ``precondition_and_direction``, with the stiff block's exact solve around the
        V-cycle where the system has one (``solver.stiff_block``)."""
        if self.block is not None and self.block.active:
            self.block.before()
            self.precondition()
            self.block.after_and_direction(first)
        else:
            self.precondition_and_direction(first)

    @ti.func
    def _direction_cell(self, I, first):
        if first:
            self.d[I] = self.z[I]
        else:
            self.d[I] = self.z[I] + (self.rz_new[None] / self.rz[None]) * self.d[I]

    def solve_system(self, target: float, warm: bool = False) -> int:
        """CG until sum |b - A x| <= target (or the iteration limit), from x = 0, or with
        ``warm`` from the x the caller left in ``self.x`` (a guess close to the solution)."""
        res = self.true_residual() if warm else self.start()
        it = 0
        if res > target:
            if self.mg is not None:
                self.mg.setup()
            if self.block is not None:
                self.block.setup()
            self._precondition_and_direction(1)
            while it < self.max_iterations:
                step = self.cg_step()
                if step < 0.0:
                    break
                res = step
                it += 1
                if res <= target:
                    res = self.true_residual()
                    if res <= target:
                        break
                self._precondition_and_direction(0)
        self.last_iterations = it
        self.last_residual = res
        self.last_target = target
        return it

    def converged(self) -> bool:
        return self.last_residual <= self.last_target

"""The exact solve of a system's strongly coupled cells, inside its CG preconditioner.

The implicit packing's system (``solver.solids.packing``) is the identity plus a diffusion
whose face coupling ``c = dt D / h^2`` is 1e-3 over most of a bubbling bed and 1e2-1e8 in the
few cells at close pack: on the 1e6-parcel bench box, about 1 400 of its 100 000 cells, in
50-80 islands of up to 230 cells. Jacobi smoothing cannot reduce the errors inside an island
(its couplings span six decades) and the multigrid's aggregates of 2 x 2 x 2 cells do not
follow the islands, so the multigrid-preconditioned CG took 40-125 iterations a step there,
half of the box's sustained step, against 1-10 elsewhere.

``StiffBlock`` gathers the cells with a face coupling above ``coupling`` (1: the correction
reaches beyond the next cell within the step) into one block ``B`` (the rows and columns of
those cells in ``A``) and factorises it once a solve (SciPy's SuperLU, symmetric mode: ``B``
is symmetric and diagonally dominant, so no pivoting is needed). The preconditioner becomes
the symmetric multiplicative combination of the block's exact solve and the V-cycle ``V``:

    y = B^-1 r_S,   z = y + V (r - A y),   z += B^-1 (r - A z)_S

(``_S``: restricted to the block's cells). Its error propagation ``(I - B A)(I - V A)
(I - B A)`` (with ``B`` extended by zero) is A-self-adjoint and, ``I - B A`` being an
A-orthogonal projection, below 1 in every direction where ``V`` is positive: the
preconditioner is symmetric positive definite whenever the V-cycle is, and CG stays valid.

Measured (2026-12-24, SciPy prototype of the same V-cycle on systems dumped from the bench
box at 1e6 parcels, steps 19-23; the iterations to the packing's tolerance): 5, 9, 125, 41,
42 with the V-cycle alone; 1, 2, 3, 2, 2 with the block at coupling 1 (21-3 900 cells); 2, 2,
6, 3, 2 at coupling 10; the additive form ``V r + B^-1 r_S`` took 11 where the multiplicative
took 3. The factorisation took 2.3 ms for 1 364 cells.

Islands factorise cheaply (the 4e6-parcel box's sustained blocks of 9 400-12 800 cells in
26-43 ms), a compact block does not: a cube of 8 000 cells took 130 ms, of 19 683 cells 755
ms (symmetric mode, 2-core VM). A block of more than ``max_cells`` cells (by default 10 000
or 5 % of the grid's cells, whichever is more: a compact block of 5 % of the 4e6 box's grid
would cost about what 45 iterations of its CG do, no more than the islands took the V-cycle
alone) is therefore left out of that solve (the V-cycle alone, as before), and
``last_cells`` reports the block's size (0 when left out or empty).

The host does the factorisation and the block's two solves an iteration (the block's
vectors cross between device and host, a few thousand values); the device does everything
on the grid. The block's cells are sorted on the host, so its order, and the solve, do not
depend on the threads' timing.
"""
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import taichi as ti

from . import runtime

f64, i32 = ti.f64, ti.i32

#: the face coupling above which a cell joins the block (see the module docstring)
STIFF_COUPLING = 1.0
#: the most cells a block may have, at least, and as a share of the grid's cells; above, the
#: solve goes without it (see the module docstring)
MAX_BLOCK_CELLS = 10000
MAX_BLOCK_SHARE = 0.05


@ti.data_oriented
class StiffBlock:
    def __init__(self, system, coupling: float = STIFF_COUPLING, max_cells: int | None = None):
        if not coupling > 0.0:
            raise ValueError(f"StiffBlock: coupling {coupling} must be positive")
        self.s = system
        self.f = system.f
        self.shape = tuple(system.shape)
        self.coupling = float(coupling)
        cells = int(np.prod(self.shape))
        if max_cells is None:
            max_cells = max(MAX_BLOCK_CELLS, int(MAX_BLOCK_SHARE * cells))
        self.max_cells = int(max_cells)
        # each cell's position in the block (-1: not in it), and the cells found by a search
        # (linear indices, in the order the threads found them; sorted on the host)
        self.slot = ti.field(i32, shape=self.shape)
        self.found = ti.field(i32, shape=cells)
        self.count = ti.field(i32, shape=())
        self._slots_cleared = False               # filled with -1 at the first set-up
        self.list_serial = runtime.serial_loops(self.max_cells)
        self.cells = np.zeros(0, np.int32)        # the block's cells (linear, sorted)
        self.touched = np.zeros(0, np.int32)      # ... and every cell next to one of them
        self.saved = np.zeros(0, np.float64)      # the residual of the touched cells
        self.y = np.zeros(0, np.float64)
        self.lu = None
        self.last_cells = 0

    @property
    def active(self) -> bool:
        return self.lu is not None

    # ------------------------------------------------------------------ grid
    @ti.func
    def _linear(self, I):
        return (I[0] * self.shape[1] + I[1]) * self.shape[2] + I[2]

    @ti.func
    def _cell(self, k):
        n1, n2 = ti.static(self.shape[1], self.shape[2])
        return ti.Vector([k // (n1 * n2), (k // n2) % n1, k % n2])

    @ti.kernel
    def _find_stiff(self, thr: f64):
        self.count[None] = 0
        for I in ti.grouped(ti.ndrange(*self.shape)):
            if self.f.fluid[I]:
                stiff = False
                for a in ti.static(range(3)):
                    for side in ti.static(range(2)):
                        _, c, ok = self.s._face(I, a, side)
                        if ok and c > thr:
                            stiff = True
                if stiff:
                    k = ti.atomic_add(self.count[None], 1)
                    self.found[k] = self._linear(I)

    @ti.kernel
    def _find_touched(self):
        self.count[None] = 0
        for I in ti.grouped(ti.ndrange(*self.shape)):
            if self.f.fluid[I]:
                near = self.slot[I] >= 0
                for a in ti.static(range(3)):
                    for side in ti.static(range(2)):
                        J, _, ok = self.s._face(I, a, side)
                        if ok:
                            if self.slot[J] >= 0:
                                near = True
                if near:
                    k = ti.atomic_add(self.count[None], 1)
                    self.found[k] = self._linear(I)

    @ti.kernel
    def _read_found(self, out: ti.types.ndarray(dtype=i32, ndim=1)):
        ti.loop_config(serialize=self.list_serial)
        for k in range(out.shape[0]):
            out[k] = self.found[k]

    @ti.kernel
    def _set_slots(self, cells: ti.types.ndarray(dtype=i32, ndim=1), clear: ti.i32):
        ti.loop_config(serialize=self.list_serial)
        for k in range(cells.shape[0]):
            self.slot[self._cell(cells[k])] = -1 if clear else k

    @ti.kernel
    def _entries(self, cells: ti.types.ndarray(dtype=i32, ndim=1), diag: ti.types.ndarray(dtype=f64, ndim=1),
                 nb: ti.types.ndarray(dtype=i32, ndim=2), c: ti.types.ndarray(dtype=f64, ndim=2)):
        """Each block cell's diagonal, and per face its neighbour's position in the block (-1:
        not in it, or no interior face) and the face's coupling."""
        ti.loop_config(serialize=self.list_serial)
        for k in range(cells.shape[0]):
            I = self._cell(cells[k])
            diag[k] = self.s.diag[I]
            for a in ti.static(range(3)):
                for side in ti.static(range(2)):
                    J, cf, ok = self.s._face(I, a, side)
                    j = -1
                    if ok:
                        j = self.slot[J]
                    nb[k, 2 * a + side] = j
                    c[k, 2 * a + side] = cf

    def _found(self) -> np.ndarray:
        n = int(self.count[None])
        out = np.empty(n, np.int32)
        if n:
            self._read_found(out)
        return np.sort(out)

    def setup(self):
        """The block of the system's present couplings, factorised (or none: no cell above
        the coupling, or more than ``max_cells``)."""
        if not self._slots_cleared:
            self.slot.fill(-1)
            self._slots_cleared = True
        elif self.cells.size:
            self._set_slots(self.cells, 1)
        self.cells = np.zeros(0, np.int32)
        self.lu = None
        self.last_cells = 0
        self._find_stiff(self.coupling)
        n = int(self.count[None])
        if n == 0 or n > self.max_cells:
            return
        self.cells = self._found()
        self._set_slots(self.cells, 0)
        self._find_touched()
        self.touched = self._found()
        self.saved = np.zeros(self.touched.size, np.float64)
        diag = np.empty(n, np.float64)
        nb = np.empty((n, 6), np.int32)
        c = np.empty((n, 6), np.float64)
        self._entries(self.cells, diag, nb, c)
        rows = np.repeat(np.arange(n, dtype=np.int64), 6).reshape(n, 6)
        inside = nb >= 0
        B = sp.csc_matrix((np.concatenate([diag, -c[inside]]),
                           (np.concatenate([np.arange(n), rows[inside]]), np.concatenate([np.arange(n), nb[inside]]))),
                          shape=(n, n))
        self.lu = spla.splu(B, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options=dict(SymmetricMode=True))
        self.last_cells = n

    # ------------------------------------------------------------------ preconditioner
    @ti.func
    def _a_times_block(self, I, y: ti.template()):
        """(A y)[I] for a vector ``y`` that lives on the block's cells (zero elsewhere)."""
        acc = 0.0
        k = self.slot[I]
        if k >= 0:
            acc = self.s.diag[I] * y[k]
        for a in ti.static(range(3)):
            for side in ti.static(range(2)):
                J, c, ok = self.s._face(I, a, side)
                if ok:
                    j = self.slot[J]
                    if j >= 0:
                        acc -= c * y[j]
        return acc

    @ti.kernel
    def _gather_residual(self, cells: ti.types.ndarray(dtype=i32, ndim=1), out: ti.types.ndarray(dtype=f64, ndim=1)):
        ti.loop_config(serialize=self.list_serial)
        for k in range(cells.shape[0]):
            out[k] = self.s.r[self._cell(cells[k])]

    @ti.kernel
    def _lower_residual(self, touched: ti.types.ndarray(dtype=i32, ndim=1), saved: ti.types.ndarray(dtype=f64, ndim=1),
                        y: ti.types.ndarray(dtype=f64, ndim=1)):
        """r -= A y on the cells next to the block, keeping the residual they had."""
        ti.loop_config(serialize=self.list_serial)
        for t in range(touched.shape[0]):
            I = self._cell(touched[t])
            saved[t] = self.s.r[I]
        ti.loop_config(serialize=self.list_serial)
        for t in range(touched.shape[0]):
            I = self._cell(touched[t])
            self.s.r[I] = saved[t] - self._a_times_block(I, y)

    @ti.kernel
    def _restore_and_add(self, touched: ti.types.ndarray(dtype=i32, ndim=1), saved: ti.types.ndarray(dtype=f64, ndim=1),
                         cells: ti.types.ndarray(dtype=i32, ndim=1), y: ti.types.ndarray(dtype=f64, ndim=1),
                         out: ti.types.ndarray(dtype=f64, ndim=1)):
        """The residual back as it was, z += y, and the block's residual r - A z."""
        ti.loop_config(serialize=self.list_serial)
        for t in range(touched.shape[0]):
            self.s.r[self._cell(touched[t])] = saved[t]
        ti.loop_config(serialize=self.list_serial)
        for k in range(cells.shape[0]):
            I = self._cell(cells[k])
            self.s.z[I] = self.s.z[I] + y[k]
        ti.loop_config(serialize=self.list_serial)
        for k in range(cells.shape[0]):
            I = self._cell(cells[k])
            out[k] = self.s.r[I] - self.s._row(I, self.s.z)

    @ti.kernel
    def _add_and_direction(self, cells: ti.types.ndarray(dtype=i32, ndim=1), y: ti.types.ndarray(dtype=f64, ndim=1),
                           first: ti.i32):
        """z += y on the block's cells, then the CG's new direction (one launch)."""
        ti.loop_config(serialize=self.list_serial)
        for k in range(cells.shape[0]):
            I = self._cell(cells[k])
            self.s.z[I] = self.s.z[I] + y[k]
        self.s._direction(first)

    def before(self):
        """y = B^-1 r_S, and r -= A y for the V-cycle (``after_and_direction`` restores r)."""
        rs = np.empty(self.cells.size, np.float64)
        self._gather_residual(self.cells, rs)
        self.y = self.lu.solve(rs)
        self._lower_residual(self.touched, self.saved, self.y)

    def after_and_direction(self, first: int):
        """With the V-cycle's z of the lowered residual: r restored, z += y, then
        z += B^-1 (r - A z)_S, and the CG's direction from that z."""
        rs = np.empty(self.cells.size, np.float64)
        self._restore_and_add(self.touched, self.saved, self.cells, self.y, rs)
        self._add_and_direction(self.cells, self.lu.solve(rs), first)

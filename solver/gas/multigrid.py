"""Aggregation multigrid V-cycle used as the preconditioner of the pressure CG.

Levels aggregate 2 cells per axis (1 where an axis is too short, or periodic with an odd
count). The coarse operator is Galerkin, A_c = P^T A P with piecewise-constant P: coarse
face coefficients are sums of the fine ones crossing the coarse face, the coarse diagonal
is the aggregate's sum of fine diagonals less twice its internal couplings. The set-up and
the restriction gather each coarse value from its aggregate's fine cells: no atomic adds
(the scatter form's f64 atomics made the restriction 4.7x slower on 40 x 40 x 200 cells),
and a fixed order of summation whatever the threads. Smoothing is
damped Jacobi, the same number of sweeps before and after, and the coarsest level takes a
fixed number of symmetric Gauss-Seidel sweeps (serial, it is tiny), so the preconditioner
is a fixed symmetric positive operator and CG remains valid. Works unchanged on masked
(vessel-shaped) and periodic grids.

Over-correction: piecewise-constant prolongation makes a coarse correction too small for
the smooth errors it is there for (the Galerkin operator of a Laplacian on aggregates of 2
per axis is twice as stiff as the Laplacian on the coarse grid), so each level's correction
is scaled by ``coarse_scale`` before it is added (after Braess, "Towards algebraic multigrid
for elliptic problems of second order", Computing 55 (1995) 379-393; the value here is
measured, below).
The scale multiplies the coarse term of a symmetric operator, so the preconditioner stays
symmetric and positive for any scale > 0 (the tests of ``tests/test_gas.py`` check both).

Jacobi's weight is 6/7, the weight that minimises damped Jacobi's smoothing factor for the
7-point Laplacian (2d / (2d + 1) in d dimensions, 4/5 in 2-D; the local Fourier analysis of
omega-Jacobi in Trottenberg, Oosterlee & Schueller, "Multigrid", Academic Press 2001).

Measured (2026-12-24, 2-core VM, one process stepping the variants in turn; the pressure
CG's iterations a step):
* the 1e6-parcel bench box (37 x 37 x 73 cells, bubbling), steps 7-20: unscaled, weight
  0.7 (a run of its own): 19-28, rising; scaled 1.6, weight 0.7: 18; scaled 1.6, weight 6/7: 16 (scaled 1.4:
  14-18, 1.8: 15-19, 2.0: 16-22). The pressure and packing solves took 103 ms a step at
  (1.6, 0.7), 88-93 ms at (1.6, 6/7), an iteration 3.7-3.9 ms; one sweep instead of two made
  an iteration 3.2 ms but took 23-30 of them.
* the FCC regenerator at 10 cm (4e5 parcels, 320 000 cells), steps 31-60 at dt = 5 ms:
  24.7 unscaled (weight 0.7), 23.0 unscaled (6/7), 17.4 scaled (0.7), 15.3 scaled (6/7);
  solve time a step 218 -> 142 ms. In its first steps (dt 0.1-0.5 ms, the mass term large)
  the scaled correction takes more: 5-9 iterations in the first five steps (scaled, 6/7)
  against 4-6 (unscaled, 0.7).

Launches: the set-up is one kernel and the V-cycle one ``ti.func`` (the CG calls it inside
its own kernel), the levels unrolled at compile time, each sweep, restriction and
prolongation a top-level loop of its own (Taichi runs the loops of a kernel one after the
other). A level with few cells runs its loops on one thread (``runtime.serial_loops``):
on the CPU backend a parallel loop costs a thread-pool dispatch that is larger than the
work of a coarse level.
"""

import itertools

import taichi as ti

from .. import runtime
from ..cell_loops import for_cells
from ..grid import INTERIOR

f64 = ti.f64

#: the scale of each level's coarse correction (see the module's docstring)
COARSE_SCALE = 1.6


def _offsets(counts):
    """Every offset of a block of ``counts`` cells, as a compile-time tuple of index tuples."""
    return tuple(itertools.product(*(range(c) for c in counts)))


def _face_offsets(fac, a):
    """The offsets of an aggregate's fine cells on its low face along axis ``a``."""
    return _offsets(tuple(1 if b == a else fac[b] for b in range(3)))


@ti.func
def _inside(I, shape: ti.template()):
    """Whether cell index ``I`` (never negative here) lies inside ``shape``."""
    return I[0] < shape[0] and I[1] < shape[1] and I[2] < shape[2]


class _Level:
    def __init__(self, shape, periodic, x=None, b=None):
        self.shape = tuple(shape)
        self.periodic = tuple(periodic)
        self.fused_restriction = any(self.periodic) or min(self.shape) == 1   # see _restrict_residual
        self.serial = runtime.serial_loops(shape[0] * shape[1] * shape[2])
        # the fine level's x and b are the CG's z and r where given (``_hierarchy``)
        self.x = x if x is not None else ti.field(f64, shape=shape)
        self.b = b if b is not None else ti.field(f64, shape=shape)
        self.t = ti.field(f64, shape=shape)
        self.diag = ti.field(f64, shape=shape)
        fshape = [tuple(shape[b] + (1 if b == a else 0) for b in range(3)) for a in range(3)]
        self.cf = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        # the cells along the high side of each axis (one layer), for its boundary faces
        self.high_side = tuple(tuple(1 if b == a else shape[b] for b in range(3)) for a in range(3))


def _hierarchy(fields, min_cells):
    """The levels (fine first) and the coarsening factors between them for the grid of
    ``fields``. Every level's fields are scratch of one solve (``Multigrid.setup`` fills
    their operators, a V-cycle their values), and a grid's solves run one at a time (the
    pressure's, then the packing's), so the multigrids of a grid share one hierarchy, kept
    on ``fields``: the packing's own took 100 bytes a cell."""
    key = ("multigrid_levels", int(min_cells))
    shared = fields.solve_scratch.get(key)
    if shared is not None:
        return shared
    shape = fields.shape
    periodic = fields.periodic
    # the V-cycle reads the fine b only and leaves its result in the fine x: they are the
    # CG's r and z (``solver.linear_system._scratch``), which saves their copies in and
    # out of every V-cycle and 16 bytes a cell
    cg = fields.solve_scratch.get("cg")
    levels = [_Level(shape, periodic, x=cg[1], b=cg[0]) if cg is not None else _Level(shape, periodic)]
    factors = []
    while shape[0] * shape[1] * shape[2] > min_cells:
        fac = []
        for a in range(3):
            n = shape[a]
            ok = n >= 2 and (not periodic[a] or n % 2 == 0)
            fac.append(2 if ok else 1)
        if fac == [1, 1, 1]:
            break
        shape = tuple((shape[a] + fac[a] - 1) // fac[a] for a in range(3))
        factors.append(tuple(fac))
        levels.append(_Level(shape, periodic))
    fields.solve_scratch[key] = (levels, factors)
    return levels, factors


@ti.data_oriented
class Multigrid:
    def __init__(self, fields, psolver, nu: int = 2, omega: float = 6.0 / 7.0, coarse_sweeps: int = 8,
                 min_cells: int = 64, coarse_scale: float = COARSE_SCALE):
        if not coarse_scale > 0.0:
            raise ValueError(f"Multigrid: coarse_scale {coarse_scale} must be positive")
        self.f = fields
        self.ps = psolver
        self.nu = nu
        self.omega = omega
        self.coarse_scale = float(coarse_scale)
        self.coarse_sweeps = coarse_sweeps
        self.levels, self.factors = _hierarchy(fields, min_cells)
        self.level0 = self.levels[0]            # fine-level couplings (interior faces only)
        # the V-cycle copies r in and z out unless they are the fine level's b and x
        self._copy_r = self.level0.b is not psolver.r
        self._copy_z = self.level0.x is not psolver.z
        n = len(self.levels)
        self.coarsest = self.levels[-1]
        self._down = tuple(range(n - 1))                # levels that smooth and restrict
        self._up = tuple(reversed(range(n - 1)))        # ... and, back up, prolong and smooth

    # ------------------------------------------------------------------ set-up
    @ti.func
    def _coarsen_cell(self, J, ctx: ti.template()):
        """Galerkin diagonal and low-side face couplings of coarse cell ``J``, gathered from
        its aggregate's fine cells (no atomics: each coarse value is one cell's sum)."""
        fine, coarse, fac = ti.static(ctx)
        dg = 0.0
        for d in ti.static(_offsets(fac)):
            I = J * ti.Vector(fac) + ti.Vector(d)
            if _inside(I, fine.shape):
                dg += fine.diag[I]
                for a in ti.static(range(3)):
                    # a fine face inside the aggregate (the face below a cell at d[a] = 1):
                    # its coupling drops out of P^T A P's diagonal twice
                    if ti.static(d[a] == 1):
                        dg -= 2.0 * fine.cf[a][I]
        coarse.diag[J] = dg
        for a in ti.static(range(3)):
            # the coarse face on J's low side along a: the sum of the fine faces it covers
            c = 0.0
            for d in ti.static(_face_offsets(fac, a)):
                I = J * ti.Vector(fac) + ti.Vector(d)
                if _inside(I, fine.shape):
                    c += fine.cf[a][I]
            coarse.cf[a][J] = c

    @ti.func
    def _coarsen_high_face(self, J, ctx: ti.template()):
        """The coarse faces on the grid's high side (index ``shape[a]``), from the fine faces
        there (boundary faces: zero unless periodic, and a periodic axis aggregates only an
        even count, so its last fine face maps to the last coarse face)."""
        fine, coarse, fac, a = ti.static(ctx)
        c = 0.0
        for d in ti.static(_face_offsets(fac, a)):
            I = J * ti.Vector(fac) + ti.Vector(d)
            I[a] = 0
            if _inside(I, fine.shape):
                I[a] = fine.shape[a]
                c += fine.cf[a][I]
        Jf = J
        Jf[a] = coarse.shape[a]
        coarse.cf[a][Jf] = c

    @ti.func
    def _coarsen(self, fine: ti.template(), coarse: ti.template(), fac: ti.template()):
        """Galerkin coarse diagonal and face couplings of ``coarse`` from ``fine``."""
        # one thread or many as the fine level (the work is the fine cells')
        for_cells(coarse.shape, fine.serial, self._coarsen_cell, ti.static((fine, coarse, fac)))
        for a in ti.static(range(3)):
            ti.loop_config(serialize=coarse.serial)
            for J in ti.grouped(ti.ndrange(*coarse.high_side[a])):
                self._coarsen_high_face(J, ti.static((fine, coarse, fac, a)))

    @ti.func
    def _fine_operator(self, L0: ti.template()):
        for a in ti.static(range(3)):
            ti.loop_config(serialize=L0.serial)
            for I in ti.grouped(ti.ndrange(*L0.cf[a].shape)):
                c = 0.0
                if self.f.face_kind[a][I] == INTERIOR:
                    c = self.ps.cf[a][I]
                L0.cf[a][I] = c
        ti.loop_config(serialize=L0.serial)
        for I in ti.grouped(ti.ndrange(*L0.shape)):
            L0.diag[I] = self.ps.diag[I] if self.f.fluid[I] else 0.0

    @ti.func
    def _fix_empty(self, lv: ti.template()):
        ti.loop_config(serialize=lv.serial)
        for I in ti.grouped(ti.ndrange(*lv.shape)):
            if lv.diag[I] <= 0.0:
                lv.diag[I] = 1.0

    @ti.kernel
    def _setup_fine(self):
        self._fine_operator(self.level0)
        if ti.static(len(self.levels) == 1):
            self._fix_empty(self.level0)

    @ti.kernel
    def _setup_coarse(self, lvl: ti.template()):
        """Level ``lvl + 1`` from level ``lvl``, then the empty cells of ``lvl`` (after, so
        that their placeholder diagonal stays out of the coarse sums)."""
        self._coarsen(self.levels[lvl], self.levels[lvl + 1], self.factors[lvl])
        self._fix_empty(self.levels[lvl])
        if ti.static(lvl + 2 == len(self.levels)):
            self._fix_empty(self.levels[lvl + 1])

    def setup(self):
        """The levels' operators from the solver's diagonal and face coefficients: one kernel
        a level (Taichi's compile time grows faster than linearly with a kernel's loops: as
        one kernel the set-up of the 1e6 bench grid's five levels took 18-25 s to compile, so
        6.6 s; it runs once a solve, so the extra launches cost little)."""
        self._setup_fine()
        for lvl in self._down:
            self._setup_coarse(lvl)

    # ------------------------------------------------------------------ cycle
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

    @ti.func
    def _jacobi_cell(self, I, ctx: ti.template()):
        lv, src, dst, first = ti.static(ctx)
        w = ti.static(self.omega)
        if ti.static(first):
            dst[I] = w * lv.b[I] / lv.diag[I]
        else:
            r = lv.b[I] - lv.diag[I] * src[I] + self._offdiag(lv, src, I)
            dst[I] = src[I] + w * r / lv.diag[I]

    @ti.func
    def _smooth(self, lv: ti.template(), from_zero: ti.template()):
        """``nu`` damped Jacobi sweeps, ping-ponging between x and t (ending in x);
        ``from_zero``: the first sweep starts from x = 0."""
        for s in ti.static(range(self.nu)):
            src, dst = ti.static((lv.x, lv.t) if s % 2 == 0 else (lv.t, lv.x))
            for_cells(lv.shape, lv.serial, self._jacobi_cell, ti.static((lv, src, dst, from_zero and s == 0)))
        if ti.static(self.nu % 2 == 1):
            self._copy(lv, lv.t, lv.x)

    @ti.func
    def _residual_cell(self, I, ctx: ti.template()):
        lv, = ti.static(ctx)
        lv.t[I] = lv.b[I] - lv.diag[I] * lv.x[I] + self._offdiag(lv, lv.x, I)

    @ti.func
    def _restrict_cell(self, J, ctx: ti.template()):
        lv, coarse, fac, stored = ti.static(ctx)
        s = 0.0
        for d in ti.static(_offsets(fac)):
            I = J * ti.Vector(fac) + ti.Vector(d)
            if _inside(I, lv.shape):
                if ti.static(stored):
                    s += lv.t[I]
                else:
                    s += lv.b[I] - lv.diag[I] * lv.x[I] + self._offdiag(lv, lv.x, I)
        coarse.b[J] = s

    @ti.func
    def _restrict_residual(self, lv: ti.template(), coarse: ti.template(), fac: ti.template()):
        """The coarse right-hand side: each coarse cell sums its aggregate's fine residuals
        (gathered: no atomics, a fixed order; 4.7x faster than the atomic scatter on 40 x 40 x
        200 cells, 2 threads). The fine residual is first stored in ``lv.t`` (free after the
        smoothing) and the gather adds eight values: the same arithmetic, and the gather's
        eight unrolled stencils made the V-cycle on the 1e6 bench grid take 120 s to compile
        (25 s so; an empty kernel cache, another job on the 2-core VM). A level periodic or
        one cell thick keeps the fused form: stored, LLVM took 222 s on the tests' 4 x 3 x 40
        periodic grid (15 s fused) and over 150 s on their 6 x 1 x 30 gasifier slice (7.6 s
        fused)."""
        stored = ti.static(not lv.fused_restriction)
        if ti.static(stored):
            for_cells(lv.shape, lv.serial, self._residual_cell, ti.static((lv,)))
        for_cells(coarse.shape, lv.serial, self._restrict_cell, ti.static((lv, coarse, fac, stored)))

    @ti.func
    def _prolong_cell(self, I, ctx: ti.template()):
        lv, coarse, fvec = ti.static(ctx)
        # a plain load and store (a field's ``+=`` here would be an atomic add)
        lv.x[I] = lv.x[I] + ti.static(self.coarse_scale) * coarse.x[I // ti.Vector(fvec)]

    @ti.func
    def _prolong_add(self, lv: ti.template(), coarse: ti.template(), fac: ti.template()):
        for_cells(lv.shape, lv.serial, self._prolong_cell, ti.static((lv, coarse, fac)))

    @ti.func
    def _coarse_solve(self, lv: ti.template()):
        """Symmetric Gauss-Seidel sweeps from zero, serial (the coarsest level is tiny); an
        even number of sweeps (forward then backward) keeps the operator symmetric."""
        nx, ny, nz = ti.static(lv.shape)
        ti.loop_config(serialize=True)
        for I in ti.grouped(ti.ndrange(nx, ny, nz)):
            lv.x[I] = 0.0
        ti.loop_config(serialize=True)
        for s in range(2 * (self.coarse_sweeps // 2)):
            for ii in range(nx * ny * nz):
                idx = ii if s % 2 == 0 else nx * ny * nz - 1 - ii
                I = ti.Vector([idx // (ny * nz), (idx // nz) % ny, idx % nz])
                lv.x[I] = (lv.b[I] + self._offdiag(lv, lv.x, I)) / lv.diag[I]

    @ti.func
    def _copy_cell(self, I, ctx: ti.template()):
        src, dst = ti.static(ctx)
        dst[I] = src[I]

    @ti.func
    def _copy(self, lv: ti.template(), src: ti.template(), dst: ti.template()):
        for_cells(lv.shape, lv.serial, self._copy_cell, ti.static((src, dst)))

    @ti.func
    def vcycle(self):
        """z = M^-1 r for the pressure solver's r and z (top-level loops: call it at the top
        level of a kernel)."""
        if ti.static(self._copy_r):
            self._copy(self.level0, self.ps.r, self.level0.b)
        for lvl in ti.static(self._down):
            self._smooth(self.levels[lvl], True)
            self._restrict_residual(self.levels[lvl], self.levels[lvl + 1], self.factors[lvl])
        self._coarse_solve(self.coarsest)
        for lvl in ti.static(self._up):
            self._prolong_add(self.levels[lvl], self.levels[lvl + 1], self.factors[lvl])
            self._smooth(self.levels[lvl], False)
        if ti.static(self._copy_z):
            self._copy(self.level0, self.level0.x, self.ps.z)

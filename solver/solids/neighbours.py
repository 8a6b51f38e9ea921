"""Neighbour search for particle contacts: a cell list rebuilt each collision step.

The domain box is cut into cells no smaller than the largest contact diameter, so every
particle touching particle i sits in i's cell or one of its 26 neighbours. A rebuild is a
counting sort, linear in the particle count: each particle's cell (parallel), a count per
cell, a prefix sum over cells, then the particles' indices into their cells' ranges. The
scatter runs on one thread, in index order, so each cell lists its particles in a fixed
order and the contact sums of a step repeat bit for bit (on any thread count); it is a
few ns per particle, against some hundred for the contacts. Periodic axes wrap; on an
axis of one or two cells the neighbour offsets that wrap onto the same cell are visited
once. Shared by DEM and CGHS.
"""
import numpy as np
import taichi as ti

f32, f64 = ti.f32, ti.f64


@ti.data_oriented
class CellList:
    def __init__(self, capacity: int, lo, hi, periodic, min_cell: float, serial: bool = False):
        self.lo = tuple(float(v) for v in lo)
        self.length = tuple(float(h) - float(l) for l, h in zip(lo, hi))
        self.periodic = tuple(bool(p) for p in periodic)
        if min_cell <= 0:
            raise ValueError(f"cell list: contact diameter {min_cell} must be positive")
        self.dims = tuple(max(1, int(np.floor(L / min_cell))) for L in self.length)
        for a in range(3):
            if self.periodic[a] and self.length[a] < 2.0 * min_cell:
                raise ValueError(f"periodic axis {'xyz'[a]}: length {self.length[a]:.4g} m is below twice the "
                                 f"contact diameter {min_cell:.4g} m (a particle would touch its own image)")
        self.size = tuple(L / n for L, n in zip(self.length, self.dims))
        self.n_cells = int(np.prod(self.dims))
        self.serial = bool(serial)     # few particles on the CPU: a loop's dispatch costs more than its work
        self.start = ti.field(ti.i32, shape=self.n_cells + 1)
        self.fill = ti.field(ti.i32, shape=self.n_cells)
        self.order = ti.field(ti.i32, shape=max(1, int(capacity)))
        self.cell = ti.field(ti.i32, shape=max(1, int(capacity)))

    @ti.func
    def coord(self, x):
        c = ti.Vector([0, 0, 0])
        for a in ti.static(range(3)):
            s = ti.cast(ti.floor((x[a] - self.lo[a]) / self.size[a]), ti.i32)
            if ti.static(self.periodic[a]):
                s = s % self.dims[a]
            c[a] = ti.min(ti.max(s, 0), self.dims[a] - 1)
        return c

    @ti.func
    def linear(self, c):
        return (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]

    @ti.func
    def neighbour(self, c, k):
        """Linear index of neighbour k (0..26: offsets -1, 0, 1 per axis) of cell c, or -1
        where it lies beyond a walled side or repeats a cell already visited (an axis of
        one or two periodic cells). A loop over k, not unrolled: one copy of the contact
        code per kernel compiles 27 times faster."""
        off = ti.Vector([k // 9 - 1, (k // 3) % 3 - 1, k % 3 - 1])
        ok = True
        m = ti.Vector([0, 0, 0])
        for a in ti.static(range(3)):
            if ti.static(self.periodic[a]):
                if ti.static(self.dims[a] == 1):
                    if off[a] != 0:
                        ok = False
                elif ti.static(self.dims[a] == 2):
                    if off[a] == -1:
                        ok = False
                m[a] = (c[a] + off[a] + self.dims[a]) % self.dims[a]
            else:
                s = c[a] + off[a]
                if s < 0 or s >= self.dims[a]:
                    ok = False
                m[a] = s
        res = -1
        if ok:
            res = self.linear(m)
        return res

    @ti.func
    def min_image(self, dx):
        """The separation vector wrapped to the nearest periodic image."""
        r = dx
        for a in ti.static(range(3)):
            if ti.static(self.periodic[a]):
                L = self.length[a]
                r[a] = dx[a] - L * ti.round(dx[a] / L)
        return r

    @ti.func
    def rebuild(self, x: ti.template(), alive: ti.template(), n):
        """The counting sort, as loops at the top of the calling kernel (a collision step is
        then one launch): counts, prefix sum (one thread), the serial scatter."""
        ti.loop_config(serialize=self.serial)
        for c in range(self.n_cells + 1):
            self.start[c] = 0
        ti.loop_config(serialize=self.serial)
        for p in range(n):
            if alive[p] >= 0:
                c = self.linear(self.coord(x[p]))
                self.cell[p] = c
                ti.atomic_add(self.start[c + 1], 1)
            else:
                self.cell[p] = -1
        ti.loop_config(serialize=True)
        for c in range(1, self.n_cells + 1):
            self.start[c] += self.start[c - 1]
        ti.loop_config(serialize=self.serial)
        for c in range(self.n_cells):
            self.fill[c] = self.start[c]
        ti.loop_config(serialize=True)
        for p in range(n):
            c = self.cell[p]
            if c >= 0:
                self.order[self.fill[c]] = p
                self.fill[c] += 1

    @ti.kernel
    def _build(self, x: ti.template(), alive: ti.template(), n: ti.i32):
        self.rebuild(x, alive, n)

    def build(self, x, alive, n: int):
        """Bin the first n particles (positions ``x``; ``alive[p] < 0`` marks a removed one)."""
        if n > self.order.shape[0]:
            raise RuntimeError(f"cell list holds {self.order.shape[0]} particles, asked for {n}")
        self._build(x, alive, n)

"""What the collision models (soft-sphere DEM, CGHS) share: particles as spheres in a box.

``ParticleBox`` is the base of ``solver.solids.dem.DEMEngine`` and
``solver.solids.cghs.CGHSEngine``. It holds the domain (box, periodic axes, the gas grid
whose faces are the walls when there is one), and gives their kernels:

* ``mass(p)``, ``radius(p)``: a parcel of w real particles is one sphere of ``w^(1/3) d``
  carrying their mass (coarse graining, physics.md 2b), its radius kept per particle in the
  subclass's scalar ``r`` (``_set_radii`` gives it to arrivals: a parcel's own weight, so
  a polydisperse bed of equal-mass parcels has spheres of its parcels' volumes);
* ``_wall(x, a, side)``: whether a wall bounds the particle at x on that side, and where.
  Without gas the box's planes on its non-periodic axes; with gas the faces of the
  particle's own gas cell that are walls or inlets (stair-step vessels);
* ``_wrap(x)``: periodic axes wrapped;
* ``_through_faces(x_old, x_new, v, m)``: a centre that crossed a face of its gas cell
  leaves through an outlet or is reflected by a wall (restitution ``e_wall``, the impulse
  counted in ``wall_impulse``);
* ``relax_overlaps``: particles moved apart along their lines of centres until no overlap
  exceeds a tolerance (a jittered start, a CGHS step's leftover overlaps), a Jacobi sweep
  of half the overlap per particle of a pair, all of it against a wall.

A subclass sets ``cells`` (a ``solver.solids.neighbours.CellList``) and ``prepare()``
before ``relax_overlaps`` is used.
"""
import math

import taichi as ti

from ..grid import INLET, OUTLET, WALL

f32, f64 = ti.f32, ti.f64


@ti.data_oriented
class ParticleBox:
    """Spheres of the parcels of ``store`` in the box ``lo``..``hi`` (module docstring)."""

    def _init_box(self, store, lo, hi, periodic, gravity, gas, interphase, W: float, e_wall: float):
        self.pc = store
        self.W = max(float(W), 1.0)
        self.lo = tuple(float(v) for v in lo)
        self.hi = tuple(float(v) for v in hi)
        self.periodic = tuple(bool(p) for p in periodic)
        self.gravity = tuple(float(v) for v in gravity)
        self.g = gas
        self.ip = interphase
        self.grid_walls = gas is not None
        self.e_wall = float(e_wall)
        self.cells = None
        self.removed_mass = ti.field(f64, shape=())
        self.removed_count = ti.field(ti.i32, shape=())
        self.max_speed = ti.field(f64, shape=())
        self.nonfinite = ti.field(ti.i32, shape=())
        self.wall_impulse = ti.Vector.field(3, f64, shape=())

    # ------------------------------------------------------------------ per particle
    @ti.func
    def mass(self, p):
        pc = self.pc
        return ti.cast(pc.w[p], f64) * ti.cast(pc.rho[p], f64) * (math.pi / 6.0) * ti.cast(pc.d[p], f64) ** 3

    @ti.func
    def radius(self, p):
        return ti.cast(self.r[p], f64)

    @ti.kernel
    def _set_radii(self, n: ti.i32):
        """The CGP radius 0.5 W^(1/3) d of particles that have none yet (new arrivals)."""
        pc = self.pc
        for p in range(n):
            if self.r[p] <= 0.0:
                self.r[p] = ti.cast(0.5 * ti.cast(pc.d[p], f64) * ti.pow(ti.max(ti.cast(pc.w[p], f64), 1.0), 1.0 / 3.0),
                                    f32)

    # ------------------------------------------------------------------ walls
    @ti.func
    def _wall(self, x, a: ti.template(), side: ti.template()):
        """Whether side ``side`` (0 low, 1 high) of axis a bounds the particle at x with a wall,
        and the plane's coordinate."""
        is_wall = False
        plane = 0.0
        if ti.static(self.grid_walls):
            g = self.g
            own = self.ip.own_cell(x)
            F = own
            if ti.static(side == 1):
                F[a] += 1
            Fw, inside = g.wrap_face(a, F)
            kind = g.face_kind[a][Fw]
            if kind == WALL or kind == INLET:
                is_wall = True
                plane = g.origin[a] + ti.cast(F[a], f64) * g.h[a]
        elif ti.static(not self.periodic[a]):
            is_wall = True
            plane = self.lo[a] if ti.static(side == 0) else self.hi[a]
        return is_wall, plane

    @ti.func
    def _wrap(self, x):
        y = x
        for b in ti.static(range(3)):
            if ti.static(self.periodic[b]):
                L = self.hi[b] - self.lo[b]
                if y[b] < self.lo[b]:
                    y[b] += L
                elif y[b] >= self.hi[b]:
                    y[b] -= L
        return y

    @ti.func
    def _through_faces(self, x_old, x_new, v, m):
        """A centre that crossed a face of its gas cell: out through an outlet (left = 1), or
        back from a wall it was driven through (placed on the wall's side, its normal
        velocity reversed with the wall restitution; the impulse counted)."""
        g = self.g
        x = x_new
        left = 0
        own = self.ip.own_cell(x_old)
        for a in ti.static(range(3)):
            s = ti.cast(ti.floor((x[a] - g.origin[a]) / g.h[a]), ti.i32)
            if s != own[a]:
                F = own
                if s > own[a]:
                    F[a] += 1
                Fw, inside = g.wrap_face(a, F)
                kind = g.face_kind[a][Fw]
                if kind == OUTLET:
                    left = 1
                elif kind == WALL or kind == INLET:
                    face = g.origin[a] + ti.cast(F[a], f64) * g.h[a]
                    x[a] = 2.0 * face - x[a]
                    vn = -self.e_wall * v[a]
                    self.wall_impulse[None][a] += m * (vn - v[a])
                    v[a] = vn
        return x, v, left

    # ------------------------------------------------------------------ overlaps
    @ti.kernel
    def _separation(self, n: ti.i32) -> ti.f64:
        """Per particle the displacement that removes half of each overlap with another
        particle (the partner moves the other half) and all of its overlap with a wall,
        along the line of centres (a Jacobi sweep, held in f32 by the store's ``keep_shift``);
        returns the largest overlap relative to the diameter."""
        pc = self.pc
        cl = self.cells
        worst = 0.0
        for i in range(n):
            dsp = ti.Vector([0.0, 0.0, 0.0])
            if pc.cell[i] >= 0:
                xi_p = pc.x[i]
                ri = self.radius(i)
                c = cl.coord(xi_p)
                for off in range(27):
                    nc = cl.neighbour(c, off)
                    if nc >= 0:
                        for s in range(cl.start[nc], cl.start[nc + 1]):
                            j = cl.order[s]
                            if j != i:
                                dx = cl.min_image(pc.x[j] - xi_p)
                                dist = dx.norm()
                                delta = ri + self.radius(j) - dist
                                if delta > 0.0 and dist > 0.0:
                                    dsp -= 0.5 * delta * dx / dist
                                    ti.atomic_max(worst, delta / (2.0 * ri))
                for a in ti.static(range(3)):
                    for side in ti.static(range(2)):
                        is_wall, plane = self._wall(xi_p, a, side)
                        if is_wall:
                            gap = xi_p[a] - plane if side == 0 else plane - xi_p[a]
                            if gap < ri:
                                dsp[a] += (ri - gap) if side == 0 else -(ri - gap)
                                ti.atomic_max(worst, (ri - gap) / (2.0 * ri))
            pc.keep_shift(i, dsp)
        return worst

    @ti.kernel
    def _displace(self, n: ti.i32):
        pc = self.pc
        for p in range(n):
            if pc.cell[p] >= 0:
                x = self._wrap(pc.x[p] + pc.kept_shift(p))
                for b in ti.static(range(3)):
                    if ti.static(not self.periodic[b]):
                        x[b] = ti.min(ti.max(x[b], self.lo[b]), self.hi[b])
                if ti.static(self.grid_walls):
                    Cw, inside = self.g.wrap_cell(self.ip.own_cell(x))
                    if self.g.fluid[Cw] == 0:
                        x = pc.x[p]
                pc.x[p] = x

    def relax_overlaps(self, tolerance: float = 1e-3, max_sweeps: int = 500) -> float:
        """Move particles apart along their lines of centres until no overlap exceeds
        ``tolerance`` diameters; returns the largest overlap left, in diameters."""
        if self.cells is None:
            self.prepare()
        n = self.pc.n
        worst = 0.0
        for _ in range(max_sweeps):
            self.cells.build(self.pc.x, self.pc.cell, n)
            worst = float(self._separation(n))
            if worst <= tolerance:
                break
            self._displace(n)
        self.pc.update_cells()
        return worst

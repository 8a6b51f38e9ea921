"""Coarse-grained hard spheres, CGHS (Lu, Li & Benyahia 2017 AIChE J. 63; Lu et al. 2014
Chem. Eng. Sci. 120; physics.md 2b): NETL's affordable collision-resolving solids model.

A parcel of W real particles is one coarse-grained particle (CGP), a sphere of
``W^(1/3) d`` with their mass; drag (and heat transfer) act on the real size times W
(``solver.interphase``, ``solver.solids.gas_at_particle``). Collisions are binary,
instantaneous impulses found within each collision step (time-driven hard sphere, TDHS):

1. free flight over the collision step h: ``v' = (v + h (D u_g + a)) / (1 + h D)``, the
   drag rate D the deposited one (the gas's implicit drag saw it), ``a`` gravity less the
   pressure-gradient force;
2. collision rounds on the cell list (``solver.solids.neighbours``, cells wider than the
   largest CGP by the travel of a step). In a round every particle picks the partner it reaches
   first within h: another CGP whose gap closes within h at their approach speed (now, if
   they overlap and approach), or a wall of its gas cell (``_wall``); ties go to the wall,
   then to the lower index. A pair that picked each other collides: a binary impulse with
   the CGP restitution e_cgp and Coulomb friction mu (sliding, or sticking with the
   contact point's tangential velocity brought to rest: tangential impulse
   ``min(mu J_n, 2/7 m_eff |g_t|)`` for solid spheres, Walton's model with zero
   tangential restitution), computed once for the pair by its lower index so the two
   sides cancel exactly. A CGP that picked a wall bounces off it (``e_wall``, mu). The
   earliest pair of any neighbourhood always picks itself, so every round resolves at
   least one collision; rounds repeat until none is left or ``max_rounds``. A collision
   at time t* of the step moves the pair as if it had happened then: the position gets
   ``t* (v_before - v_after)`` on top of ``h v_after``, so a binary collision's
   trajectory is exact;
3. positions: ``x' = x + h v' + shift``, periodic axes wrapped; a centre crossing a face
   of its gas cell leaves through an outlet (counted) or is reflected by a wall;
4. overlaps left (multi-particle contacts of a dense bed, where support travels through a
   chain of contacts that the rounds resolve one partner a round) are removed by moving each
   pair apart along its line of centres (``sweeps`` Jacobi sweeps, half the overlap to each
   of a pair, all of it against a wall), and a CGP so held back keeps no more velocity than
   it realised: per axis a velocity the displacement opposes is cut by displacement / h,
   never reversed nor raised (as MP-PIC's held parcels, ``solver.solids.mppic_correction``).
   The momentum cut is the support of the packing, counted as the stress impulse of the
   solids' force ledger (``take_impulses``).

The collision step keeps the largest relative travel of two CGPs in a step below
``travel`` times the smallest CGP diameter (so no pair passes through each other), and
sub-cycles the gas step when that is shorter.

Restitution (``cgp_restitution``): physics.md 2b's M1-M5 from the real particles' e_p at
weight W; M5 (default) keeps the collisional dissipation per unit volume,
``1 - e_cgp^2 = W^(1/3) (1 - e_p^2)``, and is floored at ``e_floor`` (with a warning from
the plant checks) once W^(1/3)(1 - e_p^2) leaves no positive answer. The spring column of
the table is for soft spheres: no stiffness here.

``CGHS`` is the solids model of a ``Model`` (``physics.solids_model: cghs``); it leaves the
drag rate at the end of the push and the mean non-drag acceleration (collisions included)
in the store for the next deposit, as DEM does. No solid stress: ``tau`` stays zero.
"""
import math

import numpy as np
import taichi as ti

from .. import runtime
from .cgp_scaling import cgp_restitution
from .gas_at_particle import GasAtParticle
from .neighbours import CellList
from .particle_box import ParticleBox

f32, f64 = ti.f32, ti.f64

SCALARS = ("cghs_wx", "cghs_wy", "cghs_wz", "cghs_r")   # angular velocity, CGP radius (0: not yet set)
NO_PARTNER = -1.0
WALL_CODE = -2.0        # a wall partner: WALL_CODE - (2 axis + side)


@ti.data_oriented
class CGHSEngine(ParticleBox):
    """Hard-sphere collisions, walls and free flight of the CGPs of ``store`` (module docstring).

    ``params``: ``solver.scene.CGHSParams``; ``lo``/``hi``/``periodic``: the box; ``gas``
    (GasFields) and ``interphase``: the gas cells' faces as walls and outlets (None: the
    box's planes). Without gas (``advance_free``) gravity is the only body force."""

    def __init__(self, store, params, lo, hi, periodic, gravity, gas=None, interphase=None):
        self.params = params
        self._init_box(store, lo, hi, periodic, gravity, gas, interphase, 1.0, params.e_wall)
        for name in SCALARS:
            store.register_scalar(name, 0.0)
        self.wx, self.wy, self.wz, self.r = (store.scalars[k] for k in SCALARS)
        self.e_pair = ti.field(f64, shape=())
        self.mu = ti.field(f64, shape=())            # fields, not constants: one compiled kernel for any value
        self.mu[None] = float(params.mu)
        self.max_rounds = int(params.max_rounds)
        self.travel = float(params.travel)
        self.sweeps = int(params.sweeps)
        self.support_impulse = ti.Vector.field(3, f64, shape=())     # momentum the projection's velocity cut took
        self.collisions = ti.field(ti.i64, shape=())        # binary collisions, pairs and walls, all steps
        self.left_approaching = ti.field(ti.i32, shape=())  # collision steps of the last advance whose rounds ran out
        self.W = 1.0
        self.floored = False
        self.cells_diameter = 0.0
        self.d_cgp_min = None
        self.collision_steps = 0
        self.rounds = 0             # collision rounds run, all steps
        self.prepared_n = -1
        self.coupling = None        # the solids model whose ``gas_at`` gives the gas forces (None: gravity only)
        self.extent = ti.field(f64, shape=2)
        if store.capacity >= 1 << 24:
            raise ValueError(f"CGHS: a parcel capacity of {store.capacity} is beyond 2^24 (partners are kept in f32)")
        self.serial = runtime.serial_loops(store.capacity)
        self.serial_pairs = runtime.serial_loops(8 * store.capacity)

    # ------------------------------------------------------------------ set-up
    def prepare(self, d_bound: float | None = None):
        """The CGP sizes present: the cell list, sized once for the largest CGP present or
        ``d_bound`` (the largest a solids inlet will bring), the smallest CGP for the
        collision step, the parcels' weight W for e_cgp."""
        n = self.pc.n
        d = self.pc.d.to_numpy()[:n].astype(float)
        w = self.pc.w.to_numpy()[:n].astype(float)
        if n == 0:
            d, w = np.array([1e-3]), np.array([1.0])
        self._set_radii(n)
        dc = np.cbrt(np.maximum(w, 1.0)) * d
        dc_max = max(float(dc.max()), float(d_bound or 0.0))
        self.d_cgp_min = float(dc.min())
        if self.cells is not None and dc_max > self.cells_diameter * (1.0 + 1e-6):
            # the compiled kernels hold the cell list they were built with
            raise RuntimeError(f"CGHS: a coarse-grained particle of {dc_max:.4g} m arrived, larger than the "
                               f"{self.cells_diameter:.4g} m the cell list was sized for at the start")
        if self.cells is None:
            self.cells = CellList(self.pc.capacity, self.lo, self.hi, self.periodic,
                                  (1.0 + 1.05 * self.travel) * dc_max, self.serial)
            self.dirty = ti.field(ti.i32, shape=self.cells.n_cells)     # cells whose particles a round changed
            self.cells_diameter = dc_max
        # one W for the restitution: the parcels' mass-weighted mean weight
        m = np.maximum(w, 1.0) * d ** 3
        self.W = float((np.maximum(w, 1.0) * m).sum() / m.sum())
        p = self.params
        e, self.floored = cgp_restitution(p.scaling, self.W, p.e_p, p.e_cgp, p.e_floor)
        self.e_pair[None] = e
        self.prepared_n = n

    def has_gas(self) -> bool:
        return self.coupling is not None

    @ti.func
    def omega(self, p):
        return ti.Vector([ti.cast(self.wx[p], f64), ti.cast(self.wy[p], f64), ti.cast(self.wz[p], f64)])

    @ti.func
    def _set_omega(self, p, w):
        self.wx[p] = ti.cast(w[0], f32)
        self.wy[p] = ti.cast(w[1], f32)
        self.wz[p] = ti.cast(w[2], f32)

    # ------------------------------------------------------------------ kernels
    @ti.kernel
    def _sizes(self, n: ti.i32):
        """The smallest and largest CGP diameters present, into ``extent``."""
        self.extent[0] = 1e30
        self.extent[1] = 0.0
        for p in range(n):
            if self.pc.cell[p] >= 0:
                ti.atomic_min(self.extent[0], 2.0 * self.radius(p))
                ti.atomic_max(self.extent[1], 2.0 * self.radius(p))

    @ti.kernel
    def _fastest(self, n: ti.i32) -> ti.f64:
        top = 0.0
        for p in range(n):
            if self.pc.cell[p] >= 0:
                ti.atomic_max(top, ti.cast(self.pc.v[p], f64).norm())
        return top

    @ti.func
    def _start(self, p):
        """Where particle p's straight path over the step starts: its position plus the shift
        of the collisions it had this step (``x + shift + t v`` after the last of them)."""
        return self.pc.x[p] + ti.cast(self.pc.scratch_v[p], f64)

    @ti.func
    def _approach(self, a, b, h):
        """For the pair a < b: (contact time within the step or h + 1 for none, unit normal
        a -> b, approach speed). Computed from (a, b) in that order, the same for both."""
        pc = self.pc
        dx = self.cells.min_image(self._start(b) - self._start(a))
        dist = dx.norm()
        t = h + 1.0
        nrm = ti.Vector([0.0, 0.0, 1.0])
        vn = 0.0
        if dist > 0.0:
            nrm = dx / dist
            vn = (ti.cast(pc.v[a], f64) - ti.cast(pc.v[b], f64)).dot(nrm)
            if vn > 0.0:
                gap = ti.max(dist - self.radius(a) - self.radius(b), 0.0)
                if gap <= vn * h:
                    t = gap / vn
        return t, nrm, vn

    @ti.func
    def _wall_approach(self, p, a: ti.template(), side: ti.template(), h):
        """(contact time within the step or h + 1, approach speed) of particle p with the wall
        on side ``side`` of axis a, where there is one."""
        pc = self.pc
        x = self._start(p)
        t = h + 1.0
        vn = 0.0
        is_wall, plane = self._wall(x, a, side)
        if is_wall:
            va = ti.cast(pc.v[p][a], f64)
            vn = -va if ti.static(side == 0) else va
            if vn > 0.0:
                gap = (x[a] - plane if ti.static(side == 0) else plane - x[a]) - self.radius(p)
                gap = ti.max(gap, 0.0)
                if gap <= vn * h:
                    t = gap / vn
        return t, vn

    @ti.kernel
    def _free_flight(self, n: ti.i32, h: ti.f64, inv_dt: ti.f64):
        """Drag (semi-implicit, the deposited rate), gravity and the pressure gradient over h;
        the step's mean non-drag acceleration summed into ``acc``; the shifts cleared."""
        pc = self.pc
        grav = ti.Vector([self.gravity[0], self.gravity[1], self.gravity[2]], dt=f64)
        ti.loop_config(serialize=self.serial)
        for p in range(n):
            pc.scratch_v[p] = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            if pc.cell[p] >= 0:
                v = ti.cast(pc.v[p], f64)
                acc = grav
                if ti.static(self.has_gas()):
                    ug, a, rate = self.coupling.gas_at(p)
                    acc = ti.cast(a, f64)
                    D = ti.cast(pc.drag_rate[p], f64)
                    v = (v + h * (D * ti.cast(ug, f64) + acc)) / (1.0 + h * D)
                else:
                    v = v + h * acc
                if not (ti.abs(v).max() < 1e30):
                    self.nonfinite[None] += 1
                    v = ti.Vector([0.0, 0.0, 0.0])
                pc.v[p] = ti.cast(v, f32)
                pc.acc[p] += ti.cast(acc * (h * inv_dt), f32)

    @ti.kernel
    def _round(self, n: ti.i32, h: ti.f64, inv_dt: ti.f64, first: ti.i32, reach: ti.f64) -> ti.i32:
        """One collision round: every particle picks its first partner within h (into the
        store's ``scratch_i``), then each mutual pair and each wall pick collides. After the
        first round only particles near one the last round changed (a ``dirty`` cell
        among their 27) look again: elsewhere nothing changed, and nothing was picked
        that did not collide. ``reach``: no pair farther apart than this can meet in h."""
        pc = self.pc
        cl = self.cells
        ti.loop_config(serialize=self.serial_pairs)
        for i in range(n):
            best = NO_PARTNER
            if pc.cell[i] >= 0:
                best_t = h
                best_j = -1
                c = cl.coord(pc.x[i])
                look = first
                if first == 0:
                    for off in range(27):
                        nc = cl.neighbour(c, off)
                        if nc >= 0:
                            look |= self.dirty[nc]
                if look != 0:
                    xi = pc.x[i]
                    for off in range(27):
                        nc = cl.neighbour(c, off)
                        if nc >= 0:
                            for s in range(cl.start[nc], cl.start[nc + 1]):
                                j = cl.order[s]
                                dx = cl.min_image(pc.x[j] - xi)
                                if j != i and dx.norm_sqr() < reach * reach:
                                    t, nrm, vn = self._approach(ti.min(i, j), ti.max(i, j), h)
                                    if t < best_t or (t == best_t and t <= h and (best_j < 0 or j < best_j)):
                                        best_t = t
                                        best_j = j
                if best_j >= 0:
                    best = ti.cast(best_j, f64)
                for a in ti.static(range(3)):
                    for side in ti.static(range(2)):
                        tw, vw = self._wall_approach(i, a, side, h)
                        if tw <= best_t:
                            best_t = tw
                            best = WALL_CODE - (2 * a + side)
            pc.scratch_i[i] = ti.cast(best, ti.i32)
        ti.loop_config(serialize=self.serial)
        for c in range(cl.n_cells):
            self.dirty[c] = 0
        hits = 0
        ti.loop_config(serialize=self.serial_pairs)
        for i in range(n):
            code = pc.scratch_i[i]
            if code >= 0:
                j = code
                if j > i and pc.scratch_i[j] == i:
                    self._pair_impulse(i, j, h, inv_dt)
                    hits += 1
            elif code <= ti.cast(WALL_CODE, ti.i32):
                k = ti.cast(WALL_CODE, ti.i32) - code
                for a in ti.static(range(3)):
                    for side in ti.static(range(2)):
                        if k == 2 * a + side:
                            self._wall_impulse(i, a, side, h, inv_dt)
                hits += 1
        self.collisions[None] += hits
        return hits

    @ti.func
    def _pair_impulse(self, a, b, h, inv_dt):
        pc = self.pc
        t, nrm, vn = self._approach(a, b, h)
        ra, rb = self.radius(a), self.radius(b)
        ma, mb = self.mass(a), self.mass(b)
        m_eff = 1.0 / (1.0 / ma + 1.0 / mb)
        va, vb = ti.cast(pc.v[a], f64), ti.cast(pc.v[b], f64)
        wa, wb = self.omega(a), self.omega(b)
        g = va - vb + (ra * wa + rb * wb).cross(nrm)       # contact point of a against b's
        gn = g.dot(nrm)
        gt = g - gn * nrm
        jn = (1.0 + self.e_pair[None]) * m_eff * vn
        P = -jn * nrm                                      # impulse on a
        gt_norm = gt.norm()
        if gt_norm > 0.0:
            jt = ti.min(self.mu[None] * jn, 2.0 / 7.0 * m_eff * gt_norm)
            P -= jt * gt / gt_norm
        dva, dvb = P / ma, -P / mb
        self._apply(a, dva, ra * nrm.cross(P) / (0.4 * ma * ra * ra), t, inv_dt)
        self._apply(b, dvb, rb * nrm.cross(P) / (0.4 * mb * rb * rb), t, inv_dt)

    @ti.func
    def _wall_impulse(self, p, a: ti.template(), side: ti.template(), h, inv_dt):
        pc = self.pc
        t, vn = self._wall_approach(p, a, side, h)
        if t <= h:
            r = self.radius(p)
            m = self.mass(p)
            nrm = ti.Vector([0.0, 0.0, 0.0])
            nrm[a] = -1.0 if ti.static(side == 0) else 1.0      # from the particle to the wall
            v = ti.cast(pc.v[p], f64)
            g = v + r * self.omega(p).cross(nrm)
            gt = g - g.dot(nrm) * nrm
            jn = (1.0 + self.e_wall) * m * vn
            P = -jn * nrm
            gt_norm = gt.norm()
            if gt_norm > 0.0:
                jt = ti.min(self.mu[None] * jn, 2.0 / 7.0 * m * gt_norm)
                P -= jt * gt / gt_norm
            self.wall_impulse[None] += P
            self._apply(p, P / m, r * nrm.cross(P) / (0.4 * m * r * r), t, inv_dt)

    @ti.func
    def _apply(self, p, dv, dw, t, inv_dt):
        """Velocity and spin changed by a collision at time t of the step: the position shift
        keeps the part of the step before the collision on the old velocity."""
        pc = self.pc
        pc.v[p] = ti.cast(ti.cast(pc.v[p], f64) + dv, f32)
        self._set_omega(p, self.omega(p) + dw)
        pc.scratch_v[p] -= ti.cast(t * dv, f32)
        pc.acc[p] += ti.cast(dv * inv_dt, f32)
        self.dirty[self.cells.cell[p]] = 1

    @ti.kernel
    def _move(self, n: ti.i32, h: ti.f64):
        pc = self.pc
        ti.loop_config(serialize=self.serial)
        for p in range(n):
            if pc.cell[p] >= 0:
                v = ti.cast(pc.v[p], f64)
                x_start = pc.x[p]
                x = self._wrap(x_start + h * v + ti.cast(pc.scratch_v[p], f64))
                pc.scratch_v[p] = ti.Vector([0.0, 0.0, 0.0], dt=f32)     # from here: the projection's displacement
                left = 0
                m = self.mass(p)
                if ti.static(self.grid_walls):
                    x, v, left = self._through_faces(x_start, x, v, m)
                else:
                    for b in ti.static(range(3)):
                        if ti.static(not self.periodic[b]):
                            r = self.radius(p)
                            if x[b] < self.lo[b] + r and v[b] < 0.0 or x[b] > self.hi[b] - r and v[b] > 0.0:
                                vn = -self.e_wall * v[b]
                                self.wall_impulse[None][b] += m * (vn - v[b])
                                v[b] = vn
                            x[b] = ti.min(ti.max(x[b], self.lo[b]), self.hi[b])
                if left == 1:
                    pc.cell[p] = -1
                    self.removed_mass[None] += m
                    self.removed_count[None] += 1
                else:
                    pc.x[p] = x
                    pc.v[p] = ti.cast(v, f32)
                    ti.atomic_max(self.max_speed[None], v.norm())

    @ti.kernel
    def _project(self, n: ti.i32):
        """The separation sweep's displacements (``ParcelStore.kept_shift``) applied, and summed in
        ``scratch_v``; none that would put a centre in a solid cell."""
        pc = self.pc
        ti.loop_config(serialize=self.serial)
        for p in range(n):
            if pc.cell[p] >= 0:
                dsp = pc.kept_shift(p)
                x = self._wrap(pc.x[p] + dsp)
                for b in ti.static(range(3)):
                    if ti.static(not self.periodic[b]):
                        x[b] = ti.min(ti.max(x[b], self.lo[b]), self.hi[b])
                ok = True
                if ti.static(self.grid_walls):
                    Cw, inside = self.g.wrap_cell(self.ip.own_cell(x))
                    if self.g.fluid[Cw] == 0:
                        ok = False
                if ok:
                    pc.x[p] = x
                    pc.scratch_v[p] += ti.cast(dsp, f32)

    @ti.kernel
    def _keep_realised(self, n: ti.i32, h: ti.f64, inv_dt: ti.f64):
        """A CGP the projection held back keeps no more velocity than it realised: per axis,
        a velocity the displacement opposes is cut by displacement / h (to zero at most, never
        reversed, never raised). The momentum cut is the support the packing gave
        (``support_impulse``), and part of the step's non-drag acceleration."""
        pc = self.pc
        ti.loop_config(serialize=self.serial)
        for p in range(n):
            if pc.cell[p] >= 0:
                v = ti.cast(pc.v[p], f64)
                back = ti.cast(pc.scratch_v[p], f64) / h
                dv = ti.Vector([0.0, 0.0, 0.0])
                for a in ti.static(range(3)):
                    if v[a] * back[a] < 0.0:
                        dv[a] = -ti.math.sign(v[a]) * ti.min(ti.abs(back[a]), ti.abs(v[a]))
                if dv.norm_sqr() > 0.0:
                    pc.v[p] = ti.cast(v + dv, f32)
                    pc.acc[p] += ti.cast(dv * inv_dt, f32)
                    self.support_impulse[None] += self.mass(p) * dv

    @ti.kernel
    def _clear_acc(self, n: ti.i32):
        for p in range(n):
            self.pc.acc[p] = ti.Vector([0.0, 0.0, 0.0], dt=f32)

    # ------------------------------------------------------------------ stepping
    def step_length(self, dt: float) -> tuple[int, float, float]:
        """(sub-steps, their length, the speed bound used) for a gas step dt: the relative travel of two CGPs at
        twice the fastest speed (plus what gravity adds over dt) below ``travel`` times the
        smallest CGP diameter."""
        v = float(self._fastest(self.pc.n)) + math.sqrt(sum(g * g for g in self.gravity)) * dt
        h_max = self.travel * self.d_cgp_min / max(2.0 * v, 1e-12)
        n_sub = max(1, int(math.ceil(dt / h_max - 1e-9)))
        return n_sub, dt / n_sub, v

    def advance(self, dt: float) -> int:
        """Collision steps over dt, the gas forces from ``coupling`` (None: gravity only).
        Returns the number of collision steps."""
        n = self.pc.n
        if self.d_cgp_min is None:
            self.prepare()
        elif n != self.prepared_n:           # parcels arrived or left: a larger CGP needs larger cells
            self._set_radii(n)
            self._sizes(n)
            lo, hi = (float(v) for v in self.extent.to_numpy())
            if hi > self.cells_diameter:
                self.prepare()
            elif n:
                self.d_cgp_min = min(self.d_cgp_min, lo)
            self.prepared_n = n
        n_sub, h, v_fast = self.step_length(dt)
        self.max_speed[None] = 0.0
        self.left_approaching[None] = 0
        self._clear_acc(n)
        inv_dt = 1.0 / dt
        cl = self.cells
        cl.build(self.pc.x, self.pc.cell, n)
        for _ in range(n_sub):
            self._free_flight(n, h, inv_dt)
            reach = self.cells_diameter + 2.0 * v_fast * h
            for r in range(self.max_rounds):
                self.rounds += 1
                if self._round(n, h, inv_dt, 1 if r == 0 else 0, reach) == 0:
                    break
            else:
                self.left_approaching[None] += 1
            self._move(n, h)
            cl.build(self.pc.x, self.pc.cell, n)
            for _ in range(self.sweeps):
                self._separation(n)
                self._project(n)
            self._keep_realised(n, h, inv_dt)
        self.collision_steps += n_sub
        return n_sub

    def advance_free(self, dt: float) -> int:
        """``advance`` of an engine made without gas: gravity only (tests, granular flows)."""
        return self.advance(dt)


@ti.data_oriented
class CGHS(GasAtParticle):
    """The CGHS solids model of a ``Model``: per gas step, collision steps with the gas's
    forces interpolated at each (module docstring)."""

    name = "cghs"

    def __init__(self, scene, gas, parcels, interphase):
        self.scene = scene
        self.g = gas
        self.pc = parcels
        self.ip = interphase
        grid = scene.grid
        self.engine = CGHSEngine(parcels, scene.physics.cghs, grid.origin, grid.upper, grid.periodic,
                                 scene.physics.gravity, gas=gas, interphase=interphase)
        self._init_gas_coupling(scene, gas)
        self.engine.coupling = self
        self.tau = ti.field(f64, shape=gas.shape)          # no solid stress: zero
        e = self.engine
        self.removed_mass = e.removed_mass
        self.removed_count = e.removed_count
        self.max_speed = e.max_speed
        self.max_travel = ti.field(f64, shape=())
        self.nonfinite = e.nonfinite
        self.wall_impulse = e.wall_impulse
        self.stress_impulse = e.support_impulse            # the projection's velocity cuts
        self.packing = None
        self.projection = None
        self.phase_timer = None

    @property
    def collision_steps(self) -> int:
        return self.engine.collision_steps

    def compute_stress(self):
        pass

    def start(self):
        """Before the first step: the cell list sized for the largest CGP of the bed or of a
        solids inlet (whose parcels carry the bed's mean parcel mass,
        ``solver.parcels.solids_flow.parcel_mass_kg``), the initial bed's overlaps relaxed."""
        from ..parcels.solids_flow import parcel_mass_kg
        pc, scene = self.pc, self.scene
        m0 = pc.mass_kg() / pc.n if pc.n else 0.0
        bound = 0.0
        for inlet in scene.solids_inlets:
            mat = scene.material(inlet.material)
            m = parcel_mass_kg(scene, mat, m0)
            bound = max(bound, (6.0 * m / (math.pi * mat.density_kg_m3)) ** (1.0 / 3.0))
        self.engine.prepare(bound or None)
        self.engine.relax_overlaps()

    @ti.kernel
    def _finish(self, n: ti.i32, dt: ti.f64):
        """The drag rate for the next deposit, at the particles' new state; the travel."""
        pc = self.pc
        hmin = ti.static(self.g.travel_h)
        for p in range(n):
            if pc.cell[p] >= 0:
                ug, acc, rate = self.gas_at(p)
                pc.drag_rate[p] = rate
                ti.atomic_max(self.max_travel[None], ti.cast(pc.v[p], f64).norm() * dt / hmin)

    def push(self, dt: float):
        """The gas step's parcel update: collision steps over dt, then the next drag rate."""
        e = self.engine
        n = self.pc.n
        e.nonfinite[None] = 0
        self.max_travel[None] = 0.0
        if n == 0:
            self.max_speed[None] = 0.0
            return
        e.advance(dt)
        self._finish(n, dt)

    def correct(self, dt: float):
        pass

    @ti.kernel
    def _prime(self, n: ti.i32):
        for p in range(n):
            if self.pc.cell[p] >= 0:
                ug, acc, rate = self.gas_at(p)
                self.pc.drag_rate[p] = rate

    def prime_drag(self, n: int):
        """D_p for the first step, from the initial gas state (as MP-PIC's)."""
        if n:
            self._prime(n)

    def take_impulses(self):
        """(wall, support) momentum given to the solids since the last call: wall bounces,
        and the velocity the overlap projection cut (a packed bed's contacts carrying it)."""
        w = self.wall_impulse.to_numpy().astype(float)
        s = self.stress_impulse.to_numpy().astype(float)
        self.wall_impulse.fill(0.0)
        self.stress_impulse.fill(0.0)
        return w, s

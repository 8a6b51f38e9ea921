"""Soft-sphere DEM (Cundall & Strack 1979; physics.md 2c): the fine reference.

``DEMEngine`` moves the particles of a ``ParcelStore`` by their contacts, gravity and
(optionally) the gas, in collision steps of ``dt_c <= t_c / steps_per_collision``:

1. the cell list (``solver.solids.neighbours``) is rebuilt from the positions;
2. per particle, a gather over its 27 neighbour cells sums the contact forces and torques
   of the ``ContactLaw`` (``solver.solids.contact_laws``) and the walls'. Each particle
   computes its side of a contact itself from the same numbers negated, so the pair's
   forces cancel exactly and no atomics are needed (a run repeats bit for bit). The
   tangential spring of each contact (its history) is kept per particle in
   ``MAX_CONTACTS`` slots keyed by the partner's persistent id (walls have ids of their
   own), so it survives the store's sort;
3. semi-implicit update: ``v' = (v + dt (D u_g + a + F_c / m)) / (1 + dt D)``, the drag
   rate D and gas velocity u_g held over the gas step (zero without gas), ``a`` gravity
   less the pressure-gradient force; ``omega' = omega + dt T / I`` (I = m d^2 / 10);
   ``x' = x + dt v'`` (symplectic Euler), periodic axes wrapped.

Walls: without gas, the planes of the box on its non-periodic axes; with gas, the faces of
a particle's gas cell that are walls or inlets (stair-step vessels: a particle touches the
walls of its own cell; cells wider than a particle make that every wall it can reach but
at re-entrant corners). A particle whose centre crosses an outlet face leaves (counted).
The walls, outlets, sizes and overlap relaxation are those shared with CGHS
(``solver.solids.particle_box``); the gas at a particle is ``solver.solids.gas_at_particle``'s.

A parcel of W > 1 real particles is a sphere of ``W^(1/3) d`` for its contacts, with the
stiffness and restitution of the coarse-graining model (``contact_laws.scaled_contact``,
M1-M4); drag and the deposit use the real size (``solver.interphase``).

``DEM`` is the solids model of a ``Model`` (``physics.solids_model: dem``): once per gas
step it interpolates the gas to the particles as MP-PIC does (drag law, pressure
gradient), sub-cycles the collision steps over the gas step, and leaves the drag rate and
the mean non-drag acceleration (contacts included) for the next deposit, so the gas's
implicit drag sees the particles' response to the forces they felt. No solid stress: its
``tau`` stays zero; ``correct`` does nothing.
"""
import math

import numpy as np
import taichi as ti

from .. import runtime
from .contact_laws import ContactLaw
from .neighbours import CellList
from .gas_at_particle import GasAtParticle
from .particle_box import ParticleBox

f32, f64 = ti.f32, ti.f64

MAX_CONTACTS = 16          # tangential-history slots per particle (12 touching equal spheres + walls)
WALL_ID = 1 << 28          # partner ids of walls: WALL_ID + 2 axis + side
SCALARS = ("dem_id", "dem_wx", "dem_wy", "dem_wz", "dem_r")   # per-particle, sorted and saved with the store


@ti.data_oriented
class DEMEngine(ParticleBox):
    """Contacts, walls and the collision-step update of the particles of ``store``.

    ``lo``/``hi``/``periodic``: the domain box; ``gas``: the ``GasFields`` whose cell faces are
    the walls (None: the box's planes); ``interphase``: for the gas cell of a particle.
    ``W``: the real particles per parcel the contact law scales for (each parcel's sphere is
    ``w^(1/3) d`` by its own weight w); ``arrivals``: ``(d_max, d_min, m_min)``, the largest
    and smallest contact diameters and the lightest parcel a solids inlet will bring (the
    cell list and the collision step are sized for them at the start)."""

    def __init__(self, store, params, lo, hi, periodic, gravity, gas=None, interphase=None, W: float = 1.0,
                 arrivals: tuple | None = None):
        self.params = params
        self.law = ContactLaw(params, W)
        self._init_box(store, lo, hi, periodic, gravity, gas, interphase, W, self.law.e_wall)
        for name in SCALARS:
            store.register_scalar(name, -1.0 if name == "dem_id" else 0.0)
        self.pid = store.scalars["dem_id"]
        self.wx, self.wy, self.wz, self.r = (store.scalars[k] for k in SCALARS[1:])
        cap = store.capacity
        self.arrivals = arrivals
        self.id_renumbers = 0       # times the ids were given afresh (the tangential springs restarted)
        # two buffers (read the last step's, write this one's), by particle id and slot
        self.hist_id = ti.field(ti.i32, shape=(2, cap, MAX_CONTACTS))
        self.hist_xi = ti.Vector.field(3, f32, shape=(2, cap, MAX_CONTACTS))
        self.cur = 0
        self.hist_id.fill(-1)
        self.force = ti.Vector.field(3, f64, shape=cap)
        self.torque = ti.Vector.field(3, f64, shape=cap)
        self.ug = ti.Vector.field(3, f32, shape=cap)          # gas velocity at the particle, held
        self.acc_gas = ti.Vector.field(3, f32, shape=cap)     # gravity less the pressure-gradient force
        self.acc_sum = ti.Vector.field(3, f64, shape=cap)     # contact acceleration summed over a gas step
        self.next_id = ti.field(ti.i32, shape=())
        self.id_overflow = ti.field(ti.i32, shape=())
        self.overflow = ti.field(ti.i32, shape=())            # contacts beyond MAX_CONTACTS (no history)
        self.pid_capacity = cap
        if cap >= 1 << 24:
            raise ValueError(f"DEM: a parcel capacity of {cap} is beyond 2^24 (ids are kept in f32)")
        self.dt_collision = None
        # on the CPU a parallel loop's dispatch (~0.1 ms on 2 cores) outweighs the work of a
        # few thousand particles: the light loops run on one thread up to the grid loops'
        # limit, the contact gather up to an eighth of it (``runtime.serial_loops``)
        self.serial = runtime.serial_loops(cap)
        self.serial_forces = runtime.serial_loops(8 * cap)

    # ------------------------------------------------------------------ set-up
    def prepare(self):
        """Before the first step: each particle's contact radius, the cell list sized for the
        largest sphere present or arriving, the collision step for the smallest and lightest,
        ids for particles that have none (after a resumed run's load, beyond those it holds)."""
        n = self.pc.n
        d = self.pc.d.to_numpy()[:n].astype(float)
        w = self.pc.w.to_numpy()[:n].astype(float)
        rho = self.pc.rho.to_numpy()[:n].astype(float)
        dc = np.cbrt(np.maximum(w, 1.0)) * d
        m = w * rho * math.pi / 6.0 * d ** 3
        dc_max, dc_min, m_min = (float(dc.max()), float(dc.min()), float(m.min())) if n else (1e-3, 1e-3, 1e-6)
        if self.arrivals is not None:
            a_max, a_min, a_m = self.arrivals
            dc_max, dc_min, m_min = max(dc_max, a_max), min(dc_min, a_min), min(m_min, a_m)
        if self.cells is not None and dc_max > self.cells_diameter * (1.0 + 1e-6):
            # the compiled kernels hold the cell list they were built with
            raise RuntimeError(f"DEM: a particle of contact diameter {dc_max:.4g} m, larger than the "
                               f"{self.cells_diameter:.4g} m the cell list was sized for at the start")
        if self.cells is None:
            self.cells = CellList(self.pc.capacity, self.lo, self.hi, self.periodic, dc_max, self.serial)
            self.cells_diameter = dc_max
        r = 0.5 * dc_min
        tc = min(self.law.collision_time(0.5 * m_min, 0.5 * r), self.law.collision_time(m_min, r))
        self.collision_time = tc
        self.dt_collision = tc / float(self.params.steps_per_collision)
        self._continue_ids(n)

    def _continue_ids(self, n: int):
        """New ids start beyond every id present (a loaded state brings its own), then
        arrivals without one get theirs."""
        ids = self.pid.to_numpy()[:n]
        if n and ids.max() >= 0:
            self.next_id[None] = max(int(self.next_id[None]), int(ids.max()) + 1)
        self.admit(n)

    def after_load(self):
        """After the store was loaded from a state (a resumed run, ``--init-from``, a retry):
        the radii again from each parcel's d and w (a state written before they were kept has
        none), the ids continued beyond the loaded ones."""
        self.r.fill(0.0)
        self._continue_ids(self.pc.n)

    def admit(self, n: int):
        """Contact radius and id for the particles that have none (a solids inlet's arrivals).
        When the id range (the store's capacity) is spent, every particle present is numbered
        afresh and the tangential springs restart (a contact rebuilds its spring within its
        own duration): counted in ``id_renumbers``."""
        self._set_radii(n)
        self._assign_ids(n)
        if self.id_overflow[None]:
            ids = np.full(self.pc.capacity, -1.0, dtype=np.float32)
            ids[:n] = np.arange(n, dtype=np.float32)
            self.pid.from_numpy(ids)
            self.hist_id.fill(-1)
            self.next_id[None] = n
            self.id_overflow[None] = 0
            self.id_renumbers += 1

    @ti.kernel
    def _assign_ids(self, n: ti.i32):
        ti.loop_config(serialize=True)
        for p in range(n):
            if self.pid[p] < 0.0:
                if self.next_id[None] >= self.pid_capacity:
                    self.id_overflow[None] = 1
                else:
                    self.pid[p] = ti.cast(self.next_id[None], f32)
                    self.next_id[None] += 1

    # ------------------------------------------------------------------ kernels
    @ti.func
    def omega(self, p):
        return ti.Vector([ti.cast(self.wx[p], f64), ti.cast(self.wy[p], f64), ti.cast(self.wz[p], f64)])

    @ti.func
    def _history(self, b, I, J):
        """The tangential spring of particle (id) I's contact with J in buffer b, zero if new."""
        xi = ti.Vector([0.0, 0.0, 0.0])
        for s in range(MAX_CONTACTS):
            if self.hist_id[b, I, s] == J:
                xi = ti.cast(self.hist_xi[b, I, s], f64)
        return xi

    @ti.func
    def _record(self, b, I, k, J, xi):
        """Keep contact J's tangential spring in slot k of particle (id) I's buffer b; the
        next free slot (a contact beyond ``MAX_CONTACTS`` is counted and keeps no history)."""
        kn = k
        if k < MAX_CONTACTS:
            self.hist_id[b, I, k] = J
            self.hist_xi[b, I, k] = ti.cast(xi, f32)
            kn = k + 1
        else:
            self.overflow[None] += 1
        return kn

    @ti.func
    def _contact(self, delta, n, vrel, xi_old, m_eff, r_eff, dt, wall: ti.template()):
        vn = vrel.dot(n)
        vt = vrel - vn * n
        xi = xi_old - xi_old.dot(n) * n + vt * dt      # the old spring turned into the tangent plane
        return self.law.force(delta, n, vn, vt, xi, m_eff, r_eff, wall)

    @ti.kernel
    def _step(self, n: ti.i32, dt: ti.f64, b_old: ti.i32):
        """One collision step, one launch: the cell list, the contact forces (histories read
        from buffer ``b_old``, written to the other), the update."""
        self.cells.rebuild(self.pc.x, self.pc.cell, n)
        self._forces(n, dt, b_old)
        self._integrate(n, dt)

    @ti.kernel
    def _contacts_only(self, n: ti.i32, dt: ti.f64, b_old: ti.i32):
        self._forces(n, dt, b_old)

    @ti.func
    def _forces(self, n, dt, b_old):
        b_new = 1 - b_old
        pc = self.pc
        cl = self.cells
        ti.loop_config(serialize=self.serial_forces)
        for i in range(n):
            F = ti.Vector([0.0, 0.0, 0.0])
            T = ti.Vector([0.0, 0.0, 0.0])
            if pc.cell[i] >= 0:
                I = ti.cast(self.pid[i], ti.i32)
                xi_p = pc.x[i]
                vi = ti.cast(pc.v[i], f64)
                wi = self.omega(i)
                ri = self.radius(i)
                mi = self.mass(i)
                k = 0
                for s in range(MAX_CONTACTS):
                    self.hist_id[b_new, I, s] = -1
                c = cl.coord(xi_p)
                for off in range(27):
                    nc = cl.neighbour(c, off)
                    if nc >= 0:
                        for s in range(cl.start[nc], cl.start[nc + 1]):
                            j = cl.order[s]
                            if j != i:
                                rj = self.radius(j)
                                dx = cl.min_image(pc.x[j] - xi_p)
                                dist2 = dx.norm_sqr()
                                rsum = ri + rj
                                if dist2 < rsum * rsum and dist2 > 0.0:
                                    dist = ti.sqrt(dist2)
                                    nrm = dx / dist
                                    mj = self.mass(j)
                                    wj = self.omega(j)
                                    vrel = vi - ti.cast(pc.v[j], f64) + (ri * wi + rj * wj).cross(nrm)
                                    J = ti.cast(self.pid[j], ti.i32)
                                    m_eff = 1.0 / (1.0 / mi + 1.0 / mj)
                                    r_eff = 1.0 / (1.0 / ri + 1.0 / rj)
                                    fc, xi = self._contact(rsum - dist, nrm, vrel, self._history(b_old, I, J),
                                                           m_eff, r_eff, dt, False)
                                    F += fc
                                    T += ri * nrm.cross(fc)
                                    k = self._record(b_new, I, k, J, xi)
                # walls
                for a in ti.static(range(3)):
                    for side in ti.static(range(2)):
                        is_wall, plane = self._wall(xi_p, a, side)
                        if is_wall:
                            gap = xi_p[a] - plane if side == 0 else plane - xi_p[a]
                            if gap < ri:
                                nrm = ti.Vector([0.0, 0.0, 0.0])
                                nrm[a] = -1.0 if side == 0 else 1.0
                                vrel = vi + ri * wi.cross(nrm)
                                Jw = WALL_ID + 2 * a + side
                                fc, xi = self._contact(ri - gap, nrm, vrel, self._history(b_old, I, Jw), mi, ri,
                                                       dt, True)
                                F += fc
                                T += ri * nrm.cross(fc)
                                k = self._record(b_new, I, k, Jw, xi)
            self.force[i] = F
            self.torque[i] = T

    @ti.func
    def _integrate(self, n, dt):
        pc = self.pc
        ti.loop_config(serialize=self.serial)
        for p in range(n):
            if pc.cell[p] >= 0:
                m = self.mass(p)
                r = self.radius(p)
                fm = self.force[p] / m
                self.acc_sum[p] += fm
                Dd = ti.cast(pc.drag_rate[p], f64)
                v = ti.cast(pc.v[p], f64)
                a = ti.cast(self.acc_gas[p], f64) + fm
                v = (v + dt * (Dd * ti.cast(self.ug[p], f64) + a)) / (1.0 + dt * Dd)
                if not (ti.abs(v).max() < 1e30):
                    self.nonfinite[None] += 1
                    v = ti.Vector([0.0, 0.0, 0.0])
                w = self.omega(p) + dt * self.torque[p] / (0.4 * m * r * r)
                x_old = pc.x[p]
                x = self._wrap(x_old + dt * v)
                left = 0
                if ti.static(self.grid_walls):
                    x, v, left = self._through_faces(x_old, x, v, m)
                if left == 1:
                    pc.cell[p] = -1
                    self.removed_mass[None] += m
                    self.removed_count[None] += 1
                else:
                    pc.x[p] = x
                    pc.v[p] = ti.cast(v, f32)
                    self.wx[p] = ti.cast(w[0], f32)
                    self.wy[p] = ti.cast(w[1], f32)
                    self.wz[p] = ti.cast(w[2], f32)
                    ti.atomic_max(self.max_speed[None], v.norm())

    @ti.kernel
    def _set_free(self, n: ti.i32):
        """Without gas: gravity the only body force, no drag."""
        grav = ti.Vector([self.gravity[0], self.gravity[1], self.gravity[2]], dt=f32)
        for p in range(n):
            self.ug[p] = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            self.acc_gas[p] = grav
            self.pc.drag_rate[p] = ti.cast(0.0, f32)

    @ti.kernel
    def _clear_dem_sums(self, n: ti.i32):
        for p in range(n):
            self.acc_sum[p] = ti.Vector([0.0, 0.0, 0.0])

    # ------------------------------------------------------------------ stepping
    def collision_step(self, dt: float):
        """One collision step of length dt (<= ``dt_collision``)."""
        self._step(self.pc.n, dt, self.cur)
        self.cur = 1 - self.cur

    def advance(self, dt: float) -> int:
        """Sub-cycle collision steps over dt; returns how many. Forces held over dt (drag
        rate, gas velocity, gravity and pressure gradient) are those set before."""
        if self.dt_collision is None:
            self.prepare()
        n_sub = max(1, int(math.ceil(dt / self.dt_collision - 1e-9)))
        h = dt / n_sub
        self.max_speed[None] = 0.0
        self._clear_dem_sums(self.pc.n)
        for _ in range(n_sub):
            self.collision_step(h)
        return n_sub

    def advance_free(self, dt: float) -> int:
        """``advance`` without gas: gravity only (tests, granular flows)."""
        if self.dt_collision is None:
            self.prepare()
        self._set_free(self.pc.n)
        return self.advance(dt)


@ti.data_oriented
class DEM(GasAtParticle):
    """The DEM solids model of a ``Model``: gas forces once per gas step, collision steps
    sub-cycled within it (module docstring)."""

    name = "dem"

    def __init__(self, scene, gas, parcels, interphase, W: float | None = None, initial_parcel_mass_kg: float = 0.0):
        """``W``: the parcels' weight for the contact law (default ``numerics.parcel_weight``,
        else 1); ``initial_parcel_mass_kg``: the initial bed's parcel mass (what the solids
        inlets feed parcels of, ``solids_flow.parcel_mass_kg``)."""
        self.scene = scene
        self.g = gas
        self.pc = parcels
        self.ip = interphase
        grid = scene.grid
        if W is None:
            W = scene.numerics.parcel_weight if scene.numerics.parcel_weight else 1.0
        # what the solids inlets will bring: spheres of their parcels' volume (w^(1/3) d)
        self.arrivals = bool(scene.solids_inlets)
        bounds = None
        if self.arrivals:
            from ..parcels.solids_flow import parcel_mass_kg
            dc, masses = [], []
            for s in scene.solids_inlets:
                mat = scene.material(s.material)
                m_parcel = parcel_mass_kg(scene, mat, initial_parcel_mass_kg)
                d = np.asarray(mat.diameters_m, float)
                w = m_parcel / (mat.density_kg_m3 * math.pi / 6.0 * d ** 3)
                dc.extend(np.cbrt(np.maximum(w, 1.0)) * d)
                masses.append(m_parcel)
            bounds = (max(dc), min(dc), min(masses))
        self.engine = DEMEngine(parcels, scene.physics.dem, grid.origin, grid.upper, grid.periodic,
                                scene.physics.gravity, gas=gas, interphase=interphase, W=W, arrivals=bounds)
        self._init_gas_coupling(scene, gas)
        self.tau = ti.field(f64, shape=gas.shape)          # no solid stress: zero
        self.removed_mass = self.engine.removed_mass
        self.removed_count = self.engine.removed_count
        self.max_speed = self.engine.max_speed
        self.max_travel = ti.field(f64, shape=())
        self.nonfinite = self.engine.nonfinite
        self.wall_impulse = self.engine.wall_impulse
        self.stress_impulse = ti.Vector.field(3, f64, shape=())
        self.packing = None
        self.projection = None
        self.phase_timer = None
        self.collision_steps = 0
        self.new_rate = ti.field(f32, shape=parcels.capacity)

    def compute_stress(self):
        pass

    def after_load(self):
        self.engine.after_load()

    def start(self):
        """Before the first step: the collision step fixed, the initial bed's overlaps relaxed
        (a jittered lattice overlaps; a soft contact would throw the particles apart)."""
        self.engine.prepare()
        self.engine.relax_overlaps()

    @ti.kernel
    def _gas_forces(self, n: ti.i32):
        """Per particle: gas velocity, the new drag rate (kept for after the step) and gravity
        less the pressure-gradient force, as MP-PIC's push interpolates them."""
        for p in range(n):
            if self.pc.cell[p] >= 0:
                ug, acc, rate = self.gas_at(p)
                self.engine.ug[p] = ug
                self.engine.acc_gas[p] = acc
                # the new rate waits until the step is done: the step's drag uses the deposited one
                self.new_rate[p] = rate

    @ti.kernel
    def _finish(self, n: ti.i32, n_sub: ti.i32, dt: ti.f64):
        pc = self.pc
        hmin = ti.static(self.g.travel_h)
        for p in range(n):
            if pc.cell[p] >= 0:
                pc.drag_rate[p] = self.new_rate[p]
                pc.acc[p] = ti.cast(ti.cast(self.engine.acc_gas[p], f64) + self.engine.acc_sum[p] / n_sub, f32)
                sp = ti.cast(pc.v[p], f64).norm()
                ti.atomic_max(self.max_travel[None], sp * dt / hmin)

    def push(self, dt: float):
        """The gas step's parcel update: gas forces, then the collision steps over dt."""
        e = self.engine
        n = self.pc.n
        e.nonfinite[None] = 0
        self.max_travel[None] = 0.0
        if n == 0:
            self.max_speed[None] = 0.0
            return
        if e.dt_collision is None:
            e.prepare()
        elif self.arrivals:
            e.admit(n)                  # the solids inlets' new particles: radius and id
        self._gas_forces(n)
        n_sub = e.advance(dt)
        self.collision_steps += n_sub
        self._finish(n, n_sub, dt)

    def correct(self, dt: float):
        pass

    def prime_drag(self, n: int):
        """D_p for the first step, from the initial gas state (as MP-PIC's)."""
        if n:
            self._gas_forces(n)
            self._prime(n)

    @ti.kernel
    def _prime(self, n: ti.i32):
        for p in range(n):
            self.pc.drag_rate[p] = self.new_rate[p]

    def take_impulses(self):
        w = self.wall_impulse.to_numpy().astype(float)
        self.wall_impulse.fill(0.0)
        return w, np.zeros(3)

"""The reaction of the packing correction's stops (MP-PIC, implicit stress).

When the packing correction (``PackingCorrection._correct``) stops a parcel, the contact that stopped it
is an internal force: the momentum the parcel lost goes to the solids it ran into, not to
the gas. Per axis and direction of the stopped motion:

* ``owe``: the stopped parcel's momentum change ``j`` is owed, as ``-j``, to the cell ahead
  (a wall ahead takes it at once);
* ``pass_along``: walking each grid line in the direction of the stopped motion, a cell
  takes what reaches it in proportion to its solids that were not themselves stopped moving
  on that way, and at most what its mass takes at the stopped parcels' speed; the rest
  passes to the next cell, and what reaches a wall goes to the wall (a packed column hands
  its weight down to the distributor within the step);
* ``apply``: each parcel takes its cell's share, ``taken / cell mass``.

The solids' momentum then changes only at walls: ``stress_impulse`` stays at round-off.
Without it a pseudo-2-D bubbling bed read 1-2.5 % above its weight (the stops' net downward
push, carried by the gas).
"""
import taichi as ti

f64 = ti.f64


@ti.data_oriented
class StopReaction:
    def __init__(self, gas, interphase, wall_impulse, stress_impulse):
        self.g = gas
        self.ip = interphase
        # the solids' momentum balance terms (N s, owned by the solids model)
        self.wall_impulse = wall_impulse
        self.stress_impulse = stress_impulse
        # per axis and direction of the stopped motion (0: +, 1: -): the reaction (N s) and
        # the mass stopped (kg) against each cell, the mass stopped in each cell; what each
        # cell takes of the reaction; its solids mass after the correction
        # (the masses in f32: they only share the reaction out, each share's remainder passes
        # on, so the momentum handed out is the momentum owed whatever their rounding)
        self.recoil = [ti.Vector.field(3, f64, shape=gas.shape) for _ in range(2)]
        self.incoming = [ti.Vector.field(3, ti.f32, shape=gas.shape) for _ in range(2)]
        self.stopped = [ti.Vector.field(3, ti.f32, shape=gas.shape) for _ in range(2)]
        self.taken = ti.Vector.field(3, f64, shape=gas.shape)
        self.cell_mass = ti.field(f64, shape=gas.shape)

    def reset(self):
        for f in (*self.recoil, *self.incoming, *self.stopped, self.taken, self.cell_mass):
            f.fill(0.0)

    @ti.func
    def add(self, fld: ti.template(), I, a: ti.template(), val, plain: ti.template()):
        """``fld[I][a] += val``, with ``plain`` a plain load and store: in a scatter's block
        pass (``Interphase.scatter``) no other thread writes that entry, and Taichi would
        make the ``+=`` an atomic (an f64 compare-and-swap on the CPU)."""
        v = ti.cast(val, fld.dtype)
        if ti.static(plain):
            fld[I][a] = fld[I][a] + v
        else:
            fld[I][a] += v

    @ti.func
    def owe(self, own, a: ti.template(), k: ti.template(), j, m_p, slot, plain: ti.template()):
        """A parcel of cell ``own`` moving along axis a (k = 0: up the axis, 1: down) was given
        momentum j (N s) by a stop: the reaction -j is owed to the cell ahead (a wall ahead
        takes it at once). The momentum sums go to entry ``slot`` (the scatter's block:
        ``Interphase.scatter``); ``plain``: the scatter's block pass (``add``)."""
        self.add(self.stress_impulse, slot, a, j, plain)
        self.add(self.stopped[k], own, a, m_p, plain)
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1 if ti.static(k == 0) else -1
        Nw, inside = self.g.wrap_cell(own + ea)
        if inside and self.g.fluid[Nw] == 1:
            self.add(self.recoil[k], Nw, a, -j, plain)
            self.add(self.incoming[k], Nw, a, m_p, plain)
        else:
            self.add(self.wall_impulse, slot, a, j, plain)
            self.add(self.stress_impulse, slot, a, -j, plain)

    @ti.func
    def owe_stops(self, own, v, vn, m_p, slot, plain: ti.template()):
        """A parcel of mass m_p in cell ``own`` whose velocity a stop changed from v to vn: on
        each axis it changed, the change is owed (``owe``) in the direction v was moving."""
        for a in ti.static(range(3)):
            if vn[a] != v[a]:
                j = m_p * ti.cast(vn[a] - v[a], f64)
                if v[a] > 0.0:
                    self.owe(own, a, 0, j, m_p, slot, plain)
                else:
                    self.owe(own, a, 1, j, m_p, slot, plain)

    @ti.func
    def add_mass(self, c, m_p, plain: ti.template()):
        """A parcel of mass m_p ends the correction in cell c."""
        if ti.static(plain):
            self.cell_mass[c] = self.cell_mass[c] + m_p
        else:
            self.cell_mass[c] += m_p

    @ti.kernel
    def _pass_along(self, a: ti.template(), k: ti.template()):
        """Along each grid line of axis a, in the direction of the stopped motion: a cell takes
        the reaction that reaches it in proportion to its solids that were not themselves
        stopped moving on that way, and at most what its mass can take at the stopped
        parcels' speed; the rest passes to the next cell, and at a wall to the wall. A
        periodic line is walked twice, and what is still owed then is shared by the line's
        solids by mass. A line's cells are its own in this loop (plain adds); its momentum
        sums go to the global ones once, at its end, not as an atomic add a cell to one
        location that every thread writes."""
        g = self.g
        n_a = ti.static(g.shape[a])
        other = ti.static([b for b in range(3) if b != a])
        ti.loop_config(serialize=g.serial)
        for i, j in ti.ndrange(g.shape[other[0]], g.shape[other[1]]):
            R = 0.0
            S = 0.0
            to_wall = 0.0        # what the line hands to walls
            to_cells = 0.0       # what its cells take
            laps = 2 if ti.static(g.periodic[a]) else 1
            for step in range(laps * n_a):
                q = step % n_a
                if ti.static(k == 1):
                    q = n_a - 1 - q
                I = self._line_cell(a, i, j, q)
                if g.fluid[I] == 0:
                    to_wall += R
                    R = 0.0
                    S = 0.0
                if step < n_a:
                    R += self.recoil[k][I][a]
                    S += self.incoming[k][I][a]
                if R != 0.0 and g.fluid[I] == 1:
                    M = self.cell_mass[I]
                    take = 0.0
                    if M > 0.0:
                        # the share of this cell's solids stopped moving on that way themselves
                        blocked = ti.min(self.stopped[k][I][a] / M, 1.0)
                        take = (1.0 - blocked) * ti.min(1.0, M / ti.max(S, 1e-300))
                    self.taken[I][a] = self.taken[I][a] + take * R
                    to_cells += take * R
                    R *= 1.0 - take
                    S *= 1.0 - take
                    nxt = I
                    nxt[a] += 1 if ti.static(k == 0) else -1
                    _, nb_in = g.wrap_cell(nxt)
                    if not nb_in:
                        to_wall += R
                        R = 0.0
                        S = 0.0
            if ti.static(g.periodic[a]):
                if R != 0.0:
                    # solids heavier than the rest of their line ran into it: the line shares
                    # what is left by mass (an inelastic collision of the whole line)
                    Ml = 0.0
                    for q in range(n_a):
                        Ml += self.cell_mass[self._line_cell(a, i, j, q)]
                    if Ml > 0.0:
                        for q in range(n_a):
                            I = self._line_cell(a, i, j, q)
                            share = R * self.cell_mass[I] / Ml
                            self.taken[I][a] = self.taken[I][a] + share
                            to_cells += share
            if to_wall != 0.0:
                self.wall_impulse[0][a] -= to_wall
            if to_wall + to_cells != 0.0:
                self.stress_impulse[0][a] += to_wall + to_cells

    @ti.func
    def _line_cell(self, a: ti.template(), i, j, q):
        """Cell q of the grid line of axis a through (i, j) of the two other axes."""
        other = ti.static([b for b in range(3) if b != a])
        I = ti.Vector([0, 0, 0])
        I[a] = q
        I[other[0]] = i
        I[other[1]] = j
        return I

    @ti.kernel
    def _apply(self, pc: ti.template(), n: ti.i32, inv_dt: ti.f32):
        """Each parcel takes its cell's share, ``taken / cell mass``: the cell's solids gain
        exactly ``taken``. The next drag's prediction ``v + dt a_pred`` (``MPPIC._push``)
        stays as it was: the share is a velocity the parcel was given, not one it has moved
        at, and where the parcel rests on others most of it goes again at the next stop (a
        fine powder's packed bed, whose looser bottom layer at the distributor takes a share
        of the weight above it each step, was given that as slip: 1.10 of Ergun with it in
        the prediction, 1.07 without, mean of three beds); where the parcel does move with
        it, its drag sees it from the next step on."""
        ip = self.ip
        for p in range(n):
            if pc.cell[p] >= 0:
                c = ip.own_cell(pc.x[p])
                T = self.taken[c]
                if T.norm() > 0.0 and self.cell_mass[c] > 0.0:
                    dv = ti.cast(T / self.cell_mass[c], ti.f32)
                    pc.v[p] += dv
                    pc.acc[p] -= dv * inv_dt

    def hand_out(self, parcels, dt: float):
        """Pass what was owed along the grid lines, then give each parcel its cell's share."""
        for a in range(3):
            for k in range(2):
                self._pass_along(a, k)
        self._apply(parcels, parcels.n, 1.0 / dt)

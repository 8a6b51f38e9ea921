"""MP-PIC's implicit-stress correction, after the push (``MPPIC.correct``; the solids model's
module docstring gives the whole step): the packing velocity applied to the parcels' predicted
positions (stops, bounces, relief, dispersal; ``_correct``), the close-pack projection
(``solver.solids.close_pack``), the cut of each parcel's velocity to what it realised in the
step (``_keep_realised_velocity``), and the hand-out of the stops' reaction
(``solver.solids.recoil``). A mixin of ``MPPIC``: it uses the parcel store, the interphase,
the packing solve, the reaction and the push's helpers (``_mass``, ``_move_with_walls``,
``_predicted_acc``) that the solids model holds.
"""
import taichi as ti

from ..phase_timer import phase
from ..parcels.store import START_ERROR_CELLS

f32, f64 = ti.f32, ti.f64

# the packing correction's limits (tuned on the bubbling box of tests/test_mppic.py: the
# 99.9th-percentile cell solids fraction, the pressure drop against the weight, a packed bed
# kept still); see ``PackingCorrection._correct``
RELIEF_MARGIN = 0.005      # relief and dispersal only this far above close pack
RELIEF_CELLS = 0.5         # the relief moves a parcel at most this many cells per step
DISPERSAL_RATE = 15.0      # expansion about the cell's centroid per unit relative excess
DISPERSAL_MAX = 1.5        # at most this expansion factor per step
DISPERSAL_ROOM = 0.05      # it moves no parcel into a neighbour less than this below close pack


@ti.data_oriented
class PackingCorrection:
    @ti.kernel
    def _correct(self, n: ti.i32, dt: ti.f64, colour: ti.i32):
        """Apply the packing velocity at the predicted positions: it may stop a parcel and
        bounce it back, never speed it up (contacts take energy, they give none); positions
        move with the applied change. The bounce is the correction restitution times the
        parcel's approach relative to the mean velocity of its cell (its contact partners),
        so a bed that lands as a block, or a packed bed pulled by gravity each step, stops
        without bouncing. Only where the predicted state is overpacked (its cell or the
        fraction at the parcel more than ``RELIEF_MARGIN`` above close pack) does the rest
        of the correction move parcels, by at most what removes the excess within a few
        steps, as a displacement without velocity; and the parcels of an overpacked cell
        move apart about the cell's solids centroid by a factor growing with the excess
        (``DISPERSAL_RATE``, at most ``DISPERSAL_MAX``), which spreads a cluster smaller than
        the cell that the grid's correction cannot resolve, into a neighbour only where it
        has room (``_spread_where_room``). Each stop's reaction is owed to
        the cell ahead (``StopReaction.owe``) and handed out by ``StopReaction.hand_out``
        after the close-pack projection and ``_keep_realised_velocity``."""
        # its sums into cells (stops, masses) feed the next kernels, and f64 atomics add in
        # varying order: the parcels of a cell on one thread (``Interphase.scatter``), so that
        # a run repeats on the same thread count; the stops write the neighbour cells too
        self.ip.scatter(n, self._correct_one, 1, dt, colour)

    @ti.func
    def _correct_one(self, p, slot, plain: ti.template(), dt):
        pc = self.pc
        ip = self.ip
        ecorr = ti.cast(self.e_corr, f32)
        eps_cp = ti.cast(self.eps_cp, f32)
        hmin = ti.min(self.g.h[0], ti.min(self.g.h[1], self.g.h[2]))
        relief_speed = ti.cast(RELIEF_CELLS * hmin / dt, f32)
        relief_margin = ti.cast(RELIEF_MARGIN, f32)
        zero = ti.cast(0.0, f32)
        inv_dt = ti.cast(1.0 / dt, f32)
        x = pc.x[p]
        v = pc.v[p]
        own = ip.own_cell(x)
        uc = ip.interp_face_vector(self.packing.uc, x, own)
        # overpacked: the parcel's own cell or the fraction interpolated to it (an
        # isolated dense cell interpolates below close pack at most of its parcels)
        es_p = ti.cast(ti.max(ip.interp_cell(ip.eps_s, x, own), ip.eps_s[own]), f32)
        push = ti.cast(0.0, f32)
        # relief only beyond a margin over close pack: a packed bed sits at close pack,
        # and relieving its flicker of a few thousandths would shuffle its parcels
        if es_p > eps_cp + relief_margin:
            push = relief_speed * (es_p - eps_cp - relief_margin) / es_p
        # the parcel's contact partners: the mean velocity of its (predicted) cell; it
        # bounces on its approach relative to them, so a block that lands, or a packed
        # bed that gravity pulls on each step, stops without a bounce
        ub = ti.Vector([0.0, 0.0, 0.0], dt=f32)
        if ip.pred_vol[own] > 0.0:
            ub = ti.cast(ip.pred_vol_v[own] / ip.pred_vol[own], f32)
        vn = v
        relief = ti.Vector([0.0, 0.0, 0.0], dt=f32)
        for a in ti.static(range(3)):
            if uc[a] * v[a] < 0.0:
                if v[a] > 0.0:
                    vn[a] = ti.max(v[a] + uc[a], -ecorr * ti.max(v[a] - ub[a], zero))
                else:
                    vn[a] = ti.min(v[a] + uc[a], -ecorr * ti.min(v[a] - ub[a], zero))
            # what the velocity change leaves of the correction (same sign as uc): a
            # parcel at rest in an overpacked cell is relieved whichever way it drifts
            relief[a] = ti.min(ti.max(uc[a] - (vn[a] - v[a]), -push), push)
        # the relief of an overpacked state moves parcels but gives them no speed: a
        # position error turned into velocity would throw parcels out of the bed
        dx = ti.cast(vn - v + relief, f64) * dt
        # a cluster smaller than its cell: the grid's correction, linear across the
        # cell, hardly moves the parcels near the cell's middle, so the cluster would
        # stay overpacked; the parcels of an overpacked cell move apart about their
        # centroid (the cell's solids keep their centre of mass: no net push)
        es_o = ip.eps_s[own]
        if es_o > self.eps_cp + RELIEF_MARGIN and ip.pred_vol[own] > 0.0:
            lam = ti.min(DISPERSAL_RATE * (es_o - self.eps_cp - RELIEF_MARGIN) / self.eps_cp, DISPERSAL_MAX)
            cen = ip.predicted_centroid(own)
            dx += self._spread_where_room(x, dx, lam * (x - cen), own)
        # at most one face crossed per axis (the wall and outlet logic's premise)
        for a in ti.static(range(3)):
            dx[a] = ti.min(ti.max(dx[a], -0.9 * self.g.h[a]), 0.9 * self.g.h[a])
        gone = 0
        x_end = x
        if dx.norm() > 0.0:
            xw, vw, left = self._move_with_walls(x, x + dx, vn)
            gone = left
            x_end = xw
            if left == 0:
                m_p = self._mass(p)
                self.reaction.owe_stops(own, v, vn, m_p, slot, plain)
                if (vw - vn).norm() > 0.0:
                    for a in ti.static(range(3)):
                        self.reaction.add(self.wall_impulse, slot, a, m_p * ti.cast(vw[a] - vn[a], f64), plain)
            self._land(p, xw, vw, left, slot)
            if left == 0:
                pc.acc[p], pc.scratch_v[p] = self._predicted_acc(pc.acc[p], pc.scratch_v[p],
                                                                 (ti.cast(vw, f32) - v) * inv_dt)
                pc.add_start_bits(p, self._reflected_bits(0, vn, vw))
        if gone == 0:
            # the solids fraction where the parcel ends, for the close-pack projection (a
            # deposit of every parcel after this kernel saved: ``correct``); within 0.9 of a
            # cell of x, so inside the scatter's margin of one slab
            ip.add_volume_into(ip.corrected_fraction, ip.parcel_volume(p), x_end, plain)

    @ti.func
    def _reflected_bits(self, bits, v_before, v_after):
        """``bits`` (an i32 bit mask, kept with the step's start position:
        ``ParcelStore.remember_start``) with bit a set where a wall reflection changed
        component a of the velocity."""
        b = ti.cast(bits, ti.i32)
        for a in ti.static(range(3)):
            if v_after[a] != v_before[a]:
                b |= 1 << a
        return b

    @ti.kernel
    def _keep_realised_velocity(self, n: ti.i32, dt: ti.f64, colour: ti.i32):
        """At the end of the correction (after the close-pack projection), a parcel keeps no
        more velocity than it realised in the step: on each axis no wall reflected it on, its
        velocity is cut to its displacement since the push began over dt where that is
        smaller and of the same sign, and to zero where it is of the other sign or none. A
        free parcel, and one the correction stopped or bounced, moved with its velocity and
        keeps it; what the relief, the dispersal and the projection do moves positions
        without velocity, and against the parcel's motion that is a stop, of which it keeps
        the speed it was not let move at: a fine powder's held parcels left the correction
        at -1 to -13 mm/s by layer, against an interstitial gas velocity of 10 mm/s, and
        their drag was predicted with it. Each cut is
        a stop: its reaction is owed to the cell ahead and the next drag's prediction takes
        the support. A parcel a wall reflected in the step counts as stopped that way in its
        cell (``StopReaction.stopped``: its cell's solids are blocked by as much for the stops'
        reaction, which passes on to the wall), as a parcel the correction stopped does:
        otherwise a packed bed's layer at the distributor, which the walls rather than the
        correction stop, took a share of the weight above it as velocity each step. Then the
        solids mass of each cell, where the parcels end (the parcels of a cell on one thread,
        ``Interphase.scatter``: these sums feed the reaction's hand-out, and a run repeats)."""
        self.ip.scatter(n, self._keep_realised_one, 1, dt, colour)

    @ti.func
    def _keep_realised_one(self, p, slot, plain: ti.template(), dt):
        pc = self.pc
        ip = self.ip
        g = self.g
        inv_dt = 1.0 / dt
        zero = ti.cast(0.0, f32)
        own = ip.own_cell(pc.x[p])
        m_p = self._mass(p)
        v = pc.v[p]
        vn = v
        moved = pc.x[p] - pc.started_at_from(p, own)
        bits = pc.start_bits(p)
        for a in ti.static(range(3)):
            if ti.static(g.periodic[a]):
                L = g.h[a] * g.shape[a]
                moved[a] -= L * ti.round(moved[a] / L)
            if (bits >> a) & 1 == 0:
                r = ti.cast(moved[a] * inv_dt, f32)
                # the start is kept to START_ERROR_CELLS of a cell: judged by the displacement
                # the most in the velocity's favour that it allows, a parcel that moved with
                # its velocity keeps it (judged by r alone, every slow parcel was cut a little)
                rg = r + ti.math.sign(v[a]) * ti.cast(ti.static(START_ERROR_CELLS * g.h[a]) * inv_dt, f32)
                if rg * v[a] <= zero:
                    vn[a] = zero
                elif ti.abs(v[a]) > 1.0001 * ti.abs(rg):
                    vn[a] = r if r * v[a] > zero else zero
            elif v[a] != zero:
                # reflected: it was moving the other way
                if v[a] > zero:
                    self.reaction.add(self.reaction.stopped[1], own, a, m_p, plain)
                else:
                    self.reaction.add(self.reaction.stopped[0], own, a, m_p, plain)
        if (vn - v).norm() > 0.0:
            self.reaction.owe_stops(own, v, vn, m_p, slot, plain)
            pc.v[p] = vn
            pc.acc[p], pc.scratch_v[p] = self._predicted_acc(pc.acc[p], pc.scratch_v[p],
                                                             (vn - v) * ti.cast(inv_dt, f32))
        self.reaction.add_mass(own, m_p, plain)

    @ti.func
    def _spread_where_room(self, x, dx, spread, own):
        """The dispersal's displacement ``spread`` of a parcel at x (moved by dx so far) of
        cell ``own``: where it would carry the parcel across a face, an edge or a corner into
        a gas cell within ``DISPERSAL_ROOM`` of close pack, the parcel stops just inside its
        own cell on the axes of that crossing. Spreading an overpacked cell must not overpack
        its neighbours: unguarded, what an overpacked cell threw into a nearly packed
        neighbour overpacked that one in about 1 % of the steps of a bubbling box. (Stopping
        all spread toward such a neighbour is worse: the cell is then hardly relieved.)"""
        g = self.g
        s = ti.Vector([0, 0, 0])
        lo = self.ip.cell_lower(own)
        for a in ti.static(range(3)):
            tgt = x[a] + dx[a] + spread[a]
            if tgt >= lo[a] + g.h[a]:
                s[a] = 1
            elif tgt < lo[a]:
                s[a] = -1
        stay = ti.Vector([0, 0, 0])
        for m in ti.static(range(1, 8)):
            # the face (one axis), edge (two) or corner (three) neighbour of crossing m
            off = ti.Vector([0, 0, 0])
            crossed = 1
            for a in ti.static(range(3)):
                if ti.static(m & (1 << a)):
                    off[a] = s[a]
                    if s[a] == 0:
                        crossed = 0
            if crossed == 1:
                Nw, inside = g.wrap_cell(own + off)
                if inside and g.fluid[Nw] == 1 and self.ip.eps_s[Nw] > self.eps_cp - DISPERSAL_ROOM:
                    for a in ti.static(range(3)):
                        if ti.static(m & (1 << a)):
                            stay[a] = 1
        out = spread
        for a in ti.static(range(3)):
            if stay[a] == 1:
                # just inside the face (no spread at all if dx alone has crossed it)
                edge = lo[a] + (0.999 if s[a] == 1 else 0.001) * g.h[a]
                keep = edge - (x[a] + dx[a])
                if s[a] == 1:
                    out[a] = ti.max(ti.min(out[a], keep), 0.0)
                else:
                    out[a] = ti.min(ti.max(out[a], keep), 0.0)
        return out

    def correct(self, dt: float):
        """Implicit stress: deposit the predicted state, solve the packing, correct parcels."""
        if self.packing is None or self.pc.n == 0:
            return
        with phase(self.phase_timer, "packing_solve"):
            self.ip.deposit_volume()
            self.packing.solve(dt)
        with phase(self.phase_timer, "packing_correct"):
            self.reaction.reset()
            self.ip.clear_corrected_fraction()
            self.ip.scatter_passes(self._correct, self.pc.n, dt)
        with phase(self.phase_timer, "packing_project"):
            # the fraction the correction deposited where it left the parcels, not a
            # deposit of every parcel again (15 ms a step of the 1e6-parcel bench box)
            self.ip.take_corrected_fraction()
            self.projection.project(deposit=False)
            self.ip.scatter_passes(self._keep_realised_velocity, self.pc.n, dt)
        with phase(self.phase_timer, "packing_correct"):
            self.reaction.hand_out(self.pc, dt)

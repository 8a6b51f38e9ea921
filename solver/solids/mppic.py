"""MP-PIC solids model (Snider 2001; Andrews & O'Rourke 1996; O'Rourke & Snider 2010, 2012).

Per parcel, each step, after the gas step:

1. Gas velocity, gas volume fraction, pressure gradient and solid-stress gradient are
   interpolated to the parcel (trilinear, ``interphase``).
2. Drag, semi-implicit: ``u~ = (u + dt (D u_g + g - grad p / rho_p)) / (1 + dt D)`` with
   ``D = beta / (eps_s rho_p)`` from the scene's drag law, eps_s capped below close pack.
   D is the rate deposited at the start of the step (computed in the previous push, one
   step behind the slip), so the gas sees this very impulse implicitly; the new D and the
   predicted acceleration (the push's non-drag acceleration less the support the walls and
   stops gave, which may cancel the drag's too: ``_predicted_acc``) are kept for the next
   deposit.
3. Solid stress (Harris & Crighton 1994) ``tau = P_s eps_s^b / max(eps_cp - eps_s,
   eps_reg (1 - eps_s))``, singular at close pack, so no time step follows from its wave
   speed. Two treatments (``physics.mppic.stress_treatment``):
   * ``implicit`` (default): after the move, the parcels' predicted positions are deposited
     and the packing velocity solved on the grid (``solver.solids.packing``) stops parcels
     (a bounce keeps at most the correction restitution of the approach relative to the
     cell's mean solids velocity) and relieves overpacked cells by displacement
     (``_correct``), and the parcels of an overpacked cell move apart about their
     centroid (a cluster smaller than a cell, which the grid cannot see), into neighbours
     that have room. A bed that lands
     as a block stops at close pack and a packed bed stays put (0.1 mm/s). Contacts are
     internal forces, so each stop's reaction goes to the solids the parcel ran into
     (``solver.solids.recoil``): the cell ahead takes it in proportion to its solids that were not
     themselves stopped moving on that way (and at most what its mass takes at the stopped
     parcels' speed), the rest passes on along the grid line, and what reaches a wall goes
     to the wall; so a packed column hands its weight to the distributor within the step,
     and a rising bubble roof that is stopped pushes the solids above it up. The solids'
     momentum changes only at walls (``stress_impulse`` stays at round-off); without the
     reaction a pseudo-2-D bubbling bed read 1-2.5 % above its weight (the stops' net
     downward push, carried by the gas). What the corrected parcels still overpack (a cell
     among nearly packed neighbours, which the grid's linearised, cell-linear correction
     cannot drain) is then relieved on the parcels' positions (``solver.solids.close_pack``:
     rounds of descent on the deposit's excess, in about 4 % of a bubbling box's steps).
     At the end a parcel keeps no more velocity than it realised in the step
     (``_keep_realised_velocity``: the relief, the dispersal and the projection move
     positions without velocity, and against its motion that is a stop).
     In that box the 99.9th-percentile cell now stays within 0.02 of close pack at every
     step after 0.2 s (peaks 0.609-0.614, seeds 0-2); without the projection it exceeded
     that in 0.1-4.9 % of the steps, peaking at 0.62-0.63;
   * ``snider``: Snider 2001, eqs. 39-41, as MFiX-PIC reads them: per direction the
     stress-driven change ``du = -dt dtau/dx / (rho_p eps_s (1 + dt D))`` is applied only
     toward lower stress and limited to ``(1 + e)`` times the parcel's slip against the
     mean solids velocity interpolated to the parcel, ``e`` the correction restitution.
     It resists compaction by relative motion only, so a bed that lands as a block (a
     start-up below close pack, a collapse) compacts well past eps_cp before it stops.
4. Collision damping (O'Rourke & Snider 2010, eq. 48): relaxation of the parcel's velocity
   fluctuation about its cell's mean solids velocity (both at the start of the step, so
   the cell's momentum is untouched) at the rate
   ``1/tau_D = 16/sqrt(3 pi) eps_s sigma / r_32 g_0 eta (1 - eta)``,
   ``eta = (1 + e)/2``, ``g_0 = eps_cp / (eps_cp - eps_s)`` (capped at 1e4), sigma the
   per-direction velocity spread, r_32 the Sauter radius; implicit, so stable at any dt.
5. Return to isotropy (after O'Rourke & Snider 2012, deterministic rather than their
   stochastic form): the velocity fluctuation of each direction is rescaled toward the
   cell's mean variance at the same collision rate, by a factor kept within [0.8, 1.25]
   per step (an unbounded factor would blow a nearly still direction up).
6. Move (positions in f64), reflect at walls with the wall restitution (normal component),
   wrap periodic axes, remove parcels crossing an outlet face (counted with their mass).

All collision-model inputs are per-cell statistics from the deposition pass.
"""
import math

import taichi as ti

from .. import drag
from ..grid import INTERIOR, OUTLET
from ..phase_timer import phase
from .close_pack import ClosePackProjection
from .packing import ImplicitPacking
from .recoil import StopReaction

f32, f64 = ti.f32, ti.f64

# the packing correction's limits (tuned on the bubbling box of tests/test_mppic.py: the
# 99.9th-percentile cell solids fraction, the pressure drop against the weight, a packed bed
# kept still); see ``MPPIC._correct``
RELIEF_MARGIN = 0.005      # relief and dispersal only this far above close pack
RELIEF_CELLS = 0.5         # the relief moves a parcel at most this many cells per step
DISPERSAL_RATE = 15.0      # expansion about the cell's centroid per unit relative excess
DISPERSAL_MAX = 1.5        # at most this expansion factor per step
DISPERSAL_ROOM = 0.05      # it moves no parcel into a neighbour less than this below close pack


@ti.data_oriented
class MPPIC:
    name = "mppic"

    def __init__(self, scene, gas, parcels, interphase):
        self.scene = scene
        self.g = gas
        self.pc = parcels
        self.ip = interphase
        prm = scene.physics.mppic
        self.P_s = float(prm.P_s_Pa)
        self.b = float(prm.b_exponent)
        self.eps_cp = float(prm.eps_cp)
        self.eps_reg = float(prm.eps_reg)
        self.e_corr = float(prm.e_correction)
        self.e_wall = float(prm.e_wall)
        self.damping = bool(prm.damping)
        eta = (1.0 + self.e_corr) * 0.5
        self.damp_factor = 16.0 / math.sqrt(3.0 * math.pi) * eta * (1.0 - eta)   # O'Rourke & Snider 2010, eq. 48
        self.implicit = prm.stress_treatment == "implicit"
        self.packing = ImplicitPacking(scene, gas, interphase) if self.implicit else None
        self.isotropy = bool(prm.isotropy)
        spec = scene.physics.drag
        self.drag_model = spec.model
        self.beta = drag.beta_func(spec.model)
        # filtered laws: the filter width (m), by default the cell size (cube root of its volume)
        self.filter_size = drag.filter_size_m(spec.params, gas.cell_volume)
        mats = scene.materials
        self.sphericity = float(mats[0].sphericity) if mats else 1.0
        self.tau = ti.field(f64, shape=gas.shape)
        self.removed_mass = ti.field(f64, shape=())
        self.removed_count = ti.field(ti.i32, shape=())
        self.max_speed = ti.field(f64, shape=())
        self.max_travel = ti.field(f64, shape=())
        self.nonfinite = ti.field(ti.i32, shape=())
        # momentum given to the solids (N s, f64, summed until ``take_impulses``) by the walls
        # (bounces) and by the stress (the packing correction's velocity change, or Snider's):
        # with drag, the pressure-gradient force and gravity, the solids' momentum balance
        self.wall_impulse = ti.Vector.field(3, f64, shape=())
        self.stress_impulse = ti.Vector.field(3, f64, shape=())
        # the reaction of the packing correction's stops (``solver.solids.recoil``)
        self.reaction = StopReaction(gas, interphase, self.wall_impulse, self.stress_impulse) if self.implicit else None
        # what the corrected parcels still overpack, relieved on the parcels (``solver.solids.close_pack``)
        self.projection = ClosePackProjection(gas, parcels, interphase, self.eps_cp) if self.implicit else None
        self.phase_timer = None      # set by the Model for a timed step (solver.phase_timer)

    # ------------------------------------------------------------------ grid-side
    @ti.kernel
    def compute_stress(self):
        ip = self.ip
        ti.loop_config(serialize=self.ip.g.serial)
        for I in ti.grouped(ti.ndrange(*self.tau.shape)):
            es = ip.eps_s[I]
            self.tau[I] = self.P_s * es ** self.b / ti.max(self.eps_cp - es, self.eps_reg * (1.0 - es))

    # ------------------------------------------------------------------ parcel push
    @ti.func
    def _mass(self, p):
        """Mass of parcel p (kg, f64): weight x density x sphere volume."""
        pc = self.pc
        return ti.cast(pc.w[p], f64) * ti.cast(pc.rho[p], f64) * (math.pi / 6.0) * ti.cast(pc.d[p], f64) ** 3

    @ti.func
    def _move_with_walls(self, x_old, x_new, v):
        """Reflect at walls, wrap periodic axes, flag outlet crossings. Returns (x, v, left)."""
        g = self.g
        left = 0
        x = x_new
        own = self.ip.own_cell(x_old)
        for a in ti.static(range(3)):
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            lo = g.origin[a]
            L = g.h[a] * g.shape[a]
            s = ti.cast(ti.floor((x[a] - lo) / g.h[a]), ti.i32)
            if s != own[a]:
                # crossed the face between own[a] and s (at most one cell per step)
                step = 1 if s > own[a] else -1
                F = own + ea if step == 1 else own
                Fw, inside = g.wrap_face(a, F)
                kind = g.face_kind[a][Fw]
                if kind == INTERIOR:
                    if ti.static(g.periodic[a]):
                        if x[a] < lo:
                            x[a] += L
                        elif x[a] >= lo + L:
                            x[a] -= L
                elif kind == OUTLET:
                    left = 1
                else:
                    face_pos = lo + ti.cast(F[a], f64) * g.h[a]
                    x[a] = 2.0 * face_pos - x[a]
                    v[a] = -ti.cast(self.e_wall, f32) * v[a]
        if left == 0:
            # a corner crossing can still land outside the gas space: stay, stop
            c = self.ip.own_cell(x)
            Cw, inside = g.wrap_cell(c)
            if g.fluid[Cw] == 0 or not inside:
                x = x_old
                v = ti.Vector([0.0, 0.0, 0.0], dt=f32)
        return x, v, left

    @ti.func
    def _predicted_acc(self, acc, room, support):
        """The acceleration a parcel's next drag is predicted with (``v + dt a_pred``, in the
        deposit and the push), and what is left of ``room``: ``acc`` (the push's non-drag
        acceleration, or a_pred so far) plus the support the walls and the packing stops gave
        the parcel in this step (their velocity change over dt), each component only as far
        as cancelling ``room``, what is left to cancel of the parcel's whole acceleration in
        the push (``acc`` and the drag's). A parcel held in a packed bed is predicted to stay,
        as it does: a_pred = -(the drag's acceleration), so that its next drag is the full
        ``D (u_g - v)`` of a parcel at rest, converging by ``dt D / (1 + dt D)`` a step (with
        a_pred = 0 it kept the semi-implicit ``1 / (1 + dt D)`` of a parcel free to move, 0.62
        of the drag for a fine powder at dt D = 0.6; with ``acc`` alone its slip carried the
        gravity the stops cancel, dt g against the interstitial gas velocity: README,
        fluidization curve). A free parcel keeps ``acc``; a bounce changes the next prediction
        by at most the parcel's acceleration, for one step."""
        out = acc
        left = room
        zero = ti.cast(0.0, f32)
        for a in ti.static(range(3)):
            s = ti.cast(support[a], f32)
            if room[a] < zero:
                s = ti.min(ti.max(s, zero), -room[a])
            else:
                s = ti.max(ti.min(s, zero), -room[a])
            out[a] = acc[a] + s
            left[a] = room[a] + s
        return out, left

    @ti.kernel
    def _push(self, n: ti.i32, dt: ti.f64):
        g = self.g
        pc = self.pc
        ip = self.ip
        grav = ti.Vector([g.gravity[0], g.gravity[1], g.gravity[2]], dt=f32)
        mu = ti.cast(g.mu, f32)
        dtf = ti.cast(dt, f32)
        eps_cp = ti.cast(self.eps_cp, f32)
        enp1 = ti.cast(1.0 + self.e_corr, f32)
        damp_fac = ti.cast(self.damp_factor, f32)
        hmin = ti.min(g.h[0], ti.min(g.h[1], g.h[2]))
        for p in range(n):
            if pc.cell[p] >= 0:
                x = pc.x[p]
                v = pc.v[p]
                d = pc.d[p]
                rp = pc.rho[p]
                own = ip.own_cell(x)
                ug = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                gp = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                gt = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                fm = ip.interp_faces(x, own)
                for a in ti.static(range(3)):
                    ug[a] = fm[a, 0]
                    gp[a] = fm[a, 1]
                    gt[a] = fm[a, 2]
                eg = ti.cast(ip.interp_cell(g.eps_g, x, own), f32)
                eg_d = ti.min(ti.max(eg, 1.0 - eps_cp), ti.cast(1.0 - 1e-7, f32))
                es_d = 1.0 - eg_d
                rg = ti.cast(g.rho[own], f32)
                slip = (ug - v).norm()
                beta = ti.static(self.beta)(eg_d, slip, d, rg, mu, rp, ti.cast(self.filter_size, f32),
                                            ti.cast(self.sphericity, f32))
                D = beta / (es_d * rp)
                acc = grav - gp / rp
                # the drag uses the rate and the predicted velocity v + dt a_pred the gas was
                # given in this step's deposit (a_pred: the last step's acceleration less the
                # support its stops gave, _predicted_acc), so the gas pays exactly this
                # impulse; the new rate is kept for the next step. A free parcel has a_pred =
                # acc and this is the implicit (v + dt (D u_g + acc)) / (1 + dt D)
                Dd = pc.drag_rate[p]
                ap = pc.acc[p]
                acc_drag = ti.cast(Dd * (ug - v - dtf * ap) / (1.0 + dtf * Dd), f32)
                vt = v + dtf * (acc + acc_drag)
                es_c = ti.cast(ip.eps_s[own], f32)
                vol_c = ip.s_vol[own]
                us = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                if vol_c > 0.0:
                    us = ti.cast(ip.s_vol_v[own] / vol_c, f32)
                if ti.static(not self.implicit):
                    # bounded stress-driven correction (Snider 2001, eqs. 39-41)
                    es_p = ti.cast(ip.interp_cell(ip.eps_s, x, own), f32)
                    if es_p > 1e-8:
                        usp = ti.cast(ip.mean_solids_velocity(x, own), f32)
                        du = -dtf * gt / (rp * es_p * (1.0 + dtf * Dd))
                        sv = usp - vt
                        dsn = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                        for a in ti.static(range(3)):
                            corr = 0.0
                            if gt[a] <= 0.0:
                                corr = ti.max(ti.min(du[a], enp1 * sv[a]), 0.0)
                            else:
                                corr = ti.min(ti.max(du[a], enp1 * sv[a]), 0.0)
                            vt[a] += corr
                            dsn[a] = corr
                        if dsn.norm() > 0.0:
                            m_p = self._mass(p)
                            self.stress_impulse[None] += m_p * ti.cast(dsn, f64)
                # collision damping and return to isotropy
                if ti.static(self.damping):
                    cnt = ip.count[own]
                    if cnt > 1:
                        mean_v2 = ti.cast(ip.s_vol_v2[own] / vol_c, f32)
                        var = ti.max(mean_v2 - us * us, 0.0)
                        r32 = ti.cast(0.5 * ip.s_wd3[own] / ip.s_wd2[own], f32)
                        g0 = eps_cp / ti.max(eps_cp - es_c, 1e-4 * eps_cp)
                        if g0 < 1.0:
                            g0 = 1.0
                        # both act on the parcel's fluctuation about its cell's mean at the
                        # start of the step, with factors common to the cell, so they move no
                        # momentum: the cell's mean keeps the acceleration drag and gravity
                        # gave it (relaxing the new velocity to the old mean would hold a
                        # dense cell up against gravity)
                        fl = v - us
                        fl_new = fl
                        for a in ti.static(range(3)):
                            rate = damp_fac * es_c * ti.sqrt(var[a]) / r32 * g0
                            r = ti.cast(0.5 * dtf * rate, f32)
                            fl_new[a] = ti.cast(fl[a] / (1.0 + r), f32)
                        if ti.static(self.isotropy):
                            vbar = (var[0] + var[1] + var[2]) / 3.0
                            rate_m = damp_fac * es_c * ti.sqrt(vbar) / r32 * g0
                            fblend = ti.min(dtf * rate_m, 1.0)
                            for a in ti.static(range(3)):
                                # a deterministic rescaling of the fluctuation; bounded, since a
                                # nearly still direction cannot take the energy of the others at once
                                if var[a] > 1e-12:
                                    scale = ti.sqrt(((1.0 - fblend) * var[a] + fblend * vbar) / var[a])
                                    scale = ti.min(ti.max(scale, 0.8), 1.25)
                                    fl_new[a] *= ti.cast(scale, f32)
                        vt += fl_new - fl
                pc.drag_rate[p] = ti.cast(D, f32)
                if not (ti.abs(vt).max() < 1e30):       # catches NaN and inf: the step is refused
                    self.nonfinite[None] += 1
                    vt = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                x_new = x + ti.cast(vt, f64) * dt
                xw, vw, left = self._move_with_walls(x, x_new, vt)
                # the stops may cancel the push's whole acceleration; what is left of it
                # goes on to the correction (scratch_v)
                pc.acc[p], pc.scratch_v[p] = self._predicted_acc(acc, acc + acc_drag, (vw - vt) / dtf)
                # for the end of the correction (_keep_realised_velocity): where the step began,
                # and the axes a wall reflected the parcel on
                pc.scratch_x[p] = x
                pc.scratch_s[p] = self._reflected_bits(ti.cast(0.0, f32), vt, vw)
                if left == 0 and (vw - vt).norm() > 0.0:
                    m_p = self._mass(p)
                    self.wall_impulse[None] += m_p * ti.cast(vw - vt, f64)
                if left == 1:
                    pc.cell[p] = -1
                    self.removed_mass[None] += self._mass(p)
                    self.removed_count[None] += 1
                else:
                    pc.x[p] = xw
                    pc.v[p] = ti.cast(vw, f32)
                    pc.cell[p] = pc.cell_of(xw)
                    sp = ti.cast(vw.norm(), f64)
                    ti.atomic_max(self.max_speed[None], sp)
                    ti.atomic_max(self.max_travel[None], sp * dt / hmin)

    def push(self, dt: float):
        self.max_speed[None] = 0.0
        self.max_travel[None] = 0.0
        self.nonfinite[None] = 0
        if self.pc.n:
            self._push(self.pc.n, dt)


    @ti.kernel
    def _correct(self, n: ti.i32, dt: ti.f64):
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
        pc = self.pc
        ip = self.ip
        ecorr = ti.cast(self.e_corr, f32)
        eps_cp = ti.cast(self.eps_cp, f32)
        hmin = ti.min(self.g.h[0], ti.min(self.g.h[1], self.g.h[2]))
        relief_speed = ti.cast(RELIEF_CELLS * hmin / dt, f32)
        relief_margin = ti.cast(RELIEF_MARGIN, f32)
        zero = ti.cast(0.0, f32)
        inv_dt = ti.cast(1.0 / dt, f32)
        # its sums into cells (stops, masses) feed the next kernels, and f64 atomics add in
        # varying order: on one thread wherever the deposits are, so that a run repeats there
        ti.loop_config(serialize=self.ip.serial_scatter)
        for p in range(n):
            if pc.cell[p] >= 0:
                x = pc.x[p]
                v = pc.v[p]
                own = ip.own_cell(x)
                uc = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                for a in ti.static(range(3)):
                    uc[a] = ip.interp_face_field(self.packing.uc[a], a, x, own, ti.cast(0.0, f32))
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
                    cen = ip.pred_vol_x[own] / ip.pred_vol[own]
                    dx += self._spread_where_room(x, dx, lam * (x - cen), own)
                # at most one face crossed per axis (the wall and outlet logic's premise)
                for a in ti.static(range(3)):
                    dx[a] = ti.min(ti.max(dx[a], -0.9 * self.g.h[a]), 0.9 * self.g.h[a])
                if dx.norm() > 0.0:
                    xw, vw, left = self._move_with_walls(x, x + dx, vn)
                    if left == 0:
                        m_p = self._mass(p)
                        for a in ti.static(range(3)):
                            if vn[a] != v[a]:
                                j = m_p * ti.cast(vn[a] - v[a], f64)
                                if v[a] > 0.0:
                                    self.reaction.owe(own, a, 0, j, m_p)
                                else:
                                    self.reaction.owe(own, a, 1, j, m_p)
                        if (vw - vn).norm() > 0.0:
                            self.wall_impulse[None] += m_p * ti.cast(vw - vn, f64)
                    if left == 1:
                        pc.cell[p] = -1
                        self.removed_mass[None] += self._mass(p)
                        self.removed_count[None] += 1
                    else:
                        pc.x[p] = xw
                        pc.v[p] = ti.cast(vw, f32)
                        pc.cell[p] = pc.cell_of(xw)
                        pc.acc[p], pc.scratch_v[p] = self._predicted_acc(pc.acc[p], pc.scratch_v[p],
                                                                         (ti.cast(vw, f32) - v) * inv_dt)
                        pc.scratch_s[p] = self._reflected_bits(pc.scratch_s[p], vn, vw)

    @ti.func
    def _reflected_bits(self, bits, v_before, v_after):
        """``bits`` (an f32 holding a bit mask: a sort buffer keeps it) with bit a set where a
        wall reflection changed component a of the velocity."""
        b = ti.cast(bits, ti.i32)
        for a in ti.static(range(3)):
            if v_after[a] != v_before[a]:
                b |= 1 << a
        return ti.cast(b, f32)

    @ti.kernel
    def _keep_realised_velocity(self, n: ti.i32, dt: ti.f64):
        """At the end of the correction (after the close-pack projection), a parcel keeps no
        more velocity than it realised in the step: on each axis no wall reflected it on, its
        velocity is cut to its displacement since the push began over dt where that is
        smaller and of the same sign, and to zero where it is of the other sign or none. A
        free parcel, and one the correction stopped or bounced, moved with its velocity and
        keeps it; what the relief, the dispersal and the projection do moves positions
        without velocity, and against the parcel's motion that is a stop, of which it keeps
        the speed it was not let move at: a packed bed's held parcels kept up to -7.5 mm/s
        (a fine powder's, whose drag is predicted with it: twice its true slip). Each cut is
        a stop: its reaction is owed to the cell ahead and the next drag's prediction takes
        the support. A parcel a wall reflected in the step counts as stopped that way in its
        cell (``StopReaction.stopped``: its cell's solids are blocked by as much for the stops'
        reaction, which passes on to the wall), as a parcel the correction stopped does:
        otherwise a packed bed's layer at the distributor, which the walls rather than the
        correction stop, took a share of the weight above it as velocity each step. Then the
        solids mass of each cell, where the parcels end (one thread where the deposits are:
        these sums feed the reaction's hand-out, and a run repeats there)."""
        pc = self.pc
        ip = self.ip
        g = self.g
        inv_dt = 1.0 / dt
        zero = ti.cast(0.0, f32)
        ti.loop_config(serialize=self.ip.serial_scatter)
        for p in range(n):
            if pc.cell[p] >= 0:
                own = ip.own_cell(pc.x[p])
                m_p = self._mass(p)
                v = pc.v[p]
                vn = v
                moved = pc.x[p] - pc.scratch_x[p]
                bits = ti.cast(pc.scratch_s[p], ti.i32)
                for a in ti.static(range(3)):
                    if ti.static(g.periodic[a]):
                        L = g.h[a] * g.shape[a]
                        moved[a] -= L * ti.round(moved[a] / L)
                    if (bits >> a) & 1 == 0:
                        r = ti.cast(moved[a] * inv_dt, f32)
                        if r * v[a] <= zero:
                            vn[a] = zero
                        elif ti.abs(v[a]) > 1.0001 * ti.abs(r):
                            vn[a] = r
                    elif v[a] != zero:
                        # reflected: it was moving the other way
                        if v[a] > zero:
                            self.reaction.stopped[1][own][a] += m_p
                        else:
                            self.reaction.stopped[0][own][a] += m_p
                if (vn - v).norm() > 0.0:
                    for a in ti.static(range(3)):
                        if vn[a] != v[a]:
                            j = m_p * ti.cast(vn[a] - v[a], f64)
                            if v[a] > 0.0:
                                self.reaction.owe(own, a, 0, j, m_p)
                            else:
                                self.reaction.owe(own, a, 1, j, m_p)
                    pc.v[p] = vn
                    pc.acc[p], pc.scratch_v[p] = self._predicted_acc(pc.acc[p], pc.scratch_v[p],
                                                                     (vn - v) * ti.cast(inv_dt, f32))
                self.reaction.add_mass(own, m_p)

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
        lo = ti.Vector([0.0, 0.0, 0.0])
        for a in ti.static(range(3)):
            lo[a] = g.origin[a] + ti.cast(own[a], f64) * g.h[a]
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

    def take_impulses(self):
        """(wall, stress) momentum given to the solids since the last call, N s (3-vectors)."""
        w = self.wall_impulse.to_numpy().astype(float)
        st = self.stress_impulse.to_numpy().astype(float)
        self.wall_impulse.fill(0.0)
        self.stress_impulse.fill(0.0)
        return w, st

    def correct(self, dt: float):
        """Implicit stress: deposit the predicted state, solve the packing, correct parcels."""
        if self.packing is None or self.pc.n == 0:
            return
        with phase(self.phase_timer, "packing_solve"):
            self.ip.deposit_volume()
            self.packing.solve(dt)
        with phase(self.phase_timer, "packing_correct"):
            self.reaction.reset()
            self._correct(self.pc.n, dt)
        with phase(self.phase_timer, "packing_project"):
            self.projection.project()
            self._keep_realised_velocity(self.pc.n, dt)
        with phase(self.phase_timer, "packing_correct"):
            self.reaction.hand_out(self.pc, dt)

    @ti.kernel
    def prime_drag(self, n: ti.i32):
        """D_p for the first step (before any push): from the initial gas state."""
        g = self.g
        pc = self.pc
        ip = self.ip
        mu = ti.cast(g.mu, f32)
        eps_cp = ti.cast(self.eps_cp, f32)
        for p in range(n):
            if pc.cell[p] >= 0:
                x = pc.x[p]
                own = ip.own_cell(x)
                eg = ti.cast(ip.interp_cell(g.eps_g, x, own), f32)
                eg_d = ti.min(ti.max(eg, 1.0 - eps_cp), ti.cast(1.0 - 1e-7, f32))
                slip = ti.max(pc.v[p].norm(), 1e-6)
                beta = ti.static(self.beta)(eg_d, slip, pc.d[p], ti.cast(g.rho[own], f32), mu, pc.rho[p],
                                            ti.cast(self.filter_size, f32), ti.cast(self.sphericity, f32))
                pc.drag_rate[p] = ti.cast(beta / ((1.0 - eg_d) * pc.rho[p]), f32)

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
from .close_pack import ClosePackProjection
from .mppic_correction import PackingCorrection
from .packing import ImplicitPacking
from .recoil import StopReaction

f32, f64 = ti.f32, ti.f64


@ti.data_oriented
class MPPIC(PackingCorrection):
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
        # per cell, for the push's collision damping and return to isotropy (items 4-5 above):
        # the cell's mean solids velocity (0-2) and the factor the step scales each
        # direction's velocity fluctuation about it by (3-5); both common to the cell's
        # parcels, so computed once a cell (``_fluctuation_factors``), not once a parcel
        self.fluct_cell = ti.Vector.field(6, f32, shape=gas.shape if self.damping else (1, 1, 1))
        # the step's sums over parcels that the packing correction's scatter makes per block
        # of parcels (``Interphase.scatter``: one entry per thread there, read as their sum)
        blocks = parcels.partition.slots      # a scatter's sums by block (``SlabPartition.slots``)
        self.removed_mass = ti.field(f64, shape=blocks)
        self.removed_count = ti.field(ti.i32, shape=blocks)
        self.max_speed = ti.field(f64, shape=())
        self.max_travel = ti.field(f64, shape=())
        self.nonfinite = ti.field(ti.i32, shape=())
        # momentum given to the solids (N s, f64, summed until ``take_impulses``) by the walls
        # (bounces) and by the stress (the packing correction's velocity change, or Snider's):
        # with drag, the pressure-gradient force and gravity, the solids' momentum balance
        self.wall_impulse = ti.Vector.field(3, f64, shape=blocks)
        self.stress_impulse = ti.Vector.field(3, f64, shape=blocks)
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
    def _land(self, p, x, v, left, slot):
        """Parcel p after a move: removed and counted (in entry ``slot``) if it ``left``
        through an outlet, else at x with velocity v in its new cell."""
        pc = self.pc
        if left == 1:
            pc.cell[p] = -1
            self.removed_mass[slot] += self._mass(p)
            self.removed_count[slot] += 1
        else:
            pc.x[p] = x
            pc.v[p] = ti.cast(v, f32)
            pc.cell[p] = pc.cell_of(x)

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
        hmin = ti.static(g.travel_h)
        for p in range(n):
            if pc.cell[p] >= 0:
                x = pc.x[p]
                v = pc.v[p]
                d = pc.d[p]
                rp = ti.cast(pc.rho[p], f32)     # f64 in reactive scenes (coke), f32 arithmetic here
                own = ip.own_cell(x)
                ug = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                gp = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                gt = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                fm, eg64 = ip.interp_faces(x, own)
                for a in ti.static(range(3)):
                    ug[a] = fm[a, 0]
                    gp[a] = fm[a, 1]
                    if ti.static(not self.implicit):
                        gt[a] = fm[a, 2]
                eg = ti.cast(eg64, f32)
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
                            self.stress_impulse[0] += m_p * ti.cast(dsn, f64)
                # collision damping and return to isotropy: the cell's factors
                # (``_fluctuation_factors``) act on the parcel's fluctuation about its cell's
                # mean at the start of the step, so they move no momentum: the cell's mean
                # keeps the acceleration drag and gravity gave it (relaxing the new velocity
                # to the old mean would hold a dense cell up against gravity)
                if ti.static(self.damping):
                    fc = self.fluct_cell[own]
                    for a in ti.static(range(3)):
                        fl = v[a] - fc[a]
                        vt[a] += fl * fc[3 + a] - fl
                pc.drag_rate[p] = ti.cast(D, f32)
                if not (ti.abs(vt).max() < 1e30):       # catches NaN and inf: the step is refused
                    self.nonfinite[None] += 1
                    vt = ti.Vector([0.0, 0.0, 0.0], dt=f32)
                x_new = x + ti.cast(vt, f64) * dt
                xw, vw, left = self._move_with_walls(x, x_new, vt)
                # the stops may cancel the push's whole acceleration; what is left of it
                # goes on to the correction (scratch_v)
                pc.acc[p], pc.scratch_v[p] = self._predicted_acc(acc, acc + acc_drag, (vw - vt) / dtf)
                # for the end of the correction (_keep_realised_velocity): where the step began
                # (in fixed point, off this loop's critical path: the move does not wait on
                # it), and the axes a wall reflected the parcel on
                pc.remember_start_in(p, x, own, self._reflected_bits(0, vt, vw))
                if left == 0 and (vw - vt).norm() > 0.0:
                    m_p = self._mass(p)
                    self.wall_impulse[0] += m_p * ti.cast(vw - vt, f64)
                self._land(p, xw, vw, left, 0)
                if left == 0:
                    sp = ti.cast(vw.norm(), f64)
                    ti.atomic_max(self.max_speed[None], sp)
                    ti.atomic_max(self.max_travel[None], sp * dt / hmin)

    @ti.kernel
    def _fluctuation_factors(self, dt: ti.f64):
        """Per cell, from the deposit's statistics: the mean solids velocity and the factor of
        each direction's velocity fluctuation in a step of dt (``fluct_cell``). Damping
        (O'Rourke & Snider 2010, eq. 48), implicit: ``1 / (1 + dt/2 rate_a)``, ``rate_a =
        damp_factor eps_s sigma_a / r_32 g_0``; return to isotropy (deterministic, after
        O'Rourke & Snider 2012): each direction's variance blended toward the mean of the
        three at ``min(dt rate, 1)``, its scale kept within [0.8, 1.25] (a nearly still
        direction cannot take the energy of the others at once). A cell of one parcel or none
        keeps factors 1."""
        ip = self.ip
        dtf = ti.cast(dt, f32)
        eps_cp = ti.cast(self.eps_cp, f32)
        damp_fac = ti.cast(self.damp_factor, f32)
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.fluct_cell.shape)):
            out = ti.Vector([0.0, 0.0, 0.0, 1.0, 1.0, 1.0], dt=f32)
            vol_c = ip.s_vol[I]
            if ip.count[I] > 1 and vol_c > 0.0:
                us = ti.cast(ip.s_vol_v[I] / vol_c, f32)
                es_c = ti.cast(ip.eps_s[I], f32)
                mean_v2 = ti.cast(ip.s_vol_v2[I] / vol_c, f32)
                var = ti.max(mean_v2 - us * us, 0.0)
                r32 = ti.cast(0.5 * ip.s_wd3[I] / ip.s_wd2[I], f32)
                g0 = eps_cp / ti.max(eps_cp - es_c, 1e-4 * eps_cp)
                if g0 < 1.0:
                    g0 = 1.0
                fac = ti.Vector([1.0, 1.0, 1.0], dt=f32)
                for a in ti.static(range(3)):
                    rate = damp_fac * es_c * ti.sqrt(var[a]) / r32 * g0
                    fac[a] = ti.cast(1.0 / (1.0 + 0.5 * dtf * rate), f32)
                if ti.static(self.isotropy):
                    vbar = (var[0] + var[1] + var[2]) / 3.0
                    rate_m = damp_fac * es_c * ti.sqrt(vbar) / r32 * g0
                    fblend = ti.min(dtf * rate_m, 1.0)
                    for a in ti.static(range(3)):
                        if var[a] > 1e-12:
                            scale = ti.sqrt(((1.0 - fblend) * var[a] + fblend * vbar) / var[a])
                            fac[a] *= ti.cast(ti.min(ti.max(scale, 0.8), 1.25), f32)
                for a in ti.static(range(3)):
                    out[a] = us[a]
                    out[3 + a] = fac[a]
            self.fluct_cell[I] = out

    def push(self, dt: float):
        self.max_speed[None] = 0.0
        self.max_travel[None] = 0.0
        self.nonfinite[None] = 0
        if self.pc.n:
            if self.damping:
                self._fluctuation_factors(dt)
            self._push(self.pc.n, dt)


    def take_impulses(self):
        """(wall, stress) momentum given to the solids since the last call, N s (3-vectors)."""
        w = self.wall_impulse.to_numpy().astype(float).sum(axis=0)
        st = self.stress_impulse.to_numpy().astype(float).sum(axis=0)
        self.wall_impulse.fill(0.0)
        self.stress_impulse.fill(0.0)
        return w, st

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

"""Gas momentum predictor with convection in flux form (``numerics.momentum_convection:
conservative``).

The advective form of ``solver.gas.momentum`` takes each face's own upwind difference
``eps rho (u.grad) u``: what one face's control volume loses is not what the next gains,
and in a swirling chamber fed by 100 m/s jets that loses about half the jets' angular
momentum (measured on the vortex unit: README "Vortex unit"). Here the face's control
volume (from the centre of the cell behind it to the centre of the cell ahead, a cell
wide across) exchanges with its neighbours the mass fluxes of its own faces, each the mean
of the two grid faces it spans (the continuity's fluxes, ``PressureSolver.face_mass_flux``),
carrying the upwind velocity:

    conv = sum_b [ m_hi (u_up,hi - u) - m_lo (u_up,lo - u) ] / h_b

i.e. ``div(m u) - u div(m)``: the flux leaving one control volume enters the next, so the
interior exchanges cancel in any sum and momentum (linear exactly when the continuity
holds; angular up to the grid's truncation) moves only through the boundaries. Same
upwinding (first order) and the same zero-gradient ghosts at walls as the advective form.

Slots of a sub-grid jet (``solver.gas.jets``): their faces bring the slot's mass at rest
(an upwind value of 0), the jet's whole momentum entering as its source: the faces' own
normal momentum, carried through the convection into a bed that is not symmetric about
each slot, gave the gas 7 % more torque than the jets bring (4 mm cells, with solids).

Outlets: a swirl's core sits below the outlet's pressure, and a face at a fixed pressure
with no convection of its own accelerates the gas it draws in without bound (120 m/s back
into the 80 mm chamber in 8 ms). Gas drawn in enters at the outlet's total pressure,
``p_out - rho u^2 / 2`` (the total-pressure inflow of OpenFOAM's ``totalPressure``), implicit
in the face's diagonal; outflow is unchanged.
"""

import numpy as np
import taichi as ti

from ..grid import INLET, WALL
from .momentum import MomentumPredictor


@ti.data_oriented
class FluxFormMomentumPredictor(MomentumPredictor):
    inflow_at_total_pressure = True
    inlet_flux_known = True
    jet_inflow_at_rest = True

    def __init__(self, fields, pressure):
        super().__init__(fields, pressure)
        # the faces' mass fluxes per unit area at the step's start (8 B a face)
        self.m_face = [ti.field(ti.f64, shape=fields.u[a].shape) for a in range(3)]
        # patches whose faces are a sub-grid jet's slot: their mass enters at rest
        jets = [1 if getattr(p.spec, "jet", None) is not None else 0 for p in fields.geometry.patches]
        self.patch_jet = ti.field(ti.i32, shape=max(1, len(jets)))
        if jets:
            self.patch_jet.from_numpy(np.asarray(jets, dtype=np.int32))

    @ti.func
    def _jet_face(self, a: ti.template(), J, inside):
        """Whether face J of axis a (inside the grid) is a jet's slot face."""
        is_jet = False
        if inside:
            if self.f.face_kind[a][J] == INLET:
                if self.patch_jet[self.f.face_patch[a][J]] == 1:
                    is_jet = True
        return is_jet

    @ti.kernel
    def _store_fluxes(self, b: ti.template()):
        f = self.f
        for J in ti.grouped(ti.ndrange(*f.u[b].shape)):
            self.m_face[b][J] = self.pressure.face_mass_flux(b, J, f.u[b][J]) / f.face_area[b]

    def run(self, dt: float):
        for b in range(3):
            self._store_fluxes(b)
        super().run(dt)

    @ti.func
    def _flux(self, b: ti.template(), J):
        """Mass flux per unit area (kg/(m^2 s), along +b) through face J of axis b; 0 outside."""
        Jw, inside = self.f.wrap_face(b, J)
        m = 0.0
        if inside:
            m = self.m_face[b][Jw]
        return m

    @ti.func
    def _cv_fluxes(self, a: ti.template(), b: ti.template(), I):
        """Mass fluxes per unit area (hi, lo) through the two faces across b of face I's
        control volume (axis a)."""
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        eb = ti.Vector([0, 0, 0])
        eb[b] = 1
        hi = 0.0
        lo = 0.0
        if ti.static(b == a):
            # the control volume's faces are the centres of the cells ahead and behind
            hi = 0.5 * (self._flux(a, I) + self._flux(a, I + ea))
            lo = 0.5 * (self._flux(a, I - ea) + self._flux(a, I))
        else:
            # its faces across b: the b-faces of the two cells it spans, averaged
            hi = 0.5 * (self._flux(b, I - ea + eb) + self._flux(b, I + eb))
            lo = 0.5 * (self._flux(b, I - ea) + self._flux(b, I))
        return hi, lo

    @ti.func
    def _gas_corners(self, a: ti.template(), b: ti.template(), I):
        """Whether the corners of face I's control volume across b (hi, lo) have gas in all
        four cells around them (face I's own two cells are gas)."""
        f = self.f
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        eb = ti.Vector([0, 0, 0])
        eb[b] = 1
        return (f.is_fluid(I - ea + eb) == 1 and f.is_fluid(I + eb) == 1,
                f.is_fluid(I - ea - eb) == 1 and f.is_fluid(I - eb) == 1)

    @ti.func
    def convection(self, a: ti.template(), I, u0, eps, rho):
        f = self.f
        h = ti.static(f.h)
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        conv = 0.0
        for b in ti.static(range(3)):
            eb = ti.Vector([0, 0, 0])
            eb[b] = 1
            hi, lo = self._cv_fluxes(a, b, I)
            up = self.face_value(a, I, b, 1, 1.0)
            dn = self.face_value(a, I, b, -1, 1.0)
            if ti.static(b == a):
                Jh, ih = f.wrap_face(a, I + ea)
                Jl, il = f.wrap_face(a, I - ea)
                if self._jet_face(a, Jh, ih):
                    up = 0.0
                if self._jet_face(a, Jl, il):
                    dn = 0.0
            sym_hi = False
            sym_lo = False
            if ti.static(a < 2 and b < 2 and b != a):
                # a corner of the horizontal plane with gas in its four cells
                sym_hi, sym_lo = self._gas_corners(a, b, I)
            if sym_hi:
                conv += (self._corner_flux(a, b, I + eb, u0, up, hi) - u0 * hi) / h[b]
            elif hi < 0.0:
                conv += hi * (up - u0) / h[b]
            if sym_lo:
                conv -= (self._corner_flux(a, b, I, dn, u0, lo) - u0 * lo) / h[b]
            elif lo > 0.0:
                conv -= lo * (dn - u0) / h[b]
        return conv

    @ti.func
    def wall_flux(self, a: ti.template(), I, u0):
        """The a-momentum (per unit volume and time) face I's control volume hands to walls:
        the fluxes through its boundaries with no solved control volume beyond (a stair step's
        corner, where mass crosses into a wall face's half cell, and a wall face ahead along
        a). ``convection`` counts them as leaving; no face receives them, so they are the
        walls' share of the convection (``solver.torque_ledger``: ``convection_walls``)."""
        f = self.f
        h = ti.static(f.h)
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        out = 0.0
        for b in ti.static(range(2)):
            hi, lo = self._cv_fluxes(a, b, I)
            if ti.static(b == a):
                Jh, ih = f.wrap_face(a, I + ea)
                Jl, il = f.wrap_face(a, I - ea)
                if ih and f.face_kind[a][Jh] == WALL and hi > 0.0:
                    out += hi * u0 / h[a]
                if il and f.face_kind[a][Jl] == WALL and lo < 0.0:
                    out -= lo * u0 / h[a]
            elif ti.static(a < 2):
                gas_hi, gas_lo = self._gas_corners(a, b, I)
                if not gas_hi:
                    out += hi * u0 / h[b]
                if not gas_lo:
                    out -= lo * u0 / h[b]
        return out

    @ti.func
    def inlet_flux(self, a: ti.template(), I, u0):
        """The a-momentum (per unit volume and time) face I's control volume takes in from an
        inlet face ahead or behind along a: the slots' own normal inflow as the convection
        carries it (``solver.torque_ledger``: part of ``jets``)."""
        f = self.f
        h = ti.static(f.h)
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        out = 0.0
        hi, lo = self._cv_fluxes(a, a, I)
        Jh, ih = f.wrap_face(a, I + ea)
        Jl, il = f.wrap_face(a, I - ea)
        if ih and f.face_kind[a][Jh] == INLET and hi < 0.0 and not self._jet_face(a, Jh, ih):
            out -= hi * f.u[a][Jh] / h[a]
        if il and f.face_kind[a][Jl] == INLET and lo > 0.0 and not self._jet_face(a, Jl, il):
            out += lo * f.u[a][Jl] / h[a]
        return out

    @ti.func
    def _corner_flux(self, a: ti.template(), b: ti.template(), K, u_lo, u_hi, m_b):
        """The flux of a-momentum across b at the corner between a-faces K - eb and K
        (velocities u_lo, u_hi), m_b the mass flux across it: central (``m_b m_a / (eps rho)``,
        the velocity carried being the a-faces' mass flux at the corner over the corner's
        gas density, the four cells' mean: uniform flow stays uniform over a bed's edge, and
        the flux is the b-momentum's across a at the same corner), less a dissipation
        symmetric in a and b, ``nu (du_a/db + du_b/da)`` with ``nu = max(|m_a| h_a, |m_b| h_b) / 2``,
        the same stress the b-momentum's flux across a takes at that corner, so the pair moves
        no angular momentum about a vertical axis (upwind's own dissipation, ``|m_b| du_a / 2``
        alone, is not symmetric: its corner fluxes do not cancel in the torque). At least
        upwind's dissipation on either axis, hence as stable."""
        f = self.f
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        eb = ti.Vector([0, 0, 0])
        eb[b] = 1
        m_a = 0.5 * (self._flux(a, K - eb) + self._flux(a, K))
        nu = 0.5 * ti.max(ti.abs(m_a) * f.h[a], ti.abs(m_b) * f.h[b])
        # the two b-faces meeting at the corner, behind and ahead along a
        Jb, _ = f.wrap_face(b, K - ea)
        Ja, _ = f.wrap_face(b, K)
        du_b = f.u[b][Ja] - f.u[b][Jb]
        rho_eps = 0.0
        for c in ti.static(range(4)):
            C, _ = f.wrap_cell(K - (ea if c % 2 == 0 else ti.Vector([0, 0, 0]))
                               - (eb if c >= 2 else ti.Vector([0, 0, 0])))
            rho_eps += 0.25 * f.eps_g[C] * f.rho[C]
        return m_b * m_a / rho_eps - nu * ((u_hi - u_lo) / f.h[b] + du_b / f.h[a])

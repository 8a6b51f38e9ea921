"""Angular momentum about the vessel axis (the vertical line x = y = 0): a vortex unit's
torque ledger.

Per step, after the gas step (``Model._step``), the torques on the gas, N m, each
integrated over the step (N m s, f64 totals):

* ``jets``: what the sub-grid jets' sources gave (``solver.gas.jets``) plus the inlet
  faces' own inflow of angular momentum as the flux-form convection carries it
  (``inlet_flux``; the advective form: their normal velocity at the jet density);
  ``jets_nominal`` the same with the faces' inflow at the jet density and no solids: by
  construction the jets' ``m U (r_port x d)_z``;
* ``outlet``: the angular momentum the gas carries out, ``m_f (x v - y u)`` over the
  outlet faces with the cells' centre velocities (leaving positive);
* ``gas_wall``: the walls' viscous torque on the gas (its sign: given to the gas), from
  the no-slip ghost of the predictor: a face with a wall beside it along b feels
  ``-2 mu eps_f u / h_b^2`` per unit volume;
* ``drag``: the interphase drag on the gas, ``K (U_s - u)`` on each face;
* ``pressure_gas``: ``-eps_f dp/dx`` on each face; ``pressure_all``: ``-dp/dx`` (the
  walls' pressure torque on gas and solids together: zero on a true cylinder, the stair
  steps' remainder on a grid);
* ``convection``: the discrete convection's own torque (``MomentumPredictor.convection``);
  ``convection_walls``: the part of it the walls take (its sign: taken from the gas), the
  momentum the flux form hands through a stair step's corner into a wall face's half cell,
  where no control volume receives it (``FluxFormMomentumPredictor.wall_flux``): in a
  closed stair-stepped cylinder these two cancel, the interior exchanges conserving the
  angular momentum;

and, when read (``content``), the angular momentum of the gas (``eps rho u`` on the faces)
and of the solids (the parcels). The torque the gas gives the solids is
``-(drag + pressure_gas - pressure_all)``; what the walls take from the solids is
inferred from the solids' own content (the solids models count wall impulses, not their
torque). Convection is in advective form (``solver.gas.momentum``) and conserves no angular
momentum exactly: the gas ledger's residual measures that (``reactor_designer.design_vortex``).

Sums run over the x and y faces: only they carry a torque about a vertical axis.
Allocated only when the scene has jets (``Model``), after the first kernel ran.
"""
import math

import numpy as np
import taichi as ti

from .grid import INTERIOR, OUTLET

f64 = ti.f64

TERMS = ("jets", "outlet", "gas_wall", "drag", "pressure_gas", "pressure_all", "convection", "viscous",
         "jet_source", "convection_walls", "jets_nominal")


@ti.data_oriented
class TorqueLedger:
    def __init__(self, gas, parcels, jets, momentum):
        self.f = gas
        self.parcels = parcels
        self.jets = jets
        self.momentum = momentum        # the predictor: its convection, as the step took it
        self.totals = {k: 0.0 for k in TERMS}

    @ti.func
    def _lever(self, a: ti.template(), I, F):
        """Torque about the axis of a force F along axis a on face I of axis a."""
        f = self.f
        x = f.origin[0] + (ti.cast(I[0], f64) + ti.static(0.0 if a == 0 else 0.5)) * f.h[0]
        y = f.origin[1] + (ti.cast(I[1], f64) + ti.static(0.0 if a == 1 else 0.5)) * f.h[1]
        t = 0.0
        if ti.static(a == 0):
            t = -y * F
        else:
            t = x * F
        return t

    @ti.kernel
    def _face_terms(self, a: ti.template()) -> ti.types.vector(9, f64):
        """(gas_wall, drag, pressure_gas, pressure_all, angular momentum, convection, viscous,
        convection_walls, convection_inlets) over the faces of axis a."""
        f = self.f
        V = ti.static(f.cell_volume)
        mu = ti.static(f.mu)
        h = ti.static(f.h)
        out = ti.Vector([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        for I in ti.grouped(ti.ndrange(*f.u[a].shape)):
            if f.face_kind[a][I] == INTERIOR:
                L, _ = f.wrap_cell(I - ea)
                R, _ = f.wrap_cell(I)
                eps = f.eps_face[a][I]
                u0 = f.u[a][I]
                wall = 0.0
                for b in ti.static(range(3)):
                    if ti.static(b != a):
                        for s in ti.static((-1, 1)):
                            e = ti.Vector([0, 0, 0])
                            e[b] = s
                            if not (f.is_fluid(I + e - ea) and f.is_fluid(I + e)):
                                wall += -2.0 * mu * eps * u0 / (h[b] * h[b])
                visc = 0.0
                for b in ti.static(range(3)):
                    up = self.momentum.face_value(a, I, b, 1, -1.0)
                    dn = self.momentum.face_value(a, I, b, -1, -1.0)
                    visc += mu * eps * (up - 2.0 * u0 + dn) / (h[b] * h[b])
                drag = f.k_drag_us[a][I] - f.k_drag[a][I] * u0
                dpdx = (f.p[R] - f.p[L]) / h[a]
                rho = 0.5 * (f.rho[L] + f.rho[R])
                conv = self.momentum.convection(a, I, u0, eps, rho)
                out += ti.Vector([self._lever(a, I, wall * V), self._lever(a, I, drag * V),
                                  self._lever(a, I, -eps * dpdx * V), self._lever(a, I, -dpdx * V),
                                  self._lever(a, I, eps * rho * u0 * V), self._lever(a, I, -conv * V),
                                  self._lever(a, I, visc * V),
                                  self._lever(a, I, self.momentum.wall_flux(a, I, u0) * V),
                                  self._lever(a, I, self.momentum.inlet_flux(a, I, u0) * V)])
        return out

    @ti.kernel
    def _outlet(self) -> f64:
        """Angular momentum leaving through the outlet faces of axis z, N m."""
        f = self.f
        A = ti.static(f.face_area[2])
        tq = 0.0
        for I in ti.grouped(ti.ndrange(*f.u[2].shape)):
            if f.face_kind[2][I] == OUTLET:
                C, side = f.boundary_cell(2, I)
                m_out = ti.cast(side, f64) * f.eps_face[2][I] * f.rho[C] * f.u[2][I] * A
                ux = 0.5 * (f.u[0][C] + f.u[0][C + ti.Vector([1, 0, 0])])
                uy = 0.5 * (f.u[1][C] + f.u[1][C + ti.Vector([0, 1, 0])])
                x = f.origin[0] + (ti.cast(C[0], f64) + 0.5) * f.h[0]
                y = f.origin[1] + (ti.cast(C[1], f64) + 0.5) * f.h[1]
                tq += m_out * (x * uy - y * ux)
        return tq

    @ti.kernel
    def _solids(self, n: ti.i32) -> f64:
        pc = self.parcels
        L = 0.0
        for p in range(n):
            if pc.cell[p] >= 0:
                m = ti.cast(pc.w[p], f64) * ti.cast(pc.rho[p], f64) * (math.pi / 6.0) * ti.cast(pc.d[p], f64) ** 3
                v = ti.cast(pc.v[p], f64)
                L += m * (pc.x[p][0] * v[1] - pc.x[p][1] * v[0])
        return L

    def rates(self, jet_torque: float) -> dict:
        """The torques on the gas now, N m (``TERMS``; ``jet_torque`` the source's torque)."""
        v = self._face_terms(0).to_numpy() + self._face_terms(1).to_numpy()
        nominal = jet_torque + self.jets.face_torque()
        inflow = float(v[8]) if self.momentum.inlet_flux_known else self.jets.face_torque()
        return {"jets": jet_torque + inflow, "jets_nominal": nominal, "outlet": float(self._outlet()),
                "gas_wall": float(v[0]), "drag": float(v[1]), "pressure_gas": float(v[2]),
                "pressure_all": float(v[3]), "convection": float(v[5]), "viscous": float(v[6]),
                "jet_source": jet_torque, "convection_walls": float(v[7])}

    def add_step(self, dt: float, jet_torque: float):
        for k, v in self.rates(jet_torque).items():
            self.totals[k] += v * dt

    def content(self) -> dict:
        """Angular momentum of the gas and of the solids now, kg m^2/s."""
        v = self._face_terms(0).to_numpy() + self._face_terms(1).to_numpy()
        return {"gas": float(v[4]), "solids": float(self._solids(self.parcels.n)) if self.parcels.n else 0.0}

    def state(self) -> dict:
        return {"totals_Nms": np.array([self.totals[k] for k in TERMS])}

    def load_state(self, st: dict):
        t = st.get("totals_Nms")
        if t is not None and len(t) == len(TERMS):
            self.totals = {k: float(x) for k, x in zip(TERMS, t)}

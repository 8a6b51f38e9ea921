"""Transport of gas scalars (specific enthalpy, mass fractions) with the step's own mass fluxes.

    M_c^{n+1} phi_c^{n+1} = M_c^n phi_c^n + dt (sum_in m phi_upwind - sum_out m phi_c)

First-order upwind on the face mass fluxes m that the pressure equation balanced (recorded
by ``FluxRecord`` inside the gas step, before the density update), so a transported
quantity is conserved exactly as the gas mass is, and the cell mass at the end, M^n + dt
(in - out), is the one continuity gives. The step is split into N equal sub-steps with the
mass varying linearly between M^n and M^{n+1}; N is the smallest count for which every
cell keeps a non-negative share of its own old content (dt/N * out <= 0.9 M), so each new
value is a convex combination of the old cell value, its upwind neighbours and the inlet
values: mass fractions stay in [0, 1] and sum to one, temperatures stay between the
extremes, at whatever time step the hydrodynamics allow (a sharp front included).

Inlets carry their patch's value (``phi_in``); outlet backflow carries the cell's own
value. ``boundary`` accumulates, per scalar, what the inlets brought in and the outlets
took out over the last ``advance`` (content units: phi x kg), for the ledgers.
"""
import math

import taichi as ti

from ..grid import INLET, INTERIOR, OUTLET

f64 = ti.f64

#: share of a cell's old content that one sub-step may send out (< 1 keeps it bounded)
MAX_OUT_SHARE = 0.9
#: sub-steps beyond this mean a nearly empty gas cell: refused rather than run for ever
MAX_SUBSTEPS = 1000


@ti.data_oriented
class FluxRecord:
    """Face mass fluxes (kg/s along +axis) and old cell gas masses (kg) of the current step."""

    def __init__(self, fields, pressure):
        self.f = fields
        self.pressure = pressure
        self.m = [ti.field(f64, shape=fields.u[a].shape) for a in range(3)]
        self.m_old = ti.field(f64, shape=fields.shape)

    @ti.kernel
    def _record_faces(self, a: ti.template()):
        f = self.f
        ti.loop_config(serialize=f.serial)
        for I in ti.grouped(ti.ndrange(*self.m[a].shape)):
            kind = f.face_kind[a][I]
            m = 0.0
            if kind == INTERIOR or kind == INLET or kind == OUTLET:
                m = self.pressure.face_mass_flux(a, I, f.u[a][I])
            self.m[a][I] = m

    @ti.kernel
    def _record_mass(self):
        f = self.f
        ti.loop_config(serialize=f.serial)
        for I in ti.grouped(ti.ndrange(*self.m_old.shape)):
            self.m_old[I] = f.cell_volume * f.eps_g_prev[I] * f.rho[I] if f.fluid[I] else 0.0

    def record(self):
        for a in range(3):
            self._record_faces(a)
        self._record_mass()


@ti.data_oriented
class ScalarTransport:
    """``n`` gas scalars per cell (``phi[s, i, j, k]``), advanced with a FluxRecord."""

    def __init__(self, fields, record: FluxRecord, n: int):
        self.f = fields
        self.rec = record
        self.n = int(n)
        shape = (self.n, *fields.shape)
        self.phi = ti.field(f64, shape=shape)
        self._new = ti.field(f64, shape=shape)
        self.phi_in = ti.field(f64, shape=(self.n, max(1, fields.n_patches)))
        self.boundary = ti.field(f64, shape=(self.n, 2))     # [s, 0] in, [s, 1] out (content)
        self.last_substeps = 0

    @ti.func
    def _in_out(self, I, dt):
        """(inflow, outflow) mass of cell I over dt through its six faces (kg)."""
        f = self.f
        inflow = 0.0
        outflow = 0.0
        for a in ti.static(range(3)):
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            lo, _ = f.wrap_face(a, I)
            hi, _ = f.wrap_face(a, I + ea)
            m_lo = self.rec.m[a][lo] * dt
            m_hi = self.rec.m[a][hi] * dt
            inflow += ti.max(m_lo, 0.0) + ti.max(-m_hi, 0.0)
            outflow += ti.max(-m_lo, 0.0) + ti.max(m_hi, 0.0)
        return inflow, outflow

    @ti.kernel
    def _max_out_share(self, dt: f64) -> f64:
        f = self.f
        r = 0.0
        ti.loop_config(serialize=f.serial)
        for I in ti.grouped(ti.ndrange(*f.shape)):
            if f.fluid[I]:
                inflow, outflow = self._in_out(I, dt)
                m0 = self.rec.m_old[I]
                m_low = ti.min(m0, m0 + inflow - outflow)
                if outflow > 0.0:
                    ti.atomic_max(r, outflow / ti.max(m_low, 1e-300))
        return r

    @ti.func
    def _upwind(self, s, a: ti.template(), face, nb, I):
        """Value carried into cell I through ``face`` (axis a) from neighbour cell ``nb``."""
        f = self.f
        kind = f.face_kind[a][face]
        v = self.phi[s, I]                      # outlet backflow: the cell's own value
        if kind == INLET:
            v = self.phi_in[s, f.face_patch[a][face]]
        elif kind == INTERIOR:
            v = self.phi[s, nb]
        return v

    @ti.kernel
    def _substep(self, dts: f64, k: ti.i32):
        f = self.f
        ti.loop_config(serialize=f.serial)
        for I in ti.grouped(ti.ndrange(*f.shape)):
            if f.fluid[I]:
                inflow, outflow = self._in_out(I, dts)
                m_s = self.rec.m_old[I] + k * (inflow - outflow)
                den = m_s + inflow - outflow
                for s in range(self.n):       # a loop, not unrolled: LLVM compiles one body
                    num = self.phi[s, I] * (m_s - outflow)
                    for a in ti.static(range(3)):
                        ea = ti.Vector([0, 0, 0])
                        ea[a] = 1
                        lo, _ = f.wrap_face(a, I)
                        hi, _ = f.wrap_face(a, I + ea)
                        L, _ = f.wrap_cell(I - ea)
                        R, _ = f.wrap_cell(I + ea)
                        m_lo = self.rec.m[a][lo] * dts
                        m_hi = self.rec.m[a][hi] * dts
                        # what comes in is added once; a boundary face's share also goes
                        # to the ledger (outflow positive out)
                        klo = f.face_kind[a][lo]
                        khi = f.face_kind[a][hi]
                        if m_lo > 0.0:
                            c = m_lo * self._upwind(s, a, lo, L, I)
                            num += c
                            if klo == INLET or klo == OUTLET:
                                self.boundary[s, 0] += c
                        elif klo == INLET or klo == OUTLET:
                            self.boundary[s, 1] -= m_lo * self.phi[s, I]
                        if m_hi < 0.0:
                            c = -m_hi * self._upwind(s, a, hi, R, I)
                            num += c
                            if khi == INLET or khi == OUTLET:
                                self.boundary[s, 0] += c
                        elif khi == INLET or khi == OUTLET:
                            self.boundary[s, 1] += m_hi * self.phi[s, I]
                    self._new[s, I] = num / den if den > 0.0 else self.phi[s, I]

    @ti.kernel
    def _accept(self):
        for s, i, j, k in self.phi:
            if self.f.fluid[i, j, k]:
                self.phi[s, i, j, k] = self._new[s, i, j, k]

    def advance(self, dt: float) -> int:
        """Advance every scalar over the step just taken; returns the sub-step count."""
        share = float(self._max_out_share(dt))
        n_sub = max(1, math.ceil(share / MAX_OUT_SHARE))
        if n_sub > MAX_SUBSTEPS:
            raise FloatingPointError(f"scalar transport: a gas cell sends {share:.3g} times its gas out in one step; "
                                     "the gas there is nearly gone (reduce numerics.dt_max)")
        self.boundary.fill(0.0)
        for k in range(n_sub):
            self._substep(dt / n_sub, k)
            self._accept()
        self.last_substeps = n_sub
        return n_sub

    def boundary_totals(self):
        """(in, out) content per scalar over the last ``advance``: NumPy arrays."""
        b = self.boundary.to_numpy()
        return b[:, 0], b[:, 1]

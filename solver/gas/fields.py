"""Gas-phase Taichi fields and the grid geometry they live on.

All gas fields are f64: pressure, density and the velocities that make up mass fluxes
must be f64 for the mass ledger to close to 1e-9 (an f32 velocity alone would round the
flux at 1e-7). Gas fields are per cell, not per parcel, so this costs little memory
(about 0.4 kB per cell with the pressure solver's work arrays).

Coupling inputs written by the solids model each step:
* ``eps_g`` (cells): gas volume fraction (``eps_g_prev``: the one of the previous step),
* ``k_drag[a]`` (faces of axis a): sum over parcels of the linearised drag coefficient per
  unit volume, ``sum W m_p D_p/(1 + dt D_p) S_a(x_p) / V`` in kg m^-3 s^-1 (``D_p`` the
  parcel's drag rate, the denominator its semi-implicit push), with ``S_a`` the very weights
  that interpolate the face velocity ``u_a`` to the parcel (the gas on the face sees
  ``-k_drag (u_a - u_s)``), so the gas pays exactly the drag the parcels feel,
* ``k_drag_us[a]``: the same weighted by the parcel velocity component advanced by its
  non-drag acceleration over the step (``v + dt a``), so that
  ``k_drag_us / k_drag`` is the drag-weighted solids velocity on the face,
* ``eps_face[a]``: the gas fraction on the face that the momentum equation uses,
  ``1 - sum W V_p S_a(x_p) / V``: the solids fraction with the weights that interpolate the
  pressure gradient to the parcels, so that the pressure force on the gas and on the
  parcels add up to the pressure drop (continuity keeps the cell fractions averaged).
Wall faces take no share; on inlet and outlet faces the sums are per unit volume of the
half cell the face closes.
"""

import numpy as np
import taichi as ti

from .. import runtime
from ..grid import GridGeometry, INTERIOR, WALL, INLET, OUTLET  # noqa: F401

f64 = ti.f64


@ti.data_oriented
class GasFields:
    """Allocates and owns every gas field of a scene; uploads the geometry once."""

    def __init__(self, scene, geometry: GridGeometry):
        g = scene.grid
        self.scene = scene
        self.geometry = geometry
        self.shape = tuple(int(n) for n in g.shape)
        self.h = tuple(float(x) for x in g.cell_size)
        self.origin = tuple(float(x) for x in g.origin)
        self.periodic = tuple(bool(p) for p in g.periodic)
        # the cell size that limits travel: over the axes anything can cross a cell along (more
        # than one cell, or periodic); a quasi-2-D slice one cell deep between walls has no
        # face to cross in its depth (its gas velocity there is zero, its parcels reflect)
        open_axes = [h for h, n, per in zip(self.h, self.shape, self.periodic) if n > 1 or per]
        self.travel_h = float(min(open_axes or self.h))
        self.cell_volume = float(g.cell_volume)
        self.face_area = tuple(self.h[(a + 1) % 3] * self.h[(a + 2) % 3] for a in range(3))
        self.gravity = tuple(float(x) for x in scene.physics.gravity)
        self.mu = float(scene.gas.viscosity_Pa_s)
        self.R_specific = float(scene.gas.specific_gas_constant)
        self.T0 = float(scene.gas.temperature_K)
        n = self.shape
        fshape = [tuple(n[b] + (1 if b == a else 0) for b in range(3)) for a in range(3)]
        # loops over the cells and faces of a small grid run on one thread (compiled in)
        self.serial = runtime.serial_loops(n[0] * n[1] * n[2])

        # cell fields
        self.fluid = ti.field(ti.i8, shape=n)
        # 1 where the cell's 26 neighbours are gas too, unwrapped (``GridGeometry.deep``)
        self.deep = ti.field(ti.i8, shape=n)
        self.p = ti.field(f64, shape=n)
        self.rho = ti.field(f64, shape=n)
        self.eps_g = ti.field(f64, shape=n)
        self.eps_g_prev = ti.field(f64, shape=n)
        # face fields, one per axis
        self.k_drag = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        self.k_drag_us = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        self.eps_face = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        self.u = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        self.u_star = [ti.field(f64, shape=fshape[a]) for a in range(3)]
        self.d_coef = [ti.field(f64, shape=fshape[a]) for a in range(3)]   # eps_f / a_f
        self.face_kind = [ti.field(ti.i8, shape=fshape[a]) for a in range(3)]
        # (i16: a scene has a few dozen patches at most; checked in ``upload_geometry``)
        self.face_patch = [ti.field(ti.i16, shape=fshape[a]) for a in range(3)]

        # boundary patch data: mass flux (inlets, kg m^-2 s^-1 into the vessel) and pressure (outlets)
        npatch = max(1, len(geometry.patches))
        self.n_patches = len(geometry.patches)
        self.patch_mass_flux = ti.field(f64, shape=npatch)
        self.patch_pressure = ti.field(f64, shape=npatch)
        # p / rho per cell (R T / M) once an effect makes the gas non-isothermal or of
        # varying composition (``enable_variable_eos``); None: rho = p / (R_s T0) everywhere
        self.RT = None
        self.variable_eos = False
        # work fields that the grid's linear systems share, one solve at a time
        # (``solver.linear_system._scratch``, ``solver.gas.multigrid._hierarchy``)
        self.solve_scratch = {}
        self.upload_geometry()

    def enable_variable_eos(self):
        """Allocate ``RT`` (p / rho, J/kg, per cell), filled with the scene's R_s T0.

        Called by the effects that change temperature or composition, before any kernel is
        compiled; the owners of T and Y refresh ``RT`` after each step. The next pressure
        equation then expands or contracts the gas that heated or changed molar mass."""
        if self.RT is None:
            self.RT = ti.field(f64, shape=self.shape)
            self.RT.fill(self.R_specific * self.T0)
            self.variable_eos = True
        return self.RT

    # ------------------------------------------------------------------ set-up
    def upload_geometry(self):
        geo = self.geometry
        if len(geo.patches) > np.iinfo(np.int16).max:
            raise ValueError(f"the grid has {len(geo.patches)} boundary patches (inlets and outlets); "
                             f"at most {np.iinfo(np.int16).max} are supported")
        self.fluid.from_numpy(geo.fluid.astype(np.int8))
        self.deep.from_numpy(geo.deep.astype(np.int8))
        for a in range(3):
            self.face_kind[a].from_numpy(geo.face_kind[a])
            self.face_patch[a].from_numpy(geo.face_patch[a].astype(np.int16))
        flux = np.zeros(max(1, self.n_patches))
        pres = np.zeros(max(1, self.n_patches))
        for i, p in enumerate(geo.patches):
            if p.kind == INLET:
                flux[i] = p.spec.mass_flow_kg_s / p.area_m2
            else:
                pres[i] = p.spec.pressure_Pa
        self.patch_mass_flux.from_numpy(flux)
        self.patch_pressure.from_numpy(pres)
        self.eps_g.fill(1.0)
        self.eps_g_prev.fill(1.0)
        for a in range(3):
            self.eps_face[a].fill(1.0)

    def set_inlet_mass_flow(self, name: str, mass_flow_kg_s: float):
        """Change an inlet's mass flow during a run (schedules, flow switched on or off)."""
        for i, p in enumerate(self.geometry.patches):
            if p.name == name and p.kind == INLET:
                self.patch_mass_flux[i] = mass_flow_kg_s / p.area_m2
                return
        raise KeyError(f"gas inlet {name!r} not found")

    @property
    def inflow_kg_s(self) -> float:
        return float(sum(p.spec.mass_flow_kg_s for p in self.geometry.patches if p.kind == INLET))

    def memory_bytes(self) -> int:
        ncell = int(np.prod(self.shape))
        # 6 f64 cell fields + 2 i8 ; 3 axes x (6 f64 + i8 + i16) faces
        return ncell * (6 * 8 + 2) + 3 * ncell * (6 * 8 + 1 + 2)

    # ------------------------------------------------------------------ helpers for kernels
    @ti.func
    def wrap_cell(self, I):
        """Cell index with periodic wrap; returns (index, inside)."""
        J = I
        inside = True
        for b in ti.static(range(3)):
            if ti.static(self.periodic[b]):
                if J[b] < 0:
                    J[b] += self.shape[b]
                elif J[b] >= self.shape[b]:
                    J[b] -= self.shape[b]
            else:
                if J[b] < 0 or J[b] >= self.shape[b]:
                    inside = False
        return J, inside

    @ti.func
    def is_fluid(self, I) -> ti.i32:
        J, inside = self.wrap_cell(I)
        r = 0
        if inside:
            r = ti.cast(self.fluid[J], ti.i32)
        return r

    @ti.func
    def wrap_face(self, a: ti.template(), I):
        """Face index of axis ``a`` with periodic wrap (faces 0 and n coincide); (index, inside)."""
        J = I
        inside = True
        for b in ti.static(range(3)):
            nb = self.shape[b] + (1 if b == a else 0)
            if ti.static(self.periodic[b]):
                period = self.shape[b]
                if J[b] < 0:
                    J[b] += period
                elif J[b] >= nb:
                    J[b] -= period
            else:
                if J[b] < 0 or J[b] >= nb:
                    inside = False
        return J, inside

    @ti.func
    def boundary_cell(self, a: ti.template(), I):
        """The gas cell next to boundary face I of axis a, and the side the gas lies on:
        (cell, side), side +1 when the gas is on the low-index side of the face."""
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        side = 1
        C = I - ea
        if self.is_fluid(I) == 1:
            side = -1
            C = I
        C, _ = self.wrap_cell(C)
        return C, side

    @ti.func
    def solved_face(self, a: ti.template(), I):
        """Face I if the gas solves its velocity (interior, outlet); for a wall or inlet face
        the solved face across its gas cell. Returns (face, ok); ok 0 when there is none."""
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        F = I
        ok = 1
        kind = self.face_kind[a][I]
        if kind != INTERIOR and kind != OUTLET:
            ok = 0
            if self.is_fluid(I - ea) + self.is_fluid(I) == 1:
                C, side = self.boundary_cell(a, I)
                G = I + ea if side == -1 else I - ea
                Gw, inside = self.wrap_face(a, G)
                if inside:
                    kg = self.face_kind[a][Gw]
                    if kg == INTERIOR or kg == OUTLET:
                        F = Gw
                        ok = 1
        return F, ok

    @ti.func
    def inlet_gradient(self, a: ti.template(), I):
        """dp/dx_a on inlet face I from the steady momentum balance of the half cell between
        the face and its cell centre, ``eps dp/dx = K (U_s - u) + eps rho g_a`` with the
        face's deposited drag sums and gas fraction (inertia and viscosity neglected: the
        inflow velocity is fixed there). The inlet pressure is ``p_C + side h/2 dp/dx``."""
        C, side = self.boundary_cell(a, I)
        return ((self.k_drag_us[a][I] - self.k_drag[a][I] * self.u[a][I]) / self.eps_face[a][I]
                + self.rho[C] * self.gravity[a])

    @ti.kernel
    def gas_mass(self) -> ti.f64:
        m = 0.0
        ti.loop_config(serialize=self.serial)
        for I in ti.grouped(ti.ndrange(*self.p.shape)):
            if self.fluid[I]:
                m += self.eps_g[I] * self.rho[I]
        return m * self.cell_volume

    @ti.func
    def eos_density(self, I):
        """Ideal-gas density of cell I at its current pressure: p / RT."""
        r = 0.0
        if ti.static(self.variable_eos):
            r = self.p[I] / self.RT[I]
        else:
            r = self.p[I] / (self.R_specific * self.T0)
        return r

    @ti.kernel
    def update_density_from_pressure(self):
        """Ideal gas: rho = p / (R_s T) (per cell once the gas has a temperature field)."""
        ti.loop_config(serialize=self.serial)
        for I in ti.grouped(ti.ndrange(*self.p.shape)):
            if self.fluid[I]:
                self.rho[I] = self.eos_density(I)

    def hydrostatic_profile(self, p_ref: float, z_ref: float, extra_weight_Pa_per_m=None) -> np.ndarray:
        """Discrete hydrostatic pressure at cell-centre heights (gravity along z only).

        ``p_ref`` holds at height ``z_ref``; between centres p_k - p_{k+1} = dz g (rho_k +
        rho_{k+1}) / 2 with rho = p / (R_s T), solved exactly, so a gas at rest stays at rest
        to round-off. ``extra_weight_Pa_per_m`` (length nz) adds a known weight per height,
        e.g. a bed's.
        """
        nz, dz = self.shape[2], self.h[2]
        g = -self.gravity[2]
        zc = self.origin[2] + (np.arange(nz) + 0.5) * dz
        c = dz * g / (2.0 * self.R_specific * self.T0)
        extra = np.zeros(nz) if extra_weight_Pa_per_m is None else np.asarray(extra_weight_Pa_per_m, float)
        # start from the cell nearest z_ref (half-step from a face when z_ref is on a face)
        k0 = int(np.clip(np.floor((z_ref - self.origin[2]) / dz), 0, nz - 1))
        p = np.zeros(nz)
        dz0 = zc[k0] - z_ref
        c0 = abs(dz0) * g / (2.0 * self.R_specific * self.T0)
        if dz0 <= 0:   # centre below the reference: pressure higher
            p[k0] = (p_ref * (1 + c0) + abs(dz0) * extra[k0]) / (1 - c0)
        else:
            p[k0] = (p_ref * (1 - c0) - abs(dz0) * extra[k0]) / (1 + c0)
        for k in range(k0 - 1, -1, -1):
            p[k] = (p[k + 1] * (1 + c) + dz * 0.5 * (extra[k] + extra[k + 1])) / (1 - c)
        for k in range(k0 + 1, nz):
            p[k] = (p[k - 1] * (1 - c) - dz * 0.5 * (extra[k] + extra[k - 1])) / (1 + c)
        return p

    def set_pressure_column(self, p_of_k: np.ndarray):
        """Set p (and rho) from a vertical profile, the same in every column."""
        nx, ny, nz = self.shape
        p = np.broadcast_to(np.asarray(p_of_k, float)[None, None, :], (nx, ny, nz)).copy()
        self.p.from_numpy(p)
        self.update_density_from_pressure()

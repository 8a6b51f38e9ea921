"""``heat_transfer``: gas total enthalpy, parcel temperature, gas-particle convection, walls.

Per step, after the parcels moved (``transport`` then ``after_parcels`` slots):

1. the gas specific total enthalpy h (sensible + formation, Cantera tables) is carried
   with the step's mass fluxes (``solver.gas.scalar_transport``: bounded, conservative);
   inlets bring h(T_in, Y_in); T follows from h and the composition;
2. gas-particle convection, Ranz & Marshall (1952)::

       Nu = h_p d_p / k_g = 2 + 0.6 Re_p^(1/2) Pr^(1/3),  Re_p = eps_g rho_g |u_g - v_p| d_p / mu_g

   (single spheres, Re_p up to ~ 1e4 in their data, and used in MFiX for beds with Re_p
   carrying eps_g), with the *real* particle diameter: a parcel of W particles exchanges
   W h_p pi d_p^2 (T_g - T_p). It is implicit per gas cell, gas and parcels together:
   with HA and MC a parcel's conductance and heat capacity, its backward-Euler update
   ``MC (T_p' - T_p) = dt HA (T_g' - T_p')`` eliminates into the cell's
   ``M c_g (T_g' - T_g) = -dt sum K_p (T_g' - T_p)``, ``K_p = HA MC / (MC + dt HA)``, a
   scalar equation per cell (with cp the secant of the tabulated h over the change, so the
   gas lands on the temperature its new enthalpy has). Stable and monotone at any dt (a dense FCC cell relaxes in
   microseconds against millisecond steps), and what the gas loses the parcels gain to
   round-off (the gas enthalpy is changed by exactly the parcels' gain);
3. walls (``physics.wall_thermal``): adiabatic; a fixed temperature, exchanged like a parcel
   of infinite heat capacity (K = h_w A_w); or a fixed heat flux into the gas;
4. the equation of state: ``RT = R T / M(Y)`` for the next pressure equation.

Ledger (f64, J): enthalpy in through gas inlets and walls, out through outlets and with
parcels that left, and the content of gas (sum M h) and parcels (sum W m c_s (T_p - T_ref),
c_s per parcel from its material, constant in T; T_ref = 298.15 K, the gas tables'
reference, so that mass a reaction moves from a parcel to the gas carries the same
enthalpy on both sides: a parcel's coke counts as its elements in their standard states). Gas conduction and radiation are not modelled
(gas advection dominates in the beds this tool runs).
"""
import math

import numpy as np
import taichi as ti

from ..grid import INLET, WALL
from ..gas import thermo as gas_thermo
from ..gas.scalar_transport import ScalarTransport
from . import Effect, register

f32, f64 = ti.f32, ti.f64

#: reference temperature of the parcel enthalpy c_s (T - T_REF_K), as the gas tables' (K)
T_REF_K = 298.15


@register
@ti.data_oriented
class HeatTransfer(Effect):
    name = "heat_transfer"
    provides = ("gas.temperature", "gas.enthalpy", "parcels.temperature", "parcels.heat_capacity")

    def __init__(self, model):
        super().__init__(model)
        scene = model.scene
        listed = list(scene.physics.effects)
        if "species" in listed and listed.index("species") > listed.index("heat_transfer"):
            from ..scene import SceneError
            raise SceneError("physics.effects: list 'species' before 'heat_transfer' "
                             "(the enthalpy's temperature needs the step's new composition)")
        self.gas = model.gas
        self.pc = model.parcels
        self.ip = model.interphase
        self.thermo = gas_thermo.of(model)
        self.temperature = ti.field(f64, shape=self.gas.shape)
        self.thermo.use_temperature(self.temperature)
        self.transport = ScalarTransport(self.gas, model.gas_solver.enable_flux_record(), 1)
        self.T_parcel = self.pc.register_scalar("temperature", scene.gas.temperature_K)
        # c_s a parcel's, from its material: one value where every material of the scene has
        # the same (no field: 4 bytes a parcel), else a per-parcel scalar
        cps = sorted({float(m.heat_capacity_J_kgK) for m in scene.materials}) or [1000.0]
        self.uniform_heat_capacity = cps[0] if len(cps) == 1 else None
        self.per_parcel_heat_capacity = self.uniform_heat_capacity is None     # a plain bool for the kernels
        self.c_parcel = self.pc.register_scalar("heat_capacity", cps[0]) if self.per_parcel_heat_capacity else None
        # a parcel's conductance W h_p A_p (W/K) goes from the exchange's deposit to the
        # parcels' update of the same step in the parcel store's scratch (``scratch_v``'s
        # first component: the effects run after the solids' push and correction, which hand
        # values on in it)
        self._k_sum = ti.field(f64, shape=self.gas.shape)
        self._kt_sum = ti.field(f64, shape=self.gas.shape)
        self._T_lin = ti.field(f64, shape=self.gas.shape)
        # per cell, the gas's part of the Ranz-Marshall conductance (``_film_properties``):
        # eps_g rho_g / mu_g, 0.6 Pr^(1/3), k_g; computed once a cell, not once a parcel
        self._film = ti.Vector.field(3, f32, shape=self.gas.shape)
        self.wall = scene.physics.wall_thermal
        self.has_walls = self.wall.mode != "adiabatic"
        self.fixed_wall_temperature = self.wall.mode == "temperature"
        self._wall_area = ti.field(f64, shape=self.gas.shape) if self.has_walls else None
        # the step's wall heat in (J): a 0-d field, which Taichi sums per thread in a parallel
        # loop (an element of a wider field it adds to atomically, each add contending)
        self._wall_heat = ti.field(f64, shape=())
        self.energy_in_J = 0.0
        self.energy_out_J = 0.0
        self.wall_heat_J = 0.0
        self.last_step = {}

    # ------------------------------------------------------------------ set-up
    def initialize(self, model):
        scene = model.scene
        Y0 = self.thermo.Y_vector(scene.gas.mass_fractions)
        h0 = self.thermo.enthalpy_host(Y0, scene.gas.temperature_K)
        self.temperature.fill(scene.gas.temperature_K)
        self.transport.phi.fill(h0)
        self._upload_inlets(scene)
        if self._wall_area is not None:
            self._wall_area.from_numpy(_wall_area_per_cell(model.geometry, self.gas.face_area))
        self.thermo.refresh_eos()

    def _upload_inlets(self, scene):
        h_in = np.zeros((1, max(1, self.gas.n_patches)))
        for i, p in enumerate(self.model.geometry.patches):
            if p.kind == INLET:
                Y = self.thermo.Y_vector(p.spec.mass_fractions)
                h_in[0, i] = self.thermo.enthalpy_host(Y, p.spec.temperature_K)
        self.transport.phi_in.from_numpy(h_in)

    def parcel_scalars(self, seed) -> dict:
        """Initial parcel temperatures and heat capacities, per parcel of the seed."""
        return {"temperature": seed["temperature_K"], "heat_capacity": seed["heat_capacity_J_kgK"]}

    @ti.func
    def parcel_heat_capacity(self, p):
        """c_s of parcel ``p`` (J/(kg K)), f64."""
        c = ti.cast(0.0, f64)
        if ti.static(self.per_parcel_heat_capacity):
            c = ti.cast(self.c_parcel[p], f64)
        else:
            # (not ``c = ti.static(...)``: Taichi drops that assignment and c stays 0)
            c = ti.cast(self.uniform_heat_capacity, f64)
        return c

    # ------------------------------------------------------------------ step
    def transport_step(self, model, dt):
        self.transport.advance(dt)
        h_in, h_out = self.transport.boundary_totals()
        self.last_step = {"gas_in_J": float(h_in[0]), "gas_out_J": float(h_out[0])}

    def after_parcels(self, model, dt):
        n = self.pc.n
        self._temperature_from_enthalpy()
        self._clear_sums()
        if n:
            self._film_properties()
            self.ip.scatter_passes(self._exchange_deposit, n, dt)
        self._gas_update(dt)
        if n:
            self._parcel_update(n, dt)
        self._temperature_from_enthalpy()
        out = float(self._parcel_sums(n)[3]) if n else 0.0
        wall = float(self._wall_heat[None])
        fed = 0.0
        if model.last_flow is not None:       # parcels the solids inlets injected this step
            fed = sum(m * c * (T - T_REF_K) for m, c, T, _ in model.last_flow.injected)
        self.energy_in_J += self.last_step["gas_in_J"] + max(wall, 0.0) + fed
        self.energy_out_J += self.last_step["gas_out_J"] + out + max(-wall, 0.0)
        self.wall_heat_J += wall
        self.last_step.update(wall_J=wall, parcels_out_J=out, parcels_in_J=fed)

    @ti.kernel
    def _clear_sums(self):
        for I in ti.grouped(self._k_sum):
            self._k_sum[I] = 0.0
            self._kt_sum[I] = 0.0
        self._wall_heat[None] = 0.0

    @ti.kernel
    def _temperature_from_enthalpy(self):
        g = self.gas
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            if g.fluid[I]:
                self.temperature[I] = self.thermo.temperature_of(self.thermo.Y(I), self.transport.phi[0, I], self.temperature[I])

    @ti.func
    def _gas_velocity(self, I):
        """Cell-centre gas velocity: the mean of the two face velocities per axis."""
        g = self.gas
        u = ti.Vector([0.0, 0.0, 0.0], dt=f64)
        for a in ti.static(range(3)):
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            hi, _ = g.wrap_face(a, I + ea)
            u[a] = 0.5 * (g.u[a][I] + g.u[a][hi])
        return u

    @ti.kernel
    def _film_properties(self):
        """Per gas cell: eps_g rho_g / mu_g (Re_p per unit slip and diameter), 0.6 Pr^(1/3)
        and k_g at the cell's temperature and composition (``_film``)."""
        g = self.gas
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            out = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            if g.fluid[I]:
                T_g = self.temperature[I]
                mu = self.thermo.viscosity(T_g)
                k_g = self.thermo.conductivity(T_g)
                cp_g = self.thermo.heat_capacity(self.thermo.Y(I), T_g)
                out = ti.cast(ti.Vector([g.eps_g[I] * g.rho[I] / mu, 0.6 * ti.pow(cp_g * mu / k_g, 1.0 / 3.0), k_g]), f32)
            self._film[I] = out

    @ti.kernel
    def _exchange_deposit(self, n: ti.i32, dt: f64, colour: ti.i32):
        self.ip.scatter(n, self._exchange_one, 0, dt, colour)

    @ti.func
    def _exchange_one(self, p, _slot, plain: ti.template(), dt):
        I = self.ip.own_cell(self.pc.x[p])
        film = ti.cast(self._film[I], f64)
        d = ti.cast(self.pc.d[p], f64)
        w = ti.cast(self.pc.w[p], f64)
        slip = (self._gas_velocity(I) - ti.cast(self.pc.v[p], f64)).norm()
        re = film[0] * slip * d
        nu = 2.0 + film[1] * ti.sqrt(re)
        ha = w * nu * film[2] * math.pi * d
        mc = w * ti.cast(self.pc.rho[p], f64) * (math.pi / 6.0) * d ** 3 * self.parcel_heat_capacity(p)
        kp = ha * mc / (mc + dt * ha)
        self.pc.scratch_v[p] = ti.Vector([ha, 0.0, 0.0], dt=f32)     # a whole vector: see ParcelStore.remember_start_in
        # plain adds where the scatter's pass owns the cell (``Interphase.scatter``)
        self.ip.scatter_add(self._k_sum, I, kp, plain)
        self.ip.scatter_add(self._kt_sum, I, kp * ti.cast(self.T_parcel[p], f64), plain)

    @ti.kernel
    def _gas_update(self, dt: f64):
        g = self.gas
        V = ti.static(g.cell_volume)
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            if g.fluid[I]:
                T_g = self.temperature[I]
                m = V * g.eps_g[I] * g.rho[I]
                mc = m * self.thermo.heat_capacity(self.thermo.Y(I), T_g)
                k = self._k_sum[I]
                kt = self._kt_sum[I]
                flux = 0.0
                if ti.static(self.has_walls):
                    if ti.static(self.fixed_wall_temperature):
                        kw = self.wall.coefficient_W_m2K * self._wall_area[I]
                        k += kw
                        kt += kw * self.wall.temperature_K
                    else:
                        flux = self.wall.heat_flux_W_m2 * self._wall_area[I]
                y = self.thermo.Y(I)
                h_g = self.thermo.enthalpy(y, T_g)
                T_new = (mc * T_g + dt * (kt + flux)) / (mc + dt * k)
                for _ in ti.static(range(3)):
                    # cp as the secant of h over the step's change, so that h(T_new) is
                    # the enthalpy the exchange leaves (cp varies 2 % per 100 K in air)
                    if ti.abs(T_new - T_g) > 1e-9:
                        mc = m * (self.thermo.enthalpy(y, T_new) - h_g) / (T_new - T_g)
                    T_new = (mc * T_g + dt * (kt + flux)) / (mc + dt * k)
                self._T_lin[I] = T_new
                # (a plain store: a field's ``+=`` in a parallel loop is an atomic add)
                self.transport.phi[0, I] = self.transport.phi[0, I] + mc * (T_new - T_g) / m
                if ti.static(self.has_walls):
                    if ti.static(self.fixed_wall_temperature):
                        kw = self.wall.coefficient_W_m2K * self._wall_area[I]
                        self._wall_heat[None] += dt * kw * (self.wall.temperature_K - T_new)
                    else:
                        self._wall_heat[None] += dt * flux

    @ti.kernel
    def _parcel_update(self, n: ti.i32, dt: f64):
        for p in range(n):
            if self.pc.cell[p] >= 0:
                I = self.ip.own_cell(self.pc.x[p])
                d = ti.cast(self.pc.d[p], f64)
                mc = ti.cast(self.pc.w[p], f64) * ti.cast(self.pc.rho[p], f64) * (math.pi / 6.0) * d ** 3 \
                    * self.parcel_heat_capacity(p)
                ha = ti.cast(self.pc.scratch_v[p][0], f64)
                T_p = ti.cast(self.T_parcel[p], f64)
                self.T_parcel[p] = ti.cast((mc * T_p + dt * ha * self._T_lin[I]) / (mc + dt * ha), f32)

    @ti.kernel
    def _parcel_sums(self, n: ti.i32) -> ti.types.vector(4, f64):
        """Over the parcels: (mass, mass x T, enthalpy W m c_s (T - T_ref)) of those in the vessel, and
        the enthalpy of those that left this step (cell -1 until the next compaction)."""
        s = ti.Vector([0.0, 0.0, 0.0, 0.0], dt=f64)
        for p in range(n):
            d = ti.cast(self.pc.d[p], f64)
            m = ti.cast(self.pc.w[p], f64) * ti.cast(self.pc.rho[p], f64) * (math.pi / 6.0) * d ** 3
            T = ti.cast(self.T_parcel[p], f64)
            e = m * self.parcel_heat_capacity(p) * (T - T_REF_K)
            if self.pc.cell[p] >= 0:
                s += ti.Vector([m, m * T, e, 0.0])
            else:
                s += ti.Vector([0.0, 0.0, 0.0, e])
        return s

    @ti.kernel
    def _gas_sums(self) -> ti.types.vector(3, f64):
        """Over the gas cells: (mass, mass x T, enthalpy M h)."""
        g = self.gas
        s = ti.Vector([0.0, 0.0, 0.0], dt=f64)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            if g.fluid[I]:
                m = g.cell_volume * g.eps_g[I] * g.rho[I]
                s += ti.Vector([m, m * self.temperature[I], m * self.transport.phi[0, I]])
        return s

    # ------------------------------------------------------------------ diagnostics
    def ledger(self, model) -> dict:
        """Cumulative enthalpy in/out (J), the current content of gas and parcels (J) and their
        mass-weighted mean temperatures (K; NaN without parcels)."""
        ps = self._parcel_sums(self.pc.n) if self.pc.n else np.zeros(4)
        gs = self._gas_sums()
        return {"energy_in_J": self.energy_in_J, "energy_out_J": self.energy_out_J,
                "wall_heat_J": self.wall_heat_J, "gas_enthalpy_J": float(gs[2]),
                "solids_enthalpy_J": float(ps[2]),
                "gas_temperature_K": float(gs[1] / gs[0]) if gs[0] > 0 else float("nan"),
                "solids_temperature_K": float(ps[1] / ps[0]) if ps[0] > 0 else float("nan")}

    def gas_temperature(self) -> np.ndarray:
        return self.temperature.to_numpy()

    def parcel_temperature(self) -> np.ndarray:
        return self.T_parcel.to_numpy()[: self.pc.n]

    def state(self) -> dict:
        return {"h": self.transport.phi.to_numpy(), "T": self.temperature.to_numpy(),
                "ledger": np.array([self.energy_in_J, self.energy_out_J, self.wall_heat_J])}

    def load_state(self, st: dict):
        self.transport.phi.from_numpy(st["h"])
        self.temperature.from_numpy(st["T"])
        self.energy_in_J, self.energy_out_J, self.wall_heat_J = (float(v) for v in st["ledger"])
        self.thermo.refresh_eos()


def _wall_area_per_cell(geometry, face_area) -> np.ndarray:
    """Area (m^2) of wall faces around each gas cell (vessel walls and internals)."""
    fluid = geometry.fluid
    area = np.zeros(fluid.shape)
    for a in range(3):
        wall = geometry.face_kind[a] == WALL
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[a] = slice(0, -1)      # face i is the low face of cell i
        hi[a] = slice(1, None)    # face i + 1 is its high face
        area += face_area[a] * (wall[tuple(lo)].astype(float) + wall[tuple(hi)].astype(float))
    return area * fluid

"""``coke_combustion``: coke burn-off on FCC catalyst and the CO afterburn in the gas.

Coke is the lumped CH_(12n) of physics.md 5: each parcel carries the mass fractions of
carbon and hydrogen on its particles (parcel scalars ``carbon``, ``hydrogen``; the initial
bed's and the solids inlets' ``composition``). Per step, after the heat exchange:

1. **Surface burn** (Weisz & Goodwin 1966, J. Catal. 6, as used by Han & Chung 2001, Chem.
   Eng. Sci. 56; measured activation energies 114 to 162 kJ/mol on spent catalyst)::

       dC/dt = -k_C C p_O2,  k_C = A_C exp(-T_a / T_p)  [atm^-1 s^-1],  k_H = ratio k_C

   with p_O2 in atm from the parcel's gas cell. CO/CO2 formed at the surface by Arthur's
   correlation (Arthur 1951, Trans. Faraday Soc. 47, on carbons near 730-1170 K):
   ``CO/CO2 = 2500 exp(-6240 / T_p)``, so carbon takes ``(r + 0.5)/(r + 1)`` O2 per C with
   ``r = CO2/CO``, hydrogen 1/4 O2 per H and leaves as H2O.
2. **Stiff-safe**: per gas cell the O2 that all its parcels would take is made implicit:
   with K the cell's O2 demand per atm, ``m_O2* = m_O2 / (1 + dt K c)`` (c the cell's atm
   per kg O2) and p_O2* = c m_O2*; each parcel then burns ``C (1 - exp(-k p_O2* dt))``.
   As ``1 - exp(-x) <= x``, the O2 taken is at most ``m_O2 - m_O2*`` (O2 never negative)
   and no parcel burns more coke than it carries, at any dt.
3. **Enthalpy form**: the products leave the surface at the parcel temperature with their
   total enthalpy (formation included, the gas tables'), the O2 arrives with the gas's; the
   difference heats the parcel (its enthalpy ``m c_s (T - 298.15 K)``, coke as its elements
   in their standard states, so the heats of physics.md 5 follow from the tables). The gas
   gains exactly what the parcels' enthalpy lost (conservative to round-off); the parcel
   mass falls by the coke burnt (the density, f64 in scenes with this effect), the
   catalyst's coke-free mass stays exact.
4. **Afterburn**: homogeneous CO + 1/2 O2 -> CO2 (Howard, Williams & Fine 1973, Proc.
   Combust. Inst. 14, a global fit to flame data above ~840 K)::

       r = A exp(-T_a / T) [CO] [O2]^0.5 [H2O]^0.5   kmol m^-3 s^-1, concentrations kmol/m^3

   integrated per cell with each reactant's exponential decay at its linearised rate (the
   smaller of the two), so neither CO nor O2 goes negative; the heat is released through
   the enthalpy form (composition changes at constant total enthalpy, T follows).

Mass that leaves the parcels enters the gas cell (its density and composition); the next
pressure equation pushes it out. Ledger (f64): carbon and hydrogen on the parcels, fed with
the solids inlets and carried out by parcels that left; solids turned to gas; CO oxidised.
"""
import numpy as np
import taichi as ti

from ..gas import thermo as gas_thermo
from .heat_transfer import T_REF_K
from . import Effect, register

f32, f64 = ti.f32, ti.f64
P_ATM_PA = 101325.0
REACTING = ("O2", "CO", "CO2", "H2O")


@register
@ti.data_oriented
class CokeCombustion(Effect):
    name = "coke_combustion"
    reads = ("gas.mass_fractions", "gas.enthalpy", "parcels.temperature")
    provides = ("parcels.carbon", "parcels.hydrogen")
    changes_parcel_mass = True

    def __init__(self, model):
        super().__init__(model)
        scene = model.scene
        self.kin = scene.physics.coke
        self.gas, self.pc, self.ip = model.gas, model.parcels, model.interphase
        self.thermo = gas_thermo.of(model)
        self.heat = next(e for e in model.effects if e.name == "heat_transfer")
        self.species = next(e for e in model.effects if e.name == "species")
        self.i_o2, self.i_co, self.i_co2, self.i_h2o = self.thermo.indices(REACTING, "physics.effects: "
                                                                          "coke_combustion").values()
        M = self.thermo.M
        # molar masses (kg/mol) of the tables; the elements' from them, so mass is conserved
        # to round-off by every reaction
        self.M_O2, self.M_CO, self.M_CO2, self.M_H2O = (float(M[i]) for i in (self.i_o2, self.i_co, self.i_co2,
                                                                              self.i_h2o))
        self.M_O = 0.5 * self.M_O2
        self.M_C = self.M_CO2 - self.M_O2
        self.M_H = 0.5 * (self.M_H2O - self.M_O)
        self.carbon = self.pc.register_scalar("carbon", 0.0)
        self.hydrogen = self.pc.register_scalar("hydrogen", 0.0)
        shape = self.gas.shape
        self._demand = ti.field(f64, shape=shape)        # kg O2 / (s atm) the cell's parcels would take
        # the implicit O2 partial pressure (atm), written cell by cell over the demand it is
        # made of (``_implicit_oxygen``; the burn reads it, nothing reads the demand after):
        # 8 B a cell, which the FCC regenerator at 10 cm needs to stay below 1 kB a cell
        self._p_o2 = self._demand
        self._src = ti.field(f64, shape=(5, *shape))     # O2 taken, CO, CO2, H2O given (kg), gas enthalpy (J)
        # CO oxidised in the gas and the round-off clipped from its species (kg): 0-d fields,
        # summed per thread in the cell loop (an element of a wider field takes an atomic add
        # a cell there, the threads contending for it)
        self._co_oxidised = ti.field(f64, shape=())
        self._clipped = ti.field(f64, shape=())
        # coke burnt to gas (kg), per block of the burn's scatter (``SlabPartition.slots``):
        # added to one shared sum, 20 ns a parcel (2 threads contending for it)
        self._burnt = ti.field(f64, shape=self.pc.partition.slots)
        self.carbon_in_kg = self.hydrogen_in_kg = 0.0
        self.carbon_out_kg = self.hydrogen_out_kg = self.solids_out_kg = 0.0
        self.solids_to_gas_total_kg = 0.0
        self.clipped_total_kg = 0.0
        self.co_oxidised_total_kg = 0.0
        self.last_solids_to_gas_kg = 0.0

    # ------------------------------------------------------------------ set-up
    def parcel_scalars(self, seed) -> dict:
        comp = seed.get("composition", {})
        return {"carbon": comp.get("C", 0.0), "hydrogen": comp.get("H", 0.0)}

    def inlet_scalars(self, composition, particle_mass_kg=None) -> dict:
        return {"carbon": float(composition.get("C", 0.0)), "hydrogen": float(composition.get("H", 0.0))}

    # ------------------------------------------------------------------ step
    def after_parcels(self, model, dt):
        n = self.pc.n
        if n:
            out = self._left_sums(n)          # parcels that left this step (cell -1 until compaction)
            self.carbon_out_kg += float(out[0])
            self.hydrogen_out_kg += float(out[1])
            self.solids_out_kg += float(out[2])
        if model.last_flow is not None:
            for m, _, _, comp in model.last_flow.injected:
                self.carbon_in_kg += m * float(comp.get("C", 0.0))
                self.hydrogen_in_kg += m * float(comp.get("H", 0.0))
        self._burnt.fill(0.0)
        self._co_oxidised[None] = 0.0
        self._clipped[None] = 0.0
        self._clear_sources()
        if n:
            self.ip.scatter_passes(self._oxygen_demand, n)
            self._implicit_oxygen(dt)
            self.ip.scatter_passes(self._burn, n, dt)
        self._gas_update(dt)
        self.heat._temperature_from_enthalpy()
        burnt = float(self._burnt.to_numpy().sum())
        self.last_solids_to_gas_kg = burnt
        self.solids_to_gas_total_kg += burnt
        self.clipped_total_kg += float(self._clipped[None])
        self.co_oxidised_total_kg += float(self._co_oxidised[None])

    @ti.kernel
    def _clear_sources(self):
        for I in ti.grouped(self._demand):
            self._demand[I] = 0.0
            for k in ti.static(range(5)):
                self._src[k, I] = 0.0

    @ti.func
    def _rates(self, T):
        """(k_C atm^-1 s^-1, k_H, r = CO2/CO at the surface) at parcel temperature T."""
        Tc = ti.max(T, 200.0)
        k_c = self.kin.carbon_A_per_atm_s * ti.exp(-self.kin.carbon_T_a_K / Tc)
        r = ti.exp(self.kin.co_co2_T_a_K / Tc) / self.kin.co_co2_A
        return k_c, self.kin.hydrogen_ratio * k_c, r

    @ti.func
    def _mass(self, p):
        d = ti.cast(self.pc.d[p], f64)
        return ti.cast(self.pc.w[p], f64) * ti.cast(self.pc.rho[p], f64) * (np.pi / 6.0) * d ** 3

    @ti.func
    def _add_src(self, k: ti.template(), I, val, plain: ti.template()):
        """``_src[k, I] += val``: a plain load and store where the scatter's pass owns the cell
        (``Interphase.scatter_add``)."""
        if ti.static(plain):
            self._src[k, I] = self._src[k, I] + val
        else:
            self._src[k, I] += val

    @ti.func
    def _demand_one(self, p, _slot, plain: ti.template(), _arg):
        I = self.ip.own_cell(self.pc.x[p])
        m = self._mass(p)
        k_c, _, r = self._rates(ti.cast(self.heat.T_parcel[p], f64))
        # kept for the burn (the parcel's temperature is the same there): one evaluation of
        # the rates' exponentials a step, and the O2 demand made of exactly the burn's rates
        self.pc.scratch_v[p] = ti.Vector([0.0, k_c, r], dt=f32)      # a whole vector: see ParcelStore.remember_start_in
        k_c = ti.cast(ti.cast(k_c, f32), f64)
        r = ti.cast(ti.cast(r, f32), f64)
        k_h = self.kin.hydrogen_ratio * k_c
        nu_c = self.M_O2 / self.M_C * (r + 0.5) / (r + 1.0)      # kg O2 per kg C
        nu_h = self.M_O2 / (4.0 * self.M_H)                      # kg O2 per kg H
        self.ip.scatter_add(self._demand, I, m * (nu_c * k_c * ti.cast(self.carbon[p], f64)
                                                  + nu_h * k_h * ti.cast(self.hydrogen[p], f64)), plain)

    @ti.kernel
    def _oxygen_demand(self, n: ti.i32, colour: ti.i32):
        """Per gas cell the O2 its parcels would take (kg / (s atm)); each parcel's rates
        kept in the parcel store's scratch (``scratch_v``, components 1 and 2; the heat
        exchange's conductance in component 0 is used up by now) for ``_burn``."""
        self.ip.scatter(n, self._demand_one, 0, 0.0, colour)

    @ti.kernel
    def _implicit_oxygen(self, dt: f64):
        g = self.gas
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            p_o2 = 0.0
            if g.fluid[I]:
                y = self.thermo.Y(I)
                m_g = g.cell_volume * g.eps_g[I] * g.rho[I]
                inv_m = 0.0
                for s in ti.static(range(self.thermo.ns)):
                    inv_m += y[s] / self.thermo.M[s]
                if m_g > 0.0:
                    c = g.p[I] / (P_ATM_PA * self.M_O2 * m_g * inv_m)     # atm per kg O2 in the cell
                    m_o2 = m_g * y[self.i_o2]
                    p_o2 = c * m_o2 / (1.0 + dt * self._demand[I] * c)
            self._p_o2[I] = p_o2

    @ti.kernel
    def _burn(self, n: ti.i32, dt: f64, colour: ti.i32):
        self.ip.scatter(n, self._burn_one, 0, dt, colour)

    @ti.func
    def _burn_one(self, p, slot, plain: ti.template(), dt):
        I = self.ip.own_cell(self.pc.x[p])
        T = ti.cast(self.heat.T_parcel[p], f64)
        m = self._mass(p)
        xc = ti.cast(self.carbon[p], f64)
        xh = ti.cast(self.hydrogen[p], f64)
        k_c = ti.cast(self.pc.scratch_v[p][1], f64)         # the demand's rates (``_demand_one``)
        r = ti.cast(self.pc.scratch_v[p][2], f64)
        k_h = self.kin.hydrogen_ratio * k_c
        p_o2 = self._p_o2[I]
        d_c = m * xc * (1.0 - ti.exp(-k_c * p_o2 * dt))
        d_h = m * xh * (1.0 - ti.exp(-k_h * p_o2 * dt))
        if d_c + d_h > 0.0:
            # stored in f32: the burnt coke is what the stored fractions say, the
            # catalyst's coke-free mass m (1 - C - H) exact
            xc_new = ti.cast((m * xc - d_c) / (m - d_c - d_h), f32)
            xh_new = ti.cast((m * xh - d_h) / (m - d_c - d_h), f32)
            m_new = m * (1.0 - xc - xh) / (1.0 - ti.cast(xc_new, f64) - ti.cast(xh_new, f64))
            d_c = m * xc - m_new * ti.cast(xc_new, f64)
            d_h = m * xh - m_new * ti.cast(xh_new, f64)
            self.carbon[p] = xc_new
            self.hydrogen[p] = xh_new
            self.pc.rho[p] = self.pc.rho[p] * (m_new / m)
            n_c = d_c / self.M_C                                # mol C
            co2 = n_c * r / (r + 1.0)
            co = n_c / (r + 1.0)
            h2o = d_h / (2.0 * self.M_H)
            o2 = n_c * (r + 0.5) / (r + 1.0) + d_h / (4.0 * self.M_H)
            T_g = self.heat.temperature[I]
            h_products = (co * self.M_CO * self.thermo.species_enthalpy(self.i_co, T)
                          + co2 * self.M_CO2 * self.thermo.species_enthalpy(self.i_co2, T)
                          + h2o * self.M_H2O * self.thermo.species_enthalpy(self.i_h2o, T))
            h_o2 = o2 * self.M_O2 * self.thermo.species_enthalpy(self.i_o2, T_g)
            c_s = self.heat.parcel_heat_capacity(p)
            e_old = m * c_s * (T - T_REF_K)
            T_new = ti.cast(T_REF_K + (e_old + h_o2 - h_products) / (m_new * c_s), f32)
            self.heat.T_parcel[p] = T_new
            # the gas gains what the parcel's enthalpy (mass and temperature) lost
            d_e = m_new * c_s * (ti.cast(T_new, f64) - T_REF_K) - e_old
            self._add_src(0, I, o2 * self.M_O2, plain)
            self._add_src(1, I, co * self.M_CO, plain)
            self._add_src(2, I, co2 * self.M_CO2, plain)
            self._add_src(3, I, h2o * self.M_H2O, plain)
            self._add_src(4, I, -d_e, plain)
            self.ip.scatter_add(self._burnt, slot, d_c + d_h, plain)

    @ti.kernel
    def _gas_update(self, dt: f64):
        g = self.gas
        Y = ti.static(self.species.transport.phi)
        H = ti.static(self.heat.transport.phi)
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            if g.fluid[I]:
                vol = g.cell_volume * g.eps_g[I]
                m_g = vol * g.rho[I]
                ms = ti.Vector([0.0] * self.thermo.ns, dt=f64)
                for s in ti.static(range(self.thermo.ns)):
                    ms[s] = m_g * Y[s, I]
                ms[self.i_o2] -= self._src[0, I]
                ms[self.i_co] += self._src[1, I]
                ms[self.i_co2] += self._src[2, I]
                ms[self.i_h2o] += self._src[3, I]
                # homogeneous CO oxidation at the cell's temperature (kmol/m^3 concentrations)
                T = self.heat.temperature[I]
                c_co = ti.max(ms[self.i_co], 0.0) / (vol * self.M_CO * 1000.0)
                c_o2 = ti.max(ms[self.i_o2], 0.0) / (vol * self.M_O2 * 1000.0)
                c_h2o = ti.max(ms[self.i_h2o], 0.0) / (vol * self.M_H2O * 1000.0)
                if c_co > 0.0 and c_o2 > 0.0:
                    k = self.kin.co_ox_A_kmol * ti.exp(-self.kin.co_ox_T_a_K / ti.max(T, 200.0)) \
                        * ti.pow(c_o2, self.kin.order_O2) * ti.pow(c_h2o, self.kin.order_H2O)
                    x = k * dt
                    d_co = ti.min(c_co * (1.0 - ti.exp(-x)), 2.0 * c_o2 * (1.0 - ti.exp(-x * c_co / (2.0 * c_o2))))
                    n_mol = d_co * vol * 1000.0
                    ms[self.i_co] -= n_mol * self.M_CO
                    ms[self.i_o2] -= 0.5 * n_mol * self.M_O2
                    ms[self.i_co2] += n_mol * self.M_CO2
                    self._co_oxidised[None] += n_mol * self.M_CO
                m_new = 0.0
                for s in ti.static(range(self.thermo.ns)):
                    if ms[s] < 0.0:            # round-off only (the sources are bounded)
                        self._clipped[None] += -ms[s]
                        ms[s] = 0.0
                    m_new += ms[s]
                if m_new > 0.0:
                    for s in ti.static(range(self.thermo.ns)):
                        Y[s, I] = ms[s] / m_new
                    H[0, I] = (m_g * H[0, I] + self._src[4, I]) / m_new
                    g.rho[I] = m_new / vol

    @ti.kernel
    def _left_sums(self, n: ti.i32) -> ti.types.vector(3, f64):
        """Carbon, hydrogen and mass (kg) of the parcels that left this step."""
        s = ti.Vector([0.0, 0.0, 0.0], dt=f64)
        for p in range(n):
            if self.pc.cell[p] < 0:
                m = self._mass(p)
                s += ti.Vector([m * ti.cast(self.carbon[p], f64), m * ti.cast(self.hydrogen[p], f64), m])
        return s

    @ti.kernel
    def _content(self, n: ti.i32) -> ti.types.vector(3, f64):
        """Carbon, hydrogen and mass (kg) on the parcels in the vessel."""
        s = ti.Vector([0.0, 0.0, 0.0], dt=f64)
        for p in range(n):
            if self.pc.cell[p] >= 0:
                m = self._mass(p)
                s += ti.Vector([m * ti.cast(self.carbon[p], f64), m * ti.cast(self.hydrogen[p], f64), m])
        return s

    # ------------------------------------------------------------------ diagnostics
    def ledger(self, model) -> dict:
        """Solids' element terms (kg, cumulative in/out and content), to add to the gas's."""
        c = self._content(self.pc.n) if self.pc.n else np.zeros(3)
        return {"element_C_in_kg": self.carbon_in_kg, "element_C_out_kg": self.carbon_out_kg,
                "element_C_content_kg": float(c[0]),
                "element_H_in_kg": self.hydrogen_in_kg, "element_H_out_kg": self.hydrogen_out_kg,
                "element_H_content_kg": float(c[1]),
                "solids_carbon_out_kg": self.carbon_out_kg, "solids_out_kg": self.solids_out_kg,
                "bed_carbon_kg": float(c[0]), "bed_solids_kg": float(c[2]),
                "solids_to_gas_kg": self.solids_to_gas_total_kg, "clipped_kg": self.clipped_total_kg,
                "co_oxidised_kg": self.co_oxidised_total_kg}

    def parcel_carbon(self) -> np.ndarray:
        return self.carbon.to_numpy()[: self.pc.n]

    def state(self) -> dict:
        return {"ledger": np.array([self.carbon_in_kg, self.hydrogen_in_kg, self.carbon_out_kg, self.hydrogen_out_kg,
                                    self.solids_out_kg, self.solids_to_gas_total_kg, self.clipped_total_kg,
                                    self.co_oxidised_total_kg])}

    def load_state(self, st: dict):
        (self.carbon_in_kg, self.hydrogen_in_kg, self.carbon_out_kg, self.hydrogen_out_kg, self.solids_out_kg,
         self.solids_to_gas_total_kg, self.clipped_total_kg, self.co_oxidised_total_kg) = \
            (float(v) for v in st["ledger"])

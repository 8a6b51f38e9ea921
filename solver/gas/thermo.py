"""Gas thermodynamics in kernels: the scene's Cantera tables, interpolated per cell.

One ``GasThermo`` per model, made by the first effect that needs it (``of(model)``): it
uploads ``scene.gas.tables`` (per-species total enthalpy and cp, mixture viscosity and
conductivity on a uniform temperature grid), knows where the composition comes from (the
``species`` effect's transported mass fractions, or the scene's fixed composition) and where
the temperature comes from (the ``heat_transfer`` effect's field, or the scene's fixed
temperature), and refreshes the gas's equation of state ``RT = R T / M(Y)`` after a step.
Tables are linear in T; outside their range the end values hold (temperatures are clamped
to the table when inverted).
"""
import numpy as np
import taichi as ti

from ..scene import SceneError

f64 = ti.f64
R_GAS = 8.314462618


def of(model):
    """The model's GasThermo, made (and the variable equation of state enabled) on first use."""
    if getattr(model, "gas_thermo", None) is None:
        model.gas_thermo = GasThermo(model.scene, model.gas)
    return model.gas_thermo


@ti.data_oriented
class GasThermo:
    def __init__(self, scene, gas):
        tb = scene.gas.tables
        if tb is None:
            raise SceneError("gas.tables: heat_transfer and species need the gas property tables "
                             "(scenes built from a plant have them; in Python pass "
                             "GasProperties(tables=reactor_designer.properties.gas_tables(...)))")
        self.tables = tb
        self.gas = gas
        self.ns = len(tb.species)
        self.nT = len(tb.temperature_K)
        self.T_lo = float(tb.T_min)
        self.dT = float((tb.T_max - tb.T_min) / (self.nT - 1))
        self.M = np.asarray(tb.molar_mass_kg_mol, float)
        self.T_grid = np.asarray(tb.temperature_K, float)
        self.h_host = np.asarray(tb.enthalpy_J_kg, float)
        self.cp_host = np.asarray(tb.heat_capacity_J_kgK, float)
        self.h_tab = ti.field(f64, shape=(self.ns, self.nT))
        self.cp_tab = ti.field(f64, shape=(self.ns, self.nT))
        self.mu_tab = ti.field(f64, shape=self.nT)
        self.k_tab = ti.field(f64, shape=self.nT)
        self.h_tab.from_numpy(self.h_host)
        self.cp_tab.from_numpy(self.cp_host)
        self.mu_tab.from_numpy(np.asarray(tb.viscosity_Pa_s, float))
        self.k_tab.from_numpy(np.asarray(tb.conductivity_W_mK, float))
        self.Y0 = tb.vector(scene.gas.mass_fractions)
        self.T0 = float(scene.gas.temperature_K)
        # sources, set by the effects (``use_*``) before any kernel compiles
        self.mass_fractions = None     # species effect: ScalarTransport whose phi[s] are Y_s
        self.temperature = None        # heat_transfer effect: f64 cell field
        self.has_species = False
        self.has_temperature = False
        self.RT = gas.enable_variable_eos()

    def indices(self, names, who: str) -> dict:
        """{species: row of the gas tables} for ``names``; a SceneError saying what ``who``
        (the effect or the reaction) needs and what the tables hold when one is missing."""
        tb = self.tables
        missing = [s for s in names if s not in tb.species]
        if missing:
            raise SceneError(f"{who} needs the gas species {', '.join(missing)} "
                             f"(the gas tables hold {', '.join(tb.species)})")
        return {s: tb.index(s) for s in names}

    def use_mass_fractions(self, transport):
        self.mass_fractions, self.has_species = transport, True

    def use_temperature(self, field):
        self.temperature, self.has_temperature = field, True

    # ------------------------------------------------------------------ host side
    def Y_vector(self, mass_fractions) -> np.ndarray:
        return np.asarray(self.tables.vector(mass_fractions), float)

    def enthalpy_host(self, Y, T) -> float:
        """Mixture total enthalpy (J/kg) at T for mass-fraction vector Y (NumPy)."""
        return float(sum(y * np.interp(T, self.T_grid, self.h_host[s]) for s, y in enumerate(Y)))

    def molar_mass_host(self, Y) -> float:
        return float(1.0 / np.sum(np.asarray(Y) / self.M))

    # ------------------------------------------------------------------ kernels
    @ti.func
    def _slot(self, T):
        x = (ti.min(ti.max(T, self.T_lo), self.T_lo + self.dT * (self.nT - 1)) - self.T_lo) / self.dT
        i = ti.min(ti.cast(ti.floor(x), ti.i32), self.nT - 2)
        return i, x - i

    @ti.func
    def Y(self, I):
        """Mass fractions of cell I (vector in table order)."""
        y = ti.Vector([0.0] * self.ns, dt=f64)
        if ti.static(self.has_species):
            for s in ti.static(range(self.ns)):
                y[s] = self.mass_fractions.phi[s, I]
        else:
            for s in ti.static(range(self.ns)):
                y[s] = self.Y0[s]
        return y

    @ti.func
    def T(self, I):
        t = 0.0
        if ti.static(self.has_temperature):
            t = self.temperature[I]
        else:
            t = self.T0
        return t

    @ti.func
    def _mixture(self, tab: ti.template(), y, T):
        """Mass-fraction-weighted per-species table value at T."""
        i, w = self._slot(T)
        v = 0.0
        for s in ti.static(range(self.ns)):
            v += y[s] * ((1.0 - w) * tab[s, i] + w * tab[s, i + 1])
        return v

    @ti.func
    def enthalpy(self, y, T):
        return self._mixture(self.h_tab, y, T)

    @ti.func
    def species_enthalpy(self, s: ti.template(), T):
        """Total enthalpy (J/kg) of species s (table row, compile-time) at T."""
        i, w = self._slot(T)
        return (1.0 - w) * self.h_tab[s, i] + w * self.h_tab[s, i + 1]

    @ti.func
    def heat_capacity(self, y, T):
        return self._mixture(self.cp_tab, y, T)

    @ti.func
    def viscosity(self, T):
        i, w = self._slot(T)
        return (1.0 - w) * self.mu_tab[i] + w * self.mu_tab[i + 1]

    @ti.func
    def conductivity(self, T):
        i, w = self._slot(T)
        return (1.0 - w) * self.k_tab[i] + w * self.k_tab[i + 1]

    @ti.func
    def _node_enthalpy(self, y, i):
        """The mixture's enthalpy at table node i."""
        v = 0.0
        for s in ti.static(range(self.ns)):
            v += y[s] * self.h_tab[s, i]
        return v

    @ti.func
    def temperature_of(self, y, h, T_guess):
        """T with enthalpy(y, T) = h, clamped to the table: the table is linear in T between
        its nodes (and increasing, cp > 0), so from the segment of T_guess the walk goes to
        the segment that holds h (a step's change seldom leaves the segment) and inverts its
        line exactly. Two mixture sums where Newton on the table took eight (four steps of
        enthalpy and cp), and enthalpy(y, T) returns h to rounding, where Newton's steps with
        the tabulated cp, which is not the segment's slope, stopped short of it."""
        i, _frac = self._slot(T_guess)
        h0 = self._node_enthalpy(y, i)
        h1 = self._node_enthalpy(y, i + 1)
        for _step in range(self.nT):
            if h < h0 and i > 0:
                i -= 1
                h1 = h0
                h0 = self._node_enthalpy(y, i)
            elif h > h1 and i < self.nT - 2:
                i += 1
                h0 = h1
                h1 = self._node_enthalpy(y, i + 1)
            else:
                break
        w = 0.0
        if h1 > h0:
            w = ti.min(ti.max((h - h0) / (h1 - h0), 0.0), 1.0)
        return self.T_lo + (ti.cast(i, f64) + w) * self.dT

    @ti.func
    def R_specific(self, y):
        inv = 0.0
        for s in ti.static(range(self.ns)):
            inv += y[s] / self.M[s]
        return R_GAS * inv

    @ti.kernel
    def refresh_eos(self):
        """RT = R T / M(Y) per gas cell, from the current temperature and composition."""
        g = self.gas
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            if g.fluid[I]:
                self.RT[I] = self.R_specific(self.Y(I)) * self.T(I)

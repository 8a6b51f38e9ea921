"""``gas_reactions``: homogeneous reactions of the scene's mechanism in every gas cell.

The reactions come from the plant's Cantera-format mechanism (``physics.mechanism``, read by
``reactor_designer.mechanism`` into ``scene.physics.gas_reactions``): each irreversible, with
mass-action rates ``r_j = A_j T^b_j exp(-Ea_j / (R T)) prod_k [X_k]^order_kj`` (kmol m^-3 s^-1,
[X] in kmol/m^3, R = 8314.46 J/(kmol K), Cantera's), so species data and rates have one
source and ``rates_at`` reproduces Cantera's rates of progress. The gasifier ships R4
methane reforming and R5 the water-gas shift as two irreversible reactions (r = r_f - r_b,
physics.md 5).

Per cell and step, at the cell's temperature, the concentrations advance by explicit
sub-steps, each as long as the rest of the step allows but no longer than takes any species
by more than a fifth of what the cell holds (``SUB_STEP_FRACTION``): every concentration
stays positive at any dt and a reaction near its equilibrium (the shift's two directions)
is integrated to first order in the sub-step. A cell that would need more than
``MAX_SUB_STEPS`` stops there and is counted. Mass is conserved to round-off (the tables'
molar masses balance every reaction); the cell's total enthalpy is kept, so the heat of
reaction shows as the temperature the enthalpy then has (enthalpy form).

Ledger: ``extent_<reaction>_kmol`` (cumulative), ``unfinished_cell_steps``.
"""
import numpy as np
import taichi as ti

from ..scene import SceneError
from ..gas import thermo as gas_thermo
from .biomass_parcels import R_KMOL
from . import Effect, register

f64 = ti.f64
SUB_STEP_FRACTION = 0.2
MAX_SUB_STEPS = 64


@register
@ti.data_oriented
class GasReactions(Effect):
    name = "gas_reactions"
    reads = ("gas.mass_fractions", "gas.enthalpy")
    provides = ("gas.reactions",)

    def __init__(self, model):
        super().__init__(model)
        scene = model.scene
        self.reactions = tuple(scene.physics.gas_reactions)
        if not self.reactions:
            raise SceneError("physics.mechanism: gas_reactions needs a mechanism with at least one reaction "
                             "(name a Cantera-format YAML file under physics.mechanism)")
        self.gas = model.gas
        self.thermo = gas_thermo.of(model)
        self.heat = next(e for e in model.effects if e.name == "heat_transfer")
        self.species = next(e for e in model.effects if e.name == "species")
        tb = self.thermo.tables
        for r in self.reactions:
            self.thermo.indices(sorted({s for s, _ in r.reactants + r.products + r.orders}),
                                f"physics.mechanism: reaction {r.name!r}")
        self.ns, self.nr = self.thermo.ns, len(self.reactions)
        # compile-time tables: per reaction (row, coefficient) of reactants, net change, orders
        self.takes = tuple(tuple((tb.index(s), float(v)) for s, v in r.reactants) for r in self.reactions)
        net = np.zeros((self.nr, self.ns))
        for j, r in enumerate(self.reactions):
            for s, v in r.reactants:
                net[j, tb.index(s)] -= v
            for s, v in r.products:
                net[j, tb.index(s)] += v
        self.net = tuple(tuple((int(s), float(net[j, s])) for s in range(self.ns) if net[j, s] != 0.0)
                         for j in range(self.nr))
        self.orders = tuple(tuple((tb.index(s), float(v)) for s, v in r.orders if v != 0.0) for r in self.reactions)
        self.arrhenius = tuple((float(r.A), float(r.b), float(r.Ea_J_kmol)) for r in self.reactions)
        self.M_kg_kmol = tuple(1000.0 * float(m) for m in self.thermo.M)
        self._tally = ti.field(f64, shape=self.nr + 1)
        self.extent_kmol = np.zeros(self.nr)
        self.unfinished = 0

    # ------------------------------------------------------------------ rates
    @ti.func
    def _constants(self, T):
        k = ti.Vector([0.0] * self.nr, dt=f64)
        for j in ti.static(range(self.nr)):
            A, b, Ea = ti.static(self.arrhenius[j])
            k[j] = A * ti.pow(T, b) * ti.exp(-Ea / (R_KMOL * T))
        return k

    @ti.func
    def _rates(self, k, c):
        r = ti.Vector([0.0] * self.nr, dt=f64)
        for j in ti.static(range(self.nr)):
            v = k[j]
            for q in ti.static(range(len(self.orders[j]))):
                s, order = ti.static(self.orders[j][q])
                if ti.static(order == 1.0):
                    v *= c[s]
                else:
                    v *= ti.pow(c[s], order)
            r[j] = v
        return r

    @ti.kernel
    def _rates_kernel(self, T: f64, P: f64, y: ti.types.ndarray(), out: ti.types.ndarray()):
        c = ti.Vector([0.0] * self.ns, dt=f64)
        inv = 0.0
        for s in ti.static(range(self.ns)):
            inv += y[s] / self.M_kg_kmol[s]
        for s in ti.static(range(self.ns)):
            c[s] = P / (R_KMOL * T) * (y[s] / self.M_kg_kmol[s]) / inv
        r = self._rates(self._constants(T), c)
        for j in ti.static(range(self.nr)):
            out[j] = r[j]

    def rates_at(self, T_K: float, P_Pa: float, mass_fractions) -> np.ndarray:
        """Rates of progress (kmol m^-3 s^-1) of the mechanism's reactions at an ideal-gas
        state (T, P, mass fractions in table order or as a mapping): the kernel's own
        arithmetic, in f64, for comparison with Cantera."""
        y = mass_fractions
        if not isinstance(y, np.ndarray):
            y = self.thermo.Y_vector(y)
        out = np.zeros(self.nr)
        self._rates_kernel(float(T_K), float(P_Pa), np.ascontiguousarray(y, float), out)
        return out

    # ------------------------------------------------------------------ step
    def after_parcels(self, model, dt):
        self._tally.fill(0.0)
        self._react(dt)
        self.heat._temperature_from_enthalpy()
        t = self._tally.to_numpy()
        self.extent_kmol += t[: self.nr]
        self.unfinished += int(round(t[self.nr]))

    @ti.kernel
    def _react(self, dt: f64):
        g = self.gas
        Y = ti.static(self.species.transport.phi)
        H = ti.static(self.heat.transport.phi)
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*g.shape)):
            if g.fluid[I]:
                vol = g.cell_volume * g.eps_g[I]
                m_g = vol * g.rho[I]
                if m_g > 0.0:
                    c = ti.Vector([0.0] * self.ns, dt=f64)
                    for s in ti.static(range(self.ns)):
                        c[s] = ti.max(g.rho[I] * Y[s, I], 0.0) / self.M_kg_kmol[s]
                    k = self._constants(ti.max(self.heat.temperature[I], 200.0))
                    extent = ti.Vector([0.0] * self.nr, dt=f64)
                    t = 0.0
                    it = 0
                    while t < dt and it < MAX_SUB_STEPS:
                        r = self._rates(k, c)
                        take = ti.Vector([0.0] * self.ns, dt=f64)
                        for j in ti.static(range(self.nr)):
                            for q in ti.static(range(len(self.takes[j]))):
                                s, v = ti.static(self.takes[j][q])
                                take[s] += v * r[j]
                        h = dt - t
                        for s in ti.static(range(self.ns)):
                            if take[s] > 0.0:
                                h = ti.min(h, SUB_STEP_FRACTION * c[s] / take[s])
                        for j in ti.static(range(self.nr)):
                            for q in ti.static(range(len(self.net[j]))):
                                s, v = ti.static(self.net[j][q])
                                c[s] += h * v * r[j]
                            extent[j] += h * r[j]
                        t += h
                        it += 1
                    if t < dt:
                        self._tally[self.nr] += 1.0
                    m_new = 0.0
                    for s in ti.static(range(self.ns)):
                        c[s] = ti.max(c[s], 0.0)
                        m_new += c[s] * self.M_kg_kmol[s] * vol
                    if m_new > 0.0:
                        for s in ti.static(range(self.ns)):
                            Y[s, I] = c[s] * self.M_kg_kmol[s] * vol / m_new
                        H[0, I] = H[0, I] * m_g / m_new
                        g.rho[I] = m_new / vol
                    for j in ti.static(range(self.nr)):
                        self._tally[j] += extent[j] * vol

    # ------------------------------------------------------------------ diagnostics
    def ledger(self, model) -> dict:
        out = {f"extent_{r.name}_kmol": float(x) for r, x in zip(self.reactions, self.extent_kmol)}
        out["unfinished_cell_steps"] = self.unfinished
        return out

    def state(self) -> dict:
        return {"extent_kmol": self.extent_kmol.copy(), "unfinished": np.array([self.unfinished])}

    def load_state(self, st: dict):
        if "extent_kmol" in st:
            self.extent_kmol = np.array(st["extent_kmol"], float)
            self.unfinished = int(np.asarray(st["unfinished"]).ravel()[0])

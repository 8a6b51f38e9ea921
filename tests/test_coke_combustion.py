"""The coke_combustion effect: adiabatic burn-off against Cantera's equilibrium, stiff safety."""
import cantera as ct
import numpy as np
import pytest
from scipy import optimize

from scenes import air, box_scene, run, thermal_gas
from solver.model import Model
from solver.scene import InitialBed, Numerics, Physics, SolidsMaterial

COKE = {"C": 0.009, "H": 0.00072}           # spent catalyst (physics.md 5)
EFFECTS = ("species", "heat_transfer", "coke_combustion")
SPECIES = ("O2", "N2", "CO", "CO2", "H2O", "H2", "CH4")


def closed_box(T0, eps_s, dt, n_parcels=64):
    """A closed 0.2 m box, no gravity, 2x2x2 cells: air at T0 and 1 atm with spent catalyst
    spread through it at solids fraction eps_s (gas and solids at rest: well mixed). One
    parcel capacity for every box, so the tests share their compiled kernels."""
    return box_scene((0.2, 0.2, 0.2), (2, 2, 2), gravity=(0.0, 0.0, 0.0), gas=thermal_gas(T0),
                     physics=Physics(effects=EFFECTS, gravity=(0.0, 0.0, 0.0)),
                     materials=(SolidsMaterial("ecat", 1500.0, (70e-6,), heat_capacity_J_kgK=1100.0),),
                     initial_beds=(InitialBed("ecat", 0.0, 0.2, eps_s, T0, composition=COKE),),
                     numerics=Numerics(n_parcels=n_parcels, dt_initial_s=dt, dt_max_s=dt, dt_min_s=dt * 1e-3,
                                       parcel_capacity=320))


def adiabatic_equilibrium_K(m_gas, Y_gas, T0, m_solids, c_s, P):
    """Cantera: the temperature at which the box's elements (gas + coke), in equilibrium among
    the model's species at P, hold the initial enthalpy (coke as its elements in their standard
    states, catalyst and coke with heat capacity c_s from 298.15 K)."""
    ref = ct.Solution("gri30.yaml")
    gas = ct.Solution(thermo="ideal-gas", species=[ref.species(s) for s in SPECIES])
    gas.TPY = T0, P, Y_gas
    H0 = m_gas * gas.enthalpy_mass + m_solids * c_s * (T0 - 298.15)
    # element masses after the burn: the gas's plus the coke's
    el_mass = {e: m_gas * gas.elemental_mass_fraction(e) for e in ("C", "H", "O", "N")}
    el_mass["C"] += m_solids * COKE["C"]
    el_mass["H"] += m_solids * COKE["H"]
    m_cat = m_solids * (1.0 - COKE["C"] - COKE["H"])
    m_gas_final = sum(el_mass.values())
    # a composition with those elements, then equilibrium at each trial temperature
    M = {e: gas.atomic_weight(e) for e in el_mass}
    n = {e: el_mass[e] / M[e] for e in el_mass}
    X = {"CO2": n["C"], "H2O": n["H"] / 2, "N2": n["N"] / 2, "O2": (n["O"] - 2 * n["C"] - n["H"] / 2) / 2}

    def excess(T):
        gas.TPX = T, P, X
        gas.equilibrate("TP")
        return m_gas_final * gas.enthalpy_mass + m_cat * c_s * (T - 298.15) - H0

    return optimize.brentq(excess, T0, 3000.0, xtol=1e-6), gas


def test_closed_box_burn_off_reaches_cantera_adiabatic_equilibrium():
    """Spent catalyst (0.9 wt% C, 0.072 wt% H) in air, closed and well mixed: once the coke is
    burnt (surface burn, Arthur's CO/CO2 split, CO afterburn in the gas), the box is at the
    adiabatic state Cantera's equilibrium of the same elements and enthalpy predicts: the
    temperature rise within 1 %, and the coke's carbon is in the gas as CO2."""
    T0 = 1000.0
    m = Model(closed_box(T0, 0.001, 0.01))
    m.initialize()
    species, heat, coke = m.effects
    V_g = float((m.gas.eps_g.to_numpy() * m.gas.cell_volume)[m.geometry.fluid].sum())
    m_gas0 = float(m.gas.gas_mass())
    m_solids0 = m.parcels.mass_kg()
    carbon0 = coke.ledger(m)["element_C_content_kg"]
    assert carbon0 == pytest.approx(m_solids0 * COKE["C"], rel=1e-6)
    run(m, 15.0)
    left = coke.ledger(m)["element_C_content_kg"] / carbon0
    assert left < 1e-4                                   # the coke is burnt
    T_gas = heat.gas_temperature()[m.geometry.fluid].mean()
    T_solids = heat.parcel_temperature().mean()
    P = float(m.gas.p.to_numpy()[m.geometry.fluid].mean())
    T_eq, eq = adiabatic_equilibrium_K(m_gas0, air(), T0, m_solids0, 1100.0, P)
    assert T_solids == pytest.approx(T_gas, abs=0.5)
    assert T_gas - T0 == pytest.approx(T_eq - T0, rel=0.01)
    # composition: CO afterburnt to its (vanishing) equilibrium, O2 left as Cantera says
    Y = species.mass_fractions()
    Y_cell = {s: float(Y[s][m.geometry.fluid].mean()) for s in species.names}
    assert Y_cell["CO"] < 1e-4
    assert Y_cell["O2"] == pytest.approx(eq.Y[eq.species_index("O2")], rel=0.01)
    assert Y_cell["CO2"] == pytest.approx(eq.Y[eq.species_index("CO2")], rel=0.01)
    # mass: what the parcels lost the gas gained
    assert float(m.gas.gas_mass()) - m_gas0 == pytest.approx(m_solids0 - m.parcels.mass_kg(), rel=1e-6)
    assert V_g > 0


def test_stiff_coke_burn_stays_non_negative_at_a_large_step():
    """Spent catalyst in a dense bed at 1100 K with air at 0.05 s steps (the burn's time scale
    is milliseconds there): no negative O2, CO or carbon at any step, and the O2 taken equals
    what the parcels' carbon and hydrogen need (the balance of each element closes)."""
    m = Model(closed_box(1100.0, 0.05, 0.05, n_parcels=256))
    m.initialize()
    species, heat, coke = m.effects
    c0 = coke.ledger(m)["element_C_content_kg"] + species.ledger(m)["element_C_content_kg"]
    o0 = species.ledger(m)["element_O_content_kg"]

    def check(model, report):
        Y = species.transport.phi.to_numpy()
        assert Y.min() >= 0.0
        assert coke.parcel_carbon().min() >= 0.0
        assert np.isfinite(heat.gas_temperature()).all()

    run(m, 1.0, on_step=check)
    c1 = coke.ledger(m)["element_C_content_kg"] + species.ledger(m)["element_C_content_kg"]
    assert c1 == pytest.approx(c0, rel=1e-9)
    assert species.ledger(m)["element_O_content_kg"] == pytest.approx(o0, rel=1e-9)
    Y = species.mass_fractions()
    assert float(Y["O2"][m.geometry.fluid].max()) < 1e-6            # the O2 is gone, not overdrawn
    assert coke.ledger(m)["clipped_kg"] < 1e-9 * c0

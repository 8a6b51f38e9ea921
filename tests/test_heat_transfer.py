"""The heat_transfer effect: Schumann's packed-bed solution, implicit exchange, walls, energy ledger."""
import dataclasses
import math

import cantera as ct
import numpy as np
import pytest
import taichi as ti
from scipy import integrate, special

from scenes import air, box_scene, column_scene, thermal_gas
from solver.model import Model
from solver.scene import (GasInlet, InitialBed, Numerics, PatchLocation, Physics, SolidsMaterial, WallThermal)


def run(model, end_s, dt):
    model.step(dt)
    while model.time_s < end_s - 1e-12:
        r = model.step(min(dt, end_s - model.time_s))
        dt = model.stable_dt(r)
        assert r.finite


def schumann_J(x, y):
    """Schumann (1929) / Anzelius J(x, y) = 1 - int_0^x exp(-(y + s)) I0(2 sqrt(y s)) ds."""
    if x <= 0:
        return 1.0
    f = lambda s: math.exp(-(y + s) + 2 * math.sqrt(y * s)) * special.i0e(2 * math.sqrt(y * s))  # noqa: E731
    return 1.0 - integrate.quad(f, 0.0, x, limit=200)[0]


def test_schumann_heat_exchange():
    """Hot gas through a fixed bed of cold particles: gas and bed temperatures along the bed
    follow Schumann's solution, theta_g = J(xi, tau), theta_s = 1 - J(tau, xi), with
    xi = h a z / (G c_g), tau = h a (t - z/u) / (rho_s c_s eps_s), within 2 % of the rise.

    The bed is fixed by making it heavy (rho_p 1e8 kg/m^3, without gravity: drag moves it by
    micrometres) with rho_s c_s of glass; dilute (eps_s 0.01) so that a cell holds a small
    share (0.05) of the bed's transfer units and the comparison tests the exchange, not the
    grid. h from Ranz-Marshall with Cantera's air properties at the mean temperature."""
    nz, h = 50, 0.008
    T0, T_in, u_s, eps_s, d_p, rho_p, c_s = 300.0, 310.0, 1.5, 0.01, 1e-3, 1e8, 0.02
    Y = air()
    w = 2 * h
    gas_in = ct.Solution("gri30.yaml")
    gas_in.TPY = T_in, 101325.0, Y
    G = gas_in.density * u_s
    scene = column_scene(nz, h, [("hot", G * w * w, T_in, Y)], thermal_gas(T0),
                         materials=(SolidsMaterial("heavy", rho_p, (d_p,), heat_capacity_J_kgK=c_s),),
                         initial_beds=(InitialBed("heavy", 0.0, nz * h, eps_s, T0),),
                         numerics=Numerics(n_parcels=2000, dt_initial_s=1e-3, dt_max_s=2e-3))
    m = Model(scene)
    run(m, 2.0, 1e-3)
    ht = m.effects[0]
    z = (np.arange(nz) + 0.5) * h
    Tg = ht.gas_temperature().mean(axis=(0, 1))
    xp = m.parcels.x.to_numpy()[: m.parcels.n, 2]
    Tp = ht.parcel_temperature()
    Ts = np.array([Tp[(xp >= k * h) & (xp < (k + 1) * h)].mean() for k in range(nz)])

    mean = ct.Solution("gri30.yaml")
    mean.TPY = 0.5 * (T0 + T_in), 101325.0, Y
    mu, k_g, c_g = mean.viscosity, mean.thermal_conductivity, mean.cp_mass
    nu = 2.0 + 0.6 * math.sqrt(G * d_p / mu) * (c_g * mu / k_g) ** (1 / 3)
    ha = nu * k_g / d_p * 6 * eps_s / d_p
    u_i = G / (mean.density * (1 - eps_s))
    xi = ha * z / (G * c_g)
    tau = ha * np.maximum(m.time_s - z / u_i, 0.0) / (rho_p * c_s * eps_s)
    theta_g = np.array([schumann_J(a, b) for a, b in zip(xi, tau)])
    theta_s = np.array([1.0 - schumann_J(b, a) for a, b in zip(xi, tau)])
    assert xi[-1] > 2.0 and theta_s[0] > 0.5          # the front is well inside the bed
    np.testing.assert_allclose((Tg - T0) / (T_in - T0), theta_g, atol=0.02)
    np.testing.assert_allclose((Ts - T0) / (T_in - T0), theta_s, atol=0.02)


def closed_fcc_cell(dt_gas_T, T_parcels, dt_s=1e-3):
    """A closed periodic box of FCC catalyst at eps_s 0.4 (h a ~ 7e7 W m^-3 K^-1)."""
    scene = box_scene((0.04, 0.04, 0.04), (2, 2, 2), periodic=(True, True, True), gravity=(0.0, 0.0, 0.0),
                      gas=thermal_gas(dt_gas_T),
                      physics=Physics(effects=("heat_transfer",), gravity=(0.0, 0.0, 0.0)),
                      materials=(SolidsMaterial("fcc", 1500.0, (70e-6,), heat_capacity_J_kgK=1100.0),),
                      initial_beds=(InitialBed("fcc", 0.0, 0.04, 0.4, T_parcels),),
                      numerics=Numerics(n_parcels=400, dt_initial_s=dt_s, dt_max_s=dt_s))
    return Model(scene)


def test_implicit_exchange_is_stable_and_conservative_at_millisecond_steps():
    """Gas relaxing to dense FCC in microseconds, at 1 ms steps: no overshoot and no
    oscillation; after one step the gas is within 1 % of the start difference of the
    mixture's equilibrium temperature (backward Euler's lag, M c_g / (dt sum K) = 0.4 %
    here), after two within 0.05 K; the enthalpy of gas plus parcels is unchanged."""
    m = closed_fcc_cell(900.0, 1000.0)
    m.initialize()
    ht = m.effects[0]
    e0 = ht.ledger(m)
    gas_mc = m.gas.gas_mass() * 1150.0              # cp of air near 950 K, J/K
    solids_mc = m.parcels.mass_kg() * 1100.0
    T_eq = (gas_mc * 900.0 + solids_mc * 1000.0) / (gas_mc + solids_mc)
    for k in range(3):
        r = m.step(1e-3)
        assert r.finite
        Tg = ht.gas_temperature()
        Tp = ht.parcel_temperature()
        assert Tg.max() <= 1000.0 + 1e-6 and Tp.min() >= T_eq - 0.05
        assert np.abs(Tg - T_eq).max() < (1.0 if k == 0 else 0.05)
    e1 = ht.ledger(m)
    total0 = e0["gas_enthalpy_J"] + e0["solids_enthalpy_J"]
    total1 = e1["gas_enthalpy_J"] + e1["solids_enthalpy_J"]
    assert abs(total1 - total0) < 1e-6 * abs(total0)


def test_fixed_wall_temperature_heats_a_closed_box_towards_the_wall():
    """Gas in a closed box with walls at 400 K: heated monotonically towards 400 K, and the
    heat the walls gave is the enthalpy the gas gained."""
    scene = box_scene((0.05, 0.05, 0.05), (2, 2, 2), gravity=(0.0, 0.0, 0.0), gas=thermal_gas(300.0),
                      physics=Physics(effects=("heat_transfer",), gravity=(0.0, 0.0, 0.0),
                                      wall_thermal=WallThermal("temperature", 400.0, 5.0)),
                      numerics=Numerics(dt_initial_s=1e-2, dt_max_s=1e-2))
    m = Model(scene)
    m.initialize()
    ht = m.effects[0]
    e0 = ht.ledger(m)["gas_enthalpy_J"]
    T_prev = 300.0
    for _ in range(20):
        m.step(1e-2)
        T = float(ht.gas_temperature().mean())
        assert T_prev < T < 400.0
        T_prev = T
    # lumped: dT/dt = h A (T_w - T) / (M c_p), Cantera air near 310 K
    M = m.gas.gas_mass()
    a = 5.0 * 6 * 0.05 ** 2 / (M * 1007.0)
    assert (T_prev - 300.0) == pytest.approx(100.0 * (1 - math.exp(-a * 0.2)), rel=0.02)
    led = ht.ledger(m)
    assert led["gas_enthalpy_J"] - e0 == pytest.approx(led["wall_heat_J"], rel=1e-6)


def test_energy_and_element_ledgers_close_with_hot_and_cold_inlets_mixing():
    """Hot flue gas and cold air mixing over a fluidized sand bed: enthalpy in - out equals
    the change of gas and solids enthalpy to 0.1 % of the throughput; each element too."""
    lx, ly, lz = 0.1, 0.05, 0.2
    flue = {"N2": 0.72, "CO2": 0.15, "H2O": 0.08, "O2": 0.05}
    Y_air = air()
    hot = GasInlet("hot", PatchLocation(2, -1, (0.025, 0.025, 0.0), "rect", half_widths=(0.025, 0.025)),
                   2.0e-4, 700.0, flue)
    cold = GasInlet("cold", PatchLocation(2, -1, (0.075, 0.025, 0.0), "rect", half_widths=(0.025, 0.025)),
                    4.0e-4, 300.0, Y_air)
    scene = box_scene((lx, ly, lz), (4, 2, 8), outlet_Pa=101325.0, gas=thermal_gas(300.0),
                      physics=Physics(effects=("species", "heat_transfer")),
                      materials=(SolidsMaterial("sand", 2600.0, (300e-6,), heat_capacity_J_kgK=800.0),),
                      initial_beds=(InitialBed("sand", 0.0, 0.05, 0.5, 300.0),),
                      numerics=Numerics(n_parcels=1500, dt_initial_s=2e-4, dt_max_s=1e-3))
    scene = dataclasses.replace(scene, gas_inlets=(hot, cold))
    m = Model(scene)
    m.initialize()
    species, ht = m.effects
    e0, s0 = ht.ledger(m), species.ledger(m)
    run(m, 0.4, 2e-4)
    e1, s1 = ht.ledger(m), species.ledger(m)
    change = (e1["gas_enthalpy_J"] + e1["solids_enthalpy_J"]) - (e0["gas_enthalpy_J"] + e0["solids_enthalpy_J"])
    throughput = max(abs(e1["energy_in_J"]), abs(e1["energy_out_J"]))
    assert abs(e1["energy_in_J"] - e1["energy_out_J"] - change) < 1e-3 * throughput
    assert e1["solids_enthalpy_J"] > e0["solids_enthalpy_J"]         # the hot gas heated the bed
    for el in ("C", "H", "O", "N"):
        gained = s1[f"element_{el}_content_kg"] - s0[f"element_{el}_content_kg"]
        net = s1[f"element_{el}_in_kg"] - s1[f"element_{el}_out_kg"]
        assert abs(net - gained) < 1e-3 * s1[f"element_{el}_in_kg"], el


@ti.kernel
def _invert(th: ti.template(), ys: ti.types.ndarray(), Ts: ti.types.ndarray(), guess: ti.types.ndarray(),
            out: ti.types.ndarray()):
    for p in range(Ts.shape[0]):
        y = ti.Vector([0.0] * th.ns, dt=ti.f64)
        for s in ti.static(range(th.ns)):
            y[s] = ys[p, s]
        h = th.enthalpy(y, Ts[p])
        T = th.temperature_of(y, h, guess[p])
        out[p, 0] = T
        out[p, 1] = th.enthalpy(y, T) - h


def test_gas_temperature_inverts_the_enthalpy_table():
    """The gas temperature from its enthalpy (``GasThermo.temperature_of``) returns the
    temperature the table's enthalpy came from, for any composition and from any first
    guess across the table (to 1e-6 K, the enthalpy to rounding), and the table's end where
    the enthalpy lies beyond it."""
    from solver.gas.thermo import of
    scene = column_scene(4, 0.01, [("in", 1e-4, 300.0, air())], thermal_gas(300.0))
    th = of(Model(scene))
    rng = np.random.default_rng(5)
    n = 4000
    T_hi = th.T_lo + th.dT * (th.nT - 1)
    ys = rng.dirichlet(np.full(th.ns, 0.3), n)
    Ts = rng.uniform(th.T_lo + 0.5, T_hi - 0.5, n)
    Ts[:20] = th.T_lo - 50.0                 # beyond the table: its end values hold
    Ts[20:40] = T_hi + 50.0
    guess = rng.uniform(th.T_lo, T_hi, n)
    out = np.zeros((n, 2))
    _invert(th, ys, Ts, guess, out)
    assert np.abs(out[40:, 0] - Ts[40:]).max() < 1e-6
    h_scale = np.abs(th.h_host).max()
    assert np.abs(out[40:, 1]).max() < 1e-12 * h_scale
    np.testing.assert_allclose(out[:20, 0], th.T_lo)
    np.testing.assert_allclose(out[20:40, 0], T_hi)

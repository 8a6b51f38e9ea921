"""The species effect: bounded transport of the gas mass fractions, species ledgers."""
import numpy as np

from scenes import column_scene, thermal_gas
from solver.model import Model
from solver.scene import InitialBed, Numerics, SolidsMaterial


def test_species_sharp_front_never_goes_negative_at_the_largest_stable_step():
    """Pure CO2 replacing nitrogen through a bed (gas fraction jumping from 0.5 to 1 at the
    bed surface), at the gas CFL limit of 1: every mass fraction stays in [0, 1] and they sum
    to one at every step, the CO2 and N2 ledgers close, the front reaches the outlet, and
    the gas there has CO2's density."""
    nz, h = 24, 0.01
    co2 = {"CO2": 1.0}
    G = 0.4 * 1.8          # kg m^-2 s^-1: CO2 at ~0.4 m/s superficial
    scene = column_scene(nz, h, [("co2", G * (2 * h) ** 2, 300.0, co2)], thermal_gas(300.0, {"N2": 1.0}),
                         effects=("species",), gravity=(0.0, 0.0, -9.80665),
                         materials=(SolidsMaterial("sand", 2600.0, (500e-6,)),),
                         initial_beds=(InitialBed("sand", 0.0, 0.1, 0.5),),
                         numerics=Numerics(n_parcels=800, cfl=1.0, parcel_travel_cells=1.0,
                                           dt_initial_s=5e-3, dt_max_s=0.05))
    m = Model(scene)
    m.initialize()
    sp = m.effects[0]
    led0 = sp.ledger(m)
    i_co2, i_n2 = sp.names.index("CO2"), sp.names.index("N2")
    dt, largest = 5e-3, 0.0
    fluid = m.geometry.fluid
    while m.time_s < 1.5:
        r = m.step(dt)
        assert r.finite
        largest = max(largest, dt)
        Y = m.effects[0].transport.phi.to_numpy()[:, fluid]
        assert Y.min() >= 0.0 and Y.max() <= 1.0 + 1e-12
        assert np.abs(Y.sum(axis=0) - 1.0).max() < 1e-12
        dt = m.stable_dt(r)
    assert largest * r.max_gas_speed_m_s / h > 0.5      # steps the gas CFL allows, not tiny ones
    Y_top = sp.mass_fractions()["CO2"][:, :, -1].mean()
    assert Y_top > 0.9
    led = sp.ledger(m)
    for s in ("CO2", "N2"):
        net = led[f"{s}_in_kg"] - led[f"{s}_out_kg"]
        gained = led[f"{s}_content_kg"] - led0[f"{s}_content_kg"]
        assert abs(net - gained) < 1e-6 * max(led["CO2_in_kg"], led0["N2_content_kg"]), s
    assert led["N2_in_kg"] == 0.0 and led["N2_out_kg"] > 0.9 * led0["N2_content_kg"]
    # the composition sets the density: the freeboard, now CO2, holds p M / (R T) of CO2
    # (44/28 of the nitrogen it held)
    top = (slice(None), slice(None), -1)
    rho = m.gas.rho.to_numpy()[top]
    y_top = sp.mass_fractions()["CO2"][top]
    M_mix = 1.0 / (y_top / 0.0440098 + (1.0 - y_top) / 0.0280134)
    np.testing.assert_allclose(rho, m.gas.p.to_numpy()[top] * M_mix / (8.314462618 * 300.0), rtol=2e-3)

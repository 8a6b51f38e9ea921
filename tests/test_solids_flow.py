"""Solids flowing through: a fed inlet, level control, a cyclone return loop, schedules.

All scenes share one grid and one parcel-store size, so the solver compiles once for them.
"""
import os

import numpy as np
import pytest

import solver.runtime
from scenes import box_scene, run
from solver.model import Model
from solver.parcels.solids_flow import schedule_mean, schedule_value
from solver.scene import (GasProperties, InitialBed, Numerics, PatchLocation, Physics, SceneError, SolidsInlet,
                          SolidsMaterial, SolidsOutlet)

AIR = GasProperties(temperature_K=293.15, viscosity_Pa_s=1.8e-5)
RHO_AIR = 101325.0 / (AIR.specific_gas_constant * 293.15)
LX = LY = 0.2
LZ = 0.8
SHAPE = (2, 2, 8)
CAPACITY = 1200          # one store size for every scene here (one compiled kernel set)
RHO_P = 2500.0
BED_TOP = 0.2
N0 = 512


def flow_scene(U, d, solids_inlets=(), solids_outlets=(), end_time_s=12.0, gas_schedule=()):
    """A 0.2 x 0.2 x 0.8 m box, bottom gas inlet at superficial velocity U, top outlet at 1
    atm, a 0.2 m bed of sand of diameter d at solids fraction 0.5 (10 kg, 512 parcels)."""
    sc = box_scene((LX, LY, LZ), SHAPE, gas=AIR, inlet_kg_s=RHO_AIR * U * LX * LY, outlet_Pa=101325.0,
                   materials=(SolidsMaterial("sand", RHO_P, (d,)),),
                   initial_beds=(InitialBed("sand", 0.0, BED_TOP, 0.5),),
                   solids_inlets=tuple(solids_inlets), solids_outlets=tuple(solids_outlets),
                   physics=Physics(gravity=(0.0, 0.0, -9.80665)),
                   numerics=Numerics(n_parcels=N0, dt_initial_s=1e-4, dt_max_s=1e-2, end_time_s=end_time_s,
                                     parcel_capacity=CAPACITY))
    if gas_schedule:
        from dataclasses import replace
        sc = replace(sc, gas_inlets=(replace(sc.gas_inlets[0], schedule=tuple(gas_schedule)),))
    return sc


def side_feed(kg_s, schedule=(), mode="ramp"):
    """A feed port on the -x wall at z = 0.6 m (one face)."""
    return SolidsInlet("feed", PatchLocation(0, -1, (0.0, 0.05, 0.65), "rect", half_widths=(0.04, 0.04)), "sand",
                       kg_s, 293.15, schedule=tuple(schedule), schedule_mode=mode)


def _restart_taichi():
    solver.runtime.reset()
    solver.runtime.init("cpu", threads=int(os.environ.get("REACTOR_DESIGNER_THREADS", "2")))


def test_schedule_ramp_and_steps_values():
    """A ramp interpolates linearly and holds its end values; steps hold each value from its time on."""
    ramp = ((1.0, 0.0), (3.0, 2.0))
    assert [schedule_value(ramp, "ramp", t, 9.0) for t in (0.0, 1.0, 2.0, 2.5, 3.0, 5.0)] == \
        pytest.approx([0.0, 0.0, 1.0, 1.5, 2.0, 2.0])
    steps = ((1.0, 0.5), (3.0, 2.0))
    assert [schedule_value(steps, "steps", t, 9.0) for t in (0.0, 0.999, 1.0, 2.9, 3.0, 7.0)] == \
        pytest.approx([9.0, 9.0, 0.5, 0.5, 2.0, 2.0])
    assert schedule_value((), "ramp", 4.0, 1.25) == 1.25
    # the mean over an interval is the schedule's integral over it / its length
    assert schedule_mean(ramp, "ramp", 0.0, 4.0, 9.0) == pytest.approx((0.5 * 2.0 * 2.0 + 2.0) / 4.0)
    assert schedule_mean(steps, "steps", 0.5, 3.5, 9.0) == pytest.approx((9.0 * 0.5 + 0.5 * 2.0 + 2.0 * 0.5) / 3.0)


@pytest.fixture(scope="module")
def fed_bed():
    """A 10 kg bed fed 1 kg/s from the side for 10 s (steps schedule: 1 kg/s from 0, 0 from
    10 s), run to 11 s, with a level-control withdrawal at the bottom: 10 kg fed, more than
    the bed holds above its initial level. The numbers both tests below read."""
    draw = SolidsOutlet("drain", PatchLocation(2, -1, (LX / 2, LY / 2, 0.0), "all"), mode="level_control")
    sc = flow_scene(0.02, 300e-6, solids_inlets=(side_feed(1.0, ((0.0, 1.0), (10.0, 0.0)), "steps"),),
                    solids_outlets=(draw,))
    m = Model(sc)
    m.initialize()
    out = {"inv0": m.parcels.mass_kg(), "n0": m.parcels.n, "fed_steps": [], "worst": 0.0}

    def watch(mm, r):
        out["fed_steps"].append(r.solids_in_kg)
        out["worst"] = max(out["worst"], abs(mm.parcels.mass_kg() - out["inv0"]) / out["inv0"])
    run(m, 10.0, on_step=watch)
    out["fed_at_10_kg"] = m.solids_in_kg
    run(m, 11.0, on_step=watch)
    out.update(fed_kg=m.solids_in_kg, withdrawn_kg=m.solids_flow.withdrawn_kg, out_kg=m.solids_out_kg,
               inventory_kg=m.parcels.mass_kg(), z=m.parcels.to_numpy()["x"][:, 2])
    # a fresh Taichi runtime after it (as the per-test fixture gives after a long test): the
    # next test's fields then take the same ids as in a run of that test alone, and its
    # compiled kernels are found in the cache
    _restart_taichi()
    return out


def test_solids_inlet_feeds_the_set_mass_within_one_parcel(fed_bed):
    """The inlet at 1 kg/s for 10 s puts in 10 kg within one parcel's mass (19.5 g), the
    steps' sum is the total, and nothing comes after the schedule stops the feed at 10 s."""
    m_parcel = fed_bed["inv0"] / fed_bed["n0"]
    assert abs(fed_bed["fed_at_10_kg"] - 10.0) <= m_parcel
    assert sum(fed_bed["fed_steps"]) == pytest.approx(fed_bed["fed_kg"], rel=1e-12)
    assert fed_bed["fed_kg"] == fed_bed["fed_at_10_kg"]


def test_level_control_holds_the_inventory_within_2_percent(fed_bed):
    """With 10 kg fed onto the 10 kg bed, level control at the bottom holds the inventory
    within 2 % of its initial value at every step, withdraws what was fed to that accuracy,
    the solids ledger (initial + in - out = inventory) closes to round-off, and the fed
    parcels fell onto the bed (none above 0.5 m)."""
    inv0 = fed_bed["inv0"]
    assert fed_bed["worst"] < 0.02
    assert fed_bed["withdrawn_kg"] == pytest.approx(fed_bed["fed_kg"], abs=0.02 * inv0)
    assert inv0 + fed_bed["fed_kg"] - fed_bed["out_kg"] == pytest.approx(fed_bed["inventory_kg"], rel=1e-6)
    assert np.all((fed_bed["z"] > 0) & (fed_bed["z"] < 0.5))


def test_cyclone_return_keeps_a_closed_loop_solids_mass_constant():
    """60 um sand blown at 1.5 m/s (terminal velocity 0.27 m/s) leaves through the top
    outlet; the cyclone return there puts every parcel back at z = 0.15 m. The gas carries
    out more than the whole inventory within 2 s, yet the vessel's solids mass and parcel
    count stay exactly constant (the net solids out is zero). The gas inlet ramps from 0.5
    to 1.5 m/s over the first 0.5 s: the gas ledger takes in the ramp's integral (whatever the
    steps)."""
    U = 1.5
    ret = SolidsOutlet("cyclone", PatchLocation(2, 1, (LX / 2, LY / 2, LZ), "all"), mode="cyclone_return",
                       return_to=(LX / 2, LY / 2, 0.15))
    m_dot = RHO_AIR * U * LX * LY
    sc = flow_scene(U, 60e-6, solids_outlets=(ret,), gas_schedule=((0.0, m_dot / 3.0), (0.5, m_dot)))
    m = Model(sc)
    m.initialize()
    inv0, n0 = m.parcels.mass_kg(), m.parcels.n
    gas_in = [0.0]

    def watch(mm, r):
        gas_in[0] += r.gas_inflow_kg
    run(m, 2.0, on_step=watch)
    ramp_mass = m_dot * (0.5 * (1 / 3 + 1) * 0.5 + 1.5)
    assert gas_in[0] == pytest.approx(ramp_mass, rel=1e-9)
    assert m.cyclone_kg > inv0                           # the loop really circulates
    assert m.parcels.n == n0
    assert abs(m.solids_out_kg) < 1e-12 * m.cyclone_kg     # net out: round-off of the sums
    assert m.parcels.mass_kg() == pytest.approx(inv0, rel=1e-12)


def test_cyclone_return_needs_a_return_point():
    with pytest.raises(SceneError, match="return_to"):
        SolidsOutlet("cyclone", PatchLocation(2, 1, (0.1, 0.1, 0.8), "all"), mode="cyclone_return")


def test_parcel_capacity_below_the_initial_bed_is_refused():
    from dataclasses import replace
    sc = flow_scene(0.02, 300e-6)
    sc = replace(sc, numerics=replace(sc.numerics, parcel_capacity=100))
    with pytest.raises(SceneError, match="numerics.parcel_capacity"):
        Model(sc)


def test_solids_flow_resumes_from_its_saved_state():
    """A model restarted from another's state at 1 s (feed owed, withdrawal target, random
    stream) feeds and withdraws the same parcels to 1.5 s as the one that ran on."""
    draw = SolidsOutlet("drain", PatchLocation(2, -1, (LX / 2, LY / 2, 0.0), "all"), mode="level_control",
                        target_inventory_kg=9.5)
    sc = flow_scene(0.02, 300e-6, solids_inlets=(side_feed(0.7),), solids_outlets=(draw,))
    a = Model(sc)
    a.initialize()
    run(a, 1.0)
    st = a.state()
    run(a, 1.5)
    fed, drawn, n, z = a.solids_in_kg, a.solids_flow.withdrawn_kg, a.parcels.n, a.parcels.to_numpy()["x"][:, 2]
    # a fresh Taichi runtime for the second model: its fields then take the first one's ids,
    # and it finds the first one's compiled kernels
    del a
    _restart_taichi()
    b = Model(sc)
    b.initialize()
    b.load_state(st)
    assert b.time_s == pytest.approx(1.0)
    run(b, 1.5)
    assert b.solids_in_kg == fed and b.solids_flow.withdrawn_kg == pytest.approx(drawn)
    assert b.parcels.n == n
    np.testing.assert_allclose(np.sort(b.parcels.to_numpy()["x"][:, 2]), np.sort(z), atol=1e-6)


def test_mass_flow_withdrawal_owes_its_rate_while_its_port_is_uncovered():
    """A 0.5 kg/s withdrawal through a side port above the bed finds no solids there: it takes
    nothing, and owes 0.5 kg/s x t (the steps that find the port empty lose nothing). When 40
    parcels are put at the port, the next step withdraws what is owed within one parcel."""
    port = SolidsOutlet("draw", PatchLocation(0, -1, (0.0, 0.05, 0.65), "rect", half_widths=(0.04, 0.04)),
                        mode="mass_flow", mass_flow_kg_s=0.5)
    m = Model(flow_scene(0.02, 300e-6, solids_outlets=(port,)))
    m.initialize()
    run(m, 0.3)
    flow = m.solids_flow
    assert flow.withdrawn_kg == 0.0
    owed = flow.withdrawals[0].owed_kg
    assert owed == pytest.approx(0.5 * 0.3, rel=1e-9)
    # 40 parcels (0.78 kg) moved into the port's cell, at rest
    pc = m.parcels
    x = pc.x.to_numpy()
    rng = np.random.default_rng(1)
    x[:40] = np.array([0.0, 0.0, 0.6]) + rng.random((40, 3)) * np.array([0.1, 0.1, 0.1])
    pc.x.from_numpy(x)
    v = pc.v.to_numpy()
    v[:40] = 0.0
    pc.v.from_numpy(v)
    pc.update_cells()
    m_parcel = m.initial_parcel_mass_kg
    dt = 1e-3
    m.step(dt)
    assert flow.withdrawn_kg == pytest.approx(owed + 0.5 * dt, abs=m_parcel)


def test_dem_particles_fed_and_withdrawn_keep_the_ledger_unique_ids_and_their_volume():
    """Under DEM the same solids flow runs (issue 11: one plant under every solids model):
    the side feed at 5 kg/s for 3 s (769 parcels onto the 512-parcel bed, more ids than the
    store's 1200 over the run) with level control at the bottom. The solids ledger closes
    (initial + in - out = inventory), the inventory is held within 5 %, every particle
    present has its own id (given afresh once, when the range was spent), and each contact
    sphere has its parcel's volume (diameter w^(1/3) d, so a parcel's contact mass is its
    mass); a state loaded back continues the ids beyond its own and has the same radii."""
    from dataclasses import replace

    from solver.scene import DEMParams
    draw = SolidsOutlet("drain", PatchLocation(2, -1, (LX / 2, LY / 2, 0.0), "all"), mode="level_control")
    sc = flow_scene(0.02, 300e-6, solids_inlets=(side_feed(5.0, ((0.0, 5.0), (3.0, 0.0)), "steps"),),
                    solids_outlets=(draw,), end_time_s=3.3)
    sc = replace(sc, physics=replace(sc.physics, solids_model="dem",
                                     dem=DEMParams(k_n_N_m=3.0e3, e=0.8, mu=0.3, steps_per_collision=20.0)))
    m = Model(sc)
    m.initialize()
    inv0 = m.parcels.mass_kg()
    worst = [0.0]

    def watch(mm, r):
        worst[0] = max(worst[0], abs(mm.parcels.mass_kg() - inv0) / inv0)
    run(m, 3.3, on_step=watch)
    n = m.parcels.n
    eng = m.solids.engine
    assert m.solids_in_kg > 14.5 and eng.id_renumbers >= 1
    assert inv0 + m.solids_in_kg - m.solids_out_kg == pytest.approx(m.parcels.mass_kg(), rel=1e-6)
    assert worst[0] < 0.05
    ids = eng.pid.to_numpy()[:n]
    assert ids.min() >= 0 and len(np.unique(ids)) == n
    p = m.parcels.to_numpy()
    assert np.allclose(eng.r.to_numpy()[:n], 0.5 * np.cbrt(np.maximum(p["w"], 1.0)) * p["d"], rtol=1e-6)
    assert int(eng.nonfinite[None]) == 0
    # a state loaded into a model whose id counter knows nothing of it (a resumed run, or
    # --init-from another run): the next arrival's id lies beyond every loaded one
    st = m.state()
    eng.next_id[None] = 0
    eng.r.fill(0.0)
    m.load_state(st)
    assert int(eng.next_id[None]) > int(eng.pid.to_numpy()[:n].max())
    assert np.array_equal(eng.r.to_numpy()[:n], st["parcels/scalar_dem_r"][:n])
    _restart_taichi()


def test_projection_after_the_flow_starts_from_the_parcels_it_placed_and_took():
    """Fed from the side, drawn at 0.5 kg/s from the other side at z = 0.3 m, and its 60 um
    sand blown at 1.5 m/s to a cyclone return at z = 0.15 m: after each step in which the flow fed or
    returned parcels, the solids fraction the close-pack projection leaves (the last
    projection's, changed by the parcels the flow placed and took: ``project_after_flow``)
    is a fresh deposit of every parcel in the vessel, the withdrawn ones out, to 1e-12 of
    its peak, in steps that fed, returned and withdrew alike."""
    U = 1.5
    ret = SolidsOutlet("cyclone", PatchLocation(2, 1, (LX / 2, LY / 2, LZ), "all"), mode="cyclone_return",
                       return_to=(LX / 2, LY / 2, 0.15))
    draw = SolidsOutlet("draw", PatchLocation(0, 1, (LX, 0.05, 0.3), "rect", half_widths=(0.04, 0.04)),
                        mode="mass_flow", mass_flow_kg_s=0.5)
    sc = flow_scene(U, 60e-6, solids_inlets=(side_feed(1.0),), solids_outlets=(ret, draw))
    m = Model(sc)
    m.initialize()
    seen = {"fed": 0, "returned": 0, "withdrawn": 0, "checked": 0}

    def check(mm, r):
        fl = mm.last_flow
        if fl is None or not (fl.injected_n or fl.returned_n):
            return
        carried = mm.interphase.eps_s.to_numpy()
        mm.interphase.deposit_volume()                # every live parcel where it is
        fresh = mm.interphase.eps_s.to_numpy()
        np.testing.assert_allclose(carried, fresh, rtol=0.0, atol=1e-12 * fresh.max())
        seen["checked"] += 1
        seen["fed"] += fl.injected_n > 0
        seen["returned"] += fl.returned_n > 0
        seen["withdrawn"] += fl.withdrawn_n > 0
    run(m, 1.0, on_step=check)
    assert min(seen.values()) >= 3, seen

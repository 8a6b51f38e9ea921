"""The gas-solid vortex unit (issue: lab-scale validation plants, part 3; physics.md 6e):
sub-grid slots, their jets, the flux-form convection, the torque ledger and the design
numbers."""
import math

import numpy as np
import pytest

import reactor_designer as rd
from reactor_designer import design_vortex
from scenes import box_scene
from solver.grid import build_geometry

PLANT = "vortex_unit_gsvu80"


def test_slot_narrower_than_a_face_enters_through_a_column_over_its_height():
    """Each 1 mm x 15 mm slot takes the boundary faces nearest it over the whole chamber
    height (not one face carrying the whole slot at 475 m/s), and carries an eighth of the flow."""
    plant = rd.load_plant(PLANT)
    scene = rd.build_scene(plant)
    geo = build_geometry(scene)
    slots = [p for p in geo.patches if p.name.startswith("slots_")]
    assert len(slots) == 8
    nz = scene.grid.shape[2]
    total = rd.build.gas_inlet_mass_flow(plant, plant.gas_inlets[0])
    R = scene.vessel.sections[0].radius
    h = scene.grid.cell_size
    for p in slots:
        layers = sorted(set(p.faces[:, 2].tolist()))
        assert layers == list(range(nz)), p.name           # the slot's full height
        assert len(p.faces) % nz == 0 and len(p.faces) // nz in (1, 2)   # one line of faces (two on a tie)
        assert p.spec.mass_flow_kg_s == pytest.approx(total / 8, rel=1e-12)
        # on the wall: the faces' centres within a cell of the chamber's radius
        o = np.asarray(scene.grid.origin)
        c = o + (p.faces + 0.5) * np.asarray(h)
        c[:, p.axis] = o[p.axis] + p.faces[:, p.axis] * h[p.axis]
        assert np.all(np.abs(np.hypot(c[:, 0], c[:, 1]) - R) < 1.5 * max(h[:2])), p.name


def test_slot_jets_point_ten_degrees_inward_of_the_tangent_counter_clockwise():
    scene = rd.build_scene(rd.load_plant(PLANT))
    for g in scene.gas_inlets:
        c = np.asarray(g.location.center[:2])
        r_hat = c / np.linalg.norm(c)
        t_hat = np.array([-r_hat[1], r_hat[0]])
        d = np.asarray(g.jet.direction[:2])
        assert d @ t_hat == pytest.approx(math.cos(math.radians(10)), abs=1e-12)
        assert d @ r_hat == pytest.approx(-math.sin(math.radians(10)), abs=1e-12)
        assert g.jet.port_area_m2 == pytest.approx(1e-3 * 15e-3)


def _chamber(cells="[4 mm, 4 mm, 3 mm]", convection="conservative"):
    """The vortex chamber without its solids (a bed of 1e-9 g over the plate: a parcel)."""
    from solver.model import Model
    plant = rd.load_plant(PLANT, {"numerics.cell_size": cells, "initial_bed.mass": "1e-9 g",
                                  "initial_bed.outside_radius": "1 mm",
                                  "physics.solids_model": "mppic", "numerics.momentum_convection": convection})
    return plant, Model(rd.build_scene(plant))


def test_jets_bring_their_torque_m_u_r_cos_alpha(taichi_cpu):
    """The torque the slots' sources and faces give the gas is the jets' analytic
    m U R cos(10 deg), U = m / (rho A_slot) at the outlet's pressure, every step."""
    plant, m = _chamber()
    m.step(1e-6)
    sc = m.scene
    rho = sc.outlets[0].pressure_Pa / (sc.gas.specific_gas_constant * sc.gas_inlets[0].temperature_K)
    m_slot = sc.gas_inlets[0].mass_flow_kg_s
    U = m_slot / (rho * 15e-6)
    R = sc.vessel.sections[0].radius
    analytic = 8 * m_slot * U * R * math.cos(math.radians(10))
    given = m.gas_solver.last_jet_torque + m.gas_solver.jets.face_torque()
    assert given == pytest.approx(analytic, rel=1e-9)
    assert m.gas_solver.jets.nominal_torque() == pytest.approx(analytic, rel=1e-9)


def _still_gas(scene, p_Pa):
    """Gas fields and solver of a scene with no solids (eps 1) at uniform pressure."""
    from solver.gas import GasFields, GasSolver
    f = GasFields(scene, build_geometry(scene))
    gs = GasSolver(f, tolerance=1e-12)
    f.p.fill(p_Pa)
    f.update_density_from_pressure()
    for a in range(3):
        f.eps_face[a].fill(1.0)
    f.eps_g.fill(1.0)
    f.eps_g_prev.fill(1.0)
    return f, gs


def test_flux_form_convection_conserves_momentum_in_a_periodic_box(taichi_cpu):
    """A periodic box, no walls, no forces, a discretely divergence-free swirl: the flux form
    keeps the gas's total x and y momentum (what leaves one control volume enters the next;
    measured 8e-6 of the motion after 40 steps, the gas's compressibility: the control
    volumes' density changes, which the flux form's u div(m) term carries); the advective
    form loses 9 % of it."""
    from solver.scene import Numerics
    n, L = 16, 0.016
    drift = {}
    for conv in ("conservative", "advective"):
        sc = box_scene((L, L, L / n * 2), (n, n, 2), periodic=(True, True, True), gravity=(0.0, 0.0, 0.0),
                       numerics=Numerics(momentum_convection=conv))
        f, gs = _still_gas(sc, 101325.0)
        # stream function on the cell corners: u = dpsi/dy on x-faces, v = -dpsi/dx on y-faces
        k = 2 * math.pi / L
        xc = np.arange(n + 1) * L / n
        psi = np.sin(k * xc)[:, None] * np.sin(k * xc)[None, :] + 0.5 * np.sin(2 * k * xc)[:, None]
        u = (psi[:, 1:] - psi[:, :-1]) / (L / n) * 0.005          # (n+1, n)
        v = -(psi[1:, :] - psi[:-1, :]) / (L / n) * 0.005          # (n, n+1)
        f.u[0].from_numpy(np.repeat(u[:, :, None], 2, axis=2))
        f.u[1].from_numpy(np.repeat(v[:, :, None], 2, axis=2))
        f.u[2].fill(0.0)
        p0 = [f.u[a].to_numpy()[: n].sum() if a == 0 else f.u[a].to_numpy()[:, : n].sum() for a in range(2)]
        scale = np.abs(f.u[0].to_numpy()[:n]).sum()
        for _ in range(40):
            gs.step(2e-5)
        p1 = [f.u[a].to_numpy()[: n].sum() if a == 0 else f.u[a].to_numpy()[:, : n].sum() for a in range(2)]
        drift[conv] = max(abs(p1[a] - p0[a]) for a in range(2)) / scale
    assert drift["conservative"] < 1e-4, drift
    assert drift["advective"] > 1000 * drift["conservative"], drift


def test_flux_form_convection_keeps_the_angular_momentum_of_a_closed_stair_stepped_cylinder(taichi_cpu):
    """The vortex chamber closed (no slots, no outlet) holding a discretely divergence-free
    swirl with no flow through its walls: the flux form's interior exchanges move no angular
    momentum about the axis; all the convection's torque is what it hands the stair steps
    (``wall_flux``), to round-off. (The upwind corner fluxes of before lost 15 % of L U / R.)"""
    import dataclasses
    from solver.torque_ledger import TorqueLedger
    sc = rd.build_scene(rd.load_plant(PLANT, {"numerics.cell_size": "[4 mm, 4 mm, 3 mm]",
                                              "numerics.momentum_convection": "conservative"}))
    sc = dataclasses.replace(sc, gas_inlets=(), outlets=(), initial_beds=())
    geo = build_geometry(sc)
    f, gs = _still_gas(sc, 106000.0)
    g = sc.grid
    nx, ny, nz = g.shape
    h, o = g.cell_size, g.origin
    X = o[0] + np.arange(nx + 1) * h[0]
    Y = o[1] + np.arange(ny + 1) * h[1]
    psi = (0.04 ** 2 - X[:, None] ** 2 - Y[None, :] ** 2) * (1 + 0.3 * np.sin(7 * np.arctan2(Y[None, :], X[:, None])))
    fl = np.zeros((nx + 2, ny + 2), bool)
    fl[1:-1, 1:-1] = geo.fluid[:, :, 0].astype(bool)
    gas_corner = fl[:-1, :-1] & fl[1:, :-1] & fl[:-1, 1:] & fl[1:, 1:]
    psi = np.where(gas_corner, psi, 0.0) * 200.0       # no flow through any wall face
    u = (psi[:, 1:] - psi[:, :-1]) / h[1]
    v = -(psi[1:, :] - psi[:-1, :]) / h[0]
    f.u[0].from_numpy(np.repeat(u[:, :, None], nz, axis=2))
    f.u[1].from_numpy(np.repeat(v[:, :, None], nz, axis=2))
    f.u[2].fill(0.0)
    for b in range(3):
        gs.momentum._store_fluxes(b)
    t = TorqueLedger(f, None, None, gs.momentum)
    terms = t._face_terms(0).to_numpy() + t._face_terms(1).to_numpy()
    conv, walls, L = terms[5], terms[7], terms[4]
    scale = abs(L) * np.abs(u).max() / 0.04
    assert abs(conv) > 0.05 * scale                   # the steps do take a torque
    assert abs(conv + walls) < 1e-9 * scale, (conv, walls)


def test_vortex_chamber_ledger_holds_its_discrete_terms(fresh_taichi):
    """The torque ledger adds up: the source's, the convection's, the viscous, drag and
    pressure torques integrated over the steps equal the gas's angular momentum (from rest)
    within 2 % of what the jets brought (the terms are taken at the end of each step, the
    predictor took them at its start). From a fresh Taichi: after the short test before it
    (not finalised) the field layout differed and its kernels were compiled again each run
    (187 s against 31 s)."""
    plant, m = _chamber()
    dt = 2e-5
    while m.time_s < 2e-3 - 1e-12:
        r = m.step(dt)
        assert r.finite
    T = m.torque.totals
    L = m.torque.content()["gas"]
    got = T["jet_source"] + T["convection"] + T["viscous"] + T["drag"] + T["pressure_gas"]
    assert L > 0.1 * T["jets"]                  # the gas spins up counter-clockwise
    assert abs(got - L) < 0.02 * T["jets"], (got, L, T)


# ------------------------------------------------------------------ design numbers
def _solid_body(omega=50.0, R=0.04, t_bed=0.003, n=20000, seed=1):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform((R - t_bed) ** 2, R ** 2, n))
    phi = rng.uniform(-math.pi, math.pi, n)
    z = rng.uniform(0.0, 0.015, n)
    x = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    v = np.stack([-omega * x[:, 1], omega * x[:, 0], np.zeros(n)], axis=1)
    return x, v


def test_vortex_profiles_of_a_solid_body_rotation():
    """Parcels turning as a solid body at 50 rad/s in a 3 mm annulus at the wall: the
    profiles read omega r at r = 37 and 39 mm in every sector bin, no radial velocity."""
    x, v = _solid_body()
    vm = {"radius_m": 0.04, "z_bottom_m": 0.0, "z_top_m": 0.015,
          "slot_azimuths_rad": [2 * math.pi * k / 8 for k in range(8)]}
    rows = design_vortex.sector_profiles(x, v, np.ones(len(x)), vm)
    assert len(rows) == 2 * design_vortex.N_SECTOR_BINS
    for row in rows:
        if row["r_m"] == 0.037:
            # the ring 36-38 mm holds the annulus's part from 37 mm outward
            assert row["azimuthal_velocity_m_s"] == pytest.approx(50.0 * 0.0375, rel=0.01)
        else:
            assert row["azimuthal_velocity_m_s"] == pytest.approx(50.0 * 0.039, rel=0.01)
        assert abs(row["radial_velocity_m_s"]) < 1e-9


def test_vortex_bed_thickness_of_a_uniform_annulus():
    """A 3 mm annulus at the wall holding solids uniformly: its thickness reads 3 mm within
    one ring of the binning, its solids fraction the annulus's."""
    x, v = _solid_body(t_bed=0.003, n=200000)
    vm = {"radius_m": 0.04, "z_bottom_m": 0.0, "z_top_m": 0.015}
    vol = np.full(len(x), 1e-11)
    rc, es = design_vortex.radial_solids_fraction(x, vol, 1, vm)
    t = design_vortex.bed_thickness(rc, es, 0.04)
    assert t == pytest.approx(0.003, abs=design_vortex.RADIAL_BIN_M)
    expected = vol.sum() / (math.pi * (0.04 ** 2 - 0.037 ** 2) * 0.015)
    assert es[rc > 0.0375].mean() == pytest.approx(expected, rel=0.02)


def _run_vortex(out, *sets, end_time=None):
    import subprocess
    import sys
    cmd = [sys.executable, "-m", "reactor_designer", "run", PLANT, "--out", str(out), "--no-pictures", "--quiet"]
    if end_time is not None:
        cmd += ["--end-time", str(end_time)]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=4 * 3600)
    assert p.returncode == 0, p.stderr[-3000:]
    import json
    return json.loads((out / "summary.json").read_text())


def test_run_writes_the_vortex_profiles_and_torque_ledger(tmp_path):
    """`run` of the vortex unit (coarse cells, 5 ms) puts `vortex` in summary.json (torque
    ledger, profiles at r = 37 and 39 mm, bed thickness, slip) and writes
    vortex_profiles.csv and .xlsx; the jets' torque there is the analytic m U R cos(10 deg)."""
    import pandas as pd
    out = tmp_path / "v"
    s = _run_vortex(out, "numerics.cell_size=[4 mm, 4 mm, 3 mm]", "numerics.averaging_start=0.002 s",
                    "numerics.output_interval=0.001 s", end_time=0.005)
    vx = s["vortex"]
    plant = rd.load_plant(PLANT)
    m_tot = rd.build.gas_inlet_mass_flow(plant, plant.gas_inlets[0])
    rho = 106e3 / (rd.build_scene(plant).gas.specific_gas_constant * plant.gas_inlets[0].temperature)
    U = m_tot / 8 / (rho * 15e-6)
    nominal = m_tot * U * 0.04 * math.cos(math.radians(10))
    assert vx["torque"]["jets_nominal_N_m"] == pytest.approx(nominal, rel=1e-6)
    assert vx["torque"]["jets_in_N_m"] == pytest.approx(nominal, rel=0.05)   # the slots' inflow through the bed
    for k in ("outlet_N_m", "wall_total_N_m", "wall_solids_N_m", "closure", "discrete_residual"):
        assert vx["torque"][k] is not None and math.isfinite(vx["torque"][k]), k
    df = pd.read_csv(out / "vortex_profiles.csv")
    assert set(df["r_m"]) == {0.037, 0.039}
    assert len(df) == 2 * design_vortex.N_SECTOR_BINS
    assert set(df.columns) >= {"relative_azimuthal_position", "azimuthal_velocity_m_s", "radial_velocity_m_s"}
    assert (out / "vortex_profiles.xlsx").stat().st_size > 0
    assert vx["slip_velocity_m_s"]["azimuthal"] is not None and vx["bed_thickness_m"] is not None


@pytest.mark.slow
def test_vortex_unit_forms_a_rotating_bed_and_balances_its_torque(tmp_path):
    """The plant as shipped (MP-PIC, 0.2 s, averaged over 0.1-0.2 s): the solids turn
    counter-clockwise with the jets at metres per second, held against the outer wall (a
    bed a few millimetres thick, the solids' mean radius beyond 30 mm), and the torque
    balance (jets in = outlet + walls + the rise of angular momentum) closes within 5 %."""
    s = _run_vortex(tmp_path / "v")
    vx = s["vortex"]
    assert 0.5 < vx["mean_azimuthal_particle_velocity_m_s"] < 20.0
    assert vx["bed_thickness_m"] < 0.01
    assert abs(vx["torque"]["closure"]) < 0.05, vx["torque"]
    assert all(r["azimuthal_velocity_m_s"] is not None for r in vx["profiles"])


def test_initial_bed_outside_a_radius_is_a_ring_at_the_wall_with_its_mass():
    """`initial_bed.outside_radius`: the vortex unit's 10.7 g start as a ring beyond r = 32 mm
    (clear of the 15 mm outlet), its height from the annulus's area, its mass exact."""
    from solver.parcels.seeding import seed_initial_beds
    plant = rd.load_plant(PLANT)
    scene = rd.build_scene(plant)
    bed = scene.initial_beds[0]
    R, r_in = 0.04, 0.032
    h = 0.0107 / (2700 * 0.5 * math.pi * (R ** 2 - r_in ** 2))
    assert bed.z_top_m - bed.z_bottom_m == pytest.approx(h, rel=0.01)
    s = seed_initial_beds(scene, build_geometry(scene), np.random.default_rng(0))
    g = scene.grid
    cells = np.floor((s["x"] - np.asarray(g.origin)) / np.asarray(g.cell_size)).astype(int)
    rc = np.hypot(*(np.asarray(g.origin[:2])[:, None] + (cells[:, :2].T + 0.5) * np.asarray(g.cell_size[:2])[:, None]))
    assert rc.min() >= r_in - 1e-12
    assert s["mass_kg"] == pytest.approx(0.0107, rel=1e-12)
    assert (s["w"] * 2700 * math.pi / 6 * s["d"] ** 3).sum() == pytest.approx(0.0107, rel=1e-9)

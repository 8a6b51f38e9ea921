"""Coarse-grained hard spheres (issue 11): the CGP restitution of M1-M5, the DEM issue's
bounce and head-on pair under CGHS, friction's rolling limit, Haff's law at W = 1 and under
M5 at W = 8 and 64, and the pseudo-2-D bed under CGHS."""
import math

import numpy as np
import pytest

from solver.parcels.store import ParcelStore
from solver.scene import CGHSParams
from solver.solids.cghs import CGHSEngine
from solver.solids.cgp_scaling import cgp_restitution, m5_weight_limit

G = 9.80665


def engine(x, v, d, rho, box, periodic, gravity=(0.0, 0.0, 0.0), w=1.0, **params):
    x = np.asarray(x, float)
    n = len(x)
    st = ParcelStore(n, (1, 1, 1), (0.0, 0.0, 0.0), box)
    st.add(x, np.asarray(v, float), np.broadcast_to(d, (n,)), np.broadcast_to(rho, (n,)),
           np.broadcast_to(w, (n,)).astype(float))
    eng = CGHSEngine(st, CGHSParams(**params), (0.0, 0.0, 0.0), box, periodic, gravity)
    eng.prepare()
    return st, eng


def masses(st):
    d = st.d.to_numpy()[: st.n].astype(float)
    w = st.w.to_numpy()[: st.n].astype(float)
    return w * st.rho.to_numpy()[: st.n].astype(float) * math.pi / 6.0 * d ** 3


def test_cgp_restitution_follows_the_scaling_models():
    """physics.md 2b: M5's worked example (e_p = 0.95, W = 1000: 1 - e^2 = 10 x 0.0975,
    e = 0.16); M5 for e_p = 0.9 has no answer beyond W of about 146 and is floored, flagged;
    M3 ln e_cgp = W^(1/2) ln e_p; M1, M2, M4 keep e_p; e_cgp set directly wins."""
    e, floored = cgp_restitution("M5", 1000.0, 0.95)
    assert e == pytest.approx(math.sqrt(1 - 10 * (1 - 0.95 ** 2)), rel=1e-12)
    assert e == pytest.approx(0.16, abs=0.005) and not floored
    assert cgp_restitution("M5", 140.0, 0.9, e_floor=0.05)[1] is False
    assert cgp_restitution("M5", 150.0, 0.9, e_floor=0.05) == (0.05, True)
    assert cgp_restitution("M3", 4.0, 0.9)[0] == pytest.approx(0.81, rel=1e-12)
    for m in ("M1", "M2", "M4"):
        assert cgp_restitution(m, 1e6, 0.9) == (0.9, False)
    assert cgp_restitution("M5", 1000.0, 0.9, e_cgp=0.14) == (0.14, False)


def test_validate_warns_where_m5_must_floor_the_cgp_restitution():
    """The industrial regenerator's parcels hold W = 1.9e10 FCC particles of e_p 0.9: M5 has
    no CGP restitution beyond W = (1 - e_p^2)^-3 = 145.8, so the plant checks warn, naming the
    field, the weight and the way out (e_cgp set directly); with e_cgp set, no warning."""
    import reactor_designer as rd
    plant = rd.load_plant("fcc_regenerator_industrial", {"physics.solids_model": "cghs"})
    hits = [w for w in plant.warnings if "physics.cghs.e_floor" in w]
    assert len(hits) == 1 and f"{m5_weight_limit(0.9):.4g}" in hits[0] and "e_cgp" in hits[0], plant.warnings
    assert m5_weight_limit(0.9) == pytest.approx(0.19 ** -3, rel=1e-12)
    plant = rd.load_plant("fcc_regenerator_industrial", {"physics.solids_model": "cghs", "physics.cghs.e_cgp": 0.14})
    assert not [w for w in plant.warnings if "physics.cghs" in w]
    assert rd.build_scene(plant).physics.cghs.e_cgp == 0.14


def test_dropped_sphere_rebounds_to_e_squared_h():
    """As for DEM: a sphere dropped from h = 10 mm onto a wall rises to e^2 h (e = 0.9)
    within 1 %, the apex from the state once it has left the wall, z + v^2 / 2g."""
    e, d, h = 0.9, 1e-3, 10e-3
    st, eng = engine([[2e-3, 2e-3, h + d / 2]], [[0.0, 0.0, 0.0]], d, 1000.0, (4e-3, 4e-3, 20e-3),
                     (True, True, False), (0.0, 0.0, -G), e_wall=e, mu=0.3)
    eng.advance_free(0.98 * math.sqrt(2 * h / G))
    apex = None
    for _ in range(400):
        eng.advance_free(2e-5)
        z = float(st.x.to_numpy()[0, 2]) - d / 2
        vz = float(st.v.to_numpy()[0, 2])
        if vz > 0 and z > 1e-5:
            apex = z + vz * vz / (2 * G)
            break
    assert apex is not None, "no rebound"
    assert apex == pytest.approx(e * e * h, rel=0.01)


def test_head_on_pair_conserves_momentum_and_loses_one_minus_e_squared():
    """As for DEM: two spheres of different size and density meet head on: momentum is the
    same after (to f32 round-off), the separation speed is e times the approach, (1 - e^2)
    of the relative kinetic energy is lost; and the hard-sphere collision is placed at its
    instant within the step: the lighter sphere ends where the exact trajectory puts it."""
    e = 0.8
    d = np.array([1e-3, 1.5e-3])
    rho = np.array([1000.0, 2500.0])
    x = [[8e-3, 10e-3, 10e-3], [11e-3, 10e-3, 10e-3]]
    v = [[0.5, 0.0, 0.0], [-0.3, 0.0, 0.0]]
    st, eng = engine(x, v, d, rho, (20e-3,) * 3, (False,) * 3, e_cgp=e, mu=0.3)
    m = masses(st)
    v0 = st.v.to_numpy()[:2].astype(float)
    p0 = (m[:, None] * v0).sum(0)
    eng.advance_free(10e-3)
    v1 = st.v.to_numpy()[:2].astype(float)
    assert np.abs((m[:, None] * v1).sum(0) - p0).max() <= 1e-6 * np.abs(m[:, None] * v0).max()
    approach = v0[0, 0] - v0[1, 0]
    separation = v1[1, 0] - v1[0, 0]
    assert separation == pytest.approx(e * approach, rel=1e-5)
    meff = m[0] * m[1] / m.sum()
    lost = 0.5 * meff * (approach ** 2 - separation ** 2)
    assert lost / (0.5 * meff * approach ** 2) == pytest.approx(1 - e * e, rel=1e-4)
    t_contact = (3e-3 - 1.25e-3) / approach
    x_exact = 8e-3 + 0.5 * t_contact + v1[0, 0] * (10e-3 - t_contact)
    assert float(st.x.to_numpy()[0, 0]) == pytest.approx(x_exact, abs=1e-3 * 1e-3)
    assert int(eng.collisions[None]) == 1


def test_sliding_sphere_rolls_at_five_sevenths_of_its_speed():
    """A sphere set sliding on a floor without spin (mu = 0.2) slows by Coulomb friction at
    mu g until its contact point sticks: it then rolls at 5/7 of its first speed with
    omega r = v (a solid sphere, I = 2/5 m r^2; any textbook), within 2 %, at about
    t = 2 v0 / (7 mu g)."""
    d, v0, mu = 1e-3, 0.2, 0.2
    st, eng = engine([[5e-3, 2e-3, d / 2]], [[v0, 0.0, 0.0]], d, 2500.0, (40e-3, 4e-3, 4e-3),
                     (True, True, False), (0.0, 0.0, -G), e_wall=0.5, mu=mu)
    t_roll = 2 * v0 / (7 * mu * G)
    eng.advance_free(2.0 * t_roll)
    vx = float(st.v.to_numpy()[0, 0])
    wy = float(eng.wy.to_numpy()[0])
    assert vx == pytest.approx(5.0 / 7.0 * v0, rel=0.02)
    assert wy * d / 2 == pytest.approx(vx, rel=0.02)       # rolling: the contact point at rest


def lattice(counts, spacing, jitter, rng):
    idx = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), -1).reshape(-1, 3)
    return (idx + 0.5) * np.asarray(spacing, float) + rng.uniform(-jitter, jitter, idx.shape) * np.asarray(spacing)


def granular_temperature(st):
    v = st.v.to_numpy()[: st.n].astype(float)
    return float(((v - v.mean(0)) ** 2).sum(1).mean() / 3.0)


def haff_ratios(W, seed, e=0.9, phi=0.1, d=1e-3, n_side=10):
    """T / T_Haff at 12 times up to T0/10 for a homogeneous cooling gas of smooth CGPs of
    W real particles of restitution e (M5), as the DEM issue's test sets it up: periodic box
    of n_side^3 CGPs at solids fraction phi (17 CGP diameters), the lattice relaxed first by
    elastic collisions. t0 is that of the real system: 6 / ((1 - e^2) w0), w0 the Enskog
    collision frequency of the real particles, 4 sqrt(pi) n_real d^2 g0 sqrt(T0) (Haff 1983;
    Carnahan-Starling g0)."""
    rng = np.random.default_rng(seed)
    dc = d * W ** (1 / 3)
    L = (n_side ** 3 * math.pi / 6 * dc ** 3 / phi) ** (1 / 3)
    x = lattice((n_side,) * 3, (L / n_side,) * 3, 0.1, rng)
    v = rng.normal(0.0, 0.1, x.shape)
    v -= v.mean(0)
    box = (L, L, L)
    st, elastic = engine(x, v, d, 1000.0, box, (True,) * 3, w=float(W), e_cgp=1.0, mu=0.0)
    elastic.advance_free(0.03 * W ** (1 / 3))
    eng = CGHSEngine(st, CGHSParams(scaling="M5", e_p=e, mu=0.0), (0.0, 0.0, 0.0), box, (True,) * 3, (0.0,) * 3)
    eng.prepare()
    T0 = granular_temperature(st)
    g0 = (2 - phi) / (2 * (1 - phi) ** 3)
    n_real = n_side ** 3 * W / L ** 3
    t0 = 6.0 / ((1 - e * e) * 4 * math.sqrt(math.pi) * n_real * d * d * g0 * math.sqrt(T0))
    ratios, t = [], 0.0
    for tk in np.linspace(0, (math.sqrt(10.0) - 1.0) * t0, 13)[1:]:
        eng.advance_free(tk - t)
        t = tk
        ratios.append(granular_temperature(st) / (T0 / (1 + t / t0) ** 2))
    return np.array(ratios), granular_temperature(st) / T0


def test_haff_cooling_law():
    """The DEM issue's homogeneous cooling gas (1000 smooth spheres, e = 0.9, solids fraction
    0.1) under CGHS at W = 1 follows Haff's law within 5 % down to T0/10."""
    ratios, last = haff_ratios(1.0, seed=7)
    assert last < 0.2
    assert np.abs(ratios - 1).max() < 0.05, ratios


@pytest.mark.slow
@pytest.mark.parametrize("W", [8, 64])
def test_haff_cooling_law_of_the_real_system_kept_by_m5(W):
    """CGPs of W = 8 (e_cgp 0.79) and 64 (e_cgp 0.49) under M5 cool as the real gas of W times
    as many particles does by Haff's law, within 10 % down to T0/10, on the mean of three
    seeds (one seed of 1000 CGPs spreads by +-5 %: few collisions per CGP)."""
    ratios = np.mean([haff_ratios(float(W), seed=s)[0] for s in (7, 8, 9)], axis=0)
    assert np.abs(ratios - 1).max() < 0.10, ratios


SOFT_START = {"physics.solids_model": "cghs"}


def pseudo2d_weight_per_area():
    d, rho_p, rho_g = 1.2e-3, 1000.0, 1.2
    return 9240 * math.pi / 6 * d ** 3 * rho_p * G * (1 - rho_g / rho_p) / (0.044 * 0.010)


@pytest.mark.usefixtures("fresh_taichi")
def test_pseudo2d_bed_runs_under_cghs_with_only_the_solids_model_changed():
    """The pseudo-2-D bed (9240 real seeds, W = 1) runs 2 ms under CGHS with only
    ``physics.solids_model`` changed: every seed kept, the bed's mass unchanged to f32, the
    start free of overlaps, the collisions found and resolved (each collision step no
    pair left approaching after the rounds, overlaps a few % of d)."""
    import reactor_designer as rd
    from solver.model import Model
    END = 2e-3
    scene = rd.build_scene(rd.load_plant("bubbling_bed_pseudo2d", SOFT_START))
    m = Model(scene)
    m.initialize()
    n0, mass0 = m.parcels.n, m.parcels.mass_kg()
    assert 9100 < n0 < 9400
    e = m.solids.engine
    assert float(e.relax_overlaps(max_sweeps=1)) < 2e-3
    t, dt = 0.0, m.dt_s
    while t < END - 1e-12:
        r = m.step(min(dt, END - t))
        assert m.check_step(r) is None
        t += r.dt_s
        dt = m.stable_dt(r)
    assert m.parcels.n == n0 and m.parcels.mass_kg() == pytest.approx(mass0, rel=1e-6)
    assert e.collisions[None] > 0
    e.cells.build(m.parcels.x, m.parcels.cell, m.parcels.n)
    assert float(e._separation(m.parcels.n)) < 0.05


@pytest.fixture(scope="module")
def fluidized_pseudo2d(tmp_path_factory):
    """The pseudo-2-D bed fluidized at 0.9 m/s under CGHS (W = 1, the plant's restitution
    0.986 and friction 0.1), 4 s averaged from 1 s (the bed slugs: 0.1 s windows spread by
    +-10 %, a 1.2 s window left +-6 %); about 40 minutes on 2 cores. The same run as the
    stored reference ``plants/references/bubbling_bed_pseudo2d.json``."""
    import reactor_designer as rd
    plant = rd.load_plant("bubbling_bed_pseudo2d", SOFT_START | {"numerics.averaging_start": "1 s"})
    return rd.run(plant, tmp_path_factory.mktemp("cghs"), end_time_s=4.0, pictures=False)


@pytest.mark.slow
def test_pseudo2d_bed_pressure_drop_equals_its_weight_under_cghs(fluidized_pseudo2d):
    """Issue 11: ``pressure_drop_Pa`` equals the buoyant weight per area within 3 % (measured
    2026-12-22: 0.977 +- 0.010 of it; the side walls' friction holds 2.5 %)."""
    assert fluidized_pseudo2d["pressure_drop_Pa"] == pytest.approx(pseudo2d_weight_per_area(), rel=0.03)


@pytest.mark.slow
def test_pseudo2d_bed_vertical_forces_balance_under_cghs(fluidized_pseudo2d):
    """What holds the fluidized bed: the gas (pressure drop times area), the walls (bounces
    on the distributor, friction on the side walls of the 10 mm slab, 8 particle diameters)
    and the packing's support (the overlap projection's velocity cut) add up to the buoyant
    weight within 1 %."""
    s = fluidized_pseudo2d
    f = s["solids_vertical_forces_N"]
    area = 0.044 * 0.010
    held = s["pressure_drop_Pa"] * area + f["wall"] + f["stress"]
    assert held == pytest.approx(pseudo2d_weight_per_area() * area, rel=0.01)


@pytest.mark.slow
def test_frictionless_pseudo2d_bed_pressure_drop_equals_its_weight_under_cghs(tmp_path):
    """Without friction (``materials.poppy_seeds.friction`` 0) the side walls hold nothing
    but bounces, and the pseudo-2-D bed's ``pressure_drop_Pa`` (0.2-0.6 s) equals its buoyant
    weight per area within 3 % (about 4 minutes on 2 cores)."""
    import reactor_designer as rd
    plant = rd.load_plant("bubbling_bed_pseudo2d", SOFT_START | {"numerics.averaging_start": "0.2 s",
                                                                 "materials.poppy_seeds.friction": 0.0})
    s = rd.run(plant, tmp_path / "cghs", end_time_s=0.6, pictures=False)
    assert s["pressure_drop_Pa"] == pytest.approx(pseudo2d_weight_per_area(), rel=0.03)

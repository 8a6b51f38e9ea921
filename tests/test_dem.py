"""Soft-sphere DEM (issue 10): the neighbour search, a bounce, a head-on pair, Haff's law,
a poured bed's packing, and the DEM bubbling bed's pressure drop against its weight."""
import math

import numpy as np
import pytest

from solver.parcels.store import ParcelStore
from solver.scene import DEMParams
from solver.solids.dem import DEMEngine

G = 9.80665


def engine(x, v, d, rho, box, periodic, gravity=(0.0, 0.0, 0.0), capacity=None, **params):
    x = np.asarray(x, float)
    st = ParcelStore(capacity or len(x), (1, 1, 1), (0.0, 0.0, 0.0), box)
    st.add(x, np.asarray(v, float), np.broadcast_to(d, (len(x),)), np.broadcast_to(rho, (len(x),)),
           np.ones(len(x)))
    eng = DEMEngine(st, DEMParams(**params), (0.0, 0.0, 0.0), box, periodic, gravity)
    eng.prepare()
    return st, eng


def masses(st):
    d = st.d.to_numpy()[: st.n].astype(float)
    return st.rho.to_numpy()[: st.n].astype(float) * math.pi / 6.0 * d ** 3


def test_cell_list_finds_every_overlapping_pair():
    """Contacts found by the cell list (periodic x and y, walled z, two sizes) are exactly
    the overlapping pairs of a brute-force search over all pairs with periodic images."""
    rng = np.random.default_rng(3)
    box = (6e-3, 5e-3, 8e-3)
    n = 100
    x = rng.uniform(0, 1, (n, 3)) * box
    d = np.where(rng.uniform(size=n) < 0.5, 0.8e-3, 1.2e-3)
    st, eng = engine(x, np.zeros((n, 3)), d, 1000.0, box, (True, True, False), k_n_N_m=100.0, e=0.9, mu=0.0)
    eng.cells.build(st.x, st.cell, st.n)
    eng._contacts_only(st.n, 1e-6, 0)
    found = eng.hist_id.to_numpy()[1]
    pid = st.scalars["dem_id"].to_numpy()[:n].astype(int)
    got = {(pid[i], j) for i in range(n) for j in found[pid[i]] if 0 <= j < (1 << 28)}
    dx = x[None, :, :] - x[:, None, :]
    for a in (0, 1):
        dx[..., a] -= box[a] * np.round(dx[..., a] / box[a])
    dist = np.linalg.norm(dx, axis=2)
    touch = (dist < 0.5 * (d[:, None] + d[None, :])) & ~np.eye(n, dtype=bool)
    want = {(pid[i], pid[j]) for i, j in zip(*np.nonzero(touch))}
    assert len(want) > 50
    assert got == want


@pytest.mark.parametrize("law", ["linear", "hertz"])
def test_dropped_sphere_rebounds_to_e_squared_h(law):
    """A sphere dropped from h = 10 mm onto a wall rises to e^2 h (e = 0.9) within 1 %: the
    apex from the state once it has left the wall, z + v^2 / 2g."""
    e, d, h = 0.9, 1e-3, 10e-3
    box = (4e-3, 4e-3, 20e-3)
    st, eng = engine([[2e-3, 2e-3, h + d / 2]], [[0.0, 0.0, 0.0]], d, 1000.0, box, (True, True, False),
                     (0.0, 0.0, -G), k_n_N_m=500.0, e=e, mu=0.3, contact=law, youngs_modulus_Pa=5e7,
                     poisson_ratio=0.3, reference_speed_m_s=0.5)
    fall = math.sqrt(2 * h / G)
    eng.advance_free(0.98 * fall)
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


@pytest.mark.parametrize("law", ["linear", "hertz"])
@pytest.mark.usefixtures("fresh_taichi")
def test_head_on_pair_conserves_momentum_and_loses_one_minus_e_squared(law):
    """Two spheres of different size and density meet head on: momentum is the same after
    (to f32 round-off of the stored velocities), the relative normal speed is e times the
    approach within 1 %, so (1 - e^2) of the relative kinetic energy is lost."""
    e = 0.8
    d = np.array([1e-3, 1.5e-3])
    rho = np.array([1000.0, 2500.0])
    box = (20e-3, 20e-3, 20e-3)
    x = [[8e-3, 10e-3, 10e-3], [11e-3, 10e-3, 10e-3]]
    v = [[0.5, 0.0, 0.0], [-0.3, 0.0, 0.0]]
    st, eng = engine(x, v, d, rho, box, (False, False, False), k_n_N_m=1000.0, e=e, mu=0.3, contact=law,
                     youngs_modulus_Pa=1e7, poisson_ratio=0.3)
    m = masses(st)
    v0 = st.v.to_numpy()[:2].astype(float)
    p0 = (m[:, None] * v0).sum(0)
    eng.advance_free(10e-3)
    v1 = st.v.to_numpy()[:2].astype(float)
    p1 = (m[:, None] * v1).sum(0)
    assert np.abs(p1 - p0).max() <= 1e-6 * np.abs(m[:, None] * v0).max()
    approach = v0[0, 0] - v0[1, 0]
    separation = v1[1, 0] - v1[0, 0]
    assert separation == pytest.approx(e * approach, rel=0.01)
    meff = m[0] * m[1] / m.sum()
    lost = 0.5 * meff * (approach ** 2 - separation ** 2)
    assert lost / (0.5 * meff * approach ** 2) == pytest.approx(1 - e * e, rel=0.02)


def lattice(counts, spacing, jitter, rng, origin=(0.0, 0.0, 0.0)):
    """Particle centres on a cubic lattice (counts per axis, spacing per axis), jittered."""
    idx = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), -1).reshape(-1, 3)
    sp = np.asarray(spacing, float)
    return np.asarray(origin) + (idx + 0.5) * sp + rng.uniform(-jitter, jitter, idx.shape) * sp


def granular_temperature(st):
    v = st.v.to_numpy()[: st.n].astype(float)
    return float(((v - v.mean(0)) ** 2).sum(1).mean() / 3.0)


@pytest.mark.slow
def test_haff_cooling_law():
    """A homogeneous cooling gas of smooth spheres (periodic box of 1000, e = 0.9, solids
    fraction 0.1, no gas, box of 17 diameters: below the clustering length) follows Haff's
    law T = T0 / (1 + t/t0)^2 within 5 % over the first decade of decay, t0 from kinetic
    theory: each particle collides at the Enskog frequency w = 4 sqrt(pi) n d^2 g0 sqrt(T)
    (Chapman & Cowling), a collision loses (1 - e^2) m T on the Maxwellian average, so
    dT/dt = -(1 - e^2) w T / 3 and t0 = 6 / ((1 - e^2) w0) (Haff 1983; the Sonine correction,
    0.3 % at e = 0.9, left out), g0 = (2 - phi) / (2 (1 - phi)^3) (Carnahan & Starling).
    The gas starts from a lattice whose structure is first relaxed by 30 ms (about five
    collision times) of elastic collisions, and the clock starts there."""
    rng = np.random.default_rng(7)
    e, phi, d, rho = 0.9, 0.1, 1e-3, 1000.0
    n_side = 10
    L = (n_side ** 3 * math.pi / 6 * d ** 3 / phi) ** (1 / 3)
    x = lattice((n_side,) * 3, (L / n_side,) * 3, 0.1, rng)
    v = rng.normal(0.0, 0.1, x.shape)
    v -= v.mean(0)
    m = rho * math.pi / 6 * d ** 3
    # t_c = 0.1 ms, 1/60 of the mean free time: at 0.3 ms (1/20) the soft contacts cooled
    # the gas 3-5 % slower than theory (the ratio reached 1.07 at T0/10; at 0.1 ms 1.025)
    k_n = 0.5 * m * (math.pi ** 2 + math.log(e) ** 2) / 1e-4 ** 2
    st, elastic = engine(x, v, d, rho, (L, L, L), (True, True, True), capacity=n_side ** 3, k_n_N_m=k_n, e=1.0,
                         mu=0.0)
    elastic.advance_free(0.03)
    eng = DEMEngine(st, DEMParams(k_n_N_m=k_n, e=e, mu=0.0), (0.0, 0.0, 0.0), (L, L, L), (True,) * 3, (0.0,) * 3)
    eng.prepare()
    T0 = granular_temperature(st)
    g0 = (2 - phi) / (2 * (1 - phi) ** 3)
    w0 = 4 * math.sqrt(math.pi) * (n_side ** 3 / L ** 3) * d * d * g0 * math.sqrt(T0)
    t0 = 6.0 / ((1 - e * e) * w0)
    t_end = (math.sqrt(10.0) - 1.0) * t0        # T falls to T0/10
    times = np.linspace(0, t_end, 13)[1:]
    ratio = []
    t = 0.0
    for tk in times:
        eng.advance_free(tk - t)
        t = tk
        ratio.append(granular_temperature(st) / (T0 / (1 + t / t0) ** 2))
    ratio = np.array(ratio)
    assert granular_temperature(st) < 0.2 * T0
    assert np.abs(ratio - 1).max() < 0.05, ratio


def slab_fraction(x, d, z0, z1, area):
    """Solids volume fraction of the slab z0 < z < z1 (spheres cut exactly by its planes)."""
    r = 0.5 * d

    def below(z):       # volume of each sphere below the plane z
        h = np.clip(z - (x[:, 2] - r), 0.0, 2 * r)
        return math.pi * h * h * (3 * r - h) / 3.0
    return float((below(z1) - below(z0)).sum() / (area * (z1 - z0)))


@pytest.mark.slow
def test_poured_bed_reaches_random_packing():
    """1500 spheres poured into a periodic 8 x 8 diameter column (mu = 0.1) settle to a solids
    fraction between 0.58 and 0.64 (random packing) in the bed's core, 3 diameters away
    from the floor and the top."""
    rng = np.random.default_rng(11)
    d, rho, e = 1e-3, 1000.0, 0.3
    side = 8e-3
    x = lattice((6, 6, 42), (side / 6, side / 6, 1.3e-3), 0.1, rng)
    m = rho * math.pi / 6 * d ** 3
    # soft (t_c = 0.4 ms, 20 steps per collision): the bed's own weight compresses its
    # bottom contacts by under 1 % of d
    k_n = 0.5 * m * (math.pi ** 2 + math.log(e) ** 2) / 4e-4 ** 2
    st, eng = engine(x, rng.normal(0, 0.01, x.shape), d, rho, (side, side, 60e-3), (True, True, False),
                     (0.0, 0.0, -G), k_n_N_m=k_n, e=e, mu=0.1, steps_per_collision=20)
    for _ in range(20):
        eng.advance_free(0.025)
        if float(eng.max_speed[None]) < 1e-3 and _ > 6:
            break
    assert float(eng.max_speed[None]) < 5e-3, "the bed did not settle"
    xs = st.x.to_numpy()[: st.n].astype(float)
    top = np.sort(xs[:, 2])[-36:].mean()
    phi = slab_fraction(xs, d, 3 * d, top - 3 * d, side * side)
    assert 0.58 <= phi <= 0.64, phi


SOFT = {"physics.dem.contact": "linear", "physics.dem.k_n": "300 N/m"}   # the usual soft-sphere economy


def pseudo2d_weight_per_area():
    d, rho_p, rho_g = 1.2e-3, 1000.0, 1.2
    return 9240 * math.pi / 6 * d ** 3 * rho_p * G * (1 - rho_g / rho_p) / (0.044 * 0.010)


@pytest.mark.usefixtures("fresh_taichi")
def test_pseudo2d_bed_runs_under_dem_and_mppic_with_only_the_solids_model_changed(tmp_path):
    """The pseudo-2-D bed (9240 real seeds) runs 2 ms under DEM and under MP-PIC with only
    ``physics.solids_model`` changed: every seed kept, the bed's solids mass unchanged, the
    DEM start free of overlaps, sub-cycled at the collision step."""
    import reactor_designer as rd
    from solver.model import Model
    END = 2e-3
    for model in ("dem", "mppic"):
        scene = rd.build_scene(rd.load_plant("bubbling_bed_pseudo2d", SOFT | {"physics.solids_model": model}))
        m = Model(scene)
        m.initialize()
        n0, mass0 = m.parcels.n, m.parcels.mass_kg()
        assert 9100 < n0 < 9400
        t = 0.0
        dt = m.dt_s
        while t < END - 1e-12:
            r = m.step(min(dt, END - t))
            assert m.check_step(r) is None
            t += r.dt_s
            dt = m.stable_dt(r)
        assert m.parcels.n == n0 and m.parcels.mass_kg() == pytest.approx(mass0, rel=1e-6)
        if model == "dem":
            e = m.solids.engine
            assert m.solids.collision_steps >= END / e.dt_collision
            e.cells.build(m.parcels.x, m.parcels.cell, m.parcels.n)
            assert float(e._separation(m.parcels.n)) < 0.05       # overlaps stay a few % of d


@pytest.mark.slow
def test_pseudo2d_bed_pressure_drop_equals_its_weight_under_dem(tmp_path):
    """Fluidized at 0.9 m/s under soft-sphere DEM (k_n 100 N/m, 20 steps per collision),
    the pseudo-2-D bed's time-averaged ``pressure_drop_Pa`` (0.3-0.6 s) equals its buoyant
    weight per area within 3 % (about 10 minutes on 2 cores)."""
    import reactor_designer as rd
    plant = rd.load_plant("bubbling_bed_pseudo2d", SOFT | {"physics.dem.k_n": "100 N/m",
                                                           "physics.dem.steps_per_collision": 20,
                                                           "numerics.averaging_start": "0.3 s"})
    s = rd.run(plant, tmp_path / "dem", end_time_s=0.6, pictures=False)
    assert s["pressure_drop_Pa"] == pytest.approx(pseudo2d_weight_per_area(), rel=0.03)

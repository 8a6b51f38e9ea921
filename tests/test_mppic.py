"""Parcels and MP-PIC through the solver's own step: settling, packed and bubbling beds."""

import fluids.drag
import fluids.packed_bed
import numpy as np
import pytest
import scipy.optimize

from scenes import box_scene, run
from solver import drag
from solver.model import Model
from solver.scene import DragSpec, GasProperties, InitialBed, MPPICParams, Numerics, Physics, SolidsMaterial

G = 9.80665
AIR = GasProperties(temperature_K=293.15, viscosity_Pa_s=1.8e-5)


def test_single_parcel_terminal_velocity():
    d, rho_p = 200e-6, 2500.0
    sc = box_scene((0.02, 0.02, 2.0), (2, 2, 10), gas=AIR, physics=Physics(drag=DragSpec("schiller_naumann")),
                   materials=(SolidsMaterial("glass", rho_p, (d,)),),
                   numerics=Numerics(dt_initial_s=1e-4, dt_max_s=2e-3))
    m = Model(sc)
    m.initialize()
    m.parcels.add(np.array([[0.01, 0.01, 1.95]]), np.zeros((1, 3)), [d], [rho_p], [1.0])
    run(m, 1.0)                                      # about 7 relaxation times v_t / g
    v = -float(m.parcels.v.to_numpy()[0, 2])
    rho_g = float(m.gas.rho.to_numpy().mean())
    mu = AIR.viscosity_Pa_s
    eps_s = 1e-7

    def balance(u):   # drag of the same law = buoyant weight
        return drag.evaluate("schiller_naumann", 1 - eps_s, u, d, rho_g, mu) / eps_s * u - (rho_p - rho_g) * G
    v_root = scipy.optimize.brentq(balance, 1e-3, 20.0)
    assert v == pytest.approx(v_root, rel=0.01)
    assert v == pytest.approx(fluids.drag.v_terminal(d, rho_p, rho_g, mu), rel=0.05)


@pytest.mark.parametrize("law", ["wen_yu", "bvk"])
def test_hindered_settling(law):
    """A uniform suspension in a closed periodic column settles at the slip of the force balance."""
    d, rho_p, eps_s0 = 100e-6, 2500.0, 0.1
    lz = 0.3
    sc = box_scene((0.02, 0.02, lz), (2, 2, 60), periodic=(True, True, False), gas=AIR,
                   physics=Physics(drag=DragSpec(law)),
                   materials=(SolidsMaterial("glass", rho_p, (d,)),),
                   initial_beds=(InitialBed("glass", 0.0, lz, eps_s0),),
                   numerics=Numerics(n_parcels=4800, dt_initial_s=1e-4, dt_max_s=1e-3))
    m = Model(sc)
    run(m, 0.1)
    samples = []

    def sample(mm, r):
        # the suspension rides on the compressible gas in a closed column and rocks slightly
        # (a gas-spring mode): average slip and solids fraction over many steps
        x = mm.parcels.x.to_numpy()[: mm.parcels.n]
        v = mm.parcels.v.to_numpy()[: mm.parcels.n]
        mid = (x[:, 2] > 0.12) & (x[:, 2] < 0.18)
        ug = mm.gas.u[2].to_numpy()[:, :, 24:37].mean()          # faces inside the middle region
        samples.append((ug - v[mid, 2].mean(), mm.solids_fraction()[:, :, 24:36].mean()))
    run(m, 0.25, on_step=sample)
    slip, eps_s = np.mean(samples, axis=0)
    eps_g = 1 - eps_s
    rho_g = float(m.gas.rho.to_numpy().mean())

    def balance(s):
        return drag.evaluate(law, eps_g, s, d, rho_g, AIR.viscosity_Pa_s, rho_p=rho_p) * s - eps_s * eps_g * (rho_p - rho_g) * G
    expected = scipy.optimize.brentq(balance, 1e-4, 10.0)
    assert slip == pytest.approx(expected, rel=0.02)
    assert abs(eps_s - eps_s0) < 0.01                # still the uniform suspension there


def packed_bed(dt_max_s=1e-3, keep_forces=True, d=500e-6, U=0.08, n_parcels=4000):
    """Gas below u_mf through a packed bed, settled for 0.7 s and watched for 0.2 s: returns
    the mean pressure drop, Ergun's at the bed's own voidage and the parcels' mean speed.
    By default 0.5 mm glass at 0.08 m/s (u_mf about 0.25 m/s)."""
    rho_p = 2500.0
    lx, ly, lz, H0 = 0.02, 0.02, 0.2, 0.1
    rho_in = 101325.0 / (AIR.specific_gas_constant * 293.15)
    sc = box_scene((lx, ly, lz), (2, 2, 40), periodic=(True, True, False), gas=AIR,
                   inlet_kg_s=rho_in * U * lx * ly, outlet_Pa=101325.0,
                   physics=Physics(drag=DragSpec("gidaspow"), mppic=MPPICParams(P_s_Pa=1.0, b_exponent=3.0, eps_cp=0.6)),
                   materials=(SolidsMaterial("glass", rho_p, (d,)),),
                   initial_beds=(InitialBed("glass", 0.0, H0, 0.58),),
                   # no re-sorting, so that parcel i stays parcel i for the drift measurement
                   numerics=Numerics(n_parcels=n_parcels, dt_initial_s=1e-4, dt_max_s=dt_max_s, sort_interval_steps=10**9))
    m = Model(sc)
    run(m, 0.7)                                     # the bed settles from 0.58 to close pack
    x0 = m.parcels.x.to_numpy()[: m.parcels.n].copy()
    dps = []
    m.solids.take_impulses()                        # from here on: the walls' and the stress's share
    run(m, 0.9, on_step=lambda mm, r: dps.append(mm.pressure_drop_Pa()))
    wall, stress = m.solids.take_impulses()
    if keep_forces:        # for the force test below (the 1 ms bed)
        _packed["held_N"] = (float(np.mean(dps)) * lx * ly, wall[2] / 0.2, stress[2] / 0.2,
                             m.solids_inventory_kg() * G * (1 - rho_in / rho_p))
    # parcels stay put: mean speed from their displacement over the last 0.2 s
    dx = m.parcels.x.to_numpy()[: m.parcels.n] - x0
    dx[:, :2] -= np.round(dx[:, :2] / lx) * lx        # periodic sides: nearest image
    drift = np.linalg.norm(dx, axis=1).mean() / 0.2
    z, es = m.axial_solids_fraction()
    height = m.bed_height_m((z, es))
    inner = (z > 0.01) & (z < height - 0.01)
    voidage = 1 - float(es[inner].mean())
    rho_g = float(m.gas.rho.to_numpy().mean())
    mass_flux = rho_in * U
    expected = fluids.packed_bed.Ergun(dp=d, voidage=voidage, vs=mass_flux / rho_g, rho=rho_g, mu=AIR.viscosity_Pa_s,
                                       L=m.solids_inventory_kg() / (rho_p * (1 - voidage) * lx * ly))
    print('packed bed', np.mean(dps), expected, voidage, drift)
    return float(np.mean(dps)), float(expected), float(drift)


_packed = {}


def _packed_bed_once():
    if not _packed:
        _packed["r"] = packed_bed()
    return _packed["r"]


def test_packed_bed_ergun():
    """Gas below u_mf through a packed bed: Ergun's pressure drop at the bed's own voidage."""
    dp, expected, _ = _packed_bed_once()
    assert dp == pytest.approx(expected, rel=0.05)


@pytest.mark.slow        # 28 s; test_packed_bed_ergun keeps the packed bed in CI (the suite's 15 minutes)
def test_packed_bed_pressure_drop_does_not_depend_on_the_time_step():
    """The same packed bed at dt_max 2 ms and 1 ms (the bed of the tests above): the pressure
    drop over Ergun's (each at its own voidage) agrees within 3 %. The implicit drag predicts
    a held parcel to stay: with the gravity that its stops cancel in the prediction, the slip
    would be overstated by dt g (1 - dp/weight) against the gas's U/eps, twice as much at 2 ms
    (measured before the fix: 1.107 of Ergun at 2 ms, 0.992 at 1 ms, 11.6 % apart; after it
    0.962 and 0.957; with the face fractions from the cells 0.974 and 0.954; since a held
    parcel keeps no more velocity than it realised and is predicted at the full drag of a
    parcel at rest, 0.963 and 0.954). What stays is mostly the voidage each bed settles to
    (Ergun moves 10 % per 0.01 of it)."""
    fine, e_fine, _ = _packed_bed_once()
    coarse, e_coarse, _ = packed_bed(2e-3, keep_forces=False)
    assert coarse / e_coarse == pytest.approx(fine / e_fine, rel=0.03)


_fine = {}


def _fine_powder_beds():
    """A packed bed of 100 um glass (u_mf about 10 mm/s) at 4 mm/s and dt_max 4 ms, where the
    drag rate D is about 155 1/s and dt D about 0.6, with 3000, 4000 and 5000 parcels: each
    bed's pressure drop over Ergun's at its own voidage (the beds settle differently: one bed
    alone scatters by several per cent)."""
    if "ratios" not in _fine:
        _fine["ratios"] = []
        for n in (3000, 4000, 5000):
            dp, expected, _ = packed_bed(4e-3, keep_forces=False, d=100e-6, U=0.004, n_parcels=n)
            _fine["ratios"].append(dp / expected)
    return _fine["ratios"]


@pytest.mark.slow
def test_fine_powder_packed_bed_within_10_percent_of_ergun_at_a_long_time_step():
    """The fine-powder beds above (dt D about 0.6): the mean pressure drop over Ergun's within
    10 %. Measured 2026-12-22: 1.335 (1.277, 1.322, 1.405) when a held parcel kept the
    approach velocity the packing correction never let it move at and the semi-implicit
    1/(1 + dt D) of a free parcel; 1.065 (1.072, 1.047, 1.077) since a parcel keeps no more
    velocity than it realised in the step, the stops may cancel the drag's acceleration in
    the prediction, and a stop's handed-out reaction stays out of it (README, fluidization
    curve)."""
    ratios = _fine_powder_beds()
    assert float(np.mean(ratios)) == pytest.approx(1.0, abs=0.10)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="open: the fine powder's layer at the distributor (README, fluidization "
                   "curve: 1.065 x Ergun measured 2026-12-22)")
def test_fine_powder_packed_bed_ergun_at_a_long_time_step():
    """The same beds' mean within 5 % of Ergun. Measured 2026-12-22: 1.065. The middle of
    each bed is within a few per cent of the drag a parcel at rest should feel; its layer at
    the distributor is not (1.3 to 1.5 there): the correction's relief moves its parcels
    toward the bottom wall, where the wall-folded deposit reads room (0.584 against 0.60
    inside), and the close-pack projection moves them back, so they keep a share of each
    step's approach. Where that is fixed, this test passes and the xfail goes."""
    ratios = _fine_powder_beds()
    assert float(np.mean(ratios)) == pytest.approx(1.0, abs=0.05)


def test_packed_bed_weight_is_held_by_gas_walls_and_stress():
    """Newton's second law for the solids at rest: over 0.2 s the bed's buoyant weight equals
    what the gas carries (pressure drop times area: Ergun's, less than the weight) plus what
    the distributor (bounces, and the packing stops' reactions handed down the column to it)
    and the packing correction give the parcels, within 2 %."""
    _packed_bed_once()
    gas, wall, stress, weight = _packed["held_N"]
    assert gas < 0.9 * weight and wall + stress > 0.1 * weight      # not a fluidized bed
    assert gas + wall + stress == pytest.approx(weight, rel=0.02)


def test_packed_bed_parcels_stay_put():
    """The same bed's parcels at rest: mean speed (from displacement over 0.2 s) below 1 mm/s."""
    _, _, drift = _packed_bed_once()
    assert drift < 1e-3


def bubbling_scene(n_parcels=3000, closed=False):
    d, rho_p = 400e-6, 2500.0
    lx = ly = 0.05
    rho_in = 101325.0 / (AIR.specific_gas_constant * 293.15)
    U = 0.45                                         # about 3 u_mf
    return box_scene((lx, ly, 0.3), (5, 5, 30), gas=AIR, inlet_kg_s=rho_in * U * lx * ly, outlet_Pa=101325.0,
                     physics=Physics(drag=DragSpec("gidaspow"), mppic=MPPICParams(P_s_Pa=5.0, b_exponent=3.0, eps_cp=0.6)),
                     materials=(SolidsMaterial("glass", rho_p, (d,)),),
                     initial_beds=(InitialBed("glass", 0.0, 0.08, 0.55),),
                     numerics=Numerics(n_parcels=n_parcels, dt_initial_s=1e-4, dt_max_s=1e-3, pressure_tolerance=1e-9))


def test_bubbling_bed_holds_its_weight():
    """The gas carries the bubbling bed: time-averaged pressure drop equal to the bed's weight
    per area within 3 %, the bed expands, nothing is thrown out of the vessel, parcels and
    mass are kept and the gas ledger closes every step; and the bed stays below close pack:
    after the first 0.2 s the 99.9th percentile of cell solids fraction (of the parcels at the
    end of each step) stays below close pack + 0.02 at every step."""
    sc = bubbling_scene()
    m = Model(sc)
    m.initialize()
    n0, mass0 = m.parcels.n, m.parcels.mass_kg()
    weight = mass0 * G * (1 - 1.2 / 2500.0) / (0.05 * 0.05)
    h0 = m.bed_height_m()
    dps, heights, worst, packed = [], [], [0.0], []

    def watch(mm, r):
        worst[0] = max(worst[0], abs(r.gas_imbalance_kg) / r.gas_inflow_kg)
        if mm.time_s > 0.2:
            packed.append(mm.max_cell_solids_fraction(0.999))
        if mm.time_s > 0.4:
            dps.append(mm.pressure_drop_Pa())
            heights.append(mm.bed_height_m())
    # 1.6 s of bubbling: the mean of a shorter window scatters by about 1.5 % between runs
    run(m, 2.0, on_step=watch)
    assert np.all(np.isfinite(dps))
    assert np.mean(dps) == pytest.approx(weight, rel=0.03)
    assert np.mean(heights) > 1.05 * h0                       # the bed expands
    assert m.parcels_out == 0 and m.parcels.n == n0            # 400 um glass at U/u_t = 0.15 stays in
    assert m.parcels.mass_kg() == mass0
    assert worst[0] < 1e-8                                     # per-step gas ledger at tolerance 1e-9
    assert max(packed) < sc.physics.mppic.eps_cp + 0.02        # below close pack at every step


def test_closed_vessel_conserves_parcels_and_mass():
    """A bed collapsing in a box with no gas inlet: parcel count and mass exactly kept."""
    d, rho_p = 300e-6, 2500.0
    sc = box_scene((0.04, 0.04, 0.12), (4, 4, 12), gas=AIR,
                   materials=(SolidsMaterial("glass", rho_p, (d, 2 * d), (0.5, 0.5)),),
                   initial_beds=(InitialBed("glass", 0.04, 0.1, 0.3),),
                   numerics=Numerics(n_parcels=1500, dt_initial_s=1e-4, dt_max_s=1e-3))
    m = Model(sc)
    m.initialize()
    n0, mass0 = m.parcels.n, m.parcels.mass_kg()
    gas0 = m.gas.gas_mass()
    run(m, 0.3)
    assert m.parcels.n == n0 and m.parcels_out == 0
    assert m.parcels.mass_kg() == mass0
    assert m.gas.gas_mass() == pytest.approx(gas0, rel=1e-7)


def test_parcels_leaving_through_the_outlet_are_all_counted():
    """Fine powder blown out of a box: every parcel is either still in or counted as out, and
    the solids mass closes to round-off (inventory + counted outflow = initial)."""
    d, rho_p = 60e-6, 1500.0                         # u_t about 0.16 m/s, gas at 1 m/s
    rho_in = 101325.0 / (AIR.specific_gas_constant * 293.15)
    U = 1.0
    sc = box_scene((0.03, 0.03, 0.06), (3, 3, 6), gas=AIR, inlet_kg_s=rho_in * U * 0.03 * 0.03, outlet_Pa=101325.0,
                   materials=(SolidsMaterial("powder", rho_p, (d,)),),
                   initial_beds=(InitialBed("powder", 0.0, 0.03, 0.02),),
                   numerics=Numerics(n_parcels=1200, dt_initial_s=1e-4, dt_max_s=1e-3, sort_interval_steps=5))
    m = Model(sc)
    m.initialize()
    n0, mass0 = m.parcels.n, m.parcels.mass_kg()
    run(m, 0.12)
    assert m.parcels_out > 0.2 * n0                  # a real outflow: the removals were exercised
    assert m.parcels.n + m.parcels_out == n0
    assert m.parcels.mass_kg() + m.solids_out_kg == pytest.approx(mass0, rel=1e-9)


def _periodic_glass_box(side_m, cells, fraction, n_parcels, mppic):
    """An initialised model of a fully periodic cube (``cells`` per side, no gravity) filled
    with 400 um glass at solids fraction ``fraction``."""
    sc = box_scene((side_m, side_m, side_m), (cells, cells, cells), periodic=(True, True, True),
                   physics=Physics(gravity=(0.0, 0.0, 0.0), mppic=mppic),
                   materials=(SolidsMaterial("glass", 2500.0, (400e-6,)),),
                   initial_beds=(InitialBed("glass", 0.0, side_m, fraction),),
                   numerics=Numerics(n_parcels=n_parcels))
    m = Model(sc)
    m.initialize()
    return m


def test_packing_correction_conserves_solids_momentum():
    """Contacts are internal forces: in a fully periodic box (no walls) the packing
    correction of a dense cluster running into resting solids changes velocities a lot but
    leaves the solids' total momentum as it was, to round-off."""
    m = _periodic_glass_box(0.08, 8, 0.3, 6000, MPPICParams(eps_cp=0.6))
    pc = m.parcels
    n = pc.n
    x, v = pc.x.to_numpy(), pc.v.to_numpy()
    rng = np.random.default_rng(1)
    k = n // 3                                       # a cluster at about 0.75 solids fraction
    x[:k] = 0.04 + (rng.random((k, 3)) - 0.5) * 0.018
    v[:] = 0.0
    v[:k, 0] = 0.5
    v[:k] += rng.normal(0.0, 0.1, (k, 3))
    pc.x.from_numpy(x)
    pc.v.from_numpy(v)
    pc.update_cells()
    mass = pc.w.to_numpy()[:n] * pc.rho.to_numpy()[:n] * np.pi / 6 * pc.d.to_numpy()[:n].astype(float) ** 3
    v0 = pc.v.to_numpy()[:n].astype(float)
    m.solids.correct(1e-3)
    v1 = pc.v.to_numpy()[:n].astype(float)
    moved = (mass[:, None] * np.abs(v1 - v0)).sum(0)
    change = (mass[:, None] * (v1 - v0)).sum(0)
    assert moved[0] > 0.05 * (mass * v0[:, 0]).sum()             # the correction acted
    assert np.all(np.abs(change) < 1e-6 * moved.max())             # f32 velocities: round-off


def test_free_parcels_keep_the_velocity_they_moved_with_through_the_correction():
    """The end of the correction cuts a parcel's velocity to what it realised in the step
    (``_keep_realised_velocity``, from where the parcel store kept its start: in fixed
    point, 2^-29 of a cell): a dilute cloud that nothing stops, in a fully periodic box,
    leaves the correction with exactly the velocities the push gave it, from 1e-7 to
    0.1 m/s either way on each axis (a start kept to 2e-11 m, taken at its word, cut every
    parcel slower than 2e-4 m/s)."""
    m = _periodic_glass_box(0.08, 8, 0.002, 3000, MPPICParams(P_s_Pa=1e-30, damping=False, isotropy=False))
    pc = m.parcels
    n = pc.n
    rng = np.random.default_rng(5)
    v = (10.0 ** rng.uniform(-7, -1, (n, 3)) * rng.choice([-1.0, 1.0], (n, 3))).astype(np.float32)
    full = pc.v.to_numpy()
    full[:n] = v
    pc.v.from_numpy(full)
    dt = 1e-3
    m.solids.push(dt)
    v_push = pc.v.to_numpy()[:n].copy()
    x_push = pc.x.to_numpy()[:n].copy()
    assert np.abs(v_push).min() > 0.0
    m.solids.correct(dt)
    np.testing.assert_array_equal(pc.x.to_numpy()[:n], x_push)       # nothing moved them
    np.testing.assert_array_equal(pc.v.to_numpy()[:n], v_push)


def _trilinear_periodic_fraction(x, vol, h, shape):
    """Solids fraction at the cell centres of a fully periodic grid, each parcel's volume
    spread trilinearly over the eight centres around it (numpy, independent of the solver)."""
    es = np.zeros(shape)
    s = x / h - 0.5
    i0 = np.floor(s).astype(int)
    fr = s - i0
    for c in range(8):
        up = [(c >> b) & 1 for b in range(3)]
        w = np.prod([fr[:, b] if up[b] else 1.0 - fr[:, b] for b in range(3)], axis=0)
        idx = tuple((i0[:, b] + up[b]) % shape[b] for b in range(3))
        np.add.at(es, idx, vol * w)
    return es / np.prod(h)


def test_collision_damping_relaxes_fluctuations_at_the_orourke_snider_rate():
    """O'Rourke & Snider (2010) eq. 48 and the return to isotropy, each parcel against the
    formulas evaluated here in numpy from the parcels alone: with no drag, gravity or
    pressure gradient, one push scales each parcel's velocity fluctuation about its cell's
    mean by 1 / (1 + dt/2 rate_a) times the isotropy's scale, rate_a = 16/sqrt(3 pi)
    eta (1 - eta) eps_s sigma_a / r_32 g_0; each cell's solids momentum is unchanged."""
    eps_cp, e = 0.6, 0.85
    shape, h = (6, 6, 6), 0.01
    m = _periodic_glass_box(0.06, shape[0], 0.35, 4000, MPPICParams(eps_cp=eps_cp, e_correction=e))
    pc = m.parcels
    n = pc.n
    rng = np.random.default_rng(3)
    v = rng.normal(0.0, 1.0, (n, 3)) * np.array([0.3, 0.1, 0.03]) + np.array([0.05, 0.0, -0.02])
    pc.v.from_numpy(np.vstack([v, np.zeros((pc.capacity - n, 3))]).astype(np.float32))
    pc.drag_rate.fill(0.0)                  # no drag impulse in this push
    pc.acc.fill(0.0)
    m.interphase.deposit(0.0)
    dt = 4e-3
    x = pc.x.to_numpy()[:n].astype(float)
    v0 = pc.v.to_numpy()[:n].astype(float)
    d = pc.d.to_numpy()[:n].astype(float)
    w = pc.w.to_numpy()[:n].astype(float)
    vol = w * np.pi / 6 * d ** 3
    cell = np.floor(x / h).astype(int) % np.array(shape)
    key = np.ravel_multi_index(cell.T, shape)
    m.solids.push(dt)
    v1 = pc.v.to_numpy()[:n].astype(float)

    ncell = int(np.prod(shape))
    sv = np.bincount(key, vol, ncell)
    us = np.stack([np.bincount(key, vol * v0[:, a], ncell) for a in range(3)], 1) / sv[:, None]
    var = np.maximum(np.stack([np.bincount(key, vol * v0[:, a] ** 2, ncell) for a in range(3)], 1)
                     / sv[:, None] - us ** 2, 0.0)
    r32 = 0.5 * np.bincount(key, w * d ** 3, ncell) / np.bincount(key, w * d ** 2, ncell)
    es = _trilinear_periodic_fraction(x, vol, np.array([h, h, h]), shape).ravel()
    g0 = np.maximum(eps_cp / np.maximum(eps_cp - es, 1e-4 * eps_cp), 1.0)
    eta = (1 + e) / 2
    k = 16 / np.sqrt(3 * np.pi) * eta * (1 - eta) * es / r32 * g0
    factor = 1.0 / (1.0 + 0.5 * dt * k[:, None] * np.sqrt(var))
    vbar = var.mean(1)
    blend = np.minimum(dt * k * np.sqrt(vbar), 1.0)
    factor *= np.clip(np.sqrt(((1 - blend[:, None]) * var + blend[:, None] * vbar[:, None]) / var), 0.8, 1.25)
    expected = us[key] + (v0 - us[key]) * factor[key]
    fluct = v0 - us[key]
    assert np.all(np.bincount(key, minlength=ncell) > 1)
    assert np.median(1 - factor[:, 0]) > 0.05                      # the damping acted
    assert np.abs(v1 - expected).max() < 1e-5 * np.abs(fluct).max()
    p0 = np.stack([np.bincount(key, vol * v0[:, a], ncell) for a in range(3)], 1)
    p1 = np.stack([np.bincount(key, vol * v1[:, a], ncell) for a in range(3)], 1)
    assert np.abs(p1 - p0).max() < 1e-5 * np.abs(p0).max()

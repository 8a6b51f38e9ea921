"""Gas-parcel coupling: what the gas is given is what the parcels receive.

The drag the push gives a parcel, ``m D/(1 + dt D) (u_g(x_p) - v - dt a)``, reads the face gas
velocity as the trilinear interpolation, from the cell centres, of each cell's mean of its
two faces; the gas's face sums must be the transpose of that interpolation, or the bed's
weight and the pressure drop part ways. Checked here against an independent NumPy
interpolation, in a fully periodic box (no walls, so nothing is folded).
"""
import math

import numpy as np
import pytest

from scenes import box_scene
from solver.model import Model
from solver.scene import InitialBed, Numerics, SolidsMaterial


def _face_interp(u, x, h, a):
    """A periodic face field of axis a (shape n + e_a, face n = face 0) at points x: each
    cell's mean of its two faces, interpolated trilinearly from the cell centres."""
    n = np.array(u.shape) - np.eye(3, dtype=int)[a]
    lo = u[tuple(slice(0, n[b]) for b in range(3))]
    cell = 0.5 * (lo + np.roll(lo, -1, axis=a))
    val = np.zeros(len(x))
    s = x / h - 0.5
    i0 = np.floor(s).astype(int)
    fr = s - i0
    for c in range(8):
        idx, w = [], np.ones(len(x))
        for b in range(3):
            up = (c >> b) & 1
            idx.append((i0[:, b] + up) % n[b])
            w *= fr[:, b] if up else 1.0 - fr[:, b]
        val += w * cell[tuple(idx)]
    return val


SIZE, SHAPE = (0.04, 0.04, 0.06), (4, 4, 6)


def _periodic_bed():
    """400 parcels of 300 um glass at solids fraction 0.3 filling a fully periodic box."""
    sc = box_scene(SIZE, SHAPE, periodic=(True, True, True),
                   materials=(SolidsMaterial("glass", 2500.0, (300e-6,)),),
                   initial_beds=(InitialBed("glass", 0.0, 0.06, 0.3),),
                   numerics=Numerics(n_parcels=400, dt_initial_s=1e-3))
    m = Model(sc)
    m.initialize()
    return m


def test_gas_pays_the_drag_the_parcels_feel():
    m = _periodic_bed()
    sc, shape = m.scene, SHAPE
    rng = np.random.default_rng(7)
    pc, g, n = m.parcels, m.gas, m.parcels.n
    v = rng.normal(0.0, 0.3, (n, 3)).astype(np.float32)
    D = rng.uniform(5.0, 500.0, n).astype(np.float32)
    acc = rng.normal(0.0, 5.0, (n, 3)).astype(np.float32)
    for fld, arr in ((pc.v, v), (pc.drag_rate, D), (pc.acc, acc)):
        full = fld.to_numpy()
        full[:n] = arr
        fld.from_numpy(full)
    u = []
    for a in range(3):                                  # a rough gas velocity field, periodic
        ua = rng.normal(0.5, 0.4, g.u[a].shape)
        ua[tuple(slice(-1, None) if b == a else slice(None) for b in range(3))] = \
            ua[tuple(slice(0, 1) if b == a else slice(None) for b in range(3))]
        g.u[a].from_numpy(ua)
        u.append(ua)
    dt = 2e-3
    m.interphase.deposit(dt)

    x = pc.x.to_numpy()[:n]
    d = pc.d.to_numpy()[:n].astype(float)
    vol = pc.w.to_numpy()[:n] * math.pi / 6.0 * d ** 3
    mass = vol * pc.rho.to_numpy()[:n]
    h = np.array(sc.grid.cell_size)
    V = float(np.prod(h))
    Dp = D / (1.0 + dt * D)
    for a in range(3):
        ug = _face_interp(u[a], x, h, a)
        parcels = float(np.sum(mass * Dp * (ug - v[:, a] - dt * acc[:, a])))
        K = g.k_drag[a].to_numpy()
        KUs = g.k_drag_us[a].to_numpy()
        inner = tuple(slice(0, shape[b]) for b in range(3))          # face n is face 0
        gas = float(np.sum((K * u[a] - KUs)[inner])) * V
        assert gas == pytest.approx(parcels, rel=1e-5)
        # and the solids volume on the faces is the parcels' volume
        solids_on_faces = float(np.sum(1.0 - g.eps_face[a].to_numpy()[inner])) * V
        assert solids_on_faces == pytest.approx(vol.sum(), rel=1e-6)


def test_granular_temperature_from_the_deposit_matches_the_parcels():
    """The results' granular temperature reads the deposit's per-cell sums (solids volume,
    its velocity moments). Parcels in a periodic box with velocities drawn per component at
    0.3 m/s: each cell's value equals a third of the volume-weighted variance of its own
    parcels' velocities (cell by floor(x / h), numpy.average), and the cells' mean is the
    draw's 0.09 m^2/s^2 times the small-sample factor (1 - 1/n) of a cell of n equal parcels,
    within 15 %."""
    from reactor_designer.results import cell_granular_temperature
    m = _periodic_bed()
    sc, shape = m.scene, SHAPE
    rng = np.random.default_rng(11)
    pc, n = m.parcels, m.parcels.n
    v = rng.normal(0.0, 0.3, (n, 3)).astype(np.float32)
    full = pc.v.to_numpy()
    full[:n] = v
    pc.v.from_numpy(full)
    m.interphase.deposit(1e-3)
    ip = m.interphase
    theta = cell_granular_temperature(ip.s_vol.to_numpy(), ip.s_vol_v.to_numpy(), ip.s_vol_v2.to_numpy())
    x = pc.x.to_numpy()[:n]
    d = pc.d.to_numpy()[:n].astype(float)
    vol = pc.w.to_numpy()[:n] * math.pi / 6.0 * d ** 3
    cell = np.floor(x / np.array(sc.grid.cell_size)).astype(int) % np.array(shape)
    v64 = v.astype(float)
    checked, expected, got = 0, [], []
    for idx in {tuple(c) for c in cell}:
        sel = np.all(cell == idx, axis=1)
        if sel.sum() < 2:
            continue
        expected.append(0.09 * (1.0 - 1.0 / sel.sum()))
        got.append(theta[idx])
        mean = np.average(v64[sel], axis=0, weights=vol[sel])
        direct = np.average(((v64[sel] - mean) ** 2).sum(axis=1), weights=vol[sel]) / 3
        assert theta[idx] == pytest.approx(direct, rel=1e-4, abs=1e-9)
        checked += 1
    assert checked >= 50
    assert float(np.mean(got)) == pytest.approx(float(np.mean(expected)), rel=0.15)

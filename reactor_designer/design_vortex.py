"""Design numbers of a vortex unit (physics.md 6e): the rotating bed, its slip, and the torque
ledger about the chamber's axis.

From ``results.h5`` over the averaging window:

* ``profiles``: azimuthal and radial particle velocity near the bottom plate (parcels whose
  centre lies within ``NEAR_BOTTOM_M`` of it) against the relative azimuthal position
  between two slots (0 at a slot, 1 at the next one counter-clockwise, ``N_SECTOR_BINS``
  bins, the eight sectors folded onto one), in rings of +-1 mm about r = 37 and 39 mm;
  particle-mass weighted means over the parcel snapshots of the window (``vortex_profiles.csv``);
* ``mean_azimuthal_particle_velocity_m_s``, ``mean_radial_particle_velocity_m_s``: over all
  the solids, mass weighted;
* ``bed_thickness_m``: the chamber's radius less the radius inside which the ring-averaged
  solids fraction (parcels in 0.5 mm rings, over the window) falls below half its
  largest value (the rule of ``bed_height_m`` turned sideways); ``radial_profile`` beside it;
* ``slip_velocity_m_s``: gas less solids velocity, azimuthal and radial, weighted by the
  cells' solids volume (the window's mean fields: gas at cell centres, solids volume-weighted);
* ``torque``: the window's mean torques about the axis, N m (``solver.torque_ledger``):
  ``jets_in`` (what the jets gave the gas: their sources and the slots' own inflow as the
  convection carries it), ``jets_nominal`` (the jets' ``m U (r x d)_z``), ``outlet``
  (angular momentum the gas carries
  out), ``wall_gas_viscous`` (the walls' shear on the gas), ``wall_pressure`` (the stair
  steps of the grid's cylinder: the walls' pressure on gas and solids), ``wall_convection``
  (the momentum the flux-form convection hands into the stair steps' half cells),
  ``gas_to_solids``
  (drag and buoyancy), ``wall_solids`` (inferred: what the gas gave the solids less the
  rise of their angular momentum; the solids models count the walls' impulses, not their
  torque), ``wall_total``, the rates of change of the gas's and the solids' angular
  momentum, and ``closure``: ``(in - out - wall_total - dL/dt) / in``. With the solids' wall
  torque inferred, the closure is the gas's own ledger: it measures what the discrete
  convection's interior exchanges (exact in a closed stair-stepped cylinder), the interior
  viscous exchange and the compressibility fail to conserve. ``discrete_residual``:
  the same ledger with the convection's own torque in place of in - out, a check of the
  ledger itself (round-off and the step's time lag).
"""
from __future__ import annotations

import math

import numpy as np

from .design_reactor import _f
from .results import read_meta

NEAR_BOTTOM_M = 2.0e-3
RING_RADII_M = (0.037, 0.039)
RING_HALF_WIDTH_M = 1.0e-3
N_SECTOR_BINS = 9
RADIAL_BIN_M = 0.5e-3


def _window_snapshots(f, t0: float, s: dict | None = None):
    """(x, v, d, volume, n) stacked over the n parcel snapshots after t0, ``volume`` the solids
    volume each row stands for (a snapshot's rows share the solids inventory of its time in
    proportion to their d^3: snapshots keep neither the parcels' weights nor every parcel),
    or None."""
    ts = f["parcels/time_s"][...]
    off = f["parcels/offset"][...]
    stride = f["parcels/stride"][...]
    idx = [k for k, t in enumerate(ts) if t > t0 + 1e-12]
    if not idx:
        return None
    rho_p = float(read_meta(f).get("solids_density_kg_m3", 0.0))
    xs, vs, ds, ws = [], [], [], []
    for k in idx:
        a, b = int(off[k]), int(off[k + 1])
        if b <= a:
            continue
        d = f["parcels/d"][a:b].astype(float)
        xs.append(f["parcels/x"][a:b].astype(float))
        vs.append(f["parcels/v"][a:b].astype(float))
        ds.append(d)
        w = np.full(b - a, float(stride[k])) * d ** 3
        if s is not None and rho_p > 0 and w.sum() > 0:
            inv = float(np.interp(ts[k], s["time_s"], s["solids_inventory_kg"]))
            w = w * (inv / rho_p) / w.sum()
        ws.append(w)
    if not xs:
        return None
    return np.concatenate(xs), np.concatenate(vs), np.concatenate(ds), np.concatenate(ws), len(xs)


def polar(x, v, axis_xy=(0.0, 0.0)):
    """(r, phi, v_theta, v_r) of points x (n, 3) moving at v about the vertical axis."""
    dx, dy = x[:, 0] - axis_xy[0], x[:, 1] - axis_xy[1]
    r = np.hypot(dx, dy)
    phi = np.arctan2(dy, dx)
    c, s = np.cos(phi), np.sin(phi)
    return r, phi, -s * v[:, 0] + c * v[:, 1], c * v[:, 0] + s * v[:, 1]


def sector_profiles(x, v, mass, vm: dict) -> list[dict]:
    """Mass-weighted azimuthal and radial velocity near the bottom plate per ring and per
    relative position between slots (``profiles`` above)."""
    r, phi, vt, vr = polar(x, v, vm.get("axis_xy_m", (0.0, 0.0)))
    az = np.asarray(vm["slot_azimuths_rad"], float)
    n = len(az)
    pitch = 2 * math.pi / n
    rel = np.mod(phi - az.min(), pitch) / pitch
    near = x[:, 2] < vm["z_bottom_m"] + NEAR_BOTTOM_M
    rows = []
    edges = np.linspace(0.0, 1.0, N_SECTOR_BINS + 1)
    for rr in RING_RADII_M:
        ring = near & (np.abs(r - rr) <= RING_HALF_WIDTH_M)
        for k in range(N_SECTOR_BINS):
            sel = ring & (rel >= edges[k]) & (rel < edges[k + 1])
            w = mass[sel]
            tot = float(w.sum())
            rows.append({"r_m": rr, "relative_azimuthal_position": 0.5 * (edges[k] + edges[k + 1]),
                         "azimuthal_velocity_m_s": _f(np.sum(w * vt[sel]) / tot) if tot > 0 else None,
                         "radial_velocity_m_s": _f(np.sum(w * vr[sel]) / tot) if tot > 0 else None,
                         "parcels": int(sel.sum())})
    return rows


def radial_solids_fraction(x, vol, n_snaps: int, vm: dict):
    """(ring centres m, solids fraction) of the parcels' volume in rings of RADIAL_BIN_M."""
    R = vm["radius_m"]
    H = vm["z_top_m"] - vm["z_bottom_m"]
    r = np.hypot(x[:, 0] - vm.get("axis_xy_m", (0, 0))[0], x[:, 1] - vm.get("axis_xy_m", (0, 0))[1])
    edges = np.arange(0.0, R + RADIAL_BIN_M, RADIAL_BIN_M)
    edges[-1] = max(edges[-1], R)
    v, _ = np.histogram(r, bins=edges, weights=vol)
    ring_vol = math.pi * (edges[1:] ** 2 - edges[:-1] ** 2) * H
    return 0.5 * (edges[1:] + edges[:-1]), v / ring_vol / max(n_snaps, 1)


def bed_thickness(rc, es, R: float) -> float | None:
    """R less the radius inside which the solids fraction falls below half its largest."""
    if len(es) == 0 or not np.isfinite(es).any() or es.max() <= 0:
        return None
    half = 0.5 * float(es.max())
    k = int(np.argmax(es))
    while k > 0 and es[k - 1] >= half:
        k -= 1
    # linear interpolation of the half-crossing between ring k-1 and ring k
    if k > 0:
        r_in = rc[k - 1] + (half - es[k - 1]) / (es[k] - es[k - 1]) * (rc[k] - rc[k - 1])
    else:
        r_in = 0.0
    return float(R - r_in)


def slip_velocity(f, vm: dict) -> dict:
    """Solids-volume-weighted gas less solids velocity (azimuthal, radial) from the mean fields."""
    es = f["fields/mean/eps_s"][...]
    ug = f["fields/mean/u_g"][...]
    us = f["fields/mean/u_s"][...]
    o = f["grid/origin"][...]
    h = f["grid/cell_size"][...]
    shape = es.shape
    xc = [o[a] + (np.arange(shape[a]) + 0.5) * h[a] for a in range(3)]
    X, Y, _ = np.meshgrid(*xc, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    ok = np.isfinite(es.ravel()) & np.isfinite(us.reshape(-1, 3)).all(axis=1) & (es.ravel() > 0)
    if not ok.any():
        return {"azimuthal": None, "radial": None}
    _, _, gt, gr = polar(pts[ok], ug.reshape(-1, 3)[ok], vm.get("axis_xy_m", (0, 0)))
    _, _, st, sr = polar(pts[ok], us.reshape(-1, 3)[ok], vm.get("axis_xy_m", (0, 0)))
    w = es.ravel()[ok]
    return {"azimuthal": _f(np.sum(w * (gt - st)) / w.sum()), "radial": _f(np.sum(w * (gr - sr)) / w.sum()),
            "gas_azimuthal": _f(np.sum(w * gt) / w.sum()), "solids_azimuthal": _f(np.sum(w * st) / w.sum())}


def torque_ledger(f, meta, s: dict, before: int, last: int) -> dict | None:
    """The window's mean torques (``torque`` above)."""
    if "series/torque_total_Nms" not in f:
        return None
    tq = f["series/torque_total_Nms"]
    tq.refresh()
    Lg = f["series/angular_momentum_kg_m2_s"]
    Lg.refresh()
    names = list(meta["torque_terms"])
    span = float(s["time_s"][last] - s["time_s"][before])
    if span <= 0:
        return None
    d = dict(zip(names, (tq[last] - tq[before]) / span))
    dL = (Lg[last] - Lg[before]) / span
    jets_in, out = d["jets"], d["outlet"]
    gas_to_solids = -(d["drag"] + d["pressure_gas"] - d["pressure_all"])
    wall_solids = gas_to_solids - dL[1]
    conv_walls = d.get("convection_walls", 0.0)
    wall_total = -d["gas_wall"] - d["pressure_all"] + conv_walls + wall_solids
    res = jets_in - out - wall_total - dL[0] - dL[1]
    exact = d["jet_source"] + d["convection"] + d["viscous"] + d["drag"] + d["pressure_gas"] - dL[0]
    return {"jets_in_N_m": _f(jets_in), "jets_nominal_N_m": _f(d.get("jets_nominal", jets_in)),
            "outlet_N_m": _f(out), "wall_gas_viscous_N_m": _f(-d["gas_wall"]),
            "wall_pressure_N_m": _f(-d["pressure_all"]), "wall_convection_N_m": _f(conv_walls),
            "gas_to_solids_N_m": _f(gas_to_solids),
            "wall_solids_N_m": _f(wall_solids), "wall_total_N_m": _f(wall_total),
            "gas_angular_momentum_rate_N_m": _f(dL[0]), "solids_angular_momentum_rate_N_m": _f(dL[1]),
            "gas_angular_momentum_kg_m2_s": _f(float(np.mean(Lg[before:last + 1, 0]))),
            "solids_angular_momentum_kg_m2_s": _f(float(np.mean(Lg[before:last + 1, 1]))),
            "convection_N_m": _f(d["convection"]),
            "closure": _f(res / jets_in) if jets_in else None,
            "discrete_residual": _f(exact / jets_in) if jets_in else None,
            "solids_wall_rule": "inferred: gas_to_solids less the solids' angular momentum rate"}


def vortex(f, meta, s: dict, t0: float, before: int, last: int) -> dict | None:
    """The ``vortex`` summary of a vortex-unit run, or None for any other."""
    vm = meta.get("vortex")
    if not vm:
        return None
    out = {"torque": torque_ledger(f, meta, s, before, last), "near_bottom_m": NEAR_BOTTOM_M,
           "ring_half_width_m": RING_HALF_WIDTH_M, "slots": len(vm["slot_azimuths_rad"])}
    snaps = _window_snapshots(f, t0, s)
    if snaps is not None:
        x, v, d, vol, n = snaps
        # one density: the solids volume is the mass weight
        out["profiles"] = sector_profiles(x, v, vol, vm)
        _, _, vt, vr = polar(x, v, vm.get("axis_xy_m", (0.0, 0.0)))
        tot = float(vol.sum())
        out["mean_azimuthal_particle_velocity_m_s"] = _f(np.sum(vol * vt) / tot) if tot > 0 else None
        out["mean_radial_particle_velocity_m_s"] = _f(np.sum(vol * vr) / tot) if tot > 0 else None
        rc, es = radial_solids_fraction(x, vol, n, vm)
        out["bed_thickness_m"] = bed_thickness(rc, es, vm["radius_m"])
        out["radial_profile"] = [{"r_m": _f(a), "solids_fraction": _f(b)} for a, b in zip(rc, es)]
    out["slip_velocity_m_s"] = slip_velocity(f, vm)
    return out

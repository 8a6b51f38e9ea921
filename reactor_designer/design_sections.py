"""Cross-sections of the time-averaged fields: radial profiles, maps, maldistribution.

At each height of ``monitors.cross_sections`` (default: the middle of the dense bed and
of the freeboard) the layer of cells holding it is read from ``/fields/mean`` (solids
fraction and gas velocity averaged over the window):

* ``solids_fraction_mean`` (area mean over the gas cells) and ``solids_fraction_cv``, the
  coefficient of variation across the section (std / mean): 0 for a uniform section;
* ``gas_vertical_velocity_mean_m_s`` and ``gas_velocity_maldistribution``, the
  coefficient of variation of the vertical gas velocity across the section, the
  maldistribution factor of distributor design (e.g. Kunii & Levenspiel, Fluidization
  Engineering, 2nd ed. 1991, ch. 4);
* ``solids_vertical_velocity_mean_m_s`` and ``granular_temperature_mean_m2_s2``: the
  solids' time-averaged vertical velocity and granular temperature (``/fields/mean/u_s``,
  ``/fields/mean/granular_temperature``), averaged over the section with the mean solids
  fraction as weight (None where no solids passed, or in results without them);
* ``radial_profile``: rings of equal width in distance from the section's centroid, each
  with its mean solids fraction, vertical gas velocity, and the solids' vertical velocity
  and granular temperature (in a box, the distance from the centre line; a pseudo-2-D
  slice gives the profile across its width);
* ``lateral_profile``: one entry per column of cells along the section's longer horizontal
  axis (``lateral_axis``), the cells across the other axis averaged: position, solids
  fraction, solids vertical velocity and granular temperature (the profile "across the bed"
  of pseudo-2-D studies, e.g. the time-averaged axial particle velocity at 15, 25 and 35 mm
  of the bubbling bed of physics.md 6c);
* the map itself (the layer's 2-D arrays) from :func:`section_map`, for the spreadsheet and
  the plots.
"""
from __future__ import annotations

import numpy as np

__all__ = ["cross_sections", "section_map", "section_solids", "lateral_profile", "default_heights"]

N_RINGS = 8


def _f(x):
    x = float(x)
    return x if np.isfinite(x) else None


def default_heights(z_lo: float, z_hi: float, bed_height_m: float) -> list[float]:
    """The middle of the dense bed and the middle of the freeboard above it."""
    bed = min(max(bed_height_m, z_lo), z_hi)
    out = []
    if bed > z_lo:
        out.append(0.5 * (z_lo + bed))
    if z_hi > bed:
        out.append(0.5 * (bed + z_hi))
    return out


def section_map(f, z_m: float):
    """(x centres, y centres, solids fraction (nx, ny), vertical gas velocity (nx, ny)) of
    the layer of cells holding z, NaN outside the gas; None when z is off the grid."""
    origin, h, shape = f["grid/origin"][...], f["grid/cell_size"][...], f["grid/shape"][...]
    k = int(np.floor((z_m - origin[2]) / h[2]))
    if not 0 <= k < shape[2]:
        return None
    fluid = f["grid/fluid"][:, :, k].astype(bool)
    eps = np.where(fluid, f["fields/mean/eps_s"][:, :, k], np.nan)
    uz = np.where(fluid, f["fields/mean/u_g"][:, :, k, 2], np.nan)
    x = origin[0] + (np.arange(shape[0]) + 0.5) * h[0]
    y = origin[1] + (np.arange(shape[1]) + 0.5) * h[1]
    return x, y, eps, uz


def section_solids(f, z_m: float):
    """(vertical solids velocity (nx, ny), granular temperature (nx, ny)) of the layer of
    cells holding z, NaN outside the gas or where no solids passed (all NaN in results
    written without the granular temperature); None when z is off the grid."""
    origin, h, shape = f["grid/origin"][...], f["grid/cell_size"][...], f["grid/shape"][...]
    k = int(np.floor((z_m - origin[2]) / h[2]))
    if not 0 <= k < shape[2]:
        return None
    fluid = f["grid/fluid"][:, :, k].astype(bool)
    usz = np.where(fluid, f["fields/mean/u_s"][:, :, k, 2], np.nan)
    theta = (np.where(fluid, f["fields/mean/granular_temperature"][:, :, k], np.nan)
             if "fields/mean/granular_temperature" in f else np.full(usz.shape, np.nan))
    return usz, theta


def _weighted(v, w):
    """Mean of v with weights w over the entries where both are finite (None if none)."""
    ok = np.isfinite(v) & np.isfinite(w) & (w > 0)
    return _f(np.sum(v[ok] * w[ok]) / np.sum(w[ok])) if ok.any() else None


def lateral_profile(x, y, eps, usz, theta) -> tuple[str, list[dict]]:
    """(axis name, entries) along the longer horizontal axis of the section (module docstring)."""
    axis = 0 if len(x) >= len(y) else 1
    pos = x if axis == 0 else y
    rows = []
    for j, p in enumerate(pos):
        e, u, t = (a[j, :] if axis == 0 else a[:, j] for a in (eps, usz, theta))
        if not np.isfinite(e).any():
            continue
        rows.append({"position_m": _f(p), "solids_fraction": _f(np.nanmean(e)),
                     "solids_vertical_velocity_m_s": _weighted(u, e), "granular_temperature_m2_s2": _weighted(t, e)})
    return "xy"[axis], rows


def _cv(v):
    v = v[np.isfinite(v)]
    if len(v) < 2 or abs(v.mean()) == 0:
        return None
    return _f(v.std() / abs(v.mean()))


def cross_sections(f, heights) -> list[dict]:
    """One entry per height (see module docstring); empty when the window holds no sample."""
    if int(f["fields/mean/n_samples"][()]) == 0:
        return []
    out = []
    for z in heights:
        m = section_map(f, float(z))
        if m is None:
            continue
        x, y, eps, uz = m
        usz, theta = section_solids(f, float(z))
        X, Y = np.meshgrid(x, y, indexing="ij")
        ok = np.isfinite(eps)
        if not ok.any():
            continue
        xc, yc = X[ok].mean(), Y[ok].mean()
        r = np.hypot(X - xc, Y - yc)
        # a box one cell deep (pseudo-2-D): the distance across its width
        r_max = float(r[ok].max())
        edges = np.linspace(0.0, r_max * (1 + 1e-9), N_RINGS + 1) if r_max > 0 else np.array([0.0, 1.0])
        rings = []
        for a, b in zip(edges[:-1], edges[1:]):
            sel = ok & (r >= a) & (r < b)
            if sel.any():
                rings.append({"r_m": _f(0.5 * (a + b)), "solids_fraction": _f(eps[sel].mean()),
                              "gas_vertical_velocity_m_s": _f(uz[sel].mean()),
                              "solids_vertical_velocity_m_s": _weighted(usz[sel], eps[sel]),
                              "granular_temperature_m2_s2": _weighted(theta[sel], eps[sel]), "cells": int(sel.sum())})
        axis, lateral = lateral_profile(x, y, eps, usz, theta)
        out.append({"z_m": _f(z), "solids_fraction_mean": _f(eps[ok].mean()), "solids_fraction_cv": _cv(eps[ok]),
                    "gas_vertical_velocity_mean_m_s": _f(uz[ok].mean()),
                    "gas_velocity_maldistribution": _cv(uz[ok]),
                    "solids_vertical_velocity_mean_m_s": _weighted(usz[ok], eps[ok]),
                    "granular_temperature_mean_m2_s2": _weighted(theta[ok], eps[ok]),
                    "radial_profile": rings, "lateral_axis": axis, "lateral_profile": lateral})
    return out

"""Design numbers of a reacting run: temperature profiles, dense-bed and freeboard
temperatures and the afterburn, flue-gas composition and carbon on the regenerated catalyst.

All are time averages over the averaging window of what ``results.h5`` holds (its 2-D
series and cumulative ledgers); each is None where the run lacks the effect behind it.

* ``dense_bed_temperature_K``: the solids-fraction-weighted mean of the layer solids
  temperatures below the bed level (the catalyst a withdrawal takes; gas and solids are
  within a fraction of a kelvin of each other there).
* ``freeboard_temperature_K``: the gas temperature averaged over the layers of the upper
  half of the freeboard (between the bed level and the top: where the flue gas reaches the
  cyclones); ``afterburn_K`` is it minus the dense-bed temperature.
* ``flue_gas_mole_fractions``: what left through the gas outlets over the window, by mass
  of each species, as mole fractions (wet); ``flue_gas_dry_mole_fractions`` the same
  without H2O.
* ``carbon_on_regenerated_catalyst_wt_percent``: carbon mass over solids mass of the parcels
  that left the vessel over the window (withdrawal and cyclone losses); the bed's mean as
  ``bed_carbon_wt_percent``.
"""
from __future__ import annotations

import numpy as np


def _f(x):
    x = float(x)
    return x if np.isfinite(x) else None


def profile_means(f, win, names=("axial_gas_temperature_K", "axial_solids_temperature_K")) -> dict:
    """Window means of the 2-D per-layer series present in the file (NaN-aware)."""
    out = {}
    for name in names:
        if f"series/{name}" in f:
            ds = f[f"series/{name}"]
            ds.refresh()
            rows = ds[: len(win)][win]
            count = np.isfinite(rows).sum(axis=0)
            out[name] = np.where(count > 0, np.nansum(rows, axis=0) / np.maximum(count, 1), np.nan)
    return out


def temperatures(z, solids_fraction, t_gas, t_solids, bed_height_m) -> dict:
    """Dense-bed and freeboard temperatures and the afterburn (K) from window-mean layer profiles."""
    z = np.asarray(z, float)
    es = np.asarray(solids_fraction, float)
    below = (z < bed_height_m) & np.isfinite(t_solids) & (es > 0)
    dense = float(np.sum(es[below] * t_solids[below]) / np.sum(es[below])) if below.any() else np.nan
    top = z[-1]
    upper = (z > bed_height_m + 0.5 * (top - bed_height_m)) & np.isfinite(t_gas)
    free = float(np.mean(t_gas[upper])) if upper.any() else np.nan
    return {"dense_bed_temperature_K": _f(dense), "freeboard_temperature_K": _f(free),
            "afterburn_K": _f(free - dense) if np.isfinite(free) and np.isfinite(dense) else None}


def flue_gas(f, meta, before: int, last: int) -> dict:
    """Wet and dry outlet mole fractions over the window, from the cumulative species outflow."""
    if "series/species_out_total_kg" not in f or "species" not in meta:
        return {}
    ds = f["series/species_out_total_kg"]
    ds.refresh()
    mass = ds[last] - ds[before]
    names = list(meta["species"])
    M = np.asarray(meta["species_molar_mass_kg_mol"], float)
    mol = np.maximum(mass, 0.0) / M
    if mol.sum() <= 0:
        return {}
    wet = {s: _f(v) for s, v in zip(names, mol / mol.sum())}
    dry_mol = np.array([0.0 if s == "H2O" else v for s, v in zip(names, mol)])
    dry = {s: _f(v) for s, v in zip(names, dry_mol / dry_mol.sum()) if s != "H2O"} if dry_mol.sum() > 0 else {}
    rows = np.maximum(np.diff(ds[before:last + 1], axis=0), 0.0) / M       # moles out per row
    keep = np.array([s != "H2O" for s in names])
    unc = {"flue_gas_mole_fractions": dict(zip(names, composition_half_widths(rows))),
           "flue_gas_dry_mole_fractions": dict(zip([s for s in names if s != "H2O"],
                                                   composition_half_widths(rows[:, keep])))}
    return {"flue_gas_mole_fractions": wet, "flue_gas_dry_mole_fractions": dry, "_uncertainty": unc}


def composition_half_widths(rows, n_batches: int = 10) -> list:
    """95 % half-widths of a window's outflow mole fractions by batch means of a ratio: the
    rows (moles out per species, one row per sample) cut into consecutive batches, each
    batch's composition its summed moles over their total, t_{0.975, B-1} s_B / sqrt(B)."""
    from .design import _t95
    rows = np.asarray(rows, float)
    b = min(n_batches, len(rows) // 2)
    if b < 2 or rows.shape[1] == 0:
        return [None] * rows.shape[1]
    m = (len(rows) // b) * b
    sums = rows[len(rows) - m:].reshape(b, -1, rows.shape[1]).sum(axis=1)
    tot = sums.sum(axis=1, keepdims=True)
    if not np.all(tot > 0):
        return [None] * rows.shape[1]
    x = sums / tot
    return [_f(v) for v in _t95(b - 1) * x.std(axis=0, ddof=1) / np.sqrt(b)]


def carbon_on_catalyst(s: dict, win, before: int, last: int) -> dict:
    """Carbon on the catalyst leaving (wt%) over the window and on the bed (mean, wt%)."""
    key = "regenerated_solids_total_kg"
    if key not in s or not np.isfinite(s[key][last]):
        return {}
    d_m = s[key][last] - s[key][before]
    d_c = s["regenerated_carbon_total_kg"][last] - s["regenerated_carbon_total_kg"][before]
    inv = s["solids_inventory_kg"][win]
    bed = s["bed_carbon_kg"][win]
    return {"carbon_on_regenerated_catalyst_wt_percent": _f(100.0 * d_c / d_m) if d_m > 0 else None,
            "bed_carbon_wt_percent": _f(100.0 * np.mean(bed / inv)) if len(inv) else None}

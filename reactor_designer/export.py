"""Exports of a run's design numbers: ``report.xlsx`` (pandas + openpyxl), written atomically.

Sheets (units in the header row as ``name [unit]``, numbers as numeric cells, columns
sized to their contents):

* ``Summary``: the inputs that matter (as the plant file writes them), the headline numbers
  with their 95 % half-width and unit, every other scalar result, the provenance;
* ``Axial profile``: solids fraction, bulk density (and temperatures) per layer;
* ``Radial profiles``: per cross-section height, ring by ring; then each section's map;
* ``Gas composition``: outlet mole fractions, wet and dry (scenes with species);
* ``Balances``: mass (solids, gas, elements) and energy;
* ``Monitors``: flux planes' flows, probes' means, then every probe row;
* ``Time series``: the headline series of ``results.h5`` (at most 20 000 rows, evenly thinned).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["write_report_xlsx", "write_json_atomic", "summary_rows", "headline_lines", "unit_of", "SHEETS"]

SHEETS = ("Summary", "Axial profile", "Radial profiles", "Gas composition", "Balances", "Monitors", "Time series")
MAX_SERIES_ROWS = 20000

_SUFFIX_UNITS = (("_mole_fractions", "mol/mol"), ("_m2_s2", "m^2/s^2"), ("_kg_s", "kg/s"), ("_kg_m3", "kg/m^3"),
                 ("_wt_percent", "wt%"),
                 ("_kg_m2_s", "kg m^2/s"), ("_N_m", "N m"),
                 ("_Hz", "Hz"), ("_Pa", "Pa"), ("_N", "N"), ("_m_s", "m/s"), ("_m", "m"), ("_kg", "kg"),
                 ("_s", "s"), ("_K", "K"), ("_W", "W"), ("_J", "J"))
_HEADLINE_UNITS = {"pressure_drop_Pa": "Pa", "pressure_drop_rows_Pa": "Pa", "bed_height_m": "m",
                   "solids_inventory_kg": "kg", "gas_temperature_K": "K", "solids_temperature_K": "K"}
_SKIP = ("axial_profile", "provenance", "cross_sections", "probes", "flux_planes", "mass_balance",
         "energy_balance", "uncertainty", "warnings", "startup")


def write_json_atomic(obj, path) -> Path:
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as fh:
        json.dump(obj, fh, indent=2, sort_keys=False)
        fh.write("\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def write_atomic(path, write) -> Path:
    """``write(tmp)`` to a temporary name beside ``path`` (same suffix), then moved into place:
    a reader never sees half a file."""
    path = Path(path)
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    write(tmp)
    os.replace(tmp, path)
    return path


def write_table(df, csv_path, xlsx_path, sheet: str, unit) -> None:
    """A table as csv (the column names as they are) and as an xlsx sheet whose header reads
    ``name [unit(name)]``, each written atomically (``write_atomic``)."""
    write_atomic(csv_path, lambda p: df.to_csv(p, index=False))
    xl = df.rename(columns={c: f"{c} [{unit(c)}]" for c in df.columns})

    def write_xlsx(p):
        with pd.ExcelWriter(p, engine="openpyxl") as xw:
            xl.to_excel(xw, sheet_name=sheet, index=False)
            _fit_columns(xw.sheets[sheet])
    write_atomic(xlsx_path, write_xlsx)


def unit_of(key: str) -> str:
    """The unit a key's name says (``..._Pa`` -> Pa); '-' for a plain number."""
    for suf, u in _SUFFIX_UNITS:
        if key.endswith(suf):
            return u
    return "-"


def _num(v):
    """A cell value: numbers stay numbers, None is empty, anything else its text."""
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v) if np.isfinite(v) else None
    return v if isinstance(v, str) else json.dumps(v)


def _pm(value, hw, unit):
    if value is None:
        return "-"
    if hw is None:
        return f"{value:.4g} {unit}"
    return f"{value:.4g} ± {hw:.2g} {unit}"


def headline_lines(summary: dict) -> list[str]:
    """``pressure_drop_Pa: 1210 ± 12 Pa`` lines of the headline numbers (batch means; across
    seeds too with replicates)."""
    unc = summary.get("uncertainty") or {}
    rep = unc.get("replicates") or {}
    lines = []
    for q, u in _HEADLINE_UNITS.items():
        if q not in summary:
            continue
        line = f"{q}: {_pm(summary[q], unc.get(q), u)}"
        if rep.get(q) is not None:
            line += f" (across seeds ± {rep[q]:.2g} {u})"
        lines.append(line)
    ts = summary.get("time_step") or {}
    if ts.get("mean_dt_s"):
        limits = ", ".join(f"{k} {100 * v:.0f} %" for k, v in (ts.get("limits") or {}).items() if v >= 0.005)
        lines.append(f"time_step: mean {ts['mean_dt_s'] * 1e3:.3g} ms" + (f" (set by {limits})" if limits else ""))
    return lines


def _inputs(summary) -> list[dict]:
    """The plant inputs an engineer checks first, as the (resolved) plant file writes them."""
    raw = (summary.get("provenance") or {}).get("plant_resolved") or {}
    rows = []

    def add(name, value):
        if value is not None:
            rows.append({"section": "input", "quantity": name, "value": _num(value), "uncertainty_95": None,
                         "unit": "as written"})
    for g in raw.get("gas_inlets") or []:
        for k in ("superficial_velocity", "mass_flow", "normal_flow", "velocity", "temperature"):
            add(f"gas_inlets.{g.get('name')}.{k}", g.get(k))
    for s in raw.get("solids_inlets") or []:
        add(f"solids_inlets.{s.get('name')}.mass_flow", s.get("mass_flow"))
    for m in raw.get("materials") or []:
        add(f"materials.{m.get('name')}.density", m.get("density"))
        add(f"materials.{m.get('name')}.size", m.get("size"))
    bed = raw.get("initial_bed") or {}
    for k in ("height", "mass", "solids_fraction", "temperature"):
        add(f"initial_bed.{k}", bed.get(k))
    for k in ("cell_size", "cells", "n_parcels", "parcel_weight", "dt_max", "end_time", "averaging_start"):
        add(f"numerics.{k}", (raw.get("numerics") or {}).get(k))
    return rows


def summary_rows(summary: dict) -> list[dict]:
    """Rows (section, quantity, value, uncertainty_95, unit) of the Summary sheet."""
    rows = _inputs(summary)
    unc = summary.get("uncertainty") or {}
    for q, u in _HEADLINE_UNITS.items():
        if q in summary:
            rows.append({"section": "headline", "quantity": q, "value": _num(summary[q]),
                         "uncertainty_95": _num(unc.get(q)), "unit": u})
            rep = (unc.get("replicates") or {}).get(q)
            if rep is not None:
                rows.append({"section": "headline", "quantity": f"{q} (across seeds)", "value": _num(summary[q]),
                             "uncertainty_95": _num(rep), "unit": u})
    for k, v in summary.items():
        if k in _SKIP or k in _HEADLINE_UNITS or k.endswith("_mole_fractions"):
            continue
        if isinstance(v, dict):
            for k2, v2 in v.items():
                if isinstance(v2, dict) and k in ("vortex", "time_step"):
                    # the vortex unit's torque ledger and slip, the time step's limits: one level further
                    rows.extend({"section": "result", "quantity": f"{k}.{k2}.{k3}", "value": _num(v3),
                                 "uncertainty_95": None, "unit": unit_of(k3) if unit_of(k3) != "-" else unit_of(k2)}
                                for k3, v3 in v2.items() if not isinstance(v3, (dict, list)))
                    continue
                if isinstance(v2, (dict, list)):
                    continue
                rows.append({"section": "result", "quantity": f"{k}.{k2}", "value": _num(v2), "uncertainty_95": None,
                             "unit": unit_of(k2) if unit_of(k2) != "-" else unit_of(k)})
        elif not isinstance(v, list) or k == "averaging_window_s":
            rows.append({"section": "result", "quantity": k, "value": _num(v), "uncertainty_95": None,
                         "unit": unit_of(k)})
    st = summary.get("startup") or {}
    if st:
        rows.append({"section": "result", "quantity": "startup.transient_end_s", "value": _num(st.get("transient_end_s")),
                     "uncertainty_95": None, "unit": "s"})
        rows.append({"section": "result", "quantity": "startup.rule", "value": st.get("rule"), "uncertainty_95": None,
                     "unit": "-"})
    for w in summary.get("warnings") or []:
        rows.append({"section": "warning", "quantity": "warning", "value": w, "uncertainty_95": None, "unit": "-"})
    prov = summary.get("provenance") or {}
    for k in ("plant_file", "seed", "package_version", "git_commit", "start_time"):
        if k in prov:
            rows.append({"section": "provenance", "quantity": k, "value": _num(prov[k]), "uncertainty_95": None,
                         "unit": "-"})
    mach = prov.get("machine") or {}
    for k in ("node", "platform", "cpu_count", "arch", "threads"):
        if k in mach:
            rows.append({"section": "provenance", "quantity": f"machine.{k}", "value": _num(mach[k]),
                         "uncertainty_95": None, "unit": "-"})
    return rows


def _with_units(df: pd.DataFrame, units: dict) -> pd.DataFrame:
    return df.rename(columns={c: f"{c} [{units.get(c, unit_of(c))}]" for c in df.columns})


def _axial(summary) -> pd.DataFrame:
    prof = summary.get("axial_profile") or []
    cols = ["z_m", "solids_fraction", "bulk_density_kg_m3"]
    cols += [c for c in ("gas_temperature_K", "solids_temperature_K") if prof and c in prof[0]]
    return _with_units(pd.DataFrame(prof, columns=cols), {"solids_fraction": "-"})


def _radial(summary, results_path) -> pd.DataFrame:
    rows = []
    for sec in summary.get("cross_sections") or []:
        for ring in sec["radial_profile"]:
            rows.append({"section_z_m": sec["z_m"], "r_m": ring["r_m"], "solids_fraction": ring["solids_fraction"],
                         "gas_vertical_velocity_m_s": ring["gas_vertical_velocity_m_s"],
                         "solids_vertical_velocity_m_s": ring.get("solids_vertical_velocity_m_s"),
                         "granular_temperature_m2_s2": ring.get("granular_temperature_m2_s2"), "cells": ring["cells"],
                         "section_solids_fraction_cv": sec["solids_fraction_cv"],
                         "section_gas_velocity_maldistribution": sec["gas_velocity_maldistribution"]})
    df = pd.DataFrame(rows, columns=["section_z_m", "r_m", "solids_fraction", "gas_vertical_velocity_m_s",
                                     "solids_vertical_velocity_m_s", "granular_temperature_m2_s2", "cells",
                                     "section_solids_fraction_cv", "section_gas_velocity_maldistribution"])
    if results_path is not None and summary.get("cross_sections"):
        from .design_sections import section_map
        from .results import open_results
        maps = []
        with open_results(results_path) as f:
            for sec in summary["cross_sections"]:
                m = section_map(f, sec["z_m"])
                if m is None:
                    continue
                x, y, eps, uz = m
                X, Y = np.meshgrid(x, y, indexing="ij")
                ok = np.isfinite(eps)
                maps.append(pd.DataFrame({"map_z_m": sec["z_m"], "x_m": X[ok], "y_m": Y[ok], "map_solids_fraction": eps[ok],
                                          "map_gas_vertical_velocity_m_s": uz[ok]}))
        if maps:
            df = pd.concat([df, pd.concat(maps, ignore_index=True)], axis=1)
    return _with_units(df, {"solids_fraction": "-", "cells": "-", "section_solids_fraction_cv": "-",
                            "section_gas_velocity_maldistribution": "-", "map_solids_fraction": "-"})


def _composition(summary) -> pd.DataFrame:
    keys = [k for k in summary if k.endswith("_mole_fractions") and isinstance(summary[k], dict)]
    species = sorted({sp for k in keys for sp in summary[k]})
    df = pd.DataFrame({"species": species, **{k: [_num(summary[k].get(sp)) for sp in species] for k in keys}})
    return df.rename(columns={k: f"{k} [mol/mol]" for k in keys} | {"species": "species [-]"})


def _balances(summary) -> pd.DataFrame:
    rows = []
    for name, b in (summary.get("mass_balance") or {}).items():
        rows.append({"balance": f"mass: {name}", "in": b["in_kg"], "out": b["out_kg"], "change": b["change_kg"],
                     "relative_error": b["relative_error"], "unit": "kg"})
    e = summary.get("energy_balance")
    if e:
        rows.append({"balance": "energy", "in": e["in_W"], "out": e["out_W"], "change": e["accumulation_W"],
                     "relative_error": e["relative_error"], "unit": "W"})
    df = pd.DataFrame(rows, columns=["balance", "in", "out", "change", "relative_error", "unit"])
    return df.rename(columns={"balance": "balance [-]", "in": "in [unit]", "out": "out [unit]",
                              "change": "change [unit]", "relative_error": "relative_error [-]", "unit": "unit [-]"})


def _monitors(summary, results_path) -> pd.DataFrame:
    parts = []
    fl = summary.get("flux_planes") or {}
    if fl:
        parts.append(pd.DataFrame([{"flux_plane": n, "axis": v["axis"], "position_m": v["position_m"],
                                    "up_kg_s": v["up_kg_s"], "down_kg_s": v["down_kg_s"], "net_kg_s": v["net_kg_s"],
                                    "net_uncertainty_kg_s": v["net_uncertainty_kg_s"]} for n, v in fl.items()]))
    pm = summary.get("probes") or {}
    if pm and results_path is not None:
        from .results import open_results, read_meta
        with open_results(results_path) as f:
            meta = read_meta(f)
            for p in meta.get("probes") or []:
                g = f[f"monitors/{p['name']}"]
                t = g["time_s"][...]
                cols = {f"{p['name']}.time_s": t}
                for q, u in p["quantities"].items():
                    v = g[q][: len(t)]
                    if v.ndim == 1:
                        cols[f"{p['name']}.{q} [{u}]"] = v
                    else:
                        for a, c in enumerate("xyz"):
                            cols[f"{p['name']}.{q}_{c} [{u}]"] = v[:, a]
                means = {f"{p['name']}.{q} mean [{u}]": [_num(pm[p["name"]][q]) if not isinstance(pm[p["name"]][q], list)
                                                         else json.dumps(pm[p["name"]][q])]
                         for q, u in p["quantities"].items()}
                parts.append(pd.DataFrame(means))
                parts.append(pd.DataFrame(cols))
    if not parts:
        return pd.DataFrame({"note [-]": ["no monitors declared (plant monitors.probes, monitors.flux_planes)"]})
    df = pd.concat(parts, axis=1)
    return df.rename(columns={c: f"{c} [{unit_of(c)}]" for c in df.columns if "[" not in c})


_SERIES_COLUMNS = ("time_s", "dt_s", "pressure_drop_Pa", "pressure_drop_rows_Pa", "bed_height_m", "solids_inventory_kg",
                   "n_parcels", "gas_in_kg", "gas_out_kg", "solids_in_kg", "solids_out_kg", "gas_temperature_K",
                   "solids_temperature_K", "wall_time_s")


def _series(results_path) -> pd.DataFrame:
    from .results import open_results, read_series
    with open_results(results_path) as f:
        s = read_series(f)
    n = len(s["time_s"])
    idx = np.unique(np.linspace(0, n - 1, min(n, MAX_SERIES_ROWS)).astype(int)) if n else np.array([], int)
    cols = {c: s[c][idx] for c in _SERIES_COLUMNS if c in s and np.isfinite(s[c]).any()}
    return _with_units(pd.DataFrame(cols), {"n_parcels": "-"})


def _fit_columns(ws):
    for col in ws.columns:
        width = max(len(str(c.value)) if c.value is not None else 0 for c in col[:200])
        ws.column_dimensions[col[0].column_letter].width = min(max(10, width + 2), 60)


def write_report_xlsx(summary: dict, path, results_path=None) -> Path:
    """``report.xlsx`` with the sheets of :data:`SHEETS` (see module docstring); the Radial
    maps, Monitors rows and Time series come from ``results_path`` when given."""
    path = Path(path)
    tmp = path.with_name(path.stem + ".tmp.xlsx")
    sheets = {
        "Summary": pd.DataFrame(summary_rows(summary), columns=["section", "quantity", "value", "uncertainty_95", "unit"])
        .rename(columns={"section": "section [-]", "quantity": "quantity [-]", "value": "value [unit]",
                         "uncertainty_95": "uncertainty_95 [unit]", "unit": "unit [-]"}),
        "Axial profile": _axial(summary),
        "Radial profiles": _radial(summary, results_path),
        "Gas composition": _composition(summary),
        "Balances": _balances(summary),
        "Monitors": _monitors(summary, results_path),
        "Time series": _series(results_path) if results_path is not None else pd.DataFrame({"note [-]": ["no results"]}),
    }
    with pd.ExcelWriter(tmp, engine="openpyxl") as xw:
        for name, df in sheets.items():
            df.to_excel(xw, sheet_name=name, index=False)
            _fit_columns(xw.sheets[name])
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path

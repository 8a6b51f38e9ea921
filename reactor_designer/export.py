"""Exports of a run's design numbers: ``report.xlsx`` (pandas + openpyxl), written atomically."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

__all__ = ["write_report_xlsx", "write_json_atomic", "summary_rows"]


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


def summary_rows(summary: dict) -> list[dict]:
    """Flat (quantity, value, unit) rows of the scalar design numbers."""
    rows = []

    def unit_of(key):
        for suf, u in (("_mole_fractions", "mol/mol"), ("_kg_s", "kg/s"), ("_kg_m3", "kg/m^3"), ("_wt_percent", "wt%"), ("_Hz", "Hz"), ("_Pa", "Pa"),
                       ("_N", "N"), ("_m", "m"), ("_kg", "kg"), ("_s", "s"), ("_K", "K"), ("_W", "W"), ("_J", "J")):
            if key.endswith(suf):
                return u
        return ""

    for k, v in summary.items():
        if k in ("axial_profile", "provenance"):
            continue
        if isinstance(v, dict):
            for k2, v2 in v.items():
                if isinstance(v2, dict):
                    for k3, v3 in v2.items():
                        rows.append({"quantity": f"{k}.{k2}.{k3}", "value": v3, "unit": unit_of(k3)})
                else:
                    rows.append({"quantity": f"{k}.{k2}", "value": v2, "unit": unit_of(k2) or unit_of(k)})
        elif isinstance(v, list):
            rows.append({"quantity": k, "value": json.dumps(v), "unit": unit_of(k)})
        else:
            rows.append({"quantity": k, "value": v, "unit": unit_of(k)})
    prov = summary.get("provenance") or {}
    for k in ("plant_file", "seed", "package_version", "git_commit", "machine", "start_time"):
        if k in prov:
            rows.append({"quantity": f"provenance.{k}", "value": str(prov[k]), "unit": ""})
    return rows


def write_report_xlsx(summary: dict, path) -> Path:
    """``report.xlsx``: sheet ``summary`` (quantity, value, unit) and ``axial_profile``."""
    path = Path(path)
    tmp = path.with_name(path.stem + ".tmp.xlsx")
    rows = summary_rows(summary)
    for r in rows:
        if r["value"] is None:
            r["value"] = ""
        elif not isinstance(r["value"], (int, float, str)):
            r["value"] = str(r["value"])
    with pd.ExcelWriter(tmp, engine="openpyxl") as xw:
        pd.DataFrame(rows, columns=["quantity", "value", "unit"]).to_excel(xw, sheet_name="summary", index=False)
        prof = summary.get("axial_profile", [])
        cols = ["z_m", "solids_fraction", "bulk_density_kg_m3"]
        cols += [c for c in ("gas_temperature_K", "solids_temperature_K") if prof and c in prof[0]]
        pd.DataFrame(prof, columns=cols).to_excel(
            xw, sheet_name="axial_profile", index=False)
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path

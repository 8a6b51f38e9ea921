"""The study table: a row per case, its inputs, outputs with uncertainty, similarity groups.

Columns: ``case``, ``status``, ``error``, per varied input ``<path>`` (as written) and
``<path> [SI unit]`` (the validated plant's number), per output ``<q>`` and
``<q>_uncertainty`` (the summary's batch-means half-width; across seeds with replicates,
``<q>_uncertainty_seeds``), ``wall_time_s``, the similarity groups of
``reactor_designer.similarity`` and each one's departure from the reference case
(``<group>_departure``, and ``similarity_max_departure``). Written as ``study.csv``,
``study.xlsx`` (units in the header row) and ``plots/<output>.png`` (each output against
each varied input, error bars the 95 % half-widths).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .similarity import GROUPS, departures, groups

__all__ = ["case_facts", "study_rows", "write_tables", "COST_COLUMNS"]

COST_COLUMNS = ("wall_time_s",)


def _lookup(obj, dotted: str):
    node = obj
    for part in dotted.split("."):
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list):
            node = next((x for x in node if getattr(x, "name", None) == part), None)
        else:
            node = getattr(node, part, None)
        if node is None:
            return None
    return node


def _number(v):
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return float(v)
    return None


def _case_plant(plant_path, case):
    """(validated plant, scene) of a case, or (None, None) with bad input."""
    from .build import build_scene
    from .templates import PlantError, load_plant
    try:
        p = load_plant(plant_path, case.overrides)
        return p, build_scene(p)
    except PlantError:
        return None, None


def case_facts(cases, plant_path) -> dict:
    """Per case, what its plant file says (built once per batch): the varied inputs in SI
    (``si``) and the similarity groups (``groups``; None with bad input)."""
    facts = {}
    paths = list(dict.fromkeys(k for c in cases for k in c.inputs))
    for c in cases:
        plant, scene = _case_plant(plant_path, c)
        # every varied path, also where this case keeps the plant's value (a listed reference
        # case then sits on each input's plot at its own value)
        facts[c.name] = {"si": {p: _number(_lookup(plant, p)) if plant is not None else None for p in paths},
                         "groups": groups(plant, scene) if plant is not None else None}
    return facts


def study_rows(study, cases, out: Path, status: dict, facts: dict) -> list[dict]:
    rows, sims = [], {}
    for c in cases:
        st = status.get(c.name, {})
        row = {"case": c.name, "status": st.get("status", "pending"), "error": st.get("error")}
        for path, text in c.inputs.items():
            row[path] = text
        for path, v in facts[c.name]["si"].items():
            row[f"{path} [SI]"] = v
        summary = None
        sp = out / c.name / "summary.json"
        if sp.is_file():
            try:
                summary = json.loads(sp.read_text())
            except ValueError:
                summary = None
        for q in study.outputs:
            v = _lookup(summary, q) if summary is not None else None
            row[q] = _number(v)
            unc = (summary or {}).get("uncertainty") or {}
            # nested outputs (product_gas_dry_n2_free_mole_fractions.H2) have nested half-widths
            row[f"{q}_uncertainty"] = _number(unc.get(q) if q in unc else _lookup(unc, q))
            if study.replicates > 1:
                rep = unc.get("replicates") or {}
                row[f"{q}_uncertainty_seeds"] = _number(rep.get(q) if q in rep else _lookup(rep, q))
        row["wall_time_s"] = _number((summary or {}).get("wall_time_s"))
        if facts[c.name]["groups"] is not None:
            sims[c.name] = facts[c.name]["groups"]
            row.update({k: sims[c.name].get(k) for k in GROUPS})
        rows.append(row)
    ref_name = study.reference or cases[0].name
    ref = sims.get(ref_name)
    for row in rows:
        dep = departures(sims[row["case"]], ref) if ref is not None and row["case"] in sims else {}
        for k in GROUPS:
            row[f"{k}_departure"] = dep.get(k)
        row["similarity_max_departure"] = dep.get("max")
        row["reference_case"] = ref_name
    return rows


_UNITS = {"case": "-", "status": "-", "error": "-", "reference_case": "-", "wall_time_s": "s"}


def _unit(col: str) -> str:
    from .export import unit_of
    if col in _UNITS:
        return _UNITS[col]
    if col.endswith(" [SI]"):
        return "SI"
    base = col.replace("_uncertainty_seeds", "").replace("_uncertainty", "")
    return unit_of(base)


def write_tables(study, cases, out: Path, status: dict, facts: dict) -> pd.DataFrame:
    """``study.csv``, ``study.xlsx`` and ``plots/`` from what the case folders hold now
    (``facts``: :func:`case_facts`)."""
    from .export import write_table
    df = pd.DataFrame(study_rows(study, cases, out, status, facts))
    write_table(df, out / "study.csv", out / "study.xlsx", "Study", _unit)
    _plots(study, cases, df, out / "plots")
    return df


def _plots(study, cases, df, out: Path):
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from .export import write_atomic
    inputs = list(dict.fromkeys(k for c in cases for k in c.inputs))
    if not inputs or df.empty:
        return
    out.mkdir(parents=True, exist_ok=True)
    ref = study.reference or cases[0].name
    for q in study.outputs:
        if q not in df or not np.isfinite(pd.to_numeric(df[q], errors="coerce")).any():
            continue
        fig, axes = plt.subplots(1, len(inputs), figsize=(4.5 * len(inputs), 4), squeeze=False)
        for ax, path in zip(axes[0], inputs):
            x = pd.to_numeric(df.get(f"{path} [SI]"), errors="coerce")
            labels = None
            if not np.isfinite(x).any():   # a value without one number (a composition): its texts in case order
                text = [c.inputs.get(path) for c in cases]
                labels = list(dict.fromkeys(t for t in text if t is not None))
                x = pd.Series([labels.index(t) if t in labels else np.nan for t in text], dtype=float)
            y = pd.to_numeric(df[q], errors="coerce")
            e = pd.to_numeric(df.get(f"{q}_uncertainty"), errors="coerce")
            # the cases that vary this input, and the reference (listed cases varying another
            # input one at a time keep this one at the plant's value: not on this panel)
            shown = np.array([path in c.inputs or c.name == ref for c in cases])
            ok = np.isfinite(x) & np.isfinite(y) & shown
            ax.errorbar(x[ok], y[ok], yerr=np.where(np.isfinite(e[ok]), e[ok], 0.0), fmt="o", capsize=3)
            if labels is not None:
                ax.set_xticks(range(len(labels)), labels, rotation=15, fontsize=8)
            ax.set_xlabel(path if labels is not None else f"{path} [SI]")
            ax.set_ylabel(q)
        fig.suptitle(f"{study.name}: {q}")
        fig.tight_layout()
        path = out / f"{q.replace('.', '_')}.png"
        write_atomic(path, lambda p: fig.savefig(p, dpi=100))
        plt.close(fig)

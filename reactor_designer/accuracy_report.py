"""An accuracy ladder's rungs against its reference: errors, noise, the verdict, the files.

Quantities (``QUANTITIES``; each where both the rung and the reference have it):

* ``pressure_drop_Pa``, ``bed_height_m``, ``gas_temperature_K``, ``solids_temperature_K``:
  the time averages of ``summary.json``;
* ``axial_profile``: the axial solids-fraction profile, as one number: the L2 norm of the
  rung's profile minus the reference's (the rung's interpolated onto the reference's layer
  heights) over the L2 norm of the reference's;
* ``flue_<species>``: the outflow's dry mole fraction of each species above 0.1 %.

Per rung and quantity q, in ``accuracy.csv``: ``q`` (the rung's value; for the profile its
L2 error), ``q_error`` (relative to the reference, signed), ``q_uncertainty`` (the 95 %
half-widths of the rung's and the reference's time averages, batch means, combined as
sqrt(u^2 + u_ref^2), relative to the reference; for the profile the same per layer, in the
same norm), ``q_within_noise`` (|error| <= uncertainty: a difference the run cannot tell from
noise). ``worst_error_ratio`` is the largest |error| over its tolerance, ``pareto`` marks the
rungs no other rung beats in both wall time and worst_error_ratio.

**Verdict**: the cheapest finished rung (wall time) whose |error| is within the tolerance
of every quantity that has one, with its speed-up over the reference, and the quantities
whose noise exceeds their tolerance (``unresolved``: within it, but not shown to be). **Flags**: a knob whose
finer rung lies further from the reference than its coarser one by more than the noise (the
knob did not converge as refined); a dt rung whose mean step did not grow (the limit did not
bite); a quantity whose noise alone exceeds its tolerance.
"""
from __future__ import annotations

import datetime
import json
import math
import os
from pathlib import Path

import numpy as np

__all__ = ["QUANTITIES", "DEFAULT_TOLERANCE", "tolerances", "run_quantities", "run_wall_s", "read_reference",
           "write_reference", "rung_errors", "report"]

SCALARS = ("pressure_drop_Pa", "bed_height_m", "gas_temperature_K", "solids_temperature_K")
QUANTITIES = SCALARS + ("axial_profile", "flue_<species>")
#: relative tolerances of the verdict (``--tolerance Q=REL``; ``flue`` for every species)
DEFAULT_TOLERANCE = {"pressure_drop_Pa": 0.05, "bed_height_m": 0.05, "axial_profile": 0.10,
                     "gas_temperature_K": 0.01, "solids_temperature_K": 0.01, "flue": 0.10}
FLUE_MIN = 1e-3
REFERENCE_FORMAT = 1


def tolerances(given: dict | None) -> dict:
    """The default tolerances updated by ``given`` (quantity -> relative tolerance > 0)."""
    from .accuracy import AccuracyError
    tol = dict(DEFAULT_TOLERANCE)
    known = set(SCALARS) | {"axial_profile", "flue"}
    for q, v in (given or {}).items():
        if q not in known and not q.startswith("flue_"):
            raise AccuracyError(f"--tolerance {q}: not a quantity (quantities: {', '.join(sorted(known))}, flue_<species>)")
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise AccuracyError(f"--tolerance {q}={v!r}: must be a relative tolerance such as 0.05") from None
        if not (math.isfinite(v) and v > 0):
            raise AccuracyError(f"--tolerance {q}={v!r}: must be a positive relative tolerance such as 0.05")
        tol[q] = v
    return tol


def _tol(tol: dict, q: str):
    return tol.get(q, tol.get("flue") if q.startswith("flue_") else None)


def run_wall_s(run_dir) -> float | None:
    p = Path(run_dir) / "summary.json"
    if not p.is_file():
        return None
    return float(json.loads(p.read_text()).get("wall_time_s") or 0.0)


def _cost(t, w, first_s: float) -> tuple[float, float]:
    """(wall seconds per simulated second, fixed wall seconds) of a run's stepping: the slope
    of its wall-clock column from ``estimate.stepping_start`` on, and the intercept (what the
    start cost)."""
    from .estimate import stepping_start
    t, w = np.asarray(t, float), np.asarray(w, float)
    if len(t) < 2 or t[-1] <= 0:
        return (float(w[-1] / t[-1]) if len(t) and t[-1] > 0 else 0.0), 0.0
    k = stepping_start(t, first_s if first_s > 0 else t[-1])
    rate = float((w[-1] - w[k]) / (t[-1] - t[k])) if t[-1] > t[k] else float(w[-1] / t[-1])
    return max(rate, 0.0), max(float(w[-1] - rate * t[-1]), 0.0)


def run_quantities(run_dir) -> dict:
    """A finished run's quantities: ``{"scalars": {q: [value, half-width]}, "profile": {z_m,
    solids_fraction, uncertainty}, wall_time_s, simulated_time_s, mean_dt_s, n_parcels}``."""
    from .design import batch_means_half_width
    from .results import open_results, read_meta
    run_dir = Path(run_dir)
    s = json.loads((run_dir / "summary.json").read_text())
    unc = s.get("uncertainty", {})
    scalars = {q: [s[q], unc.get(q)] for q in SCALARS if isinstance(s.get(q), (int, float))}
    dry = s.get("flue_gas_dry_mole_fractions") or {}
    dry_u = (unc.get("flue_gas_dry_mole_fractions") or {})
    for sp, v in dry.items():
        if v is not None and v > FLUE_MIN:
            scalars[f"flue_{sp}"] = [v, dry_u.get(sp)]
    t0 = float(s["averaging_window_s"][0])
    with open_results(run_dir / "results.h5") as f:
        t = f["series/time_s"][...]
        rows = f["series/axial_solids_fraction"][: len(t)][t > t0 + 1e-9 * max(1.0, t0)]
        z = f["grid/z_m"][...]
        w = f["series/wall_time_s"][: len(t)]
        first_s = float(read_meta(f).get("output_interval_s") or 0.0)
    prof = [p["solids_fraction"] for p in s["axial_profile"]]
    steps = int(s.get("steps") or 0)
    rate, fixed = _cost(t, w, first_s)
    return {"plant": s.get("plant"), "scalars": scalars,
            "profile": {"z_m": [float(v) for v in z], "solids_fraction": [float(v) for v in prof],
                        "uncertainty": [batch_means_half_width(rows[:, k]) for k in range(rows.shape[1])]},
            "wall_time_s": float(s["wall_time_s"]), "simulated_time_s": float(s["simulated_time_s"]),
            "wall_per_sim_s": rate, "fixed_wall_s": fixed,
            "mean_dt_s": float(s["simulated_time_s"]) / steps if steps else None,
            "n_parcels": s.get("n_parcels"), "solids_model": s.get("solids_model")}


def write_reference(run_dir, path, command: str) -> Path:
    """A stored reference (JSON: data, never code) of a finished run, with the command that
    regenerates it."""
    from .export import write_json_atomic
    q = run_quantities(run_dir)
    q.update(format=REFERENCE_FORMAT, command=command,
             created=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
    return write_json_atomic(q, path)


def shipped_references() -> dict:
    """{plant name: file} of the stored references shipped in ``plants/references/``."""
    from .templates import PLANTS_DIR
    d = PLANTS_DIR / "references"
    return {f.stem: f for f in sorted(d.glob("*.json"))} if d.is_dir() else {}


def resolve_reference(path, plant_name: str) -> Path:
    """``--reference``: a stored reference file, or ``shipped`` for the one the project ships
    for the plant (``plants/references/<plant>.json``)."""
    from .accuracy import AccuracyError
    if str(path) != "shipped":
        return Path(path)
    have = shipped_references()
    if plant_name not in have:
        raise AccuracyError(f"--reference shipped: no stored reference is shipped for {plant_name!r} (shipped: "
                            f"{', '.join(have) or 'none'}); give a file written by --store-reference")
    return have[plant_name]


def read_reference(path) -> dict:
    from .accuracy import AccuracyError
    p = Path(path)
    try:
        ref = json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise AccuracyError(f"--reference: cannot read {str(p)!r}: {exc}") from None
    need = ("plant", "scalars", "profile", "wall_time_s", "simulated_time_s")
    missing = [k for k in need if k not in ref] if isinstance(ref, dict) else list(need)
    if missing or ref.get("format") != REFERENCE_FORMAT:
        raise AccuracyError(f"--reference: {str(p)!r} is not a stored reference of format {REFERENCE_FORMAT} "
                            f"(missing: {', '.join(missing) or 'format'}); write one with --store-reference")
    return ref


def _rel(num, den):
    return float(num) / abs(float(den)) if den not in (None, 0) and math.isfinite(float(den)) and float(den) != 0 else None


def _combine(u, u_ref):
    parts = [x for x in (u, u_ref) if x is not None and math.isfinite(x)]
    return math.sqrt(sum(x * x for x in parts)) if parts else None


def rung_errors(q: dict, ref: dict) -> dict:
    """{quantity: (value, relative error, relative uncertainty)} of a rung against the reference."""
    out = {}
    for name, (v, u) in q["scalars"].items():
        if name not in ref["scalars"]:
            continue
        v_ref, u_ref = ref["scalars"][name]
        err = _rel(v - v_ref, v_ref)
        if err is None:
            continue
        c = _combine(u, u_ref)
        out[name] = (v, err, _rel(c, v_ref) if c is not None else None)
    z_ref = np.asarray(ref["profile"]["z_m"], float)
    p_ref = np.asarray(ref["profile"]["solids_fraction"], float)
    p = np.interp(z_ref, np.asarray(q["profile"]["z_m"], float), np.asarray(q["profile"]["solids_fraction"], float))
    norm = float(np.sqrt(np.sum(p_ref ** 2)))
    if norm > 0:
        def unc(pr):
            return np.asarray([np.nan if x is None else x for x in pr["uncertainty"]], float)
        u2 = np.interp(z_ref, np.asarray(q["profile"]["z_m"], float), unc(q["profile"])) ** 2 + unc(ref["profile"]) ** 2
        u = float(np.sqrt(np.nansum(u2)) / norm) if np.isfinite(u2).any() else None
        err = float(np.sqrt(np.sum((p - p_ref) ** 2)) / norm)
        out["axial_profile"] = (err, err, u)
    return out


def _flags(rows: list, tol: dict, facts: dict) -> list:
    flags = []
    by_knob = {}
    for r in rows:
        if r["status"] == "done" and r["knob"] not in ("reference", "solids_model"):
            by_knob.setdefault(r["knob"], []).append(r)
    for knob, rs in by_knob.items():
        rs.sort(key=lambda r: r["factor"])
        for fine, coarse in zip(rs, rs[1:]):
            for q in fine["_errors"]:
                if q not in coarse["_errors"]:
                    continue
                e_f, u_f = abs(fine["_errors"][q][1]), fine["_errors"][q][2] or 0.0
                e_c = abs(coarse["_errors"][q][1])
                if e_f > e_c + u_f:
                    flags.append(f"{knob}: refining x{coarse['factor']:g} -> x{fine['factor']:g} moved {q} away "
                                 f"from the reference ({e_c:.3g} -> {e_f:.3g}, noise {u_f:.3g})")
    ref_dt = facts.get("ref_mean_dt_s")
    for r in rows:
        if r["knob"] == "dt" and r["status"] == "done" and ref_dt and r.get("mean_dt_s"):
            if r["mean_dt_s"] < 1.1 * ref_dt:
                flags.append(f"{r['rung']}: the mean step ({r['mean_dt_s'] * 1e3:.3g} ms) did not grow with dt_max "
                             f"(the reference's {ref_dt * 1e3:.3g} ms is limited by the gas or parcel travel, not dt_max)")
    noisy = {}
    for r in rows:
        for q, (_, _, u) in r.get("_errors", {}).items():
            t = _tol(tol, q)
            if t is not None and u is not None and u > t and r["rung"] != "reference":
                noisy.setdefault(q, []).append((r["rung"], u))
    for q, hits in noisy.items():
        us = [u for _, u in hits]
        flags.append(f"{q}: the noise ({min(us):.3g}-{max(us):.3g}) exceeds its tolerance ({_tol(tol, q):g}) at "
                     f"{', '.join(n for n, _ in hits)}: a longer averaging window would tell")
    return flags


def _pareto(rows: list) -> None:
    done = [r for r in rows if r["status"] == "done" and r.get("worst_error_ratio") is not None]
    for r in rows:
        r["pareto"] = False
    for r in done:
        r["pareto"] = not any(o is not r and o["wall_time_s"] <= r["wall_time_s"]
                              and o["worst_error_ratio"] <= r["worst_error_ratio"]
                              and (o["wall_time_s"] < r["wall_time_s"] or o["worst_error_ratio"] < r["worst_error_ratio"])
                              for o in done)


def report(out: Path, plant: str, ref_rung, rungs, status: dict, skipped: list, tol: dict, stored, facts: dict,
           forecasts: dict) -> dict:
    """Rows, verdict and flags; writes ``accuracy.csv``, ``accuracy.png``, ``verdict.json``."""
    import pandas as pd

    from .export import write_json_atomic
    out = Path(out)
    ref_q = stored if stored is not None else run_quantities(out / ref_rung.name)
    facts["ref_mean_dt_s"] = ref_q.get("mean_dt_s")
    ref_wall = float(ref_q["wall_time_s"])
    rows = []
    reasons = {r.name: why for r, why in skipped}
    listed = ([] if stored is not None else [ref_rung]) + list(rungs)
    listed += [r for r, _ in skipped if r.name not in {x.name for x in listed}]
    for r in listed:
        st = status.get(r.name, {})
        row = {"rung": r.name, "knob": r.knob, "factor": r.factor, "value": r.value,
               "status": st.get("status", "skipped" if r.name in reasons else "not run"),
               "note": st.get("error") or reasons.get(r.name, ""), "forecast_wall_time_s": forecasts.get(r.name)}
        if row["status"] == "done":
            q = run_quantities(out / r.name)
            errs = rung_errors(q, ref_q)
            row.update(wall_time_s=q["wall_time_s"], wall_per_sim_s=q["wall_time_s"] / max(q["simulated_time_s"], 1e-12),
                       simulated_time_s=q["simulated_time_s"], mean_dt_s=q["mean_dt_s"], n_parcels=q["n_parcels"],
                       speedup=(ref_wall / ref_q["simulated_time_s"]) / (q["wall_time_s"] / q["simulated_time_s"])
                       if q["wall_time_s"] > 0 else None)
            ratios = []
            for name, (v, e, u) in errs.items():
                row[name] = v
                row[f"{name}_error"] = e
                row[f"{name}_uncertainty"] = u
                row[f"{name}_within_noise"] = bool(u is not None and abs(e) <= u)
                t = _tol(tol, name)
                if t is not None:
                    ratios.append(abs(e) / t)
            row["worst_error_ratio"] = max(ratios) if ratios else None
            row["within_tolerance"] = bool(ratios) and max(ratios) <= 1.0
            row["_errors"] = errs
        rows.append(row)
    _pareto(rows)
    flags = _flags(rows, tol, facts)
    cands = [r for r in rows if r["status"] == "done" and r["rung"] != "reference" and r.get("within_tolerance")]
    best = min(cands, key=lambda r: r["wall_time_s"]) if cands else None
    # the verdict's quantities whose noise alone exceeds their tolerance: within it, not shown to be
    unresolved = [q for q, (_, _, u) in best["_errors"].items()
                  if u is not None and _tol(tol, q) is not None and u > _tol(tol, q)] if best else []
    verdict = {"plant": plant, "reference": "stored: " + str(stored.get("command", "")) if stored is not None else "reference",
               "reference_wall_time_s": ref_wall, "tolerance": tol,
               "rung": best["rung"] if best else None, "value": best["value"] if best else None,
               "speedup": (ref_wall / best["wall_time_s"] * (best["simulated_time_s"] / ref_q["simulated_time_s"])
                           if best else None),
               "unresolved": unresolved,
               "text": (f"{best['rung']} ({best['value']}) keeps every quantity within its tolerance at "
                        f"{ref_wall / best['wall_time_s'] * best['simulated_time_s'] / ref_q['simulated_time_s']:.3g}x "
                        "the reference's speed" + (f"; but the noise of {', '.join(unresolved)} exceeds the tolerance, "
                                                   "so a longer averaging window must confirm it" if unresolved else "")
                        if best else "no rung keeps every quantity within its tolerance: the reference stands"),
               "flags": flags}
    table = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
    df = pd.DataFrame(table)
    tmp = out / "accuracy.tmp.csv"
    df.to_csv(tmp, index=False)
    os.replace(tmp, out / "accuracy.csv")
    write_json_atomic(verdict, out / "verdict.json")
    _plot(rows, tol, out / "accuracy.png", plant)
    return {"table": table, "verdict": verdict, "flags": flags}


def _plot(rows: list, tol: dict, path: Path, plant: str) -> None:
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    done = [r for r in rows if r["status"] == "done" and r["rung"] != "reference"]
    qs = [q for q in dict.fromkeys(k for r in done for k in r.get("_errors", {}))]
    if not qs:
        qs = ["pressure_drop_Pa"]
    fig, axes = plt.subplots(1, len(qs), figsize=(4.2 * len(qs), 3.8), squeeze=False)
    marks = {"parcels": "o", "dt": "s", "cells": "^", "solids_model": "D"}
    for ax, q in zip(axes[0], qs):
        for knob in dict.fromkeys(r["knob"] for r in done):
            rs = sorted((r for r in done if r["knob"] == knob and q in r["_errors"]), key=lambda r: r["wall_time_s"])
            if not rs:
                continue
            x = [r["wall_time_s"] for r in rs]
            y = [abs(r["_errors"][q][1]) for r in rs]
            e = [r["_errors"][q][2] or 0.0 for r in rs]
            ax.errorbar(x, y, yerr=e, fmt=marks.get(knob, "o") + "-", capsize=3, label=knob)
        front = sorted((r for r in done if r.get("pareto") and q in r["_errors"]), key=lambda r: r["wall_time_s"])
        if front:
            ax.plot([r["wall_time_s"] for r in front], [abs(r["_errors"][q][1]) for r in front], "k*", ms=12,
                    mfc="none", label="Pareto front")
        t = _tol(tol, q)
        if t is not None:
            ax.axhline(t, color="grey", ls="--", lw=1, label="tolerance")
        walls = [r["wall_time_s"] for r in done if r["wall_time_s"] > 0]
        if walls and max(walls) > 20 * min(walls):
            ax.set_xscale("log")
        ax.set_ylim(bottom=0.0)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"|relative error| of {q}")
        ax.legend(fontsize=7)
    fig.suptitle(f"{plant}: accuracy against cost")
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, path)

"""Drag-law comparison (physics.md 6c, the MFiX-DEM study of the pseudo-2-D bubbling bed):
the same plant run under each drag law, and the numbers that tell the laws apart.

The runs are a study batch (``reactor_designer.study``): a study file written into
``DIR/study.yaml`` lists one case per law at the base velocity (named after the law) and,
for the superficial-velocity sweep, one per law and sweep velocity
(``<law>_at_<U in mm/s>mm_s``; the base velocity's case is shared). ``run_study`` runs
them into ``DIR/cases/`` on ``--workers`` processes, resumable like any study: the same
command again skips the finished cases and resumes the rest.

Per law (``DIR/comparison.csv``/``.xlsx``, one row each), from the base case's summary and
results file, over its averaging window:

* ``pressure_drop_Pa`` and ``pressure_drop_rows_Pa`` (the contract's two readings) with
  their batch-means 95 % half-widths, and the pressure drop's fluctuation;
* ``dominant_frequency_Hz``: the peak of the periodogram of ``pressure_drop_rows_Pa``
  (``design.dominant_frequency_Hz``), and ``frequency_resolution_Hz``, 1 / the window: a
  peak in the first bins is the window's trend, not a resolved bubbling frequency;
* at each height of the plant's ``monitors.cross_sections`` (6c: 15, 25, 35 mm), from the
  section's ``lateral_profile`` (``design_sections``): the time-averaged axial (vertical)
  particle velocity in the central third of the width and in the two columns of cells at
  the walls, and the section's mean granular temperature; the whole profiles in
  ``DIR/profiles.csv``;
* ``bed_height_m`` and ``bed_expansion``: the mean bed level over the initial bed height
  (``initial_bed.height``, the settled bed of the plant);
* ``lost_fraction``: the solids that left the domain over the whole run, over the initial
  inventory; the status of the run and the guard's retries (a law that made the run
  unstable shows here, not as a crash).

The sweep (``DIR/sweep.csv``/``.xlsx``): per law and superficial velocity, the lost
fraction, pressure drop and bed expansion. Plots: ``comparison.png`` (pressure drop and
dominant frequency per law), ``profiles.png`` (the axial particle velocity across the bed at
each height), ``sweep.png`` (lost fraction against velocity).
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

__all__ = ["DragComparisonError", "DEFAULT_SWEEP_M_S", "case_name", "comparison_cases", "drag_comparison",
           "report", "law_row", "lateral_summary"]

DEFAULT_SWEEP_M_S = (0.5, 0.7, 0.9, 1.2)       # physics.md 6c: 0.5 to 1.2 m/s, 0.9 the base
META = "drag_comparison_meta.json"
CASES = "cases"
STUDY = "study.yaml"


class DragComparisonError(ValueError):
    """A comparison that cannot be made: the message names the option or field and the value."""


def case_name(law: str, u_m_s: float, base_m_s: float) -> str:
    """The law's own name at the base velocity; ``<law>_at_<U>mm_s`` in the sweep."""
    if abs(u_m_s - base_m_s) <= 1e-9 * max(1.0, base_m_s):
        return law
    return f"{law}_at_{u_m_s * 1000:.0f}mm_s"


def comparison_cases(laws, base_m_s: float, sweep_m_s, sweep_laws, inlet: str) -> list[dict]:
    """The study's listed cases: each law at the base velocity, then each sweep law at each
    sweep velocity other than the base; ``{name, law, velocity_m_s, set}``."""
    cases = [{"name": law, "law": law, "velocity_m_s": base_m_s, "set": {"physics.drag.model": law}} for law in laws]
    for law in sweep_laws:
        for u in sweep_m_s:
            name = case_name(law, u, base_m_s)
            if name == law:
                if law not in laws:
                    cases.append({"name": law, "law": law, "velocity_m_s": base_m_s, "set": {"physics.drag.model": law}})
                continue
            cases.append({"name": name, "law": law, "velocity_m_s": float(u),
                          "set": {"physics.drag.model": law,
                                  f"gas_inlets.{inlet}.superficial_velocity": f"{u:.10g} m/s"}})
    names = [c["name"] for c in cases]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise DragComparisonError(f"--sweep: velocities closer than 1 mm/s give the same case twice ({', '.join(dup)})")
    return cases


# --------------------------------------------------------------------------- one law's row
def lateral_summary(profile) -> dict:
    """Of a section's ``lateral_profile``: the solids-fraction-weighted mean axial particle
    velocity of the central third of the columns (``centre``) and of the first and last
    column (``wall``), None where no solids passed."""
    def mean(rows):
        v = np.array([np.nan if r["solids_vertical_velocity_m_s"] is None else r["solids_vertical_velocity_m_s"]
                      for r in rows], dtype=float)
        w = np.array([r["solids_fraction"] or 0.0 for r in rows], dtype=float)
        ok = np.isfinite(v) & (w > 0)
        return float(np.sum(v[ok] * w[ok]) / np.sum(w[ok])) if ok.any() else None
    n = len(profile)
    if n == 0:
        return {"centre": None, "wall": None}
    a, b = n // 3, n - n // 3
    return {"centre": mean(profile[a:b] if b > a else profile), "wall": mean([profile[0], profile[-1]])}


def _height_key(z_m: float) -> str:
    return f"{z_m * 1000:.0f}mm"


def _series(results_path):
    from .results import open_results, read_meta, read_series
    with open_results(results_path) as f:
        return read_meta(f), read_series(f)


def lost_fraction(s) -> float | None:
    """Solids out of the domain over the whole run (``series/solids_out_kg``, net of what
    cyclones returned) over the first sample's inventory."""
    inv0 = float(s["solids_inventory_kg"][0]) if len(s["solids_inventory_kg"]) else 0.0
    if inv0 <= 0:
        return None
    return float(np.nansum(s["solids_out_kg"])) / inv0


def law_row(case_dir: Path, law: str, u_m_s: float, settled_height_m: float, weight_per_area_Pa: float,
            status: dict) -> tuple[dict, list[dict]]:
    """(the comparison row of one law's base case, its lateral profiles as rows)."""
    from .design import dominant_frequency_Hz
    row = {"drag_law": law, "superficial_velocity_m_s": u_m_s, "status": status.get("status", "pending"),
           "error": status.get("error")}
    sp = case_dir / "summary.json"
    if not sp.is_file():
        return row, []
    sm = json.loads(sp.read_text())
    unc = sm.get("uncertainty") or {}
    meta, s = _series(case_dir / "results.h5")
    t = s["time_s"]
    t0 = float(sm["averaging_window_s"][0])
    win = t > t0 + 1e-9 * max(1.0, t0)
    row.update({
        "pressure_drop_Pa": sm["pressure_drop_Pa"], "pressure_drop_Pa_uncertainty": unc.get("pressure_drop_Pa"),
        "pressure_drop_rows_Pa": sm["pressure_drop_rows_Pa"],
        "pressure_drop_rows_Pa_uncertainty": unc.get("pressure_drop_rows_Pa"),
        "pressure_drop_std_Pa": sm.get("pressure_drop_std_Pa"),
        "pressure_drop_to_weight": sm["pressure_drop_Pa"] / weight_per_area_Pa if weight_per_area_Pa > 0 else None,
        "dominant_frequency_Hz": dominant_frequency_Hz(t[win], s["pressure_drop_rows_Pa"][win]) if win.any() else None,
        # the spectrum's bin width: a peak in the first bin is a trend, not a resolved frequency
        "frequency_resolution_Hz": 1.0 / float(t[win][-1] - t[win][0]) if win.sum() > 1 else None,
        "bed_height_m": sm["bed_height_m"], "bed_height_m_uncertainty": unc.get("bed_height_m"),
        "bed_expansion": sm["bed_height_m"] / settled_height_m if settled_height_m > 0 else None,
        "lost_fraction": lost_fraction(s),
        "guard_retries": len(sm.get("guard_retries") or []),
        "pressure_unconverged_steps": sm.get("pressure_unconverged_steps"),
        "solids_mass_balance_relative_error": ((sm.get("mass_balance") or {}).get("solids") or {}).get("relative_error"),
        "averaging_window_s": f"{sm['averaging_window_s'][0]:.4g}-{sm['averaging_window_s'][1]:.4g}",
        "wall_time_s": sm.get("wall_time_s"), "n_parcels": sm.get("n_parcels")})
    profiles = []
    for sec in sm.get("cross_sections") or []:
        key = _height_key(sec["z_m"])
        lat = lateral_summary(sec.get("lateral_profile") or [])
        row[f"axial_particle_velocity_centre_{key}_m_s"] = lat["centre"]
        row[f"axial_particle_velocity_wall_{key}_m_s"] = lat["wall"]
        row[f"granular_temperature_{key}_m2_s2"] = sec.get("granular_temperature_mean_m2_s2")
        row[f"solids_fraction_{key}"] = sec.get("solids_fraction_mean")
        for p in sec.get("lateral_profile") or []:
            profiles.append({"drag_law": law, "section_z_m": sec["z_m"], "axis": sec.get("lateral_axis"), **p})
    return row, profiles


# --------------------------------------------------------------------------- the command
def _check_laws(laws, option: str) -> list[str]:
    from .schema import DRAG_MODELS
    laws = list(dict.fromkeys(laws))          # in order, once each
    bad = [x for x in laws if x not in DRAG_MODELS]
    if bad:
        raise DragComparisonError(f"{option}: {', '.join(repr(b) for b in bad)} not a drag law "
                                  f"(known: {', '.join(DRAG_MODELS)})")
    if not laws and option == "--models":
        raise DragComparisonError("--models: give at least one drag law")
    return laws


def _check_folder(out: Path, meta: dict):
    path = out / META
    keys = ("plant", "overrides", "laws", "sweep_laws", "sweep_m_s", "base_m_s")
    if path.exists():
        old = json.loads(path.read_text())
        if any(old.get(k) != meta[k] for k in keys):
            raise DragComparisonError(f"--out: {str(out)!r} holds a drag comparison with other settings "
                                      "(use another folder, or the same plant, --set, --models and --sweep)")
    elif out.exists() and any(out.iterdir()):
        raise DragComparisonError(f"--out: {str(out)!r} is not empty and holds no drag comparison")


def drag_comparison(plant_arg, out_dir, *, laws=None, sweep_m_s=None, sweep_laws=None, overrides=None,
                    end_time_s: float | None = None, inlet: str | None = None, workers: int | None = None,
                    progress: bool = False, echo=None, command: str | None = None) -> dict:
    """Run the comparison into ``out_dir`` (resumable) and write its tables and plots
    (module docstring); returns ``{"rows", "sweep", "failed"}``.

    ``laws``: default every law of the library (``schema.DRAG_MODELS``); ``sweep_m_s``: the
    sweep's superficial velocities (default :data:`DEFAULT_SWEEP_M_S`; empty: no sweep);
    ``sweep_laws``: default ``laws``; ``end_time_s``: each run's end time (``numerics.end_time``),
    averaged from a third of it on unless ``numerics.averaging_start`` is among the overrides."""
    import yaml

    from .export import write_json_atomic
    from .fluidization import FluidizationError, bed_facts
    from .schema import DRAG_MODELS
    from .study import StudyError, override_text, run_study
    from .templates import PlantError, load_plant
    echo = echo or (lambda m: None)
    overrides = dict(overrides or {})
    if end_time_s is not None:
        if not (math.isfinite(end_time_s) and end_time_s > 0):
            raise DragComparisonError(f"--end-time: {end_time_s!r} must be a positive time")
        overrides["numerics.end_time"] = f"{end_time_s:.10g} s"
        overrides.setdefault("numerics.averaging_start", f"{end_time_s / 3:.10g} s")
    laws = _check_laws(list(DRAG_MODELS) if laws is None else laws, "--models")
    sweep = [float(u) for u in (DEFAULT_SWEEP_M_S if sweep_m_s is None else sweep_m_s)]
    if not all(math.isfinite(u) and u > 0 for u in sweep):
        raise DragComparisonError(f"--sweep: {sweep} must all be positive superficial velocities")
    sweep_laws = _check_laws(laws if sweep_laws is None else sweep_laws, "--sweep-models") if sweep else []
    try:
        plant = load_plant(plant_arg, overrides)
        facts = bed_facts(plant, inlet)
    except PlantError as exc:
        raise DragComparisonError("; ".join(str(p) for p in exc.problems)) from None
    except FluidizationError as exc:
        raise DragComparisonError(str(exc)) from None
    inlet_name = facts["inlet"]
    base = float(next(g for g in plant.gas_inlets if g.name == inlet_name).superficial_velocity)
    cases = comparison_cases(laws, base, sweep, sweep_laws, inlet_name)
    for c in cases:                 # every case's plant must validate before anything runs
        try:
            load_plant(plant_arg, overrides | c["set"])
        except PlantError as exc:
            raise DragComparisonError(f"case {c['name']}: " + "; ".join(str(p) for p in exc.problems)) from None
    out = Path(out_dir)
    plant_file = str(Path(plant.source).resolve()) if plant.source is not None else str(plant_arg)
    settled = _settled_height(plant, facts)
    meta = {"plant": plant.name, "plant_file": plant_file, "overrides": {k: str(x) for k, x in overrides.items()},
            "laws": laws, "sweep_laws": sweep_laws, "sweep_m_s": sweep, "base_m_s": base, "inlet": inlet_name,
            "settled_height_m": settled, "area_m2": facts["area_m2"], "gravity_m_s2": facts["gravity_m_s2"],
            "gas_density_kg_m3": facts["gas_density_kg_m3"], "solids_density_kg_m3": facts["solids_density_kg_m3"],
            "cases": cases, "command": command}
    _check_folder(out, meta)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(meta, out / META)
    study = {"name": "drag_comparison", "description": f"{plant.name} under {len(laws)} drag laws",
             "plant": plant_file, "set": {k: override_text(v) for k, v in overrides.items()},
             "cases": [{"name": c["name"], "set": c["set"]} for c in cases],
             "outputs": ["pressure_drop_Pa", "pressure_drop_rows_Pa", "bed_height_m", "solids_inventory_kg"],
             "pictures": False}
    tmp = out / (STUDY + ".tmp")
    tmp.write_text(yaml.safe_dump(study, sort_keys=False))
    os.replace(tmp, out / STUDY)
    echo(f"{len(cases)} runs ({len(laws)} laws at {base:g} m/s"
         + (f"; sweep {', '.join(f'{u:g}' for u in sweep)} m/s for {len(sweep_laws)} laws" if sweep else "")
         + f") in {out / CASES}")
    try:
        status = run_study(out / STUDY, out / CASES, workers=workers, progress=progress,
                           warn=lambda m: echo(f"warning: {m}"))
    except StudyError as exc:
        raise DragComparisonError(str(exc)) from None
    res = report(out, status)
    return res


def _settled_height(plant, facts: dict) -> float:
    """The initial bed's height (m): given, or what its mass fills at its solids fraction."""
    bed = plant.initial_bed
    if bed.height is not None:
        return float(bed.height)
    return float(bed.mass) / (facts["solids_density_kg_m3"] * float(bed.solids_fraction) * facts["area_m2"])


def report(out_dir, status: dict | None = None) -> dict:
    """The tables and plots from the case folders as they are (finished or not)."""
    from .study import STATUS_NAME
    out = Path(out_dir)
    meta = json.loads((out / META).read_text())
    if status is None:
        sp = out / CASES / STATUS_NAME
        status = json.loads(sp.read_text()) if sp.is_file() else {}
    rows, profiles, sweep = [], [], []
    for c in meta["cases"]:
        d = out / CASES / c["name"]
        sm = json.loads((d / "summary.json").read_text()) if (d / "summary.json").is_file() else None
        weight = (sm["solids_inventory_kg"] * meta["gravity_m_s2"]
                  * (1 - meta["gas_density_kg_m3"] / meta["solids_density_kg_m3"]) / meta["area_m2"]) if sm else 0.0
        row, prof = law_row(d, c["law"], c["velocity_m_s"], meta["settled_height_m"], weight, status.get(c["name"], {}))
        row["weight_per_area_Pa"] = weight if sm else None
        if c["law"] in meta["laws"] and c["name"] == c["law"]:
            rows.append(row)
            profiles += prof
        if c["law"] in meta["sweep_laws"]:
            sweep.append({k: row.get(k) for k in ("drag_law", "superficial_velocity_m_s", "status", "lost_fraction",
                                                    "pressure_drop_Pa", "pressure_drop_Pa_uncertainty",
                                                    "bed_height_m", "bed_expansion", "guard_retries")})
    sweep.sort(key=lambda r: (meta["sweep_laws"].index(r["drag_law"]), r["superficial_velocity_m_s"]))
    _write_tables(out, rows, profiles, sweep)
    _write_plots(out, rows, profiles, sweep, meta)
    failed = [c["name"] for c in meta["cases"] if status.get(c["name"], {}).get("status") != "done"]
    return {"rows": rows, "profiles": profiles, "sweep": sweep, "failed": failed, "plant": meta["plant"]}


def _unit(col: str) -> str:
    from .export import unit_of
    special = {"drag_law": "-", "status": "-", "error": "-", "lost_fraction": "-", "bed_expansion": "-",
               "pressure_drop_to_weight": "-", "guard_retries": "-", "pressure_unconverged_steps": "-",
               "solids_mass_balance_relative_error": "-", "averaging_window_s": "s", "n_parcels": "-", "axis": "-"}
    if col in special:
        return special[col]
    return unit_of(col.replace("_uncertainty", ""))


def _write_tables(out: Path, rows, profiles, sweep):
    import pandas as pd

    from .export import write_table
    write_table(pd.DataFrame(rows), out / "comparison.csv", out / "comparison.xlsx", "Drag laws", _unit)
    write_table(pd.DataFrame(profiles), out / "profiles.csv", out / "profiles.xlsx", "Profiles", _unit)
    if sweep:
        write_table(pd.DataFrame(sweep), out / "sweep.csv", out / "sweep.xlsx", "Sweep", _unit)


def _write_plots(out: Path, rows, profiles, sweep, meta):
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from .export import write_atomic
    done = [r for r in rows if r.get("pressure_drop_Pa") is not None]
    if done:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
        x = np.arange(len(done))
        dp = [r["pressure_drop_Pa"] for r in done]
        hw = [r["pressure_drop_Pa_uncertainty"] or 0.0 for r in done]
        a1.bar(x - 0.2, dp, 0.4, yerr=hw, capsize=2, label="pressure_drop_Pa")
        a1.bar(x + 0.2, [r["pressure_drop_rows_Pa"] for r in done], 0.4,
               yerr=[r["pressure_drop_rows_Pa_uncertainty"] or 0.0 for r in done], capsize=2,
               label="pressure_drop_rows_Pa")
        w = [r["weight_per_area_Pa"] for r in done if r.get("weight_per_area_Pa")]
        if w:
            a1.axhline(float(np.mean(w)), color="k", lw=1, ls="--", label="bed weight / area")
        a1.set_ylabel("pressure drop [Pa]")
        a1.legend(fontsize=8, loc="lower right")
        a1.set_title(f"{meta['plant']}: drag laws at {meta['base_m_s']:g} m/s")
        a2.bar(x, [r["dominant_frequency_Hz"] or 0.0 for r in done], 0.6, color="C2")
        a2.set_ylabel("dominant frequency [Hz]")
        a2.set_xticks(x, [r["drag_law"] for r in done], rotation=45, ha="right", fontsize=8)
        fig.tight_layout()
        write_atomic(out / "comparison.png", lambda p: fig.savefig(p, dpi=110))
        plt.close(fig)
    heights = sorted({p["section_z_m"] for p in profiles})
    if heights:
        fig, axes = plt.subplots(1, len(heights), figsize=(4.0 * len(heights), 4.0), sharey=True, squeeze=False)
        colours = plt.get_cmap("tab20")      # 16 laws: distinct colours, not a 10-colour cycle twice
        for ax, z in zip(axes[0], heights):
            for k, law in enumerate(meta["laws"]):
                pts = [p for p in profiles if p["drag_law"] == law and p["section_z_m"] == z
                       and p["solids_vertical_velocity_m_s"] is not None]
                if pts:
                    ax.plot([1000 * p["position_m"] for p in pts], [p["solids_vertical_velocity_m_s"] for p in pts],
                            marker=".", lw=1, label=law, color=colours(k % 20), ls="-" if k < 10 else "--")
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.set_title(f"z = {1000 * z:.0f} mm")
            ax.set_xlabel("position across the bed [mm]")
        axes[0][0].set_ylabel("time-averaged axial particle velocity [m/s]")
        with_lines = [ax for ax in axes[0] if ax.get_legend_handles_labels()[0]]
        if with_lines:
            with_lines[0].legend(fontsize=7)
        fig.tight_layout()
        write_atomic(out / "profiles.png", lambda p: fig.savefig(p, dpi=110))
        plt.close(fig)
    if sweep:
        fig, ax = plt.subplots(figsize=(6.0, 4.0))
        for law in meta["sweep_laws"]:
            pts = [r for r in sweep if r["drag_law"] == law and r["lost_fraction"] is not None]
            if pts:
                ax.plot([r["superficial_velocity_m_s"] for r in pts], [100 * r["lost_fraction"] for r in pts],
                        marker="o", label=law)
        ax.set_xlabel("superficial velocity [m/s]")
        ax.set_ylabel("particles lost from the domain [%]")
        ax.set_title(f"{meta['plant']}: velocity sweep")
        ax.legend(fontsize=7)
        fig.tight_layout()
        write_atomic(out / "sweep.png", lambda p: fig.savefig(p, dpi=110))
        plt.close(fig)

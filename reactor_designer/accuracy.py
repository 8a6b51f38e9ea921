"""Accuracy-cost ladders: what a coarser run costs in accuracy and saves in time.

``run_ladder(plant, out)`` runs a plant once as the **reference** and then once per **rung**,
each rung changing one accuracy knob from the reference:

* ``parcels``: the parcel weight times 2, 4, 8 (fewer, heavier parcels: ``n_parcels`` divided,
  ``parcel_weight`` multiplied or ``parcel_diameter`` times the cube root, as the plant gives it);
* ``dt``: the time-step limit ``numerics.dt_max`` times 2, 4 (a knob that only bites where the
  reference's steps sit at its limit: each rung's mean step is in the table);
* ``cells``: the cell size times 1.5, 2 (``cells`` divided, or ``cell_size`` multiplied);
* ``solids_model``: every other solids model of this version (``solver.solids.MODELS``): DEM
  only where the parcels are real particles (weight 1).

Every rung keeps the reference's parcel capacity, so that the parcel and time-step rungs reuse
its compiled kernels (a kernel is compiled for a field size). The reference is the plant as
given (the finest rung), or a **stored reference** (``--reference FILE``, or ``--reference
shipped`` for the one shipped in ``plants/references/<plant>.json``; written by
``--store-reference``: a long fine run's headline numbers, axial profile and their
uncertainties, with the command that made it), so that a ladder need not afford it.

**Budget.** Rungs run cheapest first, each only if its forecast fits in what is left of the
budget (``budget_s``, wall seconds, the reference included: it runs first, whatever it
costs, unless it is stored); a rung that does not fit is skipped with its forecast. The forecast is the reference's fixed cost (loading, building,
compiling, the start-up, the report) plus the rung's steps (the reference's, fewer by the
factor for a dt rung where the reference's mean step sat at dt_max) times the cost of a step
of its parcels + cells: ``a + b (parcels + cells)`` fitted to the finished runs (from the
reference alone, proportional; each finished rung refines the fit, so a small grid's fixed
cost per step is learnt); a DEM rung adds its collision steps at ``DEM_NS_PER_COLLISION_STEP``
ns per particle, a CGHS rung of an MP-PIC reference ``CGHS_EXTRA_NS_PER_PARCEL_STEP`` per
parcel and step. Forecasts leave out compiling a new grid or model (minutes the first time,
nothing once cached).

A ladder folder is resumable: finished rungs are kept (``study.run_case``), a killed ladder
rerun with the same folder runs only what is left. ``accuracy_report`` turns the rungs into
``accuracy.csv``, ``accuracy.png`` and the verdict.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["AccuracyError", "Rung", "KNOBS", "FACTORS", "plan_rungs", "run_ladder", "DEM_NS_PER_COLLISION_STEP",
           "CGHS_EXTRA_NS_PER_PARCEL_STEP"]

KNOBS = ("parcels", "dt", "cells", "solids_model")
#: coarsening factors per knob (the reference is factor 1)
FACTORS = {"parcels": (2.0, 4.0, 8.0), "dt": (2.0, 4.0), "cells": (1.5, 2.0)}
#: DEM's cost per particle and collision step on 2 CPU cores, ns: ``bench --model dem`` on the
#: pseudo-2-D bed (9216 particles, linear contacts) measured 663 ns on 2026-12-21; a forecast
DEM_NS_PER_COLLISION_STEP = 700.0
#: CGHS's cost per parcel and gas step beyond MP-PIC's on 2 CPU cores, ns: ``bench`` on the
#: pseudo-2-D bed (9216 particles, 0.1 ms steps, one collision step each) measured 28.2 ms
#: a step under CGHS against 16.3 ms under MP-PIC on 2026-12-22
CGHS_EXTRA_NS_PER_PARCEL_STEP = 1300.0
LADDER_META = "accuracy.json"
REFERENCE = "reference"


class AccuracyError(Exception):
    """A ladder that cannot run (bad knob, budget, folder or reference); one line per problem."""


@dataclass
class Rung:
    """One run of the ladder: ``knob`` changed by ``factor`` from the reference (``value``
    says what that is in the plant's terms)."""
    name: str
    knob: str
    factor: float
    value: str
    overrides: dict = field(default_factory=dict)
    model: str | None = None


def _fmt(x: float) -> str:
    return f"{x:g}"


def _reference_facts(plant_arg, overrides: dict) -> dict:
    """What the knobs scale, read off the reference plant and its scene (nothing allocated)."""
    import numpy as np

    from solver.grid import build_geometry
    from solver.model import parcel_capacity
    from solver.parcels import seed_initial_beds

    from .build import build_scene
    from .checks import parcel_weight
    from .templates import load_plant
    plant = load_plant(plant_arg, overrides)
    scene = build_scene(plant)
    seed = seed_initial_beds(scene, build_geometry(scene), np.random.default_rng(scene.numerics.seed))
    n = plant.numerics
    return {"plant": plant, "scene": scene, "capacity": parcel_capacity(scene, seed), "n_parcels": len(seed["d"]),
            "cells": int(np.prod(scene.grid.shape)), "weight": parcel_weight(plant),
            "dt_max_s": float(n.dt_max), "model": plant.physics.solids_model,
            "solids_flow": bool(scene.solids_inlets or scene.solids_outlets),
            "d_mean_m": float(np.mean(seed["d"])) if len(seed["d"]) else None}


def _parcel_overrides(plant, f: float) -> tuple[dict, str]:
    n = plant.numerics
    if n.n_parcels is not None:
        k = max(1, int(round(n.n_parcels / f)))
        return {"numerics.n_parcels": k}, f"{k} parcels"
    if n.parcel_diameter is not None:
        d = n.parcel_diameter * f ** (1.0 / 3.0)
        return {"numerics.parcel_diameter": f"{d:.6g} m"}, f"parcel diameter {d * 1e3:.4g} mm"
    from .checks import parcel_weight
    w = (n.parcel_weight if n.parcel_weight is not None else parcel_weight(plant) or 1.0) * f
    return {"numerics.parcel_weight": round(w, 6)}, f"parcel weight {w:.4g}"


def _cell_overrides(plant, f: float) -> tuple[dict, str]:
    n = plant.numerics
    if n.cells is not None:
        cells = [max(1, int(round(c / f))) for c in n.cells]
        return {"numerics.cells": cells}, "cells " + " x ".join(map(str, cells))
    cs = [c * f for c in n.cell_size]
    return {"numerics.cell_size": [f"{c:.6g} m" for c in cs]}, "cell size " + " x ".join(f"{c * 100:.3g}" for c in cs) + " cm"


def plan_rungs(plant_arg, overrides: dict | None = None, knobs=KNOBS, factors: dict | None = None):
    """(reference rung, rungs, skipped [(rung, reason)], facts) for a plant."""
    from solver.solids import MODELS
    from solver.scene_physics import SOLIDS_MODELS
    overrides = dict(overrides or {})
    bad = [k for k in knobs if k not in KNOBS]
    if bad:
        raise AccuracyError(f"--knobs: {', '.join(bad)} is not a knob (knobs: {', '.join(KNOBS)})")
    unknown = [k for k in (factors or {}) if k not in FACTORS]
    if unknown:
        raise AccuracyError(f"--factors: {', '.join(unknown)} takes no factors (knobs with factors: "
                            f"{', '.join(FACTORS)})")
    factors = {**FACTORS, **(factors or {})}
    for k, fs in factors.items():
        if any(not (math.isfinite(f) and f > 1.0) for f in fs):
            raise AccuracyError(f"--factors {k}: {list(fs)} must all be coarsening factors above 1")
    facts = _reference_facts(plant_arg, overrides)
    plant = facts["plant"]
    base = {**overrides, "numerics.parcel_capacity": int(facts["capacity"])}
    ref = Rung(REFERENCE, "reference", 1.0, "the plant as given", dict(base), facts["model"])
    rungs, skipped = [], []
    for knob in knobs:
        if knob == "solids_model":
            for m in SOLIDS_MODELS:
                if m == facts["model"]:
                    continue
                r = Rung(f"model_{m}", knob, 1.0, f"solids model {m}", {**base, "physics.solids_model": m}, m)
                if m not in MODELS:
                    skipped.append((r, f"solids model {m} is not in this version (solver.solids.MODELS)"))
                elif m == "dem" and not (facts["weight"] is not None and abs(facts["weight"] - 1.0) < 1e-6):
                    skipped.append((r, f"DEM runs real particles: the reference's parcels hold "
                                       f"{facts['weight']:.4g} particles each (set numerics.parcel_weight=1)"))
                else:
                    rungs.append(r)
            continue
        for f in factors[knob]:
            name = f"{knob}_x{_fmt(f)}"
            if knob == "parcels":
                if facts["model"] == "dem":
                    skipped.append((Rung(name, knob, f, "coarser parcels"),
                                    "the reference runs DEM on real particles: coarser parcels are another "
                                    "solids model's rungs (set physics.solids_model=mppic)"))
                    continue
                ov, value = _parcel_overrides(plant, f)
            elif knob == "dt":
                dt = facts["dt_max_s"] * f
                ov, value = {"numerics.dt_max": f"{dt:.6g} s"}, f"dt_max {dt * 1e3:.4g} ms"
            else:
                ov, value = _cell_overrides(plant, f)
            rungs.append(Rung(name, knob, f, value, {**base, **ov}, facts["model"]))
    return ref, _valid(plant_arg, rungs, skipped), skipped, facts


def _valid(plant_arg, rungs: list, skipped: list) -> list:
    """The rungs whose plant passes validation; the others go to ``skipped`` with the first
    problem (a coarser rung can break a rule of the plant: a parcel larger than a cell)."""
    from .templates import PlantError, load_plant
    keep = []
    for r in rungs:
        try:
            load_plant(plant_arg, r.overrides)
        except PlantError as exc:
            skipped.append((r, f"invalid: {exc.problems[0] if exc.problems else exc}"))
            continue
        keep.append(r)
    return keep


def _cells(facts: dict, rung: Rung) -> float:
    return facts["cells"] / rung.factor ** 3 if rung.knob == "cells" else facts["cells"]


def _size(facts: dict, rung: Rung) -> float:
    """Parcels + cells of a rung as planned: what a step's work grows with."""
    n = facts["n_parcels"] / rung.factor if rung.knob == "parcels" else facts["n_parcels"]
    return n + _cells(facts, rung)


def step_cost_s(points: list, size: float) -> float:
    """Wall seconds of a step of ``size`` parcels + cells: ``a + b size`` fitted by least
    squares (a, b >= 0) to the finished runs' ``(size, seconds per step)``; from one size alone,
    proportional to it. A small grid pays a fixed cost per step (kernel launches) that a
    proportional forecast misses: the fit learns it from the second size on."""
    import numpy as np
    x = np.array([p[0] for p in points], float)
    y = np.array([p[1] for p in points], float)
    if len(np.unique(np.round(x))) < 2:
        return float(y.mean() / x.mean() * size)
    b, a = np.polyfit(x, y, 1)
    if b < 0:
        return float(y.mean())
    if a < 0:
        return float(np.sum(x * y) / np.sum(x * x) * size)
    return float(a + b * size)


def forecast_s(facts: dict, rung: Rung, end_time_s: float) -> float:
    """Wall seconds the rung is expected to take (see the module docstring): the reference's
    fixed cost plus its steps times the cost of a step of its size."""
    steps = end_time_s / facts["mean_dt_s"]
    if rung.knob == "dt" and facts["at_dt_limit"]:
        steps /= rung.factor
    w = facts["fixed_s"] + steps * step_cost_s(facts["cost_points"], _size(facts, rung))
    if rung.model == "dem" and facts["model"] != "dem":
        w += facts["n_parcels"] * end_time_s / _dem_step_s(facts) * DEM_NS_PER_COLLISION_STEP * 1e-9
    if rung.model == "cghs" and facts["model"] == "mppic":
        w += facts["n_parcels"] * steps * CGHS_EXTRA_NS_PER_PARCEL_STEP * 1e-9
    return w


def _cost_point(facts: dict, rung: Rung, q: dict):
    """(parcels + cells, wall seconds per step) of a finished run of the reference's model."""
    if rung.model != facts["model"] or not q.get("mean_dt_s") or not q.get("wall_per_sim_s"):
        return None
    return (float(q["n_parcels"] or facts["n_parcels"]) + _cells(facts, rung), q["wall_per_sim_s"] * q["mean_dt_s"])


def _dem_step_s(facts: dict) -> float:
    """DEM's collision step for the reference's particles (the smallest pair's contact time
    over ``steps_per_collision``), from the plant's ``dem`` section."""
    from solver.solids.contact_laws import hertz_collision_time, hertz_moduli, linear_collision_time
    scene = facts["scene"]
    p = scene.physics.dem
    mats = scene.materials
    rho = float(mats[0].density_kg_m3) if mats else 1000.0
    d = facts["d_mean_m"] or 1e-3
    m = rho * math.pi / 6.0 * d ** 3
    if p.contact == "hertz":
        y, _ = hertz_moduli(p.youngs_modulus_Pa or 1e8, p.poisson_ratio or 0.3)
        tc = hertz_collision_time(0.5 * m, 0.25 * d, y, p.reference_speed_m_s)
    else:
        tc = linear_collision_time(0.5 * m, p.k_n_N_m, p.e)
    return tc / float(p.steps_per_collision)


def _check_folder(out: Path, meta: dict):
    path = out / LADDER_META
    if out.exists() and not out.is_dir():
        raise AccuracyError(f"--out: {str(out)!r} is a file")
    if path.is_file():
        old = json.loads(path.read_text())
        if old.get("plant") != meta["plant"] or old.get("overrides") != meta["overrides"]:
            raise AccuracyError(f"--out: {str(out)!r} holds a ladder of {old.get('plant')!r} with other "
                                "settings (use another folder)")


def run_ladder(plant_arg, out_dir, *, budget_s: float = 3600.0, tolerance: dict | None = None,
               knobs=KNOBS, factors: dict | None = None, overrides: dict | None = None,
               end_time_s: float | None = None, reference_file=None, threads: int | None = None,
               echo=None) -> dict:
    """Run the ladder into ``out_dir`` and write its report; returns ``accuracy_report.report``'s
    result (``table``: one row per rung, ``verdict``, ``flags``)."""
    from . import accuracy_report as rep
    from .export import write_json_atomic
    from .study import run_case
    echo = echo or (lambda m: None)
    if not (budget_s is not None and math.isfinite(float(budget_s)) and float(budget_s) > 0):
        raise AccuracyError(f"--budget: {budget_s!r} must be a positive number of wall seconds")
    budget_s = float(budget_s)
    if threads is not None and int(threads) < 1:
        raise AccuracyError(f"--threads: {threads!r} must be >= 1")
    threads = int(threads) if threads is not None else max(1, os.cpu_count() or 1)
    tol = rep.tolerances(tolerance)
    out = Path(out_dir)
    ref, rungs, skipped, facts = plan_rungs(plant_arg, overrides, knobs, factors)
    plant = facts["plant"]
    end = float(end_time_s) if end_time_s is not None else float(plant.numerics.end_time)
    if not (end > 0 and math.isfinite(end)):
        raise AccuracyError(f"--end-time: {end_time_s!r} must be a positive number of seconds")
    if reference_file is not None:
        reference_file = rep.resolve_reference(reference_file, plant.name)
    stored = rep.read_reference(reference_file) if reference_file is not None else None
    if stored is not None and stored.get("plant") != plant.name:
        raise AccuracyError(f"--reference: {str(reference_file)!r} is a reference of {stored.get('plant')!r}, "
                            f"not {plant.name!r}")
    plant_file = str(plant.source) if plant.source is not None else str(plant_arg)
    meta = {"plant": plant.name, "plant_file": plant_file, "overrides": {k: str(v) for k, v in (overrides or {}).items()},
            "end_time_s": end, "budget_s": budget_s, "reference_file": str(reference_file) if reference_file else None,
            "rungs": [{"name": r.name, "knob": r.knob, "factor": r.factor, "value": r.value,
                       "overrides": {k: (v if isinstance(v, (int, float, list)) else str(v)) for k, v in r.overrides.items()}}
                      for r in [ref, *rungs]],
            "skipped_by_plan": [{"name": r.name, "reason": why} for r, why in skipped]}
    _check_folder(out, meta)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(meta, out / LADDER_META)
    status = {}

    def run(rung: Rung) -> dict:
        echo(f"rung {rung.name} ({rung.value}) ...")
        t0 = time.time()
        r = run_case({"name": rung.name, "dir": str(out / rung.name), "plant": plant_file,
                      "overrides": rung.overrides, "end_time_s": end, "seed": None, "replicates": 1,
                      "threads": threads, "pictures": False})
        r["elapsed_s"] = time.time() - t0
        echo(f"rung {rung.name}: {r['status']}" + (f" ({r['error']})" if r["error"] else "")
             + f", {r['elapsed_s']:.0f} s")
        return r

    def elapsed(name: str) -> float:
        """What a rung cost this ladder: its whole run (loading to report) when it ran now, its
        recorded wall time when an earlier, killed ladder finished it."""
        st = status[name]
        return st["elapsed_s"] if not st.get("skipped") else (rep.run_wall_s(out / name) or 0.0)

    def spent() -> float:
        return sum(elapsed(name) for name, st in status.items() if st.get("status") == "done")

    if stored is None:
        status[REFERENCE] = run(ref)
        if status[REFERENCE]["status"] != "done":
            raise AccuracyError(f"the reference run {status[REFERENCE]['status']}: {status[REFERENCE]['error']} "
                                f"(see {out / REFERENCE})")
        base = rep.run_quantities(out / REFERENCE)
        # the fixed cost as a whole run pays it: loading, building, compiling, the report
        base["fixed_wall_s"] += max(elapsed(REFERENCE) - base["wall_time_s"], 0.0)
    else:
        base = stored
    facts["fixed_s"] = base.get("fixed_wall_s", 0.0)
    facts["mean_dt_s"] = base.get("mean_dt_s") or facts["dt_max_s"]
    facts["at_dt_limit"] = facts["mean_dt_s"] >= 0.8 * facts["dt_max_s"]
    ref_q = dict(base, wall_per_sim_s=base.get("wall_per_sim_s", base["wall_time_s"] / max(base["simulated_time_s"], 1e-12)))
    facts["cost_points"] = [_cost_point(facts, ref, ref_q)]
    forecasts = {}
    todo = list(rungs)
    while todo:
        for name, st in status.items():      # every finished rung of the reference's model teaches the fit
            if st.get("status") == "done" and name != REFERENCE and not st.get("_costed"):
                pt = _cost_point(facts, next(x for x in rungs if x.name == name), rep.run_quantities(out / name))
                if pt is not None:
                    facts["cost_points"].append(pt)
                st["_costed"] = True
        for r in todo:
            forecasts[r.name] = forecast_s(facts, r, end)
        todo.sort(key=lambda r: forecasts[r.name])
        r = todo.pop(0)
        left = budget_s - spent()
        if (out / r.name / "summary.json").is_file() or forecasts[r.name] <= left:
            status[r.name] = run(r)
        else:
            skipped.append((r, f"forecast {forecasts[r.name]:.0f} s, {max(left, 0.0):.0f} s of the "
                               f"{budget_s:.0f} s budget left"))
            echo(f"rung {r.name}: skipped ({skipped[-1][1]})")
    return rep.report(out, plant.name, ref, rungs, status, skipped, tol, stored, facts, forecasts)

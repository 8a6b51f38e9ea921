"""Solver throughput: whole steps (deposit, gas solve, parcels) per parcel, in ns.

The default case is a closed bubbling bed: a square box of 1 cm cells, twice as tall as
wide, 0.5 mm glass beads (2500 kg/m^3) filling the lower half at solids fraction 0.55, air
blown through the whole bottom at 3 u_mf (0.57 m/s; u_mf 0.19 m/s, Wen & Yu) and a pressure
outlet on top. The box is sized so that there are about 10 parcels per cell of the grid
(n_cells = N / 10). ``plant=`` runs a plant's geometry and physics instead, with
``numerics.n_parcels`` set to each N; ``compare_effects=True`` (with a plant) runs each N
twice, cold flow (``physics.effects: []``) and with the plant's own effects (the FCC
regenerator's species, heat transfer and coke burn; ``species`` and ``heat_transfer`` for a
cold-flow plant: ``compared_effects``), so that the table shows what they cost per
parcel-step.

Timing: ``warmup`` steps first (kernel compilation, the bed starting to move), then
``repeats`` timings of ``steps`` whole steps each (``model.step`` + ``model.stable_dt``),
pressure solved to the scene's relative tolerance (1e-8 by default, stated in the table);
the figure is the median over repeats of wall / (steps * parcels). Then ``steps`` more
steps with a ``solver.phase_timer.PhaseTimer`` give the share of each phase of the step
(deposit, gas predictor, pressure solve, solid stress, parcel push, packing solve and
correction, effects, sort), printed under each row.

Each row also gives the memory of the model's Taichi fields per parcel of capacity and per
grid cell (``solver.memory``) and, with ``floor=True`` (the default), the **floor** measured
by the same timing on the same machine at the row's parcels per cell
(``solver.floor``: sorted parcels, trilinear deposit, solid stress on the grid, trilinear
interpolation, semi-implicit push, wall reflection, nothing else), and the row as a multiple
of it (``x_floor``). With two sizes or more, ``scaling_exponent`` fits log(cost of a step)
against log(parcels): 1 is linear.
"""
from __future__ import annotations

import math
import statistics
import time

from solver.solids import MODELS  # the solids models that run (no Taichi import)

__all__ = ["bubbling_box_scene", "bench_one", "bench", "format_table", "format_phases", "scaling_exponent", "MODELS"]

D_P = 500e-6
RHO_P = 2500.0
U_MF = 0.19
CELL = 0.01


def bubbling_box_scene(n_parcels: int, parcels_per_cell: float = 10.0, pressure_tolerance: float = 1e-8,
                       seed: int = 0):
    """The closed bubbling bed for ``n_parcels`` (about ``parcels_per_cell`` per grid cell)."""
    from solver.scene import (Box, GasInlet, GasOutlet, GasProperties, Grid, InitialBed, Numerics,
                              PatchLocation, Physics, Scene, SolidsMaterial, Vessel)
    n_cells = max(8.0, n_parcels / parcels_per_cell)
    nx = max(2, round((n_cells / 2.0) ** (1.0 / 3.0)))
    nz = max(4, round(n_cells / nx ** 2))
    lx, lz = nx * CELL, nz * CELL
    gas = GasProperties(temperature_K=293.15)
    p_out = 101325.0
    eps_bed = 0.55
    h_bed = 0.5 * lz
    p_in = p_out + eps_bed * RHO_P * 9.80665 * h_bed
    rho_in = p_in / (gas.specific_gas_constant * gas.temperature_K)
    mdot = 3.0 * U_MF * lx * lx * rho_in
    inlet = GasInlet("bottom", PatchLocation(2, -1, (0.0, 0.0, 0.0), "all"), mdot, 293.15)
    outlet = GasOutlet("top", PatchLocation(2, 1, (0.0, 0.0, lz), "all"), p_out)
    return Scene(
        grid=Grid(origin=(-lx / 2, -lx / 2, 0.0), cell_size=(CELL, CELL, CELL), shape=(nx, nx, nz)),
        vessel=Vessel((Box((-lx / 2, -lx / 2, 0.0), (lx / 2, lx / 2, lz)),)),
        gas=gas, gas_inlets=(inlet,), outlets=(outlet,),
        materials=(SolidsMaterial("glass", RHO_P, (D_P,)),),
        initial_beds=(InitialBed("glass", 0.0, h_bed, eps_bed),),
        physics=Physics(), name=f"bench_box_{nx}x{nx}x{nz}",
        numerics=Numerics(end_time_s=10.0, dt_max_s=2e-3, n_parcels=int(n_parcels),
                          pressure_tolerance=pressure_tolerance, seed=seed))


#: the effects ``compare_effects`` sets against cold flow for a plant that has none
HEAT_AND_SPECIES = ("species", "heat_transfer")


def compared_effects(plant, overrides=None) -> tuple[str, ...]:
    """The effects ``compare_effects`` times against cold flow: the plant's own
    ``physics.effects`` (with ``overrides``), or ``HEAT_AND_SPECIES`` where it has none."""
    from .templates import load_plant
    own = tuple(load_plant(plant, dict(overrides or {})).physics.effects)
    return own or HEAT_AND_SPECIES


def _plant_scene(plant, n_parcels, effects=None, overrides=None, model=None):
    from .build import build_scene
    from .templates import load_plant
    sets = dict(overrides or {})
    sets["numerics.n_parcels"] = int(n_parcels)
    if model is not None:
        sets["physics.solids_model"] = model
    if effects is not None:
        sets["physics.effects"] = list(effects)
    return build_scene(load_plant(plant, sets))


def bench_one(n_parcels: int, steps: int = 20, warmup: int = 10, repeats: int = 3, plant=None,
              pressure_tolerance: float = 1e-8, effects=None, overrides=None, model: str = "mppic") -> dict:
    """One row; ``effects`` (with a plant) replaces the plant's ``physics.effects``, ``overrides``
    (with a plant) are ``--set`` values (``{"numerics.cell_size": "10 cm"}``); ``model`` the
    solids model (with a plant: its ``physics.solids_model``)."""
    from solver.memory import field_bytes
    from solver.model import Model
    from solver.phase_timer import PhaseTimer
    scene = (_plant_scene(plant, n_parcels, effects, overrides, model) if plant
             else bubbling_box_scene(n_parcels, pressure_tolerance=pressure_tolerance))
    model = Model(scene)
    model.initialize()
    memory = field_bytes(model)
    dt = model.dt_s
    t0 = time.perf_counter()
    for _ in range(warmup):
        r = model.step(dt)
        dt = model.stable_dt(r)
    if warmup:
        # the periodic sort (every sort_interval_steps) compiles at its first call: not in a
        # timing; nor the close-pack projection's descent, which a settled bed seldom needs
        model.parcels.compact_and_sort()
        if getattr(model.solids, "projection", None) is not None:
            model.solids.projection.load_kernels()
    warm_s = time.perf_counter() - t0
    per = []
    iters = []
    pack_iters = []
    rounds = []
    packing = getattr(model.solids, "packing", None)
    projection = getattr(model.solids, "projection", None)
    dts = []
    limits = []         # what set each timed step's dt (Model.stable_dt)
    walls = []
    cs0 = getattr(model.solids, "collision_steps", None)     # DEM: collision steps sub-cycled
    # the phases are timed on the first repeat's own steps, replayed from this state after the
    # timed repeats: timed after them instead, they would describe a later state of the bed
    # (past the fresh bed's steps, a bubbling bed's packing solve takes 5-10 x the iterations)
    replay, replay_dt = model.state(), dt
    timed_from = model.step_count
    for _ in range(repeats):
        ps = 0
        t0 = time.perf_counter()
        for _ in range(steps):
            n = model.parcels.n
            limits.append(model.dt_limit)
            r = model.step(dt)
            dts.append(r.dt_s)
            dt = model.stable_dt(r)
            ps += n
            iters.append(r.pressure_iterations)
            if packing is not None:
                pack_iters.append(packing.last_iterations)
            if projection is not None:
                rounds.append(projection.last_rounds)
        walls.append(time.perf_counter() - t0)
        per.append(walls[-1] * 1e9 / ps)
    sub = {}
    if cs0 is not None:
        cs = model.solids.collision_steps - cs0
        sub = {"collision_steps_per_step": cs / (steps * repeats),
               "ns_per_collision_step": sum(walls) * 1e9 / (cs * model.parcels.n) if cs else float("nan")}
    # the shares of the phases, in a pass of their own (the timer syncs around each phase)
    # over the first repeat's steps again
    final_dt, final_n = dt, model.parcels.n        # the timed repeats' end, for the row
    model.load_state(replay)
    dt = replay_dt
    del replay
    timer = PhaseTimer()
    model.phase_timer = timer
    phases_from = model.step_count
    for _ in range(steps):
        r = model.step(dt)
        dt = model.stable_dt(r)
    model.phase_timer = None
    # the steps (model step numbers, end excluded) of the headline figure and of the shares
    steps_timed = {"timed_steps": (timed_from, timed_from + steps * repeats), "phase_steps": (phases_from, model.step_count)}
    g = scene.grid
    return {"parcels": final_n, "cells": g.n_cells, "grid": "x".join(map(str, g.shape)),
            "parcels_per_cell": final_n / g.n_cells, "steps": steps, "repeats": repeats,
            "warmup_s": warm_s, "ns_per_parcel_step": statistics.median(per), "ns_min": min(per),
            "ns_max": max(per), "pressure_iterations": statistics.mean(iters),
            "packing_iterations": statistics.mean(pack_iters) if pack_iters else 0.0,
            "projection_rounds": statistics.mean(rounds) if rounds else 0.0,
            "pressure_tolerance": scene.numerics.pressure_tolerance,
            "ms_per_step": statistics.median(per) * final_n * 1e-6, "dt_s": final_dt,
            "mean_dt_ms": 1e3 * statistics.mean(dts),
            # what set most of the timed steps' dt (the model's limits: solver.simulation.DT_LIMITS)
            "dt_limit": max(sorted(set(limits)), key=limits.count),
            # wall seconds per simulated second at the timed steps' mean dt
            "wall_per_sim_s": statistics.median(walls) / (steps * statistics.mean(dts)),
            "effects": "+".join(scene.physics.effects) or "none",
            "bytes_per_parcel": memory["bytes_per_parcel"], "bytes_per_cell": memory["bytes_per_cell"],
            "phase_shares": timer.shares()} | steps_timed | sub


def bench(parcels=(100_000,), model: str = "mppic", plant=None, steps: int = 20, warmup: int = 10,
          repeats: int = 3, arch: str = "cpu", threads: int | None = None, pressure_tolerance: float = 1e-8,
          echo=None, compare_effects: bool = False, floor: bool = True, overrides=None) -> list[dict]:
    import solver.runtime
    if model not in MODELS:
        raise ValueError(f"--model: {model!r} is not available (available: {', '.join(MODELS)})")
    if compare_effects and not plant:
        raise ValueError("--compare-effects: needs --plant (the bubbling box has no gas tables)")
    if overrides and not plant:
        raise ValueError("--set: needs --plant (the bubbling box is fixed)")
    if model == "dem" and not plant:
        raise ValueError(f"--model {model}: needs --plant (the bubbling box's parcels hold thousands of "
                         "particles each; e.g. --plant bubbling_bed_pseudo2d --parcels 9240 for real particles)")
    memory = None
    if arch in ("gpu", "cuda"):
        from solver.memory import device_memory_GB
        memory = device_memory_GB(int(1.2 * max(parcels)) + 16, int(max(parcels) / 5))
    solver.runtime.init(arch, threads=threads, device_memory_GB=memory)
    rows = []
    for n in parcels:
        # the plant's effects as it is read at this size (its values are checked with it)
        variants = (((), compared_effects(plant, dict(overrides or {}, **{"numerics.n_parcels": int(n)})))
                    if compare_effects else (None,))
        for effects in variants:
            row = bench_one(int(n), steps, warmup, repeats, plant, pressure_tolerance, effects, overrides, model)
            row.update(model=model, arch=arch, threads=threads)
            if floor:
                if effects in (None, ()) or not rows or "floor_ns" not in rows[-1]:
                    from solver.floor import floor_ns_per_parcel_step
                    fl = floor_ns_per_parcel_step(row["parcels"], row["parcels_per_cell"], steps=steps,
                                                  repeats=repeats)
                    row["floor_ns"] = fl["ns_per_parcel_step"]
                else:
                    row["floor_ns"] = rows[-1]["floor_ns"]
                row["x_floor"] = row["ns_per_parcel_step"] / row["floor_ns"]
            rows.append(row)
            if echo:
                echo(format_table([row], header=not rows[:-1]))
                echo(format_phases(row))
        if compare_effects and echo:
            cold, hot = rows[-2]["ns_per_parcel_step"], rows[-1]["ns_per_parcel_step"]
            share = rows[-1]["phase_shares"].get("effects", 0.0)
            echo(f"  {rows[-1]['effects']} / cold flow: {hot / cold:.2f} x the cost per parcel-step; "
                 f"the effects phase {100 * share:.1f} % of the hot step: {effects_cost_ratio(rows[-1]):.2f} x "
                 "by its own time")
    if echo:
        expo = scaling_exponent(rows)
        if expo is not None:
            echo(f"  scaling exponent (log cost of a step vs log parcels, {len(rows)} rows): {expo:.3f}")
    return rows


def effects_cost_ratio(row) -> float:
    """The cost of a step with its effects over the same step without them, from the row's
    own phase shares: ``1 / (1 - effects share)``. The two timings of ``compare_effects`` run
    one after the other, minutes apart, and a VM's speed can swing more than the effects cost
    between them (the FCC at 10 cm: whole-step ratios 0.78-1.28 while the effects phase was
    18-20 % of the hot step); the share is timed within the hot row's own steps."""
    share = float(row["phase_shares"].get("effects", 0.0))
    return 1.0 / (1.0 - share) if share < 1.0 else float("inf")


def scaling_exponent(rows) -> float | None:
    """Least-squares slope of log(cost of a step) against log(parcels) over rows of one
    variant (the first effects set), or None with fewer than two sizes."""
    first = rows[0]["effects"] if rows else None
    pts = [(math.log(r["parcels"]), math.log(r["ns_per_parcel_step"] * r["parcels"]))
           for r in rows if r["effects"] == first]
    if len({x for x, _ in pts}) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)


def format_table(rows, header=True) -> str:
    cols = [("model", "{}"), ("effects", "{}"), ("parcels", "{:d}"), ("grid", "{}"), ("parcels_per_cell", "{:.1f}"),
            ("steps", "{:d}"), ("repeats", "{:d}"), ("pressure_iterations", "{:.1f}"),
            ("packing_iterations", "{:.1f}"), ("projection_rounds", "{:.2f}"), ("pressure_tolerance", "{:.0e}"), ("ms_per_step", "{:.1f}"), ("mean_dt_ms", "{:.3f}"), ("dt_limit", "{}"), ("wall_per_sim_s", "{:.1f}"), ("ns_min", "{:.1f}"),
            ("ns_max", "{:.1f}"), ("ns_per_parcel_step", "{:.1f}"), ("floor_ns", "{:.1f}"), ("x_floor", "{:.1f}"),
            ("bytes_per_parcel", "{:.0f}"), ("bytes_per_cell", "{:.0f}"),
            ("collision_steps_per_step", "{:.1f}"), ("ns_per_collision_step", "{:.1f}")]
    lines = []
    if header:
        short = {"pressure_iterations": "p_iters", "packing_iterations": "pack_iters",
                 "projection_rounds": "proj_rounds", "wall_per_sim_s": "wall/sim_s", "bytes_per_parcel": "B/parcel", "bytes_per_cell": "B/cell",
                 "collision_steps_per_step": "coll/step", "ns_per_collision_step": "ns/coll_step"}
        lines.append("  ".join(f"{short.get(c, c):>12}" for c, _ in cols))
    for r in rows:
        lines.append("  ".join(f"{(f.format(r[c]) if c in r else '-'):>12}" for c, f in cols))
    return "\n".join(lines)


def format_phases(row) -> str:
    """One line: the share of each phase of the step, in percent (phases under 0.05 % left out)."""
    parts = [f"{k} {100 * v:.1f}" for k, v in row["phase_shares"].items() if v >= 5e-4]
    where = ""
    if "phase_steps" in row:
        first, end = row["phase_steps"]
        where = f", steps {first}-{end - 1}"
    return f"  phases (% of the step, {row['parcels']} parcels{where}): " + ", ".join(parts)

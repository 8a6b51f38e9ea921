"""One run of a plant: validate, build, simulate with writers and checkpoints, summarize.

``run_plant`` is what ``reactor-designer run`` and ``reactor_designer.run`` call. Everything
that can be wrong with the input is checked before the output folder is created (a
:class:`RunError`, one line); the run then writes ``DIR/run.json`` (what ran: plant file,
overrides, seed, end time, provenance), ``DIR/results.h5`` (``reactor_designer.results``),
``DIR/checkpoints/checkpoint.h5`` (``reactor_designer.checkpoint``) and at the end
``DIR/summary.json`` and ``DIR/report.xlsx`` (both atomically).

Determinism: on one CPU thread a step is deterministic, the checkpoint holds the full
model state plus the next dt, the writer's counters and accumulators, and the output /
checkpoint times are absolute multiples of their intervals, so a resumed run takes the same
steps and writes the same rows as an unbroken one.
"""
from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import platform
import signal
import subprocess
import sys
from pathlib import Path

from . import __version__
from .checkpoint import checkpoint_path, has_checkpoint, read_checkpoint, write_checkpoint
from .recovery import Recovery
from .results import RESULTS_NAME, ResultsWriter
from .templates import ROOT, PlantError, load_plant

__all__ = ["RunError", "RunFailed", "RunInterrupted", "run_plant", "report_dir", "RUN_META"]

RUN_META = "run.json"
SAMPLES_PER_OUTPUT = 5          # time-series rows per plant output interval
SNAPSHOT_EVERY_OUTPUTS = 4      # parcel snapshots every 4 output intervals
CHECKPOINT_WALL_S = 600.0       # also checkpoint every 10 wall minutes


class RunError(Exception):
    """Bad input to a run: one line, exit 1, nothing written."""


class RunFailed(Exception):
    """A guard stopped the run; the summary (with ``failure``) was written."""

    def __init__(self, msg, summary):
        super().__init__(msg)
        self.summary = summary


class RunInterrupted(Exception):
    def __init__(self, msg, summary):
        super().__init__(msg)
        self.summary = summary


def _echo(msg: str):
    print(msg, file=sys.stderr, flush=True)


def _git_commit():
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except Exception:
        return None


def _provenance(plant, overrides, seed, end_time_s, arch, threads, init_from):
    return {
        "plant_file": str(plant.source) if plant.source is not None else None,
        "plant_resolved": json.loads(json.dumps(plant.raw, default=str)),
        "overrides": {k: str(v) for k, v in (overrides or {}).items()},
        "seed": seed, "end_time_s": end_time_s, "init_from": str(init_from) if init_from else None,
        "package_version": __version__, "git_commit": _git_commit(),
        "machine": {"node": platform.node(), "platform": platform.platform(), "processor": platform.machine(),
                    "cpu_count": os.cpu_count(), "python": platform.python_version(), "arch": arch,
                    "threads": threads},
        "start_time": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "argv": list(sys.argv),
    }


def _write_json(obj, path):
    from .export import write_json_atomic
    write_json_atomic(obj, path)


# --------------------------------------------------------------------------- set-up
def _load(plant, overrides):
    if isinstance(plant, (str, os.PathLike)):
        try:
            return load_plant(plant, overrides)
        except PlantError as exc:
            raise RunError("\n".join(str(p) for p in exc.problems)) from None
    if overrides:
        raise RunError("overrides: give them with the plant name, not with a loaded plant")
    return plant


def _scene_for(plant, end_time_s):
    from .build import build_scene
    try:
        scene = build_scene(plant)
    except PlantError as exc:
        raise RunError("\n".join(str(p) for p in exc.problems)) from None
    num = dataclasses.replace(scene.numerics, end_time_s=float(end_time_s))
    return dataclasses.replace(scene, numerics=num)


def _window(scene, end_time_s, warn):
    start = scene.numerics.averaging_start_s
    if start is not None and start < end_time_s:
        return float(start), "plant (numerics.averaging_start)"
    if start is not None:
        warn(f"warning: the run ends at {end_time_s:g} s, before the averaging window starts "
             f"(numerics.averaging_start = {start:g} s): averaging over the last half of the run")
    return 0.5 * end_time_s, "last half of the run"


def _bed_support(plant, warn) -> dict | None:
    """The support of the plant's bed by its drag law at its superficial velocity
    (``reactor_designer.bed_support``), kept for ``summary.json`` (``bed_support``). A law
    that holds no uniform bed there warns now, before the hours of a run. None where the
    plant has no bed, no bottom inlet or no gravity (nothing to say)."""
    from .bed_support import BedSupportError, describe, support
    try:
        res = support(plant)
    except BedSupportError:
        return None
    except Exception as exc:    # a diagnostic beside the run: it never stops one
        warn(f"warning: the bed's support by the drag was not evaluated ({exc.__class__.__name__}: {exc})")
        return None
    row = res["laws"][0]
    said = describe(row)
    if row["verdict"] == "over-supported":
        warn("warning: " + said)
    return {"drag_model": row["law"], "verdict": row["verdict"], "solids_fraction": row["solids_fraction"],
            "min_support": row["min_support"], "min_support_at": row["min_support_at"],
            "superficial_velocity_m_s": res["gas"]["superficial_velocity_m_s"],
            "temperature_K": res["gas"]["temperature_K"], "description": said}


def _make_model(scene, arch, threads):
    import solver.runtime
    from solver.model import Model
    from solver.scene import SceneError
    current = solver.runtime._state.get("arch")
    memory = None
    if str(arch).lower() in ("gpu", "cuda"):
        # Taichi's CUDA backend reserves a fixed pool (1 GB by default): size it from the scene
        from solver.memory import scene_device_memory_GB
        try:
            memory = scene_device_memory_GB(scene)
        except SceneError as exc:
            raise RunError(str(exc)) from None
    try:
        if not (threads is None and current is not None and current[0] == arch.lower()):
            solver.runtime.init(arch, threads=threads, device_memory_GB=memory)   # else: keep the process's Taichi
    except ValueError as exc:
        raise RunError(f"--arch: {exc}") from None
    try:
        return Model(scene)
    except SceneError as exc:
        raise RunError(str(exc)) from None


MODEL_PREFIXES = ("gas/", "parcels/", "clock/", "ledger/", "effects/", "monitors/")


def _model_arrays(arrays):
    return {k: v for k, v in arrays.items() if k.startswith(MODEL_PREFIXES)}


def _check_compatible(model, arrays, src):
    shape = tuple(model.scene.grid.shape)
    got = tuple(arrays["gas/p"].shape) if "gas/p" in arrays else None
    if got != shape:
        raise RunError(f"--init-from: {src} has a grid of {got} cells, this plant {shape}")
    n = len(arrays.get("parcels/d", ()))
    if n > model.parcels.capacity:
        raise RunError(f"--init-from: {src} holds {n} parcels, more than this plant's capacity "
                       f"({model.parcels.capacity}); use the same plant and numerics.n_parcels")


def _restore_rng(model, meta):
    rs = meta.get("rng_state")
    if rs is not None and hasattr(model, "rng"):
        model.rng.bit_generator.state = rs


# --------------------------------------------------------------------------- the run
class _Progress:
    def __init__(self, sim, enabled):
        self.sim = sim
        self.p = None
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
        self.p = Progress(TextColumn("{task.description}"), BarColumn(),
                          TextColumn("t {task.completed:.3f}/{task.total:.3f} s"), TimeElapsedColumn(),
                          TextColumn("ETA"), TimeRemainingColumn(),
                          TextColumn("{task.fields[parcels]} parcels, dt {task.fields[dt]}"),
                          console=Console(stderr=True), transient=False)
        self.task = self.p.add_task("run", total=sim.end_time_s, completed=sim.model.time_s,
                                    parcels=sim.model.parcels.n, dt="-")
        self.p.start()

    def update(self, sim):
        if self.p is not None:
            dt = sim.last_report.dt_s if sim.last_report else sim.model.dt_s
            self.p.update(self.task, completed=sim.model.time_s, parcels=sim.model.parcels.n, dt=f"{dt:.2e} s")

    def close(self):
        if self.p is not None:
            self.update(self.sim)
            self.p.stop()
            self.p = None


def _probe_set(plant, scene, model):
    """The plant's probes on this model's grid (a RunError naming a probe that reads no gas
    cell, before anything is written)."""
    from .probes import ProbeError, ProbeSet, resolve_probes
    if not plant.monitors.probes:
        return None
    sample_iv = min(scene.numerics.output_interval_s, scene.numerics.end_time_s) / SAMPLES_PER_OUTPUT
    try:
        resolved = resolve_probes(plant.monitors, scene.grid, model.geometry.fluid.astype(bool), sample_iv)
    except ProbeError as exc:
        raise RunError(str(exc)) from None
    rho_p = scene.materials[0].density_kg_m3 if scene.materials else 0.0
    return ProbeSet(resolved, rho_p)


def _simulate(out, plant_name, scene, model, run_meta, window_start, rule, resume_arrays, progress, warn,
              probes=None, cross_sections=(), pictures=True):
    from solver.simulation import (IterationInterval, Simulation, SimulationFailure, TimeInterval,
                                   WallTimeInterval)
    from .design import summarize
    from .export import write_report_xlsx

    num = scene.numerics
    end = num.end_time_s
    out_iv = min(num.output_interval_s, end)
    sample_iv = out_iv / SAMPLES_PER_OUTPUT
    ckpt_iv = num.checkpoint_interval_s or max(out_iv, end / 10)
    rho_p = scene.materials[0].density_kg_m3 if scene.materials else 0.0
    meta = {"plant": plant_name, "solids_model": scene.physics.solids_model, "drag_model": scene.physics.drag.model,
            "effects": list(scene.physics.effects), "end_time_s": end, "averaging_rule": rule,
            "solids_density_kg_m3": rho_p, "sample_interval_s": sample_iv, "output_interval_s": out_iv,
            "gravity_m_s2": abs(float(scene.physics.gravity[2])),
            "gas_density_kg_m3": scene.gas.density_kg_m3, "solids_flow": model.solids_flow is not None,
            "cross_section_heights_m": [float(z) for z in cross_sections]}
    res_path = out / RESULTS_NAME
    writer = ResultsWriter(res_path, model, meta, sample_iv, window_start, resume_state=resume_arrays, probes=probes)
    sim = Simulation(model, end)
    if resume_arrays is not None:
        sim.load_state(resume_arrays)
    ck_path = checkpoint_path(out)

    def checkpoint(s):
        writer.flush()
        arrays = dict(model.state())
        arrays.update(s.state())
        arrays.update(writer.state(s))
        meta_ck = {"time_s": model.time_s, "step": model.step_count, "plant": plant_name,
                   "rng_state": model.rng.bit_generator.state if hasattr(model, "rng") else None}
        write_checkpoint(ck_path, arrays, json.loads(json.dumps(meta_ck, default=int)))

    bar = _Progress(sim, progress)
    sim.add_callback("ledger", writer.on_step, IterationInterval(1))
    sim.add_callback("sample", writer.sample, TimeInterval(sample_iv), at_start=True)
    sim.add_callback("write", writer.flush, TimeInterval(out_iv), at_start=True)
    sim.add_callback("snapshot", writer.snapshot, TimeInterval(SNAPSHOT_EVERY_OUTPUTS * out_iv), at_start=True)
    if probes is not None:
        heat = next((e for e in model.effects if e.name == "heat_transfer"), None)
        for k, (pr, _, iv) in enumerate(probes.items):
            sim.add_callback(f"probe_{pr.name}", probes.sampler(k, heat), TimeInterval(iv), at_start=True)
    # a fresh run keeps its start too, so that a guard's retry always has a checkpoint to go back to
    sim.add_callback("checkpoint", checkpoint, TimeInterval(ckpt_iv), at_start=resume_arrays is None)
    sim.add_callback("checkpoint_wall", checkpoint, WallTimeInterval(CHECKPOINT_WALL_S))
    sim.add_callback("progress", bar.update, WallTimeInterval(0.25))

    def finish(s):
        if s.stop_reason == "end time" and (writer.rows + len(writer._buffer) == 0 or
                                            abs(writer._last_time() - model.time_s) > 1e-12):
            writer.sample(s)
        checkpoint(s)
    sim.add_callback("finish", finish, IterationInterval(10 ** 12), at_end=True)

    old = {}
    if hasattr(signal, "SIGTERM") and _main_thread():
        def handler(signum, frame):
            sim.stop("interrupted")
        for sig in (signal.SIGINT, signal.SIGTERM):
            old[sig] = signal.signal(sig, handler)
    failure = None
    recovery = Recovery(out, num.guard_retries, num.dt_min_s, warn)
    try:
        while True:
            try:
                sim.run()
                break
            except SimulationFailure as exc:
                plan = recovery.next_cap(exc, sim) if ck_path.exists() else None
                if plan is None:
                    writer.flush()       # the rows of the accepted steps stand
                    failure = recovery.failure(exc, ck_path)
                    break
                _go_back(ck_path, model, sim, writer)
                sim.limit_dt(*plan)
                recovery.record_retry(exc, model.time_s, *plan)
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        bar.close()
        writer.close()
    if recovery.events:
        run_meta["guard_retries"] = run_meta.get("guard_retries", []) + recovery.events
    if failure is not None:
        run_meta["failure"] = failure
    if sim.stop_reason == "interrupted":
        run_meta["interrupted"] = True
    else:
        run_meta.pop("interrupted", None)
    _write_json(run_meta, out / RUN_META)
    summary = summarize(res_path, run_meta)
    _write_json(summary, out / "summary.json")
    write_report_xlsx(summary, out / "report.xlsx", res_path)
    if summary.get("vortex", {}).get("profiles"):
        from .export import unit_of, write_table
        import pandas as pd
        write_table(pd.DataFrame(summary["vortex"]["profiles"]), out / "vortex_profiles.csv",
                    out / "vortex_profiles.xlsx", "vortex profiles", unit_of)
    for w in summary.get("warnings") or []:
        warn(f"warning: {w}")
    if pictures:
        from .export_plots import write_pictures
        write_pictures(summary, out, warn)
    if failure is not None:
        raise RunFailed(f"run stopped on a guard at step {failure['step']}, t = {failure['time_s']:.6g} s: "
                        f"{failure['what']} (summary written to {out}/summary.json)", summary)
    if sim.stop_reason == "interrupted":
        raise RunInterrupted(f"interrupted at t = {model.time_s:.6g} s; continue with "
                             f"`reactor-designer run {plant_name} --out {out} --resume`", summary)
    return summary


def _go_back(ck_path, model, sim, writer):
    """A guard's retry: model, clock, random state and results rows back to the checkpoint
    (the wall time spent since counts on)."""
    arrays, ck_meta = read_checkpoint(ck_path)
    wall_total = writer.wall_offset_s + sim.elapsed_wall_s
    model.load_state(_model_arrays(arrays))
    model.interphase.deposit()
    _restore_rng(model, ck_meta)
    sim.load_state(arrays)               # its rows are in the file: no start-of-run samples again
    writer.rewind(arrays)
    writer.wall_offset_s = wall_total       # the next run() call counts its elapsed time from 0


def _main_thread():
    import threading
    return threading.current_thread() is threading.main_thread()


def _fresh_dir_ok(out: Path):
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise RunError(f"--out: {str(out)!r} already exists and is not empty "
                       "(use --resume to continue a run there, or another folder)")


def _run_one(plant_arg, out: Path, end_time_s, overrides, seed, init_from, arch, threads, resume, progress, warn,
             pictures=True):
    """One run (fresh, resumed or initialised from another run)."""
    resume_arrays = None
    if resume:
        meta_path = out / RUN_META
        if not meta_path.is_file():
            raise RunError(f"--resume: {str(out)!r} holds no run (no {RUN_META})")
        if not has_checkpoint(out):
            raise RunError(f"--resume: {str(out)!r} has no checkpoint yet; start it again without --resume")
        run_meta = json.loads(meta_path.read_text())
        cfg = run_meta["config"]
        if end_time_s is not None and abs(float(end_time_s) - cfg["end_time_s"]) > 1e-12:
            raise RunError(f"--end-time: {end_time_s!r} differs from the run's ({cfg['end_time_s']}); "
                           "a resumed run keeps its end time")
        plant = _load(cfg["plant_file"], cfg["overrides"])
        end = cfg["end_time_s"]
        scene = _scene_for(plant, end)
        model = _make_model(scene, arch, threads)
        try:
            arrays, ck_meta = read_checkpoint(checkpoint_path(out))
        except Exception as exc:
            raise RunError(f"--resume: cannot read {checkpoint_path(out)}: {exc}") from None
        _check_compatible(model, arrays, out)
        model.load_state(_model_arrays(arrays))
        model.interphase.deposit()       # diagnostics of the loaded parcels (the step redoes it)
        _restore_rng(model, ck_meta)
        resume_arrays = arrays
        window_start, rule = cfg["window_start_s"], cfg["averaging_rule"]
        run_meta.setdefault("resumed_at", []).append(
            {"time_s": model.time_s, "start_time": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds")})
        run_meta.pop("failure", None)
        return _simulate(out, plant.name, scene, model, run_meta, window_start, rule, resume_arrays, progress, warn,
                         _probe_set(plant, scene, model), plant.monitors.cross_sections, pictures)

    ov = dict(overrides or {})
    if seed is not None:
        ov["numerics.seed"] = int(seed)
    plant = _load(plant_arg, ov)
    for w in plant.warnings:
        warn(f"warning: {w}")
    end = float(end_time_s) if end_time_s is not None else float(plant.numerics.end_time)
    if not (end > 0 and math.isfinite(end)):
        raise RunError(f"--end-time: {end_time_s!r} must be a positive number of seconds")
    _fresh_dir_ok(out)
    init_arrays = None
    if init_from is not None:
        src = Path(init_from)
        if not has_checkpoint(src):
            raise RunError(f"--init-from: {str(src)!r} holds no checkpoint (a finished or interrupted run folder)")
    scene = _scene_for(plant, end)
    window_start, rule = _window(scene, end, warn)
    model = _make_model(scene, arch, threads)
    model.initialize()
    if init_from is not None:
        try:
            init_arrays, _ = read_checkpoint(checkpoint_path(src))
        except Exception as exc:
            raise RunError(f"--init-from: cannot read {checkpoint_path(src)}: {exc}") from None
        _check_compatible(model, init_arrays, src)
        model.load_state(_model_arrays(init_arrays))
        model.interphase.deposit()
        model.time_s, model.step_count = 0.0, 0
        model.solids_out_kg, model.parcels_out = 0.0, 0
        model.solids_in_kg, model.cyclone_kg, model.solids_to_gas_kg = 0.0, 0.0, 0.0
        if model.solids_flow is not None:   # the feed and withdrawal owed restart with the run
            model.solids_flow.reset_ledger()
        if model.flux_planes is not None:
            model.flux_planes.reset()
        model.initial_solids_kg = model.solids_inventory_kg()
        model.mark_start()                   # the guards' reference: the settled bed it starts from
    probes = _probe_set(plant, scene, model)
    support_row = _bed_support(plant, warn)
    plant_seed = int(plant.numerics.seed)
    # what --resume reloads: a plant loaded with overrides carries them (``plant._overrides``)
    recorded = dict(getattr(plant, "_overrides", None) or {})
    recorded.update(ov)
    run_meta = {
        "plant": plant.name,
        "config": {"plant_file": str(plant.source) if plant.source is not None else str(plant_arg),
                   "overrides": {k: (v if isinstance(v, (int, float, bool)) else str(v)) for k, v in recorded.items()},
                   "seed": plant_seed, "end_time_s": end, "window_start_s": window_start, "averaging_rule": rule,
                   "init_from": str(init_from) if init_from else None},
        "provenance": _provenance(plant, ov, plant_seed, end, arch, threads, init_from),
    }
    if support_row is not None:
        run_meta["bed_support"] = support_row
    out.mkdir(parents=True, exist_ok=True)
    _write_json(run_meta, out / RUN_META)
    return _simulate(out, plant.name, scene, model, run_meta, window_start, rule, None, progress, warn, probes,
                     plant.monitors.cross_sections, pictures)


def run_plant(plant, out_dir, end_time_s=None, *, overrides=None, seed=None, replicates: int = 1, init_from=None,
              arch: str = "cpu", threads: int | None = None, resume: bool = False, progress: bool = False,
              warn=_echo, pictures: bool = True) -> dict:
    """Run ``plant`` (a name, a path or a loaded plant) into ``out_dir``; returns the summary.

    Raises RunError (bad input, nothing written), RunFailed (a guard stopped it; summary
    written with ``failure``), RunInterrupted (SIGINT/SIGTERM; checkpoint written).
    """
    out = Path(out_dir)
    if replicates is None or int(replicates) < 1:
        raise RunError(f"--replicates: {replicates!r} must be >= 1")
    if threads is not None and int(threads) < 1:
        raise RunError(f"--threads: {threads!r} must be >= 1")
    if str(arch).lower() not in ("cpu", "gpu", "cuda"):
        raise RunError(f"--arch: {arch!r} is not cpu or gpu")
    if resume and init_from is not None:
        raise RunError("--resume and --init-from: give one of them (resume continues DIR; init-from starts a new run)")
    if end_time_s is not None and not (float(end_time_s) > 0 and math.isfinite(float(end_time_s))):
        raise RunError(f"--end-time: {end_time_s!r} must be a positive number of seconds")
    replicates = int(replicates)
    if replicates == 1 and not (resume and (out / "replicate_0").is_dir()):
        return _run_one(plant, out, end_time_s, overrides, seed, init_from, arch, threads, resume, progress, warn,
                        pictures)
    return _run_replicates(plant, out, end_time_s, overrides, seed, replicates, init_from, arch, threads, resume,
                           progress, warn, pictures)


def _run_replicates(plant, out, end_time_s, overrides, seed, replicates, init_from, arch, threads, resume,
                    progress, warn, pictures=True):
    from .design import aggregate_replicates
    from .export import write_report_xlsx
    if resume:
        meta = json.loads((out / RUN_META).read_text()) if (out / RUN_META).is_file() else None
        if meta is None:
            raise RunError(f"--resume: {str(out)!r} holds no run (no {RUN_META})")
        seeds = meta["replicates"]["seeds"]
    else:
        _fresh_dir_ok(out)
        p = _load(plant, overrides) if isinstance(plant, (str, os.PathLike)) else plant
        base = int(seed) if seed is not None else int(p.numerics.seed)
        seeds = [base + k for k in range(replicates)]
        if init_from is not None and not has_checkpoint(init_from):
            raise RunError(f"--init-from: {str(init_from)!r} holds no checkpoint")
        _scene_for(p, end_time_s if end_time_s is not None else p.numerics.end_time)  # validate before mkdir
        out.mkdir(parents=True, exist_ok=True)
        meta = {"plant": p.name, "replicates": {"seeds": seeds}}
        _write_json(meta, out / RUN_META)
    summaries = []
    for k, s in enumerate(seeds):
        d = out / f"replicate_{k}"
        if (d / "summary.json").is_file() and not (d / "summary.json").read_text().count('"interrupted"'):
            summaries.append(json.loads((d / "summary.json").read_text()))
            continue
        if resume and has_checkpoint(d):
            summaries.append(_run_one(None, d, None, None, None, None, arch, threads, True, progress, warn, pictures))
        else:
            if d.exists():
                import shutil
                shutil.rmtree(d)
            summaries.append(_run_one(plant, d, end_time_s, overrides, s, init_from, arch, threads, False,
                                      progress, warn, pictures))
    agg = aggregate_replicates(summaries, seeds)
    _write_json(agg, out / "summary.json")
    write_report_xlsx(agg, out / "report.xlsx", out / "replicate_0" / RESULTS_NAME)
    return agg


def report_dir(run_dir, warn=_echo) -> dict:
    """Recompute ``summary.json``, ``report.xlsx``, ``plots/`` and ``vtk/`` of a finished or
    interrupted run from its results."""
    from .design import aggregate_replicates, summarize
    from .export import write_report_xlsx
    out = Path(run_dir)
    meta_path = out / RUN_META
    if not meta_path.is_file():
        raise RunError(f"DIR: {str(out)!r} holds no run (no {RUN_META})")
    meta = json.loads(meta_path.read_text())
    if "replicates" in meta:
        seeds = meta["replicates"]["seeds"]
        sums = [report_dir(out / f"replicate_{k}", warn) for k in range(len(seeds)) if (out / f"replicate_{k}" / RUN_META).is_file()]
        if not sums:
            raise RunError(f"DIR: {str(out)!r} has no replicate with results yet")
        summary = aggregate_replicates(sums, seeds[: len(sums)])
        _write_json(summary, out / "summary.json")
        write_report_xlsx(summary, out / "report.xlsx", out / "replicate_0" / RESULTS_NAME)
        return summary
    if not (out / RESULTS_NAME).is_file():
        raise RunError(f"DIR: {str(out)!r} has no {RESULTS_NAME}")
    summary = summarize(out / RESULTS_NAME, meta)
    _write_json(summary, out / "summary.json")
    write_report_xlsx(summary, out / "report.xlsx", out / RESULTS_NAME)
    from .export_plots import write_pictures
    write_pictures(summary, out, warn)
    return summary

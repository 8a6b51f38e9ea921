"""Forecast of a run's wall time, memory and disk from a short calibration on this machine.

``estimate_run(plant)`` runs the plant (with its overrides) for a **calibration** of
``calibration_s`` simulated seconds (default: a tenth of the end time, at least two output
intervals and at most twenty) into a temporary folder, exactly as ``run`` would (same
threads, outputs, checkpoints and pictures), and reads off:

* **wall time**: the calibration's fixed cost (loading, building and compiling the model,
  the first steps, the summary and the report: its whole wall time less the stepping after its
  first output interval) plus its stepping rate (wall seconds per simulated second, from the
  results' wall-clock column after the first output interval, when the start-up transient
  and the compiles are behind) times the rest of the end time. A calibration that compiled
  kernels (it added files to the kernel cache) leaves them cached for the run, so a second,
  short calibration (two output intervals) times the fixed cost of that warm start. A bed whose step shrinks as it
  bubbles up makes this a lower bound; ``run --forecast S`` records the forecast's ratio to
  the actual wall time in ``summary.json`` (``forecast_ratio``), so the forecast can be judged;
* **memory**: the calibration's resident memory at its end, every field still allocated (the
  full run allocates the same fields: the parcel store is sized at the start; what a cold
  compile takes on top, 3 GB at the demo's first compile, is not counted);
* **disk**: the results file with its growing datasets (time series, parcel snapshots,
  monitors) grown in proportion to simulated time, a chunk at a time as HDF5 allocates them,
  plus the checkpoint, the summary and the pictures as the calibration wrote them.
"""
from __future__ import annotations

import json
import math
import resource
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["EstimateError", "estimate_run", "estimate_study", "batch_makespan_s", "calibration_time_s",
           "record_forecast", "results_bytes", "stepping_start"]


class EstimateError(Exception):
    """An estimate that cannot be made (bad input, or the calibration failed)."""


def calibration_time_s(end_s: float, output_interval_s: float) -> float:
    """A tenth of the end time, within [2, 20] output intervals, and never beyond the end."""
    return float(min(end_s, max(2.0 * output_interval_s, min(end_s / 10.0, 20.0 * output_interval_s))))


def stepping_start(t, first_s: float) -> int:
    """The row the stepping rate is timed from: the first at or after the first output
    interval (at most half the run), when the compiles and the start-up are behind; never the
    last row."""
    t = np.asarray(t, float)
    if len(t) < 2:
        return 0
    k = int(np.searchsorted(t, min(first_s, 0.5 * t[-1]) - 1e-12))
    return max(0, min(k, len(t) - 2))


def _dir_bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def results_bytes(path, scale: float) -> int:
    """The size ``results.h5`` will have when its growing datasets (time series, snapshots,
    monitors) hold ``scale`` times the rows they hold now, less the first (the start's):
    each grows a chunk at a time, as HDF5 allocates it; the rest of the file stays."""
    import h5py
    grown = 0
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            nonlocal grown
            if not isinstance(obj, h5py.Dataset) or obj.chunks is None or obj.maxshape[0] is not None:
                return
            rows, c0 = int(obj.shape[0]), int(obj.chunks[0])
            now = max(1, math.ceil(rows / c0))
            per_chunk = obj.id.get_storage_size() / now
            later = math.ceil((1 + max(rows - 1, 0) * scale) / c0)
            grown += int((later - now) * per_chunk)
        f.visititems(visit)
    return Path(path).stat().st_size + max(grown, 0)


def _cache_files() -> int:
    from solver.runtime import cache_dir
    d = Path(cache_dir())
    return sum(1 for _ in d.iterdir()) if d.is_dir() else 0


def _rss_bytes() -> int:
    """This process's resident memory now (Linux), else its peak."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _calibrate(plant_arg, overrides, run_dir: Path, cal: float, out_iv: float, threads, pictures) -> dict:
    """One short run: its whole wall time, its stepping after the first output interval, its
    resident memory at the end (every field still allocated) and its summary."""
    from .results import open_results, read_series
    from .runner import RunError, RunFailed, run_plant
    t0 = time.perf_counter()
    try:
        s = run_plant(plant_arg, run_dir, cal, overrides=dict(overrides or {}), threads=threads,
                      pictures=pictures, warn=lambda m: None)
    except RunError as exc:
        raise EstimateError(str(exc)) from None
    except RunFailed as exc:
        raise EstimateError(f"the calibration run failed: {exc}") from None
    call_s = time.perf_counter() - t0
    rss = _rss_bytes()
    with open_results(run_dir / "results.h5") as f:
        ser = read_series(f)
    t, w = np.asarray(ser["time_s"], float), np.asarray(ser["wall_time_s"], float)
    k0 = stepping_start(t, out_iv)
    if len(t) < 2 or t[-1] <= t[k0]:
        raise EstimateError(f"--calibration: {cal:g} s gave too few samples to time the steps "
                            f"(output interval {out_iv:g} s); give a longer calibration")
    stepping = float(w[-1] - w[k0])
    return {"summary": s, "call_s": call_s, "rss": rss, "t_k0": float(t[k0]), "rate": stepping / float(t[-1] - t[k0]),
            "fixed": call_s - stepping}


def estimate_run(plant_arg, overrides: dict | None = None, *, end_time_s: float | None = None,
                 calibration_s: float | None = None, threads: int | None = None, pictures: bool = True,
                 workdir=None) -> dict:
    """``{wall_time_s, memory_bytes, disk_bytes, calibration_s, calibration_wall_s, fixed_s,
    wall_per_sim_s, end_time_s, compiled}`` of a run of the plant (see the module docstring)."""
    import solver.runtime

    from .templates import load_plant
    plant = load_plant(plant_arg, dict(overrides or {}))
    end = float(end_time_s) if end_time_s is not None else float(plant.numerics.end_time)
    if not (math.isfinite(end) and end > 0):
        raise EstimateError(f"--end-time: {end_time_s!r} must be a positive number of seconds")
    out_iv = min(float(plant.numerics.output_interval), end)
    cal = float(calibration_s) if calibration_s is not None else calibration_time_s(end, out_iv)
    if not (math.isfinite(cal) and 0 < cal <= end):
        raise EstimateError(f"--calibration: {calibration_s!r} must be positive and at most the end time ({end:g} s)")
    tmp = Path(tempfile.mkdtemp(prefix="estimate-", dir=workdir))
    try:
        before = _cache_files()
        first = _calibrate(plant_arg, overrides, tmp / "calibration", cal, out_iv, threads, pictures)
        solver.runtime.reset()              # writes what it compiled to the kernel cache
        compiled = _cache_files() - before
        start = first
        if compiled > 0:
            # it compiled (a cold cache): the run will find the kernels cached, so its fixed
            # cost is that of a warm start, timed by a second, short calibration
            start = _calibrate(plant_arg, overrides, tmp / "warm", min(cal, 2.0 * out_iv), out_iv, threads, pictures)
            solver.runtime.reset()
        wall = start["fixed"] + first["rate"] * (end - start["t_k0"])
        res = tmp / "calibration" / "results.h5"
        disk = int(results_bytes(res, end / cal) + _dir_bytes(tmp / "calibration") - res.stat().st_size)
        s = first["summary"]
        return {"plant": s["plant"], "end_time_s": end, "calibration_s": cal, "calibration_wall_s": first["call_s"],
                "fixed_s": start["fixed"], "wall_per_sim_s": first["rate"], "wall_time_s": wall,
                "memory_bytes": int(start["rss"]), "disk_bytes": disk, "compiled": compiled,
                "steps_per_sim_s": s["steps"] / cal, "n_parcels": s["n_parcels"]}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def batch_makespan_s(walls, workers: int) -> float:
    """Wall time of a batch of cases of these wall times on ``workers`` processes that each
    take the next case when free, longest first (Graham's LPT rule, within 4/3 of the best
    schedule): the time the last worker finishes."""
    import heapq
    free = [0.0] * max(1, int(workers))
    for w in sorted((float(x) for x in walls), reverse=True):
        heapq.heapreplace(free, free[0] + w)
    return max(free)


def estimate_study(study_path, *, workers: int | None = None, calibration_s: float | None = None,
                   workdir=None, echo=None) -> dict:
    """The forecast of each case of a study (``reactor_designer.study``) and of the batch:
    each case calibrated as ``estimate_run`` does, with the threads a case gets in the
    batch (cores // workers) and the study's end time, seeds and pictures; a case's wall
    time is its run's times its replicates. The batch: ``batch_makespan_s`` of the cases on
    ``workers`` (default as ``run_study``: one per core, at most one per case), memory the
    sum of the ``workers`` largest cases (those that may run at once), disk the sum. The
    calibrations run one after the other, so what cases running side by side take from each
    other (memory bandwidth, the cache) is not in the forecast: a lower bound on a busy
    machine. Returns ``{"cases": [...], "wall_time_s", "memory_bytes", "disk_bytes",
    "workers", "threads_per_case"}``."""
    import os

    from .study import StudyError, load_study, study_cases
    from .templates import PlantError
    echo = echo or (lambda m: None)
    try:
        study, plant_path = load_study(study_path)
    except StudyError as exc:
        raise EstimateError(str(exc)) from None
    cases = study_cases(study)
    if workers is not None and int(workers) < 1:
        raise EstimateError(f"--workers: {workers} must be >= 1")
    n_workers = int(workers) if workers is not None else max(1, min(len(cases), os.cpu_count() or 1))
    threads = max(1, (os.cpu_count() or 1) // n_workers)
    end = float(study.end_time) if study.end_time is not None else None
    rows = []
    for k, c in enumerate(cases):
        echo(f"case {c.name} ({k + 1}/{len(cases)}): calibrating")
        try:
            e = estimate_run(str(plant_path), c.overrides, end_time_s=end, calibration_s=calibration_s,
                             threads=threads, pictures=study.pictures, workdir=workdir)
        except EstimateError as exc:
            raise EstimateError(f"case {c.name}: {exc}") from None
        except PlantError as exc:
            raise EstimateError("\n".join(f"case {c.name}: {p}" for p in exc.problems)) from None
        reps = int(study.replicates)
        rows.append({"case": c.name, "inputs": dict(c.inputs), "replicates": reps,
                     "wall_time_s": e["wall_time_s"] * reps, "wall_per_sim_s": e["wall_per_sim_s"],
                     "end_time_s": e["end_time_s"], "memory_bytes": e["memory_bytes"],
                     "disk_bytes": e["disk_bytes"] * reps, "n_parcels": e["n_parcels"],
                     "calibration_wall_s": e["calibration_wall_s"], "compiled": e["compiled"]})
    mem = sorted((r["memory_bytes"] for r in rows), reverse=True)[:n_workers]
    return {"study": study.name, "cases": rows, "workers": n_workers, "threads_per_case": threads,
            "wall_time_s": batch_makespan_s([r["wall_time_s"] for r in rows], n_workers),
            "memory_bytes": int(sum(mem)), "disk_bytes": int(sum(r["disk_bytes"] for r in rows))}


FORECAST_KEYS = ("forecast_wall_time_s", "run_wall_time_s", "forecast_ratio")


def record_forecast(run_dir, forecast_wall_s: float, actual_wall_s: float) -> dict:
    """Add the forecast, the run's whole wall time (loading to report, as the forecast counts
    it) and their ratio to a run's ``summary.json``, and to its ``run.json`` so that
    ``report DIR`` keeps them."""
    from .export import write_json_atomic
    from .runner import RUN_META
    run_dir = Path(run_dir)
    rec = {"forecast_wall_time_s": float(forecast_wall_s), "run_wall_time_s": float(actual_wall_s),
           "forecast_ratio": float(forecast_wall_s) / float(actual_wall_s) if actual_wall_s > 0 else None}
    meta_path = run_dir / RUN_META
    if meta_path.is_file():
        meta = json.loads(meta_path.read_text())
        meta["forecast"] = rec
        write_json_atomic(meta, meta_path)
    s = json.loads((run_dir / "summary.json").read_text())
    s.update(rec)
    write_json_atomic(s, run_dir / "summary.json")
    return s

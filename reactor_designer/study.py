"""Scale-up study batches: many runs of one plant, locally or on a Dask cluster, resumable.

A study file (YAML, ``plants/studies/``; not a plant):

```yaml
name: fcc_scaleup
description: one line
plant: fcc_regenerator_industrial     # a plant name or a path (relative to the study file)
end_time: 30 s                        # optional: each case's end time (default the plant's)
replicates: 1                         # seeds per case (run --replicates)
set: {numerics.n_parcels: 5000}       # overrides common to every case
init_from: ../../runs/settled         # optional: every case starts from this run's final state
vary:                                 # a full grid over these dotted paths (values with units)
  gas_inlets.air_grid.superficial_velocity: [0.6 m/s, 0.8 m/s]
  size:                               # a linked set: a label, each value a mapping of paths
    - {vessel.sections.dense_bed.diameter: 2.9 m, vessel.sections.transition.d_bottom: 2.9 m}
    - {vessel.sections.dense_bed.diameter: 4.0 m, vessel.sections.transition.d_bottom: 4.0 m}
cases:                                # and/or listed cases, each its own overrides
  - {name: tall, set: {vessel.sections.dense_bed.height: 10 m}}
reference: case_000                   # the case the similarity departures are taken from
outputs: [pressure_drop_Pa, bed_height_m]    # summary keys (dotted for nested) to tabulate
pictures: true                        # each case's plots/ and vtk/
```

Grid cases are named ``case_000``, ``case_001``, ... in the order of the grid (the last
path varying fastest); listed cases follow under their names. Each case runs
``reactor_designer.run`` into ``DIR/<case>/`` on one worker with ``threads = cores //
workers`` (its share of the machine; on Dask, of its worker's machine).

``init_from`` (``run --init-from`` for every case): a run folder holding a checkpoint,
relative to the study file; each case starts from that run's final state (parcels, gas,
species, temperatures, time reset to 0) with its own overrides applied to the inlets, walls
and numerics, so a study of operating points need not settle the bed again per case.

Resumable: a case whose ``summary.json`` is complete is skipped; one with a checkpoint is
resumed; one that failed is tried again. A case with bad input is recorded as ``invalid``
with its message and the others go on. ``DIR/study_status.json`` holds each case's state,
written as cases finish, so a killed batch leaves a readable record; ``DIR/study.csv``,
``DIR/study.xlsx`` and ``DIR/plots/`` are rewritten after every case (``study_table``).
"""
from __future__ import annotations

import datetime
import itertools
import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Optional

import yaml
from pydantic import Field, ValidationError, model_validator

from .quantities import Name, PosTime, PositiveInt, NonNegInt
from .schema_base import Base

__all__ = ["StudyError", "Study", "load_study", "study_cases", "run_study", "STATUS_NAME"]

STATUS_NAME = "study_status.json"
DEFAULT_OUTPUTS = ("pressure_drop_Pa", "pressure_drop_std_Pa", "bed_height_m", "solids_inventory_kg")


class StudyError(Exception):
    """A study file that cannot run (one line per problem)."""


class ListedCase(Base):
    name: Name
    set: dict[str, Any] = Field(default_factory=dict)


class Study(Base):
    name: Name
    description: str = ""
    plant: str
    end_time: Optional[PosTime] = None
    replicates: PositiveInt = 1
    seed: Optional[NonNegInt] = None
    init_from: Optional[str] = None
    set: dict[str, Any] = Field(default_factory=dict)
    vary: dict[str, list[Any]] = Field(default_factory=dict)
    cases: list[ListedCase] = Field(default_factory=list)
    reference: Optional[str] = None
    outputs: list[str] = Field(default_factory=lambda: list(DEFAULT_OUTPUTS))
    pictures: bool = True

    @model_validator(mode="after")
    def _some_cases(self):
        if not self.vary and not self.cases:
            raise ValueError("give vary (a grid) or cases (a list), or both")
        for k, vals in self.vary.items():
            if not vals:
                raise ValueError(f"vary.{k}: needs at least one value")
        return self


def override_text(v) -> str:
    """A study value as the text of an override (mappings and lists as JSON)."""
    return v if isinstance(v, str) else json.dumps(v) if isinstance(v, (dict, list)) else str(v)


def init_from_dir(study: Study, study_path) -> Optional[Path]:
    """The study's ``init_from`` run folder, resolved against the study file's folder."""
    if study.init_from is None:
        return None
    p = Path(study.init_from).expanduser()
    return (p if p.is_absolute() else Path(study_path).resolve().parent / p).resolve()


def load_study(path) -> tuple[Study, Path]:
    """The validated study and the plant file it names (resolved against the study's folder)."""
    from .templates import PlantError, find_plant
    path = Path(path)
    if not path.is_file():
        raise StudyError(f"STUDY: {str(path)!r} is not a file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise StudyError(f"{path}: cannot be read as YAML ({exc.__class__.__name__})") from None
    if not isinstance(data, dict):
        raise StudyError(f"{path}: must be a mapping of study keys (name, plant, vary or cases, ...)")
    try:
        study = Study.model_validate(data)
    except ValidationError as exc:
        lines = []
        for e in exc.errors():
            loc = ".".join(str(x) for x in e["loc"]) or "(top)"
            lines.append(f"{path}: {loc}: {e['msg']}")
        raise StudyError("\n".join(lines)) from None
    local = (path.parent / study.plant)
    try:
        plant_path = local if local.is_file() else find_plant(study.plant)
    except PlantError as exc:
        raise StudyError(f"{path}: plant: {study.plant!r}: " + "; ".join(str(p) for p in exc.problems)) from None
    names = [c.name for c in study_cases(study)]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise StudyError(f"{path}: cases: names used twice: {', '.join(dup)}")
    if study.reference is not None and study.reference not in names:
        raise StudyError(f"{path}: reference: {study.reference!r} is not a case (have: {', '.join(names)})")
    return study, Path(plant_path)


class Case:
    """One run of the study: its name, overrides and the varied inputs as written."""

    def __init__(self, name: str, overrides: dict, inputs: dict):
        self.name = name
        self.overrides = overrides
        self.inputs = inputs


def study_cases(study: Study) -> list[Case]:
    common = {k: override_text(v) for k, v in study.set.items()}
    out = []
    keys = list(study.vary)
    for k, combo in enumerate(itertools.product(*(study.vary[p] for p in keys)) if keys else []):
        inputs = {}
        for p, v in zip(keys, combo):
            if isinstance(v, dict):     # a linked set: several paths that change together
                inputs.update({q: override_text(x) for q, x in v.items()})
            else:
                inputs[p] = override_text(v)
        out.append(Case(f"case_{k:03d}", {**common, **inputs}, inputs))
    for c in study.cases:
        inputs = {p: override_text(v) for p, v in c.set.items()}
        out.append(Case(c.name, {**common, **inputs}, inputs))
    return out


# --------------------------------------------------------------------------- one case
def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except (OSError, ValueError):
        return False
    return True


def _lock_path(case_dir: Path) -> Path:
    return case_dir.parent / f".lock_{case_dir.name}"


def case_state(case_dir: Path) -> str:
    """done (complete summary), resumable (a checkpoint), busy (its lock's process lives), new."""
    from .checkpoint import has_checkpoint
    lock = _lock_path(case_dir)
    if lock.is_file():
        try:
            if _pid_alive(int(lock.read_text().split()[0])):
                return "busy"
        except (ValueError, IndexError, OSError):
            pass
    s = case_dir / "summary.json"
    if s.is_file():
        try:
            sm = json.loads(s.read_text())
            if not sm.get("interrupted") and not sm.get("failure"):
                return "done"
        except (OSError, ValueError):
            pass
    if has_checkpoint(case_dir) or (case_dir / "replicate_0").is_dir():
        return "resumable"
    return "new"


def _watch_parent(parent_pid: int):
    """In a pool worker: interrupt the case (SIGTERM: it checkpoints and stops) when the batch
    process that started it is gone, so a killed batch leaves no orphan running."""
    import signal
    import threading

    def watch():
        while True:
            time.sleep(2.0)
            if os.getppid() != parent_pid:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(60.0)
                os._exit(1)
    if not getattr(_watch_parent, "started", False):
        threading.Thread(target=watch, daemon=True).start()
        _watch_parent.started = True


def _dask_share() -> int:
    """Threads for a case on this Dask worker: the machine's cores over the task threads of
    every worker on the same host (each may run a case at once)."""
    try:
        from urllib.parse import urlparse

        from distributed import get_client, get_worker
        host = urlparse(get_worker().address).hostname
        info = get_client().scheduler_info()["workers"]
        slots = sum(int(v.get("nthreads", 1)) for a, v in info.items() if urlparse(a).hostname == host)
        return max(1, (os.cpu_count() or 1) // max(1, slots))
    except Exception:
        return 1


def run_case(job: dict) -> dict:
    """Run (or resume) one case; never raises: returns ``{name, status, error, wall_s}``.

    Module-level so that a process pool or a Dask worker can import and call it."""
    t0 = time.time()
    out = Path(job["dir"])
    name = job["name"]
    threads = job.get("threads")
    if threads is None:         # on a remote Dask worker: a share of its machine
        threads = _dask_share()
    if job.get("parent_pid"):
        _watch_parent(int(job["parent_pid"]))
    try:
        import solver.runtime
        from .runner import RunError, RunFailed, RunInterrupted, run_plant
        # a fresh Taichi runtime per case: a worker's earlier case left its fields, which
        # would shift this case's field ids and miss every cached kernel
        solver.runtime.reset()
        state = case_state(out)
        if state == "done":
            return {"name": name, "status": "done", "error": None, "wall_s": 0.0, "skipped": True}
        if state == "busy":
            return {"name": name, "status": "busy", "error": "another process runs this case", "wall_s": 0.0}
        if state == "new" and out.exists():
            shutil.rmtree(out)          # a start that wrote nothing resumable
        resume = state == "resumable"
        lock = _lock_path(out)
        lock.parent.mkdir(parents=True, exist_ok=True)
        lock.write_text(f"{os.getpid()} {os.uname().nodename}\n")
        try:
            run_plant(None if resume else job["plant"], out, None if resume else job["end_time_s"],
                      overrides=None if resume else job["overrides"], seed=None if resume else job.get("seed"),
                      init_from=None if resume else job.get("init_from"), replicates=job["replicates"],
                      threads=threads, resume=resume, progress=False,
                      pictures=job.get("pictures", True), warn=lambda m: None)
        except RunError as exc:
            return {"name": name, "status": "invalid", "error": str(exc).replace("\n", "; "), "wall_s": time.time() - t0}
        except RunFailed as exc:
            return {"name": name, "status": "failed", "error": str(exc), "wall_s": time.time() - t0}
        except RunInterrupted as exc:
            return {"name": name, "status": "interrupted", "error": str(exc), "wall_s": time.time() - t0}
        finally:
            lock.unlink(missing_ok=True)
            solver.runtime.reset()      # writes the kernel-cache index of what this case compiled
        return {"name": name, "status": "done", "error": None, "wall_s": time.time() - t0}
    except Exception as exc:          # a worker never takes the batch down with it
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        return {"name": name, "status": "failed", "error": f"{exc.__class__.__name__}: {msg}", "wall_s": time.time() - t0}


# --------------------------------------------------------------------------- the batch
def _write_status(path: Path, status: dict):
    from .export import write_json_atomic
    write_json_atomic(status, path)


class _BatchProgress:
    """Cases done, running, failed and the ETA, on stderr (rich), or nothing."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.p = total, None
        self.t0 = time.time()
        if enabled:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
            self.p = Progress(TextColumn("study"), BarColumn(), TextColumn("{task.completed}/{task.total} cases"),
                              TextColumn("{task.fields[info]}"), TimeElapsedColumn(), console=Console(stderr=True))
            self.task = self.p.add_task("study", total=total, info="")
            self.p.start()

    def update(self, done: int, running: int, failed: int, walls: list, workers: int):
        if self.p is None:
            return
        left = self.total - done - failed
        eta = ""
        if walls and left > 0:
            eta = f", ETA {datetime.timedelta(seconds=int(sum(walls) / len(walls) * left / max(1, workers)))}"
        self.p.update(self.task, completed=done + failed, info=f"{running} running, {failed} failed{eta}")

    def close(self):
        if self.p is not None:
            self.p.stop()


def _executor(workers: int, scheduler: str | None, security):
    """(submit(fn, job) -> future, as_completed(futures), close(), per-case threads or None)."""
    if scheduler is None:
        import concurrent.futures as cf
        import multiprocessing as mp
        # a fresh process per case (spawned: Taichi does not survive a fork)
        pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"), max_tasks_per_child=1)
        threads = max(1, (os.cpu_count() or 1) // workers)
        return (lambda fn, job: pool.submit(fn, job)), cf.as_completed, (lambda: pool.shutdown(cancel_futures=True)), threads
    from distributed import Client, LocalCluster, as_completed
    cluster = None
    if scheduler == "local":      # a cluster of this machine, listening on loopback only
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler, security=security, timeout="30s")

    def close():
        client.close()
        if cluster is not None:
            cluster.close()
    # a local cluster's share is known here; a remote worker works out its own
    threads = max(1, (os.cpu_count() or 1) // workers) if cluster is not None else None
    return (lambda fn, job: client.submit(fn, job, pure=False, key=f"case-{job['name']}-{time.time_ns()}")), \
        as_completed, close, threads


def security_from(tls_ca: str | None, tls_cert: str | None, tls_key: str | None):
    """dask.distributed Security for a TLS scheduler (all three files), else None."""
    if not (tls_ca or tls_cert or tls_key):
        return None
    missing = [n for n, v in (("--tls-ca-file", tls_ca), ("--tls-cert", tls_cert), ("--tls-key", tls_key)) if not v]
    if missing:
        raise StudyError(f"{', '.join(missing)}: TLS needs the CA file, the client certificate and its key")
    for n, v in (("--tls-ca-file", tls_ca), ("--tls-cert", tls_cert), ("--tls-key", tls_key)):
        if not Path(v).is_file():
            raise StudyError(f"{n}: {v!r} is not a file")
    from distributed.security import Security
    return Security(tls_ca_file=tls_ca, tls_client_cert=tls_cert, tls_client_key=tls_key, require_encryption=True)


def run_study(study_path, out_dir, workers: int | None = None, scheduler: str | None = None, security=None,
              progress: bool = True, warn=None) -> dict:
    """Run every case not yet done; returns the status of every case. Writes the table
    after each case (``study_table.write_tables``)."""
    from .study_table import case_facts, write_tables
    warn = warn or (lambda m: print(m, file=sys.stderr, flush=True))
    study, plant_path = load_study(study_path)
    src = init_from_dir(study, study_path)
    if src is not None:             # checked when the batch starts: a shipped study may name a run not yet made
        from .checkpoint import has_checkpoint
        if not has_checkpoint(src):
            raise StudyError(f"{study_path}: init_from: {study.init_from!r} ({src}) holds no checkpoint: give the "
                             f"folder of a finished or interrupted run (e.g. `reactor-designer run {study.plant} "
                             f"--out {src}`)")
    cases = study_cases(study)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise StudyError(f"--out: {str(out)!r} is a file")
    prev = out / "study.json"
    if prev.is_file():
        old = json.loads(prev.read_text())
        if old.get("name") != study.name:
            raise StudyError(f"--out: {str(out)!r} holds study {old.get('name')!r}, not {study.name!r}")
    if workers is not None and int(workers) < 1:
        raise StudyError(f"--workers: {workers} must be >= 1")
    workers = int(workers) if workers is not None else max(1, min(len(cases), os.cpu_count() or 1))
    out.mkdir(parents=True, exist_ok=True)
    from .export import write_json_atomic
    write_json_atomic({"name": study.name, "study_file": str(Path(study_path).resolve()), "plant_file": str(plant_path),
                       "init_from": str(src) if src is not None else None,
                       "cases": [{"name": c.name, "overrides": c.overrides, "inputs": c.inputs} for c in cases]},
                      prev)
    status_path = out / STATUS_NAME
    status = json.loads(status_path.read_text()) if status_path.is_file() else {}
    todo = []
    for c in cases:
        st = case_state(out / c.name)
        if st == "done":
            status[c.name] = {**status.get(c.name, {}), "status": "done", "error": None}
        else:
            todo.append(c)
    _write_status(status_path, status)
    end_time_s = float(study.end_time) if study.end_time is not None else None
    facts = case_facts(cases, plant_path)        # each case's plant built once for the table
    submit, as_completed, close, threads = _executor(workers, scheduler, security)
    bar = _BatchProgress(len(cases), progress)
    done = sum(1 for c in cases if status.get(c.name, {}).get("status") == "done")
    failed, walls = 0, []
    try:
        futures = [submit(run_case, {"name": c.name, "dir": str(out / c.name), "plant": str(plant_path),
                                     "overrides": c.overrides, "end_time_s": end_time_s, "seed": study.seed,
                                     "replicates": study.replicates, "threads": threads,
                                     "init_from": str(src) if src is not None else None,
                                     "pictures": study.pictures,
                                     "parent_pid": os.getpid() if scheduler is None else None}) for c in todo]
        bar.update(done, len(futures), failed, walls, workers)
        running = len(futures)
        for fut in as_completed(futures):
            r = fut.result()
            running -= 1
            status[r["name"]] = {"status": r["status"], "error": r["error"], "wall_s": r["wall_s"],
                                 "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
            if r["status"] == "done":
                done += 1
                walls.append(r["wall_s"])
            else:
                failed += 1
                warn(f"case {r['name']}: {r['status']}: {r['error']}")
            _write_status(status_path, status)
            write_tables(study, cases, out, status, facts)
            bar.update(done, running, failed, walls, workers)
    finally:
        bar.close()
        close()
    write_tables(study, cases, out, status, facts)
    return status

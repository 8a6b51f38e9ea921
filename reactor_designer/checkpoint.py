"""Checkpoints: everything a run needs to continue, in one HDF5 file, written atomically.

``DIR/checkpoints/checkpoint.h5`` holds the model state (``model.state()``: gas fields,
parcels, clock, ledgers, effect state), the simulation state (next dt), the results
writer's counters and time-average accumulators, and the model's random-number generator
state (``rng_state_json``). It is written to a temporary file in the same folder, fsynced,
and moved over the previous one with ``os.replace``: a crash mid-write leaves the last good
checkpoint untouched.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

__all__ = ["CHECKPOINT_DIR", "CHECKPOINT_NAME", "checkpoint_path", "write_checkpoint", "read_checkpoint",
           "has_checkpoint"]

CHECKPOINT_DIR = "checkpoints"
CHECKPOINT_NAME = "checkpoint.h5"


def checkpoint_path(run_dir) -> Path:
    return Path(run_dir) / CHECKPOINT_DIR / CHECKPOINT_NAME


def has_checkpoint(run_dir) -> bool:
    return checkpoint_path(run_dir).is_file()


def _fsync_dir(d: Path):
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_checkpoint(path, arrays: dict, meta: dict) -> Path:
    """Write ``arrays`` (name -> array or scalar; "/" makes groups) and ``meta`` (JSON) atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with h5py.File(tmp, "w") as f:
        for k, v in arrays.items():
            f.create_dataset(k, data=np.asarray(v))
        f.attrs["meta_json"] = json.dumps(meta, sort_keys=True)
        f.flush()
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)
    return path


def read_checkpoint(path) -> tuple[dict, dict]:
    """(arrays, meta) of a checkpoint file; 0-d datasets come back as NumPy scalars."""
    arrays = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                arrays[name] = obj[()]
        f.visititems(visit)
        meta = json.loads(f.attrs["meta_json"])
    return arrays, meta

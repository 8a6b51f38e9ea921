"""What a model's Taichi fields occupy: bytes per parcel and per grid cell.

``field_bytes(model)`` walks the model's solver objects (gas, parcels, solids model, effects,
solvers, monitors) and adds up every Taichi field it finds once: a field of one axis as long
as the parcel store's capacity counts per parcel (positions, velocities, scalars, sort
buffers), every other field per cell (gas, faces, deposits, the multigrid's levels, small
tables). ``bench`` reports both per parcel of capacity and per cell of the grid (issue 16's
targets: 120 bytes a parcel, 1 kB a cell), and ``device_memory_GB`` sizes the CUDA backend's
memory pool from a scene before anything is allocated.
"""
import numpy as np

#: bytes per parcel of capacity and per grid cell that ``device_memory_GB`` budgets; the test
#: suite checks the models it builds stay below them (``test_memory``)
BUDGET_BYTES_PER_PARCEL = 160
BUDGET_BYTES_PER_CELL = 4096


def _itemsize(dtype) -> int:
    from taichi.lang.util import to_numpy_type
    return int(np.dtype(to_numpy_type(dtype)).itemsize)


def _fields(root):
    """Every Taichi field reachable from ``root`` through solver objects, lists and dicts, once."""
    from taichi.lang.field import Field
    seen = set()
    stack = [root]
    while stack:
        obj = stack.pop()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        if isinstance(obj, Field):
            yield obj
            continue
        if isinstance(obj, dict):
            stack.extend(obj.values())
        elif isinstance(obj, (list, tuple)):
            stack.extend(obj)
        elif type(obj).__module__.startswith("solver") and hasattr(obj, "__dict__"):
            stack.extend(vars(obj).values())


def _bytes(f) -> int:
    n = int(np.prod(f.shape)) if f.shape else 1
    per = _itemsize(f.dtype)
    if hasattr(f, "n") and hasattr(f, "m"):       # a vector or matrix field
        per *= int(f.n) * int(f.m)
    return n * per


def field_bytes(model) -> dict:
    """``{"parcel_bytes", "cell_bytes", "capacity", "cells", "bytes_per_parcel", "bytes_per_cell"}``."""
    cap = int(model.parcels.capacity)
    cells = int(np.prod(model.scene.grid.shape))
    per_parcel = per_cell = 0
    for f in _fields(model):
        b = _bytes(f)
        if len(f.shape) == 1 and f.shape[0] == cap:
            per_parcel += b
        else:
            per_cell += b
    return {"parcel_bytes": per_parcel, "cell_bytes": per_cell, "capacity": cap, "cells": cells,
            "bytes_per_parcel": per_parcel / cap, "bytes_per_cell": per_cell / cells}


def device_memory_GB(parcel_capacity: int, n_cells: int) -> float:
    """Memory to ask of the CUDA backend for a scene: the budgets above with half again as
    much for Taichi's own buffers and the runtime, and at least 1 GB."""
    need = BUDGET_BYTES_PER_PARCEL * parcel_capacity + BUDGET_BYTES_PER_CELL * n_cells
    return max(1.0, round(1.5 * need / 1e9 + 0.5, 1))


def scene_device_memory_GB(scene) -> float:
    """``device_memory_GB`` for ``scene``: its parcel capacity (the initial beds seeded on the
    host, as the model will) and its grid; nothing is allocated on the device."""
    from .grid import build_geometry
    from .model import parcel_capacity
    from .parcels import seed_initial_beds
    seed = seed_initial_beds(scene, build_geometry(scene), np.random.default_rng(scene.numerics.seed))
    return device_memory_GB(parcel_capacity(scene, seed), int(np.prod(scene.grid.shape)))

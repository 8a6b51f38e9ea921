"""The performance yardsticks (issue 16): the floor step, field memory, the device-memory size
and the scaling fit; what they measure, not how fast (speed is the benchmarks' job)."""
import math

import numpy as np
import taichi as ti

from reactor_designer.bench import bubbling_box_scene, scaling_exponent
from solver.floor import FloorStep
from solver.memory import (BUDGET_BYTES_PER_CELL, BUDGET_BYTES_PER_PARCEL, device_memory_GB, field_bytes,
                           scene_device_memory_GB)
from solver.model import Model


def test_floor_step_conserves_the_solids_volume_and_keeps_the_parcels_in_the_box():
    """The floor's deposit puts every parcel's volume on the grid (a closed box: the sum stays
    the parcels' volume, to f32 round-off), and its push keeps the parcels inside the box."""
    fs = FloorStep(3000, (6, 6, 12), 0.01)
    vol = float(fs.vol.to_numpy().astype(np.float64).sum())
    for _ in range(20):
        fs.step(1e-3)
    assert abs(fs.state_checksum() / vol - 1.0) < 1e-5
    x = fs.x.to_numpy()
    assert (x >= 0).all() and (x <= np.array(fs.upper)).all()


def test_field_memory_per_parcel_is_the_store_layout():
    """A cold-flow scene's parcels carry the store's documented 96 bytes (position f64 x3,
    velocity f32 x3, diameter, density, weight, drag rate f32, acceleration f32 x3, cell
    i32, the sort buffers: permutation i32, f32 x3, i32 x3; ``solver.parcels.store``), and
    per cell what the walk finds stays inside the budgets that size a GPU's memory."""
    m = Model(bubbling_box_scene(3000))
    mem = field_bytes(m)
    assert mem["bytes_per_parcel"] == 24 + 12 + 4 * 4 + 12 + 4 + (4 + 12 + 12)
    assert mem["parcel_bytes"] == m.parcels.memory_bytes()     # the store's own count of its layout
    assert 0 < mem["bytes_per_cell"] <= BUDGET_BYTES_PER_CELL
    assert mem["bytes_per_parcel"] <= BUDGET_BYTES_PER_PARCEL
    # the device pool asked for a scene covers what its model allocates
    assert scene_device_memory_GB(m.scene) * 1e9 >= mem["parcel_bytes"] + mem["cell_bytes"]
    assert device_memory_GB(10**8, 10**6) > device_memory_GB(10**6, 10**4) >= 1.0


def test_scaling_exponent_is_one_for_a_linear_cost():
    """The fit of log(cost of a step) against log(parcels): a constant cost per parcel-step is
    exponent 1, a cost per parcel growing as N^0.1 is 1.1."""
    rows = [{"parcels": n, "ns_per_parcel_step": 500.0, "effects": "none"} for n in (10**5, 10**6, 4 * 10**6)]
    assert math.isclose(scaling_exponent(rows), 1.0, abs_tol=1e-12)
    rows = [dict(r, ns_per_parcel_step=500.0 * r["parcels"] ** 0.1) for r in rows]
    assert math.isclose(scaling_exponent(rows), 1.1, abs_tol=1e-12)
    assert scaling_exponent(rows[:1]) is None


def test_store_counts_its_f64_density_scalars_and_partition_as_allocated(fresh_taichi):
    """The store's own count of its layout (``memory_bytes``) is what its fields occupy
    with an f64 density, f32 and f64 scalars and the scatters' partition as this machine
    sets it: a reactive FCC parcel
    (f64 density, temperature, carbon, hydrogen) is 96 + 4 + 12 = 112 B, 113 with the
    partition's byte."""
    from solver.memory import _bytes, _fields
    from solver.parcels.store import ParcelStore
    pc = ParcelStore(5000, (8, 4, 4), (0.0, 0.0, 0.0), (0.1, 0.1, 0.1), density_f64=True)
    for name in ("temperature", "carbon", "hydrogen"):
        pc.register_scalar(name, 0.0)
    per_parcel = sum(_bytes(f) for f in _fields(pc) if len(f.shape) == 1 and f.shape[0] == pc.capacity)
    assert per_parcel == pc.memory_bytes()
    assert pc.memory_bytes() / pc.capacity == 112 + (1 if pc.partition.on else 0)
    pc.register_scalar("moisture", 0.0, ti.f64)
    per_parcel = sum(_bytes(f) for f in _fields(pc) if len(f.shape) == 1 and f.shape[0] == pc.capacity)
    assert per_parcel == pc.memory_bytes()

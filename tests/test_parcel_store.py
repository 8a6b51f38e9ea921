"""The parcel store's counting sort (``ParcelStore.compact_and_sort``)."""
import numpy as np
import taichi as ti


def _random_store(capacity, n, seed, **scalars):
    """A store of n random parcels in a 4 x 3 x 5 grid of 0.1 m cells with an f64 density,
    an f64 ``id`` (the parcel's index), an f32 ``temperature`` and the f64 ``scalars`` given;
    returns the store and the values each parcel was given."""
    from solver.parcels.store import ParcelStore
    shape, h = (4, 3, 5), (0.1, 0.1, 0.1)
    pc = ParcelStore(capacity, shape, (0.0, 0.0, 0.0), h, density_f64=True)
    pc.register_scalar("id", -1.0, ti.f64)
    pc.register_scalar("temperature", 300.0)
    for name in scalars:
        pc.register_scalar(name, 0.0, ti.f64)
    rng = np.random.default_rng(seed)
    given = {"x": rng.random((n, 3)) * np.array(shape) * np.array(h),
             "v": rng.standard_normal((n, 3)).astype(np.float32),
             "d": rng.uniform(5e-5, 5e-4, n).astype(np.float32),
             "rho": 1500.0 + rng.random(n) * 1e-3,           # differs below f32's resolution
             "w": rng.uniform(1.0, 1e3, n).astype(np.float32),
             "temperature": rng.uniform(300.0, 1000.0, n).astype(np.float32)}
    given.update(scalars)
    pc.add(given["x"], given["v"], given["d"], given["rho"], given["w"],
           {"id": np.arange(n, dtype=float), "temperature": given["temperature"], **scalars})
    return pc, given, rng, shape, h


def _remove(pc, removed):
    cell = pc.cell.to_numpy()
    cell[removed] = -1
    pc.cell.from_numpy(cell)


def _assert_each_parcel_keeps_its_fields(pc, given, ids):
    """The first ``len(ids)`` slots hold the parcels ``ids`` with every field bit for bit."""
    k = len(ids)
    for name in ("x", "v", "d", "w", "rho"):
        np.testing.assert_array_equal(getattr(pc, name).to_numpy()[:k], given[name][ids])
    for name in given.keys() - {"x", "v", "d", "w", "rho"}:
        got, want = pc.scalars[name].to_numpy()[:k], np.asarray(given[name])[ids]
        np.testing.assert_array_equal(got.view(np.int32 if got.dtype == np.float32 else np.int64),
                                      want.view(np.int32 if want.dtype == np.float32 else np.int64))


def test_sort_orders_parcels_by_cell_and_keeps_each_parcels_fields(fresh_taichi):
    """After a sort the parcels lie in cell order, removed ones are gone, and every parcel
    still carries its own position, velocity, diameter, weight, f64 density and f32 and f64
    scalars (the f64 ones sort as bit patterns through an i32 buffer, the f32 ones through
    an f32 one): each parcel is found again by an id in one of its scalars, and each field
    comes back bit for bit, an f64 scalar of subnormal, huge, negative and signed-zero
    values included."""
    rng0 = np.random.default_rng(4)
    extreme = rng0.choice([5e-324, -2.2e-308, 1.7e308, -0.0, 0.0, -1.0 / 3.0, np.pi * 1e-200], 250)
    pc, given, rng, shape, h = _random_store(300, 250, 4, extreme=extreme)
    n = 250
    removed = rng.choice(n, 30, replace=False)
    _remove(pc, removed)
    pc.compact_and_sort()

    assert pc.n == n - 30
    k = pc.n
    ids = pc.scalars["id"].to_numpy()[:k].astype(int)
    assert sorted(ids) == sorted(set(range(n)) - set(removed.tolist()))
    cells = pc.cell.to_numpy()[:k]
    idx = np.floor(given["x"][ids] / np.array(h)).astype(int)
    assert np.array_equal(cells, np.ravel_multi_index(idx.T, shape))
    assert np.all(np.diff(cells) >= 0)
    _assert_each_parcel_keeps_its_fields(pc, given, ids)


def test_remembered_start_position_comes_back_within_a_billionth_of_a_cell(fresh_taichi):
    """MP-PIC keeps where each parcel's step began (``ParcelStore.remember_start``) as its
    cell and its fixed-point offset in the cell, with a 3-bit mask: the position read back
    (``started_at``) is within 2^-29 of a cell of the f64 one on every axis (the bound the
    end of the correction allows for, ``START_ERROR_CELLS``), at any offset within the cell,
    just below a face included, and in a grid not at the origin, read with the kernels'
    shortcut for a parcel still in its cell (``started_at_from``) or not; the bits come back
    as set, with those added later (``add_start_bits``)."""
    from solver.parcels.store import START_ERROR_CELLS, ParcelStore
    shape, h, origin = (7, 3, 11), (0.1, 0.05, 0.2), (-1.3, 2.0, 0.7)
    pc = ParcelStore(2000, shape, origin, h)
    rng = np.random.default_rng(7)
    n = 2000
    frac = rng.random((n, 3))
    frac[:6] = [[0, 0, 0], [1 - 1e-12, 0.5, 1 - 1e-12], [0.5, 0, 1 - 2 ** -30],
                [1e-15, 1e-15, 1e-15], [0.999999, 0.000001, 0.5], [0.25, 0.75, 0.125]]
    frac[6:9] = (np.floor(frac[6:9] * np.array(shape)) + 1 - 1e-11) / np.array(shape)   # just below a face
    x = np.array(origin) + frac * np.array(shape) * np.array(h)
    bits = rng.integers(0, 8, n).astype(np.int32)
    more = rng.integers(0, 8, n).astype(np.int32)
    pc.add(x, np.zeros((n, 3)), np.full(n, 1e-4), np.full(n, 2500.0), np.ones(n))

    @ti.kernel
    def keep(xs: ti.types.ndarray(), b: ti.types.ndarray(), b2: ti.types.ndarray()):
        for p in range(n):
            pc.remember_start(p, ti.Vector([xs[p, 0], xs[p, 1], xs[p, 2]], dt=ti.f64), b[p])
        for p in range(n):
            pc.add_start_bits(p, b2[p])

    @ti.kernel
    def back(out: ti.types.ndarray(), b: ti.types.ndarray(), here: ti.types.ndarray(), off: ti.types.ndarray()):
        for p in range(n):
            s = pc.started_at(p)
            own = pc.cell_index(s)
            s_here = pc.started_at_from(p, own)                         # the kernels' shortcut
            other = ti.Vector([(own[0] + 1) % 7, own[1], (own[2] + 3) % 11])
            s_off = pc.started_at_from(p, other)                        # another cell: decoded
            for a in ti.static(range(3)):
                out[p, a] = s[a]
                here[p, a] = s_here[a]
                off[p, a] = s_off[a]
            b[p] = pc.start_bits(p)

    keep(x, bits, more)
    out, here, off = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    got = np.zeros(n, np.int32)
    back(out, got, here, off)
    np.testing.assert_array_equal(here, out)
    np.testing.assert_array_equal(off, out)
    err = np.abs(out - x) / np.array(h)
    assert START_ERROR_CELLS <= 2.0 ** -29 * 1.03
    assert err.max() <= START_ERROR_CELLS, err.max()
    np.testing.assert_array_equal(got, bits | more)


def test_compaction_drops_removed_parcels_and_moves_only_the_last_live_ones(fresh_taichi):
    """``compact`` (a step whose parcels left, between sorts): the removed parcels are gone,
    every live one keeps all its fields, and only live parcels from beyond the new count
    moved, each into a removed parcel's slot: the others keep their slots (and so their
    order by cell)."""
    pc, given, rng, _, _ = _random_store(400, 333, 11)
    n = 333
    removed = np.concatenate([rng.choice(n - 10, 40, replace=False), [n - 1, n - 3]])
    _remove(pc, removed)
    pc.compact()

    live = n - len(removed)
    assert pc.n == live
    ids = pc.scalars["id"].to_numpy()[:live].astype(int)
    assert sorted(ids) == sorted(set(range(n)) - set(removed.tolist()))
    kept = np.setdiff1d(np.arange(live), removed)
    np.testing.assert_array_equal(ids[kept], kept)              # slots not removed: not moved
    assert np.all(ids[np.intersect1d(removed, np.arange(live))] >= live)
    _assert_each_parcel_keeps_its_fields(pc, given, ids)
    assert np.all(pc.cell.to_numpy()[:live] >= 0)

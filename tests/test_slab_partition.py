"""The scatters' slab partition (``solver.parcels.slab_partition``, ``Interphase.scatter``):
blocks of parcels, a thread each, that own x-slabs of the grid deposit what one thread
deposits, each parcel once, sorted or not, and a step under the partition repeats bit for
bit."""

import numpy as np
import pytest

from reactor_designer.bench import bubbling_box_scene
from scenes import model_in_two_blocks

SHARES_ONE_MODEL = True
SUMS = ("eps_s", "k_cell", "k_us_cell", "s_vol", "s_vol_v", "s_vol_v2", "s_wd3", "count")
DT = 5e-4


@pytest.fixture(scope="module")
def model():
    m = model_in_two_blocks(bubbling_box_scene(8000, parcels_per_cell=4.0))
    m.initialize()
    for _ in range(5):
        m.step(DT)
    return m


def _sums(m):
    m.interphase.deposit(DT)
    return {k: getattr(m.interphase, k).to_numpy().copy() for k in SUMS}


def _volumes(pc):
    d = pc.d.to_numpy()[: pc.n].astype(float)
    return pc.w.to_numpy()[: pc.n].astype(float) * np.pi / 6.0 * d ** 3


def _assert_same_sums(a, b):
    for k in SUMS:
        scale = np.abs(b[k]).max()
        np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-12 * scale, err_msg=k)


def test_partitioned_deposit_is_the_one_thread_deposit_each_parcel_once(model):
    pc = model.parcels
    part = pc.partition
    n = pc.n
    starts = part.p_start.to_numpy()
    assert part.on and 0 < starts[1] < n          # two blocks, neither empty
    split = _sums(model)
    assert int(split["count"].sum()) == n
    vol = _volumes(pc).sum()
    assert split["s_vol"].sum() == pytest.approx(vol, rel=1e-12)
    assert split["eps_s"].sum() * model.scene.grid.cell_volume == pytest.approx(vol, rel=1e-12)
    assert not part.deferred.to_numpy()[:n].any()  # the second pass leaves no mark behind
    part.reset()                                   # one block: every parcel on one thread
    try:
        one = _sums(model)
    finally:
        part.update(pc.cell, n)
    _assert_same_sums(split, one)


def test_partition_of_unsorted_parcels_deposits_each_parcel_once(model):
    pc = model.parcels
    sorted_state = pc.to_numpy()
    ref = _sums(model)
    perm = np.random.default_rng(3).permutation(pc.n)
    pc.from_numpy({k: v[perm] for k, v in sorted_state.items()})
    try:
        shuffled = _sums(model)
    finally:
        pc.from_numpy(sorted_state)
    assert int(shuffled["count"].sum()) == pc.n
    _assert_same_sums(shuffled, ref)


def test_step_under_the_partition_repeats_bit_for_bit_and_is_the_one_thread_step(model):
    pc = model.parcels
    st = model.state()

    def step(one_block=False):
        model.load_state(st)
        if one_block:
            pc.partition.reset()
        model.step(DT)
        return pc.x.to_numpy()[: pc.n].copy(), model.gas.p.to_numpy().copy()

    x1, p1 = step()
    x2, p2 = step()
    np.testing.assert_array_equal(x1, x2)
    np.testing.assert_array_equal(p1, p2)
    x3, p3 = step(one_block=True)
    model.load_state(st)
    # the same step up to the order of its sums: positions to well under a micrometre (a
    # parcel at one of the correction's thresholds may take the other branch), the pressure
    # to the solver's tolerance
    moved = np.abs(x1 - x3).max(axis=1)
    assert np.quantile(moved, 0.999) < 1e-9
    assert np.abs(p1 - p3).max() < 1e-6 * np.abs(p3 - p3.min()).max()


def test_a_resumed_state_keeps_the_cut_of_the_last_sort_and_steps_as_the_continued_run(model):
    """A checkpoint falls between sorts: the cut in use was made from where the parcels were
    at the last sort, and a resumed run that cut anew from where they are now would sum in
    another order and leave the continued run in the last bits."""
    pc = model.parcels
    part = pc.partition
    g = model.scene.grid
    st0 = model.state()
    # since the sort, parcel 0 (the first of block 0) has drifted into the far slab
    x = st0["parcels/x"].copy()
    x[0, 0] = g.origin[0] + (g.shape[0] - 0.5) * g.cell_size[0]
    st = dict(st0, **{"parcels/x": x})
    model.load_state(st)
    np.testing.assert_array_equal(part.state()["p_start"], st0["partition/p_start"])
    np.testing.assert_array_equal(part.state()["i_start"], st0["partition/i_start"])
    cut = part.state()
    part.update(pc.cell, pc.n)              # the cut that loading would make from them now
    assert not np.array_equal(part.state()["p_start"], cut["p_start"])
    part.load_state(cut)
    try:
        model.step(DT)
        x_cont, p_cont = pc.x.to_numpy()[: pc.n].copy(), model.gas.p.to_numpy().copy()
        model.load_state(st)
        model.step(DT)
        np.testing.assert_array_equal(pc.x.to_numpy()[: pc.n], x_cont)
        np.testing.assert_array_equal(model.gas.p.to_numpy(), p_cont)
    finally:
        model.load_state(st0)

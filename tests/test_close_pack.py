"""The close-pack projection (``solver.solids.close_pack``): its rounds move only the parcels
beside an overpacked cell, and each moved parcel carries its share of the solids fraction, so
that what the rounds leave is the deposit of where the parcels end, with no deposit of every
parcel between rounds."""

import numpy as np
import pytest

from reactor_designer.bench import bubbling_box_scene
from scenes import model_in_two_blocks

DT = 5e-4


@pytest.fixture(scope="module")
def overpacked():
    return _squeezed()


def _squeezed():
    """A bubbling box under the slab partition (two blocks: the plain adds and the one-thread
    pass both run), its bed's lower half squeezed to 0.7 of its height: overpacked."""
    m = model_in_two_blocks(bubbling_box_scene(8000, parcels_per_cell=4.0))
    m.initialize()
    m.step(DT)
    pc = m.parcels
    x = pc.x.to_numpy()
    n = pc.n
    z = x[:n, 2]
    z_top = np.quantile(z, 0.5)
    low = z < z_top
    x[:n, 2] = np.where(low, 0.7 * z, z)
    pc.x.from_numpy(x)
    pc.update_cells()
    return m


def _volumes(pc):
    d = pc.d.to_numpy()[: pc.n].astype(float)
    return pc.w.to_numpy()[: pc.n].astype(float) * np.pi / 6.0 * d ** 3


def test_projection_rounds_leave_the_deposit_of_where_the_parcels_end(overpacked):
    m = overpacked
    ip, pc, proj = m.interphase, m.parcels, m.solids.projection
    ip.deposit_volume()
    before = ip.eps_s.to_numpy().copy()
    x0 = pc.x.to_numpy()[: pc.n].copy()
    assert before.max() > proj.eps_cp + 0.05            # overpacked, as the squeeze meant
    proj.project()
    assert proj.last_rounds >= 2
    carried = ip.eps_s.to_numpy().copy()
    x1 = pc.x.to_numpy()[: pc.n].copy()
    ip.deposit_volume()                                 # every parcel again, where it ended
    fresh = ip.eps_s.to_numpy()
    np.testing.assert_allclose(carried, fresh, rtol=0, atol=1e-12 * fresh.max())
    # the rounds moved parcels and relieved the peak; the solids volume is what the parcels hold
    assert fresh.max() < before.max() - 0.02
    cell_volume = float(np.prod(m.scene.grid.cell_size))
    assert carried.sum() * cell_volume == pytest.approx(_volumes(pc).sum(), rel=1e-12)
    # only parcels beside the overpacked region moved: none in the bed's untouched top
    moved = np.abs(x1 - x0).max(axis=1) > 0
    assert 0 < moved.sum() < pc.n
    z_bed_top = np.quantile(x0[:, 2], 0.99)
    h = m.scene.grid.cell_size[2]
    far = x0[:, 2] > z_bed_top - h
    assert far.any() and not moved[far].any()


def test_the_correction_deposits_the_fraction_where_it_leaves_the_parcels():
    """The packing correction deposits each parcel's volume where it leaves it, for the
    projection (``PackingCorrection.correct``): that is the deposit of every parcel after it,
    to rounding, including the parcels it moved, the ones the one-thread pass ran and none
    that left through the outlet."""
    m = _squeezed()
    ip, pc, s = m.interphase, m.parcels, m.solids
    # the correction's own steps, up to the projection
    ip.deposit_volume()
    predicted = ip.eps_s.to_numpy().copy()
    x0 = pc.x.to_numpy()[: pc.n].copy()
    s.packing.solve(DT)
    s.reaction.reset()
    ip.clear_corrected_fraction()
    ip.scatter_passes(s._correct, pc.n, DT)
    ip.take_corrected_fraction()
    carried = ip.eps_s.to_numpy().copy()
    live = pc.cell.to_numpy()[: pc.n] >= 0
    moved = np.abs(pc.x.to_numpy()[: pc.n] - x0).max(axis=1) > 0
    assert moved[live].sum() > pc.n // 10               # the overpacked bed was corrected
    ip.deposit_fraction()                               # every live parcel, where it is
    fresh = ip.eps_s.to_numpy()
    np.testing.assert_allclose(carried, fresh, rtol=0, atol=1e-12 * fresh.max())
    assert np.abs(fresh - predicted).max() > 1e-3       # not the predicted state's
    cell_volume = float(np.prod(m.scene.grid.cell_size))
    assert carried.sum() * cell_volume == pytest.approx(_volumes(pc)[live].sum(), rel=1e-12)

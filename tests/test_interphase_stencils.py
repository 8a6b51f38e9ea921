"""The interpolation stencils' fast path: in a deep cell (``GridGeometry.deep``: the cell and
its 26 neighbours are gas, none across a periodic face) the trilinear stencils index their
corners unchecked. That must find the same corners as the checked fold: the interpolations
at any point read the same values whether the fast path is taken or not (bit for bit where
the depth is tested at each corner; to a few ulps where the stencil's loop is compiled twice,
with and without the folds, and each copy contracts its multiply-adds in its own way: a wrong
corner would be off by the field's size), and only cells whose whole neighbourhood is gas are
deep; and ``interp_face_vector``, which reads
the three face stencils as four pairs of faces each, reads what ``interp_face_field`` reads,
to the rounding of its f32 sums."""
import dataclasses

import numpy as np
import pytest
import taichi as ti

from scenes import box_scene
from solver.model import Model
from solver.scene import Box

SIZE, SHAPE = (0.06, 0.05, 0.08), (6, 5, 8)


def _scene(periodic):
    sc = box_scene(SIZE, SHAPE, periodic=periodic)
    if periodic[0]:
        return sc
    # a step in the vessel: the upper half is only 4 cells wide, so the grid has solid cells
    # inside it, and their neighbours are folded onto
    lower = Box((0.0, 0.0, 0.0), (0.06, 0.05, 0.04))
    upper = Box((0.0, 0.0, 0.04), (0.04, 0.05, 0.08))
    return dataclasses.replace(sc, vessel=dataclasses.replace(sc.vessel, sections=(lower, upper)))


def _deep_by_definition(fluid):
    """Each cell, looked at one by one: gas, and so are its 26 neighbours, all in the grid."""
    n = fluid.shape
    out = np.zeros(n, dtype=bool)
    for I in np.ndindex(*n):
        ok = True
        for off in np.ndindex(3, 3, 3):
            J = tuple(I[b] + off[b] - 1 for b in range(3))
            if any(J[b] < 0 or J[b] >= n[b] for b in range(3)) or not fluid[J]:
                ok = False
                break
        out[I] = ok
    return out


@ti.kernel
def _probe(ip: ti.template(), fld: ti.template(), u0: ti.template(), u1: ti.template(), u2: ti.template(),
           xs: ti.types.ndarray(), out: ti.types.ndarray()):
    for p in range(xs.shape[0]):
        x = ti.Vector([xs[p, 0], xs[p, 1], xs[p, 2]])
        own = ip.own_cell(x)
        out[p, 0] = ip.interp_cell(fld, x, own)
        out[p, 1] = ip.interp_face_field(u0, 0, x, own, 0.0)
        out[p, 2] = ip.interp_face_field(u1, 1, x, own, 0.0)
        out[p, 3] = ip.interp_face_field(u2, 2, x, own, 0.0)
        v = ip.interp_face_vector([u0, u1, u2], x, own)
        for a in ti.static(range(3)):
            out[p, 4 + a] = v[a]


@pytest.mark.parametrize("periodic", [(False, False, False), (True, False, True)], ids=["walls_and_step", "periodic"])
def test_deep_cells_interpolate_as_the_folded_stencil(periodic):
    m = Model(_scene(periodic))
    g, ip = m.gas, m.interphase
    fluid = m.geometry.fluid
    deep = g.deep.to_numpy().astype(bool)
    np.testing.assert_array_equal(deep, _deep_by_definition(fluid))
    if periodic[0]:
        # a periodic face is no wall, but the fast path does not wrap: the first and last
        # cells of a periodic axis are not deep
        assert not deep[0].any() and not deep[-1].any()
    assert 0 < deep.sum() < fluid.sum()
    rng = np.random.default_rng(3)
    g.eps_g.from_numpy(rng.uniform(0.4, 1.0, SHAPE))
    for a in range(3):
        g.u[a].from_numpy(rng.normal(0.0, 1.0, g.u[a].shape))
    # points in gas cells, deep and not
    h = np.array(SIZE) / np.array(SHAPE)
    cells = np.argwhere(fluid)
    pick = cells[rng.integers(0, len(cells), 4000)]
    xs = (pick + rng.uniform(0.0, 1.0, pick.shape)) * h
    fast = np.zeros((len(xs), 7))
    _probe(ip, g.eps_g, g.u[0], g.u[1], g.u[2], xs, fast)
    g.deep.fill(0)                       # every cell through the checked fold
    folded = np.zeros((len(xs), 7))
    _probe(ip, g.eps_g, g.u[0], g.u[1], g.u[2], xs, folded)
    in_deep = deep[tuple(pick.T)]
    assert in_deep.sum() > 500 and (~in_deep).sum() > 500
    scale = max(np.abs(g.u[a].to_numpy()).max() for a in range(3))
    # interp_face_field tests the depth at each corner: the same code either way
    np.testing.assert_array_equal(fast[:, 1:4], folded[:, 1:4])
    # interp_cell (f64) and interp_face_vector (f32 sums) run a loop of their own in a deep
    # cell: the same corners, to the rounding of each loop's own code
    eg_scale = np.abs(g.eps_g.to_numpy()).max()
    np.testing.assert_allclose(fast[:, 0], folded[:, 0], rtol=0.0, atol=4 * 2.0 ** -52 * eg_scale)
    np.testing.assert_allclose(fast[:, 4:], folded[:, 4:], rtol=0.0, atol=8 * 2.0 ** -23 * scale)
    # the vector sums in f32 (the packing velocity's type), its weights rounded in another
    # grouping: each of the eight terms and the sum within a few f32 ulps of the loop's
    np.testing.assert_allclose(fast[:, 4:], fast[:, 1:4], rtol=0.0, atol=8 * 2.0 ** -23 * scale)

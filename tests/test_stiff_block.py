"""The stiff block of a face system (``solver.stiff_block``): the cells coupled above its
threshold solved exactly inside the CG's preconditioner (the implicit packing's close-pack
islands)."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from scenes import box_scene
from solver.gas import GasFields
from solver.grid import build_geometry
from solver.linear_system import FaceSystem
from solver.stiff_block import STIFF_COUPLING
from test_gas import MG_GRIDS, _coupling_sums, _load_couplings


def _island_system(scene, seed, stiff_coupling=STIFF_COUPLING, max_cells=None, islands=3, f=None):
    """A FaceSystem shaped like the packing's: the identity plus a diffusion whose couplings
    are 1e-4 to 1e-2 on most faces and 1e2 to 1e7 (log-uniform) on the faces inside a few
    blobs of cells (the islands at close pack). Returns (fields, system, fluid, couplings)."""
    if f is None:
        f = GasFields(scene, build_geometry(scene))
    sy = FaceSystem(f, preconditioner="mg", stiff_coupling=stiff_coupling)
    if max_cells is not None and sy.block is not None:
        sy.block.max_cells = max_cells
    rng = np.random.default_rng(seed)
    n = np.array(f.shape)
    fluid = f.fluid.to_numpy().astype(bool)
    centres = [rng.uniform(0, n) for _ in range(islands)]
    radii = [rng.uniform(1.5, 3.0) for _ in range(islands)]
    cfs = []
    for a in range(3):
        shape = sy.cf[a].shape
        c = rng.uniform(1e-4, 1e-2, shape)
        # a face's position: the cell centres either side of it
        pos = np.indices(shape).astype(float) + 0.5
        pos[a] -= 0.5
        for centre, radius in zip(centres, radii):
            inside = sum((pos[b] - centre[b]) ** 2 for b in range(3)) <= radius ** 2
            c = np.where(inside, 10.0 ** rng.uniform(2.0, 7.0, shape), c)
        cfs.append(_load_couplings(sy, f, scene, a, c))
    sy.diag.from_numpy(np.where(fluid, 1.0 + _coupling_sums(cfs), 0.0))
    return f, sy, fluid, cfs


def _sparse_matrix(sy, fluid, cfs, periodic):
    """The system's matrix on its gas cells (as ``FaceSystem._apply``), sparse."""
    n = fluid.shape
    idx = np.arange(fluid.size).reshape(n)
    rows, cols, vals = [idx[fluid]], [idx[fluid]], [sy.diag.to_numpy()[fluid]]
    for a in range(3):
        for side in (0, 1):
            face = np.indices(n)
            face[a] += side
            other = np.indices(n)
            other[a] += 2 * side - 1
            if periodic[a]:
                other[a] %= n[a]
            ok = fluid & (other[a] >= 0) & (other[a] < n[a])
            c = cfs[a][tuple(face)]
            ok &= c != 0.0
            J = np.ravel_multi_index(tuple(np.clip(other[b], 0, n[b] - 1) for b in range(3)), n)
            rows.append(idx[ok])
            cols.append(J[ok])
            vals.append(-c[ok])
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(fluid.size,) * 2)
    keep = np.flatnonzero(fluid.ravel())
    return A[keep][:, keep].tocsc(), keep


def _stiff_cells(fluid, cfs, periodic, threshold):
    """The gas cells with an interior face coupled above ``threshold`` (linear indices)."""
    n = fluid.shape
    stiff = np.zeros(n, bool)
    for a in range(3):
        c = cfs[a]
        lo, hi = [slice(None)] * 3, [slice(None)] * 3
        lo[a], hi[a] = slice(0, -1), slice(1, None)
        stiff |= c[tuple(lo)] > threshold
        stiff |= c[tuple(hi)] > threshold
    return np.flatnonzero((stiff & fluid).ravel())


@pytest.mark.parametrize("grid", sorted(MG_GRIDS))
def test_stiff_block_is_the_cells_coupled_above_its_threshold(fresh_taichi, grid):
    """The block holds exactly the gas cells with a face coupled above the threshold, and its
    factorisation solves that principal submatrix of the system."""
    scene = MG_GRIDS[grid]()
    f, sy, fluid, cfs = _island_system(scene, seed=1)
    block = sy.block
    block.setup()
    expected = _stiff_cells(fluid, cfs, scene.grid.periodic, STIFF_COUPLING)
    assert expected.size > 10
    np.testing.assert_array_equal(block.cells, expected)
    A, keep = _sparse_matrix(sy, fluid, cfs, scene.grid.periodic)
    pos = np.searchsorted(keep, expected)
    B = A[pos][:, pos]
    b = np.random.default_rng(2).standard_normal(expected.size)
    exact = spla.spsolve(B, b)
    assert np.abs(block.lu.solve(b) - exact).max() <= 1e-9 * np.abs(exact).max()


@pytest.mark.parametrize("grid", sorted(MG_GRIDS))
def test_stiff_block_preconditioner_is_symmetric_positive(fresh_taichi, grid):
    """CG needs a symmetric positive preconditioner: with the block around the V-cycle,
    u . M(v) = v . M(u) and u . M(u) > 0 on the gas cells for random u, v; and applying it
    leaves the CG's residual as it was, bit for bit."""
    scene = MG_GRIDS[grid]()
    f, sy, fluid, _ = _island_system(scene, seed=5)
    sy.mg.setup()
    sy.block.setup()
    assert sy.block.active
    rng = np.random.default_rng(11)
    u, v = (np.where(fluid, rng.standard_normal(f.shape), 0.0) for _ in range(2))
    out = []
    for vec in (u, v):
        sy.r.from_numpy(vec)
        sy._precondition_and_direction(1)
        np.testing.assert_array_equal(sy.r.to_numpy(), vec)
        out.append(np.where(fluid, sy.z.to_numpy(), 0.0))
    Mu, Mv = out
    assert abs(u.ravel() @ Mv.ravel() - v.ravel() @ Mu.ravel()) <= 1e-10 * abs(u.ravel() @ Mu.ravel())
    assert u.ravel() @ Mu.ravel() > 0.0 and v.ravel() @ Mv.ravel() > 0.0


def _solve(scene, seed, **kw):
    f, sy, fluid, cfs = _island_system(scene, seed, **kw)
    b = np.where(fluid, np.random.default_rng(seed + 100).uniform(0.0, 0.6, f.shape), 0.0)
    sy.rhs.from_numpy(b)
    target = 1e-9 * np.abs(b).sum()
    sy.solve_system(target)
    assert sy.converged()
    A, keep = _sparse_matrix(sy, fluid, cfs, scene.grid.periodic)
    x = sy.x.to_numpy().ravel()[keep]
    # the answer satisfies the system to the CG's target (an independent residual)
    assert np.abs(b.ravel()[keep] - A @ x).sum() <= target
    return sy, x, spla.spsolve(A, b.ravel()[keep])


def test_stiff_islands_converge_in_a_few_iterations(fresh_taichi):
    """Islands coupled 1e2-1e7 in a system that is nearly the identity elsewhere (the
    packing's at close pack) take the V-cycle-preconditioned CG many iterations; with the
    block solved exactly inside the preconditioner it takes a few, to the same solution (a
    sparse direct solve here)."""
    scene = box_scene((0.16, 0.16, 0.32), (16, 16, 32))
    plain, x_plain, exact = _solve(scene, seed=7, stiff_coupling=None)
    blocked, x_block, _ = _solve(scene, seed=7)
    assert blocked.block.last_cells > 100
    assert plain.last_iterations >= 20, plain.last_iterations
    assert blocked.last_iterations <= 5, blocked.last_iterations
    for x in (x_plain, x_block):
        assert np.abs(x - exact).max() <= 1e-6 * np.abs(exact).max()


def test_too_large_a_block_is_left_out(fresh_taichi):
    """A block of more cells than ``max_cells`` is not factorised: the solve goes with the
    V-cycle alone, to the same solution."""
    scene = box_scene((0.16, 0.16, 0.32), (16, 16, 32))
    sy, x, exact = _solve(scene, seed=7, max_cells=50)
    assert not sy.block.active and sy.block.last_cells == 0
    assert np.abs(x - exact).max() <= 1e-6 * np.abs(exact).max()


def test_stiff_block_solve_repeats_bit_for_bit(fresh_taichi):
    """The block's cells are found by parallel threads in any order and sorted: the same
    system solved twice gives the same answer bit for bit."""
    scene = box_scene((0.16, 0.16, 0.32), (16, 16, 32))
    f, sy, fluid, _ = _island_system(scene, seed=9)
    b = np.where(fluid, np.random.default_rng(3).uniform(0.0, 0.6, f.shape), 0.0)
    answers = []
    for _ in range(2):
        sy.rhs.from_numpy(b)
        sy.solve_system(1e-9 * np.abs(b).sum())
        answers.append(sy.x.to_numpy())
    assert sy.block.last_cells > 0
    np.testing.assert_array_equal(answers[0], answers[1])

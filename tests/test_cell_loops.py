"""The grid loops of ``solver.cell_loops``: every cell exactly once, however the rows are cut
into tasks (issue 16: the chunked rows that keep both threads busy on a grid whose first axis
is short)."""
import numpy as np
import pytest
import taichi as ti

from solver.cell_loops import for_cells, sum_cells


@pytest.mark.parametrize("chunks", [1, 3, 4, 35, 64])
def test_for_cells_visits_every_cell_once_whatever_the_chunks(fresh_taichi, monkeypatch, chunks):
    """Each cell of a 5 x 7 x 3 grid (35 rows, which 3, 4 and 64 chunks do not divide; 64 is
    more chunks than rows) is visited exactly once, by the parallel loop and by the serial
    one, and ``sum_cells`` over the same grid counts every cell once."""
    monkeypatch.setenv("REACTOR_DESIGNER_GRID_CHUNKS", str(chunks))
    shape = (5, 7, 3)
    count = ti.field(ti.i32, shape=shape)
    partial = ti.field(ti.f64, shape=64)

    @ti.func
    def visit(I, ctx: ti.template()):
        ti.atomic_add(count[I], 1)

    @ti.func
    def one(I, ctx: ti.template()):
        return 1.0

    @ti.kernel
    def run(serial: ti.template()):
        for_cells(shape, serial, visit, 0)

    @ti.kernel
    def total(serial: ti.template()) -> ti.f64:
        return sum_cells(shape, serial, one, 0, partial)

    for serial in (False, True):
        count.fill(0)
        run(serial)
        assert (count.to_numpy() == 1).all(), (chunks, serial)
        assert total(serial) == float(np.prod(shape))

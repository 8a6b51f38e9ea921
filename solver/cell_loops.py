"""Loops over the cells (or faces) of a grid in the form each backend runs fastest.

``for_cells(shape, serial, body, ctx)`` calls ``body(I, ctx)`` for every index ``I`` of
``shape``; ``ctx`` is any compile-time value the body needs (a tuple of fields, a level). It
is a top-level loop: call it at the top level of a kernel (or of a ``ti.func`` called there).

* CPU: the rows (i, j) cut into ``runtime.grid_row_chunks()`` chunks (two per thread), each
  chunk a Taichi task of its own, the innermost (contiguous) axis a plain counted loop the
  compiler vectorises. Taichi's CPU backend hands a parallel loop to its threads in tasks of
  at least 512 iterations, so the loop over the first axis alone (37 or 40 cells on the
  bench and FCC grids) was one task on one thread; each chunk is therefore the first
  iteration of a task of 512 (the others do nothing). Measured on the 2-core VM, 2 threads
  (2026-12-24, a 7-point stencil, median of 5 x 20 launches): 0.37 -> 0.29 ms on 37 x 37 x
  73 cells, 1.37 -> 0.91 ms on 40 x 40 x 200. Before that the first-axis loop had replaced
  one flat ``ti.grouped(ti.ndrange(...))`` loop (0.43 against 0.97 ms on 37 x 37 x 73: the
  flat loop does not vectorise).
* GPU: one flat parallel loop over every index (rows would leave most of the device idle).

``sum_cells(shape, serial, body, ctx, partial)`` returns the sum of ``body(I, ctx)`` (dot
products, residual norms): on the CPU each chunk sums its rows in order into ``partial[c]``
(a field of at least ``grid_row_chunks()`` f64) and one thread then adds the chunks in order,
so the sum is the same whatever the threads' timing. ``serial`` (``runtime.serial_loops``)
runs either on one thread.
"""
import taichi as ti

from . import runtime


#: the fewest iterations of a task of Taichi's CPU backend (``cpu_block_dim_adaptive``, on by
#: default, which ``ti.loop_config(block_dim=)`` does not override; for the few thousand
#: iterations of a chunked loop it is exactly this)
TASK_ITERATIONS = 512


def _chunked(serial) -> bool:
    """Whether a grid loop runs as row chunks (the CPU, parallel, more than one chunk)."""
    return runtime.outer_axis_loops() and not serial and runtime.grid_row_chunks() > 1


@ti.func
def _for_row_chunks(shape: ti.template(), body: ti.template(), ctx: ti.template()):
    """The rows (i, j) of ``shape`` cut into ``runtime.grid_row_chunks()`` chunks, each the
    first iteration of a task of its own (the other iterations of a task do nothing)."""
    rows = ti.static(shape[0] * shape[1])
    chunks = ti.static(min(runtime.grid_row_chunks(), rows))
    for t in range(chunks * TASK_ITERATIONS):
        if t % TASK_ITERATIONS == 0:
            c = t // TASK_ITERATIONS
            for r in range(c * rows // chunks, (c + 1) * rows // chunks):
                i = r // shape[1]
                j = r % shape[1]
                for k in range(shape[2]):
                    body(ti.Vector([i, j, k]), ctx)


@ti.func
def for_cells(shape: ti.template(), serial: ti.template(), body: ti.template(), ctx: ti.template()):
    if ti.static(_chunked(serial)):
        _for_row_chunks(shape, body, ctx)
    elif ti.static(runtime.outer_axis_loops()):
        ti.loop_config(serialize=serial)
        for i in range(shape[0]):
            for j in range(shape[1]):
                for k in range(shape[2]):
                    body(ti.Vector([i, j, k]), ctx)
    else:
        ti.loop_config(serialize=serial)
        for I in ti.grouped(ti.ndrange(*shape)):
            body(I, ctx)


@ti.func
def sum_cells(shape: ti.template(), serial: ti.template(), body: ti.template(), ctx: ti.template(),
              partial: ti.template()):
    """The sum of ``body(I, ctx)`` over every index (the body may also write fields), in an
    order fixed by the grid and the chunk count (CPU) whatever the threads' timing."""
    s = 0.0
    if ti.static(_chunked(serial)):
        rows = ti.static(shape[0] * shape[1])
        chunks = ti.static(min(runtime.grid_row_chunks(), rows, partial.shape[0]))
        for t in range(chunks * TASK_ITERATIONS):
            if t % TASK_ITERATIONS == 0:
                c = t // TASK_ITERATIONS
                acc = 0.0
                for r in range(c * rows // chunks, (c + 1) * rows // chunks):
                    i = r // shape[1]
                    j = r % shape[1]
                    for k in range(shape[2]):
                        acc += body(ti.Vector([i, j, k]), ctx)
                partial[c] = acc
        ti.loop_config(serialize=True)
        for c in range(chunks):
            s += partial[c]
    elif ti.static(runtime.outer_axis_loops()):
        ti.loop_config(serialize=serial)
        for i in range(shape[0]):
            row = 0.0
            for j in range(shape[1]):
                for k in range(shape[2]):
                    row += body(ti.Vector([i, j, k]), ctx)
            s += row
    else:
        ti.loop_config(serialize=serial)
        for I in ti.grouped(ti.ndrange(*shape)):
            s += body(I, ctx)
    return s

"""Loops over the cells (or faces) of a grid in the form each backend runs fastest.

``for_cells(shape, serial, body, ctx)`` calls ``body(I, ctx)`` for every index ``I`` of
``shape``; ``ctx`` is any compile-time value the body needs (a tuple of fields, a level). It
is a top-level loop: call it at the top level of a kernel (or of a ``ti.func`` called there).

* CPU: a parallel loop over the first axis with the other two inside, so that the
  innermost (contiguous) axis is a plain counted loop the compiler vectorises. Measured on
  the 2-core VM (37 x 37 x 73 f64, 2 threads): a 7-point stencil 0.43 ms against 0.97 ms as
  one flat ``ti.grouped(ti.ndrange(...))`` loop, a copy 0.16-0.18 ms against 0.19-0.24 ms.
* GPU: one flat parallel loop over every index (the first axis alone would leave most of
  the device idle).

``sum_cells(shape, serial, body, ctx)`` returns the sum of ``body(I, ctx)`` (dot products,
residual norms); on the CPU each index of the first axis sums its row first, so that
Taichi's per-thread partial sums apply (they do only in the top-level loop's own body).
``serial`` (``runtime.serial_loops``) runs either on one thread.
"""
import taichi as ti

from . import runtime


@ti.func
def for_cells(shape: ti.template(), serial: ti.template(), body: ti.template(), ctx: ti.template()):
    if ti.static(runtime.outer_axis_loops()):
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
def sum_cells(shape: ti.template(), serial: ti.template(), body: ti.template(), ctx: ti.template()):
    """The sum of ``body(I, ctx)`` over every index (the body may also write fields); on the
    CPU each outer index sums its inner two axes first, so that Taichi's per-thread partial
    sums apply to the outer loop."""
    s = 0.0
    if ti.static(runtime.outer_axis_loops()):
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

"""Deposition of parcels to the grid and interpolation of grid fields to parcels.

Shared by every solids model. Kernels:

* ``deposit``: one pass over parcels. Trilinear weights to the eight surrounding cell
  centres give the solids volume fraction; a weight that would fall on a cell outside the
  vessel is folded back into the parcel's own cell (the mirror rule at a flat wall), so a
  uniform bed deposits a uniform eps_s up to the walls and the deposited volume equals the
  parcels' volume exactly. The implicit drag sums ``k_drag`` and ``k_drag_us`` go to the
  cells with the same weights, and each face takes the mean of its two cells' sums, as it
  takes the mean of their solids fractions (``eps_face``): the transpose of how a parcel
  reads the faces (``interp_faces``: each cell's mean of its two faces, interpolated from the
  cell centres), so the drag the gas pays is the drag the parcels feel (a cell-centred
  deposit averaged to faces read back by a face-centred interpolation is not a transpose,
  and in a bubbling bed the two differed by several per cent of the bed weight).
  A face-centred stencil (faces read and deposited trilinearly about the faces) is also a
  transpose, but it sees the layers a packed bed forms at the cell faces (where the packing
  projection leaves parcels, between the cell-centred nodes it drains): on the tiny demo bed
  the faces read solids fractions alternating 0.75/0.49/0.68 against the cells' 0.56-0.59,
  and since the face pressure gradient K (u - u_s)/eps_f is convex in the face's fraction the
  bed's drag came out some 30 % above the cells' Ergun; the cell means read 0.59-0.61.
  Walls and inlets are treated as said below. The sums are those of the
  push's semi-implicit drag: with the deposited rate D and the parcel's last non-drag
  acceleration a, the parcel receives ``D/(1 + dt D) (u_g - v - dt a)`` per unit mass, so
  the gas gets ``K = sum m D/(1 + dt D)`` and ``K U_s = sum m D/(1 + dt D) (v + dt a)``.
  The face's solids fraction (the gas fraction ``eps_face`` of the momentum equation, the
  same mean of the two cells that the continuity flux uses) is the transpose of the
  parcels' reading of the pressure gradient, so the pressure force on the gas and on the
  parcels is the pressure drop, without a remainder. Wall faces take no share (the gas there is at rest and
  unsolved); inlet and outlet faces keep theirs, per unit volume of their half cell, and
  the pressure gradient on an inlet face follows from that half cell's momentum balance
  (``GasFields.inlet_gradient``), which also gives the inlet pressure of ``pressure_drop_Pa``. The same pass gathers per-cell (nearest-grid-point) statistics the
  collision models need: volume-weighted mean velocity and its variance per direction,
  the Sauter diameter and the parcel count; and, trilinear again, the eps_s-weighted
  velocity from which the mean solids velocity at a parcel is interpolated.
* ``face_data``: after the gas step, per gas cell the mean over its two faces of each axis
  of the face's gas velocity, pressure gradient and solid-stress gradient along that axis
  (``face_at_cells``, a 3x2 f32 matrix, 3x3 with the stress gradient; ``face_value``
  gives one face's), so that the
  parcel push gathers them (six or nine) in one trilinear pass over the cell centres
  (``interp_faces``). ``face_pressure_gradient`` returns one axis's face gradients for the
  diagnostics (the inlet pressure of ``pressure_drop_Pa``). At boundary faces the pressure
  gradient on a wall face is taken from the interior face across its cell, on an inlet face
  from the half cell's momentum balance; the stress gradient is zero there (walls act by
  reflection).
* ``deposit_volume``: the solids fraction of the predicted state, for the packing
  projection, with that state's per-cell volume, momentum and centroid (nearest grid
  point). ``Model.solids_fraction`` calls it again after a step for the end-of-step state.
* the interpolations to a parcel (``interp_cell``, ``interp_faces``, ``interp_face_field``,
  with the same fold) come from ``solver.interpolation``.

Solids velocity statistics are volume-weighted (mass-weighted for a single density).
"""
import math

import numpy as np
import taichi as ti

from . import runtime
from .grid import INLET, INTERIOR, OUTLET
from .interpolation import Interpolation

f32, f64 = ti.f32, ti.f64
# Taichi's CPU backend hands a parallel range-for to its threads in tasks of at least 512
# iterations (codegen_cpu.cpp, ``cpu_block_dim_adaptive``, on by default: max(512, items /
# (32 threads)), at most 1024; ``ti.loop_config(block_dim=...)`` does not override it): a loop
# over 2 blocks would be one task on one thread, so block b runs at iteration BLOCK_STRIDE * b
# of a loop of BLOCK_STRIDE * blocks iterations, one block in each task
BLOCK_STRIDE = 512


@ti.data_oriented
class Interphase(Interpolation):
    def __init__(self, gas, parcels, eps_g_min: float = 0.2, mean_velocity_field: bool = False,
                 stress_gradient: bool = False):
        self.g = gas
        self.pc = parcels
        n = gas.shape
        self.eps_g_min = float(eps_g_min)
        self.eps_s = ti.field(f64, shape=n)
        self.s_vol = ti.field(f64, shape=n)
        self.s_vol_v = ti.Vector.field(3, f64, shape=n)
        # trilinear eps_s-weighted velocity, only for models that interpolate the mean solids
        # velocity to parcels (Snider's explicit stress); 24 atomic adds per parcel otherwise saved
        self.mean_velocity_field = bool(mean_velocity_field)
        self.vol_v = ti.Vector.field(3, f64, shape=n if mean_velocity_field else (1, 1, 1))
        self.s_vol_v2 = ti.Vector.field(3, f64, shape=n)
        # the predicted state's (after the push) per-cell volume, momentum and volume-weighted
        # position, nearest grid point: the packing correction bounces a parcel on its velocity
        # relative to its cell's mean and spreads an overpacked cell about its centroid
        self.pred_vol = ti.field(f64, shape=n)
        # (f32: a bounce's reference and a dispersal's centre, not balances; the position
        # as the offset from the cell's lower corner, so that f32 resolves it to the cell
        # size's 1e-7 whatever the vessel's size: ``predicted_centroid``)
        self.pred_vol_v = ti.Vector.field(3, f32, shape=n)
        self.pred_vol_x = ti.Vector.field(3, f32, shape=n)
        self.s_wd2 = ti.field(f64, shape=n)
        self.s_wd3 = ti.field(f64, shape=n)
        self.count = ti.field(ti.i32, shape=n)
        # the implicit drag sums, cell-centred (trilinear), averaged to the faces in _finish_cells
        self.k_cell = ti.field(f64, shape=n)
        self.k_us_cell = ti.Vector.field(3, f64, shape=n)
        # the solids fraction where the packing correction leaves the parcels, which it
        # deposits as it moves them (``PackingCorrection.correct``), for the close-pack
        # projection: in ``k_cell``, which nothing reads between ``_finish_cells`` and the
        # next ``deposit`` (no memory of its own; a field of its own took the FCC regenerator
        # past 1 kB a cell)
        self.corrected_fraction = self.k_cell
        # row a: the mean of face_data over the two faces of axis a of each cell, which the
        # parcels interpolate (trilinear from the cell centres): gas velocity, pressure
        # gradient and, only for a model that applies it (Snider's explicit stress), the solid
        # stress gradient (24 B a cell without it, 36 with)
        self.face_columns = 3 if stress_gradient else 2
        self.face_at_cells = ti.Matrix.field(3, self.face_columns, f32, shape=n)
        self._tau = None              # the stress field of the last face_data
        self.inv_volume = 1.0 / gas.cell_volume
        self.serial_scatter = runtime.serial_scatter()   # few CPU threads: plain adds beat atomics
        self.part = parcels.partition                      # and a thread per slab block (``scatter``)

    # ------------------------------------------------------------------ predicted state
    @ti.func
    def predicted_centroid(self, I):
        """The volume-weighted centre of the predicted state's solids in cell I (``pred_vol``
        > 0; ``deposit_volume``), m, f64."""
        return self.cell_lower(I) + ti.cast(self.pred_vol_x[I], f64) / self.pred_vol[I]

    # ------------------------------------------------------------------ deposition
    @ti.kernel
    def _clear(self):
        g = self.g
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.eps_s.shape)):
            self.eps_s[I] = 0.0
            self.s_vol[I] = 0.0
            self.s_vol_v[I] = ti.Vector([0.0, 0.0, 0.0])
            self.s_vol_v2[I] = ti.Vector([0.0, 0.0, 0.0])
            self.s_wd2[I] = 0.0
            self.s_wd3[I] = 0.0
            self.count[I] = 0
            self.k_cell[I] = 0.0
            self.k_us_cell[I] = ti.Vector([0.0, 0.0, 0.0])

    @ti.kernel
    def _clear_mean_velocity(self):
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.vol_v.shape)):
            self.vol_v[I] = ti.Vector([0.0, 0.0, 0.0])

    @ti.func
    def _add(self, fld: ti.template(), J, val, plain: ti.template()):
        """``fld[J] += val``; with ``plain`` a plain load and store, where no other thread
        writes fld[J] in the loop (a slab partition's first pass: ``scatter``), since in a
        parallel loop Taichi makes ``+=`` an atomic add."""
        if ti.static(plain):
            fld[J] = fld[J] + val
        else:
            fld[J] += val

    @ti.func
    def scatter_add(self, fld: ti.template(), J, val, plain: ti.template()):
        """``_add`` for the bodies of other modules' scatters (the effects' deposits)."""
        self._add(fld, J, val, plain)

    @ti.func
    def stencil_slabs(self, x, own, margin: ti.template()):
        """The first and last x-slab (unwrapped) that the trilinear stencil of x, folded onto
        ``own`` where it leaves the gas, and ``own`` itself touch, widened by ``margin`` slabs
        (a body that also writes its own cell's neighbours) within the grid: for
        ``SlabPartition.owns``. A corner beyond a wall folds onto ``own``, and a wall has no
        neighbour to write; one beyond a periodic face wraps, and stays out of range here (the
        parcel goes to the partition's one-thread pass). Clamped at the walls after the
        margin, so the wall slabs' parcels of a margin-1 body do not go to that pass (8 % of
        a 1e6-parcel bubbling box's did)."""
        g = self.g
        i0, _ = self.stencil_base(x, -1)
        lo = ti.min(i0[0], own[0]) - margin
        hi = ti.max(i0[0] + 1, own[0]) + margin
        if ti.static(not g.periodic[0]):
            lo = ti.max(lo, 0)
            hi = ti.min(hi, g.shape[0] - 1)
        return lo, hi

    @ti.func
    def scatter(self, n, body: ti.template(), margin: ti.template(), arg, colour):
        """Run ``body(p, slot, plain, arg)`` for every live parcel p < n, each parcel once,
        over the ``colours`` calls of its kernel (``colour`` 0, 1, ...: ``scatter_passes``).

        On a CPU with a few threads and a slab partition (``solver.parcels.slab_partition``):
        a loop with one thread per block of the colour runs the parcels whose stencil
        (``stencil_slabs``, widened by ``margin`` slabs for a body that also writes its own
        cell's neighbours) lies inside what their block may write, with ``plain`` True (no
        other thread writes those cells in that loop) and ``slot`` the block's entry of a
        per-block sum field (``SlabPartition.slots``: for a body's global sums, added there
        plainly), and marks the others, which one thread then runs in index order with slot
        0, after the last colour. Else one
        loop: on one thread where ``serial_scatter`` (plain adds), in parallel with atomic
        adds otherwise (a GPU, many CPU threads). A ``+=`` in the body to anything else than
        the block's cells (a global sum) stays atomic."""
        self.scatter_where(n, 0, body, margin, arg, colour)

    @ti.func
    def _chosen(self, p, gate: ti.template()):
        """Whether parcel p is live and, with a ``gate`` (a u8 field over the grid's cells,
        by the linear index of ``ParcelStore.cell_of``), in a cell the gate opens."""
        c = self.pc.cell[p]
        ok = 0
        if c >= 0:
            ok = 1
            if ti.static(not isinstance(gate, int)):
                if gate[c] == 0:
                    ok = 0
        return ok

    @ti.func
    def scatter_where(self, n, gate: ti.template(), body: ti.template(), margin: ti.template(), arg, colour):
        """``scatter`` over the live parcels whose cell ``gate`` opens (``_chosen``; 0: all):
        a body that leaves most parcels as they are (the close-pack descent, which moves only
        the parcels beside an overpacked cell) skips the others before their stencil's test,
        on one byte a cell read by the parcel's cell index."""
        pc = self.pc
        part = self.part
        if ti.static(part.on):
            # one block to each of Taichi's CPU tasks (``BLOCK_STRIDE``), the other iterations empty
            for t in range(BLOCK_STRIDE * part.threads):
                if t % BLOCK_STRIDE != 0:
                    continue
                b = part.colours * (t // BLOCK_STRIDE) + colour
                lo, hi = part.block_range(b, n)
                for p in range(lo, hi):
                    if self._chosen(p, gate):
                        x = pc.x[p]
                        s_lo, s_hi = self.stencil_slabs(x, self.own_cell(x), margin)
                        if part.owns(b, s_lo, s_hi):
                            body(p, b * ti.static(part.slot_stride), True, arg)
                        else:
                            part.deferred[p] = ti.cast(1, ti.u8)
                            part.n_deferred[None] += 1
            # after the last colour's loop, where a pass marked any (a scan of a byte a
            # parcel is 0.4 ms at 1e6 parcels)
            ti.loop_config(serialize=True)
            for p in range(n if colour == part.colours - 1 and part.n_deferred[None] > 0 else 0):
                if part.deferred[p] != 0:
                    part.deferred[p] = ti.cast(0, ti.u8)
                    body(p, 0, False, arg)
            if colour == part.colours - 1:
                part.n_deferred[None] = 0
        else:
            ti.loop_config(serialize=self.serial_scatter)
            for p in range(n):
                if self._chosen(p, gate):
                    body(p, 0, False, arg)

    def scatter_passes(self, kernel, *args):
        """Call a kernel that runs a ``scatter`` once per colour of the slab partition, with
        the colour as its last argument (once, colour 0, without the partition)."""
        for colour in range(self.part.colours):
            kernel(*args, colour)

    @ti.func
    def _deposit_one(self, p, _slot, plain: ti.template(), dt):
        pc = self.pc
        x = pc.x[p]
        v = ti.cast(pc.v[p], f64)
        d = ti.cast(pc.d[p], f64)
        w = ti.cast(pc.w[p], f64)
        vol = w * (math.pi / 6.0) * d * d * d
        # the semi-implicit drag impulse the push will give this parcel, as a linear
        # function of the new gas velocity (see ``solver.solids.mppic``)
        D = ti.cast(pc.drag_rate[p], f64)
        k = vol * ti.cast(pc.rho[p], f64) * D / (1.0 + dt * D)
        us = v + dt * ti.cast(pc.acc[p], f64)
        own = self.own_cell(x)
        if self.g.deep[own] == 1:
            self._deposit_corners(x, own, vol, k, us, v, plain, False)
        else:
            self._deposit_corners(x, own, vol, k, us, v, plain, True)
        self._add(self.s_vol, own, vol, plain)
        self._add(self.s_vol_v, own, vol * v, plain)
        self._add(self.s_vol_v2, own, vol * v * v, plain)
        self._add(self.s_wd2, own, w * d * d, plain)
        self._add(self.s_wd3, own, w * d * d * d, plain)
        self._add(self.count, own, 1, plain)

    @ti.func
    def _deposit_corners(self, x, own, vol, k, us, v, plain: ti.template(), fold: ti.template()):
        """The stencil part of ``_deposit_one`` (``fold``: ``Interpolation.corner``)."""
        inv_v = ti.static(self.inv_volume)
        i0, fr = self.stencil_base(x, -1)
        for c in range(8):
            J, wgt = self.corner(i0, fr, own, c, fold)
            self._add(self.eps_s, J, vol * wgt * inv_v, plain)
            # the drag sums with the same weights; each face takes the mean of its
            # two cells', the transpose of how the parcel reads the faces
            self._add(self.k_cell, J, k * wgt * inv_v, plain)
            self._add(self.k_us_cell, J, k * wgt * inv_v * us, plain)
            if ti.static(self.mean_velocity_field):
                self._add(self.vol_v, J, vol * wgt * inv_v * v, plain)

    @ti.kernel
    def _deposit(self, n: ti.i32, dt: ti.f64, colour: ti.i32):
        self.scatter(n, self._deposit_one, 0, dt, colour)

    @ti.kernel
    def _finish_cells(self):
        g = self.g
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.eps_s.shape)):
            if g.fluid[I]:
                g.eps_g[I] = ti.max(1.0 - self.eps_s[I], self.eps_g_min)
            else:
                g.eps_g[I] = 1.0
        for a in ti.static(range(3)):
            ti.loop_config(serialize=self.g.serial)
            for F in ti.grouped(ti.ndrange(*g.eps_face[a].shape)):
                ea = ti.Vector([0, 0, 0])
                ea[a] = 1
                kind = g.face_kind[a][F]
                es = 0.0
                k = 0.0
                kus = 0.0
                if kind == INTERIOR:
                    # the mean of the two cells (a periodic axis's face n wraps onto face 0)
                    L, _ = g.wrap_cell(F - ea)
                    R, _ = g.wrap_cell(F)
                    es = 0.5 * (self.eps_s[L] + self.eps_s[R])
                    k = 0.5 * (self.k_cell[L] + self.k_cell[R])
                    kus = 0.5 * (self.k_cell_us(L, a) + self.k_cell_us(R, a))
                elif kind == INLET or kind == OUTLET:
                    # half of the cell's sums, per unit volume of the face's half cell
                    C, _ = g.boundary_cell(a, F)
                    es = self.eps_s[C]
                    k = self.k_cell[C]
                    kus = self.k_cell_us(C, a)
                # wall faces take no share: the gas there is at rest and unsolved
                g.eps_face[a][F] = ti.max(1.0 - es, self.eps_g_min)
                g.k_drag[a][F] = k
                g.k_drag_us[a][F] = kus

    @ti.func
    def k_cell_us(self, I, a: ti.template()):
        return self.k_us_cell[I][a]

    def deposit(self, dt: float = 0.0):
        """Solids fraction, drag sums for a step of ``dt`` (s), per-cell statistics."""
        self._clear()
        if self.mean_velocity_field:
            self._clear_mean_velocity()
        if self.pc.n:
            self.scatter_passes(self._deposit, self.pc.n, dt)
        self._finish_cells()

    # ------------------------------------------------------------------ face data
    @ti.func
    def face_value(self, a: ti.template(), I, tau: ti.template()):
        """Gas velocity, pressure gradient and solid-stress gradient (f32) on face I of axis a."""
        g = self.g
        h = ti.static(g.h[a])
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        kind = g.face_kind[a][I]
        dp = 0.0
        dtau = 0.0
        if kind == INTERIOR:
            L, _ = g.wrap_cell(I - ea)
            R, _ = g.wrap_cell(I)
            dp = (g.p[R] - g.p[L]) / h
            dtau = (tau[R] - tau[L]) / h
        elif g.is_fluid(I - ea) + g.is_fluid(I) == 1:
            C, side = g.boundary_cell(a, I)
            if kind == OUTLET:
                dp = ti.cast(side, f64) * (g.patch_pressure[g.face_patch[a][I]] - g.p[C]) / (0.5 * h)
            elif kind == INLET:
                dp = g.inlet_gradient(a, I)
            else:
                # the interior face on the far side of the gas cell
                Fw, ok = g.solved_face(a, I)
                if ok and g.face_kind[a][Fw] == INTERIOR:
                    L, _ = g.wrap_cell(Fw - ea)
                    R, _ = g.wrap_cell(Fw)
                    dp = (g.p[R] - g.p[L]) / h
        return ti.Vector([g.u[a][I], dp, dtau], dt=f32)

    @ti.kernel
    def _face_data(self, tau: ti.template()):
        """Each gas cell's mean of its two faces of each axis (every face is evaluated by its
        two cells: cheaper than a face field of its own), its first ``face_columns`` values."""
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.face_at_cells.shape)):
            m = ti.Matrix.zero(f32, 3, self.face_columns)
            if self.g.fluid[I]:
                for a in ti.static(range(3)):
                    ea = ti.Vector([0, 0, 0])
                    ea[a] = 1
                    mean = ti.cast(0.5, f32) * (self.face_value(a, I, tau) + self.face_value(a, I + ea, tau))
                    for q in ti.static(range(self.face_columns)):
                        m[a, q] = mean[q]
            self.face_at_cells[I] = m

    def face_data(self, tau):
        self._face_data(tau)
        self._tau = tau

    @ti.kernel
    def _face_column(self, a: ti.template(), q: ti.template(), tau: ti.template(), out: ti.types.ndarray()):
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.g.face_kind[a].shape)):
            out[I] = self.face_value(a, I, tau)[q]

    def face_pressure_gradient(self, a: int):
        """The pressure gradient (Pa/m, f32) on every face of axis a as the last ``face_data``
        gave it to the parcels (an inlet face's from its half cell's momentum balance)."""
        if self._tau is None:
            raise RuntimeError("face_pressure_gradient before the first face_data")
        out = np.zeros(self.g.face_kind[a].shape, dtype=np.float32)
        self._face_column(a, 1, self._tau, out)
        return out

    @ti.func
    def parcel_volume(self, p):
        """The solids volume of parcel p (its weight times a particle's), m3, f64."""
        d = ti.cast(self.pc.d[p], f64)
        return ti.cast(self.pc.w[p], f64) * (math.pi / 6.0) * d * d * d

    @ti.func
    def _deposit_volume_one(self, p, _slot, plain: ti.template(), _arg):
        pc = self.pc
        x = pc.x[p]
        vol = self.parcel_volume(p)
        own = self.own_cell(x)
        self._add(self.pred_vol, own, vol, plain)
        self._add(self.pred_vol_v, own, ti.cast(vol * ti.cast(pc.v[p], f64), f32), plain)
        self._add(self.pred_vol_x, own, ti.cast(vol * (x - self.cell_lower(own)), f32), plain)
        self._add_volume_at(vol, x, plain)

    @ti.func
    def move_volume(self, vol, x, xn, plain: ti.template()):
        """Move a parcel of volume ``vol`` in the solids fraction ``eps_s`` from x to xn: its
        trilinear share (as ``deposit_volume`` makes it, wall-folded corners included) taken
        from the stencil at x and given to the one at xn. For a body of ``scatter`` with a
        margin of one slab (xn within a cell of x on each axis); ``pred_vol`` and its moments
        are left as they were (the close-pack projection, whose rounds move a few parcels,
        reads ``eps_s`` only)."""
        self._add_volume_at(-vol, x, plain)
        self._add_volume_at(vol, xn, plain)

    @ti.func
    def _add_volume_at(self, vol, x, plain: ti.template()):
        """A parcel volume ``vol`` (negative: taken out) at x into ``eps_s``: its trilinear
        share, as ``deposit_volume`` makes it."""
        self.add_volume_into(self.eps_s, vol, x, plain)

    @ti.func
    def add_volume_into(self, fld: ti.template(), vol, x, plain: ti.template()):
        """``_add_volume_at`` into the cell field ``fld`` (f64) instead of ``eps_s``."""
        own = self.own_cell(x)
        if self.g.deep[own] == 1:
            self._add_volume_corners(fld, vol, x, own, plain, False)
        else:
            self._add_volume_corners(fld, vol, x, own, plain, True)

    @ti.func
    def _add_volume_corners(self, fld: ti.template(), vol, x, own, plain: ti.template(),
                            fold: ti.template()):
        inv_v = ti.static(self.inv_volume)
        i0, fr = self.stencil_base(x, -1)
        for c in range(8):
            J, wgt = self.corner(i0, fr, own, c, fold)
            self._add(fld, J, vol * wgt * inv_v, plain)

    @ti.kernel
    def _change_volume(self, idx: ti.types.ndarray(dtype=ti.i32, ndim=1), k: ti.i32, sign: ti.f64):
        ti.loop_config(serialize=True)
        for j in range(k):
            p = idx[j]
            self._add_volume_at(sign * self.parcel_volume(p), self.pc.x[p], True)

    def change_volume(self, added, removed):
        """``eps_s`` with the parcels ``added`` (an int32 index array) deposited and those
        ``removed`` taken out, at their positions: what the solids flow changed since the
        close-pack projection's deposit (``ClosePackProjection.project_after_flow``).
        ``pred_vol`` and its moments stay as they were. One thread, in index order, so that
        a run repeats."""
        for idx, sign in ((removed, -1.0), (added, 1.0)):
            if len(idx):
                self._change_volume(idx, len(idx), sign)

    @ti.kernel
    def _clear_predicted(self):
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.eps_s.shape)):
            self.eps_s[I] = 0.0
            self.pred_vol[I] = 0.0
            self.pred_vol_v[I] = ti.Vector([0.0, 0.0, 0.0])
            self.pred_vol_x[I] = ti.Vector([0.0, 0.0, 0.0])

    @ti.kernel
    def _deposit_volume(self, n: ti.i32, colour: ti.i32):
        self.scatter(n, self._deposit_volume_one, 0, 0.0, colour)

    def deposit_volume(self):
        """Solids fraction of the parcels where they are now (the predicted state, for the
        packing correction), with its per-cell volume, momentum and volume-weighted position
        (``pred_vol``, ``pred_vol_v``, ``pred_vol_x``, which only the correction reads)."""
        self._clear_predicted()
        self.scatter_passes(self._deposit_volume, self.pc.n)

    def clear_corrected_fraction(self):
        self.corrected_fraction.fill(0.0)

    def take_corrected_fraction(self):
        """``eps_s`` becomes the fraction the packing correction deposited as it left the
        parcels (``corrected_fraction``): the same as ``deposit_fraction`` after it, but for
        the order of the adds (rounding)."""
        self.eps_s.copy_from(self.corrected_fraction)

    @ti.func
    def _deposit_fraction_one(self, p, _slot, plain: ti.template(), _arg):
        self._add_volume_at(self.parcel_volume(p), self.pc.x[p], plain)

    @ti.kernel
    def _deposit_fraction(self, n: ti.i32, colour: ti.i32):
        self.scatter(n, self._deposit_fraction_one, 0, 0.0, colour)

    def deposit_fraction(self):
        """``eps_s`` alone of ``deposit_volume`` (the same adds in the same order), the
        predicted state's per-cell moments left as they were: for the close-pack projection
        and the diagnostics, which read no moment."""
        self.eps_s.fill(0.0)
        self.scatter_passes(self._deposit_fraction, self.pc.n)

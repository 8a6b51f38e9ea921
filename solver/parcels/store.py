"""Structure-of-arrays parcel storage with spare capacity, compaction and sort by cell.

Per parcel (bytes): position f64 x3 (24; f32 would resolve only 2 um in a 16 m vessel),
velocity f32 x3 (12), diameter, density, weight (real particles per parcel) and the last
linearised drag rate D_p = beta / (eps_s rho_p) in f32 (16), the last non-drag
acceleration f32 x3 (12: gravity and pressure gradient, for the gas's drag sums), cell
index i32 (4): 68 bytes, plus 28 bytes of sort buffers = 96 bytes (97 with the scatters'
slab partition, ``solver.parcels.slab_partition``, on a CPU with a few threads); an f64
density or scalar (``density_f64``, ``register_scalar``) adds 4 or 8 bytes. Active parcels
occupy ``[0, n)``; a removed parcel gets ``cell = -1`` and is dropped by the next
``compact_and_sort``.

The counting sort (by linear cell index) keeps parcels of a cell contiguous in memory, so
the deposition and interpolation kernels touch the grid with locality. Its buffers are the
permutation (i32), one f32 x3 and one i32 x3 a parcel: an f32 field sorts through the
first, an f64 one (a position's component, an f64 scalar) through two i32 of the second as
its bit pattern, so every field comes back bit for bit. Between sorts a step's kernels use
the same 28 bytes as scratch (``scratch_i``, ``scratch_v``, ``remember_start``,
``keep_shift``): an f64 x3 buffer of the position's type took 24 bytes more (the FCC
regenerator's parcels 129 B against the target's 120 before 2026-12-24).
"""
import numpy as np
import taichi as ti

from .. import runtime
from .slab_partition import SlabPartition

f32, f64 = ti.f32, ti.f64

#: a remembered start position (``remember_start``) is its cell and its offset in the cell in
#: fixed point, 2^28 steps a cell (0.4 nm in a 10 cm cell; f32 would resolve 6 nm at the
#: cell's far side), offsets within 8 cells of the cell representable
START_STEPS_PER_CELL = 2 ** 28
#: the most a kept start position is off on an axis, in cells (half a step, and the f64
#: arithmetic's rounding)
START_ERROR_CELLS = 0.51 / START_STEPS_PER_CELL
#: cells a grid may have so that a cell index and 3 bits share one i32 (``remember_start``)
MAX_CELLS = 2 ** 28

# below this capacity the scatters keep their single loop: a second thread's dispatch (about
# 0.1 ms on the CI machines) costs more than it saves on a few thousand parcels
PARTITION_MIN_PARCELS = 4096


@ti.data_oriented
class ParcelStore:
    """``density_f64``: the parcel density in f64, for scenes whose effects change a parcel's
    mass by burning or drying it a little each step (an f32 density resolves 6e-8 of itself,
    about the coke a regenerator parcel burns in a step); cold scenes keep f32."""

    def __init__(self, capacity: int, grid_shape, origin, cell_size, density_f64: bool = False):
        self.capacity = int(max(1, capacity))
        self.n = 0
        self.grid_shape = tuple(int(s) for s in grid_shape)
        self.origin = tuple(float(o) for o in origin)
        self.h = tuple(float(x) for x in cell_size)
        n_cells = self.grid_shape[0] * self.grid_shape[1] * self.grid_shape[2]
        cap = self.capacity
        self.x = ti.Vector.field(3, f64, shape=cap)
        self.v = ti.Vector.field(3, f32, shape=cap)
        self.d = ti.field(f32, shape=cap)
        self.density_f64 = bool(density_f64)
        self.rho = ti.field(f64 if self.density_f64 else f32, shape=cap)
        self.w = ti.field(f32, shape=cap)
        self.drag_rate = ti.field(f32, shape=cap)
        self.acc = ti.Vector.field(3, f32, shape=cap)
        self.cell = ti.field(ti.i32, shape=cap)
        if n_cells > MAX_CELLS:
            raise ValueError(f"grid of {n_cells} cells: the parcel store holds a cell index in 28 bits "
                             f"(at most {MAX_CELLS} cells); use coarser cells")
        # sort buffers
        self._perm = ti.field(ti.i32, shape=cap)
        self._tmp_v32 = ti.Vector.field(3, f32, shape=cap)
        self._tmp_i32 = ti.Vector.field(3, ti.i32, shape=cap)
        # the sort's buffers hold nothing between sorts: a step's kernels may hand a value
        # per parcel on to a later kernel of the same step through them, never across steps
        # (a sort may come between). ``scratch_i`` (i32) and ``scratch_v`` (f32 x3) directly;
        # the i32 x3 buffer through ``remember_start``/``started_at`` (where a step began,
        # MP-PIC: to the end of the correction) or ``keep_shift``/``kept_shift`` (an f32
        # displacement: the separation sweeps of DEM and CGHS)
        self.scratch_i = self._perm
        self.scratch_v = self._tmp_v32
        self._count = ti.field(ti.i32, shape=n_cells + 1)
        self._n_field = ti.field(ti.i32, shape=())
        # per-parcel scalars that effects register (temperature, heat capacity, ...): f32
        # (f64 on request),
        # sorted, checkpointed and filled on injection like the base fields
        self.scalars: dict[str, ti.Field] = {}
        self._scalar_defaults: dict[str, float] = {}
        # the scatters' parcel blocks and the x-slabs each owns, cut at each sort
        self.partition = SlabPartition(
            self.grid_shape, cap, runtime.scatter_blocks() if cap >= PARTITION_MIN_PARCELS else 1)

    def register_scalar(self, name: str, default: float = 0.0, dtype=f32):
        """A per-parcel field owned by an effect (f32, or f64 where a step's change is below
        f32's resolution: the biomass species); allocated once, on request."""
        if name not in self.scalars:
            self.scalars[name] = ti.field(dtype, shape=self.capacity)
            self._scalar_defaults[name] = float(default)
            if self.n:
                self.scalars[name].fill(float(default))
        return self.scalars[name]

    # ------------------------------------------------------------------ host side
    def add(self, x, v, d, rho, w, scalars=None):
        """Append parcels from NumPy arrays (set-up and inflow; not per step).

        ``scalars``: values of registered per-parcel scalars (name -> array or number); a
        registered scalar not given takes its default."""
        k = len(d)
        if self.n + k > self.capacity:
            raise RuntimeError(f"parcel capacity {self.capacity} exceeded (need {self.n + k}); "
                               "raise numerics.parcel_capacity_factor")
        sl = slice(self.n, self.n + k)
        for fld, arr, dt in ((self.x, x, np.float64), (self.v, v, np.float32)):
            full = fld.to_numpy()
            full[sl] = np.asarray(arr, dt).reshape(k, 3)
            fld.from_numpy(full)
        for fld, arr in ((self.d, d), (self.rho, rho), (self.w, w), (self.drag_rate, np.zeros(k))):
            full = fld.to_numpy()
            full[sl] = np.asarray(arr, full.dtype)
            fld.from_numpy(full)
        full = self.acc.to_numpy()          # no history yet: the slots may hold a removed parcel's
        full[sl] = 0.0
        self.acc.from_numpy(full)
        scalars = scalars or {}
        for name, fld in self.scalars.items():
            full = fld.to_numpy()
            full[sl] = np.broadcast_to(np.asarray(scalars.get(name, self._scalar_defaults[name]), full.dtype), (k,))
            fld.from_numpy(full)
        self.n += k
        self.update_cells()

    def append(self, x, v, d, rho, w, scalars=None):
        """Append parcels during a run (inlets): writes only the new slots, unlike ``add``.

        ``scalars`` as for ``add``. Raises RuntimeError when the capacity is exceeded."""
        k = len(d)
        if k == 0:
            return
        if self.n + k > self.capacity:
            raise RuntimeError(f"parcel capacity {self.capacity} exceeded by the solids inlets (need {self.n + k}); "
                               "set numerics.parcel_capacity higher")
        self._append_base(self.n, k, np.ascontiguousarray(x, np.float64), np.ascontiguousarray(v, np.float32),
                          np.ascontiguousarray(d, np.float32),
                          np.ascontiguousarray(rho, np.float64 if self.density_f64 else np.float32),
                          np.ascontiguousarray(w, np.float32))
        scalars = scalars or {}
        for name, fld in self.scalars.items():
            vals = np.broadcast_to(np.asarray(scalars.get(name, self._scalar_defaults[name]),
                                              np.float64 if fld.dtype == f64 else np.float32), (k,))
            self._append_scalar(fld, self.n, k, np.ascontiguousarray(vals))
        self.n += k

    @ti.kernel
    def _append_base(self, n0: ti.i32, k: ti.i32, x: ti.types.ndarray(), v: ti.types.ndarray(),
                     d: ti.types.ndarray(), rho: ti.types.ndarray(), w: ti.types.ndarray()):
        for j in range(k):
            p = n0 + j
            xp = ti.Vector([x[j, 0], x[j, 1], x[j, 2]], dt=f64)
            self.x[p] = xp
            self.v[p] = ti.Vector([v[j, 0], v[j, 1], v[j, 2]], dt=f32)
            self.d[p] = d[j]
            self.rho[p] = rho[j]
            self.w[p] = w[j]
            self.drag_rate[p] = ti.cast(0.0, f32)
            self.acc[p] = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            self.cell[p] = self.cell_of(xp)

    @ti.kernel
    def _append_scalar(self, fld: ti.template(), n0: ti.i32, k: ti.i32, vals: ti.types.ndarray()):
        for j in range(k):
            fld[n0 + j] = vals[j]

    def to_numpy(self) -> dict:
        n = self.n
        return {"x": self.x.to_numpy()[:n], "v": self.v.to_numpy()[:n], "d": self.d.to_numpy()[:n],
                "rho": self.rho.to_numpy()[:n], "w": self.w.to_numpy()[:n],
                "drag_rate": self.drag_rate.to_numpy()[:n], "acc": self.acc.to_numpy()[:n]} | {
                f"scalar_{k}": f.to_numpy()[:n] for k, f in self.scalars.items()}

    def from_numpy(self, data: dict):
        n = len(data["d"])
        if n > self.capacity:
            raise RuntimeError(f"checkpoint holds {n} parcels, capacity is {self.capacity}")
        for name in ("x", "v", "d", "rho", "w", "drag_rate", "acc", *(f"scalar_{k}" for k in self.scalars)):
            if name not in data:          # a checkpoint written before the field existed
                continue
            fld = self.scalars[name[7:]] if name.startswith("scalar_") else getattr(self, name)
            full = fld.to_numpy()
            full[:n] = data[name]
            fld.from_numpy(full)
        self.n = n
        self.update_cells()
        self.partition.update(self.cell, n)

    def memory_bytes(self) -> int:
        wide = sum(1 for f in self.scalars.values() if f.dtype == f64)
        return self.capacity * (96 + 4 * len(self.scalars) + 4 * wide + (4 if self.density_f64 else 0)
                                + (1 if self.partition.on else 0))

    # ------------------------------------------------------------------ kernels
    @ti.func
    def cell_index(self, x):
        """The index vector of the cell holding x (clamped to the grid)."""
        i = ti.Vector([0, 0, 0])
        for b in ti.static(range(3)):
            i[b] = ti.min(ti.max(ti.cast(ti.floor((x[b] - self.origin[b]) / self.h[b]), ti.i32), 0),
                          self.grid_shape[b] - 1)
        return i

    @ti.func
    def cell_of(self, x):
        """Linear index of the cell holding x (clamped to the grid)."""
        return self.linear_cell(self.cell_index(x))

    @ti.func
    def linear_cell(self, i):
        """The linear index (``cell``'s: z fastest, x slowest) of the cell of index vector i."""
        return (i[0] * self.grid_shape[1] + i[1]) * self.grid_shape[2] + i[2]

    @ti.func
    def remember_start(self, p, x, bits):
        """Keep x (f64 x3) as where parcel p's step began, with a mask of 3 bits
        (``start_bits``): its cell in ``scratch_i`` (beside the bits), its offset from the
        cell's lower corner in fixed point in the i32 x3 buffer (``START_STEPS_PER_CELL``),
        so that ``started_at`` gives it back within ``START_ERROR_CELLS`` of a cell."""
        self.remember_start_in(p, x, self.cell_index(x), bits)

    @ti.func
    def remember_start_in(self, p, x, i, bits):
        """``remember_start`` for x in cell i (its index vector, clamped to the grid: a
        kernel that has it saves finding it again)."""
        qs = ti.Vector([0, 0, 0])
        for b in ti.static(range(3)):
            q = (x[b] - self.origin[b] - ti.cast(i[b], f64) * self.h[b]) * (START_STEPS_PER_CELL / self.h[b])
            qs[b] = ti.cast(ti.min(ti.max(ti.floor(q + 0.5), -2147483647.0), 2147483647.0), ti.i32)
        # whole vectors, in these buffers as elsewhere: Taichi stores one component of a
        # vector field's element slowly on more than one thread (this push: 45 against 28 ms
        # at 1e6 parcels on 2 threads)
        self._tmp_i32[p] = qs
        self._perm[p] = (self.linear_cell(i) << 3) | (bits & 7)

    @ti.func
    def started_at(self, p):
        """The position ``remember_start`` kept for parcel p (f64 x3, within
        ``START_ERROR_CELLS`` of a cell on each axis)."""
        return self._start_in(p, self._start_cell(p))

    @ti.func
    def started_at_from(self, p, i_now):
        """``started_at`` for a parcel now in cell ``i_now`` (its index vector, clamped to
        the grid), which a kernel has at hand: most parcels start a step in the cell they
        end it in, and then the cell is not decoded from its linear index."""
        i = i_now
        if self._perm[p] >> 3 != self.linear_cell(i_now):
            i = self._start_cell(p)
        return self._start_in(p, i)

    @ti.func
    def _start_cell(self, p):
        """The index vector of the cell ``remember_start`` kept for parcel p."""
        c = self._perm[p] >> 3
        nyz = self.grid_shape[1] * self.grid_shape[2]
        return ti.Vector([c // nyz, (c // self.grid_shape[2]) % self.grid_shape[1], c % self.grid_shape[2]])

    @ti.func
    def _start_in(self, p, i):
        """The kept start of parcel p, whose cell is i."""
        qs = self._tmp_i32[p]
        x = ti.Vector([0.0, 0.0, 0.0], dt=f64)
        for b in ti.static(range(3)):
            x[b] = self.origin[b] + (ti.cast(i[b], f64) + ti.cast(qs[b], f64)
                                     * (1.0 / START_STEPS_PER_CELL)) * self.h[b]
        return x

    @ti.func
    def start_bits(self, p):
        """The bit mask kept with the start position (``remember_start``)."""
        return self._perm[p] & 7

    @ti.func
    def add_start_bits(self, p, bits):
        """Sets ``bits`` (3 bits) in the mask kept with the start position (a plain load and
        store: each parcel's own slot, where ``|=`` in a parallel loop is an atomic or)."""
        self._perm[p] = self._perm[p] | (bits & 7)

    @ti.func
    def keep_shift(self, p, dsp):
        """Keep an f32 x3 displacement for parcel p (in the i32 x3 buffer, as its bits)."""
        self._tmp_i32[p] = ti.Vector([ti.bit_cast(ti.cast(dsp[0], f32), ti.i32), ti.bit_cast(ti.cast(dsp[1], f32), ti.i32),
                                      ti.bit_cast(ti.cast(dsp[2], f32), ti.i32)])

    @ti.func
    def kept_shift(self, p):
        """The displacement ``keep_shift`` kept (f64 x3 of its f32 values)."""
        bits = self._tmp_i32[p]
        s = ti.Vector([0.0, 0.0, 0.0], dt=f64)
        for b in ti.static(range(3)):
            s[b] = ti.cast(ti.bit_cast(bits[b], f32), f64)
        return s

    @ti.kernel
    def _update_cells(self, n: ti.i32):
        # every slot below n holds a live parcel: a removed parcel's -1 left in a slot that
        # the compaction refilled would silently kill the parcel moved there
        for p in range(n):
            self.cell[p] = self.cell_of(self.x[p])

    def update_cells(self):
        self._update_cells(self.n)

    @ti.kernel
    def _count_cells(self, n: ti.i32):
        for c in self._count:
            self._count[c] = 0
        for p in range(n):
            c = self.cell[p]
            if c >= 0:
                ti.atomic_add(self._count[c + 1], 1)

    @ti.kernel
    def _prefix_sum(self) -> ti.i32:
        ti.loop_config(serialize=True)
        for c in range(1, self._count.shape[0]):
            self._count[c] += self._count[c - 1]
        return self._count[self._count.shape[0] - 1]

    @ti.kernel
    def _scatter(self, n: ti.i32):
        # a slot in its cell's range, parcels in index order on one thread (``serial_sort``)
        ti.loop_config(serialize=self.serial_sort)
        for p in range(n):
            c = self.cell[p]
            if c >= 0:
                slot = ti.atomic_add(self._count[c], 1)
                self._perm[slot] = p

    @ti.kernel
    def _gather_v32(self, src: ti.template(), m: ti.i32):
        """``src[k] = src[perm[k]]`` for the first m slots of an f32 x3 field."""
        for k in range(m):
            self._tmp_v32[k] = src[self._perm[k]]
        for k in range(m):
            src[k] = self._tmp_v32[k]

    @ti.kernel
    def _gather_f32(self, src: ti.template(), m: ti.i32):
        """The same for an f32 scalar, through the first component of the f32 x3 buffer."""
        for k in range(m):
            self._tmp_v32[k] = ti.Vector([src[self._perm[k]], 0.0, 0.0], dt=f32)
        for k in range(m):
            src[k] = self._tmp_v32[k][0]

    @ti.func
    def _put_f64(self, k, value):
        """An f64's bit pattern into two i32 of slot k of the i32 x3 buffer."""
        u = ti.bit_cast(ti.cast(value, f64), ti.i64)
        self._tmp_i32[k] = ti.Vector([ti.cast(u >> 32, ti.i32), ti.cast(u, ti.i32), 0])   # high, low 32 bits

    @ti.func
    def _get_f64(self, k):
        hl = self._tmp_i32[k]
        low = ti.cast(hl[1], ti.i64) & ((ti.cast(1, ti.i64) << 32) - 1)
        return ti.bit_cast((ti.cast(hl[0], ti.i64) << 32) | low, f64)

    @ti.kernel
    def _gather_f64(self, src: ti.template(), m: ti.i32):
        """The same for an f64 scalar, as bits through the i32 x3 buffer (bit for bit)."""
        for k in range(m):
            self._put_f64(k, src[self._perm[k]])
        for k in range(m):
            src[k] = self._get_f64(k)

    @ti.kernel
    def _gather_position(self, a: ti.template(), m: ti.i32):
        """The same for component a of the f64 positions."""
        for k in range(m):
            self._put_f64(k, self.x[self._perm[k]][a])
        for k in range(m):
            xk = self.x[k]
            xk[a] = self._get_f64(k)
            self.x[k] = xk

    @ti.kernel
    def _plan_compaction(self, n: ti.i32) -> ti.i32:
        """Pairs (from, to) into the i32 x3 buffer: each removed parcel's slot below the
        count of live ones takes a live parcel from above it, in index order on one thread
        (a run repeats); returns the number of pairs and leaves the live count in
        ``_n_field``."""
        live = 0
        for p in range(n):
            if self.cell[p] >= 0:
                live += 1
        self._n_field[None] = live
        k = 0
        ti.loop_config(serialize=True)
        for _ in range(1):
            j = live
            for p in range(live):
                if self.cell[p] < 0:
                    while self.cell[j] < 0:
                        j += 1
                    self._tmp_i32[k] = ti.Vector([j, p, 0])
                    k += 1
                    j += 1
        return k

    @ti.kernel
    def _move_slots(self, fld: ti.template(), k: ti.i32):
        for j in range(k):
            fld[self._tmp_i32[j][1]] = fld[self._tmp_i32[j][0]]

    def compact(self):
        """Drop removed parcels (``cell = -1``) by moving the last live ones into their slots:
        work in proportion to the parcels removed, where a sort reads every parcel. The
        moved parcels leave their cells' order until the next sort (the scatters' slab
        partition sends any parcel outside its block's slabs to its one-thread pass)."""
        n = self.n
        if n == 0:
            return
        k = int(self._plan_compaction(n))
        if k:
            for fld in (self.x, self.v, self.d, self.rho, self.w, self.drag_rate, self.acc, self.cell,
                        *self.scalars.values()):
                self._move_slots(fld, k)
        self.n = int(self._n_field[None])

    def compact_and_sort(self):
        """Drop removed parcels and order the rest by cell (counting sort)."""
        n = self.n
        if n == 0:
            return
        self._count_cells(n)
        m = int(self._prefix_sum())
        self._scatter(n)
        for a in range(3):
            self._gather_position(a, m)
        self._gather_v32(self.v, m)
        self._gather_v32(self.acc, m)
        for fld in (self.d, self.w, self.drag_rate, self.rho, *self.scalars.values()):
            if fld.dtype == f64:
                self._gather_f64(fld, m)
            else:
                self._gather_f32(fld, m)
        self.n = m
        self._update_cells(m)
        self.partition.update(self.cell, m)

    @ti.kernel
    def total_mass(self, n: ti.i32) -> ti.f64:
        s = 0.0
        for p in range(n):
            if self.cell[p] >= 0:
                s += ti.cast(self.w[p], f64) * ti.cast(self.rho[p], f64) * (np.pi / 6.0) * ti.cast(self.d[p], f64) ** 3
        return s

    def mass_kg(self) -> float:
        return float(self.total_mass(self.n)) if self.n else 0.0

    @property
    def serial_sort(self) -> bool:
        """Whether the counting sort's scatter runs on one thread: on a CPU with few threads
        (``runtime.serial_scatter``), where parcels then keep their index order within a
        cell, so that the next deposits sum in the same order and a run repeats bit for bit
        (on several threads the order within a cell depended on the threads' timing). On the
        GPU the order within a cell stays arbitrary."""
        return runtime.serial_scatter()

"""Race-free parcel-to-grid scatters on a CPU with a few threads: parcel blocks that own slabs.

A scatter (a deposit: each parcel adds to the cells of its stencil) on several threads needs
atomic adds, and on the CPU an f64 atomic add is a compare-and-swap loop, slower than one
thread's plain adds on the 2-core machines this tool targets (``runtime.serial_scatter``).
Parcels are sorted by cell (``ParcelStore.compact_and_sort``; the linear cell index runs
fastest along z, slowest along x), so after a sort the parcels of each slab of x-cells are
contiguous. The partition cuts the parcel index range into ``blocks`` = 2 x ``threads``
blocks at slab starts of about equal parcel counts; block b owns the slabs
``[i_start[b], i_start[b+1])`` and may also write ``halo`` slabs either side of them:

* two passes, one for the even blocks and one for the odd (``colour`` 0, 1), each a thread
  per block: a parcel of block b whose scatter touches only cells of b's slabs and halo
  adds there with plain adds (``owns``). Between two blocks of a colour lies a block of the
  other at least ``2 halo`` slabs wide, so no two threads of a pass write the same cell;
* then one thread: every other parcel (its stencil reaches past its block's halo, a
  periodic axis wraps it, or it was added after the sort), in index order. The passes
  mark these (``deferred``, 1 byte a parcel), since a body may move its parcel (the
  packing correction does).

The halo is ``HALO_SLABS`` where the blocks are wide enough (``min width // 2`` where not):
a parcel's stencil and a body's writes to its own cell's neighbours reach two slabs, so a
parcel that has drifted a slab out of its block since the sort still adds in its pass.
With one pass and no halo (as before 2026-12-24) the parcels of the slabs beside each
block boundary, some 12 % of a 1e6-parcel bubbling box, went to the one-thread pass: a
third of the packing correction's time, while the other thread idled.

A body's sums that are not a cell's (momentum given to the walls, mass removed) go to its
block's entry of a per-block field (the ``slot`` the scatter hands it), with plain adds in
the passes. The entries of two blocks lie ``SLOT_STRIDE`` apart, 192 bytes for an f64
3-vector: in one 64-byte cache line, two threads' plain adds to their own entries made the
line travel between the cores at every add (false sharing), as an atomic add to one shared
sum does (each of them 20 ns a parcel on 2 threads, against 0.3 ns in a register).

Each cell's sum is then made in an order fixed by the parcels' state (the even blocks'
parcels, the odd blocks', then the one-thread pass's, each block in index order): a run
repeats bit for bit on the same thread count, as the one-thread scatter did. The partition
is only an ordering: any state (unsorted, loaded, grown) scatters correctly, the sort only
keeps the one-thread pass small. With one thread (or a GPU, whose atomics are fast) the
kernels keep their single loop (``on`` is False).
"""
import numpy as np
import taichi as ti


HALO_SLABS = 3          # slabs either side of its own that a block may write, at most
COLOURS = 2             # passes of a scatter: the even blocks, then the odd
#: entries of a per-block sum field between two blocks' entries (``SlabPartition.slots``)
SLOT_STRIDE = 8


@ti.data_oriented
class SlabPartition:
    def __init__(self, grid_shape, capacity: int, threads: int):
        self.nx = int(grid_shape[0])
        self.slab_cells = int(grid_shape[1]) * int(grid_shape[2])
        # two blocks a thread, each at least two slabs wide
        T = int(threads)
        self.threads = T if T > 1 and self.nx >= 2 * COLOURS * T else 1
        self.on = self.threads > 1
        self.blocks = COLOURS * self.threads if self.on else 1
        self.colours = COLOURS if self.on else 1
        # the size of a per-block sum field: block b's entry is ``b * slot_stride`` (the slot
        # the scatter hands its body; the one-thread pass's is entry 0, block 0's)
        self.slot_stride = SLOT_STRIDE if self.on else 1
        self.slots = self.blocks * self.slot_stride
        B = self.blocks
        self.p_start = ti.field(ti.i32, shape=B + 1)
        self.i_start = ti.field(ti.i32, shape=B + 1)
        self.halo = ti.field(ti.i32, shape=())
        self._slab_first = ti.field(ti.i32, shape=self.nx + 1)
        # 1 where the first pass left a parcel to the second (reset there)
        self.deferred = ti.field(ti.u8, shape=int(capacity) if self.on else 1)
        # how many the passes marked (the one-thread pass reads the marks only if any)
        self.n_deferred = ti.field(ti.i32, shape=())
        self._big = np.iinfo(np.int32).max
        self.reset()

    def reset(self):
        """One block holding every parcel and every slab (until the next ``update``)."""
        B = self.blocks
        self.p_start.from_numpy(np.array([0] + [self._big] * B, dtype=np.int32))
        self.i_start.from_numpy(np.array([0] + [self.nx] * B, dtype=np.int32))
        self.halo[None] = 0

    @ti.kernel
    def _first_of_slabs(self, cell: ti.template(), n: ti.i32):
        for i in self._slab_first:
            self._slab_first[i] = n
        for p in range(n):
            c = cell[p]
            if c >= 0:
                ti.atomic_min(self._slab_first[c // self.slab_cells], p)

    def update(self, cell, n: int):
        """Cut the ``n`` parcels (sorted by ``cell``) into blocks of about equal counts at slab
        starts; no block gets fewer than two slabs or an empty parcel range where another
        choice exists, else the partition falls back to one block."""
        if not self.on:
            return
        if n <= 0:
            self.reset()
            return
        self._first_of_slabs(cell, n)
        first = self._slab_first.to_numpy()
        # a slab holding no parcel starts where the next one does (first is then monotone)
        first = np.minimum.accumulate(first[::-1])[::-1]
        B = self.blocks
        cuts = [0]
        for b in range(1, B):
            i = int(np.searchsorted(first, b * n / B))
            i = min(max(i, cuts[-1] + 2), self.nx - 2 * (B - b))
            cuts.append(i)
        cuts.append(self.nx)
        if any(cuts[b + 1] - cuts[b] < 2 for b in range(B)):
            self.reset()
            return
        p = [0] + [int(first[i]) for i in cuts[1:-1]] + [self._big]
        self._set(np.array(p, dtype=np.int32), np.array(cuts, dtype=np.int32))

    def _set(self, p_start, i_start):
        """Take the cut (parcel and slab starts) and the halo its narrowest block allows."""
        self.p_start.from_numpy(p_start)
        self.i_start.from_numpy(i_start)
        self.halo[None] = min(HALO_SLABS, int(np.diff(i_start).min()) // 2)

    def state(self) -> dict:
        """The cut in use (for checkpoints): it was made at the last sort, from the parcels
        as they were then, so a run resumed from a checkpoint between sorts must take it
        back rather than cut anew, or its sums would add in another order."""
        return {"p_start": self.p_start.to_numpy(), "i_start": self.i_start.to_numpy()}

    def load_state(self, st: dict) -> bool:
        """Take back a cut from ``state`` where it has this partition's block count (a run
        resumed on another thread count keeps the cut made at loading); returns whether."""
        p, i = st.get("p_start"), st.get("i_start")
        if p is None or i is None or len(p) != self.blocks + 1 or len(i) != self.blocks + 1:
            return False
        self._set(np.asarray(p, dtype=np.int32), np.asarray(i, dtype=np.int32))
        return True

    @ti.func
    def block_range(self, b, n):
        """Parcel index range [lo, hi) of block b among n parcels."""
        return ti.min(self.p_start[b], n), ti.min(self.p_start[b + 1], n)

    @ti.func
    def owns(self, b, i_lo, i_hi):
        """Whether block b may write every slab from i_lo to i_hi (unwrapped x indices): its
        own slabs and ``halo`` either side, within the grid (a periodic wrap is never)."""
        hw = self.halo[None]
        return i_lo >= ti.max(self.i_start[b] - hw, 0) and i_hi < ti.min(self.i_start[b + 1] + hw, self.nx)

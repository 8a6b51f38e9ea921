"""Close-pack projection of the parcels' positions (MP-PIC, implicit stress).

The packing correction (``solver.solids.packing``, ``PackingCorrection._correct``) works from the grid:
its velocity is linear across a cell and its solution is linearised, so the parcels it moves
do not always realise the fraction it solved for. A cell that the corrected parcels still
overpack (trilinear deposit, as every kernel and diagnostic reads it) most often sits among
nearly packed neighbours that it cannot push into.

This step closes that gap on the parcels themselves. While some gas cell is more than
``TRIGGER`` above close pack ``a_cp`` (at most ``ROUNDS`` rounds), every parcel takes a
gradient-descent step on the overpacking

    F = 1/2 sum_cells e_i^2,      e_i = max(a_i - a_cp - TARGET, 0),

with ``a_i`` the trilinear deposit of the parcels' volumes: the parcel moves by
``-ALPHA`` times the gradient of the trilinearly interpolated excess at its position
(in cells, at most ``MAX_MOVE`` cells per axis), the exact derivative of the deposit it
makes (wall-folded corners included). Only parcels within one cell of an overpacked cell
move; they move away from it, so cells below close pack take what they have room for and,
if they overpack in turn, pass it on in the next round. Positions only: no velocity,
momentum or mass changes; a parcel never crosses a wall, a solid cell or an outlet here (it
stops just inside its cell on that axis).

The rounds cost in proportion to the parcels they move, not to all parcels: a round runs only
over the parcels of the cells beside an overpacked one (``near``, a byte a cell, the gate of
``Interphase.scatter_where``), and each parcel that moves takes its trilinear share of the
solids fraction from where it was to where it goes (``Interphase.move_volume``), so the next
round's excess needs no new deposit of every parcel. On the 1e6-parcel bench box at its
sustained bubbling (4-5 rounds a step) a deposit of every parcel between rounds was about
19 ms a round and the descent over all parcels 15 ms (README, "The close-pack projection's
rounds").

For one overpacked node among empty ones a round removes about ``1.6 ALPHA`` of its excess
(parcels spread evenly over its stencil; ``sum_b prod_{c != b} w_c^2`` averages 1/3 against
the weight's 1/8), so ``ALPHA`` = 0.4 takes about two thirds of it per round.
"""
import itertools

import taichi as ti

from ..grid import INTERIOR

f32, f64 = ti.f32, ti.f64

TRIGGER = 0.01       # a round runs while a cell is more than this above close pack
TARGET = 0.005       # the excess counted is what lies more than this above close pack
ROUNDS = 30          # at most this many rounds per step (README "What holds the bed up": 6 left a collapse at 0.64)
ALPHA = 0.4          # step of the descent (see the module docstring)
MAX_MOVE = 0.25      # at most this many cells per axis per round

_NEIGHBOURHOOD = tuple(itertools.product((-1, 0, 1), repeat=3))   # a cell and its 26 neighbours


@ti.data_oriented
class ClosePackProjection:
    def __init__(self, gas, parcels, interphase, eps_cp: float):
        self.g = gas
        self.pc = parcels
        self.ip = interphase
        self.eps_cp = float(eps_cp)
        self.excess = ti.field(ti.f32, shape=gas.shape)     # (a descent's step, not a balance)
        # per cell (linear index, as ``ParcelStore.cell``): 1 where the cell or one of its 26
        # neighbours has an excess, so that a parcel there may move (``_descend``'s gate)
        nx, ny, nz = gas.shape
        self.near = ti.field(ti.u8, shape=nx * ny * nz)
        self.peak = ti.field(f64, shape=())
        self.last_rounds = 0
        self.rounds = 0              # summed over steps (a diagnostic, read by the bench)
        self.steps = 0

    @ti.kernel
    def _excess(self) -> ti.f64:
        """The excess of each gas cell over close pack + TARGET; returns the largest fraction."""
        g = self.g
        ip = self.ip
        self.peak[None] = 0.0
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*self.excess.shape)):
            e = 0.0
            if g.fluid[I] == 1:
                a = ip.eps_s[I]
                e = ti.max(a - self.eps_cp - TARGET, 0.0)
                ti.atomic_max(self.peak[None], a)
            self.excess[I] = ti.cast(e, ti.f32)
            self.near[self.pc.linear_cell(I)] = ti.cast(0, ti.u8)
        # each overpacked cell opens itself and its 26 neighbours (a store of the same value
        # from whichever threads: no atomics needed)
        ti.loop_config(serialize=g.serial)
        for I in ti.grouped(ti.ndrange(*self.excess.shape)):
            if self.excess[I] > 0.0:
                for o in ti.static(_NEIGHBOURHOOD):
                    J, inside = g.wrap_cell(I + ti.Vector(o))
                    if inside:
                        self.near[self.pc.linear_cell(J)] = ti.cast(1, ti.u8)
        return self.peak[None]

    @ti.kernel
    def _descend(self, n: ti.i32, colour: ti.i32):
        """One round of the descent over the parcels beside an overpacked cell (``near``),
        each moving its own share of ``eps_s`` with it (``Interphase.move_volume``, a scatter:
        the parcels of a cell on one thread, so that a run repeats), so that the next round's
        excess needs no deposit of every parcel."""
        self.ip.scatter_where(n, self.near, self._descend_one, 1, 0, colour)

    @ti.func
    def _descend_one(self, p, _slot, plain: ti.template(), _arg):
        g = self.g
        pc = self.pc
        ip = self.ip
        x = pc.x[p]
        own = ip.own_cell(x)
        fr = ti.Vector([0.0, 0.0, 0.0])
        for b in ti.static(range(3)):
            s = (x[b] - g.origin[b]) / g.h[b] - 0.5
            fr[b] = s - ti.floor(s)
        # gradient (per cell length) of the trilinear excess at x, as the deposit folds it
        grad = ti.Vector([0.0, 0.0, 0.0])
        i0, frc = ip.stencil_base(x, -1)
        for c in ti.static(range(8)):
            K, _ = ip.corner_cell(i0, frc, own, c)
            e = self.excess[K]
            if e > 0.0:
                wb = ti.Vector([0.0, 0.0, 0.0])
                for b in ti.static(range(3)):
                    wb[b] = fr[b] if ti.static((c >> b) & 1) else 1.0 - fr[b]
                for b in ti.static(range(3)):
                    sgn = 1.0 if ti.static((c >> b) & 1) else -1.0
                    others = 1.0
                    for q in ti.static(range(3)):
                        if ti.static(q != b):
                            others *= wb[q]
                    grad[b] += sgn * e * others
        if grad.norm() > 0.0:
            xn = x
            for b in ti.static(range(3)):
                step = ti.min(ti.max(-ALPHA * grad[b], -MAX_MOVE), MAX_MOVE)
                xn[b] = x[b] + step * g.h[b]
                lo = g.origin[b] + ti.cast(own[b], f64) * g.h[b]
                k = 0
                if xn[b] >= lo + g.h[b]:
                    k = 1
                elif xn[b] < lo:
                    k = -1
                if k != 0:
                    eb = ti.Vector([0, 0, 0])
                    eb[b] = k
                    F = own + eb if k == 1 else own
                    Fw, _ = g.wrap_face(b, F)
                    if g.face_kind[b][Fw] != INTERIOR or g.is_fluid(own + eb) == 0:
                        # no crossing of a wall, a solid cell or an outlet here
                        xn[b] = lo + (0.999 if k == 1 else 0.001) * g.h[b]
                    elif ti.static(g.periodic[b]):
                        L = g.h[b] * g.shape[b]
                        if xn[b] < g.origin[b]:
                            xn[b] += L
                        elif xn[b] >= g.origin[b] + L:
                            xn[b] -= L
            # an edge or corner crossing can still land in a solid cell: stay
            if g.is_fluid(ip.own_cell(xn)) == 1:
                ip.move_volume(ip.parcel_volume(p), x, xn, plain)
                pc.x[p] = xn
                pc.cell[p] = pc.cell_of(xn)

    def project(self, deposit: bool = True):
        """Rounds of descent until no gas cell is more than TRIGGER above close pack (at most
        ROUNDS); leaves the interphase's solids fraction ``eps_s`` at the parcels' final
        positions (one deposit of every parcel, ``Interphase.deposit_fraction``, then each
        round's moved parcels carry their share; ``pred_vol`` and its moments stay the
        predicted state's, which only the packing correction reads).
        ``deposit`` False: ``eps_s`` is already that of the parcels' positions."""
        rounds = 0
        if deposit:
            self.ip.deposit_fraction()
        while rounds < ROUNDS and self._excess() > self.eps_cp + TRIGGER:
            self.ip.scatter_passes(self._descend, self.pc.n)
            rounds += 1
        self.last_rounds = rounds
        self.rounds += rounds
        self.steps += 1

    def project_after_flow(self, flow):
        """The projection again after the solids flow (``StepFlow``) fed or returned parcels
        (into a packed bed they overpack their cell until the next correction): the solids
        fraction the last projection left, changed by the parcels the flow placed and took
        (``Interphase.change_volume``), not a deposit of every parcel again (17 ms a step of
        the FCC regenerator's 1.5e6 parcels at 10 cm, which feeds, withdraws and returns
        parcels every step)."""
        self.ip.change_volume(flow.placed_index(), flow.taken_index())
        self.project(deposit=False)

    def load_kernels(self):
        """Load the descent's kernel now (over no parcels: nothing moves). A bed that needs
        no round for many steps would otherwise load it at the first step that does, and a
        timing of that step (``reactor-designer bench``) would charge the loading to it."""
        self._descend(0, 0)

"""Solids flowing through: inlets at a mass flow, withdrawals, a cyclone return loop.

Runs after the parcels moved (``Model._step``), before the effects, so that an effect sees
the parcels a step leaves: parcels withdrawn here, like those that left through a gas
outlet, carry ``cell = -1`` until the step's compaction.

* **Inlets** (``scene.solids_inlets``): each step owes ``mass_flow x dt`` (with a schedule,
  its mean over the step, so that the owed mass is the schedule's integral); whole parcels of the inlet's parcel mass are injected and the
  fraction of a parcel carried to the next step, so the injected mass after any time is
  the set mass to within one parcel. Parcels appear at random points of the patch's
  boundary faces, a tenth of a cell inside, moving inward at the port's solids velocity
  ``mass_flow / (rho_p (1 - voidage) A)``; diameters drawn by mass from the material's
  distribution, parcel mass that of the initial bed's parcels (or ``parcel_weight``
  particles). The carrier gas is the gas inlet ``carrier_gas`` names.
* **Withdrawals** (``scene.solids_outlets``, region: the gas cells touching the patch's
  boundary faces): ``mass_flow`` takes parcels from the region (random order) for the mass
  owed, carrying the remainder; ``level_control`` takes what the inventory exceeds its
  target (the initial inventory unless given), so it holds the inventory to a parcel or
  two while the region has solids; ``free`` takes every parcel in the region.
* **Cyclone return** (``mode: cyclone_return``): parcels that left through a gas outlet in
  the region re-enter at ``return_to`` (random within a tenth of a cell, at rest): the
  solids the gas carries out are counted as cyclone loading and kept in the loop.

Host-side work is per step and proportional to the parcels' count (one read of the cell
index, diameter, weight and density per step for a withdrawal or a return); a scene with
none of these builds nothing.
"""

import math
from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..grid import patch_faces
from ..scene import SceneError
from ..simulation import SimulationFailure

f32, f64 = ti.f32, ti.f64


def schedule_value(schedule, mode: str, t: float, base: float) -> float:
    """Value of a schedule [(time_s, value), ...] at t: ``ramp`` interpolates linearly
    (constant outside), ``steps`` holds each value from its time on; none: ``base``."""
    if not schedule:
        return base
    ts = [p[0] for p in schedule]
    vs = [p[1] for p in schedule]
    if mode == "steps":
        k = int(np.searchsorted(ts, t, side="right")) - 1
        return base if k < 0 else float(vs[k])
    return float(np.interp(t, ts, vs))


def schedule_mean(schedule, mode: str, t0: float, t1: float, base: float) -> float:
    """Mean of a schedule over [t0, t1] (its value at t0 when t1 <= t0): exact for both
    modes (midpoint rule between the schedule's own points), so that the mass a step
    delivers, summed over steps, is the schedule's integral whatever the steps."""
    if not schedule or t1 <= t0:
        return schedule_value(schedule, mode, t0, base)
    cuts = [t0] + [p[0] for p in schedule if t0 < p[0] < t1] + [t1]
    total = 0.0
    for a, b in zip(cuts, cuts[1:]):
        total += schedule_value(schedule, mode, 0.5 * (a + b), base) * (b - a)
    return total / (t1 - t0)


def parcel_mass_kg(scene, material, initial_parcel_mass_kg: float) -> float:
    """Mass of one injected parcel: the initial bed's mean, else parcel_weight particles."""
    if initial_parcel_mass_kg:
        return initial_parcel_mass_kg
    w = scene.numerics.parcel_weight or 1.0
    return w * material.density_kg_m3 * math.pi / 6.0 * material.sauter_diameter_m ** 3


#: a scene that withdraws solids holds its inventory: the store's extra room for inlet
#: parcels is then what the inlets feed in this long (a withdrawal that lags the feed by
#: more than that over the run fills the store, and the run stops with a clear message)
WITHDRAWING_HORIZON_S = 60.0


def inlet_parcels(scene, initial_parcel_mass_kg: float, initial_parcels: int) -> int:
    """Extra parcel-store room for the solids inlets: their parcels at peak rate up to
    ``numerics.end_time_s``; when the scene also withdraws solids (mass flow, level control
    or free outlets), the inventory is held, and the room is the initial bed's count plus
    ``WITHDRAWING_HORIZON_S`` of feed, if that is less. Compaction frees withdrawn slots."""
    withdraws = any(s.mode != "cyclone_return" for s in scene.solids_outlets)
    n = 0
    for s in scene.solids_inlets:
        peak = max([s.mass_flow_kg_s] + [v for _, v in s.schedule])
        m = parcel_mass_kg(scene, scene.material(s.material), initial_parcel_mass_kg)
        span = scene.numerics.end_time_s
        k = int(math.ceil(peak * span / m)) + 1
        if withdraws:
            k = min(k, initial_parcels + int(math.ceil(peak * WITHDRAWING_HORIZON_S / m)) + 1)
        n += k
    return n


@dataclass
class _Port:
    spec: object
    faces: np.ndarray          # (k, 3) boundary face indices
    axis: int
    side: int
    area_m2: float
    region: np.ndarray         # bool over linear cell index
    owed_kg: float = 0.0


@ti.data_oriented
class SolidsFlow:
    def __init__(self, model):
        self.model = model
        scene = model.scene
        self.scene = scene
        self.geometry = model.geometry
        self.pc = model.parcels
        self.rng = np.random.default_rng(scene.numerics.seed + 7919)
        g = scene.grid
        self.h = np.asarray(g.cell_size, float)
        self.origin = np.asarray(g.origin, float)
        gas_inlet_names = {i.name for i in scene.gas_inlets}
        self.inlets, self.withdrawals, self.returns = [], [], []
        for s in scene.solids_inlets:
            if s.carrier_gas is not None and not any(n == s.carrier_gas or n.startswith(s.carrier_gas + "_")
                                                     for n in gas_inlet_names):
                raise SceneError(f"solids_inlets.{s.name}.carrier_gas: {s.carrier_gas!r} is not a gas inlet "
                                 f"({', '.join(sorted(gas_inlet_names)) or 'none'})")
            self.inlets.append(self._port(s, "solids_inlets"))
        for s in scene.solids_outlets:
            port = self._port(s, "solids_outlets")
            (self.returns if s.mode == "cyclone_return" else self.withdrawals).append(port)
        self.target_kg = {}
        self.injected_kg = 0.0
        self.withdrawn_kg = 0.0
        self.returned_kg = 0.0

    # ------------------------------------------------------------------ set-up
    def _port(self, spec, what):
        faces, axis, side = patch_faces(self.geometry, spec.location)
        if len(faces) == 0:
            raise SceneError(f"{what}.{spec.name}.location: {spec.location.center} has no vessel boundary face "
                             "there at this cell size")
        shape = self.geometry.fluid.shape
        cells = faces.copy()
        if side == 1:
            cells[:, axis] -= 1            # the gas cell is on the low side of a +side face
        region = np.zeros(int(np.prod(shape)), dtype=bool)
        region[np.ravel_multi_index(tuple(cells.T), shape)] = True
        face_area = self.h[(axis + 1) % 3] * self.h[(axis + 2) % 3]
        return _Port(spec, faces, axis, side, face_area * len(faces), region)

    def parcel_mass_kg(self, material) -> float:
        return parcel_mass_kg(self.scene, material, self.model.initial_parcel_mass_kg)

    def initialize(self):
        inv = self.model.parcels.mass_kg()
        for p in self.withdrawals:
            if p.spec.mode == "level_control":
                self.target_kg[p.spec.name] = p.spec.target_inventory_kg or inv

    # ------------------------------------------------------------------ step
    def step(self, t: float, dt: float) -> "StepFlow":
        """Returns, then withdrawals, then inlets, for the step just taken (ending at t + dt)."""
        out = StepFlow()
        if self.returns or self.withdrawals:
            cell = self._cells()     # one read of the parcels' cells a step
        if self.returns:
            out.returned_kg, out.returned_n = self._return(cell, out.placed)
        if self.withdrawals:
            out.withdrawn_kg, out.withdrawn_n = self._withdraw(cell, t + dt, dt, out.taken)
        for port in self.inlets:
            first = self.pc.n
            kg, n, hin = self._inject(port, t + dt, dt)
            if n:
                out.placed.append(np.arange(first, first + n, dtype=np.int32))
            out.injected_kg += kg
            out.injected_n += n
            out.injected.append(hin)
        self.injected_kg += out.injected_kg
        self.withdrawn_kg += out.withdrawn_kg
        self.returned_kg += out.returned_kg
        return out

    @ti.kernel
    def _cells_kernel(self, n: ti.i32, out: ti.types.ndarray(dtype=ti.i32, ndim=1)):
        for p in range(n):
            c = -1
            if self.pc.cell[p] >= 0:
                c = self.pc.cell_of(self.pc.x[p])
            else:
                c = -2 - self.pc.cell_of(self.pc.x[p])      # left: -2 - the cell it left from
            out[p] = c

    def _cells(self) -> np.ndarray:
        """Each parcel's cell below n, or -2 - the cell a parcel left from (into a host array:
        a field of the parcels' capacity took 4 bytes a parcel for one read a step)."""
        n = self.pc.n
        out = np.empty(max(n, 1), np.int32)
        self._cells_kernel(n, out)
        return out[:n]

    @ti.kernel
    def _masses_kernel(self, idx: ti.types.ndarray(dtype=ti.i32, ndim=1), out: ti.types.ndarray(dtype=ti.f64, ndim=1),
                       k: ti.i32):
        for j in range(k):
            p = idx[j]
            out[j] = ti.cast(self.pc.w[p], f64) * ti.cast(self.pc.rho[p], f64) * (math.pi / 6.0) \
                * ti.cast(self.pc.d[p], f64) ** 3

    def _masses(self, idx: np.ndarray) -> np.ndarray:
        """Masses (f64) of the parcels ``idx``, as the parcel store's own mass sums take them
        (``ParcelStore.total_mass``); only the candidates of a port: reading every parcel's
        diameter, density and weight to the host made most of the solids flow's 2.5 % of the
        FCC regenerator's step (1.0 % since)."""
        idx = np.ascontiguousarray(idx, np.int32)
        out = np.empty(max(len(idx), 1), np.float64)
        if len(idx):
            self._masses_kernel(idx, out, len(idx))
        return out[:len(idx)]

    def _return(self, cell, placed):
        left = np.flatnonzero(cell <= -2)
        if len(left) == 0:
            return 0.0, 0
        from_cell = -2 - cell[left]
        take = np.zeros(len(left), dtype=bool)
        for port in self.returns:
            take |= port.region[from_cell]
        idx = left[take]
        if len(idx) == 0:
            return 0.0, 0
        kg = float(self._masses(idx).sum())
        # each returned parcel goes to the return point of the first port it left by
        port_of = np.full(len(idx), 0)
        fc = from_cell[take]
        for k in range(len(self.returns) - 1, -1, -1):
            port_of[self.returns[k].region[fc]] = k
        x = np.empty((len(idx), 3))
        for k, port in enumerate(self.returns):
            sel = port_of == k
            x[sel] = np.asarray(port.spec.return_to) + (self.rng.random((sel.sum(), 3)) - 0.5) * 0.2 * self.h
        self._revive(idx.astype(np.int32), x)
        placed.append(idx.astype(np.int32))
        return kg, len(idx)

    @ti.kernel
    def _revive_kernel(self, idx: ti.types.ndarray(), x: ti.types.ndarray(), k: ti.i32):
        for j in range(k):
            p = idx[j]
            xp = ti.Vector([x[j, 0], x[j, 1], x[j, 2]], dt=f64)
            self.pc.x[p] = xp
            self.pc.v[p] = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            self.pc.acc[p] = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            self.pc.cell[p] = self.pc.cell_of(xp)

    def _revive(self, idx, x):
        self._revive_kernel(np.ascontiguousarray(idx), np.ascontiguousarray(x, dtype=np.float64), len(idx))

    @ti.kernel
    def _remove_kernel(self, idx: ti.types.ndarray(), k: ti.i32):
        for j in range(k):
            self.pc.cell[idx[j]] = -1

    def _withdraw(self, cell, t, dt, taken):
        total_kg, total_n = 0.0, 0
        inventory = None
        for port in self.withdrawals:
            mode = port.spec.mode
            if mode == "mass_flow":
                # owed whether or not solids are at the port now: a step that finds its cells
                # empty leaves its share to the next ones (the mean rate is the set one)
                rate = schedule_mean(port.spec.schedule, port.spec.schedule_mode, t - dt, t,
                                     port.spec.mass_flow_kg_s)
                port.owed_kg += rate * dt
            live = cell >= 0
            cand = np.flatnonzero(live & port.region[np.maximum(cell, 0)])
            if len(cand) == 0:
                continue
            self.rng.shuffle(cand)
            m = self._masses(cand)
            if mode == "free":
                take = np.ones(len(cand), dtype=bool)
            else:
                if mode == "mass_flow":
                    want = port.owed_kg
                else:   # level control: what the inventory exceeds its target
                    if inventory is None:
                        inventory = self.model.parcels.mass_kg()
                    want = inventory - total_kg - self.target_kg[port.spec.name]
                # whole parcels while the owed mass covers at least half of the next one
                cum = np.cumsum(m)
                take = cum - 0.5 * m <= want
            kg = float(m[take].sum())
            if mode == "mass_flow":
                port.owed_kg -= kg
            idx = cand[take].astype(np.int32)
            if len(idx):
                self._remove_kernel(np.ascontiguousarray(idx), len(idx))
                taken.append(idx)
                cell[idx] = -1
            total_kg += kg
            total_n += len(idx)
        return total_kg, total_n

    def _inject(self, port, t, dt):
        s = port.spec
        mat = self.scene.material(s.material)
        rate = schedule_mean(s.schedule, s.schedule_mode, t - dt, t, s.mass_flow_kg_s)
        m_parcel = self.parcel_mass_kg(mat)
        port.owed_kg += rate * dt
        k = int(math.floor(port.owed_kg / m_parcel + 1e-9))
        if k <= 0:
            return 0.0, 0, (0.0, mat.heat_capacity_J_kgK, s.temperature_K, self._composition(s, mat))
        if self.pc.n + k > self.pc.capacity:
            raise SimulationFailure(self.model.step_count, t, f"solids_inlets.{s.name}: the parcel store is full "
                                    f"({self.pc.capacity} parcels): the solids fed exceed those withdrawn; set "
                                    "numerics.parcel_capacity higher or withdraw more (mode: level_control)",
                                    {"parcels": self.pc.n, "capacity": self.pc.capacity, "new_parcels": k})
        port.owed_kg -= k * m_parcel
        rng = self.rng
        f = port.faces[rng.integers(0, len(port.faces), k)].astype(float)
        a, side = port.axis, port.side
        x = self.origin + (f + rng.random((k, 3))) * self.h
        x[:, a] = self.origin[a] + f[:, a] * self.h[a] - side * 0.1 * self.h[a]
        u_in = rate / (mat.density_kg_m3 * (1.0 - s.voidage) * port.area_m2) if rate > 0 else 0.0
        v = np.zeros((k, 3))
        v[:, a] = -side * u_in
        d_bins = np.asarray(mat.diameters_m, float)
        cls = rng.choice(len(d_bins), size=k, p=np.asarray(mat.mass_fractions, float))
        d = d_bins[cls]
        w = m_parcel / (mat.density_kg_m3 * math.pi / 6.0 * d ** 3)
        comp = self._composition(s, mat)
        scalars = {"temperature": s.temperature_K, "heat_capacity": mat.heat_capacity_J_kgK}
        m_each = mat.density_kg_m3 * math.pi / 6.0 * d ** 3
        for e in self.model.effects:        # per-parcel scalars an effect derives (coke on catalyst, ...)
            if hasattr(e, "inlet_scalars"):
                scalars.update(e.inlet_scalars(comp, particle_mass_kg=m_each))
        self.pc.append(x, v, d, np.full(k, mat.density_kg_m3), w, scalars)
        return k * m_parcel, k, (k * m_parcel, mat.heat_capacity_J_kgK, s.temperature_K, comp)

    @staticmethod
    def _composition(spec, material) -> dict:
        """Mass fractions on the fed particles (C, H of coke, ...): the inlet's, else the material's."""
        return dict(spec.composition) if spec.composition else dict(material.composition)

    def reset_ledger(self):
        """Totals and carried fractions from zero (a run started from another's state)."""
        self.injected_kg = self.withdrawn_kg = self.returned_kg = 0.0
        for p in (*self.inlets, *self.withdrawals):
            p.owed_kg = 0.0

    # ------------------------------------------------------------------ state
    def state(self) -> dict:
        owed = np.array([p.owed_kg for p in (*self.inlets, *self.withdrawals)])
        return {"owed_kg": owed, "totals_kg": np.array([self.injected_kg, self.withdrawn_kg, self.returned_kg]),
                "targets_kg": np.array([self.target_kg.get(p.spec.name, np.nan) for p in self.withdrawals]),
                "rng": _rng_words(self.rng)}

    def load_state(self, st: dict):
        for p, v in zip((*self.inlets, *self.withdrawals), st.get("owed_kg", [])):
            p.owed_kg = float(v)
        if "totals_kg" in st:
            self.injected_kg, self.withdrawn_kg, self.returned_kg = (float(v) for v in st["totals_kg"])
        for p, v in zip(self.withdrawals, st.get("targets_kg", [])):
            if np.isfinite(v):
                self.target_kg[p.spec.name] = float(v)
        if "rng" in st:          # a resumed run draws the same positions as an uninterrupted one
            _set_rng_words(self.rng, st["rng"])


_MASK64 = (1 << 64) - 1


def _rng_words(rng) -> np.ndarray:
    """A PCG64 generator's state as six uint64 words (checkpoints hold arrays, not objects)."""
    st = rng.bit_generator.state
    a, c = st["state"]["state"], st["state"]["inc"]
    return np.array([a >> 64, a & _MASK64, c >> 64, c & _MASK64, st["has_uint32"], st["uinteger"]], dtype=np.uint64)


def _set_rng_words(rng, words) -> None:
    w = [int(x) for x in np.asarray(words, dtype=np.uint64)]
    rng.bit_generator.state = {"bit_generator": "PCG64", "state": {"state": (w[0] << 64) | w[1], "inc": (w[2] << 64) | w[3]},
                               "has_uint32": w[4], "uinteger": w[5]}


@dataclass
class StepFlow:
    injected_kg: float = 0.0
    injected_n: int = 0
    withdrawn_kg: float = 0.0
    withdrawn_n: int = 0
    returned_kg: float = 0.0
    returned_n: int = 0

    def __post_init__(self):
        self.injected = []           # per inlet (mass kg, heat capacity J/(kg K), temperature K, composition)
        # the parcels this step's flow put in the vessel (fed, returned) and took out
        # (withdrawn), as index arrays: what changed of the solids fraction since the
        # close-pack projection (``ClosePackProjection.project_after_flow``)
        self.placed = []
        self.taken = []

    def placed_index(self):
        return _joined(self.placed)

    def taken_index(self):
        return _joined(self.taken)


def _joined(parts):
    return np.ascontiguousarray(np.concatenate(parts) if parts else np.zeros(0, np.int32), np.int32)

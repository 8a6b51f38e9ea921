"""The model: a scene's fields and kernels, advanced one step at a time.

A step, in order (MP-PIC; architecture.md):

1. deposit parcels to the grid: solids fraction, implicit drag sums, collision statistics;
2. gas step: momentum predictor with implicit drag, pressure correction to the mass
   tolerance, velocity and density update (``solver.gas``);
3. solid stress on the grid, face data (gas velocity, pressure and stress gradients);
4. parcels: semi-implicit drag, damping, move, walls, outlets; then the solid stress: the
   explicit bounded correction inside the push, or the implicit packing projection
   (predicted positions deposited, packing equation solved, parcels corrected, then what
   they still overpack relieved on their positions, ``solver.solids.close_pack``);
4b. solids flowing through (``solver.parcels.solids_flow``, when the scene has solids
   inlets or outlets): the cyclone return, withdrawals, then the inlets' new parcels; when
   parcels were fed or returned, the close-pack projection again (implicit stress), so a
   feed into a packed bed does not overpack its port's cell until the next step;
5. effects in their slots: gas scalars carried with the step's mass fluxes (enthalpy,
   mass fractions), then exchanges and sources (mass a reaction moves from the parcels to
   the gas enters the cell's gas density; the next pressure equation pushes it out); the
   equation of state refreshed;
6. ledgers and guards: gas mass, solids mass; one pass over the grid for the largest cell
   solids fraction at the end of the step, the largest gas speed and the non-finite gas
   values; ``check_step`` (``solver.guards``: NaN/Inf, a parcel moving more than a cell,
   overpacking) tells the ``Simulation`` whether the step stands; next dt.

The model opens no file and keeps no clock beyond ``time_s``/``step_count``: the
``Simulation`` owns stopping, schedules and writers.
"""
from dataclasses import dataclass

import numpy as np

from . import effects as effects_mod
from .gas import GasFields, GasSolver
from .grid import INLET, OUTLET, build_geometry
from .interphase import Interphase
from .parcels import ParcelStore, seed_initial_beds
from .phase_timer import phase
from .scene import Scene, SceneError
from .parcels.solids_flow import SolidsFlow, inlet_parcels, schedule_mean
from .solids.mppic import MPPIC
from .monitors import FluxPlanes
from .guards import StepScan, check_step


@dataclass
class StepReport:
    dt_s: float
    gas_inflow_kg: float
    gas_outflow_kg: float
    gas_accumulation_kg: float
    pressure_iterations: int
    pressure_converged: bool
    solids_out_kg: float
    parcels_out: int
    max_parcel_speed_m_s: float
    max_parcel_travel_cells: float
    max_gas_speed_m_s: float
    finite: bool = True
    solids_in_kg: float = 0.0          # injected by the solids inlets
    cyclone_kg: float = 0.0            # solids that left with the gas (returned or not)
    solids_to_gas_kg: float = 0.0      # mass the effects moved from the parcels to the gas (burnt coke)
    peak_solids_fraction: float = float("nan")   # the largest gas-cell solids fraction after the correction
    nonfinite_gas: int = 0             # gas pressures and face velocities that are NaN or infinite
    dt_limit: str = ""                 # what set dt_s (solver.simulation.DT_LIMITS; the Simulation fills it in)

    @property
    def gas_imbalance_kg(self) -> float:
        return self.gas_inflow_kg - self.gas_outflow_kg - self.gas_accumulation_kg


def parcel_capacity(scene: Scene, seed) -> int:
    """Parcels the store holds for ``scene`` with its initial beds seeded as ``seed``
    (``seed_initial_beds``): ``numerics.parcel_capacity``, else the initial parcels times
    ``parcel_capacity_factor`` plus what the solids inlets feed."""
    num = scene.numerics
    n0 = 0 if seed is None else len(seed["d"])
    if num.parcel_capacity is not None:
        if num.parcel_capacity < n0:
            raise SceneError(f"numerics.parcel_capacity: {num.parcel_capacity} is below the initial bed's "
                             f"{n0} parcels")
        return int(num.parcel_capacity)
    capacity = max(16, int(np.ceil(n0 * num.parcel_capacity_factor)) + 16)
    if scene.solids_inlets:
        capacity += inlet_parcels(scene, seed["mass_kg"] / n0 if n0 else 0.0, n0)
    return capacity


def dem_weight(scene: Scene, seed) -> float:
    """The weight W DEM's contact law scales for (physics.md 2b): ``numerics.parcel_weight``
    when the parcels are given by it, else the seeded parcels' mass-weighted mean weight
    (``n_parcels``: the real particles a parcel stands for), at least 1."""
    num = scene.numerics
    if num.n_parcels is None and num.parcel_weight:
        return float(num.parcel_weight)
    if seed is None or not len(seed["w"]):
        return 1.0
    w = np.maximum(np.asarray(seed["w"], float), 1.0)
    m = w * np.asarray(seed["rho"], float) * np.asarray(seed["d"], float) ** 3
    return float((w * m).sum() / m.sum())


class Model:
    """Gas + parcels + solids model + effects for one Scene (Taichi must be initialised)."""

    def __init__(self, scene: Scene):
        self.scene = scene
        effect_classes = effects_mod.check_effects(scene.physics.effects)   # refuse before allocating
        from .solids import MODELS as solids_models
        if scene.physics.solids_model not in solids_models:
            raise SceneError(f"physics.solids_model: {scene.physics.solids_model!r} is not available in this "
                             f"version ({', '.join(solids_models)} are)")
        from . import drag
        if scene.physics.drag.model not in drag.MODELS:
            raise SceneError(f"physics.drag.model: {scene.physics.drag.model!r} is not one of {', '.join(drag.MODELS)}")
        self.geometry = build_geometry(scene)
        num = scene.numerics
        # the initial bed and the parcel store's size first: a refused scene allocates nothing
        # (a field left allocated shifts every later field's id, and Taichi's cache keys with it)
        self.rng = np.random.default_rng(num.seed)
        self._seed = seed_initial_beds(scene, self.geometry, self.rng)
        n0 = 0 if self._seed is None else len(self._seed["d"])
        self.initial_parcel_mass_kg = self._seed["mass_kg"] / n0 if n0 else 0.0
        capacity = parcel_capacity(scene, self._seed)
        self.gas = GasFields(scene, self.geometry)
        self.gas_solver = GasSolver(self.gas, num.pressure_tolerance, num.max_pressure_iterations, "mg")
        self.parcels = ParcelStore(capacity, scene.grid.shape, scene.grid.origin, scene.grid.cell_size,
                                   density_f64=any(cls.changes_parcel_mass for cls in effect_classes))
        snider = scene.physics.mppic.stress_treatment == "snider"
        self.interphase = Interphase(self.gas, self.parcels, mean_velocity_field=snider,
                                     stress_gradient=snider and scene.physics.solids_model == "mppic")
        if scene.physics.solids_model == "dem":
            from .solids.dem import DEM
            self.solids = DEM(scene, self.gas, self.parcels, self.interphase, W=dem_weight(scene, self._seed),
                              initial_parcel_mass_kg=self.initial_parcel_mass_kg)
        elif scene.physics.solids_model == "cghs":
            from .solids.cghs import CGHS
            self.solids = CGHS(scene, self.gas, self.parcels, self.interphase)
        else:
            self.solids = MPPIC(scene, self.gas, self.parcels, self.interphase)
        # solids inlets, withdrawals and the cyclone return: built only when the scene has them
        self.solids_flow = SolidsFlow(self) if (scene.solids_inlets or scene.solids_outlets) else None
        self._scheduled_inlets = [i for i in scene.gas_inlets if i.schedule]
        self.solids_in_kg = 0.0
        self.cyclone_kg = 0.0
        self.solids_to_gas_kg = 0.0
        self.last_flow = None
        self.fields = {name: True for name in effects_mod.BASE_FIELDS}
        self.gas_thermo = None          # solver.gas.thermo.GasThermo, made by the effects that need one
        self.effects = []
        for cls in effect_classes:          # in order: an effect may use an earlier one's fields
            self.effects.append(cls(self))
        for e in self.effects:
            self.fields.update({name: True for name in e.provides})
        self.time_s = 0.0
        self.step_count = 0
        self.dt_s = num.dt_initial_s
        self.dt_limit = "dt_initial"      # what set dt_s (stable_dt)
        self.solids_out_kg = 0.0
        self.parcels_out = 0
        self.initial_solids_kg = 0.0
        self._initialized = False
        # the grid's solids fraction is deposited at the start of a step and from the
        # predicted positions; after a step it is refreshed from the parcels when read
        self._fraction_stale = False
        self._phase_timer = None
        self.flux_planes = None          # solver.monitors.FluxPlanes, made by _make_late_fields
        self.torque = None               # solver.torque_ledger.TorqueLedger, when the scene has jets
        self._scan = StepScan(self.gas, self.interphase)
        self._start_peak = None          # the peak solids fraction of the state the run started from

    @property
    def phase_timer(self):
        """A ``solver.phase_timer.PhaseTimer`` timing each phase of a step (bench), or None."""
        return self._phase_timer

    @phase_timer.setter
    def phase_timer(self, timer):
        self._phase_timer = timer
        self.gas_solver.phase_timer = timer
        self.solids.phase_timer = timer

    # ------------------------------------------------------------------ set-up
    def _reference_pressure(self):
        outs = [p for p in self.geometry.patches if p.kind == OUTLET]
        if outs:
            p = outs[0]
            g = self.scene.grid
            z = g.origin[2] + (p.faces[:, 2].mean() + (0 if p.axis == 2 else 0.5)) * g.cell_size[2]
            return p.spec.pressure_Pa, float(z)
        return self.scene.gas.pressure_Pa, float(self.scene.grid.upper[2])

    def initialize(self):
        """Seed the initial beds and set a hydrostatic gas that carries the bed's weight."""
        if self._seed is not None:
            s = self._seed
            scalars = {}
            for e in self.effects:
                if hasattr(e, "parcel_scalars"):
                    scalars.update(e.parcel_scalars(s))
            self.parcels.add(s["x"], s["v"], s["d"], s["rho"], s["w"], scalars)
            self.parcels.compact_and_sort()
            if hasattr(self.solids, "start"):
                self.solids.start()          # DEM, CGHS: the seeded lattice's overlaps relaxed
        for e in self.effects:
            if hasattr(e, "initialize"):
                e.initialize(self)
        self.interphase.deposit()
        self._make_late_fields()
        self.gas.eps_g_prev.copy_from(self.gas.eps_g)
        p_ref, z_ref = self._reference_pressure()
        weight = self._solids_weight_per_height()
        self.gas.set_pressure_column(self.gas.hydrostatic_profile(p_ref, z_ref, weight))
        if self.parcels.n:
            self.solids.prime_drag(self.parcels.n)
            self.interphase.deposit(self.dt_s)
        self.solids.compute_stress()
        self.interphase.face_data(self.solids.tau)       # diagnostics before the first step
        self.initial_solids_kg = self.parcels.mass_kg()
        if self.solids_flow is not None:
            self.solids_flow.initialize()
        self.mark_start()
        self._initialized = True

    def mark_start(self):
        """Take the present state as the one the run starts from: its densest cell is what the
        overpacking guard allows a bed started overpacked (``solver.guards``). Called by
        ``initialize``, by ``load_state`` on a model not started yet (a resumed run), and by
        whoever starts a run from a loaded state (``--init-from``); a retry's ``load_state``
        keeps the run's own start."""
        self._start_peak = self._peak_now()

    def _peak_now(self) -> float:
        """The largest gas-cell solids fraction of the parcels as they are now."""
        self.interphase.deposit_fraction()
        self._fraction_stale = False
        return self._scan()[0]

    def _make_late_fields(self):
        """The flux planes' fields and, with sub-grid jets, the jets' sources and the torque
        ledger, allocated after the first kernel ran: Taichi has then
        materialised the other fields' tree, whose layout (and so every cached kernel) stays
        that of the same scene without flux planes."""
        if self.scene.flux_planes and self.flux_planes is None:
            self.flux_planes = FluxPlanes(self.scene, self.parcels)
        if self.torque is None and any(getattr(i, "jet", None) is not None for i in self.scene.gas_inlets):
            # sub-grid jets (a vortex unit's slots) and the angular momentum ledger about the
            # axis, also allocated late
            from .gas.jets import JetSources
            from .torque_ledger import TorqueLedger
            self.gas_solver.jets = JetSources(self.gas, self.geometry, self.scene,
                                              inflow_at_rest=self.gas_solver.momentum.jet_inflow_at_rest)
            self.torque = TorqueLedger(self.gas, self.parcels, self.gas_solver.jets, self.gas_solver.momentum)

    def _solids_weight_per_height(self):
        """Buoyant weight of the solids per unit height and unit area, per z layer (Pa/m)."""
        es = self.interphase.eps_s.to_numpy()
        fluid = self.geometry.fluid
        n_layer = np.maximum(fluid.sum(axis=(0, 1)), 1)
        es_layer = (es * fluid).sum(axis=(0, 1)) / n_layer
        rho_p = self.scene.materials[0].density_kg_m3 if self.scene.materials else 0.0
        return es_layer * rho_p * (-self.scene.physics.gravity[2])

    # ------------------------------------------------------------------ stepping
    def step(self, dt: float) -> StepReport:
        if not self._initialized:
            self.initialize()
        t = self.phase_timer
        if t is None:
            return self._step(dt, None)
        with t.step():
            return self._step(dt, t)

    def _step(self, dt: float, t) -> StepReport:
        ip, gas = self.interphase, self.gas
        for inlet in self._scheduled_inlets:
            # the schedule's mean over the step: the gas fed is the schedule's integral
            gas.set_inlet_mass_flow(inlet.name, schedule_mean(inlet.schedule, inlet.schedule_mode, self.time_s,
                                                              self.time_s + dt, inlet.mass_flow_kg_s))
        with phase(t, "deposit"):
            ip.deposit(dt)
        led = self.gas_solver.step(dt)
        if self.torque is not None:
            self.torque.add_step(dt, self.gas_solver.last_jet_torque)
        gas.eps_g_prev.copy_from(gas.eps_g)
        with phase(t, "stress"):
            self.solids.compute_stress()
            ip.face_data(self.solids.tau)
        self.solids.removed_mass.fill(0)
        self.solids.removed_count.fill(0)
        fp = self.flux_planes
        if fp is not None:
            fp.mark(self.parcels.n)
        with phase(t, "collisions" if self.solids.name in ("dem", "cghs") else "parcel_push"):
            self.solids.push(dt)
        self.solids.correct(dt)
        if fp is not None:
            fp.count(self.parcels.n)
        # per block of the parcels' scatters under MP-PIC (``Interphase.scatter``)
        out_kg = float(self.solids.removed_mass.to_numpy().sum())
        out_n = int(self.solids.removed_count.to_numpy().sum())
        in_kg = cyclone_kg = 0.0
        placed = False
        self.last_flow = None
        if self.solids_flow is not None:
            with phase(t, "solids_flow"):
                fl = self.last_flow = self.solids_flow.step(self.time_s, dt)
            cyclone_kg = out_kg          # what left with the gas: the cyclones' loading
            out_kg += fl.withdrawn_kg - fl.returned_kg
            out_n += fl.withdrawn_n - fl.returned_n
            in_kg = fl.injected_kg
            self.solids_in_kg += in_kg
            self.cyclone_kg += cyclone_kg
            placed = fl.injected_n > 0 or fl.returned_n > 0   # new or moved parcels
            projection = getattr(self.solids, "projection", None)
            if placed and projection is not None:
                # parcels fed or returned where the bed is packed (a feed of voidage 0.4, a
                # dipleg into a dense bed) overpack their cell until the next correction: the
                # close-pack projection places them now, as it placed the others
                with phase(t, "packing_project"):
                    projection.project_after_flow(fl)
        # the implicit correction (and a projection after the solids flow) leaves the deposit
        # at the parcels' final positions (withdrawn ones still counted: the peak errs high);
        # the explicit one has none of its own. The gas is final (the effects write no velocity)
        if getattr(self.solids, "packing", None) is None:
            self.interphase.deposit_fraction()
        peak, vmax, bad_gas = self._scan()
        if self.effects:
            with phase(t, "effects"):
                for e in self.effects:
                    if hasattr(e, "transport_step"):
                        e.transport_step(self, dt)
                for e in self.effects:
                    if hasattr(e, "after_parcels"):
                        e.after_parcels(self, dt)
                if self.gas_thermo is not None:
                    self.gas_thermo.refresh_eos()
        to_gas = sum(getattr(e, "last_solids_to_gas_kg", 0.0) for e in self.effects)
        self.solids_to_gas_kg += to_gas
        # parcels an effect removed (spent biomass char and ash below its size floor): solids out
        out_kg += sum(getattr(e, "last_removed_kg", 0.0) for e in self.effects)
        out_n += sum(getattr(e, "last_removed_n", 0) for e in self.effects)
        self.solids_out_kg += out_kg
        self.parcels_out += out_n
        self.step_count += 1
        self.time_s += dt
        if self.step_count % self.scene.numerics.sort_interval_steps == 0:
            with phase(t, "sort"):
                self.parcels.compact_and_sort()
        elif out_n:
            # parcels that left: their slots refilled from the end (the next step's sums
            # must not meet them again); fed and returned parcels wait for the periodic
            # sort, as moved ones do (a flow scene sorted every step: 4-5 % of the FCC's)
            with phase(t, "sort"):
                self.parcels.compact()
        report = StepReport(dt, led.inflow_kg, led.outflow_kg, led.accumulation_kg, led.iterations, led.converged,
                            out_kg, out_n, float(self.solids.max_speed[None]), float(self.solids.max_travel[None]),
                            vmax, bool(bad_gas == 0 and np.isfinite(self.solids.max_speed[None])
                                       and self.solids.nonfinite[None] == 0 and np.isfinite(led.accumulation_kg)),
                            in_kg, cyclone_kg, to_gas, peak, bad_gas)
        self.last_report = report
        self._fraction_stale = True
        return report

    def check_step(self, report: StepReport):
        """The guards' verdict on the step just taken (``solver.guards.check_step``): None if
        it stands, else a ``GuardTrip`` saying what and where."""
        return check_step(self, report, self._start_peak)

    def stable_dt(self, report: StepReport | None = None) -> float:
        """Next dt from gas CFL and parcel travel (< travel limit of a cell), within the limits;
        ``dt_limit`` names what set it (``solver.simulation.DT_LIMITS``: ``growth`` is the 1.2 x a step of a ramp)."""
        num = self.scene.numerics
        hmin = self.gas.travel_h          # the in-plane cells of a quasi-2-D slice
        grow = 1.2 * self.dt_s
        dt, limit = (num.dt_max_s, "dt_max") if num.dt_max_s <= grow else (grow, "growth")
        if report is not None:
            if report.max_gas_speed_m_s > 0:
                cfl = num.cfl * hmin / report.max_gas_speed_m_s
                if cfl < dt:
                    dt, limit = cfl, "gas_cfl"
            if report.max_parcel_speed_m_s > 0:
                travel = num.parcel_travel_cells * hmin / report.max_parcel_speed_m_s
                if travel < dt:
                    dt, limit = travel, "parcel_travel"
        if dt < num.dt_min_s:
            dt, limit = num.dt_min_s, "dt_min"
        self.dt_s = dt
        self.dt_limit = limit
        return self.dt_s

    # ------------------------------------------------------------------ diagnostics
    def _mean_gas_density(self) -> float:
        rho = self.gas.rho.to_numpy()
        return float(rho[self.geometry.fluid].mean())

    def _face_z(self, patch) -> float:
        g = self.scene.grid
        fz = patch.faces[:, 2].astype(float)
        return float(g.origin[2] + (fz.mean() + (0.0 if patch.axis == 2 else 0.5)) * g.cell_size[2])

    def pressure_drop_Pa(self) -> float:
        """Area-averaged pressure at the gas inlet faces minus the outlet faces, less the gas head."""
        ins = [p for p in self.geometry.patches if p.kind == INLET]
        outs = [p for p in self.geometry.patches if p.kind == OUTLET]
        if not ins or not outs:
            return self.pressure_drop_rows_Pa()
        p = self.gas.p.to_numpy()
        g = self.scene.grid
        pin, area_in, zin = 0.0, 0.0, 0.0
        gradients = {}           # per axis: the faces' pressure gradient (one kernel pass each)
        for patch in ins:
            a = patch.axis
            h = g.cell_size[a]
            # the face's pressure gradient from its half cell's momentum balance (face data)
            if a not in gradients:
                gradients[a] = self.interphase.face_pressure_gradient(a)
            dpdx = gradients[a]
            for f in patch.faces:
                c = f.copy()
                if patch.side == 1:
                    c[a] -= 1
                pin += p[tuple(c)] + patch.side * 0.5 * h * float(dpdx[tuple(f)])
                area_in += 1
            zin += self._face_z(patch) * len(patch.faces)
        pin /= area_in
        zin /= area_in
        pout = sum(pt.spec.pressure_Pa * pt.area_m2 for pt in outs) / sum(pt.area_m2 for pt in outs)
        zout = sum(self._face_z(pt) * pt.area_m2 for pt in outs) / sum(pt.area_m2 for pt in outs)
        head = self._mean_gas_density() * (-self.scene.physics.gravity[2]) * (zout - zin)
        return float(pin - pout - head)

    def pressure_drop_rows_Pa(self) -> float:
        """Mean pressure of the first row of gas cell centres minus the last, less the gas head."""
        p = self.gas.p.to_numpy()
        fluid = self.geometry.fluid
        layers = np.where(fluid.any(axis=(0, 1)))[0]
        k0, k1 = layers[0], layers[-1]
        p0 = p[:, :, k0][fluid[:, :, k0]].mean()
        p1 = p[:, :, k1][fluid[:, :, k1]].mean()
        dz = (k1 - k0) * self.scene.grid.cell_size[2]
        return float(p0 - p1 - self._mean_gas_density() * (-self.scene.physics.gravity[2]) * dz)

    def solids_fraction(self) -> np.ndarray:
        """Cell solids volume fraction of the parcels as they are now (after the last step's
        packing correction), trilinear as the step deposits it; shape of the grid.

        The step's own deposits describe the state before the push (start of the step) and
        the predicted state before the correction; diagnostics read this one."""
        if self._fraction_stale:
            self.interphase.deposit_fraction()
            self._fraction_stale = False
        return self.interphase.eps_s.to_numpy()

    def axial_solids_fraction(self):
        """(z of layer centres, layer-averaged solids fraction over gas cells)."""
        es = self.solids_fraction()
        fluid = self.geometry.fluid
        n = np.maximum(fluid.sum(axis=(0, 1)), 1)
        prof = (es * fluid).sum(axis=(0, 1)) / n
        g = self.scene.grid
        z = g.origin[2] + (np.arange(g.shape[2]) + 0.5) * g.cell_size[2]
        return z, prof

    def bed_height_m(self, profile=None) -> float:
        """Dense-bed level: where the layer solids fraction falls below half the dense-bed value.

        The dense-bed value is the mean solids fraction of the layers that hold the lowest
        half of the solids; the crossing is interpolated linearly between layers.
        """
        z, es = profile if profile is not None else self.axial_solids_fraction()
        if es.sum() <= 0:
            return 0.0
        cum = np.cumsum(es) / es.sum()
        dense = es[: max(1, int(np.searchsorted(cum, 0.5)) + 1)]
        ref = 0.5 * dense.mean()
        k_start = int(np.argmax(es >= ref))
        for k in range(k_start, len(es) - 1):
            if es[k] >= ref > es[k + 1]:
                return float(z[k] + (es[k] - ref) / (es[k] - es[k + 1]) * (z[k + 1] - z[k]))
        return float(z[-1])

    def solids_inventory_kg(self) -> float:
        return self.parcels.mass_kg()

    def max_cell_solids_fraction(self, quantile: float = 0.999) -> float:
        es = self.solids_fraction()[self.geometry.fluid]
        return float(np.quantile(es, quantile))

    # ------------------------------------------------------------------ state
    def state(self) -> dict:
        """Everything needed to continue: arrays and scalars (for checkpoints)."""
        g = self.gas
        st = {"gas/p": g.p.to_numpy(), "gas/rho": g.rho.to_numpy(), "gas/eps_g_prev": g.eps_g_prev.to_numpy()}
        for a in range(3):
            st[f"gas/u{a}"] = g.u[a].to_numpy()
        for k, v in self.parcels.to_numpy().items():
            st[f"parcels/{k}"] = v
        for k, v in self.parcels.partition.state().items():
            st[f"partition/{k}"] = v
        st["clock/time_s"] = np.float64(self.time_s)
        st["clock/step"] = np.int64(self.step_count)
        st["clock/dt_s"] = np.float64(self.dt_s)
        st["ledger/solids_out_kg"] = np.float64(self.solids_out_kg)
        st["ledger/parcels_out"] = np.int64(self.parcels_out)
        st["ledger/initial_solids_kg"] = np.float64(self.initial_solids_kg)
        st["ledger/solids_in_kg"] = np.float64(self.solids_in_kg)
        st["ledger/cyclone_kg"] = np.float64(self.cyclone_kg)
        st["ledger/solids_to_gas_kg"] = np.float64(self.solids_to_gas_kg)
        if self.solids_flow is not None:
            st.update({f"solids_flow/{k}": v for k, v in self.solids_flow.state().items()})
        for e in self.effects:
            if hasattr(e, "state"):
                st.update({f"effects/{e.name}/{k}": v for k, v in e.state().items()})
        if self.flux_planes is not None:
            st.update({f"monitors/flux_{k}": v for k, v in self.flux_planes.state().items()})
        if self.torque is not None:
            st.update({f"monitors/torque_{k}": v for k, v in self.torque.state().items()})
        return st

    def load_state(self, st: dict):
        g = self.gas
        g.p.from_numpy(st["gas/p"])
        g.rho.from_numpy(st["gas/rho"])
        g.eps_g_prev.from_numpy(st["gas/eps_g_prev"])
        for a in range(3):
            g.u[a].from_numpy(st[f"gas/u{a}"])
        keys = ("x", "v", "d", "rho", "w", "drag_rate", "acc", *(f"scalar_{k}" for k in self.parcels.scalars))
        self.parcels.from_numpy({k: st[f"parcels/{k}"] for k in keys if f"parcels/{k}" in st})
        # the scatters' cut of the last sort, so that a resumed run sums as the first did
        self.parcels.partition.load_state({k.split("/", 1)[1]: v for k, v in st.items() if k.startswith("partition/")})
        if hasattr(self.solids, "after_load"):
            self.solids.after_load()          # DEM: radii and ids of the loaded particles
        self.time_s = float(st["clock/time_s"])
        self.step_count = int(st["clock/step"])
        self.dt_s = float(st["clock/dt_s"])
        self.solids_out_kg = float(st["ledger/solids_out_kg"])
        self.parcels_out = int(st["ledger/parcels_out"])
        self.initial_solids_kg = float(st["ledger/initial_solids_kg"])
        self.solids_in_kg = float(st.get("ledger/solids_in_kg", 0.0))
        self.cyclone_kg = float(st.get("ledger/cyclone_kg", 0.0))
        self.solids_to_gas_kg = float(st.get("ledger/solids_to_gas_kg", 0.0))
        if self.solids_flow is not None:
            self.solids_flow.initialize()
            self.solids_flow.load_state({k.split("/", 1)[1]: v for k, v in st.items() if k.startswith("solids_flow/")})
        self._make_late_fields()
        if self._start_peak is None:
            self.mark_start()
        else:
            self._fraction_stale = True
        if self.flux_planes is not None:
            self.flux_planes.load_state({k[len("monitors/flux_"):]: v for k, v in st.items()
                                         if k.startswith("monitors/flux_")})
        if self.torque is not None:
            self.torque.load_state({k[len("monitors/torque_"):]: v for k, v in st.items()
                                    if k.startswith("monitors/torque_")})
        for e in self.effects:
            if hasattr(e, "initialize"):
                e.initialize(self)        # inlet values and set-up fields; the state overrides the rest
            if hasattr(e, "load_state"):
                e.load_state({k.split("/", 2)[2]: v for k, v in st.items() if k.startswith(f"effects/{e.name}/")})
        self._initialized = True

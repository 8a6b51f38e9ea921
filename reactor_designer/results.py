"""``results.h5``: the writer callbacks of a run and the reader the design layer uses.

Layout (documented in README, "Results layout"); every dataset is created when the file is
created, then only resized, so the file is opened in SWMR mode and can be read while the
run goes on (``h5py.File(path, "r", libver="latest", swmr=True)``; :func:`open_results`):

* ``/run/meta_json``: JSON text: plant, solids model, drag model, effects, end time,
  averaging window start, material density, sample and output intervals.
* ``/grid/{origin, cell_size, shape, fluid, z_m}``: the grid, gas-cell mask, layer centres.
* ``/series/<column>`` (N,): one row per sample (every ``sample_interval_s``, exactly);
  columns in :data:`SERIES`; ledger columns (``gas_in_kg``, ..., ``solids_out_kg`` (net:
  carried out with the gas and not returned, plus withdrawn), ``solids_in_kg`` (fed by the
  solids inlets), ``cyclone_loading_kg`` (carried out with the gas, returned or not)) are
  sums over the steps since the previous row; ``solids_wall_force_N`` and ``solids_stress_force_N`` are the mean
  vertical force (upward positive) of the walls (bounces, and the packing stops' reactions
  handed on to them) and of the solid stress (the packing correction) on the solids since
  the previous row; with ``heat_transfer``, ``energy_in_total_J``/``energy_out_total_J``
  (cumulative since the start: gas enthalpy through inlets and outlets, wall heat, parcels
  that left), ``energy_content_J`` (gas + parcels) and the mass-weighted mean
  ``gas_temperature_K``/``solids_temperature_K``; with ``species``, per element C, H, O, N
  ``element_X_in_total_kg``/``element_X_out_total_kg`` (cumulative) and
  ``element_X_content_kg`` (NaN without the effect; gas and parcels together, the parcels'
  coke with ``coke_combustion``); ``solids_to_gas_kg`` (mass reactions moved from the
  parcels to the gas since the previous row); with ``coke_combustion`` the cumulative mass
  and carbon of the solids that left (``regenerated_solids_total_kg``,
  ``regenerated_carbon_total_kg``) and the carbon on the bed (``bed_carbon_kg``); with the
  biomass effects the biomass fed and its carbon (``biomass_fed_total_kg``,
  ``biomass_carbon_fed_total_kg``, cumulative), the char on the bed (``bed_char_kg``) and the
  spent particles removed below the size floor (``spent_particles_total``,
  ``spent_solids_total_kg``, ``spent_carbon_total_kg``); the energy columns then carry the
  particles' formation enthalpy (moisture as liquid water, volatiles) beside the sensible.
* ``/series/axial_solids_fraction`` (N, nz); with ``heat_transfer`` also
  ``/series/axial_gas_temperature_K`` (gas-mass weighted per layer) and
  ``/series/axial_solids_temperature_K`` (solids-mass weighted, NaN in a layer without
  parcels); with ``species``, ``/series/species_out_total_kg`` (N, n_species), the mass of
  each species through the outlets since the start (species names and molar masses in the
  meta).
* with flux planes (``monitors.flux_planes``), ``/series/flux_plane_up_total_kg`` and
  ``/series/flux_plane_down_total_kg`` (N, n_planes): the solids mass through each plane
  towards +axis and -axis since the start (names, axes and positions in the meta);
* with sub-grid jets (a vortex unit), ``/series/torque_total_Nms`` (N, n_terms): the
  torques on the gas about the vessel axis integrated since the start
  (``solver.torque_ledger``; the terms' names in the meta's ``torque_terms``), and
  ``/series/angular_momentum_kg_m2_s`` (N, 2): that of the gas and of the solids at each row
  (the chamber's radius and slot azimuths in the meta's ``vortex``);
* ``/monitors/<probe>/time_s`` and ``/monitors/<probe>/<quantity>``: the probes' rows
  (``reactor_designer.probes``);
* ``/fields/mean/{eps_s, u_g, u_s, granular_temperature}``: time averages over the samples
  inside the averaging window (solids fraction; gas velocity at cell centres, (nx, ny, nz,
  3); solids velocity, solids-volume weighted, NaN where no solids passed; the granular
  temperature (m^2/s^2), a third of the solids-volume-weighted variance of the parcels'
  velocities about their cell's mean at each sample (:func:`cell_granular_temperature`),
  averaged with the cell's solids volume as weight); ``/fields/mean/n_samples``,
  ``/fields/mean/window_s`` ([t_first, t_last] of the samples averaged).
* ``/parcels/{time_s, n_total, stride, offset}`` (S,), (S+1,) for offset, and
  ``/parcels/{x, v, d}`` (M, 3)/(M,) (and ``T``, K, with ``heat_transfer``): snapshots of every ``stride``-th parcel, snapshot s
  being rows ``offset[s]:offset[s+1]``.
"""
from __future__ import annotations

import json
import math
import os

import h5py
import numpy as np

from solver.simulation import DT_LIMITS

from .results_columns import (EFFECT_SERIES, SERIES, axial_temperatures, cell_centre_velocity,  # noqa: F401
                              cell_granular_temperature, effect_columns, effect_named, vortex_meta)

__all__ = ["SERIES", "ResultsWriter", "cell_granular_temperature", "open_results", "read_series", "read_meta",
           "RESULTS_NAME"]

RESULTS_NAME = "results.h5"

_LEDGER = ("gas_in_kg", "gas_out_kg", "gas_accumulation_kg", "solids_out_kg", "solids_in_kg", "cyclone_loading_kg",
           "solids_to_gas_kg", "pressure_iterations",
           "pressure_iterations_max", "pressure_unconverged_steps", "steps", "parcel_steps",
           "solids_wall_impulse_Ns", "solids_stress_impulse_Ns", "peak_solids_fraction",
           *(f"dt_by_{k}_s" for k in DT_LIMITS))
# series and ledger counters a file or checkpoint of an earlier version may lack (NaN rows,
# counters from zero)
_SERIES_ADDED = ("solids_wall_force_N", "solids_stress_force_N", "solids_in_kg", "cyclone_loading_kg",
                 "solids_to_gas_kg", "solids_fraction_p999", "peak_solids_fraction",
                 *(f"dt_by_{k}_s" for k in DT_LIMITS)) + EFFECT_SERIES
_LEDGER_ADDED = ("solids_wall_impulse_Ns", "solids_stress_impulse_Ns", "solids_in_kg", "cyclone_loading_kg",
                 "solids_to_gas_kg", "peak_solids_fraction", *(f"dt_by_{k}_s" for k in DT_LIMITS))
_CHUNK = 1024


def open_results(path, mode: str = "r"):
    """Open results.h5 for reading; works while a run writes it and after a crash."""
    return h5py.File(path, mode, libver="latest", swmr=True)


def read_meta(f) -> dict:
    return json.loads(f["run/meta_json"][()].decode() if isinstance(f["run/meta_json"][()], bytes)
                      else f["run/meta_json"][()])


def read_series(f) -> dict:
    out = {}
    for name in f["series"]:
        ds = f["series"][name]
        ds.refresh()
        out[name] = ds[...]
    n = min(len(v) for v in out.values()) if out else 0
    return {k: v[:n] for k, v in out.items()}


class ResultsWriter:
    """Callbacks writing ``results.h5`` for one run (see module docstring).

    ``state``/``resume``: the counters and accumulators kept in checkpoints; a resumed
    writer copies the rows up to the checkpoint from the old file into a fresh one.
    """

    def __init__(self, path, model, meta: dict, sample_interval_s: float, window_start_s: float,
                 max_snapshot_parcels: int = 20000, resume_state: dict | None = None, probes=None):
        self.path = os.fspath(path)
        self.model = model
        self.meta = dict(meta)
        self.sample_interval_s = float(sample_interval_s)
        # the window starts on a sample time: rows with time > window_start_s are averaged
        k = math.ceil(window_start_s / self.sample_interval_s - 1e-9)
        self.window_start_s = k * self.sample_interval_s
        self.meta["window_start_s"] = self.window_start_s
        self.max_snapshot_parcels = int(max_snapshot_parcels)
        g = model.scene.grid
        self.shape = tuple(int(n) for n in g.shape)
        self.fluid = model.geometry.fluid.astype(bool)
        self._buffer = []
        self.heat = effect_named(model, "heat_transfer")
        self.species = effect_named(model, "species")
        # 2-D series: name -> width of a row
        self.profiles = {"axial_solids_fraction": self.shape[2]}
        if self.heat is not None:
            self.profiles.update(axial_gas_temperature_K=self.shape[2], axial_solids_temperature_K=self.shape[2])
        if self.species is not None:
            self.profiles["species_out_total_kg"] = len(self.species.names)
            self.meta["species"] = list(self.species.names)
            self.meta["species_molar_mass_kg_mol"] = [float(v) for v in self.species.thermo.M]
        self.flux = model.flux_planes
        if self.flux is not None:
            n_planes = len(self.flux.names)
            self.profiles.update(flux_plane_up_total_kg=n_planes, flux_plane_down_total_kg=n_planes)
            self.meta["flux_planes"] = [{"name": p.name, "axis": "xyz"[p.axis], "position_m": p.position_m,
                                         "lower_m": p.lower, "upper_m": p.upper} for p in self.flux.planes]
        self.torque = model.torque      # solver.torque_ledger.TorqueLedger (a vortex unit) or None
        if self.torque is not None:
            from solver.torque_ledger import TERMS
            self.profiles.update(torque_total_Nms=len(TERMS), angular_momentum_kg_m2_s=2)
            self.meta["torque_terms"] = list(TERMS)
            self.meta["vortex"] = vortex_meta(model)
        self.probes = probes            # reactor_designer.probes.ProbeSet or None
        if probes is not None:
            self.meta["probes"] = probes.meta()
        self._profile_buffer = {k: [] for k in self.profiles}
        self.counters = {k: 0.0 for k in _LEDGER}
        self.at_last_row = dict(self.counters)
        self.rows = 0
        self.snaps = 0
        self.parcel_rows = 0
        self.wall_offset_s = 0.0
        self.n_avg = 0
        self.sum_eps_s = np.zeros(self.shape)
        self.sum_u_g = np.zeros(self.shape + (3,))
        self.sum_s_vol = np.zeros(self.shape)
        self.sum_s_vol_v = np.zeros(self.shape + (3,))
        self.sum_s_vol_theta = np.zeros(self.shape)
        self.avg_first = math.nan
        self.avg_last = math.nan
        if resume_state is None:
            self._create()
        else:
            self._load_state(resume_state)
            self._recreate_from_old()

    # ------------------------------------------------------------------ file
    def _create_layout(self, f):
        g = self.model.scene.grid
        nz = self.shape[2]
        f.create_dataset("run/meta_json", data=json.dumps(self.meta, sort_keys=True))
        f.create_dataset("grid/origin", data=np.array(g.origin))
        f.create_dataset("grid/cell_size", data=np.array(g.cell_size))
        f.create_dataset("grid/shape", data=np.array(self.shape))
        f.create_dataset("grid/fluid", data=self.fluid)
        f.create_dataset("grid/z_m", data=g.origin[2] + (np.arange(nz) + 0.5) * g.cell_size[2])
        for name in SERIES:
            f.create_dataset(f"series/{name}", shape=(0,), maxshape=(None,), chunks=(_CHUNK,), dtype="f8")
        for name, width in self.profiles.items():
            f.create_dataset(f"series/{name}", shape=(0, width), maxshape=(None, width),
                             chunks=(max(1, 8192 // width), width), dtype="f8")
        f.create_dataset("fields/mean/eps_s", shape=self.shape, dtype="f8", fillvalue=np.nan)
        f.create_dataset("fields/mean/u_g", shape=self.shape + (3,), dtype="f8", fillvalue=np.nan)
        f.create_dataset("fields/mean/u_s", shape=self.shape + (3,), dtype="f8", fillvalue=np.nan)
        f.create_dataset("fields/mean/granular_temperature", shape=self.shape, dtype="f8", fillvalue=np.nan)
        f.create_dataset("fields/mean/n_samples", data=np.int64(0))
        f.create_dataset("fields/mean/window_s", data=np.array([np.nan, np.nan]))
        for name in ("time_s", "n_total", "stride"):
            f.create_dataset(f"parcels/{name}", shape=(0,), maxshape=(None,), chunks=(256,), dtype="f8")
        f.create_dataset("parcels/offset", shape=(1,), maxshape=(None,), chunks=(256,), dtype="i8", data=[0])
        f.create_dataset("parcels/x", shape=(0, 3), maxshape=(None, 3), chunks=(16384, 3), dtype="f4")
        f.create_dataset("parcels/v", shape=(0, 3), maxshape=(None, 3), chunks=(16384, 3), dtype="f4")
        f.create_dataset("parcels/d", shape=(0,), maxshape=(None,), chunks=(16384,), dtype="f4")
        if self.heat is not None:
            f.create_dataset("parcels/T", shape=(0,), maxshape=(None,), chunks=(16384,), dtype="f4")
        if self.probes is not None:
            self.probes.create_layout(f)

    def _snapshot_fields(self):
        return ("x", "v", "d") + (("T",) if self.heat is not None else ())

    def _create(self):
        tmp = self.path + ".tmp"
        f = h5py.File(tmp, "w", libver="latest")
        self._create_layout(f)
        f.close()
        os.replace(tmp, self.path)
        self._open_swmr()

    def _open_swmr(self):
        self.f = h5py.File(self.path, "r+", libver="latest")
        self.f.swmr_mode = True

    def _recreate_from_old(self):
        """Copy the rows up to the checkpoint from the (possibly crashed) file into a fresh one."""
        tmp = self.path + ".tmp"
        f = h5py.File(tmp, "w", libver="latest")
        self._create_layout(f)
        if os.path.exists(self.path):
            with open_results(self.path) as old:
                for name in list(SERIES) + list(self.profiles):
                    if (name in _SERIES_ADDED or name in self.profiles) and f"series/{name}" not in old:
                        # a file of an earlier version
                        data = np.full((self.rows,) + f[f"series/{name}"].shape[1:], np.nan)
                    else:
                        data = old[f"series/{name}"][: self.rows]
                    if len(data) < self.rows:
                        raise RuntimeError(f"{self.path}: series/{name} holds {len(data)} rows, the checkpoint {self.rows}")
                    dst = f[f"series/{name}"]
                    dst.resize((self.rows,) + dst.shape[1:])
                    dst[...] = data
                for name in ("time_s", "n_total", "stride"):
                    dst = f[f"parcels/{name}"]
                    dst.resize((self.snaps,))
                    dst[...] = old[f"parcels/{name}"][: self.snaps]
                f["parcels/offset"].resize((self.snaps + 1,))
                f["parcels/offset"][...] = old["parcels/offset"][: self.snaps + 1]
                for name in self._snapshot_fields():
                    dst = f[f"parcels/{name}"]
                    dst.resize((self.parcel_rows,) + dst.shape[1:])
                    dst[...] = (old[f"parcels/{name}"][: self.parcel_rows] if f"parcels/{name}" in old
                                else np.full((self.parcel_rows,) + dst.shape[1:], np.nan))
                if self.probes is not None:
                    self.probes.copy_rows(old, f)
        elif self.rows:
            raise RuntimeError(f"{self.path}: missing; cannot resume the time series")
        f.close()
        os.replace(tmp, self.path)
        self._open_swmr()
        self._write_means()

    def rewind(self, st: dict):
        """Back to a checkpoint of this run (a guard's retry, ``reactor_designer.recovery``):
        the counters and sums of then, the rows written since dropped."""
        self.close()
        self._buffer = []
        self._profile_buffer = {k: [] for k in self.profiles}
        if self.probes is not None:
            self.probes.drop_buffer()
        self._load_state(st)
        self._recreate_from_old()

    def close(self):
        if getattr(self, "f", None) is not None:
            self.f.flush()
            self.f.close()
            self.f = None

    def _last_time(self) -> float:
        if self._buffer:
            return self._buffer[-1][0]
        if self.rows:
            return float(self.f["series/time_s"][self.rows - 1])
        return math.nan

    # ------------------------------------------------------------------ callbacks
    def on_step(self, sim):
        """Every step: ledger counters from the step report."""
        r = sim.last_report
        c = self.counters
        c["gas_in_kg"] += r.gas_inflow_kg
        c["gas_out_kg"] += r.gas_outflow_kg
        c["gas_accumulation_kg"] += r.gas_accumulation_kg
        c["solids_out_kg"] += r.solids_out_kg
        c["solids_in_kg"] += r.solids_in_kg
        c["cyclone_loading_kg"] += r.cyclone_kg
        c["solids_to_gas_kg"] += r.solids_to_gas_kg
        c["pressure_iterations"] += r.pressure_iterations
        c["pressure_iterations_max"] = max(c["pressure_iterations_max"], r.pressure_iterations)
        if math.isfinite(r.peak_solids_fraction):
            c["peak_solids_fraction"] = max(c["peak_solids_fraction"], r.peak_solids_fraction)
        c["pressure_unconverged_steps"] += 0 if r.pressure_converged else 1
        c["steps"] += 1
        c["parcel_steps"] += self.model.parcels.n
        if r.dt_limit in DT_LIMITS:
            c[f"dt_by_{r.dt_limit}_s"] += r.dt_s

    def _collect_impulses(self):
        """Vertical momentum the walls and the solid stress gave the solids since the last
        collection (N s, upward positive), into the ledger counters."""
        take = getattr(self.model.solids, "take_impulses", None)
        if take is None:
            return
        wall, stress = take()
        up = -1.0 if self.model.scene.physics.gravity[2] > 0 else 1.0
        self.counters["solids_wall_impulse_Ns"] += up * float(wall[2])
        self.counters["solids_stress_impulse_Ns"] += up * float(stress[2])

    def sample(self, sim):
        """Every sample time: one row of the time series, and the time-average sums."""
        m = self.model
        if sim.resumed_start:
            return  # a resumed run's start: that row is already in the file
        c, last = self.counters, self.at_last_row
        r = sim.last_report
        t_last = self._last_time()
        self._collect_impulses()
        z, prof = m.axial_solids_fraction()
        steps = c["steps"] - last["steps"]
        span = m.time_s - t_last if math.isfinite(t_last) else 0.0
        row = {
            "time_s": m.time_s, "step": m.step_count, "dt_s": r.dt_s if r else m.dt_s,
            "wall_time_s": self.wall_offset_s + sim.elapsed_wall_s, "parcel_steps": c["parcel_steps"],
            "pressure_drop_Pa": m.pressure_drop_Pa(), "pressure_drop_rows_Pa": m.pressure_drop_rows_Pa(),
            "bed_height_m": m.bed_height_m((z, prof)), "solids_inventory_kg": m.solids_inventory_kg(),
            "n_parcels": m.parcels.n, "gas_mass_kg": float(m.gas.gas_mass()),
            "pressure_iterations_mean": (c["pressure_iterations"] - last["pressure_iterations"]) / steps if steps else 0.0,
            "pressure_iterations_max": c["pressure_iterations_max"],
            "pressure_unconverged_steps": c["pressure_unconverged_steps"] - last["pressure_unconverged_steps"],
            "steps": steps,
            "max_gas_speed_m_s": r.max_gas_speed_m_s if r else 0.0,
            "max_parcel_speed_m_s": r.max_parcel_speed_m_s if r else 0.0,
            # the 99.9th percentile of the gas cells' solids fraction now, and the largest
            # cell fraction after any step since the last row (the guards' peak)
            "solids_fraction_p999": m.max_cell_solids_fraction(0.999),
            "peak_solids_fraction": c["peak_solids_fraction"] if steps else m.max_cell_solids_fraction(1.0),
        }
        for k in ("gas_in_kg", "gas_out_kg", "gas_accumulation_kg", "solids_out_kg", "solids_in_kg", "cyclone_loading_kg",
                  "solids_to_gas_kg", *(f"dt_by_{k}_s" for k in DT_LIMITS)):
            row[k] = c[k] - last[k]
        row.update(effect_columns(m))
        for k, key in (("solids_wall_force_N", "solids_wall_impulse_Ns"), ("solids_stress_force_N", "solids_stress_impulse_Ns")):
            row[k] = (c[key] - last[key]) / span if span > 0 else 0.0
        c["pressure_iterations_max"] = 0.0
        c["peak_solids_fraction"] = 0.0
        self.at_last_row = dict(c)
        self._buffer.append([float(row[k]) for k in SERIES])
        self._profile_buffer["axial_solids_fraction"].append(np.asarray(prof, dtype=float))
        if self.heat is not None:
            t_gas, t_sol = axial_temperatures(m, self.heat)
            self._profile_buffer["axial_gas_temperature_K"].append(t_gas)
            self._profile_buffer["axial_solids_temperature_K"].append(t_sol)
        if self.species is not None:
            self._profile_buffer["species_out_total_kg"].append(np.array(self.species.mass_out_kg, dtype=float))
        if self.flux is not None:
            up, down = self.flux.totals_kg()
            self._profile_buffer["flux_plane_up_total_kg"].append(up)
            self._profile_buffer["flux_plane_down_total_kg"].append(down)
        if self.torque is not None:
            from solver.torque_ledger import TERMS
            self._profile_buffer["torque_total_Nms"].append(np.array([self.torque.totals[k] for k in TERMS]))
            L = self.torque.content()
            self._profile_buffer["angular_momentum_kg_m2_s"].append(np.array([L["gas"], L["solids"]]))
        if m.time_s > self.window_start_s + 1e-9 * max(1.0, self.window_start_s):
            ip = m.interphase
            self.sum_eps_s += m.solids_fraction()
            self.sum_u_g += cell_centre_velocity(m.gas)
            s_vol, s_vol_v = ip.s_vol.to_numpy(), ip.s_vol_v.to_numpy()
            self.sum_s_vol += s_vol
            self.sum_s_vol_v += s_vol_v
            self.sum_s_vol_theta += s_vol * cell_granular_temperature(s_vol, s_vol_v, ip.s_vol_v2.to_numpy())
            if self.n_avg == 0:
                self.avg_first = m.time_s
            self.avg_last = m.time_s
            self.n_avg += 1

    def flush(self, sim=None):
        """Append the buffered rows and refresh the mean fields; flush the file."""
        f = self.f
        if self._buffer:
            block = np.array(self._buffer)
            n0, n1 = self.rows, self.rows + len(block)
            for j, name in enumerate(SERIES):
                ds = f[f"series/{name}"]
                ds.resize((n1,))
                ds[n0:n1] = block[:, j]
            for name, rows in self._profile_buffer.items():
                ds = f[f"series/{name}"]
                ds.resize((n1, ds.shape[1]))
                ds[n0:n1] = np.array(rows)
            self.rows = n1
            self._buffer = []
            self._profile_buffer = {k: [] for k in self.profiles}
        if self.probes is not None:
            self.probes.flush(f)
        self._write_means()
        f.flush()

    def _write_means(self):
        f = self.f
        if self.n_avg:
            f["fields/mean/eps_s"][...] = self.sum_eps_s / self.n_avg
            f["fields/mean/u_g"][...] = self.sum_u_g / self.n_avg
            with np.errstate(invalid="ignore", divide="ignore"):
                us = np.where(self.sum_s_vol[..., None] > 0, self.sum_s_vol_v / self.sum_s_vol[..., None], np.nan)
                theta = np.where(self.sum_s_vol > 0, self.sum_s_vol_theta / self.sum_s_vol, np.nan)
            f["fields/mean/u_s"][...] = us
            f["fields/mean/granular_temperature"][...] = theta
            f["fields/mean/n_samples"][()] = self.n_avg
            f["fields/mean/window_s"][...] = [self.avg_first, self.avg_last]

    def snapshot(self, sim):
        """A parcel snapshot: every ``stride``-th parcel, stride keeping it under the cap."""
        m = self.model
        n = m.parcels.n
        if sim.resumed_start:
            return
        stride = max(1, math.ceil(n / self.max_snapshot_parcels)) if n else 1
        idx = np.arange(0, n, stride)
        pc = m.parcels
        f = self.f
        m_rows = len(idx)
        r0, r1 = self.parcel_rows, self.parcel_rows + m_rows
        fields = [("x", pc.x.to_numpy()), ("v", pc.v.to_numpy()), ("d", pc.d.to_numpy())]
        if self.heat is not None:
            fields.append(("T", self.heat.parcel_temperature()))
        for name, arr in fields:
            data = arr[:n][idx].astype(np.float32)
            ds = f[f"parcels/{name}"]
            ds.resize((r1,) + ds.shape[1:])
            ds[r0:r1] = data
        s = self.snaps
        for name, val in (("time_s", m.time_s), ("n_total", n), ("stride", stride)):
            ds = f[f"parcels/{name}"]
            ds.resize((s + 1,))
            ds[s] = val
        ds = f["parcels/offset"]
        ds.resize((s + 2,))
        ds[s + 1] = r1
        self.snaps, self.parcel_rows = s + 1, r1
        f.flush()

    # ------------------------------------------------------------------ checkpoint state
    def state(self, sim=None) -> dict:
        self._collect_impulses()
        st = {f"writer/counters/{k}": np.float64(v) for k, v in self.counters.items()}
        st.update({f"writer/at_last_row/{k}": np.float64(v) for k, v in self.at_last_row.items()})
        wall = self.wall_offset_s + (sim.elapsed_wall_s if sim is not None else 0.0)
        st.update({"writer/rows": np.int64(self.rows), "writer/snaps": np.int64(self.snaps),
                   "writer/parcel_rows": np.int64(self.parcel_rows), "writer/n_avg": np.int64(self.n_avg),
                   "writer/avg_first": np.float64(self.avg_first), "writer/avg_last": np.float64(self.avg_last),
                   "writer/wall_time_s": np.float64(wall),
                   "writer/sum_eps_s": self.sum_eps_s, "writer/sum_u_g": self.sum_u_g,
                   "writer/sum_s_vol": self.sum_s_vol, "writer/sum_s_vol_v": self.sum_s_vol_v,
                   "writer/sum_s_vol_theta": self.sum_s_vol_theta})
        if self.probes is not None:
            st.update(self.probes.state())
        return st

    def _load_state(self, st: dict):
        def counters(group):
            # a counter added since the checkpoint was written starts from zero
            return {k: float(st.get(f"writer/{group}/{k}", 0.0) if k in _LEDGER_ADDED else st[f"writer/{group}/{k}"])
                    for k in _LEDGER}
        self.counters = counters("counters")
        self.at_last_row = counters("at_last_row")
        self.rows = int(st["writer/rows"])
        self.snaps = int(st["writer/snaps"])
        self.parcel_rows = int(st["writer/parcel_rows"])
        self.n_avg = int(st["writer/n_avg"])
        self.avg_first = float(st["writer/avg_first"])
        self.avg_last = float(st["writer/avg_last"])
        self.wall_offset_s = float(st["writer/wall_time_s"])
        for k in ("sum_eps_s", "sum_u_g", "sum_s_vol", "sum_s_vol_v"):
            setattr(self, k, np.array(st[f"writer/{k}"], dtype=float))
        # a checkpoint of an earlier version: the granular temperature's mean starts with it
        self.sum_s_vol_theta = (np.array(st["writer/sum_s_vol_theta"], dtype=float) if "writer/sum_s_vol_theta" in st
                                else np.zeros(self.shape))
        if self.probes is not None:
            self.probes.load_state(st)

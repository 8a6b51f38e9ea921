"""`reactor-designer run` / `report` end to end on a tiny override of the demo plant.

Runs go through the real CLI in subprocesses on one thread (bit-reproducible), so the
resume test can kill one with SIGKILL at a moment of its choosing.
"""
import json
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pandas as pd
import pytest

from reactor_designer.results import open_results, read_series
from tiny import TINY, tiny_sets

COST_KEYS = {"provenance", "wall_time_s", "ns_per_parcel_step"}


def cli(*args, check=None, timeout=1800):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.run([sys.executable, "-m", "reactor_designer", *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, env=env)
    if check is not None:
        assert p.returncode == check, p.stderr[-3000:]
    return p


def run_tiny(out, *extra, check=0, pictures=False):
    """The tiny demo through the CLI; pictures (5 s) only where a test looks at them."""
    return cli("run", "demo", "--out", out, *tiny_sets(), "--threads", "1", "--quiet",
               *(() if pictures else ("--no-pictures",)), *extra, check=check)


def load(d):
    return json.loads((pathlib.Path(d) / "summary.json").read_text())


def finite_numbers(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from finite_numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from finite_numbers(v)
    elif isinstance(obj, float):
        yield obj


def without_cost(s):
    return {k: v for k, v in s.items() if k not in COST_KEYS}


@pytest.fixture(scope="module")
def base_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "base"
    run_tiny(out, pictures=True)
    return out


def test_run_writes_summary_results_and_report(base_run):
    for name in ("summary.json", "results.h5", "report.xlsx", "checkpoints/checkpoint.h5"):
        assert (base_run / name).is_file(), name
    s = load(base_run)
    for key in ("plant", "provenance", "simulated_time_s", "averaging_window_s", "wall_time_s", "steps",
                "n_parcels", "ns_per_parcel_step", "pressure_drop_Pa", "pressure_drop_rows_Pa",
                "pressure_drop_std_Pa", "bed_height_m", "solids_inventory_kg", "axial_profile", "mass_balance",
                "uncertainty", "effects", "solids_model", "drag_model"):
        assert key in s, key
    assert "failure" not in s
    assert s["plant"] == "demo" and s["solids_model"] == "mppic" and s["effects"] == []
    assert s["provenance"]["seed"] == 0 and s["provenance"]["overrides"]["numerics.cell_size"] == "2 cm"
    assert all(math.isfinite(x) for x in finite_numbers(without_cost(s)))
    assert abs(s["mass_balance"]["gas"]["relative_error"]) < 1e-6
    xl = pd.read_excel(base_run / "report.xlsx", sheet_name=None)
    assert list(xl) == ["Summary", "Axial profile", "Radial profiles", "Gas composition", "Balances", "Monitors",
                        "Time series"]
    assert len(xl["Axial profile"]) == len(s["axial_profile"])


def test_report_xlsx_has_numeric_cells_and_a_unit_on_every_column(base_run):
    """report.xlsx opens with openpyxl; every header names its unit ("name [unit]"); the
    headline numbers are numeric cells equal to the summary's, with their batch-means
    half-width beside them; the Time series sheet holds the series as numbers."""
    import openpyxl
    s = load(base_run)
    wb = openpyxl.load_workbook(base_run / "report.xlsx")
    for ws in wb.worksheets:
        headers = [c.value for c in ws[1]]
        assert headers and all(isinstance(h, str) and h.endswith("]") and " [" in h for h in headers), (ws.title, headers)
    rows = {r[1].value: r for r in wb["Summary"].iter_rows(min_row=2) if r[0].value == "headline"}
    for q in ("pressure_drop_Pa", "bed_height_m"):
        value, hw = rows[q][2], rows[q][3]
        assert value.data_type == "n" and value.value == pytest.approx(s[q], rel=1e-12)
        assert hw.data_type == "n" and hw.value == pytest.approx(s["uncertainty"][q], rel=1e-12)
    ts = wb["Time series"]
    assert ts.max_row - 1 == len(h5py.File(base_run / "results.h5", "r")["series/time_s"])
    assert all(c.data_type == "n" for c in ts[2])


def test_images_are_written_and_non_empty_without_a_display(base_run):
    """The run (its environment has no DISPLAY) writes the plots and the off-screen pyvista
    renderings as non-empty PNG files, and VTK files of the mean fields and parcels."""
    for name in ("axial_profile", "pressure_drop", "solids_fraction_slice", "parcels"):
        data = (base_run / "plots" / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name
    import pyvista as pv
    g = pv.read(base_run / "vtk" / "mean_fields.vti")
    with h5py.File(base_run / "results.h5", "r") as f:
        assert g.n_cells == int(np.prod(f["grid/shape"][...]))
        eps = f["fields/mean/eps_s"][...]
    fluid = g.cell_data["fluid"].astype(bool)
    assert np.allclose(g.cell_data["solids_fraction"][fluid], eps.ravel(order="F")[fluid])
    assert pv.read(base_run / "vtk" / "parcels_last.vtp").n_points > 0


def test_flux_plane_balances_the_solids_mass_above_it(base_run):
    """In the closed bed, the net mass up through the plane at z = 0.05 m between two parcel
    snapshots (all parcels) equals the change of the solids mass above the plane (each
    parcel counted once per crossing: conservation, not a sample)."""
    with h5py.File(base_run / "results.h5", "r") as f:
        meta = json.loads(f["run/meta_json"][()])
        assert [p["name"] for p in meta["flux_planes"]] == ["bed_middle"]
        t = f["series/time_s"][...]
        up, down = f["series/flux_plane_up_total_kg"][:, 0], f["series/flux_plane_down_total_kg"][:, 0]
        ts, off, stride = f["parcels/time_s"][...], f["parcels/offset"][...], f["parcels/stride"][...]
        assert len(ts) >= 2 and np.all(stride == 1)
        z = [f["parcels/x"][off[k]:off[k + 1], 2] for k in range(2)]
        d = [f["parcels/d"][off[k]:off[k + 1]] for k in range(2)]
    rho = 2500.0
    above = [float(np.sum(rho * np.pi / 6 * d[k].astype(float) ** 3 * (z[k] > 0.05))) for k in range(2)]
    w = load(base_run)["solids_inventory_kg"] / float(np.sum(rho * np.pi / 6 * d[0].astype(float) ** 3))
    r0, r1 = (int(np.argmin(abs(t - ts[k]))) for k in range(2))
    net_up = (up[r1] - down[r1]) - (up[r0] - down[r0])
    assert up[r1] > 0 and down[r1] > 0
    assert net_up == pytest.approx(w * (above[1] - above[0]), abs=1e-9 * w * above[0] + 1e-12)


def test_probes_record_at_their_interval_and_match_the_mean_fields(base_run):
    """Each probe has a row every interval from t = 0; the point probe's window mean of the
    solids fraction equals the time-averaged field in its cell (the same samples)."""
    s = load(base_run)
    with h5py.File(base_run / "results.h5", "r") as f:
        t_c = f["monitors/bed_centre/time_s"][...]
        t_f = f["monitors/freeboard/time_s"][...]
        assert np.allclose(np.diff(t_c), 0.01, atol=1e-12) and np.allclose(np.diff(t_f), 0.02, atol=1e-12)
        assert f["monitors/freeboard/gas_velocity"].shape == (len(t_f), 3)
        origin, h = f["grid/origin"][...], f["grid/cell_size"][...]
        idx = tuple(int(np.floor((x - o) / hh)) for x, o, hh in zip((0.0, 0.0, 0.04), origin, h))
        eps_cell = float(f["fields/mean/eps_s"][idx])
    assert s["probes"]["bed_centre"]["solids_fraction"] == pytest.approx(eps_cell, rel=1e-12)
    assert s["probes"]["lower_bed"]["bulk_density"] > 0


def test_summary_numbers_equal_what_results_h5_holds(base_run):
    s = load(base_run)
    with h5py.File(base_run / "results.h5", "r", libver="latest", swmr=True) as f:
        t = f["series/time_s"][...]
        win = t > s["averaging_window_s"][0] + 1e-12
        assert s["simulated_time_s"] == t[-1] == pytest.approx(0.3, abs=1e-15)
        for q in ("pressure_drop_Pa", "pressure_drop_rows_Pa", "bed_height_m", "solids_inventory_kg"):
            assert s[q] == float(np.mean(f[f"series/{q}"][...][win])), q
        assert s["pressure_drop_std_Pa"] == float(np.std(f["series/pressure_drop_Pa"][...][win], ddof=1))
        assert s["n_parcels"] == int(f["series/n_parcels"][-1])
        assert s["steps"] == int(f["series/step"][-1])
        prof = f["series/axial_solids_fraction"][...][win].mean(axis=0)
        assert [p["solids_fraction"] for p in s["axial_profile"]] == [float(x) for x in prof]
        assert s["mass_balance"]["gas"]["in_kg"] == float(np.sum(f["series/gas_in_kg"][...][win]))
        forces = s["solids_vertical_forces_N"]
        assert forces["wall"] == float(np.mean(f["series/solids_wall_force_N"][...][win]))
        assert forces["stress"] == float(np.mean(f["series/solids_stress_force_N"][...][win]))
        # samples every output_interval / 5, exactly; mean fields over the window
        assert np.allclose(np.diff(t), 0.01, rtol=0, atol=1e-15)
        assert f["fields/mean/eps_s"].shape == tuple(f["grid/shape"][...])
        assert int(f["fields/mean/n_samples"][()]) == int(win.sum())
        assert np.all(np.isfinite(f["fields/mean/u_g"][...]))
        assert f["parcels/offset"][-1] == f["parcels/x"].shape[0] > 0


def test_time_step_limits_account_for_every_simulated_second(base_run):
    """Each step's dt is booked to the limit that set it (solver.simulation.DT_LIMITS): the
    columns add up to the simulated time, the summary's shares of the window to one, and its
    mean dt is the window's time over its steps."""
    from solver.simulation import DT_LIMITS
    s = load(base_run)
    with h5py.File(base_run / "results.h5", "r", libver="latest", swmr=True) as f:
        t = f["series/time_s"][...]
        booked = sum(f[f"series/dt_by_{k}_s"][...] for k in DT_LIMITS)
        steps = f["series/steps"][...]
    assert booked.sum() == pytest.approx(t[-1], rel=1e-12)
    assert np.allclose(np.cumsum(booked), t, rtol=0, atol=1e-12)
    win = np.where(t > s["averaging_window_s"][0] + 1e-12)[0]
    ts = s["time_step"]
    assert ts["mean_dt_s"] == pytest.approx((t[-1] - t[win[0] - 1]) / steps[win].sum(), rel=1e-12)
    assert sum(ts["limits"].values()) == pytest.approx(1.0, rel=1e-12)
    assert set(ts["limits"]) <= set(DT_LIMITS) and ts["limited_by"] == max(ts["limits"], key=ts["limits"].get)
    dt_max = float(_dt_max_s(s))
    assert ts["mean_dt_s"] <= dt_max * (1 + 1e-12)
    if ts["limits"].get("dt_max") == 1.0:
        assert ts["mean_dt_s"] == pytest.approx(dt_max, rel=1e-12)


def _dt_max_s(summary):
    """numerics.dt_max of the run's resolved plant, in seconds."""
    from reactor_designer.units import to_si
    return to_si(summary["provenance"]["plant_resolved"]["numerics"]["dt_max"], "time")


def test_report_recomputes_the_same_summary(base_run, tmp_path):
    d = tmp_path / "copy"
    shutil.copytree(base_run, d)
    (d / "summary.json").unlink()
    (d / "report.xlsx").unlink()
    cli("report", d, check=0)
    assert without_cost(load(d)) == without_cost(load(base_run))
    assert (d / "report.xlsx").is_file()


@pytest.mark.parametrize("args, fragment", [
    (["run", "no_such_plant", "--quiet"], "no_such_plant"),
    (["run", "demo", "--set", "materials.glass_beads.size.mono=-1 mm", "--quiet"], "materials.glass_beads"),
    (["run", "demo", "--end-time", "-1", "--quiet"], "--end-time"),
    (["run", "demo", "--end-time", "half an hour", "--quiet"], "--end-time"),
    (["run", "demo", "--end-time", "2 m", "--quiet"], "--end-time"),         # a length, not a time
    (["run", "demo", "--arch", "tpu", "--quiet"], "--arch"),
    (["run", "demo", "--resume", "--quiet"], "--resume"),
    (["run", "demo", "--init-from", "/nonexistent/run", "--quiet"], "--init-from"),
    (["run", "demo", "--replicates", "0", "--quiet"], "--replicates"),
])
def test_bad_input_exits_1_with_one_line_and_no_dir_left(tmp_path, args, fragment):
    out = tmp_path / "out"
    p = cli(*args, "--out", out)
    assert p.returncode == 1, p.stderr
    assert fragment in p.stderr
    assert "Traceback" not in p.stderr
    assert not out.exists()


def test_run_refuses_a_non_empty_out_dir(base_run):
    p = run_tiny(base_run, check=1)
    assert "--out" in p.stderr and "--resume" in p.stderr


def test_resume_after_sigkill_ends_with_the_same_summary(base_run, tmp_path):
    out = tmp_path / "killed"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "reactor_designer", "run", "demo", "--out", str(out),
                             *tiny_sets(), "--threads", "1", "--quiet", "--no-pictures"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    ck = out / "checkpoints" / "checkpoint.h5"
    deadline = time.time() + 300
    while not ck.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.7)                       # past the first checkpoint, mid-way to the next
    assert proc.poll() is None, "the run finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "summary.json").exists()
    cli("run", "demo", "--out", out, "--resume", "--threads", "1", "--quiet", "--no-pictures", check=0)
    assert without_cost(load(out)) == without_cost(load(base_run))
    with h5py.File(out / "results.h5", "r", libver="latest", swmr=True) as a, \
            h5py.File(base_run / "results.h5", "r", libver="latest", swmr=True) as b:
        assert np.array_equal(a["series/time_s"][...], b["series/time_s"][...])
        assert np.array_equal(a["series/pressure_drop_Pa"][...], b["series/pressure_drop_Pa"][...])
        assert np.array_equal(a["parcels/x"][...], b["parcels/x"][...])


def test_init_from_starts_at_time_zero_from_the_final_state(base_run, tmp_path):
    out = tmp_path / "from_base"
    cli("run", "demo", "--out", out, *tiny_sets(), "--end-time", "0.05", "--init-from", base_run,
        "--threads", "1", "--quiet", "--no-pictures", check=0)
    s = load(out)
    assert s["simulated_time_s"] == pytest.approx(0.05, abs=1e-15)
    assert s["provenance"]["init_from"] == str(base_run)
    with h5py.File(out / "results.h5", "r", libver="latest", swmr=True) as a, \
            h5py.File(base_run / "checkpoints" / "checkpoint.h5", "r") as ck:
        assert a["series/time_s"][0] == 0.0 and a["series/step"][0] == 0
        n0 = int(a["parcels/n_total"][0])
        stride = int(a["parcels/stride"][0])
        x_final = ck["parcels/x"][...]
        assert n0 == len(x_final)
        assert np.array_equal(a["parcels/x"][: a["parcels/offset"][1]], x_final[::stride].astype(np.float32))


def test_end_time_before_the_averaging_window_averages_the_last_half(tmp_path):
    """--end-time with its unit (60 ms) ends the run at 0.06 s, before the window: the last half."""
    out = tmp_path / "short"
    p = run_tiny(out, "--end-time", "60 ms")
    assert "last half" in p.stderr
    s = load(out)
    assert s["averaging_window_s"] == [pytest.approx(0.03), pytest.approx(0.06)]
    assert s["averaging_window_rule"] == "last half of the run"


def test_python_run_entry_returns_the_summary(tmp_path):
    import reactor_designer as rd
    plant = rd.load_plant("demo", TINY)
    s = rd.run(plant, tmp_path / "py", end_time_s=0.04, pictures=False)
    assert s == json.loads((tmp_path / "py" / "summary.json").read_text())
    assert s["simulated_time_s"] == pytest.approx(0.04, abs=1e-15)


@pytest.mark.slow
def test_pseudo2d_bed_pressure_drop_equals_its_weight_through_the_cli(tmp_path):
    out = tmp_path / "p2d"
    cli("run", "bubbling_bed_pseudo2d", "--out", out, "--end-time", "3", "--set", "physics.solids_model=mppic",
        "--quiet", check=0, timeout=3600)
    s = load(out)
    d, rho_p, rho_g = 1.2e-3, 1000.0, 1.2
    weight = 9240 * math.pi / 6 * d ** 3 * rho_p * 9.80665 * (1 - rho_g / rho_p) / (0.044 * 0.010)
    assert s["pressure_drop_Pa"] == pytest.approx(weight, rel=0.03)


def _plant_nan(monkeypatch, from_time_s, times=None):
    """From ``from_time_s`` on, a NaN put into the gas pressure at cell (2, 2, 5) before a step
    (each attempt, or only the first ``times``): a fault planted in the real state."""
    from solver.model import Model
    original = Model.step
    planted = []

    def step(self, dt):
        if self.time_s >= from_time_s - 1e-12 and (times is None or len(planted) < times):
            self.gas.p[2, 2, 5] = float("nan")
            planted.append(self.time_s)
        return original(self, dt)
    monkeypatch.setattr(Model, "step", step)
    return planted


NAN_RUN = dict(TINY, **{"numerics.checkpoint_interval": "0.02 s", "numerics.output_interval": "0.01 s"})


def test_planted_nan_is_retried_then_stops_cleanly_with_the_diagnostic_and_a_checkpoint_resume_continues(
        tmp_path, monkeypatch):
    """A NaN planted at every attempt from t = 0.03 s: the guard refuses the step, the run goes
    back to the checkpoint of 0.02 s and retries with half the step, three times, then stops:
    summary.json has the failure (step, time, cell, field, values), the checkpoint is the
    intact one of 0.02 s, and ``run --resume`` (the fault gone) finishes the run."""
    import reactor_designer as rd
    from reactor_designer.checkpoint import checkpoint_path, read_checkpoint
    from reactor_designer.runner import RunFailed
    out = tmp_path / "bad"
    planted = _plant_nan(monkeypatch, 0.03)
    with pytest.raises(RunFailed):
        rd.run(rd.load_plant("demo", NAN_RUN), out, end_time_s=0.06, pictures=False)
    s = load(out)
    f = s["failure"]
    assert f["kind"] == "nonfinite" and f["phase"] == "gas solve" and "non-finite" in f["what"]
    assert f["field"] == "gas pressure" and len(f["cell"]) == 3
    assert f["time_s"] >= 0.03 - 1e-12 and f["step"] > 0 and f["retries"] == 3
    assert f["values"]["non_finite_entries"]["gas/p"] > 0
    # three retries, each from the checkpoint of 0.02 s with half the step refused before
    r = s["guard_retries"]
    assert len(r) == 3 and all(e["back_to_time_s"] == pytest.approx(0.02) for e in r)
    caps = [e["dt_cap_s"] for e in r]
    assert caps[1] == pytest.approx(caps[0] / 2) and caps[2] == pytest.approx(caps[1] / 2)
    assert len(planted) == 4
    log = (out / "run.log").read_text()
    assert log.count("Retry ") == 3 and "the run stops" in log
    # the checkpoint kept is the last good one: 0.02 s, every number finite
    arrays, meta = read_checkpoint(checkpoint_path(out))
    assert f["last_good_checkpoint"] == str(checkpoint_path(out))
    assert meta["time_s"] == pytest.approx(0.02)
    assert all(np.all(np.isfinite(v)) for k, v in arrays.items() if k.startswith(("gas/", "parcels/", "clock/")))
    monkeypatch.undo()
    s2 = rd.runner.run_plant(None, out, resume=True, pictures=False, warn=lambda m: None)
    assert "failure" not in s2
    with open_results(out / "results.h5") as f:
        t = read_series(f)["time_s"]
    assert t[-1] == pytest.approx(0.06) and np.all(np.diff(t) > 0)


def test_a_transient_fault_is_retried_from_the_checkpoint_and_the_run_finishes(tmp_path, monkeypatch):
    """One NaN (the first attempt after 0.005 s only): one retry from the checkpoint a fresh
    run keeps at t = 0, then the run goes on to its end; its time series has each sample
    time once (the start's rows are not taken again)."""
    import reactor_designer as rd
    out = tmp_path / "once"
    _plant_nan(monkeypatch, 0.005, times=1)
    s = rd.run(rd.load_plant("demo", NAN_RUN), out, end_time_s=0.06, pictures=False)
    assert "failure" not in s
    assert len(s["guard_retries"]) == 1 and s["guard_retries"][0]["back_to_time_s"] == 0.0
    with open_results(out / "results.h5") as f:
        t = read_series(f)["time_s"]
    assert t[-1] == pytest.approx(0.06) and np.all(np.diff(t) > 0)
    assert len(t) == len(np.unique(np.round(t, 9)))


def test_replicates_run_each_seed_and_report_the_spread(tmp_path):
    import reactor_designer as rd
    s = rd.run("demo", tmp_path / "reps", end_time_s=0.04, overrides=dict(TINY), replicates=2, warn=lambda m: None,
               pictures=False)
    assert s["replicates"]["seeds"] == [0, 1]
    for k in range(2):
        assert (tmp_path / "reps" / f"replicate_{k}" / "results.h5").is_file()
    a, b = (load(tmp_path / "reps" / f"replicate_{k}") for k in range(2))
    assert s["pressure_drop_Pa"] == pytest.approx((a["pressure_drop_Pa"] + b["pressure_drop_Pa"]) / 2)
    assert s["uncertainty"]["replicates"]["pressure_drop_Pa"] > 0

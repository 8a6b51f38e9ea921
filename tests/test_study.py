"""Study batches: the same table from a process pool and a local Dask cluster, resumable,
bad cases reported while the others complete; the shipped study files."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from tiny import TINY

ROOT = pathlib.Path(__file__).resolve().parents[1]


def study_file(path, vary, extra_cases=(), name="tiny_study"):
    """A study of the tiny demo (one compiled grid), 0.1 s per case, no pictures."""
    lines = [f"name: {name}", "description: tiny test study", "plant: demo", "end_time: 0.1 s", "pictures: false",
             "set:"]
    lines += [f"  {k}: {v}" for k, v in TINY.items() if k not in ("numerics.end_time",)]
    lines += ["  numerics.averaging_start: 0.04 s", "vary:"]
    for k, vals in vary.items():
        lines.append(f"  {k}: [{', '.join(vals)}]")
    if extra_cases:
        lines.append("cases:")
        lines += [f"  - {{name: {n}, set: {{{k}: {v}}}}}" for n, k, v in extra_cases]
    lines.append("outputs: [pressure_drop_Pa, bed_height_m, solids_inventory_kg]")
    path.write_text("\n".join(lines) + "\n")
    return path


def cli(*args, timeout=900, **kw):
    return subprocess.run([sys.executable, "-m", "reactor_designer", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, PYTHONUNBUFFERED="1"), **kw)


# values the kernels do not hold: the compiled ones serve every case
TWO = {"gas_inlets.air_grid.superficial_velocity": ["0.35 m/s", "0.45 m/s"]}


def without_cost(df):
    return df.drop(columns=["wall_time_s"]).reset_index(drop=True)


def test_study_table_is_the_same_from_a_process_pool_and_a_local_dask_cluster(tmp_path):
    """2 tiny cases (one thread each: bit-reproducible) run by the process pool and by a
    Dask cluster started on loopback give the same table, and every case is done; the
    similarity groups follow the varied velocity (Froude ~ U^2: 0.45/0.35 squared)."""
    sf = study_file(tmp_path / "s.yaml", TWO)
    p = cli("study", sf, "--out", tmp_path / "pool", "--workers", "2", "--quiet")
    assert p.returncode == 0, p.stderr[-3000:]
    d = cli("study", sf, "--out", tmp_path / "dask", "--workers", "2", "--scheduler", "local", "--quiet")
    assert d.returncode == 0, d.stderr[-3000:]
    a = pd.read_csv(tmp_path / "pool" / "study.csv")
    b = pd.read_csv(tmp_path / "dask" / "study.csv")
    assert len(a) == 2 and (a["status"] == "done").all()
    pd.testing.assert_frame_equal(without_cost(a), without_cost(b))
    assert np.isfinite(a["pressure_drop_Pa"]).all() and np.isfinite(a["pressure_drop_Pa_uncertainty"]).all()
    fr = a.set_index("case")["froude"]
    assert fr["case_001"] / fr["case_000"] == pytest.approx((0.45 / 0.35) ** 2, rel=1e-3)
    assert a.set_index("case").loc["case_000", "similarity_max_departure"] == 0.0
    assert a.set_index("case").loc["case_001", "froude_departure"] == pytest.approx((0.45 / 0.35) ** 2 - 1, rel=1e-3)
    import openpyxl
    ws = openpyxl.load_workbook(tmp_path / "pool" / "study.xlsx")["Study"]
    assert all(str(c.value).endswith("]") for c in ws[1])
    assert (tmp_path / "pool" / "plots" / "pressure_drop_Pa.png").stat().st_size > 5000


def test_killed_study_resumes_without_redoing_finished_cases_and_reports_a_bad_case(tmp_path):
    """A batch of two cases and one with a negative velocity, one case at a time, killed
    (its whole process group) once the first case finished: the rerun leaves the finished
    case untouched, finishes the others, and reports the bad case as invalid with the
    field in its error (exit 4: not every case done)."""
    sf = study_file(tmp_path / "s.yaml", {"gas_inlets.air_grid.superficial_velocity": ["0.35 m/s", "0.45 m/s"]},
                    extra_cases=[("bad", "gas_inlets.air_grid.superficial_velocity", "-1 m/s")])
    out = tmp_path / "batch"
    proc = subprocess.Popen([sys.executable, "-m", "reactor_designer", "study", str(sf), "--out", str(out),
                             "--workers", "1", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    first = out / "case_000" / "summary.json"
    deadline = time.time() + 600
    while not first.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.1)
    assert proc.poll() is None, "the batch ended before it could be killed"
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    stamp = first.stat().st_mtime_ns
    p = cli("study", sf, "--out", out, "--workers", "1", "--quiet")
    assert p.returncode == 4, p.stderr[-3000:]
    assert first.stat().st_mtime_ns == stamp
    table = pd.read_csv(out / "study.csv").set_index("case")
    assert list(table.index) == ["case_000", "case_001", "bad"]
    assert (table.loc[["case_000", "case_001"], "status"] == "done").all()
    assert table.loc["bad", "status"] == "invalid"
    assert "gas_inlets.air_grid.superficial_velocity" in table.loc["bad", "error"]
    status = json.loads((out / "study_status.json").read_text())
    assert status["case_000"]["status"] == "done" and "bad" in p.stderr


def test_a_bad_study_file_exits_1_naming_the_key(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("name: s\nplant: demo\nvary: {}\n")
    p = cli("study", f, "--out", tmp_path / "o", "--quiet")
    assert p.returncode == 1 and "vary" in p.stderr and not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", ["fcc_regenerator_scaleup", "gasifier_sbr_temperature",
                                  "gasifier_sbr_temperature_settled"])
def test_shipped_studies_load_and_every_case_validates(name):
    """The shipped study files load, each case's plant validates, and `list` shows no study."""
    from reactor_designer.study import load_study, study_cases
    from reactor_designer.templates import list_plants, load_plant
    study, plant = load_study(ROOT / "plants" / "studies" / f"{name}.yaml")
    cases = study_cases(study)
    assert len(cases) >= 5
    for c in cases:
        load_plant(plant, c.overrides)
    assert name not in {r["name"] for r in list_plants()}


@pytest.mark.slow        # 40 s; `run --init-from` itself stays in CI (test_run_cli), for the suite's 15 minutes
def test_study_cases_start_from_the_settled_run_named_by_init_from(tmp_path):
    """`init_from` starts every case from another run's final state: each case's first
    row holds the source run's final parcels (their positions, no parcel made or lost) at time 0,
    its run.json names the source; a study naming a folder without a checkpoint exits 1
    naming init_from (``study`` exits 1 with it) and writes nothing."""
    import h5py

    import reactor_designer as rd
    from reactor_designer.study import StudyError, run_study
    base = tmp_path / "base"
    rd.run(rd.load_plant("demo", TINY), base, end_time_s=0.1, pictures=False, threads=1)
    sf = study_file(tmp_path / "s.yaml", {"gas_inlets.air_grid.superficial_velocity": ["0.35 m/s"]})
    sf.write_text(sf.read_text().replace("end_time: 0.1 s", "end_time: 0.05 s\ninit_from: base"))
    bad = tmp_path / "bad.yaml"
    bad.write_text(sf.read_text().replace("init_from: base", "init_from: nowhere"))
    with pytest.raises(StudyError, match="init_from: 'nowhere'"):
        run_study(bad, tmp_path / "nothing", workers=1, progress=False)
    assert not (tmp_path / "nothing").exists()
    p = cli("study", sf, "--out", tmp_path / "batch", "--workers", "1", "--quiet")
    assert p.returncode == 0, p.stderr[-3000:]
    case = tmp_path / "batch" / "case_000"
    meta = json.loads((case / "run.json").read_text())
    assert meta["config"]["init_from"] == str(base.resolve())
    with h5py.File(case / "results.h5", "r") as a, h5py.File(base / "checkpoints" / "checkpoint.h5", "r") as ck, \
            h5py.File(base / "results.h5", "r") as b:
        assert a["series/time_s"][0] == 0.0
        assert int(a["parcels/n_total"][0]) == len(ck["parcels/x"])
        stride = int(a["parcels/stride"][0])     # the first snapshot: the source's final parcels
        assert np.array_equal(a["parcels/x"][: a["parcels/offset"][1]], ck["parcels/x"][::stride].astype(np.float32))
        assert b["series/time_s"][-1] == pytest.approx(0.1)
        assert a["series/solids_inventory_kg"][0] == pytest.approx(b["series/solids_inventory_kg"][-1], rel=1e-6)


def test_study_table_gives_nested_outputs_their_own_half_widths(tmp_path):
    """A dotted output (``product_gas_dry_n2_free_mole_fractions.H2``) takes its value and its
    batch-means half-width from the summary's nested mappings, as a flat one does."""
    from reactor_designer.study import load_study, study_cases
    from reactor_designer.study_table import study_rows
    sf = tmp_path / "s.yaml"
    sf.write_text("name: s\nplant: gasifier_rapagna60\ncases:\n  - {name: a, set: {numerics.seed: 1}}\n"
                  "outputs: [pressure_drop_Pa, product_gas_dry_n2_free_mole_fractions.H2]\n")
    study, _ = load_study(sf)
    (tmp_path / "out" / "a").mkdir(parents=True)
    (tmp_path / "out" / "a" / "summary.json").write_text(json.dumps({
        "pressure_drop_Pa": 1622.0, "product_gas_dry_n2_free_mole_fractions": {"H2": 0.4525, "CO": 0.3152},
        "uncertainty": {"pressure_drop_Pa": 25.0, "product_gas_dry_n2_free_mole_fractions": {"H2": 0.0020}}}))
    row, = study_rows(study, study_cases(study), tmp_path / "out", {"a": {"status": "done"}},
                      {"a": {"si": {"numerics.seed": 1.0}, "groups": None}})
    assert row["pressure_drop_Pa_uncertainty"] == 25.0
    assert row["product_gas_dry_n2_free_mole_fractions.H2"] == 0.4525
    assert row["product_gas_dry_n2_free_mole_fractions.H2_uncertainty"] == 0.0020

"""The accuracy-cost ladder (``accuracy``) and the cost forecast (``estimate``), on the tiny
demo: the rungs it plans, the errors against the reference as the runs' own summaries give
them, the budget, the verdict, a resumed ladder, and the forecast's bookkeeping."""
import json
import math
import os

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from reactor_designer.cli import app

from tiny import TINY

SETS = [a for k, v in TINY.items() for a in ("--set", f"{k}={v}")]
# parcels 4 and 16 times heavier than the reference's 2000; 64 times would make a parcel larger
# than a 2 cm cell, which the plant's checks refuse
LADDER = ["accuracy", "demo", "--knobs", "parcels", "--factors", "parcels=4,16,64", "--threads", "1",
          "--budget", "3000", "--quiet", *SETS]


def _restart_taichi():
    import solver.runtime
    solver.runtime.reset()
    solver.runtime.init("cpu", threads=int(os.environ.get("REACTOR_DESIGNER_THREADS", "2")))


@pytest.fixture(scope="module")
def ladder(tmp_path_factory):
    out = tmp_path_factory.mktemp("ladder") / "demo"
    r = CliRunner().invoke(app, [*LADDER, "--out", str(out)])
    _restart_taichi()
    assert r.exit_code == 0, r.output
    return out, r.output


def _summary(path):
    return json.loads((path / "summary.json").read_text())


def test_ladder_plans_one_knob_at_a_time_from_the_reference():
    """Each rung changes one knob from the reference and nothing else: n_parcels divided by
    the factor, dt_max and the cell size multiplied by it, the solids model swapped; every rung
    keeps the reference's parcel capacity; DEM for coarse parcels is skipped with the reason,
    CGHS (coarse-grained spheres of the same parcels) is a rung."""
    from reactor_designer.accuracy import plan_rungs
    ref, rungs, skipped, facts = plan_rungs("demo", dict(TINY))
    cap = facts["capacity"]
    assert ref.overrides == {**TINY, "numerics.parcel_capacity": cap}
    by = {r.name: r for r in rungs}
    assert set(by) == {"parcels_x2", "parcels_x4", "parcels_x8", "dt_x2", "dt_x4", "cells_x1.5", "cells_x2",
                       "model_cghs"}
    for r in rungs:
        changed = {k: v for k, v in r.overrides.items() if ref.overrides.get(k) != v}
        assert len(changed) == 1, (r.name, changed)
        (key, value), = changed.items()
        if r.knob == "parcels":
            assert key == "numerics.n_parcels" and value == round(TINY["numerics.n_parcels"] / r.factor)
        elif r.knob == "solids_model":
            assert key == "physics.solids_model" and value == "cghs"
        elif r.knob == "dt":
            assert key == "numerics.dt_max" and float(value.split()[0]) == pytest.approx(facts["dt_max_s"] * r.factor)
        else:
            assert key == "numerics.cell_size" and [float(v.split()[0]) for v in value] == pytest.approx([0.02 * r.factor] * 3)
    reasons = {r.name: why for r, why in skipped}
    assert "real particles" in reasons["model_dem"]
    # real particles (the pseudo-2-D bed under MP-PIC): DEM is a rung, the cell counts divide
    _, rungs2, skipped2, _ = plan_rungs("bubbling_bed_pseudo2d", {"physics.solids_model": "mppic"})
    by2 = {r.name: r for r in rungs2}
    assert by2["model_dem"].overrides["physics.solids_model"] == "dem"
    assert by2["cells_x2"].overrides["numerics.cells"] == [6, 2, 12]


def test_ladder_errors_are_the_runs_own_differences_and_coarser_parcels_err_more(ladder):
    """Every finished rung's relative errors are its summary's numbers against the
    reference's (pressure drop, bed height, and the axial profile's L2 norm); the finest-but-one
    rung (parcels 4x) lies closer to the reference profile than the coarsest (16x); the invalid
    rung is skipped with the plant's own reason; and the verdict is the cheapest rung within
    every tolerance."""
    out, _ = ladder
    df = pd.read_csv(out / "accuracy.csv").set_index("rung")
    assert df.loc[["reference", "parcels_x4", "parcels_x16"], "status"].tolist() == ["done"] * 3
    assert df.loc["parcels_x64", "status"] == "skipped" and "n_parcels" in df.loc["parcels_x64", "note"]
    ref = _summary(out / "reference")
    p_ref = np.array([p["solids_fraction"] for p in ref["axial_profile"]])
    for rung in ("parcels_x4", "parcels_x16"):
        s = _summary(out / rung)
        for q in ("pressure_drop_Pa", "bed_height_m"):
            assert df.loc[rung, f"{q}_error"] == pytest.approx((s[q] - ref[q]) / ref[q], rel=1e-9)
            u = math.hypot(s["uncertainty"][q], ref["uncertainty"][q]) / ref[q]
            assert df.loc[rung, f"{q}_uncertainty"] == pytest.approx(u, rel=1e-9)
        p = np.array([x["solids_fraction"] for x in s["axial_profile"]])
        l2 = np.linalg.norm(p - p_ref) / np.linalg.norm(p_ref)
        assert df.loc[rung, "axial_profile_error"] == pytest.approx(l2, rel=1e-9)
        assert df.loc[rung, "n_parcels"] == s["n_parcels"]
    assert df.loc["parcels_x16", "n_parcels"] < df.loc["parcels_x4", "n_parcels"] < df.loc["reference", "n_parcels"]
    assert df.loc["parcels_x4", "axial_profile_error"] < df.loc["parcels_x16", "axial_profile_error"]
    verdict = json.loads((out / "verdict.json").read_text())
    ok = df[(df["status"] == "done") & (df.index != "reference") & (df["within_tolerance"] == True)]  # noqa: E712
    assert verdict["rung"] == (ok["wall_time_s"].idxmin() if len(ok) else None)
    assert (out / "accuracy.png").stat().st_size > 5000


def test_rerun_ladder_resumes_and_judges_again_with_a_new_tolerance(ladder):
    """The same folder again with a tolerance no rung meets: nothing is run again (the
    rungs' summaries untouched) and the verdict is that the reference stands."""
    out, _ = ladder
    before = {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    r = CliRunner().invoke(app, [*LADDER, "--out", str(out), "--tolerance", "pressure_drop_Pa=1e-9"])
    _restart_taichi()
    assert r.exit_code == 0, r.output
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")} == before
    assert "the reference stands" in r.output
    assert json.loads((out / "verdict.json").read_text())["rung"] is None


def test_ladder_skips_the_rungs_its_budget_cannot_pay_for(ladder, tmp_path):
    """A stored reference (written from the ladder's reference) whose run cost ten thousand
    times more: every rung's forecast exceeds a 100 s budget, so none runs and each says its
    forecast; a stored reference of another plant, or a file that is not one, is refused."""
    from reactor_designer.accuracy import AccuracyError, run_ladder
    from reactor_designer.accuracy_report import write_reference
    out, _ = ladder
    ref_file = write_reference(out / "reference", tmp_path / "ref.json", "reactor-designer accuracy demo ...")
    stored = json.loads(ref_file.read_text())
    assert stored["scalars"]["pressure_drop_Pa"][0] == _summary(out / "reference")["pressure_drop_Pa"]
    stored["wall_per_sim_s"] *= 1e4
    ref_file.write_text(json.dumps(stored))
    res = run_ladder("demo", tmp_path / "poor", budget_s=100.0, knobs=["parcels"], factors={"parcels": (4.0,)},
                     overrides=dict(TINY), reference_file=ref_file, threads=1)
    rows = {r["rung"]: r for r in res["table"]}
    assert set(rows) == {"parcels_x4"}
    assert rows["parcels_x4"]["status"] == "skipped" and "forecast" in rows["parcels_x4"]["note"]
    assert rows["parcels_x4"]["forecast_wall_time_s"] > 100.0
    assert not (tmp_path / "poor" / "parcels_x4").exists()
    stored["plant"] = "alumina_bed"
    ref_file.write_text(json.dumps(stored))
    with pytest.raises(AccuracyError, match="--reference"):
        run_ladder("demo", tmp_path / "other", overrides=dict(TINY), reference_file=ref_file)
    (tmp_path / "junk.json").write_text("[1, 2]")
    r = CliRunner().invoke(app, ["accuracy", "demo", "--out", str(tmp_path / "junk"), "--reference",
                                 str(tmp_path / "junk.json"), *SETS])
    assert r.exit_code == 1 and "--reference" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize("args, field", [(["--knobs", "parcels,colour"], "--knobs"),
                                         (["--tolerance", "pressure_drop_Pa=-1"], "--tolerance"),
                                         (["--tolerance", "bubbles=0.1"], "--tolerance"),
                                         (["--budget", "0"], "--budget"),
                                         (["--factors", "parcels=0.5"], "--factors")])
def test_bad_ladder_input_names_the_option(args, field, tmp_path):
    r = CliRunner().invoke(app, ["accuracy", "demo", "--out", str(tmp_path / "x"), *args, *SETS])
    assert r.exit_code == 1, r.output
    assert field in r.output and "Traceback" not in r.output
    assert not (tmp_path / "x").exists()


def test_estimate_forecasts_the_disk_of_the_run_and_run_records_the_forecast_ratio(ladder, tmp_path):
    """``estimate`` calibrates on a third of the reference's run (0.1 of 0.3 s): its last line
    is ``wall_time_s=<float>``; its disk forecast is the reference run's folder within 25 %;
    ``record_forecast`` (``run --forecast``) writes the forecast over the actual into the
    summary, and ``report`` keeps it."""
    from reactor_designer.estimate import record_forecast
    out, _ = ladder
    r = CliRunner().invoke(app, ["estimate", "demo", "--threads", "1", "--no-pictures", "--calibration", "0.1", *SETS])
    _restart_taichi()
    assert r.exit_code == 0, r.output
    last = r.output.strip().splitlines()[-1]
    assert last.startswith("wall_time_s=") and float(last.split("=")[1]) > 0
    disk_gib = float(r.output.split("disk ")[1].split(" GiB")[0])
    actual = sum(p.stat().st_size for p in (out / "reference").rglob("*") if p.is_file())
    assert disk_gib * 2 ** 30 == pytest.approx(actual, rel=0.25)
    import shutil
    from reactor_designer.runner import report_dir
    run = tmp_path / "run"
    shutil.copytree(out / "reference", run)
    s = record_forecast(run, 30.0, 24.0)
    assert s["forecast_ratio"] == pytest.approx(1.25) and json.loads((run / "summary.json").read_text())["forecast_wall_time_s"] == 30.0
    assert report_dir(run, warn=lambda m: None)["forecast_ratio"] == pytest.approx(1.25)     # report keeps it
    bad = CliRunner().invoke(app, ["estimate", "demo", "--calibration", "5", *SETS])
    assert bad.exit_code == 1 and "--calibration" in bad.output


def test_step_cost_forecast_learns_a_fixed_cost_per_step():
    """From one run the cost of a step is proportional to parcels + cells; from two sizes it
    is the straight line through them (a launch cost per step plus a cost per parcel), never
    negative."""
    from reactor_designer.accuracy import step_cost_s
    assert step_cost_s([(1000.0, 0.01)], 250.0) == pytest.approx(0.0025)
    pts = [(1000.0, 0.010), (2000.0, 0.015)]              # 5 ms a step + 5 us per parcel
    assert step_cost_s(pts, 4000.0) == pytest.approx(0.025)
    assert step_cost_s(pts, 0.0) == pytest.approx(0.005)
    assert step_cost_s([(1000.0, 0.02), (2000.0, 0.01)], 500.0) == pytest.approx(0.015)   # falling: the mean


def test_batch_makespan_is_the_longest_first_schedule():
    """Cases of 5, 4, 3, 3, 3 h on 2 workers, each taking the next case when free, longest
    first: 10 h (5+3 / 4+3+3), within Graham's 4/3 of the best schedule (9 h, found here by
    trying every assignment) and never below it; on one worker the sum, on five the longest."""
    import itertools

    from reactor_designer.estimate import batch_makespan_s
    walls = [5.0, 4.0, 3.0, 3.0, 3.0]
    best = min(max(sum(w for w, a in zip(walls, split) if a == k) for k in (0, 1))
               for split in itertools.product((0, 1), repeat=len(walls)))
    got = batch_makespan_s(walls, 2)
    assert best == 9.0 and got == 10.0 and best <= got <= 4 / 3 * best
    assert batch_makespan_s(walls, 1) == sum(walls) and batch_makespan_s(walls, 5) == max(walls)


def test_estimate_of_a_study_forecasts_each_case_and_the_batch(tmp_path):
    """``estimate --study``: a study of two cases of the tiny bed (two velocities), each
    calibrated on 0.1 s with the threads it will have in the batch (2 workers on this
    machine's cores); one line per case, and the batch's wall time is the two cases on two
    workers (the longer of them), its memory the two cases' together, its disk their sum;
    a study that names no plant is refused naming the file."""
    import yaml
    study = {"name": "tiny_velocity", "plant": "demo", "end_time": "0.3 s", "pictures": False,
             "set": {k: str(v) for k, v in TINY.items()},
             "vary": {"gas_inlets.air_grid.superficial_velocity": ["0.3 m/s", "0.45 m/s"]}}
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(study))
    from reactor_designer.estimate import estimate_study
    e = estimate_study(path, workers=2, calibration_s=0.1)
    assert [c["case"] for c in e["cases"]] == ["case_000", "case_001"]
    assert e["workers"] == 2 and e["threads_per_case"] == max(1, (os.cpu_count() or 1) // 2)
    walls = [c["wall_time_s"] for c in e["cases"]]
    assert all(w > 0 for w in walls) and e["wall_time_s"] == max(walls)
    assert e["memory_bytes"] == sum(c["memory_bytes"] for c in e["cases"])
    assert e["disk_bytes"] == sum(c["disk_bytes"] for c in e["cases"]) > 0
    r = CliRunner().invoke(app, ["estimate", "--study", str(tmp_path / "nope.yaml")])
    assert r.exit_code == 1 and "nope.yaml" in r.output and "Traceback" not in r.output


def test_shipped_reference_of_the_pseudo2d_bed_holds_its_weight_and_its_mass():
    """The stored reference shipped for ``bubbling_bed_pseudo2d`` (a long run of its real
    particles with collisions resolved, CGHS at W = 1) is what ``--reference shipped``
    resolves, records the command that regenerates it, holds the bed's buoyant weight per
    area within its own 95 % uncertainty and the side walls' friction share (3 % of the
    weight at mu 0.1, ``test_pseudo2d_bed_vertical_forces_balance_under_cghs``), and its
    time-averaged axial profile integrates to the 9240 seeds' mass (every particle is in the
    box) within 1 %; a plant without a shipped reference is refused by name."""
    from reactor_designer.accuracy import AccuracyError
    from reactor_designer.accuracy_report import read_reference, resolve_reference, shipped_references
    path = resolve_reference("shipped", "bubbling_bed_pseudo2d")
    assert path == shipped_references()["bubbling_bed_pseudo2d"]
    ref = read_reference(path)
    assert ref["plant"] == "bubbling_bed_pseudo2d" and ref["command"].startswith("reactor-designer accuracy")
    assert ref["solids_model"] == "cghs" and ref["simulated_time_s"] >= 3.0
    d, rho_p, rho_g, g, area = 1.2e-3, 1000.0, 1.2, 9.80665, 0.044 * 0.010
    mass = 9240 * math.pi / 6 * d ** 3 * rho_p
    weight = mass * g * (1 - rho_g / rho_p) / area
    dp, half = ref["scalars"]["pressure_drop_Pa"]
    assert abs(dp / weight - 1) <= half / weight + 0.03
    z = np.asarray(ref["profile"]["z_m"])
    eps = np.asarray(ref["profile"]["solids_fraction"])
    dz = np.diff(z).mean()
    assert np.allclose(np.diff(z), dz)
    assert float(np.sum(eps) * dz * area * rho_p) == pytest.approx(mass, rel=0.01)
    with pytest.raises(AccuracyError, match="no stored reference is shipped for 'demo'"):
        resolve_reference("shipped", "demo")

"""The drag-law comparison (issue 17 part 2, physics.md 6c): one study batch of runs, one per
drag law and sweep velocity, tabulated per law. On the tiny demo bed here (one compiled grid);
the pseudo-2-D bed itself in the slow test."""
import math

import numpy as np
import openpyxl
import pandas as pd
import pytest

from tiny import tiny_sets

# the tiny demo bed at 0.45 m/s: 0.1 s runs averaged from 0.04 s (15 samples of the window)
TINY_COMPARISON = [*tiny_sets(), "--set", "numerics.end_time=0.1 s", "--set", "numerics.averaging_start=0.04 s",
                   "--set", "numerics.output_interval=0.02 s"]


def comparison(out, *args):
    from typer.testing import CliRunner

    from reactor_designer import cli
    return CliRunner().invoke(cli.app, ["drag-comparison", "demo", "--out", str(out), "--quiet", *args,
                                        *TINY_COMPARISON])


def test_drag_comparison_table_is_complete_for_each_law(tmp_path):
    """Two laws at the base velocity and a sweep of one of them: every run finishes (no
    instability: no guard retries, the solids balance closed), the table has a row per law
    with every column of the issue filled (both pressure drops, the spectrum's dominant
    frequency, the axial particle velocity and granular temperature at each cross-section,
    bed expansion, lost fraction); each law's pressure drop carries the bed (the demo at
    0.45 m/s bubbles: within 15 % of the weight per area in this short window); the sweep has
    its rows; csv, xlsx with units and the plots are written; and a second call resumes
    (keeps the finished runs) instead of running again."""
    out = tmp_path / "dc"
    p = comparison(out, "--models", "gidaspow,wen_yu", "--sweep", "0.3 m/s,0.45 m/s", "--sweep-models", "wen_yu")
    assert p.exit_code == 0, p.output[-3000:]
    assert p.output.splitlines()[-1] == "laws_compared=2"
    table = pd.read_csv(out / "comparison.csv")
    assert list(table["drag_law"]) == ["gidaspow", "wen_yu"]
    assert (table["status"] == "done").all()
    need = ["pressure_drop_Pa", "pressure_drop_rows_Pa", "dominant_frequency_Hz", "bed_height_m", "bed_expansion",
            "lost_fraction", "pressure_drop_Pa_uncertainty"]
    # at the demo's dense-bed section (its other, at 200 mm in the freeboard, may see no parcel)
    need += ["axial_particle_velocity_centre_40mm_m_s", "axial_particle_velocity_wall_40mm_m_s",
             "granular_temperature_40mm_m2_s2"]
    for col in need:
        assert table[col].notna().all(), col
    assert (table["guard_retries"] == 0).all()
    assert (table["solids_mass_balance_relative_error"].abs() < 1e-6).all()
    assert np.allclose(table["pressure_drop_to_weight"], 1.0, atol=0.15)
    assert (table["granular_temperature_40mm_m2_s2"] > 0).all()
    assert ((table["bed_expansion"] > 0.8) & (table["bed_expansion"] < 3)).all()
    prof = pd.read_csv(out / "profiles.csv")
    assert set(prof["drag_law"]) == {"gidaspow", "wen_yu"} and set(prof["section_z_m"].round(3)) >= {0.04}
    sweep = pd.read_csv(out / "sweep.csv")
    assert list(sweep["superficial_velocity_m_s"]) == [0.3, 0.45] and (sweep["drag_law"] == "wen_yu").all()
    assert sweep["lost_fraction"].between(0, 1).all()
    assert (out / "cases" / "wen_yu_at_300mm_s" / "summary.json").is_file()
    head = [c.value for c in openpyxl.load_workbook(out / "comparison.xlsx")["Drag laws"][1]]
    assert "pressure_drop_Pa [Pa]" in head and "granular_temperature_40mm_m2_s2 [m^2/s^2]" in head
    for png in ("comparison.png", "profiles.png", "sweep.png"):
        assert (out / png).stat().st_size > 5000, png
    stamp = (out / "cases" / "gidaspow" / "summary.json").stat().st_mtime_ns
    again = comparison(out, "--models", "gidaspow,wen_yu", "--sweep", "0.3 m/s,0.45 m/s", "--sweep-models", "wen_yu")
    assert again.exit_code == 0, again.output[-3000:]
    assert (out / "cases" / "gidaspow" / "summary.json").stat().st_mtime_ns == stamp
    assert pd.read_csv(out / "comparison.csv")["pressure_drop_Pa"].tolist() == table["pressure_drop_Pa"].tolist()


def test_drag_comparison_refuses_an_unknown_law_naming_it(tmp_path):
    """An unknown law, a sweep velocity without a unit, another comparison's folder: exit 1,
    one line naming the option and the value, and no folder left behind for bad input."""
    p = comparison(tmp_path / "a", "--models", "bvk,stokes_drag")
    assert p.exit_code == 1 and "--models" in p.output and "stokes_drag" in p.output and "known:" in p.output
    assert "Traceback" not in p.output and not (tmp_path / "a").exists()
    p = comparison(tmp_path / "b", "--models", "bvk", "--sweep", "0.5,0.9")
    assert p.exit_code == 1 and "--sweep" in p.output and "Traceback" not in p.output
    assert not (tmp_path / "b").exists()


def test_comparison_cases_share_the_base_velocity_run():
    """The sweep's base velocity is the law's own run, not a second one; the others are named
    by velocity in mm/s; two sweep velocities closer than 1 mm/s are refused."""
    from reactor_designer.drag_comparison import DragComparisonError, comparison_cases
    cases = comparison_cases(["bvk", "tgs"], 0.9, [0.5, 0.9, 1.2], ["bvk"], "air_grid")
    assert [c["name"] for c in cases] == ["bvk", "tgs", "bvk_at_500mm_s", "bvk_at_1200mm_s"]
    assert cases[3]["set"] == {"physics.drag.model": "bvk", "gas_inlets.air_grid.superficial_velocity": "1.2 m/s"}
    assert math.isclose(cases[2]["velocity_m_s"], 0.5)
    with pytest.raises(DragComparisonError, match="--sweep"):
        comparison_cases(["bvk"], 0.9, [0.5, 0.5004], ["bvk"], "air_grid")


@pytest.mark.slow
def test_drag_comparison_runs_every_law_without_instability(tmp_path):
    """The README's command on the pseudo-2-D bed (physics.md 6c) under MP-PIC, 0.6 s per run:
    every law of the library finishes with no guard retry and the solids balance closed, its
    table row complete; every law with a voidage function carries the bed (pressure drop
    within 10 % of the weight per area), while Schiller-Naumann (the single sphere, no
    voidage function) cannot at 0.9 m/s (below 90 % of it: it stays packed, below the 35 mm
    section); the sweep's rows are complete. Measured 2026-12-21: the README's figures."""
    import subprocess
    import sys

    from reactor_designer.schema import DRAG_MODELS
    out = tmp_path / "p2d"
    p = subprocess.run([sys.executable, "-m", "reactor_designer", "drag-comparison", "bubbling_bed_pseudo2d",
                        "--out", str(out), "--quiet", "--set", "physics.solids_model=mppic", "--end-time", "0.6 s",
                        "--sweep-models", "bvk,wen_yu"], capture_output=True, text=True, timeout=4 * 3600)
    assert p.returncode == 0, p.stderr[-3000:]
    table = pd.read_csv(out / "comparison.csv")
    assert list(table["drag_law"]) == list(DRAG_MODELS)
    assert (table["status"] == "done").all() and (table["guard_retries"] == 0).all()
    assert (table["solids_mass_balance_relative_error"].abs() < 1e-9).all()
    carried = table[table["drag_law"] != "schiller_naumann"]
    cols = [c for c in table.columns if c != "error"]       # the packed bed has no solids at 35 mm
    assert carried[cols].notna().all().all(), carried[cols].isna().sum()[lambda s: s > 0]
    assert np.allclose(carried["pressure_drop_to_weight"], 1.0, atol=0.10)
    assert float(table.loc[table["drag_law"] == "schiller_naumann", "pressure_drop_to_weight"].iloc[0]) < 0.9
    sweep = pd.read_csv(out / "sweep.csv")
    assert len(sweep) == 8 and sweep["lost_fraction"].between(0, 1).all() and (sweep["status"] == "done").all()

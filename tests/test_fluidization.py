"""The fluidization curve (issue 17, physics.md 6d): the correlations beside it, the two-branch
fit of u_mf, and the command on a tiny bed: a fixed-bed branch on Ergun, a fluidized branch
near the bed's weight per area, its files, and a rerun that resumes instead of running again."""
import json
import math
import subprocess
import sys

import fluids
import numpy as np
import openpyxl
import pandas as pd
import pytest

from reactor_designer.fluidization import ergun_u_mf, fit_u_mf, sauter_diameter, wen_yu_u_mf

MU, RHO_G = 1.81e-5, 1.204


def test_ergun_u_mf_balances_fluids_ergun_against_the_bed_weight():
    """At Ergun's u_mf, fluids.packed_bed.Ergun over a bed of height L equals (1-eps)(rho_p-rho_g) g L."""
    d, eps, rho_p = 0.679 * 84.06e-6, 0.63, 3387.0
    u = ergun_u_mf(d, eps, RHO_G, MU, rho_p)
    dp = fluids.packed_bed.Ergun(dp=d, voidage=eps, vs=u, rho=RHO_G, mu=MU, L=0.1)
    assert dp == pytest.approx((1 - eps) * (rho_p - RHO_G) * 9.80665 * 0.1, rel=1e-9)
    assert u == pytest.approx(0.027, abs=0.001)          # physics.md 6d: about 0.027 m/s at voidage 0.63


def test_wen_yu_u_mf_of_the_alumina_and_of_a_coarse_sand():
    """Wen & Yu (1966) for physics.md 6d's alumina (about 0.008 m/s); and for 2 mm sand its
    u_mf satisfies the paper's own form of the balance, Ar = 1652 Re_mf + 24.51 Re_mf^2."""
    assert wen_yu_u_mf(84.06e-6, 3387.0, RHO_G, MU) == pytest.approx(0.008, abs=0.0005)
    d, rho_p = 2e-3, 2650.0
    ar = d ** 3 * RHO_G * (rho_p - RHO_G) * 9.80665 / MU ** 2
    re = wen_yu_u_mf(d, rho_p, RHO_G, MU) * RHO_G * d / MU
    assert 1652 * re + 24.51 * re * re == pytest.approx(ar, rel=2e-3)


def test_sauter_diameter_of_two_sizes():
    """d32 of equal masses of 100 and 300 um: 2 / (1/100 + 1/300) = 150 um."""
    assert sauter_diameter([100e-6, 300e-6], [0.5, 0.5]) == pytest.approx(150e-6)


def test_alumina_size_distribution_has_the_sauter_mean_of_fluids_lognormal():
    """The alumina plant's lognormal by mass (d50 84.06 um, gsd 1.3) in its 7 bins has the
    Sauter mean of the continuous distribution, ``fluids.particle_size_distribution.
    PSDLognormal(...).mean_size(3, 2)`` = d50 exp(-ln(gsd)^2 / 2) = 81.2 um, within 0.5 %
    (measured +0.19 %: the bins' truncation of the tails)."""
    import reactor_designer as rd
    from fluids.particle_size_distribution import PSDLognormal
    mat = rd.build_scene(rd.load_plant("alumina_bed")).materials[0]
    assert len(mat.diameters_m) == 7
    ours = sauter_diameter(mat.diameters_m, mat.mass_fractions)
    theirs = PSDLognormal(d_characteristic=84.06e-6, s=math.log(1.3), order=3).mean_size(3, 2)
    assert ours == pytest.approx(theirs, rel=0.005)


def test_two_branch_fit_finds_the_intersection_of_a_known_curve():
    """Points on 1.1 x an Ergun-shaped line (a u + b u^2) below the plateau and on the plateau
    above: the fit returns c = 1.1, the plateau, and u_mf where they cross."""
    a, b, plateau = 4000.0, 9000.0, 1200.0
    u = np.array([0.05, 0.1, 0.15, 0.3, 0.4, 0.5])
    e = a * u + b * u * u
    umf = (-1.1 * a + math.sqrt((1.1 * a) ** 2 + 4 * 1.1 * b * plateau)) / (2 * 1.1 * b)
    dp = np.where(u < umf, 1.1 * e, plateau)
    fit = fit_u_mf(u, dp, np.full(len(u), 5.0), e)
    assert fit["fixed_points"] == 3 and fit["fluidized_points"] == 3
    assert fit["ergun_ratio"] == pytest.approx(1.1, rel=1e-9)
    assert fit["plateau_Pa"] == pytest.approx(plateau, rel=1e-12)
    assert fit["u_mf_m_s"] == pytest.approx(umf, rel=1e-6)
    assert 0 < fit["u_mf_uncertainty_m_s"] < 0.01 * umf     # from the 5 Pa half-widths alone


# the tiny demo bed of the run tests (one compiled grid): u_mf about 0.2 m/s
TINY_CURVE = ["--set", "numerics.cell_size=2 cm", "--set", "numerics.n_parcels=2000",
              "--set", "numerics.checkpoint_interval=0.4 s",
              "--velocities", "0.05 m/s,0.1 m/s,0.3 m/s,0.45 m/s", "--hold", "0.3 s", "--threads", "2"]


def curve(out):
    """The command in this process (typer's runner): its output and exit code."""
    from typer.testing import CliRunner

    from reactor_designer import cli
    return CliRunner().invoke(cli.app, ["fluidization-curve", "demo", "--out", str(out), "--quiet", *TINY_CURVE])


def test_fluidization_curve_follows_ergun_then_the_bed_weight(tmp_path):
    """The tiny demo bed, four velocities of 0.3 s: the packed points on Ergun at the bed's own
    voidage (within 20 % plus the point's own 95 % half-width: measured 2026-12-22, -9 and -17 %
    with half-widths of 6 and 3 %; five 2 cm cells over the bed, whose voidage, measured in the
    first 0.3 s, moves Ergun's pressure drop 10 % per 0.01; the figure's 1 cm bed reads -8 and
    -10 % at 1.5 s holds, README), the bubbling ones near the weight per area (the short holds
    of this coarse bed: within 12 %; the 3 % of the issue is the slow test's), u_mf within 25 %
    of Ergun's; the csv, xlsx (units in the header), png and json; and a rerun into the same
    folder reports again without running."""
    out = tmp_path / "curve"
    p = curve(out)
    assert p.exit_code == 0, p.output[-3000:]
    assert p.output.splitlines()[-1].startswith("u_mf_m_s=")
    res = json.loads((out / "summary.json").read_text())
    pts = pd.read_csv(out / "curve.csv")
    fixed = pts[pts["branch"] == "fixed"]
    assert list(fixed["superficial_velocity_m_s"]) == [0.05, 0.1]
    off = (fixed["pressure_drop_Pa"] - fixed["ergun_pressure_drop_Pa"]).abs()
    assert (off <= 0.20 * fixed["ergun_pressure_drop_Pa"] + fixed["pressure_drop_Pa_uncertainty"]).all(), off
    fluid = pts[pts["branch"] == "fluidized"]
    assert np.allclose(fluid["pressure_drop_Pa"], res["weight_per_area_Pa"], rtol=0.12)
    assert res["weight_per_area_Pa"] == pytest.approx(1.2375 * 9.80665 / 0.01, rel=0.01)   # the demo's bed
    assert res["u_mf_m_s"] == pytest.approx(res["ergun_u_mf_m_s"], rel=0.25)
    assert res["u_mf_uncertainty_m_s"] > 0
    head = [c.value for c in openpyxl.load_workbook(out / "curve.xlsx")["Fluidization"][1]]
    assert "superficial_velocity_m_s [m/s]" in head and "pressure_drop_Pa [Pa]" in head
    assert (out / "curve.png").stat().st_size > 5000
    stamp = (out / "run" / "summary.json").stat().st_mtime_ns
    again = curve(out)
    assert again.exit_code == 0, again.output[-3000:]
    assert (out / "run" / "summary.json").stat().st_mtime_ns == stamp        # the finished run is kept
    assert json.loads((out / "summary.json").read_text())["u_mf_m_s"] == res["u_mf_m_s"]


def test_fluidization_curve_refuses_bad_velocities_naming_them(tmp_path):
    """Decreasing velocities, or a number without a unit: exit 1, one line naming the option, no folder."""
    from typer.testing import CliRunner

    from reactor_designer import cli
    for bad in ["0.3 m/s,0.1 m/s,0.2 m/s", "0.1,0.2,0.3"]:
        p = CliRunner().invoke(cli.app, ["fluidization-curve", "demo", "--out", str(tmp_path / "x"),
                                         "--velocities", bad])
        assert p.exit_code == 1, p.output
        assert "--velocities" in p.output and "Traceback" not in p.output
        assert not (tmp_path / "x").exists()


@pytest.fixture(scope="module")
def demo_curve(tmp_path_factory):
    """The demo bed at 1 cm cells (30 000 parcels), 0.05-0.6 m/s held 1.5 s each (the
    README's figure command), run once for the two tests below."""
    out = tmp_path_factory.mktemp("demo_curve") / "curve"
    p = subprocess.run([sys.executable, "-m", "reactor_designer", "fluidization-curve", "demo", "--out", str(out),
                        "--quiet", "--velocities", "0.05 m/s,0.1 m/s,0.15 m/s,0.35 m/s,0.45 m/s,0.6 m/s",
                        "--hold", "1.5 s"], capture_output=True, text=True, timeout=7200)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads((out / "summary.json").read_text())


@pytest.mark.slow
def test_fluidized_branch_is_flat_at_the_bed_weight_within_3_percent(demo_curve):
    """The demo bed's fluidized plateau within 3 % of the weight per area (measured
    2026-12-24: 0.991 and 0.994, before and after that day's second change)."""
    assert demo_curve["plateau_to_weight"] == pytest.approx(1.0, abs=0.03)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="open: the demo bed's packed points read 0.89 x Ergun at 1 cm cells "
                   "(measured 2026-12-24: 0.892 on 3b427cc, 0.892 after; README, fluidization curve)")
def test_fluidized_bed_packed_points_on_ergun_within_10_percent(demo_curve):
    """The same curve's packed points on Ergun within 10 %. Measured 2026-12-24: 0.892, the
    same on the code before that day's change to the close-pack projection and after it;
    found by running the slow tests, not yet explained."""
    assert demo_curve["ergun_ratio"] == pytest.approx(1.0, abs=0.10)


@pytest.mark.slow
def test_alumina_fluidized_branch_is_flat_at_the_bed_weight_within_3_percent_under_mppic(tmp_path):
    """The alumina bed of physics.md 6d (84 um, sphericity 0.679, 1.93 kg) under MP-PIC with
    3 mm parcels (40 000) and 2 ms steps, the six default velocities held 2 s each: the
    fluidized plateau within 3 % of the weight per area, the packed points on Ergun (at the
    bed's own voidage, phi d_32) within 10 %, u_mf within 25 % of Ergun's."""
    out = tmp_path / "curve"
    p = subprocess.run([sys.executable, "-m", "reactor_designer", "fluidization-curve", "alumina_bed",
                        "--out", str(out), "--quiet", "--set", "physics.solids_model=mppic",
                        "--set", "numerics.parcel_diameter=3 mm", "--set", "numerics.dt_max=2 ms"],
                       capture_output=True, text=True, timeout=10800)
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads((out / "summary.json").read_text())
    assert res["plateau_to_weight"] == pytest.approx(1.0, abs=0.03)
    assert res["ergun_ratio"] == pytest.approx(1.0, abs=0.10)
    assert res["u_mf_m_s"] == pytest.approx(res["ergun_u_mf_m_s"], rel=0.25)


def test_a_branch_of_one_point_is_warned_about():
    """All but one point above u_mf: the fixed-bed line rests on one point, and the summary says so."""
    from reactor_designer.fluidization import _warnings
    u = np.array([0.1, 0.3, 0.4, 0.5])
    e = 4000.0 * u + 9000.0 * u * u
    fit = fit_u_mf(u, np.where(u < 0.2, e, 1200.0), np.full(4, 5.0), e)
    assert fit["fixed_points"] == 1
    assert any("fixed-bed branch" in w for w in _warnings(fit))

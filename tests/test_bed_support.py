"""The bed's support by the drag (reactor_designer/bed_support.py): drag over buoyant weight of a
uniform suspension at rest, against Richardson & Zaki and Ergun, the plant's superficial
velocity against the ideal gas, and the FCC template's filtered drag that holds no uniform bed."""
import math

import fluids
import numpy as np
import pytest
from typer.testing import CliRunner

from reactor_designer import cli
from reactor_designer.bed_support import BedSupportError, support, support_curve
from reactor_designer.templates import load_plant

G = 9.80665
MU, RHO_G = 1.81e-5, 1.204


def _gas(U, d, rho_p, close_pack=0.6):
    return {"superficial_velocity_m_s": U, "gas_density_kg_m3": RHO_G, "viscosity_Pa_s": MU,
            "solids_density_kg_m3": rho_p, "sauter_diameter_m": d, "sphericity": 1.0,
            "close_pack": close_pack, "gravity_m_s2": G, "filter_size_m": 0.01}


def test_bed_support_of_wen_yu_is_richardson_zaki_in_the_stokes_limit(fresh_taichi):
    """Wen-Yu at Re ~ 1e-3: S = (U / v_t) eps_g^-4.65 (Richardson & Zaki 1954, n = 4.65,
    v_t Stokes), so a uniform bed holds where eps_g = (U / v_t)^(1 / 4.65)."""
    d, rho_p = 5e-6, 2500.0
    vt = (rho_p - RHO_G) * G * d * d / (18 * MU)
    U = 0.3 * vt
    es, S = support_curve("wen_yu", _gas(U, d, rho_p))
    rz = (U / vt) * (1 - es) ** -4.65
    assert U * RHO_G * d / MU < 1e-3
    assert np.max(np.abs(S / rz - 1)) < 2e-3             # the Re correction, 0.15 Re^0.687 < 1e-3
    assert np.interp(1.0, S, es) == pytest.approx(1 - (U / vt) ** (1 / 4.65), abs=2e-3)


def test_bed_support_at_close_pack_is_ergun_over_the_packed_weight(fresh_taichi):
    """Gidaspow's Ergun branch (eps_g <= 0.8): at close pack S is fluids' Ergun pressure
    gradient over the packed bed's buoyant weight per height, (1 - eps)(rho_p - rho_g) g; so a
    velocity below Ergun's u_mf leaves the bed packed with S(close pack) = that ratio."""
    d, rho_p, cp = 500e-6, 2500.0, 0.6
    for U in (0.05, 0.2, 0.6):
        es, S = support_curve("gidaspow", _gas(U, d, rho_p, cp))
        ergun = fluids.packed_bed.Ergun(dp=d, voidage=1 - cp, vs=U, rho=RHO_G, mu=MU, L=1.0)
        assert es[-1] == pytest.approx(cp)
        assert S[-1] == pytest.approx(ergun / (cp * (rho_p - RHO_G) * G), rel=1e-9)


def test_bed_support_verdicts_follow_the_support_curve(fresh_taichi):
    """Below u_mf the demo bed stays packed (S < 1 up to close pack); above it a uniform bed
    holds where S rises through 1, and the curve agrees there."""
    p = load_plant("demo", {})
    slow = support(p, ["gidaspow"], velocity_m_s=0.02)["laws"][0]
    assert slow["verdict"] == "packed" and slow["support_at_close_pack"] < 1.0
    res = support(p, ["wen_yu"], velocity_m_s=0.6)
    row = res["laws"][0]
    assert row["verdict"] == "holds"
    es, S = support_curve("wen_yu", res["gas"])
    k = int(np.searchsorted(es, row["solids_fraction"]))
    assert S[k - 1] < 1.0 <= S[k]
    assert row["bulk_density_kg_m3"] == pytest.approx(row["solids_fraction"] * res["gas"]["solids_density_kg_m3"])


def test_bed_support_velocity_is_the_distributor_flow_over_the_bed_section(fresh_taichi):
    """The FCC regenerator's 3.17 kg/s of air at 1020 K and 160 kPa (ideal gas) over the
    2.9 m bed: about 0.88 m/s."""
    p = load_plant("fcc_regenerator_industrial", {})
    gas = support(p)["gas"]
    Y = {"O2": (0.2320, 31.998e-3), "CO2": (0.0005, 44.009e-3), "N2": (0.7675, 28.014e-3)}
    M = 1.0 / sum(y / m for y, m in Y.values())
    rho = 160e3 * M / (8.314462618 * 1020.0)
    assert gas["superficial_velocity_m_s"] == pytest.approx(3.17 / (rho * math.pi / 4 * 2.9 ** 2), rel=2e-3)


def test_fcc_regenerator_gao2018_supports_no_uniform_bed(fresh_taichi):
    """Under the FCC template's filtered drag (gao2018, H at most 0.95) the drag exceeds the
    weight of a uniform suspension at every solids fraction at the plant's 0.88 m/s: the
    README's lifted bed and gas channels. Sarkar et al. (2016) holds one."""
    p = load_plant("fcc_regenerator_industrial", {})
    gao, sarkar = support(p, ["gao2018", "sarkar2016"])["laws"]
    assert gao["verdict"] == "over-supported" and gao["min_support"] > 1.0
    assert sarkar["verdict"] == "holds" and 0.1 < sarkar["solids_fraction"] < 0.3


def test_bed_support_refuses_a_bed_without_a_bottom_inlet_or_an_unknown_law(fresh_taichi):
    p = load_plant("demo", {})
    with pytest.raises(BedSupportError, match="--drag: 'nope'"):
        support(p, ["nope"])
    q = load_plant("demo", {"gas_inlets.air_grid.enabled": "false"})
    with pytest.raises(BedSupportError, match="gas_inlets: no enabled gas inlet at the bottom"):
        support(q)


def test_bed_support_command_prints_each_law_and_the_verdict(fresh_taichi):
    runner = CliRunner()
    r = runner.invoke(cli.app, ["bed-support", "demo", "--drag", "wen_yu", "--velocity", "0.02 m/s"])
    assert r.exit_code == 0, r.output
    assert "wen_yu: packed" in r.output and r.output.strip().splitlines()[-1] == "verdict=packed"
    bad = runner.invoke(cli.app, ["bed-support", "demo", "--velocity", "fast"])
    assert bad.exit_code == 1 and "--velocity: 'fast'" in bad.output



def test_run_records_the_bed_support_and_warns_when_the_law_holds_no_bed(tmp_path, fresh_taichi):
    """A run's summary carries its drag law's support of the bed: the demo at 8 m/s, above
    its 0.5 mm beads' terminal velocity (about 3.6 m/s), where Wen-Yu lifts every solids
    fraction, warns at its start and in ``warnings``. (At its own 0.45 m/s the same bed
    holds: test_bed_support_verdicts_follow_the_support_curve.)"""
    import reactor_designer as rd
    from tiny import TINY
    said = []
    fast = dict(TINY, **{"gas_inlets.air_grid.superficial_velocity": "8 m/s", "physics.drag.model": "wen_yu"})
    s = rd.run("demo", tmp_path / "fast", end_time_s=0.01, overrides=fast, pictures=False, warn=said.append)
    assert s["bed_support"]["verdict"] == "over-supported" and s["bed_support"]["min_support"] > 1.0
    assert s["bed_support"]["superficial_velocity_m_s"] == pytest.approx(8.0)
    assert any("wen_yu: over-supported" in m for m in said)
    assert any("wen_yu: over-supported" in w for w in s["warnings"])

"""Hard cases stay numerically stable (issue 15): each hard scene under each solids model.

Per scene and model: the plant passes ``validate``, and its run finishes with no failure and
no retry left unresolved, no NaN or Inf in the summary or the time series, the 99.9th
percentile of the cell solids fraction below close pack + 0.02 from its settling time on
(for the collision models, whose spheres keep apart, the densest packing of spheres + 0.02),
and the gas and solids mass balances (and, with the heat and species effects, the energy
and element balances) closed. What each scene makes hard is in ``hard_scenes.py``.
"""
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import reactor_designer as rd
from reactor_designer.cli import app
from reactor_designer.design import HEADLINE
from reactor_designer.results import open_results, read_series
from solver.effects import REGISTRY
from solver.solids import MODELS

from hard_scenes import PLANTS, SCENES

CLOSE_PACK_MARGIN = 0.02
MASS_BALANCE_TOL = 0.005         # relative, over the run (gas, solids, elements)
ENERGY_BALANCE_TOL = 0.01
FINITE_SERIES = ("pressure_drop_Pa", "bed_height_m", "solids_inventory_kg", "gas_mass_kg", "max_gas_speed_m_s",
                 "max_parcel_speed_m_s", "solids_fraction_p999", "peak_solids_fraction")

DENSEST_PACKING = math.pi / math.sqrt(18.0)     # 0.7405: equal spheres can pack no denser


def _marks(scene, model):
    # CGHS runs every scene; in CI only the scenes made for the collision models (the rest
    # are marked slow to keep the suite's time: about 80 s each on 2 cores, compiling)
    if model == "cghs" and scene.models is None:
        return [pytest.mark.slow]
    # of the restitution/friction sweep, CI runs the elastic extreme under CGHS; the friction
    # extremes (mu 0 and 1) and the near-inelastic one (e 0.01), some 17-20 s each, are slow,
    # for the suite's 15 minutes
    if model == "cghs" and (any(f"friction={mu}" in scene.id for mu in ("0.0", "1.0"))
                            or "restitution=0.01" in scene.id):
        return [pytest.mark.slow]
    return []


CASES = [pytest.param(sc, m, id=f"{sc.id}-{m}", marks=_marks(sc, m)) for sc in SCENES for m in ("mppic", "cghs", "dem")]


def _skip_reason(scene, model):
    if model not in MODELS:
        return f"solids model {model} is not in this version (solver.solids.MODELS)"
    if model == "dem":
        # the scenes hold coarse parcels (thousands of particles each) on the demo's 2 cm grid,
        # which DEM at W > 1 would turn into spheres larger than a cell; DEM's hard cases need
        # scenes of real particles (left open on issue 10)
        return "dem runs real particles: these scenes' coarse parcels are not DEM scenes"
    if scene.models is not None and model not in scene.models:
        return f"scene {scene.number} is for {', '.join(scene.models)} only"
    plant = rd.load_plant(scene.path)
    missing = [e for e in plant.physics.effects if e not in REGISTRY]
    if missing:
        return f"needs the effects {', '.join(missing)}"
    return None


def _overrides(scene, model):
    return {**scene.overrides, "physics.solids_model": model}


@pytest.mark.parametrize("scene, model", CASES)
def test_hard_scene_plant_passes_validate(scene, model):
    reason = _skip_reason(scene, model)
    if reason:
        pytest.skip(reason)
    sets = [a for k, v in _overrides(scene, model).items() for a in ("--set", f"{k}={v}")]
    r = CliRunner().invoke(app, ["validate", str(scene.path), *sets])
    assert r.exit_code == 0, r.output
    assert "valid" in r.output


@pytest.mark.parametrize("scene, model", CASES)
def test_hard_scene_runs_stable_below_close_pack_with_balances_closed(scene, model, tmp_path):
    reason = _skip_reason(scene, model)
    if reason:
        pytest.skip(reason)
    plant = rd.load_plant(scene.path, _overrides(scene, model))
    s = rd.run(plant, tmp_path / "run", pictures=False, warn=lambda m: None)
    assert "failure" not in s, s.get("failure")
    headline = [s[k] for k in HEADLINE] + [v for b in s["mass_balance"].values() for v in b.values()]
    headline += [s[k] for k in ("gas_temperature_K", "solids_temperature_K") if k in s]
    headline += list(s["energy_balance"].values()) if s.get("energy_balance") else []
    # NaN is written to JSON as null: every headline number, balance term and temperature is a finite number
    assert all(isinstance(v, (int, float)) and math.isfinite(v) for v in headline if not isinstance(v, str)), s
    with open_results(tmp_path / "run" / "results.h5") as f:
        ser = read_series(f)
    t = ser["time_s"]
    assert t[-1] == pytest.approx(plant.numerics.end_time)                 # a finished run
    for name in FINITE_SERIES:
        assert np.all(np.isfinite(ser[name])), name
    eps_cp = plant.physics.mppic.eps_cp
    late = t >= scene.settle_s - 1e-9
    p999 = ser["solids_fraction_p999"][late]
    # MP-PIC holds the grid below close pack; the collision models keep their spheres apart,
    # whose cells (CGPs of 8 mm in 2 cm cells) sample up to the densest packing of spheres
    ceiling = eps_cp if model == "mppic" else DENSEST_PACKING
    assert p999.max() < ceiling + CLOSE_PACK_MARGIN, (float(p999.max()), float(t[late][np.argmax(p999)]))
    mb = s["mass_balance"]
    for k in ("gas", "solids"):
        assert abs(mb[k]["relative_error"]) < MASS_BALANCE_TOL, (k, mb[k])
    for el in ("C", "H", "O", "N"):
        if el in mb:
            assert abs(mb[el]["relative_error"]) < MASS_BALANCE_TOL, (el, mb[el])
    if s.get("energy_balance"):
        assert abs(s["energy_balance"]["relative_error"]) < ENERGY_BALANCE_TOL, s["energy_balance"]
    if scene.plant == "overpacked":        # it did start overpacked, and relaxed within 0.1 s
        assert ser["solids_fraction_p999"][0] > eps_cp + CLOSE_PACK_MARGIN
    if scene.plant == "jet":               # the jet is there
        assert ser["max_gas_speed_m_s"].max() > 40.0
    if scene.plant == "full":              # no room: solids left through the outlet, counted
        assert ser["solids_out_kg"].sum() > 0


# --------------------------------------------------------------------------- refusals
def _refusal(scene_plant, *sets):
    args = ["validate", str(PLANTS / f"{scene_plant}.yaml")]
    for s in sets:
        args += ["--set", s]
    r = CliRunner().invoke(app, args)
    return r.exit_code, r.output + (str(r.exception) if r.exception and not isinstance(r.exception, SystemExit) else "")


def test_validate_refuses_parcels_that_alone_would_overpack_a_cell_naming_the_nearest_valid_value():
    """Scene 3 beyond the stated ratio: a 3 cm parcel in 2 cm cells is 1.5 cells, above
    (6 eps_cp / pi)^(1/3) = 1.046; the nearest valid parcel diameter is 1.046 x 2 cm."""
    code, out = _refusal("cell_sized_parcels", "numerics.parcel_diameter=3 cm")
    limit_mm = (6 * 0.6 / math.pi) ** (1 / 3) * 20
    assert code == 1 and "numerics.parcel_diameter" in out
    assert f"parcel_diameter <= {limit_mm:.4g} mm" in out
    code, out = _refusal("near_empty", "numerics.n_parcels=2")
    assert code == 1 and "numerics.n_parcels" in out and "n_parcels >= " in out
    n_min = int(out.split("n_parcels >= ")[1].split(",")[0].split()[0])
    code, _ = _refusal("near_empty", f"numerics.n_parcels={n_min}")       # the nearest valid value is valid
    assert code == 0
    code, _ = _refusal("near_empty", f"numerics.n_parcels={n_min - 1}")
    assert code == 1


def test_validate_refuses_a_dt_min_that_cannot_keep_the_cfl_limit_of_the_jet():
    """Scene 2 with dt_min 1 ms: 50 m/s through 2 cm cells at cfl 0.5 allows 2e-4 s at most."""
    code, out = _refusal("jet", "numerics.dt_min=1 ms", "numerics.dt_initial=1 ms", "numerics.dt_max=2 ms")
    assert code == 1 and "numerics.dt_min" in out and "use dt_min <= 0.0002 s" in out
    code, _ = _refusal("jet", "numerics.dt_min=0.2 ms", "numerics.dt_initial=0.2 ms")
    assert code == 0


def test_validate_refuses_an_initial_bed_denser_than_sphere_packing_and_warns_above_close_pack():
    code, out = _refusal("overpacked", "initial_bed.solids_fraction=0.8")
    assert code == 1 and "initial_bed.solids_fraction" in out and "use at most 0.7405" in out
    code, out = _refusal("overpacked")
    assert code == 0 and "above close pack" in out

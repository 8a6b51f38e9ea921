"""The industrial FCC regenerator end to end (MP-PIC and CGHS, coke burn-off, cyclone return): slow."""
import math

import pytest

import reactor_designer


def _finite(x):
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite(v) for v in x)
    return not isinstance(x, float) or math.isfinite(x)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["mppic", "cghs", "dem"])
def test_regenerator_60_s_closes_element_balances_within_half_percent_and_energy_within_1_percent(tmp_path, model):
    """60 simulated seconds of fcc_regenerator_industrial at its default (2-core) resolution,
    under MP-PIC, CGHS and DEM with only ``physics.solids_model`` changed (CGPs of W = 1.9e10,
    19 cm spheres in 40 cm cells; under CGHS M5 floors e_cgp at 0.05, with a warning; under
    DEM the template's linear springs, the feed's parcels admitted as they come): no NaN anywhere
    in the summary, C, H, O and N balances closed within 0.5 % and the energy balance within
    1 % over the averaging window, the coke burning (CO2 in the flue gas, carbon on the
    catalyst leaving below the spent catalyst's)."""
    plant = reactor_designer.load_plant("fcc_regenerator_industrial", {"physics.solids_model": model})
    s = reactor_designer.run(plant, tmp_path / "fcc", end_time_s=60.0)
    assert "failure" not in s
    assert _finite(s)
    for el in ("C", "H", "O", "N"):
        assert abs(s["mass_balance"][el]["relative_error"]) < 0.005, el
    assert abs(s["mass_balance"]["solids"]["relative_error"]) < 0.005
    assert abs(s["mass_balance"]["gas"]["relative_error"]) < 0.005
    assert abs(s["energy_balance"]["relative_error"]) < 0.01
    assert s["flue_gas_dry_mole_fractions"]["CO2"] > 0.05
    assert s["carbon_on_regenerated_catalyst_wt_percent"] < 0.9

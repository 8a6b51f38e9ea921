"""Gas property tables from Cantera, checked against independent reference values."""
import numpy as np
import pytest

from reactor_designer import properties


@pytest.fixture(scope="module")
def tables():
    return properties.gas_tables(properties.mole_to_mass({"N2": 0.79, "O2": 0.21}))


def _interp(tables, row, species, T):
    return float(np.interp(T, tables.temperature_K, getattr(tables, row)[tables.index(species)]))


def test_nitrogen_heat_capacity_matches_nist(tables):
    # NIST-JANAF / Chase 1998: cp(N2, 300 K) = 29.124 J/(mol K); 1000 K: 32.698 J/(mol K)
    M = tables.molar_mass_kg_mol[tables.index("N2")]
    assert _interp(tables, "heat_capacity_J_kgK", "N2", 300.0) * M == pytest.approx(29.124, rel=2e-3)
    assert _interp(tables, "heat_capacity_J_kgK", "N2", 1000.0) * M == pytest.approx(32.698, rel=2e-3)


def test_enthalpy_carries_the_heat_of_combustion_of_co(tables):
    # CO + 1/2 O2 -> CO2 at 298.15 K: -282.98 kJ/mol (NIST formation enthalpies -110.53, -393.51)
    def H(s):
        return _interp(tables, "enthalpy_J_kg", s, 298.15) * tables.molar_mass_kg_mol[tables.index(s)]
    assert (H("CO2") - H("CO") - 0.5 * H("O2")) / 1e3 == pytest.approx(-282.98, rel=1e-3)


def test_enthalpy_table_is_the_integral_of_its_heat_capacity(tables):
    T = np.asarray(tables.temperature_K)
    for s in tables.species:
        h = np.asarray(tables.enthalpy_J_kg[tables.index(s)])
        cp = np.asarray(tables.heat_capacity_J_kgK[tables.index(s)])
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (cp[1:] + cp[:-1]) * np.diff(T))])
        assert np.allclose(h - h[0], integral, rtol=2e-4, atol=50.0), s


def test_air_viscosity_and_conductivity_match_reference(tables):
    # Lemmon & Jacobsen (2004) air at 300 K, 1 atm: mu = 18.54 uPa s, k = 26.4 mW/(m K)
    mu = float(np.interp(300.0, tables.temperature_K, tables.viscosity_Pa_s))
    k = float(np.interp(300.0, tables.temperature_K, tables.conductivity_W_mK))
    assert mu == pytest.approx(18.54e-6, rel=0.03)
    assert k == pytest.approx(26.4e-3, rel=0.05)


def test_solid_heat_capacity_of_alumina_from_thermo():
    # NIST-JANAF alpha-Al2O3: cp(300 K) = 79.44 J/(mol K) = 779 J/(kg K)
    assert properties.solid_heat_capacity("alumina", 300.0) == pytest.approx(779.0, rel=0.03)


def test_unknown_chemical_is_refused_by_name():
    with pytest.raises(ValueError, match="unobtainium"):
        properties.solid_heat_capacity("unobtainium", 300.0)


def test_a_species_not_in_the_tables_is_refused_by_name(tables):
    """Asking the tables for a species they lack raises the scene's own error naming it and
    the species they have (it raised a NameError before: the error class was not imported)."""
    from solver.scene_checks import SceneError
    with pytest.raises(SceneError, match="'XYZ'.*N2"):
        tables.index("XYZ")

"""Gas properties for building a Scene: molar mass, density and viscosity of a composition.

From Cantera's ``gri30.yaml`` (NASA polynomials; mixture-averaged transport), which holds
the whole gas set (O2, N2, CO, CO2, H2O, H2, CH4, AR). Results are cached: a plant asks for
the same few states many times. All SI: kg/mol, kg/m^3, Pa s, K, Pa.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Mapping

__all__ = ["R_GAS", "GAS_SPECIES", "mass_fractions_of", "mole_to_mass", "molar_mass", "density", "viscosity",
           "gas_tables", "solid_heat_capacity"]

#: the gas set every reactor scene carries (physics.md section 1), in table order
GAS_SPECIES = ("O2", "N2", "CO", "CO2", "H2O", "H2", "CH4")

R_GAS = 8.314462618  # J/(mol K)


@lru_cache(maxsize=1)
def _solution():
    import cantera as ct
    return ct.Solution("gri30.yaml")


@lru_cache(maxsize=None)
def _species_molar_mass(name: str) -> float:
    gas = _solution()
    return float(gas.molecular_weights[gas.species_index(name)]) / 1000.0


def _key(fr: Mapping[str, float]) -> tuple:
    return tuple(sorted((k, float(v)) for k, v in fr.items() if v > 0))


def mole_to_mass(mole_fractions: Mapping[str, float]) -> dict[str, float]:
    """Mole fractions -> mass fractions (summing to 1)."""
    w = {k: float(x) * _species_molar_mass(k) for k, x in mole_fractions.items()}
    total = sum(w.values())
    return {k: v / total for k, v in w.items()}


def mass_fractions_of(comp) -> dict[str, float]:
    """Mass fractions of a schema GasComposition (given as mass or mole fractions)."""
    if comp.mass_fractions is not None:
        total = sum(comp.mass_fractions.values())
        return {k: float(v) / total for k, v in comp.mass_fractions.items()}
    return mole_to_mass(comp.mole_fractions)


def molar_mass(mass_fractions: Mapping[str, float]) -> float:
    """Mean molar mass (kg/mol) of a mixture given by mass fractions."""
    return _molar_mass(_key(mass_fractions))


@lru_cache(maxsize=None)
def _molar_mass(key: tuple) -> float:
    total = sum(y for _, y in key)
    return total / sum(y / _species_molar_mass(k) for k, y in key)


def density(mass_fractions: Mapping[str, float], temperature_K: float, pressure_Pa: float) -> float:
    """Ideal-gas density p M / (R T) in kg/m^3."""
    return pressure_Pa * molar_mass(mass_fractions) / (R_GAS * temperature_K)


def viscosity(mass_fractions: Mapping[str, float], temperature_K: float, pressure_Pa: float = 101325.0) -> float:
    """Mixture-averaged dynamic viscosity (Pa s) from Cantera gri30."""
    return _viscosity(_key(mass_fractions), float(temperature_K), float(pressure_Pa))


@lru_cache(maxsize=1024)
def _viscosity(key: tuple, T: float, P: float) -> float:
    gas = _solution()
    gas.TPY = T, P, dict(key)
    return float(gas.viscosity)


def gas_tables(mass_fractions: Mapping[str, float], pressure_Pa: float = 101325.0,
               T_min_K: float = 250.0, T_max_K: float = 2500.0, step_K: float = 5.0, species=GAS_SPECIES):
    """``solver.scene.GasTables`` from Cantera's gri30 data, on a uniform temperature grid.

    Per species: total enthalpy (J/kg; formation included, reference 298.15 K, 1 bar, from
    the NASA 7-coefficient polynomials of gri30, valid 200-3500 K) and cp (J/(kg K)).
    Mixture-averaged viscosity and thermal conductivity of the given reference composition
    (transport depends far less on composition than on temperature; the scene's reference
    composition is used at every composition). Linear interpolation on the default 5 K grid
    reproduces h to about 1 J/kg and cp to 0.01 %.
    """
    return _gas_tables(_key(mass_fractions), float(pressure_Pa), float(T_min_K), float(T_max_K), float(step_K),
                       tuple(species))


@lru_cache(maxsize=16)
def _gas_tables(key, pressure_Pa, T_min_K, T_max_K, step_K, species):
    import numpy as np
    from solver.scene import GasTables

    if not (200.0 <= T_min_K < T_max_K <= 3500.0):
        raise ValueError(f"gas tables: temperature range {T_min_K}-{T_max_K} K must lie within 200-3500 K "
                         "(the range of gri30's NASA polynomials)")
    n = int(round((T_max_K - T_min_K) / step_K)) + 1
    T = np.linspace(T_min_K, T_max_K, n)
    gas = _solution()
    h_rows, cp_rows, M = [], [], []
    for sp in species:
        thermo = gas.species(gas.species_index(sp)).thermo
        m = _species_molar_mass(sp)
        M.append(m)
        # Cantera's species thermo works per kmol
        h_rows.append(tuple(float(thermo.h(t)) / 1000.0 / m for t in T))
        cp_rows.append(tuple(float(thermo.cp(t)) / 1000.0 / m for t in T))
    mu, k = [], []
    for t in T:
        gas.TPY = float(t), float(pressure_Pa), dict(key)
        mu.append(float(gas.viscosity))
        k.append(float(gas.thermal_conductivity))
    return GasTables(species=tuple(species), molar_mass_kg_mol=tuple(M), temperature_K=tuple(float(t) for t in T),
                     enthalpy_J_kg=tuple(h_rows), heat_capacity_J_kgK=tuple(cp_rows),
                     viscosity_Pa_s=tuple(mu), conductivity_W_mK=tuple(k))


#: solids whose heat capacity ``thermo`` knows, by the names a plant may give
_KNOWN_SOLIDS = {"alumina": "aluminium oxide", "silica": "silicon dioxide", "sand": "silicon dioxide",
                 "quartz": "silicon dioxide", "glass": "silicon dioxide"}


def solid_heat_capacity(chemical: str, temperature_K: float) -> float:
    """Solid heat capacity (J/(kg K)) of a known chemical at a temperature, from ``thermo``.

    ``chemical``: a name ``thermo`` resolves (CAS number, formula or name) or one of
    ``alumina``, ``silica``, ``sand``, ``quartz``, ``glass`` (taken as SiO2). Raises ValueError
    naming the chemical when ``thermo`` knows no solid heat capacity for it.
    """
    from thermo import Chemical

    name = _KNOWN_SOLIDS.get(chemical.lower(), chemical)
    try:
        c = Chemical(name, T=float(temperature_K))
        cp = c.Cps
    except Exception as exc:   # thermo raises several kinds for an unknown name
        raise ValueError(f"heat capacity: thermo knows no chemical {chemical!r} ({exc})") from None
    if cp is None or not cp > 0:
        raise ValueError(f"heat capacity: thermo has no solid heat capacity for {chemical!r} at {temperature_K} K; "
                         "give heat_capacity in the plant")
    return float(cp)

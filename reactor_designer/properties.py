"""Gas properties for building a Scene: molar mass, density and viscosity of a composition.

From Cantera's ``gri30.yaml`` (NASA polynomials; mixture-averaged transport), which holds
the whole gas set (O2, N2, CO, CO2, H2O, H2, CH4, AR). Results are cached: a plant asks for
the same few states many times. All SI: kg/mol, kg/m^3, Pa s, K, Pa.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Mapping

__all__ = ["R_GAS", "mass_fractions_of", "mole_to_mass", "molar_mass", "density", "viscosity"]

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

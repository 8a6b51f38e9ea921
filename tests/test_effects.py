"""Effects: a scene allocates and compiles only what it lists."""
import pytest
import taichi as ti

from scenes import box_scene
from solver import effects
from solver.model import Model
from solver.scene import InitialBed, Numerics, Physics, SceneError, SolidsMaterial


def small_bed(effect_names=()):
    return box_scene((0.02, 0.02, 0.04), (2, 2, 4), physics=Physics(effects=tuple(effect_names)),
                     materials=(SolidsMaterial("glass", 2500.0, (300e-6,)),),
                     initial_beds=(InitialBed("glass", 0.0, 0.02, 0.5),), numerics=Numerics(n_parcels=50))


def test_cold_scene_allocates_no_temperature_or_species_field():
    m = Model(small_bed())
    names = set(m.fields)
    assert names == set(effects.BASE_FIELDS)
    assert not any("temperature" in n or "species" in n or "mass_fraction" in n for n in names)
    # nor does any Taichi field of the model carry a temperature or species name
    owners = [m.gas, m.interphase, m.parcels, m.solids]
    attrs = {a for o in owners for a, v in vars(o).items() if isinstance(v, (ti.Field, ti.MatrixField, list))}
    assert not any(k in a.lower() for a in attrs for k in ("temp", "species", "enthalpy", "_y_"))
    assert m.effects == []
    # nor the gas tables, the variable equation of state or the scalar-transport fluxes
    assert m.gas_thermo is None and m.gas.RT is None and not m.gas.variable_eos
    assert m.gas_solver.flux_record is None and m.parcels.scalars == {}


@pytest.mark.parametrize("name", ["coke_combustion", "drying", "gas_reactions"])
def test_effect_not_yet_available_is_refused_before_allocation(name):
    with pytest.raises(SceneError, match=name):
        effects.check_effects((name,))
    with pytest.raises(SceneError, match="physics.effects"):
        Model(small_bed((name,)))


def test_unknown_effect_is_refused_with_the_known_names():
    with pytest.raises(SceneError, match="known"):
        effects.check_effects(("warp_drive",))


def test_effect_inputs_are_checked_before_anything_compiles():
    class Reads(effects.Effect):
        name = "test_reader"
        reads = ("gas.temperature",)
    effects.register(Reads)
    try:
        with pytest.raises(SceneError, match="gas.temperature"):
            effects.check_effects(("test_reader",))
    finally:
        effects.REGISTRY.pop("test_reader")

"""Every shipped template and plant validates cleanly and says where its numbers come from."""
import math

import pytest

import reactor_designer as rd
from reactor_designer.checks import bed_mass, parcel_weight
from reactor_designer.templates import PLANTS_DIR, TEMPLATES_DIR

TEMPLATES = sorted(p.stem for p in TEMPLATES_DIR.glob("*.yaml"))
PLANTS = sorted(p.stem for p in PLANTS_DIR.glob("*.yaml"))


def test_the_templates_and_plants_of_the_issue_exist():
    assert set(TEMPLATES) >= {"fcc_regenerator", "bubbling_bed", "gasifier", "vortex_unit"}
    assert set(PLANTS) >= {"fcc_regenerator_industrial", "gasifier_rapagna60", "bubbling_bed_pseudo2d",
                           "alumina_bed", "vortex_unit_gsvu80", "demo"}


@pytest.mark.parametrize("name", TEMPLATES + PLANTS)
def test_every_template_and_plant_validates_without_warnings(name):
    plant = rd.load_plant(name)
    assert plant.name == name
    assert plant.warnings == []
    assert plant.description and "\n" not in plant.description


@pytest.mark.parametrize("name", PLANTS)
def test_every_concrete_plant_extends_a_template_and_cites_its_sources(name):
    plant = rd.load_plant(name)
    assert plant.extends in TEMPLATES
    assert plant.sources, "a concrete plant says where its numbers come from"
    assert all(s.ref and s.covers for s in plant.sources)
    bases = {s.basis for s in plant.sources}
    assert bases & {"representative", "assumed"}, "says which numbers are representative or assumed"


def test_list_shows_every_template_and_plant_with_kind_and_description():
    rows = {r["name"]: r for r in rd.list_plants()}
    assert set(rows) == set(TEMPLATES) | set(PLANTS)
    assert all(r["error"] is None and r["kind"] != "?" and r["description"] for r in rows.values())


def test_fcc_plant_takes_its_air_as_a_mass_flow_and_returns_cyclone_solids_by_default():
    p = rd.load_plant("fcc_regenerator_industrial")
    air = p.gas_inlet("air_grid")
    assert air.flow_key == "mass_flow" and air.mass_flow == pytest.approx(3.17)
    assert air.mass_fractions == {"O2": 0.2320, "CO2": 0.0005, "CO": 0.0, "H2O": 0.0, "N2": 0.7675}
    cyclone = next(s for s in p.solids_outlets if s.mode == "cyclone_return")
    assert cyclone.enabled and cyclone.return_to[2] == pytest.approx(2.5)
    spent = p.solids_inlets[0]
    assert spent.mass_flow == pytest.approx(22.7) and spent.temperature == pytest.approx(753.0)
    assert spent.composition == {"C": 0.009, "H": 0.00072}


def test_fcc_declared_pressures_match_the_inventory_weight_per_area():
    p = rd.load_plant("fcc_regenerator_industrial")
    weight_pa = bed_mass(p) * 9.80665 / (math.pi * 2.9 ** 2 / 4)
    dp = p.gas_inlet("air_grid").pressure - p.outlets[0].pressure
    assert dp == pytest.approx(20e3)
    assert abs(dp - weight_pa) < 0.02 * weight_pa


def test_fcc_vessel_is_the_representative_stack_of_physics_section_7():
    stack = [(s.shape, z0, z1) for s, z0, z1 in rd.load_plant("fcc_regenerator_industrial").vessel.stack]
    assert stack == [("cylinder", 0.0, 8.0), ("cone", 8.0, 10.0), ("cylinder", 10.0, 20.0)]


def test_fcc_level_control_is_one_override_away():
    p = rd.load_plant("fcc_regenerator_industrial", {"solids_outlets.regenerated_catalyst.mode": "level_control"})
    assert p.solids_outlets[0].mode == "level_control"


def test_gasifier_slice_is_one_cell_deep_with_per_slice_flows():
    p = rd.load_plant("gasifier_rapagna60")
    assert p.numerics.cell_size == pytest.approx((5e-3, 1.1e-3, 5e-3))
    assert p.gas_inlets[0].mass_flow == pytest.approx(4.1665e-5)
    assert p.solids_inlets[0].mass_flow == pytest.approx(30e-3 / 3600, rel=1e-3)
    assert p.initial_bed.changing_inventory
    assert p.vessel.walls.thermal == "fixed_temperature" and p.vessel.walls.temperature == pytest.approx(1043)
    assert p.physics.mppic.eps_cp == pytest.approx(0.61) and p.physics.mppic.P_s == pytest.approx(10.0)


def test_gasifier_sand_bed_holds_about_7000_grains():
    p = rd.load_plant("gasifier_rapagna60")
    grains = bed_mass(p) / (2640 * math.pi / 6 * 1e-3 ** 3)
    assert 6500 < grains < 7500


def test_pseudo2d_bed_holds_9240_seeds_one_per_parcel():
    p = rd.load_plant("bubbling_bed_pseudo2d")
    seeds = bed_mass(p) / (1000 * math.pi / 6 * 1.2e-3 ** 3)
    assert seeds == pytest.approx(9240, rel=0.01)
    assert parcel_weight(p) == 1


def test_alumina_bed_has_close_pack_at_its_packed_solids_fraction():
    p = rd.load_plant("alumina_bed")
    assert p.physics.mppic.eps_cp == pytest.approx(0.37)
    assert p.initial_bed.solids_fraction < 0.37
    assert [m.name for m in p.materials] == ["alumina"] and p.material("alumina").sphericity == pytest.approx(0.679)
    n_parcels = bed_mass(p) / 3387 / (math.pi / 6 * 2.16e-3 ** 3)   # parcels of 2.16 mm: about 1e5
    assert n_parcels == pytest.approx(1e5, rel=0.15)


def test_vortex_unit_loading_is_60513_aluminium_spheres():
    p = rd.load_plant("vortex_unit_gsvu80")
    spheres = bed_mass(p) / (2700 * math.pi / 6 * 500e-6 ** 3)
    assert spheres == pytest.approx(60513, rel=0.01)
    slots = p.gas_inlets[0]
    assert slots.location.count == 8 and slots.normal_flow == pytest.approx(40 / 3600)


def test_demo_is_a_small_bubbling_bed_of_geldart_b_powder():
    p = rd.load_plant("demo")
    m = p.materials[0]
    d = m.size.mono
    assert 0.35e-3 <= d <= 0.65e-3 and m.density == pytest.approx(2500)
    # Wen & Yu (1966) minimum fluidization velocity
    rho_g, mu_g, g = 1.2, 1.8e-5, 9.81
    ar = d ** 3 * rho_g * (m.density - rho_g) * g / mu_g ** 2
    u_mf = (math.sqrt(33.7 ** 2 + 0.0408 * ar) - 33.7) * mu_g / (rho_g * d)
    assert 2.0 <= p.gas_inlets[0].superficial_velocity / u_mf <= 3.0
    assert 20_000 <= p.numerics.n_parcels <= 40_000
    assert p.numerics.end_time == pytest.approx(2.0) and p.numerics.averaging_start == pytest.approx(1.0)
    assert 0.55 <= p.initial_bed.solids_fraction <= 0.58


def test_fcc_bed_given_by_mass_seeds_exactly_13_5_t_on_a_coarse_grid():
    """The regenerator's bed is given as 13.5 t: the parcels seeded on the stair-step vessel
    of 0.25 m cells hold that mass (not the solids fraction times the gas cells' volume)."""
    import numpy as np

    from solver.grid import build_geometry
    from solver.parcels.seeding import bed_volume_m3, seed_initial_beds
    scene = rd.build_scene(rd.load_plant("fcc_regenerator_industrial",
                                         {"numerics.cell_size": "0.25 m", "numerics.n_parcels": 4000,
                                          "physics.solids_model": "mppic", "physics.effects": []}))
    geometry = build_geometry(scene)
    seed = seed_initial_beds(scene, geometry, np.random.default_rng(0))
    bed = scene.initial_beds[0]
    parcels_kg = float(np.sum(seed["w"] * seed["rho"] * math.pi / 6.0 * seed["d"] ** 3))
    assert parcels_kg == pytest.approx(13500.0, rel=1e-9)
    # the stair-step vessel's volume there differs from the smooth one's: a fraction-based
    # seed would have missed the given mass
    assert abs(bed.solids_fraction * bed_volume_m3(geometry, bed) * 1500.0 - 13500.0) > 100.0

"""Plant -> solver.Scene: geometry, grid, flows and parts in SI."""
import math

import pytest

import reactor_designer as rd
import reactor_designer.build  # noqa: F401
from reactor_designer import properties
from reactor_designer.templates import PLANTS_DIR, TEMPLATES_DIR
from solver import scene as sc

ALL = sorted(p.stem for p in [*PLANTS_DIR.glob("*.yaml"), *TEMPLATES_DIR.glob("*.yaml")])


@pytest.mark.parametrize("name", ALL)
def test_every_plant_builds_a_scene(name):
    s = rd.build_scene(rd.load_plant(name))
    assert isinstance(s, sc.Scene) and s.name == name
    g = s.grid
    for axis in range(3):
        assert g.origin[axis] + g.shape[axis] * g.cell_size[axis] >= (g.upper[axis] - 1e-12)
    assert s.vessel.z_bottom == pytest.approx(g.origin[2])


def test_box_vessel_is_covered_exactly_by_whole_cells():
    s = rd.build_scene(rd.load_plant("demo"))
    assert s.grid.shape == (10, 10, 30)
    assert s.grid.origin == pytest.approx((-0.05, -0.05, 0.0))
    box = s.vessel.sections[0]
    assert box.lower == pytest.approx((-0.05, -0.05, 0.0)) and box.upper == pytest.approx((0.05, 0.05, 0.3))


def test_cells_per_axis_give_the_study_grid():
    s = rd.build_scene(rd.load_plant("bubbling_bed_pseudo2d"))
    assert s.grid.shape == (12, 3, 24)
    assert s.grid.upper == pytest.approx((0.022, 0.005, 0.1332))


def test_quasi_2d_gasifier_is_one_cell_deep():
    s = rd.build_scene(rd.load_plant("gasifier_rapagna60"))
    assert s.grid.shape == (12, 1, 150)


def test_stacked_sections_become_solver_shapes_from_z_zero():
    s = rd.build_scene(rd.load_plant("fcc_regenerator_industrial"))
    cyl, cone, top = s.vessel.sections
    assert isinstance(cyl, sc.Cylinder) and cyl.radius == pytest.approx(1.45) and cyl.z_top == pytest.approx(8)
    assert isinstance(cone, sc.Cone) and (cone.r_bottom, cone.r_top) == pytest.approx((1.45, 2.0))
    assert isinstance(top, sc.Cylinder) and top.z_top == pytest.approx(20)
    assert s.grid.shape == (10, 10, 50)                      # the default 0.4 m cells
    fine = rd.build_scene(rd.load_plant("fcc_regenerator_industrial", {"numerics.cell_size": "10 cm",
                                                                       "numerics.n_parcels": 1500000}))
    assert fine.grid.shape == (40, 40, 200)                  # the documented overnight resolution


def test_superficial_velocity_becomes_mass_flow_at_inlet_density():
    p = rd.load_plant("demo")
    s = rd.build_scene(p)
    inlet = s.gas_inlets[0]
    Y = inlet.mass_fractions
    rho = 102.54e3 * properties.molar_mass(Y) / (properties.R_GAS * 293.15)
    assert inlet.mass_flow_kg_s == pytest.approx(0.45 * 0.01 * rho)
    assert inlet.location.axis == 2 and inlet.location.side == -1 and inlet.location.shape == "all"


def test_normal_flow_becomes_mass_flow_at_normal_density_split_over_slots():
    s = rd.build_scene(rd.load_plant("vortex_unit_gsvu80"))
    slots = [g for g in s.gas_inlets if g.name.startswith("slots_")]
    assert len(slots) == 8
    rho_n = 101325 * properties.molar_mass(slots[0].mass_fractions) / (properties.R_GAS * 273.15)
    assert sum(g.mass_flow_kg_s for g in slots) == pytest.approx(40 / 3600 * rho_n)
    assert rho_n == pytest.approx(1.29, abs=0.01)
    for g in slots:  # each slot sits on the cylinder wall at mid height
        x, y, z = g.location.center
        assert math.hypot(x, y) == pytest.approx(0.04) and z == pytest.approx(0.0075)


def test_wall_ports_face_the_axis_nearest_their_azimuth():
    s = rd.build_scene(rd.load_plant("fcc_regenerator_industrial"))
    spent = next(i for i in s.solids_inlets if i.name == "spent_catalyst")
    assert (spent.location.axis, spent.location.side) == (0, 1)
    assert spent.location.center == pytest.approx((1.45, 0.0, 3.0)) and spent.location.radius == pytest.approx(0.3)
    regen = next(o for o in s.solids_outlets if o.name == "regenerated_catalyst")
    assert (regen.location.axis, regen.location.side) == (0, -1)
    flue = s.outlets[0]
    assert (flue.location.axis, flue.location.side, flue.location.shape) == (2, 1, "disc")
    assert flue.pressure_Pa == pytest.approx(140e3)


def test_mole_fractions_become_mass_fractions():
    s = rd.build_scene(rd.load_plant("demo"))
    Y = s.gas_inlets[0].mass_fractions
    assert sum(Y.values()) == pytest.approx(1.0)
    assert Y["O2"] == pytest.approx(0.233, abs=1e-3)


def test_lognormal_sizes_become_mass_bins_around_d50():
    s = rd.build_scene(rd.load_plant("fcc_regenerator_industrial"))
    m = s.materials[0]
    assert len(m.diameters_m) == 8 and sum(m.mass_fractions) == pytest.approx(1.0)
    median = math.exp(sum(f * math.log(d) for d, f in zip(m.diameters_m, m.mass_fractions)))
    assert median == pytest.approx(70e-6, rel=0.01)


def test_initial_bed_mass_becomes_a_height():
    s = rd.build_scene(rd.load_plant("fcc_regenerator_industrial"))
    bed = s.initial_beds[0]
    area = math.pi * 1.45 ** 2
    assert (bed.z_top_m - bed.z_bottom_m) == pytest.approx(13500 / (1500 * 0.333 * area))


def test_gas_properties_come_from_cantera_at_bed_conditions():
    s = rd.build_scene(rd.load_plant("demo"))
    assert s.gas.viscosity_Pa_s == pytest.approx(1.8e-5, rel=0.03)
    assert s.gas.molar_mass_kg_mol == pytest.approx(0.02885, rel=1e-3)
    s2 = rd.build_scene(rd.load_plant("bubbling_bed_pseudo2d"))
    assert s2.gas.viscosity_Pa_s == pytest.approx(1.8e-5)  # the plant's override


def test_parcel_diameter_becomes_a_parcel_weight():
    s = rd.build_scene(rd.load_plant("alumina_bed"))
    assert s.numerics.parcel_weight > 1e4


def test_physics_and_numerics_carry_over_in_si():
    s = rd.build_scene(rd.load_plant("gasifier_rapagna60"))
    assert s.physics.solids_model == "mppic" and s.physics.drag.model == "gidaspow"
    assert s.physics.mppic.P_s_Pa == pytest.approx(10.0) and s.physics.mppic.eps_cp == pytest.approx(0.61)
    assert s.physics.gravity == pytest.approx((0, 0, -9.80665))
    assert s.numerics.end_time_s == pytest.approx(20.0) and s.numerics.dt_min_s == pytest.approx(1e-6)


def test_disabled_items_are_left_out_of_the_scene():
    p = rd.load_plant("fcc_regenerator_industrial", {"solids_outlets.cyclones.enabled": "false"})
    assert [o.name for o in rd.build_scene(p).solids_outlets] == ["regenerated_catalyst"]


def test_scene_extras_carry_what_the_scene_has_no_field_for():
    extras = rd.build.scene_extras(rd.load_plant("vortex_unit_gsvu80"))
    assert extras["dem"]["contact"] == "hertz" and extras["dem"]["youngs_modulus"] == pytest.approx(5e6)
    assert extras["gas_inlet_jets"]["slots"]["angle_to_tangent_rad"] == pytest.approx(math.radians(10))
    fcc = rd.build.scene_extras(rd.load_plant("fcc_regenerator_industrial",
                                              {"solids_outlets.regenerated_catalyst.mode": "level_control"}))
    assert fcc["level_control_target_kg"] == {"regenerated_catalyst": pytest.approx(13500)}
    assert fcc["kinetics"]["coke_carbon_burn"]["T_a_K"] == 18889
    assert fcc["initial_bed_composition"]["C"] == pytest.approx(5e-4)

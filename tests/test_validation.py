"""Validation: PlantError problems, merge rules, cross-checks, and random mutations of the
shipped plant files that must never end in a traceback."""
import copy
import math
import re

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reactor_designer as rd
from reactor_designer.templates import PLANTS_DIR, TEMPLATES_DIR, Problem, plant_from_dict

FILES = sorted([*PLANTS_DIR.glob("*.yaml"), *TEMPLATES_DIR.glob("*.yaml")])


def problems(name, overrides=None):
    with pytest.raises(rd.PlantError) as exc:
        rd.load_plant(name, overrides or {})
    return exc.value.problems


def test_plant_error_carries_file_path_value_and_why():
    (p,) = problems("demo", {"gas_inlets.air_grid.temperature": "-20 K"})
    assert isinstance(p, Problem)
    assert (p.file, p.path, p.value, p.why) == ("--set", "gas_inlets.air_grid.temperature", "-20 K",
                                                 "is below absolute zero")


def test_every_problem_is_reported_not_just_the_first():
    ps = problems("demo", {"outlets.top.pressure": "5 m", "numerics.seed": -1})
    assert {p.path for p in ps} == {"outlets.top.pressure", "numerics.seed"}


def test_values_are_si_after_loading():
    p = rd.load_plant("fcc_regenerator_industrial")
    assert p.solids_inlets[0].temperature == pytest.approx(753.0)
    assert p.outlets[0].pressure == pytest.approx(140e3)
    assert p.materials[0].size.lognormal.d50 == pytest.approx(70e-6)
    assert p.initial_bed.mass == pytest.approx(13500.0)
    assert p.materials[0].heat_capacity == pytest.approx(1100.0)


def test_loaded_plant_keeps_raw_dict_source_and_overrides():
    p = rd.load_plant("demo", {"numerics.seed": "7"})
    assert p.raw["numerics"]["seed"] == 7 and p.numerics.seed == 7
    assert p.source.name == "demo.yaml" and p.overrides == {"numerics.seed": "7"}


@pytest.mark.parametrize("total, ok", [(1 + 5e-7, True), (1 - 5e-7, True), (1 + 2e-6, False), (0.99, False)])
def test_fractions_must_sum_to_one_within_1e_6(total, ok):
    o = {"gas_inlets.air_grid.mass_fractions": {"N2": 0.767, "O2": total - 0.767}}
    if ok:
        rd.load_plant("demo", o)
    else:
        assert "sum to" in problems("demo", o)[0].why


def test_override_values_parse_as_yaml():
    p = rd.load_plant("demo", {"physics.effects": "[heat_transfer]", "gas_inlets.air_grid.enabled": "true"})
    assert p.physics.effects == ["heat_transfer"]


def test_drag_shorthand_is_a_model_name():
    assert rd.load_plant("demo", {"physics.drag": "bvk"}).physics.drag.model == "bvk"


def test_override_of_unknown_list_item_names_the_items_there():
    (p,) = problems("demo", {"gas_inlets.nozzle.temperature": "300 K"})
    assert p.path == "gas_inlets.nozzle" and "air_grid" in p.why


def test_override_of_one_alternative_drops_the_others():
    p = rd.load_plant("demo", {"gas_inlets.air_grid.mass_flow": "0.005 kg/s"})
    g = p.gas_inlets[0]
    assert g.mass_flow == pytest.approx(0.005) and g.superficial_velocity is None


def test_plant_flow_replaces_template_flow_when_extending():
    p = rd.load_plant("gasifier_rapagna60")
    assert p.gas_inlets[0].flow_key == "mass_flow"


def test_a_composition_is_replaced_whole_not_merged():
    p = rd.load_plant("demo", {"gas_inlets.air_grid.mole_fractions": "{N2: 1.0}"})
    assert p.gas_inlets[0].mole_fractions == {"N2": 1.0}


def test_changing_a_section_shape_replaces_the_section(tmp_path):
    f = tmp_path / "tall.yaml"
    f.write_text("extends: demo\nname: tall\nvessel:\n  sections:\n"
                 "    - {name: column, shape: cylinder, diameter: 0.1 m, height: 0.4 m}\n")
    p = rd.load_plant(str(f))
    assert p.vessel.sections[0].shape == "cylinder" and p.vessel.sections[0].width is None


def test_remove_drops_an_inherited_named_item(tmp_path):
    f = tmp_path / "x.yaml"
    f.write_text("extends: fcc_regenerator_industrial\nname: x\nsolids_outlets:\n  - {name: cyclones, remove: true}\n")
    assert [s.name for s in rd.load_plant(str(f)).solids_outlets] == ["regenerated_catalyst"]


def test_a_bad_value_inherited_from_a_template_names_the_template(tmp_path):
    (tmp_path / "base.yaml").write_text((TEMPLATES_DIR / "bubbling_bed.yaml").read_text().replace(
        "temperature: 20 degC\n    mole", "temperature: -20 K\n    mole"))
    (tmp_path / "child.yaml").write_text("extends: base\nname: child\n")
    ps = problems(str(tmp_path / "child.yaml"))
    assert [(p.file.endswith("base.yaml"), p.path) for p in ps] == [(True, "gas_inlets.air_grid.temperature")]


def test_plain_numbers_for_dimensional_fields_ask_for_a_unit():
    (p,) = problems("demo", {"outlets.top.pressure": 101325})
    assert p.path == "outlets.top.pressure" and "needs a unit" in p.why


def test_unknown_species_is_named():
    (p,) = problems("demo", {"gas_inlets.air_grid.mole_fractions": {"N2": 0.79, "Argon": 0.21}})
    assert "'Argon' is not a known species" in p.why


def test_solids_feed_without_withdrawal_is_an_error_unless_inventory_changes():
    (p,) = problems("fcc_regenerator_industrial", {"solids_outlets.regenerated_catalyst.enabled": False})
    assert p.path == "solids_inlets.spent_catalyst.mass_flow" and "no withdrawal" in p.why
    rd.load_plant("fcc_regenerator_industrial", {"solids_outlets.regenerated_catalyst.enabled": False,
                                                 "initial_bed.changing_inventory": True})


def test_withdrawal_without_feed_is_an_error():
    (p,) = problems("fcc_regenerator_industrial", {"solids_inlets.spent_catalyst.enabled": False})
    assert p.path == "solids_outlets.regenerated_catalyst.mode" and "no solids inflow" in p.why


def test_unbalanced_solids_flows_warn():
    p = rd.load_plant("fcc_regenerator_industrial", {"solids_outlets.regenerated_catalyst.mass_flow": "20 kg/s"})
    assert any("differ by more than 1 %" in w for w in p.warnings)


def test_declared_pressures_off_the_bed_weight_by_more_than_20_percent_warn():
    ok = rd.load_plant("fcc_regenerator_industrial", {"gas_inlets.air_grid.pressure": "163 kPa"})
    assert ok.warnings == []
    bad = rd.load_plant("fcc_regenerator_industrial", {"gas_inlets.air_grid.pressure": "150 kPa"})
    assert len(bad.warnings) == 1 and "gas_inlets.air_grid.pressure" in bad.warnings[0]


def test_parcel_larger_than_a_cell_warns():
    # 8500 beads of 0.5 mm: a 10.2 mm sphere in 10 mm cells, below the refusal ratio 1.046
    p = rd.load_plant("demo", {"numerics.parcel_weight": 8500})
    assert any("larger than the smallest cell" in w for w in p.warnings)


def test_parcel_that_alone_would_overpack_a_cell_is_refused_with_the_nearest_valid_weight():
    # 1e6 beads of 0.5 mm: a 50 mm sphere in 10 mm cells; (6 x 0.6 / pi)^(1/3) = 1.046 cells at most,
    # so at most (1.046 x 10 / 0.5)^3 = 9.16e3 beads per parcel
    (p,) = problems("demo", {"numerics.parcel_weight": 1e6})
    limit = ((6 * 0.6 / math.pi) ** (1 / 3) * 10 / 0.5) ** 3
    assert p.path == "numerics.parcel_weight" and "overpack a cell" in p.why
    assert f"parcel_weight <= {limit:.4g}" in p.why
    assert rd.load_plant("demo", {"numerics.parcel_weight": limit * 0.999})


def test_more_parcels_than_particles_is_an_error():
    (p,) = problems("demo", {"numerics.n_parcels": 10 ** 8})
    assert p.path == "numerics.n_parcels" and "fewer than one" in p.why


def test_wall_port_must_lie_on_the_vessel():
    (p,) = problems("fcc_regenerator_industrial", {"solids_inlets.spent_catalyst.location.z": "25 m"})
    assert p.path == "solids_inlets.spent_catalyst.location.z" and "outside the vessel" in p.why


def test_port_wider_than_the_wall_is_an_error():
    (p,) = problems("gasifier_rapagna60", {"solids_inlets.biomass_feed.location.width": "2 mm"})
    assert "does not fit" in p.why


def test_cyclone_return_point_must_lie_inside_the_vessel():
    (p,) = problems("fcc_regenerator_industrial", {"solids_outlets.cyclones.return_to": ["1.6 m", "0 m", "2.5 m"]})
    assert p.path == "solids_outlets.cyclones.return_to"


def test_initial_bed_from_mass_must_fit():
    (p,) = problems("demo", {"initial_bed.mass": "100 kg"})
    assert p.path == "initial_bed.mass"


def test_unused_material_warns():
    p = rd.load_plant("fcc_regenerator_industrial", {"materials": [{"name": "spare", "density": "1 kg/m^3",
                                                                     "size": "1 mm"}]})
    assert any("materials.spare" in w for w in p.warnings)


def test_schema_drag_models_are_the_solvers():
    drag = pytest.importorskip("solver.drag")
    from reactor_designer.schema import DRAG_MODELS
    assert set(DRAG_MODELS) == set(drag.MODELS)


def test_schema_effects_are_the_solvers():
    effects = pytest.importorskip("solver.effects")
    from reactor_designer.schema import EFFECTS
    assert set(EFFECTS) == set(effects.REGISTRY) | set(getattr(effects, "PLANNED", {}))


# --------------------------------------------------------------------------- mutations
UNITS = ["m", "kg", "s", "K", "degC", "Pa", "kPa", "barg", "m/s", "kg/s", "Nm3/h", "um", "t/h", "kg/m^3",
         "delta_degC", "J/(kg*K)", "", "furlong", "m)"]
NUM_UNIT = re.compile(r"^\s*([+-]?[\d.]+(?:[eE][+-]?\d+)?)\s*(.*)$")


def _nodes(obj, out=None):
    """Every (container, key) pair in a nested dict/list."""
    out = [] if out is None else out
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.append((obj, k))
            _nodes(v, out)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out.append((obj, i))
            _nodes(v, out)
    return out


def _mutate(draw, raw):
    nodes = _nodes(raw)
    if not nodes:
        return
    parent, key = draw(st.sampled_from(nodes))
    value = parent[key]
    op = draw(st.sampled_from(["drop", "swap_unit", "negate", "unknown_key", "retype", "scale"]))
    if op == "drop":
        del parent[key]
    elif op == "swap_unit" and isinstance(value, str) and NUM_UNIT.match(value):
        parent[key] = f"{NUM_UNIT.match(value).group(1)} {draw(st.sampled_from(UNITS))}".strip()
    elif op == "negate":
        if isinstance(value, bool):
            parent[key] = not value
        elif isinstance(value, (int, float)):
            parent[key] = -value
        elif isinstance(value, str) and NUM_UNIT.match(value):
            parent[key] = value[1:] if value.startswith("-") else "-" + value
    elif op == "unknown_key":
        target = value if isinstance(value, dict) else parent if isinstance(parent, dict) else None
        if target is not None:
            target[draw(st.sampled_from(["bogus", "temprature", "Name", "size2"]))] = draw(
                st.sampled_from([1, "1 m", None, [], {}]))
    elif op == "retype":
        parent[key] = draw(st.sampled_from([None, "", "abc", 0, 1.5, -1, True, [], {}, ["1 m"], {"a": 1}]))
    elif op == "scale" and isinstance(value, str) and NUM_UNIT.match(value):
        m = NUM_UNIT.match(value)
        try:
            x = float(m.group(1)) * draw(st.sampled_from([0.0, 1e-9, 1e3, 1e9]))
        except ValueError:
            return
        parent[key] = f"{x:g} {m.group(2)}".strip()


@st.composite
def mutated_plants(draw):
    path = draw(st.sampled_from(FILES))
    raw = yaml.safe_load(path.read_text())
    for _ in range(draw(st.integers(1, 4))):
        _mutate(draw, raw)
    return path, raw


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_plants())
def test_mutated_plant_files_give_plant_errors_never_tracebacks(case):
    path, raw = case
    try:
        plant = plant_from_dict(copy.deepcopy(raw), source=path)
        rd.build_scene(plant)
    except rd.PlantError as exc:
        assert exc.problems
        for p in exc.problems:
            line = str(p)
            assert "\n" not in line and line.startswith(str(p.file))


@settings(max_examples=100, deadline=None)
@given(key=st.sampled_from(["gas_inlets.air_grid.temperature", "numerics.cell_size", "physics.drag",
                            "materials.glass_beads.size", "initial_bed", "vessel.sections.column.height",
                            "outlets.top", "physics.mppic.b", "numerics"]),
       value=st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True),
                       st.text(max_size=12), st.lists(st.integers(), max_size=3),
                       st.dictionaries(st.sampled_from(["a", "mono", "model"]), st.integers(), max_size=2)))
def test_arbitrary_override_values_give_plant_errors_never_tracebacks(key, value):
    try:
        rd.build_scene(rd.load_plant("demo", {key: value if not isinstance(value, str) else repr(value)}))
    except rd.PlantError as exc:
        assert exc.problems


def test_coke_kinetic_constants_in_the_plant_file_reach_the_solver_and_bad_ones_are_named():
    """Every coke constant is the plant file's (physics.md 7 defaults in the template); a
    misspelt or negative one is refused naming the reaction, the constant and the valid names."""
    scene = rd.build_scene(rd.load_plant("fcc_regenerator_industrial",
                                         {"physics.kinetics.coke_carbon_burn.T_a_K": "19000",
                                          "physics.kinetics.co_oxidation.order_H2O": "0"}))
    assert scene.physics.coke.carbon_T_a_K == 19000.0
    assert scene.physics.coke.order_H2O == 0.0
    assert scene.physics.coke.carbon_A_per_atm_s == 1.069e8
    assert scene.physics.effects == ("species", "heat_transfer", "coke_combustion")
    (p,) = problems("fcc_regenerator_industrial", {"physics.kinetics.coke_carbon_burn.A_per_atms": "3"})
    assert p.path == "physics.kinetics" and "A_per_atms" in p.why and "A_per_atm_s" in p.why
    (p,) = problems("fcc_regenerator_industrial", {"physics.kinetics.surface_co_co2.T_a_K": "-1"})
    assert "surface_co_co2.T_a_K" in p.why and "non-negative" in p.why

"""The CLI: list, validate, one line per problem naming the field, exit 1, no traceback."""
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from reactor_designer import cli
from reactor_designer.templates import PLANTS_DIR, ROOT, TEMPLATES_DIR

runner = CliRunner()
ALL = sorted(p.stem for p in [*PLANTS_DIR.glob("*.yaml"), *TEMPLATES_DIR.glob("*.yaml")])


def invoke(*args):
    return runner.invoke(cli.app, list(args))


def test_list_shows_every_template_and_plant_with_its_kind():
    r = invoke("list")
    assert r.exit_code == 0
    for name in ALL:
        assert name in r.output
    assert "fcc_regenerator_industrial  fcc_regenerator" in r.output


@pytest.mark.parametrize("name", ALL)
def test_validate_passes_every_template_and_plant(name):
    r = invoke("validate", name)
    assert r.exit_code == 0, r.output
    assert r.output.strip().endswith("valid")
    assert "warning" not in r.output


def test_validate_takes_a_path(tmp_path):
    r = invoke("validate", str(PLANTS_DIR / "demo.yaml"))
    assert r.exit_code == 0 and "demo: valid" in r.output


def test_validate_applies_good_overrides():
    r = invoke("validate", "demo", "--set", 'gas_inlets.air_grid.superficial_velocity=0.6 m/s',
               "--set", "physics.solids_model=cghs", "--set", "physics.drag=bvk")
    assert r.exit_code == 0, r.output


# (plant, --set KEY=VALUE, the field path the message must name)
BAD = [
    ("demo", "gas_inlets.air_grid.temperature=-20 K", "gas_inlets.air_grid.temperature"),
    ("demo", "gas_inlets.air_grid.temperature=300", "gas_inlets.air_grid.temperature"),
    ("demo", "gas_inlets.air_grid.superficial_velocity=0.6 kg", "gas_inlets.air_grid.superficial_velocity"),
    ("demo", "gas_inlets.air_grid.temprature=300 K", "gas_inlets.air_grid.temprature"),
    ("demo", "gas_inlets.air_grid.mole_fractions={N2: 0.7, O2: 0.2}", "gas_inlets.air_grid.mole_fractions"),
    ("demo", "gas_inlets.air_grid.mole_fractions={N2: 0.79, XE: 0.21}", "gas_inlets.air_grid.mole_fractions"),
    ("demo", "gas_inlets.air_grid.mole_fractions={N2: 1.2, O2: -0.2}", "gas_inlets.air_grid.mole_fractions"),
    ("demo", "gas_inlets.air_grid.normal_flow=40 m3/h", "gas_inlets.air_grid.normal_flow"),
    ("demo", "gas_inlets.air_grid.mass_flow=40 Nm3/h", "gas_inlets.air_grid.mass_flow"),
    ("demo", "gas_inlets.air_grid.location={at: wall, z: 0.5 m, side: x-, diameter: 1 cm}",
     "gas_inlets.air_grid.location.z"),
    ("demo", "gas_inlets.air_grid.location={at: wall, z: 0.1 m, azimuth: 45 deg, diameter: 1 cm}",
     "gas_inlets.air_grid.location.azimuth"),
    ("demo", "gas_inlets.air_grid.location={at: top, diameter: 0.5 m}", "gas_inlets.air_grid.location"),
    ("demo", "gas_inlets.nope.temperature=300 K", "gas_inlets.nope"),
    ("demo", "physics.solids_model=foo", "physics.solids_model"),
    ("demo", "physics.solids_model=dem", "physics"),
    ("demo", "physics.drag=nope", "physics.drag.model"),
    ("demo", "physics.effects=[warp_drive]", "physics.effects"),
    ("demo", "physics.gravity=9.81 m/s", "physics.gravity"),
    ("demo", "physics.mppic.eps_cp=0.9", "physics.mppic.eps_cp"),
    ("demo", "materials.glass_beads.density=-2500 kg/m^3", "materials.glass_beads.density"),
    ("demo", "materials.glass_beads.size.mono=-5 um", "materials.glass_beads.size.mono"),
    ("demo", "materials.glass_beads.size.mono=500", "materials.glass_beads.size.mono"),
    ("demo", "materials.glass_beads.size={lognormal: {d50: 70 um, gsd: 0.9}}", "materials.glass_beads.size.lognormal.gsd"),
    ("demo", "materials.glass_beads.size={table: [[50 um, 0.5], [80 um, 0.4]]}", "materials.glass_beads.size"),
    ("demo", "materials.glass_beads.sphericity=1.5", "materials.glass_beads.sphericity"),
    ("demo", "materials.glass_beads.restitution=-0.1", "materials.glass_beads.restitution"),
    ("demo", "initial_bed.solids_fraction=0.8", "initial_bed.solids_fraction"),
    ("demo", "initial_bed.solids_fraction=1.5", "initial_bed.solids_fraction"),
    ("demo", "initial_bed.height=1 m", "initial_bed.height"),
    ("demo", "initial_bed.material=sand", "initial_bed.material"),
    ("demo", "numerics.cell_size=[1 cm, 1 cm]", "numerics.cell_size"),
    ("demo", "numerics.cell_size=-1 cm", "numerics.cell_size"),
    ("demo", "numerics.end_time=0 s", "numerics.end_time"),
    ("demo", "numerics.averaging_start=3 s", "numerics.averaging_start"),
    ("demo", "numerics.dt_max=1e-6 s", "numerics.dt_max"),
    ("demo", "numerics.n_parcels=0", "numerics.n_parcels"),
    ("demo", "numerics.n_parcels=1000000000", "numerics.n_parcels"),
    ("demo", "numerics.parcel_weight=0.5", "numerics.parcel_weight"),
    ("demo", "numerics.seed=-1", "numerics.seed"),
    ("demo", "numerics.cfl=2", "numerics.cfl"),
    ("demo", "numerics.cfl=0", "numerics.cfl"),
    ("demo", "numerics.max_temperature_step=20 degC", "numerics.max_temperature_step"),
    ("demo", "outlets.top.pressure=-5 kPa", "outlets.top.pressure"),
    ("demo", "outlets.top.pressure=5 m", "outlets.top.pressure"),
    ("demo", "vessel.sections.column.width=-0.1 m", "vessel.sections.column.width"),
    ("demo", "vessel.sections.column.shape=sphere", "vessel.sections.column.shape"),
    ("demo", "vessel.sections.column.shape=cylinder", "vessel.sections.column"),
    ("demo", "kind=reactor", "kind"),
    ("demo", "name=bad name", "name"),
    ("demo", "nonsense=1", "nonsense"),
    ("fcc_regenerator_industrial", "solids_outlets.regenerated_catalyst.enabled=false",
     "solids_inlets.spent_catalyst.mass_flow"),
    ("fcc_regenerator_industrial", "solids_inlets.spent_catalyst.carrier_gas=nobody",
     "solids_inlets.spent_catalyst.carrier_gas"),
    ("fcc_regenerator_industrial", "solids_inlets.spent_catalyst.composition={C: 0.5, H: 0.6}",
     "solids_inlets.spent_catalyst.composition"),
    ("fcc_regenerator_industrial", "solids_inlets.spent_catalyst.composition={Cu: 0.5}",
     "solids_inlets.spent_catalyst.composition"),
    ("fcc_regenerator_industrial", "solids_outlets.cyclones.return_to=[10 m, 0 m, 2.5 m]",
     "solids_outlets.cyclones.return_to"),
    ("fcc_regenerator_industrial", "solids_outlets.cyclones.mode=bogus", "solids_outlets.cyclones.mode"),
    ("fcc_regenerator_industrial", "solids_inlets.spent_catalyst.voidage=1", "solids_inlets.spent_catalyst.voidage"),
    ("fcc_regenerator_industrial", "initial_bed.mass=1e6 t", "initial_bed.mass"),
    ("fcc_regenerator_industrial", "vessel.sections.freeboard.z=[11 m, 20 m]", "vessel"),
    ("gasifier_rapagna60", "materials.almond_shell.composition.moisture=0.2", "materials.almond_shell.composition"),
    ("gasifier_rapagna60", "vessel.walls.temperature=-1 K", "vessel.walls.temperature"),
    ("gasifier_rapagna60", "solids_inlets.biomass_feed.location.width=5 mm", "solids_inlets.biomass_feed.location"),
    ("gasifier_rapagna60", "initial_bed.changing_inventory=maybe", "initial_bed.changing_inventory"),
    ("vortex_unit_gsvu80", "gas_inlets.slots.location.count=0", "gas_inlets.slots.location.count"),
    ("vortex_unit_gsvu80", "numerics.implicit_convection=true", "numerics.implicit_convection"),
]


@pytest.mark.parametrize("plant, setting, path", BAD, ids=[f"{p}:{s.split('=')[0]}={s.split('=', 1)[1]}" for p, s, _ in BAD])
def test_bad_input_exits_1_with_one_line_naming_the_field(plant, setting, path):
    r = invoke("validate", plant, "--set", setting)
    assert r.exit_code == 1, r.output
    assert "Traceback" not in r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert lines, "says what is wrong"
    named = [ln.split(": ")[1] for ln in lines if not ln.startswith("warning:") and ": " in ln]
    assert any(n == path or n.startswith(path + ".") for n in named), r.output
    for ln in lines:
        assert ln.startswith(("plants/", "templates/", "--set", "warning:")), ln


def test_there_are_at_least_30_distinct_bad_inputs():
    assert len({(p, s) for p, s, _ in BAD}) >= 30


def test_unknown_key_lists_the_valid_keys():
    r = invoke("validate", "demo", "--set", "gas_inlets.air_grid.temprature=300 K")
    assert "valid keys:" in r.output and "temperature" in r.output


def test_value_is_quoted_as_written():
    r = invoke("validate", "demo", "--set", "gas_inlets.air_grid.temperature=-20 K")
    assert r.output.strip() == '--set: gas_inlets.air_grid.temperature: "-20 K" is below absolute zero'


def test_bad_value_in_a_file_names_the_file(tmp_path):
    f = tmp_path / "x.yaml"
    f.write_text("extends: demo\nname: x\ngas_inlets:\n  - name: air_grid\n    temperature: -20 K\n")
    r = invoke("validate", str(f))
    assert r.exit_code == 1
    assert r.output.strip().endswith('x.yaml: gas_inlets.air_grid.temperature: "-20 K" is below absolute zero')


def test_unknown_plant_exits_1_listing_known_plants():
    r = invoke("validate", "no_such_plant")
    assert r.exit_code == 1 and "demo" in r.output and "Traceback" not in r.output


def test_invalid_yaml_exits_1_with_line_number(tmp_path):
    f = tmp_path / "broken.yaml"
    f.write_text("name: x\nvessel: [unclosed\n")
    r = invoke("validate", str(f))
    assert r.exit_code == 1 and "not valid YAML at line" in r.output


def test_extends_cycle_exits_1(tmp_path):
    (tmp_path / "a.yaml").write_text("extends: b\nname: a\n")
    (tmp_path / "b.yaml").write_text("extends: a\nname: b\n")
    r = invoke("validate", str(tmp_path / "a.yaml"))
    assert r.exit_code == 1 and "cycle" in r.output


def test_extends_unknown_parent_exits_1(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("extends: nowhere\nname: a\n")
    r = invoke("validate", str(f))
    assert r.exit_code == 1 and "extends" in r.output


def test_set_without_equals_exits_1():
    r = invoke("validate", "demo", "--set", "physics.solids_model")
    assert r.exit_code == 1 and "KEY=VALUE" in r.output


def test_warnings_print_but_validation_passes():
    # 900 parcels: 1.02 cm spheres in 1 cm cells, larger than a cell but below the refusal (1.046 cells)
    r = invoke("validate", "demo", "--set", "numerics.n_parcels=900")
    assert r.exit_code == 0
    assert "warning:" in r.output and "larger than the smallest cell" in r.output


def test_pressure_far_from_bed_weight_warns():
    r = invoke("validate", "demo", "--set", "gas_inlets.air_grid.pressure=120 kPa")
    assert r.exit_code == 0 and "warning:" in r.output and "weighs" in r.output


def test_unexpected_error_is_one_line_and_exit_2(monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("disk on fire\nsecond line")
    monkeypatch.setattr(cli, "load_plant", boom)
    r = invoke("validate", "demo")
    assert r.exit_code == 2
    assert r.output.strip() == "error: RuntimeError: disk on fire"


def test_commands_package_registers_extra_commands():
    from reactor_designer import commands
    assert hasattr(commands, "__path__")


def test_help_works_on_every_command():
    for args in (["--help"], ["list", "--help"], ["validate", "--help"]):
        r = invoke(*args)
        assert r.exit_code == 0 and "Usage" in r.output


def test_python_dash_m_runs_the_same_cli():
    r = subprocess.run([sys.executable, "-m", "reactor_designer", "validate", "demo", "--set", "numerics.seed=-1"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 1
    assert r.stderr.strip() == "--set: numerics.seed: -1 must not be negative"
    assert "Traceback" not in r.stderr

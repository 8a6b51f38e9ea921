"""The bench's phase timer: it partitions a step without changing it."""
import numpy as np
import pytest
from typer.testing import CliRunner

from reactor_designer import cli
from reactor_designer.bench import bubbling_box_scene
from solver.model import Model
from solver.phase_timer import PHASES, PhaseTimer

N_PARCELS = 3000


def _run(steps, timer=None):
    m = Model(bubbling_box_scene(N_PARCELS))
    m.initialize()
    m.phase_timer = timer
    dt = m.dt_s
    for _ in range(steps):
        dt = m.stable_dt(m.step(dt))
    return m


@pytest.mark.slow        # 17 s, a benchmark tool's check (the suite's 15 minutes)
def test_phase_timer_leaves_the_step_unchanged():
    """A timed run is the same run: parcels bit for bit (a grid this small runs its grid loops
    and deposition on one thread), and every phase an MP-PIC cold-flow step has took time;
    the effects phase, with no effect listed, none to speak of."""
    steps = 12
    timer = PhaseTimer()
    plain = _run(steps)
    timed = _run(steps, timer)
    n = plain.parcels.n
    assert timed.parcels.n == n
    np.testing.assert_array_equal(timed.parcels.x.to_numpy()[:n], plain.parcels.x.to_numpy()[:n])
    np.testing.assert_array_equal(timed.gas.p.to_numpy(), plain.gas.p.to_numpy())
    for name in ("deposit", "gas_predictor", "pressure_solve", "stress", "parcel_push", "packing_solve",
                 "packing_correct", "packing_project"):
        assert timer.seconds[name] > 0.0, name
    assert timer.seconds["effects"] < 0.01 * timer.total_s
    assert set(timer.shares()) == set(PHASES)


def test_bench_prints_phases_and_the_figure_last():
    r = CliRunner().invoke(cli.app, ["bench", "--parcels", str(N_PARCELS), "--steps", "2", "--warmup", "1",
                                     "--repeats", "1", "--threads", "2"])
    assert r.exit_code == 0, r.output
    lines = r.output.strip().splitlines()
    assert lines[-1].startswith("ns_per_parcel_step=") and float(lines[-1].split("=")[1]) > 0
    assert any(line.strip().startswith("phases (% of the step") and "pressure_solve" in line for line in lines)


def test_bench_phase_shares_describe_the_steps_of_the_headline_figure():
    """The shares are timed on the first repeat's own steps (replayed from its state), not on
    steps after the timed ones, when a bubbling bed has moved on to another state."""
    from reactor_designer.bench import bench_one
    row = bench_one(N_PARCELS, steps=2, warmup=1, repeats=2)
    first, end = row["timed_steps"]
    assert end - first == 4
    assert row["phase_steps"] == (first, first + 2)


def test_bench_refuses_set_without_a_plant_and_validates_each_size_as_it_will_run():
    """``--set`` needs ``--plant``; with one, each ``--parcels`` size is checked with the plant's
    values as set: 5000 parcels in the FCC regenerator's 10 cm cells would each be a sphere
    larger than a cell (refused, naming the field), before anything is built."""
    r = CliRunner().invoke(cli.app, ["bench", "--set", "numerics.cell_size=2 cm"])
    assert r.exit_code == 1 and "--set: needs --plant" in r.output
    r = CliRunner().invoke(cli.app, ["bench", "--plant", "fcc_regenerator_industrial", "--set",
                                     "numerics.cell_size=10 cm", "--parcels", "5000"])
    assert r.exit_code == 1, r.output
    assert "numerics.n_parcels" in r.output and "Traceback" not in r.output


def test_bench_model_dem_needs_a_plant_with_a_dem_section():
    """``bench --model dem`` runs a plant's real particles, not the bubbling box's coarse
    parcels (refused, saying what to run), and a plant without a ``dem:`` section is refused
    naming the field, before anything is built."""
    r = CliRunner().invoke(cli.app, ["bench", "--model", "dem"])
    assert r.exit_code == 1 and "--model dem: needs --plant" in r.output
    r = CliRunner().invoke(cli.app, ["bench", "--model", "dem", "--plant", "demo", "--parcels", "2000"])
    assert r.exit_code == 1 and "physics" in r.output and "Traceback" not in r.output


def test_compare_effects_times_the_plants_own_effects_against_cold_flow():
    """``--compare-effects`` sets cold flow against the plant's own effects: for the FCC
    regenerator those its template lists (species, heat transfer and the coke burn: the
    issue's "heat + species + coke"), for a cold-flow plant species and heat transfer."""
    from pathlib import Path

    import yaml

    from reactor_designer.bench import compared_effects
    template = Path(__file__).resolve().parents[1] / "templates" / "fcc_regenerator.yaml"
    listed = tuple(yaml.safe_load(template.read_text())["physics"]["effects"])
    assert "coke_combustion" in listed
    assert compared_effects("fcc_regenerator_industrial") == listed
    # read as the bench runs it: at its fine cells with the size's parcels (the plant's default
    # 5000 parcels would be refused in 10 cm cells)
    fine = {"numerics.cell_size": "10 cm", "numerics.n_parcels": 1500000}
    assert compared_effects("fcc_regenerator_industrial", fine) == listed
    assert compared_effects("demo") == ("species", "heat_transfer")


def test_effects_cost_ratio_is_the_hot_step_over_the_step_without_its_effects():
    """A step of 10 ms whose effects phase took 2 ms costs 10 / 8 = 1.25 x the same step
    without them (its phase shares: the effects 0.2 of the step)."""
    from reactor_designer.bench import effects_cost_ratio
    seconds = {"pressure_solve": 3e-3, "parcel_push": 5e-3, "effects": 2e-3}
    total = sum(seconds.values())
    row = {"phase_shares": {k: v / total for k, v in seconds.items()}}
    assert effects_cost_ratio(row) == pytest.approx(total / (total - seconds["effects"]), rel=1e-12)
    assert effects_cost_ratio({"phase_shares": {"pressure_solve": 1.0}}) == 1.0

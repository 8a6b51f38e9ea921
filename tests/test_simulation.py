"""solver.simulation: the clock, schedules, stop criteria and guards on a tiny real bed."""
import math

import numpy as np
import pytest

from solver.model import Model
from solver.simulation import (IterationInterval, Simulation, SimulationFailure, TimeInterval,
                               WallTimeInterval)
from tiny import tiny_scene


# one model for the module, put back to its initial state for each test: loading a model's
# kernels costs ~10 s, and ``load_state`` is what a guard's retry uses to go back in time
SHARES_ONE_MODEL = True
_MODELS = {}


@pytest.fixture(scope="module")
def scene():
    return tiny_scene()


def fresh(scene):
    """The module's model of ``scene`` at its initial state: built once (its kernels loaded
    by two steps, which the state saved before them undoes, so the wall-clock tests never
    time a kernel's loading) and put back for each test by ``load_state``."""
    if id(scene) not in _MODELS:
        m = Model(scene)
        m.initialize()
        st = m.state()
        Simulation(m, end_time_s=2 * scene.numerics.dt_initial_s).run()
        _MODELS[id(scene)] = (m, st)
    m, st = _MODELS[id(scene)]
    m.load_state(st)
    m.interphase.deposit()
    return m


def test_time_interval_output_times_are_hit_exactly(scene):
    m = fresh(scene)
    sim = Simulation(m, end_time_s=0.05)
    times = []
    sim.add_callback("out", lambda s: times.append(s.model.time_s), TimeInterval(0.007))
    sim.run()
    expected = [0.007 * k for k in range(1, 8)]
    assert len(times) == len(expected)
    assert np.max(np.abs(np.array(times) - expected)) < 1e-15
    assert m.time_s == 0.05                      # the end time is landed on exactly too


def test_iteration_interval_fires_every_n_steps(scene):
    m = fresh(scene)
    sim = Simulation(m, end_time_s=0.03)
    steps = []
    sim.add_callback("every3", lambda s: steps.append(s.model.step_count), IterationInterval(3))
    sim.run()
    assert steps == list(range(3, m.step_count + 1, 3))


def test_at_start_and_at_end_callbacks_fire_once(scene):
    m = fresh(scene)
    sim = Simulation(m, end_time_s=0.02)
    seen = []
    sim.add_callback("edge", lambda s: seen.append(s.model.step_count), IterationInterval(10 ** 9),
                     at_start=True, at_end=True)
    sim.run()
    assert seen == [0, m.step_count]


def test_wall_time_limit_stops_the_run(scene):
    m = fresh(scene)
    sim = Simulation(m, end_time_s=100.0, wall_time_limit_s=0.5)
    sim.run()
    assert sim.stop_reason == "wall-time limit"
    assert 2 * scene.numerics.dt_initial_s < m.time_s < 100.0
    assert sim.wall_time_s >= 0.5


def test_wall_time_interval_fires_on_wall_clock(scene):
    m = fresh(scene)
    sim = Simulation(m, end_time_s=100.0, wall_time_limit_s=0.6)
    fired = []
    sim.add_callback("wall", lambda s: fired.append(s.elapsed_wall_s), WallTimeInterval(0.2))
    sim.run()
    assert 1 <= len(fired) <= 3
    assert all(b - a >= 0.2 for a, b in zip(fired, fired[1:]))


def test_stop_flag_ends_the_run_after_the_current_step(scene):
    m = fresh(scene)
    sim = Simulation(m, end_time_s=1.0)
    sim.add_callback("stopper", lambda s: s.stop("enough") if s.model.step_count == 4 else None,
                     IterationInterval(1))
    sim.run()
    assert m.step_count == 4 and sim.stop_reason == "enough"


def test_adaptive_dt_follows_model_stable_dt(scene):
    m = fresh(scene)
    sim = Simulation(m, end_time_s=0.02)
    dts = []

    def rec(s):
        dts.append(s.last_report.dt_s)
    sim.add_callback("dt", rec, IterationInterval(1))
    sim.run()
    assert dts[0] == scene.numerics.dt_initial_s
    assert max(dts) <= scene.numerics.dt_max_s
    assert dts[1] > dts[0]                       # grows from the initial step


def test_non_finite_step_raises_simulation_failure_with_step_and_time(scene):
    m = fresh(scene)
    u = m.gas.u[2].to_numpy()
    u[2, 2, 5] = np.inf
    m.gas.u[2].from_numpy(u)
    sim = Simulation(m, end_time_s=0.01, max_retries=2)
    with pytest.raises(SimulationFailure) as err:
        sim.run()
    f = err.value
    assert f.step == 1 and f.time_s == 0.0 and "non-finite" in f.what   # the refused step and its start
    d = f.as_dict()
    assert d["kind"] == "nonfinite" and d["phase"] == "gas solve"
    assert d["field"].startswith("gas") and len(d["cell"]) == 3
    assert all(0 <= c < n for c, n in zip(d["cell"], scene.grid.shape))
    assert f.values["retries"] == 2              # retried with smaller dt before giving up
    assert f.values["dt_s"] == pytest.approx(scene.numerics.dt_initial_s / 4)


def test_a_parcel_moving_more_than_a_cell_is_refused_and_retried_with_half_the_step(scene):
    """One parcel alone in the freeboard at 300 m/s upward: 1.5 cells (2 cm) in the first
    step of 0.1 ms, refused; its retry at 0.05 ms moves it 0.75 cells and stands."""
    g = scene.grid
    st = None

    def plant(m):
        nonlocal st
        st = m.parcels.to_numpy()
        st["x"][0] = [g.origin[a] + (k + 0.5) * g.cell_size[a] for a, k in enumerate((2, 2, 8))]
        st["v"][0] = (0.0, 0.0, 300.0)
        m.parcels.from_numpy(st)
    m = fresh(scene)
    plant(m)
    dt0 = scene.numerics.dt_initial_s
    assert 300.0 * dt0 / min(scene.grid.cell_size) == pytest.approx(1.5)
    sim = Simulation(m, end_time_s=dt0, max_retries=2)
    reports = []
    sim.add_callback("r", lambda s: reports.append(s.last_report), IterationInterval(1))
    sim.run()
    assert sim.retries_total == 1
    assert reports[0].dt_s == pytest.approx(0.5 * dt0)
    assert 0.5 < reports[0].max_parcel_travel_cells <= 1.0
    m2 = fresh(scene)
    plant(m2)
    with pytest.raises(SimulationFailure) as err:       # no retries: the refusal names the parcel
        Simulation(m2, end_time_s=dt0).run()
    d = err.value.as_dict()
    assert d["kind"] == "travel" and d["field"] == "parcel velocity" and d["values"]["parcel"] == 0
    assert d["values"]["speed_m_s"] == pytest.approx(300.0, rel=0.01)


def test_overpacking_is_refused_and_located_in_its_cell(scene):
    """600 parcels put at the centre of one freeboard cell (solids fraction 18 there) after
    the start, all at one point, which no correction of one step can spread below close pack
    + 0.1: the step is refused as overpacking, in its retry too (a smaller step cannot undo
    it), and the failure names that cell. (Sixty there, fraction 1.8, the correction relieves
    within the step, and the step stands.)"""
    m = fresh(scene)
    g = scene.grid
    cell = (2, 2, 10)
    centre = [g.origin[a] + (cell[a] + 0.5) * g.cell_size[a] for a in range(3)]
    st = m.parcels.to_numpy()
    st["x"][:600] = centre
    st["v"][:600] = 0.0
    m.parcels.from_numpy(st)
    with pytest.raises(SimulationFailure) as err:
        Simulation(m, end_time_s=0.01, max_retries=1).run()
    d = err.value.as_dict()
    assert d["kind"] == "overpack" and d["field"] == "solids_fraction" and d["values"]["retries"] == 1
    assert max(abs(c - k) for c, k in zip(d["cell"], cell)) <= 1
    assert d["values"]["solids_fraction"] > scene.physics.mppic.eps_cp + 0.1


def test_time_interval_next_time_is_strictly_after_now():
    s = TimeInterval(0.1)
    assert s.next_time(0.0) == pytest.approx(0.1)
    assert s.next_time(0.1) == pytest.approx(0.2)
    assert s.next_time(0.3000000000000001) == pytest.approx(0.4)
    assert math.isinf(IterationInterval(2).next_time(0.0))

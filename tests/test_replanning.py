"""Planning from any state, command sources, receding-horizon replanning in both models."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import aether_fdm as ae
from aether_fdm.errors import InputError
from aether_fdm.planning.control import (
    PlanRecord,
    Replanner,
    ScheduleCommands,
    fly_replanned,
    plans_jsonl_text,
    read_plans,
)
from aether_fdm.planning.kinematics import simulate_schedule
from aether_fdm.planning.schedule import Schedule, schedule_from_dict
from aether_fdm.planning.trajectory import FlightState
from aether_fdm.winds import LinearShearWind


def calm(scenario, north_mps=0.0):
    """The scenario in a uniform, steady wind toward north (no shear, no diurnal term)."""
    return scenario.with_wind(LinearShearWind(north_mps, 0.0, 6.0, 24.0, 0.0, 20000.0))


def test_a_flight_from_a_given_state_matches_a_hand_integration(seed):
    sc = calm(seed, north_mps=4.0)
    start = FlightState(7.5, 12e3, -3e3, 19500.0, 20000.0)
    v, heading = 25.0, math.radians(90.0)  # east, level
    schedule = Schedule(2.0, np.array([v]), np.array([heading]), np.array([0.0]))
    traj = simulate_schedule(sc, schedule, closed_loop=False, hours=2.0, start=start)
    t = 2.0 * 3600.0
    assert traj.time_h[0] == 7.5 and traj.time_h[-1] == pytest.approx(9.5)
    assert traj.x_m[-1] == pytest.approx(12e3 + 4.0 * t, abs=1e-6)  # the wind carries it north
    assert traj.y_m[-1] == pytest.approx(-3e3 + v * t, abs=1e-6)
    assert traj.altitude_m[-1] == pytest.approx(19500.0)
    # energy: the level-flight power at 19.5 km for 2 h against the half-sine sun from 07:30
    from aether_fdm.physics.aerodynamics import flight_power
    from aether_fdm.physics.atmosphere import density_scalar
    from aether_fdm.physics.battery import battery_step
    from aether_fdm.physics.solar import solar_power_w

    out_w = flight_power(sc.airframe, density_scalar(19500.0), v, 0.0)[4]
    e = 20000.0
    for k in range(120):
        e = battery_step(sc.battery, e, solar_power_w(sc.sun, 7.5 + k / 60), out_w, 1 / 60)[0]
    assert traj.energy_wh[-1] == pytest.approx(e, rel=1e-12)


def test_an_offset_starts_the_flight_inside_its_schedule(seed):
    sc = calm(seed)
    schedule = Schedule(1.0, np.array([20.0, 30.0]), np.array([0.0, math.pi / 2]), np.zeros(2))
    traj = simulate_schedule(sc, schedule, closed_loop=False, hours=1.0, offset_h=0.5)
    assert traj.segment[0] == 0 and traj.segment[30] == 1  # half an hour in, the next segment begins
    assert traj.x_m[30] == pytest.approx(20.0 * 1800.0) and traj.y_m[-1] == pytest.approx(30.0 * 1800.0)


def test_a_schedule_knows_when_it_starts_and_old_files_start_with_the_mission(seed):
    s = Schedule.from_controls([[25.0, 1.0, 0.0]], 2.0, start_time_h=5.0)
    doc = s.to_dict()
    assert doc["start_time_h"] == 5.0
    back = schedule_from_dict(json.loads(json.dumps(doc)), "x", seed)
    assert back.start_time_h == 5.0 and back.start_h(0.0) == 5.0
    old = {k: v for k, v in doc.items() if k != "start_time_h"}
    assert schedule_from_dict(old, "x", seed).start_h(3.0) == 3.0
    with pytest.raises(InputError, match="start_time_h: expected a number"):
        schedule_from_dict({**doc, "start_time_h": "noon"}, "x", seed)


def quick(scenario):
    """A cheap planner budget for the tests (the search, not its result, is not what they check)."""
    from dataclasses import replace

    opt = scenario.optimizer._replace(n_particles=8, n_iterations=4, refine_rounds=2, replan_particles=8,
                                      replan_iterations=3, replan_refine_rounds=2)  # fmt: skip
    return replace(scenario, optimizer=opt)


def test_the_warm_start_is_the_last_plan_shifted_by_the_elapsed_segments(seed):
    sc = quick(seed)
    plan = Schedule(2.0, np.arange(12) + 15.0, np.linspace(0, 5, 12), np.zeros(12))
    rp = Replanner(sc, plan, every_h=4.0, horizon_h=24.0)
    warm = rp._warm_start(4.0, np.arange(10) * 2.0)  # from 04:00, ten 2 h segments
    np.testing.assert_array_equal(warm, plan.controls()[2:12])
    tail = rp._warm_start(20.0, np.arange(4) * 2.0)  # beyond the plan's end its last segment holds
    np.testing.assert_array_equal(tail, plan.controls()[[10, 11, 11, 11]])


@pytest.mark.slow
def test_without_forecast_error_replanning_reproduces_the_fixed_plan(seed):
    sc = quick(seed)
    plan = ae.optimize_schedule(sc.with_options(particles=48, iterations=60), seed=0)
    fixed = ae.compute_metrics(sc, simulate_schedule(sc, plan.schedule))
    rp = Replanner(sc, plan.schedule, every_h=3.0, horizon_h=24.0)
    flown = ae.compute_metrics(sc, fly_replanned(sc, rp))
    assert len(rp.records) == 8 and all(r.success for r in rp.records)
    assert abs(flown["time_in_station_pct"] - fixed["time_in_station_pct"]) <= 2.0
    # the warm start holds the shifted plan, so no replan can do worse on the same forecast
    assert flown["avg_distance_km"] <= fixed["avg_distance_km"] * 1.10
    assert flown["energy_ledger_error_pct"] < 1e-9


@pytest.mark.slow
def test_a_replanned_flight_continues_the_state_across_replans(seed):
    sc = quick(seed).with_wind(error_model="lead-time")
    plan = ae.upwind_schedule(sc)
    rp = Replanner(sc, plan, every_h=6.0, horizon_h=12.0, truth_seed=1)
    traj = fly_replanned(sc, rp, wind=sc.weather.truth(1))
    assert traj.n_steps == 1440 and np.all(np.diff(traj.time_h) > 0)
    steps = np.hypot(np.diff(traj.x_m), np.diff(traj.y_m))
    assert steps.max() < 70.0 * 60.0  # no jump at the replanning times: 35 m/s airspeed + wind, for a minute
    for r in rp.records[1:]:
        k = int(round((r.issued_h - sc.mission.start_time_h) * 60))
        assert (r.state.x_m, r.state.energy_wh) == pytest.approx((traj.x_m[k], traj.energy_wh[k]))
        assert r.schedule.start_time_h <= r.issued_h  # segments on the mission's clock
        assert r.planned.time_h[0] == pytest.approx(r.issued_h)
    # each later forecast started close to this truth again (a fresh issue time)
    assert rp.records[2].horizon_h == 12.0 and rp.records[-1].horizon_h == pytest.approx(6.0)


def test_a_replanning_step_searches_on_its_own_budget(seed):
    # the step's swarm, iterations and rounds are the scenario's replan_* keys, not the
    # plan-before-take-off's; a swarm of one particle is refused, naming the key
    sc = seed.with_options(particles=40)
    budgets = []

    def spy(scenario, **kwargs):
        budgets.append((kwargs["particles"], kwargs["iterations"], kwargs["refine_rounds"]))
        raise InputError("stop here")

    rp = Replanner(sc, ae.upwind_schedule(sc), every_h=6.0, horizon_h=24.0, planner=spy)
    fly_replanned(sc, rp)
    opt = sc.optimizer
    assert opt.n_particles == 40
    assert (opt.replan_particles, opt.replan_iterations, opt.replan_refine_rounds) == (16, 10, 0)
    assert budgets == [(16, 10, 0)] * 3
    with pytest.raises(InputError, match=r"optimizer.replan_particles: 1 is outside \[2, 100000\]"):
        ae.load_scenario("seed", overrides={"optimizer.replan_particles": 1})


def test_a_failing_replanning_step_keeps_the_last_plan(seed):
    sc = quick(seed)
    plan = ae.upwind_schedule(sc)
    calls = []

    def broken(*args, **kwargs):
        calls.append(kwargs["start"])
        raise InputError("no feasible plan")

    rp = Replanner(sc, plan, every_h=6.0, horizon_h=24.0, planner=broken)
    traj = fly_replanned(sc, rp)
    assert len(calls) == 3 and [r.success for r in rp.records] == [True, False, False, False]
    assert all("kept the last plan: InputError: no feasible plan" in r.message for r in rp.records[1:])
    fixed = simulate_schedule(sc, plan)
    np.testing.assert_allclose(traj.x_m, fixed.x_m, atol=1e-6)  # it flew the plan it had, to the end


def test_plans_jsonl_round_trips(seed, tmp_path):
    sc = quick(seed)
    rp = Replanner(sc, ae.upwind_schedule(sc), every_h=8.0, horizon_h=24.0)
    fly_replanned(sc, rp)
    path = tmp_path / "plans.jsonl"
    path.write_text(plans_jsonl_text(rp.records))
    back = read_plans(path, sc)
    assert len(back) == len(rp.records) == 3
    for a, b in zip(rp.records, back):
        assert (a.index, a.issued_h, a.success, a.message, a.members) == (
            b.index,
            b.issued_h,
            b.success,
            b.message,
            b.members,
        )
        assert tuple(a.state) == pytest.approx(tuple(b.state))
        np.testing.assert_allclose(a.schedule.controls(), b.schedule.controls(), rtol=1e-12)
        assert a.schedule.start_time_h == b.schedule.start_time_h
    path.write_text(path.read_text().splitlines()[0] + "\n{broken\n")
    with pytest.raises(InputError, match="line 2: invalid JSON"):
        read_plans(path)


def test_a_fixed_schedule_source_is_todays_segment_clock():
    s = Schedule(2.0, np.array([20.0, 25.0, 30.0]), np.zeros(3), np.zeros(3))
    src = ScheduleCommands(s)
    assert [src.command(t, None)[3] for t in (0.0, 7199.9, 7200.0, 14400.0, 99999.0)] == [0, 0, 1, 2, 2]
    later = ScheduleCommands(s, offset_s=3600.0)
    assert later.command(3600.0 + 7200.0, None)[0] == 25.0


@pytest.mark.parametrize(
    "every, horizon, message",
    [
        (2.0, 1.0, "shorter than the replanning interval"),
        (1.0, 30.0, "longer than the wind data"),
        (24.0, 24.0, "leaves no replanning"),
        (1.0 / 120, 24.0, "not a whole number"),
    ],
)
def test_replanning_settings_that_do_not_fit_are_refused(seed, every, horizon, message):
    with pytest.raises(InputError, match=message):
        Replanner(seed, ae.upwind_schedule(seed), every, horizon)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def seed_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    r = run_cli("aether_fdm.optimize", "--out", str(out / "p"), "--no-figures", "--quiet", "--eval-truths", "0")
    assert r.returncode == 0, r.stderr
    return out / "p" / "best.json"


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, message",
    [
        (["--replan-every", "0h"], "must be a duration > 0"),
        (["--replan-every", "2h", "--horizon", "1h"], "--horizon: 1 h is shorter"),
        (["--replan-every", "1h", "--horizon", "48h"], "longer than the wind data"),
        (["--horizon", "6h"], "--horizon: needs --replan-every"),
        (["--replan-every", "soon"], "expected a duration"),
    ],
)
def test_bad_replanning_options_are_one_line_errors(seed_plan, tmp_path, args, message):
    out = tmp_path / "o"
    r = run_cli("aether_fdm.simulate", "--schedule", str(seed_plan), *args, "--out", str(out))
    assert r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_simulate_replanning_end_to_end(seed_plan, tmp_path):
    out = tmp_path / "rep"
    r = run_cli(
        "aether_fdm.simulate", "--schedule", str(seed_plan), "--replan-every", "6h", "--out", str(out), "--quiet"
    )
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["replanning"]["plans"] == 3 and m["replanning"]["failed"] == 0
    assert len(read_plans(out / "plans.jsonl")) == 4
    assert (out / "fig7_replans.png").stat().st_size > 10_000


@pytest.mark.slow
def test_fly_replans_on_the_6dof_state(seed_plan, tmp_path):
    out = tmp_path / "fly"
    r = run_cli("aether_fdm.fly", "--schedule", str(seed_plan), "--hours", "2", "--replan-every", "1h",
                "--horizon", "2h", "--out", str(out), "--no-figures", "--quiet")  # fmt: skip
    assert r.returncode in (0, 3), r.stderr
    plans = read_plans(out / "plans.jsonl")
    assert len(plans) == 2 and plans[1].issued_h == pytest.approx(1.0)
    rows = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    k = int(np.argmin(np.abs(rows["t_h"] - 1.0)))
    # planned from JSBSim's state at 01:00, not from the kinematic model's
    assert plans[1].state.x_m == pytest.approx(rows["x_km"][k] * 1000, abs=60.0)
    compare = json.loads((out / "compare.json").read_text())
    assert compare["horizon_h"] == pytest.approx(2.0)
    from pymavlink import mavutil

    tlog, texts = mavutil.mavlink_connection(str(out / "flight.tlog")), []
    while (msg := tlog.recv_match(type="STATUSTEXT")) is not None:
        texts.append(msg.text)
    assert any(t.startswith("replanned at 01:00 (plan 1") for t in texts)  # the new plan went out as a mission
    assert json.loads((out / "metrics.json").read_text())["replanning"]["plans"] == 1


def test_plan_record_json_has_no_nan():
    rec = PlanRecord(0, 0.0, FlightState(0, 0, 0, 20000, 1000), Schedule.from_controls([[20, 0, 0]], 1.0), 1.0,
                     math.nan, True, "x", 0.0)  # fmt: skip
    assert json.loads(plans_jsonl_text([rec]).splitlines()[1])["cost"] is None

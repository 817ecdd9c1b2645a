"""Missions of days: the days one by one, the first failure of each kind, the sun's date, the
length options, and a long 6-DoF flight's bounded record."""

import datetime as dt
import json
import math
import tracemalloc

import numpy as np
import pytest

from aether_fdm import simulate
from aether_fdm.evaluation.endurance import BAND_S, STATION_S, FailureWatch, day_rows, endurance_days, fly_mission
from aether_fdm.evaluation.metrics import compute_metrics
from aether_fdm.io.cli import run
from aether_fdm.io.scenario import load_scenario
from aether_fdm.physics.solar import day_of_year_at, declination_rad, solar_clock_from_utc
from aether_fdm.planning.control import ScheduleCommands
from aether_fdm.planning.rules import rule_schedule
from aether_fdm.planning.schedule import Schedule
from aether_fdm.sixdof.flight import fly


def q(value, unit):
    return {"value": value, "unit": unit}


@pytest.fixture(scope="module")
def three_days():
    sc = load_scenario("zephyr-class").with_options(hours=72.0)
    traj, failure = fly_mission(sc, rule_schedule(sc, "gravity", 24.0), 72.0)
    return sc, traj, failure


def test_three_days_rows_add_up_to_the_trajectory(three_days):
    sc, traj, failure = three_days
    assert failure is None and endurance_days(traj, failure) == pytest.approx(3.0)
    days = day_rows(sc, traj)
    m = compute_metrics(sc, traj)
    assert [d["day"] for d in days] == [1, 2, 3]
    assert [d["start_h"] for d in days] == pytest.approx([0.0, 24.0, 48.0])
    for d in days:  # each day's lowest SoC is the lowest row of its 24 h, at the time it says
        inside = (traj.time_h >= d["start_h"] - 1e-9) & (traj.time_h <= d["start_h"] + 24.0 + 1e-9)
        assert d["min_soc_pct"] == pytest.approx(100.0 * traj.soc[inside].min())
        k = int(np.argmin(np.abs(traj.time_h - d["min_soc_time_h"])))
        assert 100.0 * traj.soc[k] == pytest.approx(d["min_soc_pct"])
    # the days' integrals are the flight's: harvest and consumption add up, the last day ends it
    assert sum(d["harvest_kwh"] for d in days) == pytest.approx(m["solar_energy_kwh"], rel=1e-9)
    assert sum(d["consumed_kwh"] for d in days) == pytest.approx(m["consumed_energy_kwh"], rel=1e-9)
    assert days[-1]["end_total_energy_kwh"] == pytest.approx(m["final_total_energy_kwh"], rel=1e-9)
    assert days[-1]["end_soc_pct"] == pytest.approx(m["final_soc_pct"])
    # the gravity rule repeats its day: days 2 and 3 start full of the night before alike
    assert days[2]["min_soc_pct"] == pytest.approx(days[1]["min_soc_pct"], abs=0.5)


def test_a_small_battery_ends_the_flight_at_its_floor():
    sc = load_scenario("zephyr-class", overrides={"battery.specific_energy": q(150.0, "Wh/kg")})
    sc = sc.with_options(hours=72.0)
    traj, failure = fly_mission(sc, rule_schedule(sc, "orbit", 24.0), 72.0)
    assert failure.kind == "battery" and failure.time_h < 6.0  # the first night, before dawn
    assert traj.time_h[-1] == pytest.approx(failure.time_h)  # the flight ends there
    assert traj.soc[-1] < sc.battery.min_soc <= traj.soc[-2]


def test_a_wind_above_the_airspeed_bound_blows_it_off_station():
    # a battery that outlasts the wind: what ends the flight is the station
    overrides = {
        "wind.base": q(40.0, "m/s"),
        "wind.shear": q(0.0, "m/s/km"),
        "battery.specific_energy": q(2000.0, "Wh/kg"),
    }
    sc = load_scenario("zephyr-class", overrides=overrides).with_options(hours=48.0)
    assert 40.0 - 2.0 > sc.bounds.airspeed_max_mps  # the wind's lowest exceeds the airspeed bound
    traj, failure = fly_mission(sc, rule_schedule(sc, "orbit", 24.0), 48.0)
    assert failure.kind == "station"
    outside = traj.time_h[traj.distance_m > sc.station.radius_m]
    # the tolerance is an hour beyond the radius: the failure comes an hour (one step) after it left
    assert failure.time_h - outside[0] == pytest.approx(STATION_S / 3600.0, abs=sc.mission.time_step_s / 3600.0)


def test_a_descent_out_of_the_band_ends_the_flight_after_the_tolerance():
    sc = load_scenario("zephyr-class").with_options(hours=48.0)
    down = Schedule.from_controls([[25.0, 0.0, math.radians(-2.0)]] * 24, 1.0)  # open loop: nothing holds the band
    traj, failure = fly_mission(sc, down, 48.0, closed_loop=False)
    assert failure.kind == "altitude"
    below = traj.time_h[traj.altitude_m < sc.station.altitude_min_m - 1.0]
    assert failure.time_h - below[0] == pytest.approx(BAND_S / 3600.0, abs=sc.mission.time_step_s / 3600.0)


def test_the_watch_forgives_a_dip_shorter_than_its_tolerance():
    sc = load_scenario("zephyr-class")
    watch = FailureWatch(sc, 60.0)
    floor = sc.station.altitude_min_m
    t = 0.0
    for k in range(29):  # 29 minutes below the floor, then back: no failure
        assert watch.update(t + k / 60.0, 0.5, floor - 50.0, 1000.0, 0.8) is None
    assert watch.update(29 / 60.0, 0.5, floor + 10.0, 1000.0, 0.8) is None
    for k in range(30):  # 30 minutes below: still within the tolerance (30 rows of 60 s)
        assert watch.update(1.0 + k / 60.0, 0.5, floor - 50.0, 1000.0, 0.8) is None
    failure = watch.update(1.5, 0.5, floor - 50.0, 1000.0, 0.8)  # the 31st
    assert failure.kind == "altitude" and failure.time_h == 1.5
    assert watch.update(2.0, 0.01, floor, 0.0, 0.8) is failure  # the first failure stays the failure


def test_the_sun_on_day_64_of_a_mission_launched_on_15_june_is_the_sun_of_18_august():
    june_15, _ = solar_clock_from_utc(dt.datetime(2022, 6, 15, 12, tzinfo=dt.UTC), 0.0)
    august_18, _ = solar_clock_from_utc(dt.datetime(2022, 8, 18, 12, tzinfo=dt.UTC), 0.0)
    assert (june_15, august_18) == (166, 230)
    sc = load_scenario("zephyr-class").with_options(day_of_year=june_15, hours=24.0 * 65)
    # the mission's clock runs on from its launch: 64 days after launch midnight is 18 August's
    assert day_of_year_at(sc.sun.day_of_year, 64 * 24.0) == august_18
    assert declination_rad(day_of_year_at(sc.sun.day_of_year, 64 * 24.0 + 12.0)) == declination_rad(august_18 + 0.5)
    assert math.degrees(declination_rad(august_18 + 0.5)) == pytest.approx(13.1, abs=0.3)  # almanac: +13.1 deg


@pytest.mark.parametrize("days", ["0", "-1", "91", "nan", "x"])
def test_bad_days_are_one_line_and_nothing_is_written(tmp_path, capsys, days):
    out = tmp_path / "out"
    status = run(
        simulate.main, ["--controller", "orbit", "--scenario", "zephyr-class", f"--days={days}", "--out", str(out)]
    )
    err = capsys.readouterr().err
    assert status == 2 and "--days" in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_days_and_hours_are_one_or_the_other(tmp_path, capsys):
    status = run(simulate.main, ["--controller", "orbit", "--scenario", "zephyr-class", "--days", "2", "--hours", "3"])
    err = capsys.readouterr().err
    assert status == 2 and "not allowed with argument" in err


@pytest.mark.slow
def test_simulate_days_writes_the_days_and_the_failure(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["--controller", "gravity", "--scenario", "zephyr-class", "--days", "3", "--out", str(out), "--quiet"]
    assert run(simulate.main, args) == 0, capsys.readouterr().err
    m = json.loads((out / "metrics.json").read_text())
    assert m["endurance_days"] == pytest.approx(3.0) and m["failure"] is None
    lines = (out / "days.csv").read_text().splitlines()
    assert lines[0].startswith("day,start_h,min_soc_pct") and len(lines) == 4
    assert (out / "fig9_days.png").stat().st_size > 10_000
    assert m["rule"]["endurance_days"] == pytest.approx(3.0)


@pytest.mark.slow
def test_a_long_6dof_flight_keeps_a_row_a_minute_and_its_memory_does_not_grow_with_the_flight():
    """A 6-DoF flight's memory, measured by tracemalloc: 2 h and 6 h flights keep one record
    row a minute; the extra 4 h cost the rows (240 of 48 channels), not 4 h of ticks."""
    sc = load_scenario("zephyr-class")
    day = rule_schedule(sc, "orbit", 24.0)
    peaks = {}
    for hours in (2.0, 6.0):
        tracemalloc.start()
        flight = fly(sc, ScheduleCommands(day), hours=hours, record_every=60)
        peaks[hours] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        traj = flight.trajectory
        assert traj.dt_s == 60.0 and traj.n_steps == round(hours * 60)
        # the minute rows keep the energy ledger: the battery's change is the integral of the powers
        m = compute_metrics(sc, traj)
        assert m["energy_ledger_error_pct"] < 0.05
    per_tick = 48 * 8  # a full-rate record: one float64 row of FDM_CHANNELS a guidance tick
    assert peaks[6.0] - peaks[2.0] < 0.1 * 4 * 3600 * per_tick, peaks


def test_an_energy_replan_never_asks_for_more_than_the_better_rule_reaches():
    """The terminal target of a replanning step that ends before the mission: the plan
    before take-off's energy at the horizon's end, capped by what the operator's rules reach
    from the same state in the same forecast, so that no step chases a target out of reach."""
    from aether_fdm.planning.control import PatternSchedule, Replanner
    from aether_fdm.planning.kinematics import simulate_schedule
    from aether_fdm.planning.trajectory import FlightState

    sc = load_scenario("zephyr-class").with_options(hours=72.0)
    r = Replanner(sc, rule_schedule(sc, "gravity", 24.0), every_h=1.0, horizon_h=12.0)
    central = sc.weather.forecast_issued(20.0, 0, 12.0)
    total = lambda tr: (tr.energy_wh[-1] + tr.potential_wh[-1]) / sc.battery.capacity_wh  # noqa: E731
    low = FlightState(20.0, 0.0, 0.0, sc.station.altitude_min_m, 0.4 * sc.battery.capacity_wh)  # a bad day behind it
    target = r.terminal_target(20.0, 12.0, low, central)
    reached = [total(simulate_schedule(sc, PatternSchedule(12.0, rule_schedule(sc, n).rows, 20.0), None, 12.0,
                                       wind=central, start=low)) for n in ("orbit", "gravity")]  # fmt: skip
    assert target == pytest.approx(max(reached)) and target < r._reference_soc(32.0) - 0.05
    # on the plan's own path the reference stands: the rule flown from there reaches it
    ref = r.reference
    on_plan = FlightState(20.0, *(float(np.interp(20.0, ref.time_h, c)) for c in
                                  (ref.x_m, ref.y_m, ref.altitude_m, ref.energy_wh)))  # fmt: skip
    assert r.terminal_target(20.0, 12.0, on_plan, central) == pytest.approx(r._reference_soc(32.0), abs=0.005)


def test_the_days_aloft_map_gives_each_cell_its_median_worst_and_failure():
    from aether_fdm.campaign.endurance import grids, markdown_lines, plot_map

    days = {(20.0, 15.0): (0.6, 0.7, 0.9), (20.0, 166.0): (4.0, 9.0, 90.0), (40.0, 15.0): (1.2, 1.6, 1.7),
            (40.0, 166.0): (90.0, 90.0, 61.5)}  # fmt: skip
    rows = []
    for (lat, day), aloft in days.items():
        for seed, d in enumerate(aloft):
            failed = d < 90.0
            rows.append({"case_id": f"{lat:g}-{day:g}-{seed}", "scenario": "zephyr-class", "controller": "gravity",
                         "model": "kinematic", "latitude_deg": lat, "day_of_year": day, "endurance_days": d,
                         "failure_kind": "battery" if failed else "", "worst_day": 1,
                         "worst_day_min_soc_pct": 9.9 if failed else 15.0})  # fmt: skip
    ((key, (lats, launch, med, ended, worst)),) = grids(rows).items()
    assert key == ("gravity", "kinematic") and lats.tolist() == [20.0, 40.0] and launch.tolist() == [15.0, 166.0]
    assert med.tolist() == [[0.7, 9.0], [1.6, 90.0]] and worst.tolist() == [[0.6, 4.0], [1.2, 61.5]]
    assert ended.tolist() == [["battery", "battery"], ["battery", ""]]  # most of the 40 N June cases lasted
    text = "\n".join(markdown_lines(rows))
    assert "| 40 | 1.6 / 1.2 battery | 90.0 / 61.5 |" in text
    assert "| 20 | 0.7 / 0.6 battery | 9.0 / 4.0 battery |" in text
    fig = plot_map("t", grids(rows), 90.0)
    assert "1 cells reach 30 d, 1 cells reach 90 d" in fig.axes[0].get_title()

"""Segments of several lengths in schedule format 2 (``hours``) and the energy planner's
dawn and dusk segments: a schedule with hours is its uniform grid with rows repeated, in both
models; it round-trips; its bad inputs are one line naming the file and field."""

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

import aether_fdm as ae
from aether_fdm.errors import InputError
from aether_fdm.planning import guidance as gd
from aether_fdm.planning import planner
from aether_fdm.planning.control import ScheduleCommands
from aether_fdm.planning.schedule import PatternSchedule, planning_block, repeated, schedule_from_dict

# the periodic day of zephyr-class: from solar noon with a full battery at the band's floor
NOON_FULL = {
    "mission.start_time": {"value": 12, "unit": "h"},
    "battery.initial_soc": {"value": 100, "unit": "%"},
    "station.initial_altitude": {"value": 18, "unit": "km"},
}
ORBIT = {"pattern": "orbit", "center_north_m": 0.0, "center_east_m": 0.0, "radius_m": 3000.0, "turn": "cw",
         "airspeed_mps": 22.0, "altitude_m": 18000.0}  # fmt: skip
TRACK = {"pattern": "racetrack", "center_north_m": 0.0, "center_east_m": 0.0, "radius_m": 2500.0, "turn": "cw",
         "length_m": 8000.0, "axis_deg": 0.0, "axis_reference": "sun", "toward_sun_airspeed_mps": 27.0,
         "sun_climb_deg": 2.5, "airspeed_mps": 23.0, "altitude": "gravity"}  # fmt: skip
HOURS = [5.0, 0.25, 0.25, 0.5, 0.25, 4.75, 6.0, 0.25, 0.75, 6.0]  # 24 h on a 15-min grid


def timed_doc(hours=HOURS, segment_hours=0.25, **top):
    """A format-2 document whose segments alternate orbit and racetrack, each ``hours`` long."""
    segments = [{**(ORBIT if i % 2 == 0 else TRACK), "hours": h} for i, h in enumerate(hours)]
    return {"format": "aether-schedule/2", "segment_hours": segment_hours, "segments": segments, **top}


def uniform_doc(hours=HOURS, segment_hours=0.25):
    """The same schedule written on its uniform grid: each segment repeated, no hours."""
    segments = []
    for i, h in enumerate(hours):
        segments += [ORBIT if i % 2 == 0 else TRACK] * round(h / segment_hours)
    return {"format": "aether-schedule/2", "segment_hours": segment_hours, "segments": segments}


@pytest.fixture(scope="module")
def noon():
    return ae.load_scenario("zephyr-class", NOON_FULL)


def test_a_schedule_with_hours_is_its_uniform_grid_for_its_consumers(noon):
    timed = schedule_from_dict(timed_doc(), "timed.json", noon)
    grid = schedule_from_dict(uniform_doc(), "grid.json", noon)
    assert timed.segment_h == grid.segment_h == 0.25 and timed.n_segments == grid.n_segments == 96
    assert timed.duration_h == grid.duration_h == 24.0
    np.testing.assert_array_equal(timed.controls(), grid.controls())
    assert timed.runs == tuple(round(h / 0.25) for h in HOURS) and grid.runs is None
    np.testing.assert_array_equal(timed.segment_hours, HOURS)
    a, b = ScheduleCommands(timed), ScheduleCommands(grid)  # the 6-DoF's command source
    for t_s in np.arange(0.0, 24 * 3600.0, 450.0):
        np.testing.assert_array_equal(a.segment(t_s)[0], b.segment(t_s)[0])


def test_the_kinematic_model_flies_a_schedule_with_hours_as_its_uniform_grid_to_the_bit(noon):
    timed = schedule_from_dict(timed_doc(), "timed.json", noon)
    grid = schedule_from_dict(uniform_doc(), "grid.json", noon)
    a, b = ae.simulate_schedule(noon, timed), ae.simulate_schedule(noon, grid)
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(a.summary, b.summary)


@pytest.mark.slow
def test_the_6dof_flies_a_schedule_with_hours_as_its_uniform_grid(noon):
    from aether_fdm.sixdof.flight import fly_schedule

    hours = [0.25, 0.25, 0.5]  # an orbit, a racetrack, an orbit: two changes in the first half hour
    timed = schedule_from_dict(timed_doc(hours), "timed.json", noon)
    grid = schedule_from_dict(uniform_doc(hours), "grid.json", noon)
    a, b = fly_schedule(noon, timed, hours=0.6), fly_schedule(noon, grid, hours=0.6)
    assert not a.lost
    np.testing.assert_array_equal(a.trajectory.data, b.trajectory.data)
    assert np.unique(a.trajectory.segment).size == 3  # cells 0-2 of the 15-min grid in 0.6 h


def test_a_schedule_with_hours_round_trips_and_repeats_with_them(noon, tmp_path):
    doc = timed_doc(scenario="zephyr-class", planning={"periodic": True})
    first = schedule_from_dict(doc, "timed.json", noon)
    path = tmp_path / "plan.json"
    ae.save_schedule(path, first, planning={"periodic": True})
    written = json.loads(path.read_text())
    assert [s["hours"] for s in written["segments"]] == HOURS and written["segment_hours"] == 0.25
    assert [s["pattern"] for s in written["segments"]] == [s["pattern"] for s in doc["segments"]]
    back = ae.load_schedule(path, noon)
    np.testing.assert_array_equal(np.nan_to_num(back.rows, nan=-1), np.nan_to_num(first.rows, nan=-1))
    assert back.runs == first.runs
    moved = back.with_start(30.0)
    assert moved.runs == back.runs and moved.start_time_h == 30.0
    days = repeated(back, 72.0)
    assert days.runs == back.runs * 3 and days.n_segments == 3 * 96 and days.duration_h == 72.0
    assert days.to_dict()["segments"][len(HOURS)]["hours"] == HOURS[0]


def test_a_document_without_hours_is_written_as_before(noon):
    doc = uniform_doc([1.0, 1.0], segment_hours=1.0)
    out = schedule_from_dict(doc, "plain.json", noon).to_dict()
    assert out == doc  # no hours, no other key


BAD_HOURS = [
    (lambda d: d["segments"][3].pop("hours"), "segments[3].hours: missing (segments[0] has hours"),
    (lambda d: d["segments"][0].pop("hours"), "segments[0].hours: missing (other segments have hours"),
    (lambda d: d["segments"][3].update(hours=0.3), "segments[3].hours: 0.3 h is not a whole number of segment_hours"),
    (lambda d: d["segments"][3].update(hours=0.0), "segments[3].hours: must be in (0, 2160] h (got 0)"),
    (lambda d: d["segments"][3].update(hours=-0.25), "segments[3].hours: must be in (0, 2160] h (got -0.25)"),
    (lambda d: d["segments"][3].update(hours="1 h"), "segments[3].hours: expected a number, got \"1 h\""),
    (lambda d: d["segments"][3].update(hours=True), "segments[3].hours: expected a number, got true"),
    (lambda d: d["segments"][3].update(hours=1e-9), "segments[3].hours: must be at least a minute"),
    (lambda d: d["segments"].append(5), "segments[10]: expected an object with pattern"),
    (lambda d: d.update(planning={"periodic": True}) or d["segments"][9].update(hours=5.0),
     "segments[9].hours: the segments' hours add up to 23 h; a periodic plan (planning.periodic) spans 24 h"),
]  # fmt: skip


@pytest.mark.parametrize("change, message", BAD_HOURS)
def test_bad_hours_are_one_line_naming_the_file_and_field(noon, change, message):
    doc = timed_doc()
    change(doc)
    with pytest.raises(InputError) as err:
        schedule_from_dict(doc, "bad.json", noon)
    assert str(err.value).startswith(f"bad.json: {message}") and "\n" not in str(err.value)


def test_hours_that_need_not_add_up_to_a_day_unless_periodic(noon):
    doc = timed_doc([1.0, 2.5])
    assert schedule_from_dict(doc, "short.json", noon).duration_h == 3.5
    doc["planning"] = {"periodic": False}
    assert schedule_from_dict(doc, "short.json", noon).duration_h == 3.5


def test_a_bound_is_named_by_the_segment_as_the_file_numbers_it(noon):
    doc = timed_doc()
    doc["segments"][2]["altitude_m"] = 30000.0  # its 4 cells start at cell 21 of the grid
    with pytest.raises(InputError, match=r"^bad.json: segments\[2\]\.altitude_m: 30000 m is outside"):
        schedule_from_dict(doc, "bad.json", noon)


@pytest.mark.slow
@pytest.mark.parametrize("change, message", [BAD_HOURS[i] for i in (0, 2, 3, 5, 9)])
def test_bad_hours_stop_the_clis_with_exit_2_and_nothing_written(tmp_path, change, message):
    doc = timed_doc()
    change(doc)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    for command in ("simulate", "validate"):
        out = tmp_path / command
        r = subprocess.run([sys.executable, "-m", f"aether_fdm.{command}", "--schedule", str(path), "--scenario",
                            "zephyr-class", "--out", str(out)], capture_output=True, text=True)  # fmt: skip
        assert r.returncode == 2, r.stderr
        assert r.stderr.count("\n") == 1 and f"{path}: {message}" in r.stderr and "Traceback" not in r.stderr
        assert not out.exists()


# ---------------------------------------------------------------------------- dawn and dusk in the planner

DAWN_DUSK = {**NOON_FULL, "optimizer.dawn_dusk_minutes": 15}


def test_the_dawn_and_dusk_windows_are_at_geometric_sunrise_and_sunset():
    from aether_fdm.physics.solar import sun_elevation_rad
    from aether_fdm.planning.planner import sun_windows

    sc = ae.load_scenario("zephyr-class", DAWN_DUSK)
    windows = sun_windows(sc, 12.0, 36.0)
    assert len(windows) == 2  # the day's sunset, the next morning's sunrise
    for a, b in windows:
        assert b - a == pytest.approx(2 * 2.0)
        el = sun_elevation_rad(sc.sun.latitude_rad, sc.sun.day_of_year, 0.5 * (a + b))
        assert abs(np.degrees(el)) < 0.05  # the sun's centre on the horizontal (the declination moves a little)
    half_sine = ae.load_scenario("seed", {"optimizer.plan": "energy", "optimizer.dawn_dusk_minutes": 20})
    assert sun_windows(half_sine, 0.0, 24.0) == [(4.0, 8.0), (16.0, 20.0)]  # the document's day: 6 h to 18 h


def test_the_layout_adds_up_to_the_horizon_and_is_finer_inside_the_windows():
    from aether_fdm.planning.planner import segment_layout, sun_windows

    sc = ae.load_scenario("zephyr-class", DAWN_DUSK)
    layout = segment_layout(sc, 12.0, 24)
    hours = layout.cells * layout.grid_h
    assert layout.grid_h == 0.25 and layout.cells.sum() * layout.grid_h == 24.0
    starts = 12.0 + layout.starts_h
    inside = np.array([any(t < b and t + h > a for a, b in sun_windows(sc, 12.0, 36.0)) for t, h in zip(starts, hours)])
    assert np.all(hours[inside] == 0.25) and inside.sum() == 2 * 4 * 4 + 2  # 4 h each, and the pieces they touch
    assert np.all(hours[~inside] <= 1.0) and np.all(np.isin(hours[~inside], [0.25, 0.5, 0.75, 1.0]))
    # every hour of the mission's clock is a boundary: the segments stay aligned with the mission's
    assert set(np.arange(12.0, 36.0)) <= set(starts)
    off = segment_layout(ae.load_scenario("zephyr-class", NOON_FULL), 12.0, 24)
    assert off.grid_h == 1.0 and np.all(off.cells == 1)


def test_a_dawn_and_dusk_plan_flies_what_it_planned_and_writes_its_hours(tmp_path):
    from aether_fdm.planning.planner import ENERGY_VARS, segment_layout

    sc = ae.load_scenario("zephyr-class", DAWN_DUSK).with_options(particles=8, iterations=2)
    plan = ae.optimize_schedule(sc, seed=1, refine_rounds=1)
    layout = segment_layout(sc, 12.0, 24)
    s = plan.schedule
    assert isinstance(s, PatternSchedule) and s.segment_h == 0.25 and s.duration_h == 24.0
    assert s.runs == tuple(layout.cells) and plan.x.size == ENERGY_VARS * len(layout.cells)
    m = ae.compute_metrics(sc, ae.simulate_schedule(sc, s))
    assert m["cost"] == pytest.approx(plan.fun, rel=1e-9)  # the schedule is the grid the planner flew
    path = tmp_path / "best.json"
    ae.save_schedule(path, s, planning=planning_block(sc))
    doc = json.loads(path.read_text())
    assert doc["planning"]["periodic"] and sum(seg["hours"] for seg in doc["segments"]) == 24.0
    assert len(doc["segments"]) == len(layout.cells) and min(seg["hours"] for seg in doc["segments"]) == 0.25
    back = ae.load_schedule(path, sc)
    assert back.runs == s.runs and np.all(back.rows[:, gd.K_KIND] != gd.HEADING)  # orbits and racetracks


def test_a_dawn_and_dusk_plan_starts_from_the_1h_plan_and_is_never_worse_on_its_cost():
    coarse = ae.load_scenario("zephyr-class", NOON_FULL).with_options(particles=8, iterations=2)
    fine = ae.load_scenario("zephyr-class", DAWN_DUSK).with_options(particles=8, iterations=2)
    one_hour = ae.optimize_schedule(coarse, seed=3, refine_rounds=1)
    calls = []
    plan = ae.optimize_schedule(fine, seed=3, refine_rounds=1, callback=lambda i, best: calls.append((i, best)))
    # the 1-h plan flown on the finer grid is the same flight: the search starts there
    assert ae.compute_metrics(fine, ae.simulate_schedule(fine, one_hour.schedule))["cost"] == pytest.approx(
        one_hour.fun, rel=1e-9
    )
    assert plan.fun <= one_hour.fun + 1e-12 and plan.pso_fun <= one_hour.fun + 1e-12
    assert plan.nfev > one_hour.nfev and plan.nit == 2 * one_hour.nit  # both stages counted
    # the progress runs on through the second stage, to the two stages' iterations
    steps = [i for i, _ in calls]
    assert steps == list(range(1, 2 * (2 + 1) + 1))
    assert planner.plan_stages(fine) == 2 and planner.plan_stages(coarse) == 1


def test_dawn_and_dusk_off_plans_as_before():
    sc = ae.load_scenario("zephyr-class", NOON_FULL).with_options(particles=6, iterations=1)
    plan = ae.optimize_schedule(sc, seed=0, refine_rounds=0)
    assert plan.schedule.runs is None and plan.schedule.segment_h == 1.0 and plan.x.size == 6 * 24
    assert "hours" not in plan.schedule.to_dict()["segments"][0]


@pytest.mark.parametrize(
    "overrides, message",
    [({"optimizer.plan": "document"}, 'optimizer.dawn_dusk_minutes: needs optimizer.plan = "energy"'),
     ({"optimizer.dawn_dusk_minutes": 60}, "optimizer.dawn_dusk_minutes: 60 min is not shorter than the mission's 60"),
     ({"mission.segments": 7}, "optimizer.dawn_dusk_minutes: needs the mission's segments to be whole minutes"),
     ({"mission.duration": {"value": 48, "unit": "h"}, "mission.segments": 48},
      "optimizer.dawn_dusk_minutes: a periodic plan with dawn and dusk segments spans 24 h (the mission is 48 h)"),
     ({"optimizer.dawn_dusk_window": {"value": 0, "unit": "h"}},
      "optimizer.dawn_dusk_window: 0 h is outside [0.0166667, 12] h"),
     ({"optimizer.dawn_dusk_minutes": -15}, "optimizer.dawn_dusk_minutes: -15 is outside [0, 1440]")],
)  # fmt: skip
def test_dawn_and_dusk_the_planner_cannot_use_are_refused(overrides, message):
    with pytest.raises(InputError) as err:
        sc = ae.load_scenario("zephyr-class", {**DAWN_DUSK, **overrides}).with_options(particles=4, iterations=0)
        ae.optimize_schedule(sc, refine_rounds=0)
    assert str(err.value).startswith(f"zephyr-class.toml (shipped): {message}"), str(err.value)


def test_a_replanned_dawn_and_dusk_flight_warm_starts_each_step_on_its_own_segments(tmp_path):
    from aether_fdm.planning.control import Replanner, fly_replanned, plans_jsonl_text, read_plans
    from aether_fdm.planning.planner import segment_layout

    sc = ae.load_scenario("zephyr-class", DAWN_DUSK).with_options(particles=6, iterations=1)
    sc = replace(sc, optimizer=sc.optimizer._replace(replan_particles=4, replan_iterations=1))
    first = ae.optimize_schedule(sc, seed=0, refine_rounds=0).schedule
    seen = []

    def planner(scenario, **kw):
        plan = ae.optimize_schedule(scenario, **kw)
        t0 = kw["start"].time_h - kw["offset_h"]
        n = math.ceil((kw["offset_h"] + kw["horizon_h"]) / scenario.segment_h - 1e-9)
        seen.append((len(kw["warm_start"]), len(segment_layout(scenario, t0, n).cells), plan.schedule.runs))
        return plan

    rp = Replanner(sc, first, every_h=3.0, horizon_h=12.0, planner=planner)
    traj = fly_replanned(sc, rp, hours=9.0)
    assert len(seen) == 2 and all(w == n == len(runs) for w, n, runs in seen)
    assert all(r.success for r in rp.records) and traj.time_h[-1] == pytest.approx(21.0)
    step = rp.records[1].schedule  # a plan from 15 h: dusk on its 15-min segments, then hours
    assert step.start_time_h == 15.0 and step.segment_h == 0.25 and max(step.runs) == 4 and min(step.runs) == 1
    path = tmp_path / "plans.jsonl"  # plans.jsonl keeps each plan's hours
    path.write_text(plans_jsonl_text(rp.records))
    assert [r.schedule.runs for r in read_plans(path, sc)] == [r.schedule.runs for r in rp.records]


@pytest.mark.slow
def test_optimize_writes_a_dawn_and_dusk_plan_that_simulate_flies(tmp_path):
    path = tmp_path / "dd.toml"
    path.write_text('base = "zephyr-class"\nname = "dd"\n[mission]\nstart_time = { value = 12, unit = "h" }\n'
                    "[optimizer]\ndawn_dusk_minutes = 15\nparticles = 4\niterations = 1\n"
                    "refine_rounds = 0\n")  # fmt: skip
    plan = tmp_path / "plan"
    r = subprocess.run([sys.executable, "-m", "aether_fdm.optimize", "--scenario", str(path), "--out", str(plan),
                        "--no-figures"], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "24 h in 50 segments" in r.stdout
    doc = json.loads((plan / "best.json").read_text())
    assert doc["segment_hours"] == 0.25 and sum(s["hours"] for s in doc["segments"]) == 24.0
    flown = tmp_path / "flown"
    r = subprocess.run([sys.executable, "-m", "aether_fdm.simulate", "--schedule", str(plan / "best.json"),
                        "--scenario", str(path), "--out", str(flown), "--no-figures"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    planned, replayed = (json.loads((d / "metrics.json").read_text()) for d in (plan, flown))
    assert replayed["min_soc_pct"] == planned["min_soc_pct"]

"""Segments of several lengths in schedule format 2 (``hours``) and the energy planner's
dawn and dusk segments: a schedule with hours is its uniform grid with rows repeated, in both
models; it round-trips; its bad inputs are one line naming the file and field."""

import json
import subprocess
import sys

import numpy as np
import pytest

import aether_fdm as ae
from aether_fdm.errors import InputError
from aether_fdm.planning.control import ScheduleCommands
from aether_fdm.planning.schedule import repeated, schedule_from_dict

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
@pytest.mark.parametrize("change, message", [BAD_HOURS[0], BAD_HOURS[2], BAD_HOURS[3], BAD_HOURS[5], BAD_HOURS[8]])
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

"""Patterns: the orbit law in both models, turns and tilt in the energy model, the operator's
rules, schedules of format 2, energy plans and their bad inputs."""

import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

import aether_fdm as ae
from aether_fdm.errors import InputError
from aether_fdm.physics.aerodynamics import (
    NO_POLAR,
    NO_PROPELLER,
    flight_power_turn,
    glide_sine,
    min_power_airspeed_mps,
    potential_energy_wh,
    stall_speed_mps,
)
from aether_fdm.physics.atmosphere import G0_MPS2, density_scalar
from aether_fdm.physics.battery import usable_capacity_wh
from aether_fdm.physics.solar import incidence_factor
from aether_fdm.planning import guidance as gd
from aether_fdm.planning.rules import orbit_airspeed_mps, rule_schedule
from aether_fdm.planning.schedule import PatternSchedule, command_row, schedule_from_dict
from aether_fdm.winds import LinearShearWind

# the periodic day of zephyr-class: from solar noon with a full battery at the band's floor
NOON_FULL = {
    "mission.start_time": {"value": 12, "unit": "h"},
    "battery.initial_soc": {"value": 100, "unit": "%"},
    "station.initial_altitude": {"value": 18, "unit": "km"},
}


@pytest.fixture(scope="module")
def zephyr():
    return ae.load_scenario("zephyr-class")


@pytest.fixture(scope="module")
def parabolic(zephyr):
    """zephyr-class with the parabola through its polar (the fit's CD0 and e), a fixed
    propulsive efficiency of 0.8 and no heater: the closed forms of a parabolic polar hold for it."""
    airframe = zephyr.airframe._replace(polar=NO_POLAR, prop_table=NO_PROPELLER, prop_efficiency=0.8)
    return replace(zephyr, airframe=airframe, battery=zephyr.battery._replace(heat_capacity_jpk=0.0))


def steady(speed_mps, toward_deg=270.0):
    """A uniform, steady wind of ``speed_mps`` blowing toward ``toward_deg``."""
    return LinearShearWind(speed_mps, 0.0, 6.0, 24.0, 0.0, 20000.0, math.radians(toward_deg))


def orbit(airspeed_mps=24.0, radius_m=3000.0, turn=1.0, altitude_m=18000.0, center=(0.0, 0.0)):
    return PatternSchedule(24.0, command_row("orbit", airspeed_mps, altitude_m, 0.0, *center, radius_m, turn)[None])


# ---------------------------------------------------------------------------- the orbit law


@pytest.mark.parametrize("wind_mps", [0.0, 11.0])  # still air, and a wind of half the airspeed
@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_the_kinematic_model_holds_the_circle(zephyr, wind_mps, turn):
    traj = ae.simulate_schedule(zephyr, orbit(turn=turn), hours=6.0, wind=steady(wind_mps))
    after = slice(60, None)  # an hour to capture it from the centre
    d = traj.distance_m[after]
    tolerance = 1.0 if wind_mps == 0.0 else 0.03 * 3000.0  # exact arcs in still air; 3 % in the wind
    assert np.all(np.abs(d - 3000.0) < tolerance), (d.min(), d.max())
    # the turn's direction: the bearing from the centre increases clockwise (compass)
    bearing = np.unwrap(np.arctan2(traj.y_m[after], traj.x_m[after]))
    assert np.sign(bearing[-1] - bearing[0]) == turn
    # one lap of a circle in still air takes its circumference over the airspeed
    if wind_mps == 0.0:
        laps = abs(bearing[-1] - bearing[0]) / (2 * math.pi)
        hours = (len(bearing) - 1) * traj.dt_s / 3600.0
        assert laps == pytest.approx(hours * 3600.0 * 24.0 / (2 * math.pi * 3000.0), rel=1e-3)


def test_the_bank_of_a_steady_orbit_is_the_closed_form(zephyr):
    traj = ae.simulate_schedule(zephyr, orbit(), hours=3.0, wind=steady(0.0))
    bank = traj.bank_rad[60:-1]
    assert np.allclose(bank, math.atan(24.0**2 / (G0_MPS2 * 3000.0)), rtol=1e-6)  # tan(phi) = V^2 / (g R)


@pytest.mark.slow
def test_the_6dof_model_holds_the_circle_in_still_air_and_in_wind(zephyr):
    from aether_fdm.sixdof.flight import fly_schedule

    for wind_mps, tolerance in ((0.0, 0.04), (11.0, 0.06)):
        flight = fly_schedule(zephyr, orbit(), hours=1.0, wind=steady(wind_mps))
        assert not flight.lost
        t = flight.trajectory
        d = t.distance_m[t.time_h >= t.time_h[0] + 0.25]  # 15 min to capture the circle from its centre
        assert np.all(np.abs(d - 3000.0) < tolerance * 3000.0), (wind_mps, d.min(), d.max())
        assert np.max(np.abs(t.roll_rad)) <= zephyr.fdm.bank_limit_rad + math.radians(0.5)


def test_a_wind_above_the_airspeed_raises_it_to_its_bound_and_holds_upwind(zephyr):
    traj = ae.simulate_schedule(zephyr, orbit(), hours=4.0, wind=steady(40.0, toward_deg=270.0))
    late = slice(120, None)
    assert np.allclose(traj.airspeed_mps[late], zephyr.bounds.airspeed_max_mps)
    assert np.allclose(traj.heading_rad[late], math.radians(90.0), atol=1e-6)  # into the wind (it blows west)
    drift = np.diff(traj.y_m[late]) / traj.dt_s
    assert np.allclose(drift, -(40.0 - zephyr.bounds.airspeed_max_mps), atol=1e-6)  # the least drift it can


@pytest.mark.slow
def test_the_6dof_and_the_kinematic_model_agree_on_an_orbits_energy(zephyr):
    from aether_fdm.sixdof.flight import fly_schedule

    sc = ae.load_scenario("zephyr-class", NOON_FULL)
    rule = rule_schedule(sc, "orbit")
    kin = ae.simulate_schedule(sc, rule, hours=2.0)
    fdm = fly_schedule(sc, rule, hours=2.0).trajectory
    for channel, rel in (("solar_w", 0.02), ("out_w", 0.05)):
        k = getattr(kin, channel)[:-1].mean()
        f = getattr(fdm, channel)[:-1].mean()
        assert f == pytest.approx(k, rel=rel), channel
    assert fdm.distance_m[900:].mean() == pytest.approx(kin.distance_m[15:].mean(), rel=0.03)


# ---------------------------------------------------------------------------- the sun climb


MORNING = {
    "mission.start_time": {"value": 6.5, "unit": "h"},
    "battery.initial_soc": {"value": 50, "unit": "%"},
    "station.initial_altitude": {"value": 20, "unit": "km"},
}


def sun_climb_flight(climb_deg, model="kinematic", hours=1.0):
    """A 12 km racetrack along the low morning sun at 20 km, its target the start's height."""
    sc = ae.load_scenario("zephyr-class", MORNING)
    row = command_row(
        "racetrack", 30.0, 20000.0, 0.0, 0.0, 0.0, 2000.0, 1.0, 12000.0, True, 0.0, math.radians(climb_deg)
    )
    schedule = PatternSchedule(1.0, row[None])
    if model == "kinematic":
        return ae.simulate_schedule(sc, schedule, hours=hours)
    from aether_fdm.sixdof.flight import fly_schedule

    return fly_schedule(sc, schedule, hours=hours).trajectory


def legs(sc, traj):
    """+1 where the aircraft heads toward the sun, -1 away from it (its heading against the azimuth)."""
    from aether_fdm.physics.solar import sun_beam

    toward = [math.cos(h) * sun_beam(sc.sun, t)[1] + math.sin(h) * sun_beam(sc.sun, t)[2]
              for t, h in zip(traj.time_h, traj.heading_rad)]  # fmt: skip
    return np.sign(toward)


def test_a_sun_climb_climbs_away_from_the_sun_glides_toward_it_and_harvests_more(zephyr):
    flat, climbing = sun_climb_flight(0.0), sun_climb_flight(4.0)
    assert np.ptp(flat.altitude_m) < 1.0  # no sun climb: the target's height
    leg, climb = legs(zephyr, climbing), climbing.climb_mps
    inside = np.r_[False, (leg[1:-1] == leg[:-2]) & (leg[1:-1] == leg[2:]), False]  # not where the leg turns
    away, toward = (leg < 0) & inside, (leg > 0) & inside
    assert away.sum() > 10 and toward.sum() > 10
    assert np.all(climb[away] > 0.0)  # V sin(4 deg) = 2.1 m/s up, less what the target's law takes back
    assert np.all(climb[toward] < 0.05) and np.median(climb[toward]) < -0.5  # the power-off glide toward it
    assert climb[toward].max() < climb[away].min()  # the target's law, plus V sin(4 deg) away and minus it toward
    assert 19_500 < climbing.altitude_m.min() and climbing.altitude_m.max() < 21_000  # the target holds the mean
    step_h = zephyr.mission.time_step_s / 3600.0
    gain = (climbing.solar_w.sum() - flat.solar_w.sum()) * step_h
    assert gain > 0.03 * flat.solar_w.sum() * step_h  # the panels tilt toward the 5-15 deg sun on both legs


@pytest.mark.slow
def test_the_6dof_flies_the_sun_climb_as_the_kinematic_model_plans_it(zephyr):
    kin = sun_climb_flight(4.0)
    fdm = sun_climb_flight(4.0, model="6dof")
    leg, climb = legs(zephyr, fdm), fdm.climb_mps
    assert np.mean(climb[leg < 0] > 0) > 0.8 and np.mean(climb[leg > 0] < 0) > 0.8
    assert fdm.solar_w[:-1].mean() == pytest.approx(kin.solar_w[:-1].mean(), rel=0.02)
    assert fdm.altitude_m.mean() == pytest.approx(kin.altitude_m.mean(), abs=150.0)
    flat = sun_climb_flight(0.0, model="6dof")
    assert fdm.solar_w.mean() > 1.03 * flat.solar_w.mean()


# ---------------------------------------------------------------------------- turns and tilt


@pytest.mark.parametrize("bank_deg", [5.0, 15.0, 30.0])
def test_a_turn_at_constant_cl_needs_the_power_over_cos_to_the_three_halves(parabolic, bank_deg):
    a, rho = parabolic.airframe, density_scalar(20000.0)
    n = 1.0 / math.cos(math.radians(bank_deg))
    v0 = 25.0
    cl0, _, _, p0, _ = flight_power_turn(a, rho, v0, 1.0, 0.0, 1.0)
    cl, _, _, p, _ = flight_power_turn(a, rho, v0 * math.sqrt(n), 1.0, 0.0, n)  # constant CL: V grows by sqrt(n)
    assert cl == pytest.approx(cl0, rel=1e-12)
    assert p == pytest.approx(p0 / math.cos(math.radians(bank_deg)) ** 1.5, rel=1e-12)


def test_a_turn_at_constant_airspeed_raises_the_induced_drag_by_n_squared(parabolic):
    a, rho = parabolic.airframe, density_scalar(20000.0)
    n = 1.0 / math.cos(math.radians(20.0))
    q_s = 0.5 * rho * 25.0**2 * a.wing_area_m2
    d1 = flight_power_turn(a, rho, 25.0, 1.0, 0.0, 1.0)[2]
    dn = flight_power_turn(a, rho, 25.0, 1.0, 0.0, n)[2]
    induced = d1 - q_s * a.cd0
    assert dn - q_s * a.cd0 == pytest.approx(n * n * induced, rel=1e-12)


@pytest.mark.parametrize(
    "bank_deg, pitch_deg, heading_deg, el_deg, az_deg, expected",
    [
        # a right bank toward a sun abeam on the right: the normal leans toward it by the bank
        (10.0, 0.0, 0.0, 20.0, 90.0, math.sin(math.radians(30.0))),
        # the same sun on the left: the normal leans away
        (10.0, 0.0, 0.0, 20.0, 270.0, math.sin(math.radians(10.0))),
        # nose up 5 deg, flying away from the sun (sun behind): tilted toward it
        (0.0, 5.0, 180.0, 20.0, 0.0, math.sin(math.radians(25.0))),
        # banked 10 deg with the sun straight ahead: cos(bank) of the level value, pitch 0
        (10.0, 0.0, 90.0, 40.0, 90.0, math.cos(math.radians(10.0)) * math.sin(math.radians(40.0))),
    ],
)
def test_panel_incidence_of_a_banked_aircraft_is_the_hand_computed_angle(
    bank_deg, pitch_deg, heading_deg, el_deg, az_deg, expected
):
    r = math.radians
    assert incidence_factor(r(el_deg), r(az_deg), r(bank_deg), r(pitch_deg), r(heading_deg)) == pytest.approx(
        expected, abs=1e-12
    )


def test_the_kinematic_model_tilts_the_panels_with_the_bank_of_its_turn():
    sc = ae.load_scenario("zephyr-class", NOON_FULL)
    still = steady(0.0)
    tight, wide = orbit(radius_m=600.0, altitude_m=18000.0), orbit(radius_m=20000.0, altitude_m=18000.0)
    a = ae.simulate_schedule(sc, tight, hours=2.0, wind=still)
    b = ae.simulate_schedule(sc, wide, hours=2.0, wind=still)
    assert np.degrees(np.max(np.abs(a.bank_rad))) > 4.0 > np.degrees(np.max(np.abs(b.bank_rad[30:])))
    # the bank's power: the tight circle needs more at the same airspeed
    assert a.out_w[30:-1].mean() > b.out_w[30:-1].mean()


# ---------------------------------------------------------------------------- the operator's rules


def test_the_orbit_rule_flies_at_least_power_not_below_the_stall_floor(parabolic):
    zephyr = parabolic
    a, rho = zephyr.airframe, density_scalar(18000.0)
    # closed form of the least power of straight flight at a fixed propulsive efficiency
    k = 1.0 / (math.pi * a.oswald_efficiency * a.aspect_ratio)
    v_mp = math.sqrt(2 * a.mass_kg * G0_MPS2 / (rho * a.wing_area_m2)) * (k / (3 * a.cd0)) ** 0.25
    assert min_power_airspeed_mps(a, rho, 5.0, 60.0) == pytest.approx(v_mp, rel=1e-4)
    floor = zephyr.fdm.stall_margin * stall_speed_mps(a, rho)
    assert v_mp < floor  # zephyr-class's least power lies below its stall floor: the floor is flown
    assert orbit_airspeed_mps(zephyr) == pytest.approx(floor, rel=1e-9)
    traj = ae.simulate_schedule(zephyr, rule_schedule(zephyr, "orbit"), hours=6.0)
    level = (traj.altitude_m == zephyr.station.altitude_min_m) & (traj.time_h > traj.time_h[0] + 0.5)  # captured
    tan_phi = floor**2 / (G0_MPS2 * zephyr.station.orbit_radius_m)
    expected_w = flight_power_turn(a, rho, floor, 1.0, 0.0, math.sqrt(1 + tan_phi**2))[4]
    assert np.allclose(traj.out_w[level][:-1], expected_w, rtol=0.02)  # the wind's bank varies it a little


def test_the_gravity_rule_stores_mg_dh_and_climbs_only_with_what_would_be_curtailed():
    sc = ae.load_scenario("zephyr-class", NOON_FULL)
    m, floor = sc.airframe.mass_kg, sc.station.altitude_min_m
    orbit_t = ae.simulate_schedule(sc, rule_schedule(sc, "orbit"))
    gravity = ae.simulate_schedule(sc, rule_schedule(sc, "gravity"))
    assert np.allclose(gravity.potential_wh, m * G0_MPS2 * (gravity.altitude_m - floor) / 3600.0)
    assert gravity.altitude_m.max() == pytest.approx(sc.station.altitude_max_m, abs=1.0)
    climbing = np.diff(gravity.altitude_m) > 0.01
    b = sc.battery
    usable = np.array([usable_capacity_wh(b, t, q) for t, q in zip(gravity.pack_temperature_k, gravity.pack_cycles)])
    # a climb spends no stored charge to speak of: the pack is full (what it can hold in the cold, after its fade)
    assert np.all((gravity.energy_wh / usable)[:-1][climbing] > 0.99)
    # the store pays at night: the night's low is higher than the orbit's by most of m g dh
    store_pp = 100 * potential_energy_wh(sc.airframe, sc.station.altitude_max_m, floor) / sc.battery.capacity_wh
    gain_pp = 100 * (gravity.soc.min() - orbit_t.soc.min())
    assert 0.6 * store_pp < gain_pp < store_pp / 0.78  # the propeller and motor, 0.79-0.81 here


@pytest.mark.slow
def test_an_unknown_controller_is_a_one_line_error(tmp_path):
    r = subprocess.run([sys.executable, "-m", "aether_fdm.simulate", "--controller", "spiral", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "--controller" in r.stderr and "spiral" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()
    with pytest.raises(InputError, match="unknown controller 'spiral'"):
        rule_schedule(ae.load_scenario("seed"), "spiral")


# ---------------------------------------------------------------------------- format 2


def test_a_format_2_file_round_trips_and_flies_like_its_rows(zephyr, tmp_path):
    rows = np.array([
        command_row("orbit", 22.0, 18500.0, 0.0, 1000.0, -500.0, 2000.0, -1.0),
        command_row("racetrack", 21.5, gd.GRAVITY, 0.3, 0.0, 0.0, 1000.0, 1.0, 3000.0, True, 26.0, math.radians(2.5)),
        command_row("heading", 24.0, 19000.0, math.radians(135.0)),
    ])  # fmt: skip
    schedule = PatternSchedule(2.0, rows)
    path = tmp_path / "plan.json"
    ae.save_schedule(path, schedule, scenario="zephyr-class")
    doc = json.loads(path.read_text())
    assert doc["format"] == "aether-schedule/2" and doc["segments"][1]["altitude"] == "gravity"
    assert doc["segments"][1]["sun_climb_deg"] == pytest.approx(2.5) and "sun_climb_deg" not in doc["segments"][0]
    back = ae.load_schedule(path, zephyr)
    np.testing.assert_array_equal(np.nan_to_num(back.rows, nan=-1), np.nan_to_num(rows, nan=-1))
    a, b = ae.simulate_schedule(zephyr, schedule), ae.simulate_schedule(zephyr, back)
    np.testing.assert_array_equal(a.data, b.data)


def test_format_1_files_still_load_as_schedules(zephyr, tmp_path):
    doc = {"format": "aether-schedule/1", "segment_hours": 2.0,
           "segments": [{"airspeed_mps": 25.0, "heading_deg": 180.0, "pitch_deg": 0.0}] * 12}  # fmt: skip
    s = schedule_from_dict(doc, "old.json", zephyr)
    assert isinstance(s, ae.Schedule) and s.controls().shape == (12, 3)


BAD_SEGMENTS = [
    ({"radius_m": 100.0}, "radius_m: 100 m is tighter than the bank limit"),
    ({"altitude_m": 25000.0}, "altitude_m: 25000 m is outside the altitude band"),
    ({"center_north_m": 48000.0}, "beyond its 50 km radius"),
    ({"pattern": "spiral"}, "pattern: expected one of"),
    ({"turn": "left"}, "turn: expected one of"),
    ({"airspeed_mps": 50.0}, "airspeed_mps: 50 m/s is outside"),
    ({"colour": "red"}, "colour: unknown field"),
    ({"sun_climb_deg": 6.0}, "sun_climb_deg: 6 deg is steeper than the scenario's pitch bound 5 deg"),
    ({"sun_climb_deg": -1.0}, "sun_climb_deg: -1 deg is outside [0, 45]"),
]


@pytest.mark.slow
@pytest.mark.parametrize("change, message", BAD_SEGMENTS)
def test_a_bad_format_2_segment_is_one_line_naming_it(tmp_path, change, message):
    seg = {"pattern": "orbit", "center_north_m": 0.0, "center_east_m": 0.0, "radius_m": 3000.0, "turn": "cw",
           "airspeed_mps": 22.0, "altitude_m": 18000.0, **change}  # fmt: skip
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({"format": "aether-schedule/2", "segment_hours": 1.0, "segments": [seg]}))
    r = subprocess.run([sys.executable, "-m", "aether_fdm.simulate", "--schedule", str(path), "--scenario",
                        "zephyr-class", "--out", str(tmp_path / "o")], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and f"{path}: segments[0]." in r.stderr and message in r.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    "target, message, extra",
    [("{folder}/none/z.plan", "no such folder", []), ("{folder}", "is a folder", []),
     ("{folder}/exists.plan", "exists", []),
     # found by a hostile probe: the export replaced the run's own best.json, and with --force a
     # FIFO or a symlink (as root, /dev/null would go) by a regular file
     ("{folder}/o/best.json", "inside --out", []), ("{folder}/fifo", "not a regular file", ["--force"]),
     ("{folder}/link", "not a regular file", ["--force"])],
)  # fmt: skip
def test_a_plan_file_that_cannot_be_written_stops_before_the_run(tmp_path, target, message, extra):
    (tmp_path / "exists.plan").write_text("mine")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "link").symlink_to(tmp_path / "exists.plan")
    if "/o/" in target:
        (tmp_path / "o").mkdir()
    target = target.format(folder=tmp_path)
    r = subprocess.run([sys.executable, "-m", "aether_fdm.optimize", "--out", str(tmp_path / "o"), "--export-qgc",
                        target, "--quiet", *extra], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and r.stderr.startswith(f"error: --export-qgc {target}: ") and message in r.stderr
    assert (tmp_path / "exists.plan").read_text() == "mine" and (tmp_path / "link").is_symlink()
    assert (tmp_path / "fifo").is_fifo()
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


# ---------------------------------------------------------------------------- energy plans


def test_an_energy_plans_variables_round_trip_through_its_rows(zephyr):
    from aether_fdm.planning.planner import ENERGY_VARS, energy_box, energy_rows, energy_vector, rule_vectors

    lower, upper, _ = energy_box(zephyr, 24)
    rng = np.random.default_rng(5)
    x = lower + rng.random((8, lower.size)) * (upper - lower)
    x[:, 3::ENERGY_VARS] = np.round(x[:, 3::ENERGY_VARS])  # the gravity switch as the rows keep it
    x[:, 0::ENERGY_VARS] = rng.uniform(lower[0], 26.0, (8, 24))  # below the cap of the toward-sun airspeed (35 m/s)
    x[:, 2::ENERGY_VARS] = np.where(rng.random((8, 24)) < 0.5, 1.0, rng.uniform(1.05, 1.3, (8, 24)))  # orbit: 1
    for xi, rows in zip(x, energy_rows(zephyr, x)):
        back = energy_vector(rows, 20000.0).reshape(-1, ENERGY_VARS)
        want = xi.reshape(-1, ENERGY_VARS)
        keep = want[:, 3] < 0.5  # a gravity segment's target is not kept
        np.testing.assert_allclose(back[:, [0, 2, 3, 4, 5]], want[:, [0, 2, 3, 4, 5]], rtol=1e-12)
        np.testing.assert_allclose(back[keep, 1], want[keep, 1], rtol=1e-12)
        reach = rows[:, gd.K_RADIUS] + rows[:, gd.K_HALF_LENGTH]  # every pattern inside 80 % of the station
        assert np.all(reach <= 0.8 * zephyr.station.radius_m + 1e-6) and np.all(rows[:, gd.K_RADIUS] > 0)
    assert upper[5] == pytest.approx(40_000.0) and upper[4] == pytest.approx(zephyr.bounds.pitch_max_rad)
    for rule in energy_rows(zephyr, rule_vectors(zephyr, 3)):  # the rules keep the scenario's 3 km circle
        assert np.all(rule[:, gd.K_KIND] == gd.ORBIT) and np.all(rule[:, gd.K_RADIUS] == zephyr.station.orbit_radius_m)
        assert np.all(rule[:, gd.K_SUN_CLIMB] == 0.0)


def test_an_energy_plan_is_never_worse_than_the_rules_on_its_forecast():
    sc = ae.load_scenario("zephyr-class", NOON_FULL).with_options(particles=12, iterations=8)
    plan = ae.optimize_schedule(sc, seed=3, refine_rounds=2)
    assert isinstance(plan.schedule, PatternSchedule)
    costs = {
        name: ae.compute_metrics(sc, ae.simulate_schedule(sc, rule_schedule(sc, name)))["cost"]
        for name in ("orbit", "gravity")
    }
    assert plan.fun <= min(costs.values()) + 1e-9
    m = ae.compute_metrics(sc, ae.simulate_schedule(sc, plan.schedule))
    assert m["cost"] == pytest.approx(plan.fun, rel=1e-9)
    assert m["final_total_energy_kwh"] >= m["initial_total_energy_kwh"] - 1e-9  # a day that can repeat


def test_the_glide_path_is_the_drag_over_the_weight(zephyr):
    a, rho = zephyr.airframe, density_scalar(20000.0)
    s = glide_sine(a, rho, 25.0, 1.0)
    d = flight_power_turn(a, rho, 25.0, math.sqrt(1 - s * s), s, 1.0)[2]
    assert s == pytest.approx(-d / (a.mass_kg * G0_MPS2), rel=1e-5)  # one fixed-point step
    # and a power-off glide spends no propulsion power
    level_w = flight_power_turn(a, rho, 25.0, 1.0, 0.0, 1.0)[3]
    assert flight_power_turn(a, rho, 25.0, math.sqrt(1 - s * s), s, 1.0)[3] < 1e-5 * level_w


@pytest.mark.parametrize("controller", ["orbit", "gravity"])
def test_an_operators_rule_never_flies_a_circle_tighter_than_its_bank_limit(tmp_path, controller):
    """Found by a hostile probe: station.orbit_radius 0.3 km on byu-aquila flew a 343 m circle at
    30.7 m/s, a 16 deg bank against its 5 deg limit; R = V^2 / (g tan 5 deg) = 1100 m is the
    tightest it can fly, so the scenario is refused (as the same circle in format 2 is)."""
    text = (resources.files("aether_fdm.scenarios") / "byu-aquila.toml").read_text()
    path = tmp_path / "tight.toml"
    path.write_text(text.replace('orbit_radius     = { value = 2.9, unit = "km" }',
                                 'orbit_radius     = { value = 0.3, unit = "km" }'))  # fmt: skip
    v = orbit_airspeed_mps(ae.load_scenario(str(path)))
    tightest = v * v / (G0_MPS2 * math.tan(math.radians(5.0)))
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "aether_fdm.simulate", "--controller", controller, "--scenario",
                        str(path), "--hours", "1", "--out", str(out)], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert f"{path}: station.orbit_radius: 300 m is tighter than the bank limit 5 deg" in r.stderr
    assert f"(at least {tightest:.0f} m)" in r.stderr and not out.exists()
    with pytest.raises(InputError, match="station.orbit_radius"):
        rule_schedule(ae.load_scenario(str(path)), controller, 1.0)

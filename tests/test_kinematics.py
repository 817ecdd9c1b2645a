"""The swarm simulator against closed-form flights."""

import math
from dataclasses import replace

import numpy as np
import pytest

from aether_fdm.evaluation.metrics import compute_metrics, energy_ledger
from aether_fdm.physics.aerodynamics import flight_power
from aether_fdm.physics.atmosphere import density_kgpm3
from aether_fdm.planning import kinematics as kin
from aether_fdm.planning import trajectory as tr
from aether_fdm.planning.planner import upwind_schedule
from aether_fdm.planning.schedule import Schedule
from aether_fdm.winds.fields import LinearShearWind


def still_air(scenario):
    return scenario.with_wind(LinearShearWind(0.0, 0.0, 6.0, 24.0, 0.0, 20000.0))


def constant(v, heading_deg, pitch_deg, hours=2.0, segments=1):
    return Schedule(
        hours / segments,
        np.full(segments, v),
        np.full(segments, math.radians(heading_deg)),
        np.full(segments, math.radians(pitch_deg)),
    )


def test_zero_wind_straight_flight_covers_v_t(seed):
    traj = kin.simulate_schedule(still_air(seed), constant(25.0, 90.0, 0.0, hours=2.0), closed_loop=False)
    assert traj.y_m[-1] == pytest.approx(25.0 * 7200.0, rel=1e-12)  # heading 090 flies east
    assert abs(traj.x_m[-1]) < 1e-6 and traj.altitude_m[-1] == 20000.0


def test_constant_schedule_open_loop_matches_hand_computation(seed):
    # 3 h from midnight (no sun), heading 180 into the seed wind, level at 20 km
    v, hours = 22.0, 3.0
    traj = kin.simulate_schedule(seed, constant(v, 180.0, 0.0, hours=hours, segments=3), closed_loop=False)
    t = np.arange(traj.n_steps) * traj.dt_s / 3600.0
    wind = 20.0 + 5.0 * np.sin(2 * math.pi * (t - 6.0) / 24.0)  # at 20 km
    x_hand = np.sum(wind - v) * traj.dt_s
    assert traj.x_m[-1] == pytest.approx(x_hand, rel=1e-9)
    # closed form of the wind integral, to the Euler step's accuracy
    w_int = 20.0 * hours - 5.0 * 24.0 / (2 * math.pi) * (
        math.cos(2 * math.pi * (hours - 6) / 24) - math.cos(2 * math.pi * -6 / 24)
    )
    assert traj.x_m[-1] == pytest.approx((w_int - v * hours) * 3600.0, rel=2e-3)
    p_out = flight_power(seed.airframe, density_kgpm3(20000.0), v, 0.0)[4]
    e0 = seed.battery.initial_soc * seed.battery.capacity_wh
    assert traj.energy_wh[-1] == pytest.approx(e0 - p_out * hours, rel=1e-12)


def test_climb_at_constant_pitch_and_heading_90_moves_east(seed):
    traj = kin.simulate_schedule(still_air(seed), constant(30.0, 90.0, 3.0, hours=0.5), closed_loop=False)
    assert traj.altitude_m[-1] - 20000.0 == pytest.approx(30.0 * math.sin(math.radians(3.0)) * 1800.0)
    assert traj.y_m[-1] == pytest.approx(30.0 * math.cos(math.radians(3.0)) * 1800.0)


def test_swarm_call_matches_single_calls(seed):
    rng = np.random.default_rng(4)
    base = upwind_schedule(seed).controls()
    controls = base + rng.normal(0.0, 1.0, (5, 12, 3)) * [2.0, 0.3, 0.02]
    summary, trajs = kin.fly_swarm(seed, controls, 2.0, record=True)
    for p in range(5):
        single = kin.simulate_schedule(seed, Schedule.from_controls(controls[p], 2.0))
        assert np.array_equal(single.summary, summary[p])
        np.testing.assert_array_equal(single.data[:, 1:], trajs[p][:, 1:])


def test_summary_and_metrics_agree(seed):
    traj = kin.simulate_schedule(seed, upwind_schedule(seed))
    m = compute_metrics(seed, traj)
    s = traj.summary
    assert m["avg_distance_km"] == pytest.approx(s[tr.S_DISTANCE_INTEGRAL] / s[tr.S_DURATION] / 1000.0, rel=1e-12)
    assert m["max_distance_km"] == pytest.approx(s[tr.S_DISTANCE_MAX] / 1000.0)
    assert m["min_soc_pct"] == pytest.approx(100 * s[tr.S_SOC_MIN])
    assert m["stall_time_pct"] == pytest.approx(100 * s[tr.S_STALL_TIME] / s[tr.S_DURATION])
    assert m["cost_tracking_km_h"] == pytest.approx(m["avg_distance_km"] * 24.0)


def test_upwind_schedule_holds_station_and_reproduces_document_energy(seed):
    m = compute_metrics(seed, kin.simulate_schedule(seed, upwind_schedule(seed)))
    assert m["avg_distance_km"] < 1.5 and m["station_ok"] and m["altitude_ok"]
    assert m["solar_energy_kwh"] == pytest.approx(84.2, abs=0.1)
    assert 21 <= m["consumed_energy_kwh"] <= 33  # physics notes: the document's fixed-heading day
    assert 33 <= m["min_soc_pct"] <= 40
    assert m["stall_time_pct"] > 30  # much of the seed's upwind day is flown below stall speed


@pytest.mark.parametrize("eta", [1.0, 0.85])
def test_energy_ledger_closes_with_saturation_losses_and_an_empty_battery(seed, eta):
    bat = seed.battery._replace(charge_efficiency=eta, discharge_efficiency=eta)
    for capacity_wh, soc0 in [(50000.0, 0.5), (4000.0, 0.2)]:  # the small battery fills and empties
        sc = replace(seed, battery=bat._replace(capacity_wh=capacity_wh, initial_soc=soc0))
        traj = kin.simulate_schedule(sc, constant(33.0, 200.0, 0.0, hours=48.0, segments=24))
        m = compute_metrics(sc, traj)
        flows = energy_ledger(traj)
        assert m["energy_ledger_error_pct"] < 1e-9
        if capacity_wh == 4000.0:
            assert flows["unserved"] > 0 and flows["curtailed"] > 0 and not m["battery_ok"]
        if eta < 1:
            assert flows["losses"] > 0


def test_guidance_brings_a_drifting_aircraft_back(seed):
    # heading north with the wind: open loop drifts away, closed loop turns back at 30-45 km
    sched = constant(30.0, 0.0, 0.0, hours=24.0, segments=12)
    open_m = compute_metrics(seed, kin.simulate_schedule(seed, sched, closed_loop=False))
    closed = kin.simulate_schedule(seed, sched, closed_loop=True)
    closed_m = compute_metrics(seed, closed)
    assert open_m["max_distance_km"] > 1000
    # it settles where the blended heading cancels the wind, inside the 45 km full-blend ring
    assert 30 < closed_m["max_distance_km"] < 45 and closed.alpha.max() > 0.5
    assert closed_m["station_ok"] and closed.distance_m[-1] < 45e3


def test_summary_of_a_recorded_trajectory_matches_the_simulators(seed):
    rng = np.random.default_rng(9)
    controls = upwind_schedule(seed).controls() + rng.normal(0.0, 1.0, (12, 3)) * [3.0, 0.5, 0.0]
    controls[:6, 2] = math.radians(2.0)  # open loop this climbs out of the band
    traj = kin.simulate_schedule(seed, Schedule.from_controls(controls, 2.0), closed_loop=False)
    again = kin.summarize(traj.data, traj.dt_s, seed.station, seed.airframe.cl_max)
    assert traj.summary[tr.S_ALTITUDE_VIOLATION_TIME] > 0 and traj.summary[tr.S_STALL_TIME] > 0
    np.testing.assert_array_equal(again, traj.summary)  # one accumulation: the same to the bit

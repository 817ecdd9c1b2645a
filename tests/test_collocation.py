"""The direct-collocation yardstick: its laws are the kernel's, its optimum is the known one."""

import math

import numpy as np
import pytest

import aether_fdm as ae
from aether_fdm.physics.aerodynamics import flight_power_turn, min_power_airspeed_mps, stall_speed_mps
from aether_fdm.physics.atmosphere import air_state_scalar
from aether_fdm.physics.battery import PackState, pack_step
from aether_fdm.physics.solar import incidence, panel_power_w, sun_beam
from aether_fdm.planning import collocation as co
from aether_fdm.planning.guidance import stall_floor_mps
from aether_fdm.planning.kinematics import initial_state

ca = pytest.importorskip("casadi")

NIGHT = {  # the seed's aircraft at night, at the band's floor, in still air: two hours
    "station.initial_altitude": {"value": 18, "unit": "km"},
    "mission.duration": {"value": 2, "unit": "h"},
    "mission.segments": 2,
    "wind.base": {"value": 0, "unit": "m/s"},
    "wind.amplitude": {"value": 0, "unit": "m/s"},
    "wind.shear": {"value": 0, "unit": "m/s/km"},
}


def point_values(scenario, state, control, time_h):
    """The collocation's point function at one point, as floats."""
    sun = co.sun_at(scenario, np.array([time_h]))[:, 0]
    f = co.point_function(ca, scenario)
    args = [state[k] for k in co.STATES] + [control[k] for k in co.CONTROLS] + [time_h, *sun]
    rates, residual, floor, cl, shaft, capacity, solar, out = (np.ravel(np.array(v, dtype=float)) for v in f(*args))
    return {"rates": rates, "residual": residual[0], "floor": floor[0], "cl": cl[0], "shaft": shaft[0],
            "capacity": capacity[0], "solar": solar[0], "out": out[0]}  # fmt: skip


@pytest.mark.parametrize("z", [18200.0, 19700.0, 20300.0, 21800.0])
@pytest.mark.parametrize("above_floor, gamma, bank", [(1.02, 0.0, 0.0), (1.15, 0.06, 0.1), (1.3, -0.02, -0.2)])
def test_flight_and_panels_are_the_kernels(z, above_floor, gamma, bank):
    """On the flight the band allows (from the stall floor to the airspeed bound)."""
    sc = ae.load_scenario("zephyr-class")
    a = sc.airframe
    v = min(above_floor * stall_floor_mps(sc.guidance, z), sc.guidance.airspeed_max_mps)
    time_h = 7.3  # a low morning sun: the tilt matters
    state = {"x": 0.0, "y": 0.0, "z": z, "psi": 1.1, "energy_wh": 5000.0, "temperature_k": 280.0}
    control = {"airspeed": v, "bank": bank, "gamma": gamma, "pack_w": 0.0, "curtailed_w": 0.0}
    p = point_values(sc, state, control, time_h)
    rho, mu, _ = air_state_scalar(z)
    cl, cd, drag, prop_w, out_w = flight_power_turn(a, rho, v, math.cos(gamma), math.sin(gamma), 1 / math.cos(bank), mu)
    # the atmosphere and the lift: exactly, but for the layers' corner at 20 km rounded over 100 m
    exact = 1e-9 if abs(z - 20000.0) > 1000.0 else 1e-4
    assert p["cl"] == pytest.approx(cl, rel=exact)
    # the drag table's polynomial: within its fit (1.4 % at most over the band's flight)
    assert p["shaft"] == pytest.approx(drag * v + a.mass_kg * 9.80665 * v * math.sin(gamma), rel=0.015)
    assert p["out"] == pytest.approx(out_w, rel=0.025)  # with the propeller's fit; no heater at 280 K
    beam, sn, se, su = sun_beam(sc.sun, time_h)
    aoa = (cl - a.cl0) / a.lift_slope_per_rad
    cos_i = incidence(sn, se, su, math.cos(1.1), math.sin(1.1), math.cos(gamma + aoa), math.sin(gamma + aoa),
                      math.cos(bank), math.sin(bank))  # fmt: skip
    assert beam > 0
    assert p["solar"] == pytest.approx(panel_power_w(sc.sun, beam * max(0.0, cos_i)), rel=exact)
    # the kinematics: ground velocity = air velocity + wind, the turn rate of the bank
    w_n, w_e = sc.weather.forecast.velocity_mps(0.0, 0.0, z, time_h)
    assert p["rates"][0] == pytest.approx(v * math.cos(gamma) * math.cos(1.1) + w_n, rel=1e-12)
    assert p["rates"][1] == pytest.approx(v * math.cos(gamma) * math.sin(1.1) + w_e, rel=1e-12)
    assert p["rates"][3] == pytest.approx(9.80665 * math.tan(bank) / v, abs=1e-15)


@pytest.mark.parametrize("net_w", [2500.0, 300.0, -400.0, -1800.0])
@pytest.mark.parametrize("temperature_k", [274.15, 290.0])
def test_pack_is_the_kernels(net_w, temperature_k):
    """The cells' chemical power, the heater and the heat balance against ``pack_step`` over a
    second (its exact step, at the same bus power)."""
    sc = ae.load_scenario("zephyr-class")
    b = sc.battery
    energy = 0.55 * b.capacity_wh
    state = {"x": 0.0, "y": 0.0, "z": 19000.0, "psi": 0.0, "energy_wh": energy, "temperature_k": temperature_k}
    control = {"airspeed": 26.0, "bank": 0.0, "gamma": 0.0, "pack_w": net_w, "curtailed_w": 0.0}
    p = point_values(sc, state, control, 0.0)  # midnight: no sun
    rho, mu, t_air = air_state_scalar(19000.0)
    flight_w = flight_power_turn(sc.airframe, rho, 26.0, 1.0, 0.0, 1.0, mu)[4]
    load = 1000.0  # any load; the kernel adds its heater to it
    dt_h = 1.0 / 3600.0
    kernel_heater = pack_step(b, PackState(energy, temperature_k, 0.0), 0.0, 0.0, 250.0, dt_h)[4]
    assert (kernel_heater > 0) == (temperature_k < 275)  # in the thermostat's band, and above it
    assert p["out"] == pytest.approx(flight_w + kernel_heater, rel=0.01)  # the smoothed thermostat, the fits
    solar = load + kernel_heater + net_w
    new, curt, loss, unserved, h, volt, amp = pack_step(b, PackState(energy, temperature_k, 0.0), solar, load,
                                                         t_air, dt_h)  # fmt: skip
    assert curt == unserved == 0.0
    chemical_w = (new.energy_wh - energy) / dt_h
    assert p["rates"][4] * 3600.0 == pytest.approx(chemical_w, rel=2e-3)  # the OCV's polynomial: 0.2 %
    assert p["rates"][5] == pytest.approx((new.temperature_k - temperature_k) * 3600.0 / 3600.0, rel=0.02, abs=1e-7)


def test_the_known_optimum_at_night_is_level_flight_at_the_minimum_power_speed():
    """Still air, no sun, at the band's floor: the least energy is level, wings-level flight at
    the airspeed of least power (golden-section search of the kernel's own power) or, where
    that is below the stall (the seed's aircraft at 18 km: 17.2 m/s), at CL_max."""
    sc = ae.load_scenario("seed", NIGHT)
    start = initial_state(sc)
    times, _ = co.node_times(sc)
    n = len(times)
    guess = {"x": 20.0 * 3600.0 * (times - times[0]), "y": 0.0 * times, "z": 18000.0 + 0 * times,
             "psi": 0.0 * times, "energy_wh": start.energy_wh - 0 * times, "temperature_k": 298.15 + 0 * times,
             "airspeed": 20.0 + 0 * times, "bank": 0 * times, "gamma": 0 * times, "pack_w": -700.0 + 0 * times,
             "curtailed_w": 0 * times}  # fmt: skip
    r = co.collocate(sc, guess, start, reach_m=1e7)
    assert r.success, r.status
    rho, mu, _ = air_state_scalar(18000.0)
    v_mp = max(min_power_airspeed_mps(sc.airframe, rho, 1.0, 60.0, mu_pas=mu), stall_speed_mps(sc.airframe, rho))
    p_min = flight_power_turn(sc.airframe, rho, v_mp, 1.0, 0.0, 1.0, mu)[4]
    assert np.median(r.controls["airspeed"]) == pytest.approx(v_mp, abs=0.05)
    assert np.max(np.abs(r.states["z"] - 18000.0)) < 1.0
    used_wh = start.energy_wh - r.states["energy_wh"][-1]
    assert used_wh == pytest.approx(p_min * 2.0, rel=2e-3)  # an ideal store: eta_d = 1
    assert len(r.states["x"]) == n
    # its schedule, flown by the kernel, uses the same energy
    traj = ae.simulate_schedule(sc, r.schedule(sc.mission.start_time_h))
    assert start.energy_wh - traj.energy_wh[-1] == pytest.approx(used_wh, rel=3e-3)


def test_a_schedule_written_from_the_nodes_keeps_its_targets_in_the_band():
    """IPOPT holds a bound to within its tolerance: a node at 22,000.000001 m still writes a
    target the schedule reader accepts (it refused such a file once)."""
    from aether_fdm.planning.guidance import K_ALTITUDE, K_HEADING

    times = np.linspace(12.0, 12.05, 4)
    top = 22000.0 + 1e-6
    zero = np.zeros(4)
    states = {"x": zero, "y": zero, "z": np.array([21990.0, top, top, 18000.0 - 1e-6]),
              "psi": np.array([0.0, 0.5, 1.0, 1.5]), "energy_wh": zero, "temperature_k": zero}  # fmt: skip
    controls = {"airspeed": np.full(4, 25.0), "bank": np.zeros(4), "gamma": np.zeros(4), "pack_w": np.zeros(4),
                "curtailed_w": np.zeros(4)}  # fmt: skip
    r = co.CollocationResult(times, states, controls, 0.5, 100.0, 0.0, True, "", 0, 0.0, "test",
                             band_m=(18000.0, 22000.0))  # fmt: skip
    rows = r.schedule(12.0).rows
    assert list(rows[:, K_ALTITUDE]) == [22000.0, 22000.0, 18000.0]
    assert rows[:, K_HEADING] == pytest.approx([0.25, 0.75, 1.25])  # the mid-interval air heading


@pytest.mark.slow
def test_optimize_method_collocation_end_to_end(tmp_path, capsys):
    """Two hours of the seed's night: the swarm, then the collocation from its plan and from the
    gravity rule; best.json is the better flown plan, metrics.json says which and the gap."""
    import json

    import aether_fdm.optimize as optimize
    from aether_fdm.io.cli import run
    from aether_fdm.planning.schedule import load_schedule

    sc = tmp_path / "night.toml"
    sc.write_text(
        'base = "seed"\nname = "night"\n[station]\ninitial_altitude = { value = 18, unit = "km" }\n'
        '[mission]\nduration = { value = 2, unit = "h" }\nsegments = 2\n'
    )
    out = tmp_path / "plan"
    args = ["--scenario", sc, "--out", out, "--particles", "8", "--iterations", "3", "--method", "collocation",
            "--no-figures"]  # fmt: skip
    status = run(optimize.main, [str(a) for a in args])
    text = capsys.readouterr().out
    assert status == 0
    report = json.loads((out / "metrics.json").read_text())["collocation"]
    assert [s["start"] for s in report["starts"]] == ["swarm", "gravity"]
    assert report["feasible"] and report["local_optimum"]
    assert all(s["converged"] for s in report["starts"])
    # the collocation, flown, is at least as good as the swarm's few iterations on this night
    assert report["swarm_gap_min_soc_pp"] >= -0.01
    assert "Swarm's gap" in text and "a local optimum, not a bound" in text
    schedule = load_schedule(out / "best.json")
    if report["written"] == "collocation":
        assert schedule.n_segments == 120 and schedule.segment_h == pytest.approx(1 / 60)


@pytest.mark.parametrize(
    "extra, message",
    [(["--members", "4"], "--members 4: --method collocation plans on one forecast"),
     (["--wind", "generative"], "wind.kind: --method collocation flies the linear-shear field only")],
)  # fmt: skip
def test_optimize_method_collocation_refuses_what_it_cannot_write(tmp_path, capsys, extra, message):
    import aether_fdm.optimize as optimize
    from aether_fdm.io.cli import run

    out = tmp_path / "plan"
    args = ["--scenario", "zephyr-class", "--out", out, "--method", "collocation", *extra]
    status = run(optimize.main, [str(a) for a in args])
    err = capsys.readouterr().err
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()

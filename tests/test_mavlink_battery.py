"""The battery as ground stations read it: SYS_STATUS, BATTERY_STATUS, HIGH_LATENCY2 and the BATT_
parameters from the pack's record (common.xml's units and "unknown" values), the consumed charge
counted tick by tick, a 6-DoF flight's tlog against its record, and MAVSDK and MAVProxy reading a
flight (scripts/gcs_battery_check.py) where they are installed."""

import importlib.util
import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

os.environ["MAVLINK20"] = "1"  # before pymavlink.mavutil picks its wire protocol

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mav

from aether_fdm.io.scenario import load_scenario
from aether_fdm.mavlink import FlightTelemetry, VehicleInfo, flight_info, read_tlog
from aether_fdm.mavlink.messages import (
    INT16_MAX,
    UINT16_MAX,
    MessageBuilder,
    battery_type,
    cell_voltages_mv,
    centiamps,
    scenario_parameters,
)
from aether_fdm.physics.battery import Battery, pack
from aether_fdm.planning.kinematics import simulate_schedule
from aether_fdm.planning.schedule import Schedule
from aether_fdm.planning.trajectory import FDM_CHANNELS
from aether_fdm.planning.trajectory import FDM_INDEX as _COL
from aether_fdm.sixdof.flight import fly_schedule

ROOT = Path(__file__).resolve().parents[1]
SCHEDULE = Schedule(0.25, np.array([27.0, 28.0]), np.radians([180.0, 200.0]), np.radians([0.0, 1.0]))


@pytest.fixture(scope="module")
def zephyr():
    return load_scenario("zephyr-class")


def received_voltage_v(voltages, voltages_ext):
    """The pack voltage as MAVSDK, MAVProxy and QGroundControl add it up [V]."""
    return 1e-3 * (sum(v for v in voltages if v != UINT16_MAX) + sum(v for v in voltages_ext if v != 0))


def read_tlog_bytes(tmp_path, data):
    path = tmp_path / "flight.tlog"
    path.write_bytes(data)
    return read_tlog(path)


def battery_row(**values):
    row = np.zeros(len(FDM_CHANNELS))
    for name, value in values.items():
        row[_COL[name]] = value
    return row


def test_cell_voltages_per_cell_up_to_14_cells_and_the_total_beyond():
    # 14s: cells 1-10 in voltages, 11-14 in voltages_ext, each the pack's share
    assert cell_voltages_mv(14, 52.5) == ([3750] * 10, [3750] * 4)
    # fewer cells: the unused ones UINT16_MAX in voltages and 0 ("not present") in voltages_ext
    assert cell_voltages_mv(6, 25.2) == ([4200] * 6 + [UINT16_MAX] * 4, [0] * 4)
    assert cell_voltages_mv(12, 48.0) == ([4000] * 10, [4000, 4000, 0, 0])
    # a measured 0 V is 0 in voltages but 1 in voltages_ext (0 there means no cell)
    assert cell_voltages_mv(14, 0.0) == ([0] * 10, [1] * 4)
    # 96 cells do not fit: the pack's voltage in cell 0, UINT16_MAX - 1 mV a field and the rest next
    voltages, ext = cell_voltages_mv(96, 359.3003)
    assert voltages == [65534] * 5 + [359_300 - 5 * 65534] + [UINT16_MAX] * 4 and ext == [0] * 4
    assert cell_voltages_mv(96, 65.534) == ([65534] + [UINT16_MAX] * 9, [0] * 4)
    # into voltages_ext beyond 655 V, and unknown beyond the 14 fields' 917.476 V
    voltages, ext = cell_voltages_mv(200, 800.0)
    assert voltages == [65534] * 10 and ext == [65534, 65534, 800_000 - 12 * 65534, 0]
    unknown = ([UINT16_MAX] * 10, [0] * 4)
    assert cell_voltages_mv(250, 1000.0) == unknown
    assert cell_voltages_mv(0, 0.0) == unknown and cell_voltages_mv(14, math.nan) == unknown
    # what a receiver adds up is the pack's voltage, to half a millivolt a field
    for n, v in ((14, 57.42), (7, 25.9), (96, 402.5472), (96, 240.5856), (200, 800.0)):
        voltages, ext = cell_voltages_mv(n, v)
        assert received_voltage_v(voltages, ext) == pytest.approx(v, abs=0.5e-3 * min(n, 14))


def test_currents_are_centiamps_positive_discharging_and_never_the_unknown_value():
    assert (centiamps(2.5), centiamps(-3.0), centiamps(0.0)) == (250, -300, 0)
    assert centiamps(-0.01) == -2  # a measured -1 cA would read as "not measured"
    assert (centiamps(1000.0), centiamps(-1000.0)) == (32767, -32768)  # clamped, not rolled over
    assert centiamps(math.nan) == -1


def test_battery_type_is_the_packs_chemistry(seed, zephyr):
    assert battery_type(seed.battery) == battery_type(zephyr.battery) == mav.MAV_BATTERY_TYPE_LION  # NMC
    lfp = pack(5000.0, 0.5, 0.1, 0.95, 0.95, "lfp", 16, 0.002, 3.0, 0.9)
    assert battery_type(lfp) == mav.MAV_BATTERY_TYPE_LIFE
    assert battery_type(Battery(5000.0, 0.5, 0.1, 0.95, 0.95)) == mav.MAV_BATTERY_TYPE_UNKNOWN  # no cells


def test_a_store_without_cells_sends_the_specs_unknown_values(seed):
    ideal = replace(seed, battery=Battery(50_000.0, 0.5, 0.1, 1.0, 1.0))
    row = battery_row(soc=0.423, energy_wh=21_150.0, solar_w=100.0, out_w=600.0)
    b = MessageBuilder(ideal, epoch_us=0)
    b.count_charge(0.0, row)
    b.count_charge(3600.0, row)
    bat = b.build("BATTERY_STATUS", 3600.0, row)
    assert bat.voltages == [UINT16_MAX] * 10 and bat.voltages_ext == [0] * 4
    assert (bat.current_battery, bat.current_consumed, bat.temperature) == (-1, -1, INT16_MAX)
    assert bat.type == mav.MAV_BATTERY_TYPE_UNKNOWN and bat.battery_function == mav.MAV_BATTERY_FUNCTION_ALL
    # what the store does know: its energy and state of charge
    assert bat.energy_consumed == round((0.5 * 50_000 - 21_150) * 36) and bat.battery_remaining == 42
    assert bat.time_remaining == round(21_150 * 3600 / 500)  # s at the 500 W net draw
    sys_status = b.build("SYS_STATUS", 3600.0, row)
    assert (sys_status.voltage_battery, sys_status.current_battery, sys_status.battery_remaining) == (
        UINT16_MAX,
        -1,
        42,
    )
    params = dict(scenario_parameters(ideal, SCHEDULE, 0.5, True, 30.0))
    assert params["BATT_CELLS"] == 0 and not {"BATT_CAP_AH", "BATT_RES_MOHM", "BATT_USABLE_PCT"} & set(params)


def test_a_14_cell_pack_reports_each_cell_its_current_and_time_left(zephyr):
    bat_p = zephyr.battery
    energy_wh = 0.3 * bat_p.capacity_wh
    row = battery_row(soc=0.3, energy_wh=energy_wh, solar_w=0.0, out_w=820.0, pack_voltage_v=53.2, pack_current_a=16.0)
    b = MessageBuilder(zephyr, epoch_us=0)
    bat = b.build("BATTERY_STATUS", 0.0, row)
    assert bat.voltages == [3800] * 10 and bat.voltages_ext == [3800] * 4 and bat.current_battery == 1600
    assert bat.type == mav.MAV_BATTERY_TYPE_LION and bat.charge_state == mav.MAV_BATTERY_CHARGE_STATE_OK
    # empty at the cells' present draw, OCV I = (V + I R) I: the resistive loss counts
    drawn_w = (53.2 + 16.0 * bat_p.resistance_ohm) * 16.0
    assert bat.time_remaining == round(energy_wh * 3600 / drawn_w)
    sys_status = b.build("SYS_STATUS", 0.0, row)
    assert (sys_status.voltage_battery, sys_status.current_battery, sys_status.battery_remaining) == (53_200, 1600, 30)
    # charging in the sun: a negative current, no time to empty
    row[_COL["solar_w"]], row[_COL["pack_voltage_v"]], row[_COL["pack_current_a"]] = 2000.0, 55.1, -20.5
    bat = b.build("BATTERY_STATUS", 0.0, row)
    assert bat.charge_state == mav.MAV_BATTERY_CHARGE_STATE_CHARGING
    assert (bat.current_battery, bat.time_remaining) == (-2050, 0) and bat.voltages[0] == round(55_100 / 14)
    # discharging again: the charge state against the 10 % floor
    row[_COL["solar_w"]], row[_COL["pack_current_a"]] = 0.0, 16.0
    for soc, state in (
        (0.15, mav.MAV_BATTERY_CHARGE_STATE_LOW),
        (0.05, mav.MAV_BATTERY_CHARGE_STATE_CRITICAL),
        (0.0, mav.MAV_BATTERY_CHARGE_STATE_EMERGENCY),
    ):
        row[_COL["soc"]], row[_COL["energy_wh"]] = soc, soc * bat_p.capacity_wh
        assert b.build("BATTERY_STATUS", 0.0, row).charge_state == state
    assert b.build("BATTERY_STATUS", 0.0, row).time_remaining == 0  # empty
    # the parameters a ground station needs to read the pack
    params = dict(scenario_parameters(zephyr, SCHEDULE, 0.5, True, 30.0))
    assert params["BATT_CELLS"] == 14 and params["BATT_CAP_AH"] == pytest.approx(bat_p.capacity_ah, rel=1e-6)
    assert params["BATT_RES_MOHM"] == pytest.approx(1e3 * bat_p.resistance_ohm, rel=1e-6)
    assert params["BATT_USABLE_PCT"] == pytest.approx(90.0)


def test_consumed_charge_is_the_net_charge_out_of_the_pack_since_the_start(tmp_path, zephyr):
    """10 A out for 300 s, then 20 A in: the consumed charge climbs to 833 mAh and falls below
    zero (the sun has put more in than was drawn), in the tlog and in the live message."""
    tel = FlightTelemetry(zephyr, VehicleInfo(), epoch_us=1_700_000_000_000_000)
    current_a = lambda t_s: 10.0 if t_s < 300 else -20.0  # noqa: E731
    expected_mah = lambda t_s: 1e3 * (10.0 * min(t_s, 300) - 20.0 * max(0, t_s - 300)) / 3600  # noqa: E731
    for t_s in range(600):
        charging = t_s >= 300
        row = battery_row(
            soc=0.5,
            energy_wh=0.5 * zephyr.battery.capacity_wh,
            solar_w=2000.0 if charging else 0.0,
            out_w=700.0,
            pack_voltage_v=53.0,
            pack_current_a=current_a(t_s),
        )
        tel.on_tick(float(t_s), row)
    assert tel.source("BATTERY_STATUS").current_consumed == round(expected_mah(599)) == -828
    tel.finish()
    logged = [(t_us, m) for t_us, m in read_tlog_bytes(tmp_path, tel.tlog.getvalue()).decode({147})]
    assert len(logged) >= 20  # every 30 s and at the change to CHARGING
    for t_us, m in logged:
        t_s = (t_us - 1_700_000_000_000_000) / 1e6
        assert m.current_consumed == round(expected_mah(t_s)), t_s
        assert m.current_battery == round(100 * current_a(t_s))
    assert max(m.current_consumed for _, m in logged) == 833
    # a consumption that rounds to -1 mAh, the field's "not provided", goes as -2
    tel.builder.consumed_ah = -0.001
    assert tel.source("BATTERY_STATUS").current_consumed == -2


def test_a_seed_flights_tlog_carries_the_recorded_pack(tmp_path, seed):
    """A 6-DoF flight of the seed (an ideal 96s pack at about 359 V): every BATTERY_STATUS of
    the tlog is its row's voltage, current and consumed charge, SYS_STATUS has the current but
    no voltage (above 65.534 V), HIGH_LATENCY2 the state of charge."""
    hours = 0.1
    planned = simulate_schedule(seed, SCHEDULE, hours=hours)
    info, mission = flight_info(seed, SCHEDULE, planned, hours, seed.mission.closed_loop, seed.fdm.rate_hz)
    epoch_us = 1_700_000_000_000_000
    tel = FlightTelemetry(seed, info, mission, high_latency=True, epoch_us=epoch_us)
    flight = fly_schedule(seed, SCHEDULE, hours=hours, on_tick=tel.on_tick)
    tel.finish(flight.lost)
    traj = flight.trajectory
    consumed_ah = np.concatenate(([0.0], np.cumsum(traj.pack_current_a[:-1]) * traj.dt_s / 3600.0))
    assert consumed_ah[-1] > 0.1 and 300.0 < traj.pack_voltage_v.min() < 400.0  # discharging at night
    log = read_tlog_bytes(tmp_path, tel.tlog.getvalue())
    kinds = {mav.MAVLINK_MSG_ID_BATTERY_STATUS, mav.MAVLINK_MSG_ID_SYS_STATUS, mav.MAVLINK_MSG_ID_HIGH_LATENCY2}
    seen = {kind: 0 for kind in kinds}
    for t_us, m in log.decode(kinds):
        k = int(round((t_us - epoch_us) / 1e6 / traj.dt_s))
        seen[m.get_msgId()] += 1
        current_ca = round(100 * traj.pack_current_a[k])
        if m.get_type() == "BATTERY_STATUS":
            assert received_voltage_v(m.voltages, m.voltages_ext) == pytest.approx(traj.pack_voltage_v[k], abs=5e-4)
            assert m.voltages[:5] == [65534] * 5 and m.voltages[6:] == [UINT16_MAX] * 4
            assert m.current_battery == current_ca and m.type == mav.MAV_BATTERY_TYPE_LION
            assert abs(m.current_consumed - 1e3 * consumed_ah[k]) <= 0.5 + 1e-6
            assert m.battery_remaining == round(100 * traj.soc[k]) and m.temperature == INT16_MAX
            assert m.charge_state == mav.MAV_BATTERY_CHARGE_STATE_OK and m.time_remaining > 0
        elif m.get_type() == "SYS_STATUS":
            assert (m.voltage_battery, m.current_battery) == (UINT16_MAX, current_ca)
        else:
            assert m.battery == round(100 * traj.soc[k])
    assert min(seen.values()) >= 2
    params = dict(info.params)
    assert (params["BATT_CELLS"], params["BATT_RES_MOHM"]) == (96.0, 0.0)
    assert params["BATT_CAP_AH"] == pytest.approx(seed.battery.capacity_ah, rel=1e-6)


def _tools_missing():
    if importlib.util.find_spec("mavsdk") is None:
        return "MAVSDK (pip install mavsdk) is not installed"
    from importlib.metadata import version

    if int(version("mavsdk").split(".")[0]) < 4:
        return "MAVSDK < 4 (the gRPC wrapper around mavsdk_server): the check uses the native binding"
    if not (Path(sys.executable).parent / "mavproxy.py").exists():
        return "MAVProxy (pip install MAVProxy) is not installed in this environment"
    return None


@pytest.mark.skipif(_tools_missing() is not None, reason=str(_tools_missing()))
def test_mavsdk_and_mavproxy_read_the_battery_of_a_flight(tmp_path):
    """The script flies 0.1 h of the seed at 60x (about 6 s, plus the start) with MAVSDK and
    MAVProxy listening; every battery reading of either must be a recorded row's."""
    out = tmp_path / "check.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "gcs_battery_check.py"), "--hours", "0.1", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads(out.read_text())
    readings = [r["mavsdk"] for r in result["mavsdk"]]
    assert readings and all(r["row"] is not None for r in result["mavsdk"])
    assert all(r["voltage_v"] > 300 and math.isfinite(r["current_battery_a"]) for r in readings)
    assert all(r["remaining_percent"] == 50 for r in readings)  # the seed starts at 50 %: 0.1 h costs 0.2 points
    mid, end = result["mavproxy"]
    assert mid["battery_status_row"]["t_s"] <= end["battery_status_row"]["t_s"]
    assert end["mavproxy"]["params"]["BATT_CELLS"] == 96.0 and result["tlog"]["differing"] == 0

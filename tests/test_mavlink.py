"""MAVLink telemetry over real loopback sockets: values, the ground-station protocol, the tlog,
signing, hostile input and unreachable destinations."""

import json
import math
import os
import socket
import subprocess
import sys
import threading
import time
from collections import Counter
from types import SimpleNamespace

os.environ["MAVLINK20"] = "1"  # before pymavlink.mavutil picks its wire protocol

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

import aether_fdm.fly as fly
import aether_fdm.replay as replay
from aether_fdm.io.cli import run
from aether_fdm.io.files import save_schedule
from aether_fdm.mavlink import FlightTelemetry, Vehicle, flight_info, open_links, read_tlog, stream_rates
from aether_fdm.mavlink.links import TCP_RETRY_S
from aether_fdm.mavlink.messages import (
    MODE_ALT_HOLD,
    MODE_BATTERY_EMPTY,
    MODE_RETURN,
    MODE_STALL_PROTECT,
    MessageBuilder,
    flight_mode,
    scenario_parameters,
)
from aether_fdm.mavlink.vehicle import (
    MAX_PACKETS_PER_POLL,
    POLL_INTERVAL_S,
    REPLY_BURST,
    REPLY_RATE_HZ,
    signing_key,
)
from aether_fdm.physics.geodesy import geodetic_from_local
from aether_fdm.planning.kinematics import simulate_schedule
from aether_fdm.planning.schedule import Schedule
from aether_fdm.planning.trajectory import FDM_CHANNELS
from aether_fdm.planning.trajectory import FDM_INDEX as _COL
from aether_fdm.sixdof.flight import fly_schedule

KEY = bytes(range(32))
WRONG_KEY = bytes(range(1, 33))
HOURS = 0.5


def legs(*segments, hours=0.25):
    c = np.array(segments, dtype=float)
    return Schedule(hours, c[:, 0], np.radians(c[:, 1]), np.radians(c[:, 2]))


SCHEDULE = legs((27.0, 180.0, 0.0), (28.0, 200.0, 1.0))  # south, then SSW and climbing


def setup_flight(scenario, schedule=SCHEDULE, hours=HOURS):
    planned = simulate_schedule(scenario, schedule, hours=hours)
    return flight_info(scenario, schedule, planned, hours, scenario.mission.closed_loop, scenario.fdm.rate_hz)


def ground_station(key=None):
    """A pymavlink ground station listening on a free loopback port: (connection, port)."""
    gcs = mavutil.mavlink_connection(
        "udpin:127.0.0.1:0", dialect="common", source_system=255, source_component=190, robust_parsing=True
    )
    if key is not None:
        gcs.setup_signing(key, sign_outgoing=True)
    return gcs, gcs.port.getsockname()[1]


def drain(gcs, seconds=0.3):
    """Every message waiting for ``gcs`` (and arriving within ``seconds`` of quiet)."""
    out, quiet_until = [], time.monotonic() + seconds
    while time.monotonic() < quiet_until:
        msg = gcs.recv_match(blocking=True, timeout=0.05)
        if msg is not None:
            out.append(msg)
            quiet_until = time.monotonic() + seconds
    return out


def free_port(kind=socket.SOCK_DGRAM):
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class FakeClock:
    """A wall clock that moves only when the code under test sleeps: pacing and stream rates then
    follow simulated time alone, however fast or busy the machine is."""

    def __init__(self, start_s=1000.0):
        self.now = start_s

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        self.now += seconds


@pytest.fixture(scope="module")
def streamed(seed):
    """A 0.5 h flight at unlimited speed streamed to a listening ground station."""
    info, mission = setup_flight(seed)
    gcs, port = ground_station()
    vehicle = Vehicle(open_links([f"udpout:127.0.0.1:{port}"]), info)
    tel = FlightTelemetry(seed, info, mission, vehicle=vehicle)
    flight = fly_schedule(seed, SCHEDULE, on_tick=tel.on_tick)
    tel.finish(flight.lost)
    vehicle.close()
    msgs = drain(gcs)
    gcs.close()
    return SimpleNamespace(flight=flight, tel=tel, msgs=msgs, vehicle=vehicle, info=info)


def row_at(flight, time_boot_ms):
    k = int(round(time_boot_ms / 1000.0 / flight.trajectory.dt_s))
    return flight.trajectory.data[k]


@pytest.mark.slow
def test_listener_receives_heartbeat_position_attitude_battery_matching_the_trajectory(seed, streamed):
    kinds = Counter(m.get_type() for m in streamed.msgs)
    for kind in (
        "HEARTBEAT",
        "SYS_STATUS",
        "BATTERY_STATUS",
        "GLOBAL_POSITION_INT",
        "GPS_RAW_INT",
        "ATTITUDE",
        "VFR_HUD",
        "HOME_POSITION",
        "EXTENDED_SYS_STATE",
        "WIND_COV",
        "SYSTEM_TIME",
    ):
        assert kinds[kind] >= 1, kind
    assert {(m.get_srcSystem(), m.get_srcComponent()) for m in streamed.msgs} == {(1, 1)}
    hb = [m for m in streamed.msgs if m.get_type() == "HEARTBEAT"]
    assert all(h.type == mav.MAV_TYPE_FIXED_WING and h.autopilot == mav.MAV_AUTOPILOT_GENERIC for h in hb)
    assert hb[0].system_status == mav.MAV_STATE_ACTIVE and hb[-1].system_status == mav.MAV_STATE_POWEROFF
    assert all(
        h.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED and h.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED for h in hb
    )
    st = seed.station
    positions = [m for m in streamed.msgs if m.get_type() == "GLOBAL_POSITION_INT"]
    assert len({p.time_boot_ms for p in positions}) >= 2  # decimated in simulated time, not all at t = 0
    for p in positions:
        row = row_at(streamed.flight, p.time_boot_ms)
        lat, lon = geodetic_from_local(row[_COL["x_m"]], row[_COL["y_m"]], st.latitude_deg, st.longitude_deg)
        assert p.lat == pytest.approx(lat * 1e7, abs=0.6) and p.lon == pytest.approx(lon * 1e7, abs=0.6)
        assert p.alt == pytest.approx(row[_COL["altitude_m"]] * 1e3, abs=0.6) and p.relative_alt == p.alt
        assert p.vx == pytest.approx(100 * row[_COL["ground_north_mps"]], abs=0.6)
        assert p.vz == pytest.approx(-100 * row[_COL["climb_mps"]], abs=0.6)  # NED: down is positive
        assert p.hdg == pytest.approx(math.degrees(row[_COL["heading_rad"]]) * 100 % 36000, abs=0.6)
    assert positions[-1].lat < positions[0].lat  # flying south
    for a in (m for m in streamed.msgs if m.get_type() == "ATTITUDE"):
        row = row_at(streamed.flight, a.time_boot_ms)
        assert a.roll == pytest.approx(row[_COL["roll_rad"]], abs=1e-6)
        assert a.pitch == pytest.approx(row[_COL["pitch_attitude_rad"]], abs=1e-6)
    soc_pct = 100 * streamed.flight.trajectory.soc
    for b in (m for m in streamed.msgs if m.get_type() == "BATTERY_STATUS"):
        assert soc_pct.min() - 0.5 <= b.battery_remaining <= soc_pct.max() + 0.5
        assert b.charge_state in (mav.MAV_BATTERY_CHARGE_STATE_OK, mav.MAV_BATTERY_CHARGE_STATE_CHARGING)
    home = next(m for m in streamed.msgs if m.get_type() == "HOME_POSITION")
    assert (home.latitude, home.longitude, home.altitude) == (
        round(st.latitude_deg * 1e7),
        round(st.longitude_deg * 1e7),
        0,
    )
    assert (
        next(m for m in streamed.msgs if m.get_type() == "EXTENDED_SYS_STATE").landed_state
        == mav.MAV_LANDED_STATE_IN_AIR
    )
    report = streamed.tel.report()
    assert report["packets_sent"] == len(streamed.msgs) and report["send_errors"] == 0


def test_units_and_scalings_of_every_message(seed):
    row = np.zeros(len(FDM_CHANNELS))
    values = {
        "time_h": 1.0,
        "x_m": 1500.0,
        "y_m": -2500.0,
        "altitude_m": 20123.4,
        "distance_m": 2915.5,
        "airspeed_mps": 28.0,
        "eas_mps": 7.5,
        "heading_rad": math.radians(350.26),
        "ground_north_mps": 3.0,
        "ground_east_mps": -4.0,
        "climb_mps": 0.75,
        "wind_north_mps": 12.0,
        "wind_east_mps": 5.0,
        "soc": 0.423,
        "energy_wh": 21150.0,
        "solar_w": 100.0,
        "out_w": 600.0,
        "pack_voltage_v": 350.0,  # the seed's ideal 96s pack: V = OCV, 500 W drawn
        "pack_current_a": 500.0 / 350.0,
        "roll_rad": math.radians(-10),
        "pitch_attitude_rad": math.radians(3.0),
        "throttle": 0.456,
        "airspeed_cmd_mps": 26.0,
        "heading_cmd_rad": math.radians(10.0),
        "alpha": 0.25,
        "beta": 0.0,
        "segment": 3.0,
    }
    for name, value in values.items():
        row[_COL[name]] = value
    b = MessageBuilder(seed, epoch_us=1_700_000_000_000_000)
    build = lambda name: b.build(name, 3600.0, row)  # noqa: E731
    g = build("GLOBAL_POSITION_INT")
    lat, lon = geodetic_from_local(1500.0, -2500.0, seed.station.latitude_deg, seed.station.longitude_deg)
    assert (g.time_boot_ms, g.lat, g.lon, g.alt) == (3_600_000, round(lat * 1e7), round(lon * 1e7), 20_123_400)
    assert (g.vx, g.vy, g.vz, g.hdg) == (300, -400, -75, 35026)
    v = build("VFR_HUD")
    assert (v.airspeed, v.groundspeed, v.heading, v.throttle) == (7.5, 5.0, 350, 46)  # EAS, |v_ground|, deg, %
    assert v.alt == pytest.approx(20123.4) and v.climb == 0.75
    gps = build("GPS_RAW_INT")
    assert (gps.time_usec, gps.fix_type, gps.vel, gps.cog) == (
        1_700_003_600_000_000,
        3,
        500,
        round(math.degrees(math.atan2(-4.0, 3.0)) % 360 * 100),
    )
    bat = build("BATTERY_STATUS")
    assert bat.battery_remaining == 42 and bat.charge_state == mav.MAV_BATTERY_CHARGE_STATE_OK  # floor 10 %, low < 20 %
    assert bat.energy_consumed == round((0.5 * 50000 - 21150) * 36)  # hJ since the start
    assert bat.time_remaining == round(21150 * 3600 / 500)  # s at the 500 W net draw
    assert bat.voltages[:6] == [65534] * 5 + [350_000 - 5 * 65534] and bat.voltages[6] == 65535  # 96 cells: the total
    assert bat.current_battery == 143 and bat.type == mav.MAV_BATTERY_TYPE_LION  # cA
    w = build("WIND_COV")
    assert (w.wind_x, w.wind_y, w.wind_z) == (12.0, 5.0, 0.0) and math.isnan(w.var_horiz)
    s = build("SYSTEM_TIME")
    assert (s.time_unix_usec, s.time_boot_ms) == (1_700_003_600_000_000, 3_600_000)
    hl = build("HIGH_LATENCY2")
    assert (hl.altitude, hl.target_altitude, hl.heading, hl.target_heading) == (20123, 20000, 175, 5)  # m, deg/2
    assert (hl.airspeed, hl.groundspeed, hl.windspeed) == (38, 25, 65)  # (m/s) * 5
    assert hl.airspeed_sp == round(5 * 26.0 * 7.5 / 28.0)  # commanded TAS as EAS
    assert hl.wind_heading == round((math.degrees(math.atan2(-5.0, -12.0)) % 360) / 2)  # where it blows from
    assert (hl.climb_rate, hl.battery, hl.throttle, hl.target_distance) == (8, 42, 46, 292)  # dm/s, %, %, dam
    assert hl.temperature_air == -56 and hl.custom_mode == MODE_RETURN and (hl.custom0, hl.custom2) == (25, 3)
    a = build("ATTITUDE")
    assert a.yaw == pytest.approx(math.radians(350.26) - 2 * math.pi) and a.roll == pytest.approx(math.radians(-10))
    # charging in sunshine, then the flight-mode priorities
    row[_COL["solar_w"]] = 900.0
    assert build("BATTERY_STATUS").charge_state == mav.MAV_BATTERY_CHARGE_STATE_CHARGING
    assert flight_mode(row) == MODE_RETURN and mavutil.mode_string_v10(build("HEARTBEAT")) == "Mode(101)"
    row[_COL["beta"]] = 0.1
    assert flight_mode(row) == MODE_ALT_HOLD
    row[_COL["stall_protection"]] = 1.0
    assert flight_mode(row) == MODE_STALL_PROTECT
    row[_COL["soc"]] = 0.0
    assert flight_mode(row) == MODE_BATTERY_EMPTY and build("HEARTBEAT").system_status == mav.MAV_STATE_CRITICAL
    # a lost aircraft's non-finite state still gives packable messages, with "unknown" values
    encoder = mav.MAVLink(None, 1, 1)
    lost = np.full(len(FDM_CHANNELS), np.nan)
    for name in MessageBuilder.NAMES:
        msg = b.build(name, 7.0, lost, row)
        if msg is not None:
            assert mav.MAVLink(None).parse_buffer(msg.pack(encoder))[0].get_type() == name
    assert b.build("GLOBAL_POSITION_INT", 7.0, lost).hdg == 65535 and b.build("VFR_HUD", 7.0, lost).throttle == 0


@pytest.mark.slow
def test_tlog_reads_back_with_mavutil_monotonic_and_same_counts(tmp_path, seed, streamed):
    path = tmp_path / "flight.tlog"
    path.write_bytes(streamed.tel.tlog.getvalue())
    log = mavutil.mavlink_connection(str(path), dialect="common")
    counts, stamps, positions, texts = Counter(), [], [], []
    while (msg := log.recv_msg()) is not None:
        counts[msg.get_type()] += 1
        stamps.append(msg._timestamp)
        if msg.get_type() == "GLOBAL_POSITION_INT":
            positions.append(msg)
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
    assert counts == streamed.tel.tlog.counts
    assert all(b >= a for a, b in zip(stamps, stamps[1:])) and stamps[-1] - stamps[0] == pytest.approx(HOURS * 3600)
    n_fast, n_slow = HOURS * 3600 / 5 + 1, HOURS * 3600 / 30 + 1  # documented tlog rates, both ends included
    assert counts["ATTITUDE"] == counts["GLOBAL_POSITION_INT"] == counts["VFR_HUD"] == n_fast
    assert counts["SYS_STATUS"] == counts["GPS_RAW_INT"] == counts["WIND_COV"] == n_slow
    assert counts["HEARTBEAT"] >= n_fast + 1  # + state changes + the last one
    assert counts["PARAM_VALUE"] == len(streamed.info.params) and counts["MISSION_ITEM_INT"] > 2
    assert texts[0].startswith("STALL_PROTECT: ") or texts[0].startswith("SCHEDULE: ")  # the first mode
    assert texts[-1] == "flight ended after 0.50 h"
    st = seed.station
    for p in positions[::20]:  # simulated time: time_boot_ms is the tlog time since the start
        row = row_at(streamed.flight, p.time_boot_ms)
        lat, _ = geodetic_from_local(row[_COL["x_m"]], row[_COL["y_m"]], st.latitude_deg, st.longitude_deg)
        assert p.lat == pytest.approx(lat * 1e7, abs=0.6)
        assert p._timestamp - stamps[0] == pytest.approx(p.time_boot_ms / 1e3, abs=1e-3)


def test_a_paced_flight_keeps_its_speed_and_the_wall_clock_rates(seed):
    clock = FakeClock()
    info, mission = setup_flight(seed, hours=0.25)
    gcs, port = ground_station()
    vehicle = Vehicle(open_links([f"udpout:127.0.0.1:{port}"], clock=clock), info, clock=clock)
    tel = FlightTelemetry(seed, info, mission, vehicle=vehicle, speed=300.0, clock=clock, sleep=clock.sleep)
    ticks = []  # (simulated s, wall clock s) as each tick is handed on

    def on_tick(t_s, row):
        tel.on_tick(t_s, row)
        ticks.append((t_s, clock.now))

    flight = fly_schedule(seed, SCHEDULE, hours=0.25, on_tick=on_tick)  # 900 s of flight in 3 s of the clock
    vehicle.close()
    msgs = drain(gcs)
    t_s, wall_s = np.array(ticks).T
    # paced: every tick at start + t / 300, late by at most wait_until's shortest sleep (0.5 ms)
    late_s = wall_s - (wall_s[0] + t_s / 300.0)
    assert flight.flown_h == pytest.approx(0.25) and t_s[-1] == pytest.approx(900.0)
    assert late_s.min() >= -1e-9 and late_s.max() <= 0.0005 + 1e-9
    wall = wall_s[-1] - wall_s[0]
    assert t_s[-1] / wall == pytest.approx(300.0, rel=2e-4)  # the real-time factor: 300, not about 300
    # the streams keep their rates of the wall clock, to within one message: 1 Hz, 15 Hz, 5 Hz
    kinds = Counter(m.get_type() for m in msgs)
    assert sum(kinds.values()) == vehicle.report()["packets_sent"]  # every packet sent arrived
    for kind, rate_hz in (("HEARTBEAT", 1.0), ("ATTITUDE", 15.0), ("GLOBAL_POSITION_INT", 5.0)):
        assert rate_hz * wall - 1 < kinds[kind] <= rate_hz * wall + 1, kind


def ask(vehicle, gcs, send, want, source, seconds=2.0):
    """Send a request from ``gcs``, serve the vehicle until a message of type ``want`` arrives."""
    send()
    deadline = time.monotonic() + seconds
    got = []
    while time.monotonic() < deadline:
        vehicle.service(source)
        msg = gcs.recv_match(blocking=True, timeout=0.005)
        if msg is not None:
            got.append(msg)
            if msg.get_type() == want:
                return msg, got
    return None, got


@pytest.fixture
def served(seed):
    """A vehicle listening on udpin (replies go to the peer that asks, telemetry to the ground
    stations that heartbeat), a ground station pointed at it and the telemetry of one row as the
    source."""
    info, mission = setup_flight(seed)
    port = free_port()
    vehicle = Vehicle(open_links([f"udpin:127.0.0.1:{port}"]), info)
    tel = FlightTelemetry(seed, info, mission)
    row = simulate_schedule(seed, SCHEDULE, hours=HOURS).data[0]
    tel.on_tick(0.0, np.concatenate([row, np.zeros(len(FDM_CHANNELS) - len(row))]))
    gcs = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", dialect="common", source_system=255, source_component=190
    )
    gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)  # as every ground station does
    yield SimpleNamespace(vehicle=vehicle, gcs=gcs, source=tel.source, info=info, port=port)
    vehicle.close()
    gcs.close()


@pytest.mark.slow
def test_scripted_ground_station_gets_every_answer(seed, served):
    v, g, src = served.vehicle, served.gcs, served.source
    mm = g.mav
    ack, got = ask(
        v,
        g,
        lambda: mm.command_long_send(
            1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0
        ),
        "AUTOPILOT_VERSION",
        src,
    )
    acks = [m for m in got if m.get_type() == "COMMAND_ACK"]
    assert ack is not None and acks and acks[0].result == mav.MAV_RESULT_ACCEPTED and acks[0].target_system == 255
    assert (
        ack.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        and not ack.capabilities & mav.MAV_PROTOCOL_CAPABILITY_FTP
    )
    home, _ = ask(
        v,
        g,
        lambda: mm.command_long_send(1, 1, mav.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0),
        "HOME_POSITION",
        src,
    )
    assert home is not None and home.latitude == round(seed.station.latitude_deg * 1e7)
    att, _ = ask(
        v,
        g,
        lambda: mm.command_long_send(
            1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_ATTITUDE, 0, 0, 0, 0, 0, 0
        ),
        "ATTITUDE",
        src,
    )
    assert att is not None
    # parameters: the whole consistent set, by name, and a PARAM_SET answered with the unchanged value
    _, got = ask(v, g, lambda: mm.param_request_list_send(1, 1), "NONE", src, seconds=1.0)
    values = {m.param_id: m for m in got if m.get_type() == "PARAM_VALUE"}
    expected = dict(served.info.params)
    assert set(values) == set(expected) and {m.param_count for m in values.values()} == {len(expected)}
    assert sorted(m.param_index for m in values.values()) == list(range(len(expected)))
    assert values["BATT_CAP_WH"].param_value == pytest.approx(seed.battery.capacity_wh)
    assert values["STN_RADIUS_M"].param_value == pytest.approx(seed.station.radius_m)
    one, _ = ask(v, g, lambda: mm.param_request_read_send(1, 1, b"STN_ALT_TGT_M", -1), "PARAM_VALUE", src)
    assert one.param_id == "STN_ALT_TGT_M" and one.param_value == pytest.approx(seed.station.target_altitude_m)
    same, _ = ask(
        v, g, lambda: mm.param_set_send(1, 1, b"BATT_CAP_WH", 1.0, mav.MAV_PARAM_TYPE_REAL32), "PARAM_VALUE", src
    )
    assert same.param_id == "BATT_CAP_WH" and same.param_value == pytest.approx(seed.battery.capacity_wh)
    err, _ = ask(v, g, lambda: mm.param_request_read_send(1, 1, b"NO_SUCH_PARAM", -1), "PARAM_ERROR", src)
    assert err is not None and err.error == mav.MAV_PARAM_ERROR_DOES_NOT_EXIST
    # the mission: the schedule's planned path, then the station circle as a fence; read-only
    count, _ = ask(v, g, lambda: mm.mission_request_list_send(1, 1, mav.MAV_MISSION_TYPE_MISSION), "MISSION_COUNT", src)
    assert count.count == len(served.info.missions[mav.MAV_MISSION_TYPE_MISSION]) >= 3
    items = []
    for seq in range(count.count):
        item, _ = ask(v, g, lambda seq=seq: mm.mission_request_int_send(1, 1, seq, 0), "MISSION_ITEM_INT", src)
        assert item.seq == seq and item.target_system == 255
        items.append(item)
    mm.mission_ack_send(1, 1, mav.MAV_MISSION_ACCEPTED, 0)
    waypoints = [i for i in items if i.command == mav.MAV_CMD_NAV_WAYPOINT]
    speeds = [i.param2 for i in items if i.command == mav.MAV_CMD_DO_CHANGE_SPEED]
    assert (waypoints[0].x, waypoints[0].y, waypoints[0].z) == (0, 0, seed.station.initial_altitude_m)
    assert waypoints[-1].x < -1e6 and speeds == [27.0, 28.0]  # 0.1 deg south, the two legs' airspeeds
    fence, _ = ask(v, g, lambda: mm.mission_request_list_send(1, 1, mav.MAV_MISSION_TYPE_FENCE), "MISSION_COUNT", src)
    circle, _ = ask(
        v, g, lambda: mm.mission_request_int_send(1, 1, 0, mav.MAV_MISSION_TYPE_FENCE), "MISSION_ITEM_INT", src
    )
    assert fence.count == 1 and circle.command == mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION and circle.param1 == 50000.0
    denied, _ = ask(v, g, lambda: mm.mission_count_send(1, 1, 3, 0), "MISSION_ACK", src)
    assert denied.type == mav.MAV_MISSION_DENIED
    # FTP gets a NAK, any other command UNSUPPORTED
    request = bytes([7, 0, 0, 4, 0, 0, 0, 0]) + bytes(4) + b"@PARAM/param.pck"
    nak, _ = ask(
        v,
        g,
        lambda: mm.file_transfer_protocol_send(0, 1, 1, list(request.ljust(251, b"\0"))),
        "FILE_TRANSFER_PROTOCOL",
        src,
    )
    payload = bytes(nak.payload)
    assert payload[3] == 129 and payload[5] == 4 and payload[0] == 8 and payload[12] == 10  # NAK OpenFileRO: not found
    ack, _ = ask(
        v, g, lambda: mm.command_long_send(1, 1, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 0), "COMMAND_ACK", src
    )
    assert ack.command == mav.MAV_CMD_NAV_TAKEOFF and ack.result == mav.MAV_RESULT_UNSUPPORTED
    # and, as a udpin link, telemetry flows to the ground station that heartbeats
    beat, _ = ask(v, g, lambda: None, "HEARTBEAT", src, seconds=2.0)
    assert beat is not None and v.report()["inbound_rejected"] == {"unsigned": 0, "bad_signature": 0, "malformed": 0}


def test_garbage_and_floods_are_ignored_without_stalling(served):
    v, g, src = served.vehicle, served.gcs, served.source
    rng = np.random.default_rng(1)
    good = mav.MAVLink_param_request_read_message(1, 1, b"BATT_CAP_WH", -1).pack(mav.MAVLink(None, 255, 190))
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    junk = [rng.bytes(n) for n in (1, 7, 60, 280, 1400)] + [
        b"\xfd",
        b"\xfd\xff\x00" + bytes(20),
        good[:9],
        bytes(bad_crc),
        b"\xfe\x05" + bytes(3),
        b"\x00" * 500,
    ]
    flood = mav.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav.MAVLink(None, 9, 1))
    time.sleep(POLL_INTERVAL_S * 1.1)
    v.service(src)  # the ground station's heartbeat
    heartbeat = v.report()["inbound_accepted"]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for data in junk * 20:
            s.sendto(data, ("127.0.0.1", served.port))
        for _ in range(20):
            time.sleep(POLL_INTERVAL_S * 1.1)
            v.service(src)  # a poll each time
        assert v.report()["inbound_rejected"]["malformed"] >= 20 * 7 and v.report()["inbound_accepted"] == heartbeat
        for _ in range(3000):  # a request flood
            s.sendto(flood, ("127.0.0.1", served.port))
    time.sleep(0.05)
    v.service(src)
    assert v.report()["inbound_accepted"] == heartbeat + MAX_PACKETS_PER_POLL  # one poll reads a bounded number
    # bounded work per call, whatever is queued, on the vehicle's clock: a call every 15 ms (a poll is
    # due) and one 5 ms after each (none is); a poll reads at most MAX_PACKETS_PER_POLL datagrams and
    # sends what its token bucket holds (at most REPLY_BURST, refilled at REPLY_RATE_HZ of the clock)
    polls = 50
    start = now = time.monotonic()
    read, replied = [], []
    for _ in range(polls):
        for dt in (POLL_INTERVAL_S, POLL_INTERVAL_S / 2):  # the second call comes before the next poll is due
            now += dt
            before = v.report()
            v.service(src, now)
            after = v.report()
            read.append(
                after["inbound_accepted"] - before["inbound_accepted"]
                + sum(after["inbound_rejected"].values()) - sum(before["inbound_rejected"].values())
            )  # fmt: skip
            replied.append(after["replies_sent"] - before["replies_sent"])
    assert max(read[::2]) == MAX_PACKETS_PER_POLL and max(read[1::2]) == 0 and max(replied[1::2]) == 0
    assert max(replied) <= REPLY_BURST and 0 < sum(replied) <= REPLY_BURST + REPLY_RATE_HZ * (now - start)
    answer, _ = ask(v, g, lambda: g.mav.param_request_read_send(1, 1, b"BATT_CAP_WH", -1), "PARAM_VALUE", src, 5.0)
    assert answer is not None and answer.param_id == "BATT_CAP_WH"


@pytest.mark.slow
def test_signed_streams_verify_with_the_right_key_only(seed):
    info, mission = setup_flight(seed)
    right, right_port = ground_station(KEY)
    wrong, wrong_port = ground_station(WRONG_KEY)
    vehicle = Vehicle(open_links([f"udpout:127.0.0.1:{right_port}", f"udpout:127.0.0.1:{wrong_port}"]), info, key=KEY)
    tel = FlightTelemetry(seed, info, mission, vehicle=vehicle)
    row = simulate_schedule(seed, SCHEDULE, hours=HOURS).data[0]
    tel.on_tick(0.0, np.concatenate([row, np.zeros(len(FDM_CHANNELS) - len(row))]))  # the whole set, signed
    good, bad = drain(right), drain(wrong)
    assert len(good) >= 10 and all(m._signed for m in good)
    assert bad and all(m.get_type() == "BAD_DATA" and m.reason == "Invalid signature" for m in bad)
    assert right.mav.signing.goodsig_count == len(good) and wrong.mav.signing.badsig_count == len(bad)
    vehicle.close()
    right.close()
    wrong.close()
    # inbound: unsigned and wrongly signed requests are dropped and counted; signed ones answered
    port = free_port()
    vehicle = Vehicle(open_links([f"udpin:127.0.0.1:{port}"]), info, key=KEY)
    senders = {}
    for name, key in (("unsigned", None), ("wrong", WRONG_KEY), ("right", KEY)):
        senders[name] = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", dialect="common", source_system=255, robust_parsing=True
        )
        if key is not None:
            senders[name].setup_signing(key, sign_outgoing=True)
    for name in ("unsigned", "wrong"):
        answer, _ = ask(
            vehicle,
            senders[name],
            lambda name=name: senders[name].mav.param_request_list_send(1, 1),
            "PARAM_VALUE",
            tel.source,
            seconds=0.5,
        )
        assert answer is None, name
    answer, _ = ask(
        vehicle, senders["right"], lambda: senders["right"].mav.param_request_list_send(1, 1), "PARAM_VALUE", tel.source
    )
    assert answer is not None and answer._signed
    report = vehicle.report()
    assert report["inbound_rejected"]["unsigned"] == 1 and report["inbound_rejected"]["bad_signature"] == 1
    assert report["inbound_accepted"] == 1 and report["signing"]
    vehicle.close()
    for s in senders.values():
        s.close()


def test_signing_key_file_formats():
    assert signing_key(KEY.hex().encode() + b"\n") == KEY
    assert (
        signing_key(b"correct horse battery staple\n")
        == __import__("hashlib").sha256(b"correct horse battery staple").digest()
    )
    raw = bytes([0xFF, 0x00] * 16)
    assert signing_key(raw) == raw
    with pytest.raises(ValueError):
        signing_key(b"\xff\x00\x01")


def test_high_latency_only_sends_high_latency2_from_the_state(seed):
    info, mission = setup_flight(seed)
    gcs, port = ground_station()
    vehicle = Vehicle(open_links([f"udpout:127.0.0.1:{port}"]), info, rates=stream_rates("only"))
    tel = FlightTelemetry(seed, info, mission, vehicle=vehicle, high_latency=True)
    flight = fly_schedule(seed, SCHEDULE, hours=0.1, on_tick=tel.on_tick)
    tel.finish()
    vehicle.close()
    msgs = [m for m in drain(gcs) if m.get_type() != "STATUSTEXT"]
    assert [m.get_type() for m in msgs][:1] == ["HIGH_LATENCY2"] and "ATTITUDE" not in {m.get_type() for m in msgs}
    hl, row = msgs[0], flight.trajectory.data[0]
    assert hl.altitude == round(row[_COL["altitude_m"]]) and hl.battery == round(100 * row[_COL["soc"]])
    assert hl.heading == round(math.degrees(row[_COL["heading_rad"]]) % 360 / 2) % 180
    assert hl.airspeed == round(5 * row[_COL["eas_mps"]])
    assert tel.tlog.counts["HIGH_LATENCY2"] == 0.1 * 3600 / 5 + 1  # every 5 s of the tlog, both ends included


def test_a_lost_aircraft_ends_the_stream_with_an_emergency(tmp_path):
    from aether_fdm.io.scenario import load_scenario

    path = tmp_path / "low.toml"  # the lost aircraft of test_fdm: an empty battery at 14.5 km
    path.write_text(
        'base = "seed"\nname = "low"\n[battery]\ncapacity = { value = 50.0, unit = "Wh" }\n'
        '[station]\naltitude_min = { value = 14.3, unit = "km" }\n'
        'initial_altitude = { value = 14.5, unit = "km" }\ntarget_altitude = { value = 14.5, unit = "km" }\n'
        '[fdm]\nlost_altitude = { value = 14.2, unit = "km" }\n'
        '[wind]\nbase = { value = 0.0, unit = "m/s" }\namplitude = { value = 0.0, unit = "m/s" }\n'
        'shear = { value = 0.0, unit = "m/s/km" }\n'
    )
    scenario = load_scenario(path)
    schedule = legs((20.0, 0.0, 0.0), hours=2.0)
    info, mission = setup_flight(scenario, schedule, hours=2.0)
    gcs, port = ground_station()
    vehicle = Vehicle(open_links([f"udpout:127.0.0.1:{port}"]), info)
    tel = FlightTelemetry(scenario, info, mission, vehicle=vehicle)
    flight = fly_schedule(scenario, schedule, on_tick=tel.on_tick)
    reason = next(e.detail for e in flight.events if e.ends_flight)
    tel.finish(flight.lost, reason)
    vehicle.close()
    msgs = drain(gcs)
    assert flight.lost and msgs[-1].get_type() == "HEARTBEAT" and msgs[-1].system_status == mav.MAV_STATE_EMERGENCY
    texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    assert texts[-1] == f"aircraft lost: {reason}"[:50] and "BATTERY_EMPTY: motors on spare solar power only" in texts
    assert tel.tlog.counts["STATUSTEXT"] >= 3  # the first mode, battery empty, lost
    logged = [m for _, m in read_tlog_bytes(tmp_path, tel.tlog.getvalue()).decode({mav.MAVLINK_MSG_ID_HEARTBEAT})]
    assert any(m.system_status == mav.MAV_STATE_CRITICAL for m in logged)  # below the SoC floor before the end


def read_tlog_bytes(tmp_path, data):
    path = tmp_path / "x.tlog"
    path.write_bytes(data)
    return read_tlog(path)


def write_schedule(tmp_path):
    path = tmp_path / "s.json"
    save_schedule(path, SCHEDULE, scenario="seed")
    return path


@pytest.mark.slow
def test_fly_serves_a_ground_station_that_connects_mid_flight(tmp_path):
    gcs, port = ground_station()
    out = tmp_path / "fly"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "aether_fdm.fly",
            "--schedule",
            write_schedule(tmp_path),
            "--out",
            out,
            "--no-figures",
            "--hours",
            "0.25",
            "--mavlink",
            f"udpout:127.0.0.1:{port}",
            "--speed",
            "300",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        kinds, first, asked, answers = Counter(), None, False, {}
        deadline = time.monotonic() + 600  # a hang guard: about 5 s, 95 s measured with a cold numba cache
        while proc.poll() is None and time.monotonic() < deadline:
            msg = gcs.recv_match(blocking=True, timeout=0.1)
            if msg is None:
                continue
            kinds[msg.get_type()] += 1
            if msg.get_type() == "GLOBAL_POSITION_INT" and first is None:
                first = msg.time_boot_ms
            if not asked and first is not None and msg.get_type() == "HEARTBEAT" and kinds["HEARTBEAT"] >= 2:
                asked = True  # connect now, a second or more into the flight
                gcs.mav.command_long_send(
                    1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0
                )
                gcs.mav.param_request_list_send(1, 1)
                gcs.mav.mission_request_list_send(1, 1, 0)
            if asked and msg.get_type() in ("AUTOPILOT_VERSION", "PARAM_VALUE", "MISSION_COUNT", "COMMAND_ACK"):
                answers.setdefault(msg.get_type(), msg)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        proc.kill()
        gcs.close()
    assert proc.returncode == 0, stderr
    assert set(answers) == {"AUTOPILOT_VERSION", "PARAM_VALUE", "MISSION_COUNT", "COMMAND_ACK"}
    assert kinds["HEARTBEAT"] >= 3 and answers["MISSION_COUNT"].count >= 3
    metrics = json.loads((out / "metrics.json").read_text())
    report = metrics["mavlink"]
    assert report["inbound_accepted"] >= 3 and report["replies_sent"] >= answers["PARAM_VALUE"].param_count + 3
    assert report["packets_sent"] >= sum(kinds.values())
    # paced, never faster than 300x (how much slower depends on the machine; the pacing itself:
    # test_a_paced_flight_keeps_its_speed_and_the_wall_clock_rates)
    assert metrics["run"]["real_time_factor"] <= 300 * (1 + 1e-6)
    tlog = read_tlog(out / "flight.tlog")
    assert len(tlog.records) == report["tlog"]["packets"] and not tlog.truncated
    assert report["tlog"]["path"] == "flight.tlog"  # its name in the run folder, not the staging folder's
    assert "MAVLink" in stdout and "inbound" in stdout


@pytest.mark.slow
def test_unreachable_destinations_never_stop_the_flight(tmp_path):
    closed_tcp = free_port(socket.SOCK_STREAM)
    out = tmp_path / "fly"
    start = time.monotonic()
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "aether_fdm.fly",
            "--schedule",
            write_schedule(tmp_path),
            "--out",
            out,
            "--no-figures",
            "--mavlink",
            "udpout:192.0.2.1:14550",
            "--mavlink",
            f"tcp:127.0.0.1:{closed_tcp}",
            "--speed",
            "max",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    life_s = time.monotonic() - start
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    udp, tcp = metrics["mavlink"]["outputs"]
    assert tcp["send_errors"] >= 1 and tcp["packets_sent"] == 0 and "ECONNREFUSED" in tcp["last_error"]
    # nothing waited on a destination: every packet for the refused server was dropped on the spot,
    # as many as went to the unreachable one, and a connection was tried once per TCP_RETRY_S of the
    # run, not once per packet
    assert tcp["send_dropped"] == udp["packets_sent"] + udp["send_dropped"] + udp["send_errors"] > 0
    assert not tcp["connected"] and tcp["send_errors"] <= 1 + life_s / TCP_RETRY_S
    assert metrics["flown_h"] == pytest.approx(HOURS) and (out / "flight.tlog").stat().st_size > 10000


@pytest.mark.parametrize(
    "args, message",
    [
        (["--mavlink", "serial:/dev/ttyUSB0"], "expected udpout:HOST:PORT"),
        (["--mavlink", "udpout:127.0.0.1"], "expected udpout:HOST:PORT"),
        (["--mavlink", "udpout:127.0.0.1:99999"], "outside 1-65535"),
        (["--mavlink", "udpout:no-such-host.invalid:14550"], "cannot resolve"),
        (["--mavlink", "udpout:127.0.0.1:14550", "--signing-key", "missing.key"], "no such signing key file"),
        (["--speed", "10"], "--speed needs --mavlink"),
        (["--mavlink", "udpout:127.0.0.1:14550", "--speed", "-1"], "must be 0.01-100000 (x real time) or 'max'"),
        (["--mavlink", "udpout:127.0.0.1:14550", "--speed", "1e-300"], "must be 0.01-100000"),  # would never advance
        (["--mavlink", "udpout:127.0.0.1:14550", "--speed", "1e6"], "must be 0.01-100000"),
        (["--mavlink", "udpout:127.0.0.1:14550", "--speed", "nan"], "must be 0.01-100000"),
        (["--mavlink", "udpout:127.0.0.1:14550", "--speed", "fast"], "expected a number (0.01-100000) or 'max'"),
    ],
)
def test_fly_bad_telemetry_options_are_one_line_and_exit_2(tmp_path, capsys, args, message):
    out = tmp_path / "o"
    status = run(fly.main, ["--schedule", str(write_schedule(tmp_path)), "--out", str(out), *args])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and message in err, err
    assert not out.exists()


def test_speed_range_is_inclusive_and_max_is_unlimited():
    from aether_fdm.mavlink import parse_speed

    assert (parse_speed("0.01"), parse_speed("100000"), parse_speed("MAX")) == (0.01, 100000.0, math.inf)


@pytest.mark.slow
def test_replay_sends_the_tlog_and_answers_from_it(tmp_path, seed, streamed):
    path = tmp_path / "flight.tlog"
    path.write_bytes(streamed.tel.tlog.getvalue())
    gcs, port = ground_station()
    status = {}
    worker = threading.Thread(
        target=lambda: status.setdefault(
            "rc", run(replay.main, [str(path), "--mavlink", f"udpout:127.0.0.1:{port}", "--speed", "1200", "--quiet"])
        )
    )
    worker.start()
    got, asked, deadline = [], False, time.monotonic() + 60
    while worker.is_alive() and time.monotonic() < deadline:
        msg = gcs.recv_match(blocking=True, timeout=0.05)
        if msg is None:
            continue
        got.append(msg)
        if not asked and msg.get_type() == "HEARTBEAT":
            asked = True
            gcs.mav.param_request_list_send(1, 1)
    worker.join(60)
    got += drain(gcs)
    gcs.close()
    assert status["rc"] == 0
    params = {m.param_id: m.param_value for m in got if m.get_type() == "PARAM_VALUE"}
    assert params == pytest.approx({n: v for n, v in streamed.info.params}, rel=1e-6)
    positions = [m for m in got if m.get_type() == "GLOBAL_POSITION_INT"]
    times = [p.time_boot_ms for p in positions]
    assert len(positions) >= 5 and times == sorted(times) and times[-1] >= 1_500_000  # 1.5 s at 1200x: to the end
    for p in positions:
        row = row_at(streamed.flight, p.time_boot_ms)
        assert p.alt == pytest.approx(row[_COL["altitude_m"]] * 1e3, abs=0.6)
    assert [m for m in got if m.get_type() == "HEARTBEAT"][-1].system_status == mav.MAV_STATE_POWEROFF


@pytest.mark.parametrize(
    "content, message", [(None, "no such tlog file"), (b"\x00" * 100, "not a tlog"), (b"", "empty tlog")]
)
def test_replay_bad_input_is_one_line_and_exit_2(tmp_path, capsys, content, message):
    path = tmp_path / "x.tlog"
    if content is not None:
        path.write_bytes(content)
    status = run(replay.main, [str(path), "--mavlink", "udpout:127.0.0.1:14550"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and message in err, err
    status = run(replay.main, [str(path), "--mavlink", "bogus"])
    assert status == 2 and "expected udpout:HOST:PORT" in capsys.readouterr().err


def test_parameter_names_fit_mavlink(seed):
    params = scenario_parameters(seed, SCHEDULE, HOURS, True, 30.0)
    names = [n for n, _ in params]
    assert len(names) == len(set(names)) and all(len(n) <= 16 and n == n.upper() for n in names)
    assert all(math.isfinite(v) for _, v in params)

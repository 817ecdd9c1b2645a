"""A replanned flight on MAVLink, over real loopback sockets: each new plan becomes the vehicle's
mission under a new opaque id (MISSION_COUNT.opaque_id, MISSION_CURRENT.mission_id), a ground
station that watches the id fetches it again, a failed step keeps mission and id and says so; the
tlog records it all and the replay serves each mission from where the tlog announced it. And the
tlog streamed to a file, byte for byte the in-memory one."""

import dataclasses
import math
import os
import struct
import threading
import time

os.environ["MAVLINK20"] = "1"

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav
from test_mavlink import FakeClock, ask, drain, free_port, ground_station, legs

import aether_fdm.replay as replay
from aether_fdm.io.cli import run
from aether_fdm.mavlink import FlightTelemetry, Vehicle, flight_info, open_links, read_tlog
from aether_fdm.mavlink.messages import mission_plan, statustext
from aether_fdm.physics.geodesy import geodetic_from_local
from aether_fdm.planning.control import PlanRecord
from aether_fdm.planning.kinematics import simulate_schedule
from aether_fdm.planning.schedule import Schedule
from aether_fdm.planning.trajectory import CHANNELS, FDM_CHANNELS, FlightState

HOURS = 0.5
SEGMENT_H = 0.125  # 7.5 min: a waypoint per segment
FIRST = legs((27.0, 180.0, 0.0), (28.0, 200.0, 1.0), (27.0, 220.0, 0.0), (26.0, 240.0, -1.0), hours=SEGMENT_H)
REPLAN_H = 0.25  # after the flight's start
EPOCH_US = 1_700_000_000_000_000
LONG_REASON = "ValueError: the optimiser found no plan with a finite cost from this state (all 64 particles)"


def pad(row):
    """A kinematic record row as a 6-DoF one (FDM_CHANNELS: the extra channels 0)."""
    return np.concatenate([row, np.zeros(len(FDM_CHANNELS) - len(row))])


@pytest.fixture(scope="module")
def plans(seed):
    """The plan made before take-off (1 h of legs over 0.5 h), a new one made at 0.25 h from the
    state the first reached (two legs east and north-east, to the end), and a failed step after it."""
    start_h = seed.mission.start_time_h
    first = simulate_schedule(seed, FIRST, hours=HOURS)
    info, mission = flight_info(seed, FIRST, first, HOURS, seed.mission.closed_loop, seed.fdm.rate_hz)
    k = round(REPLAN_H * 3600 / first.dt_s)
    state = FlightState(*(float(first.data[k, CHANNELS.index(c)]) for c in FlightState._fields))
    controls = [(25.0, math.radians(90.0), 0.0), (26.0, math.radians(45.0), 0.0)]
    schedule = Schedule.from_controls(controls, SEGMENT_H, start_time_h=state.time_h)
    horizon_h = HOURS - REPLAN_H
    planned = simulate_schedule(seed, schedule, hours=horizon_h, start=state)
    new = PlanRecord(1, state.time_h, state, schedule, horizon_h, 0.5, True, "replanned", 0.2, 1, "mean", planned)
    failed = PlanRecord(2, start_h + 0.4, state, schedule, 0.125, math.inf, False,
                        f"kept the last plan: {LONG_REASON}", 0.2, 1, "mean")  # fmt: skip
    return info, mission, first, new, failed


# ------------------------------------------------------------ reading the wire independently


def _u32(msg, offset):
    """A uint32 at ``offset`` of the MAVLink 2 payload (truncated trailing zeros put back)."""
    buf = bytes(msg.get_msgbuf())
    return struct.unpack_from("<I", buf[10 : 10 + buf[1]].ljust(offset + 4, b"\0"), offset)[0]


def opaque_id(count):  # MISSION_COUNT: count u16, target_system u8, target_component u8, mission_type u8, opaque_id
    return _u32(count, 5)


def plan_ids(current):  # MISSION_CURRENT: seq u16, total u16, mission_state u8, mission_mode u8, then the ids
    return _u32(current, 6), _u32(current, 10), _u32(current, 14)


def whole_texts(msgs):
    """(severity, text) of the STATUSTEXTs, chunks (a nonzero id) joined up to the one shorter than 50."""
    out, chunks = [], {}
    for m in msgs:
        if m.get_type() != "STATUSTEXT":
            continue
        if m.id == 0:
            out.append((m.severity, m.text))
            continue
        chunks.setdefault(m.id, {})[m.chunk_seq] = m.text
        if len(m.text) < 50:
            parts = chunks.pop(m.id)
            out.append((m.severity, "".join(parts[i] for i in range(len(parts)))))
    return out


def same_items(received, expected):
    """Mission items as sent (MISSION_ITEM_INT: float32 parameters) against MissionItems."""
    assert len(received) == len(expected)
    for r, e in zip(received, expected):
        assert (r.command, r.frame, r.x, r.y) == (e.command, e.frame, e.x, e.y)
        assert r.z == pytest.approx(e.z, rel=1e-6) and r.param2 == pytest.approx(e.param2, rel=1e-6)


class PlanWatcher:
    """A ground station that keeps the vehicle's mission as the mission protocol asks: it heartbeats,
    downloads the mission (MISSION_REQUEST_LIST, MISSION_COUNT and its opaque id, each item, a
    MISSION_ACK) and downloads it again whenever MISSION_CURRENT names another mission_id than the
    one it has. ``downloads``: [(opaque id, items)], ``seen``: every MISSION_CURRENT's ids."""

    RETRY_S = 0.5

    def __init__(self, connection):
        self.gcs = connection
        self.mav = connection.mav
        self.have = None  # the opaque id of the mission it holds
        self.downloads, self.seen, self.msgs = [], [], []
        self._count = self._id = None
        self._items, self._asked_at, self._ask = [], 0.0, None
        self._beat_at = 0.0

    def fetch(self):
        self._count, self._items = None, []
        self._request(lambda: self.mav.mission_request_list_send(1, 1, mav.MAV_MISSION_TYPE_MISSION))

    def _request(self, send):
        self._ask, self._asked_at = send, time.monotonic()
        send()

    def handle(self, msg):
        self.msgs.append(msg)
        kind = msg.get_type()
        if kind == "MISSION_CURRENT":
            self.seen.append(plan_ids(msg))
            if self._ask is None and plan_ids(msg)[0] != self.have:
                self.fetch()
        elif kind == "MISSION_COUNT" and self._ask is not None and self._count is None:
            self._count, self._id = msg.count, opaque_id(msg)
            self._request(lambda: self.mav.mission_request_int_send(1, 1, 0, mav.MAV_MISSION_TYPE_MISSION))
        elif kind == "MISSION_ITEM_INT" and self._count is not None and msg.seq == len(self._items):
            self._items.append(msg)
            if len(self._items) < self._count:
                seq = len(self._items)
                self._request(lambda: self.mav.mission_request_int_send(1, 1, seq, mav.MAV_MISSION_TYPE_MISSION))
            else:
                self.mav.mission_ack_send(1, 1, mav.MAV_MISSION_ACCEPTED, mav.MAV_MISSION_TYPE_MISSION)
                self.downloads.append((self._id, self._items))
                self.have, self._ask, self._count = self._id, None, None

    def step(self):
        now = time.monotonic()
        if now >= self._beat_at:
            self.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._beat_at = now + 1.0
        if self._ask is not None and now - self._asked_at > self.RETRY_S:
            self._request(self._ask)  # a lost request or answer
        msg = self.gcs.recv_match(blocking=True, timeout=0.005)
        if msg is not None:
            self.handle(msg)

    def follow(self, until, seconds=15.0, vehicle=None, source=None):
        """Run (serving ``vehicle`` too, when given) until ``until()`` or ``seconds``."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not until():
            if vehicle is not None:
                vehicle.service(source)
            self.step()
        return until()


def connect(port):
    return mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", dialect="common", source_system=255, source_component=190
    )


# ------------------------------------------------------------ live


@pytest.mark.slow
def test_a_ground_station_fetches_each_new_plan_and_a_failed_step_keeps_the_mission(tmp_path, seed, plans):
    info, mission, first, new, failed = plans
    port = free_port()
    vehicle = Vehicle(open_links([f"udpin:127.0.0.1:{port}"]), info)
    tel = FlightTelemetry(seed, info, mission, vehicle=vehicle, epoch_us=EPOCH_US)
    tel.on_tick(0.0, pad(first.data[0]))
    station = PlanWatcher(connect(port))
    try:
        # the first mission, under the id MISSION_CURRENT streams
        assert station.follow(lambda: len(station.downloads) == 1, vehicle=vehicle, source=tel.source)
        first_id, items = station.downloads[0]
        assert first_id == info.mission_ids[mav.MAV_MISSION_TYPE_MISSION] != 0
        same_items(items, info.missions[mav.MAV_MISSION_TYPE_MISSION])
        fence_id = info.mission_ids[mav.MAV_MISSION_TYPE_FENCE]
        assert station.seen[0] == (first_id, fence_id, 0) and fence_id != 0  # no rally points: 0

        # a new plan: MISSION_CURRENT names another mission, and the station fetches it
        tel.on_tick(REPLAN_H * 3600 - 60, pad(first.data[14]))
        tel.on_plan(new)
        assert station.follow(lambda: len(station.downloads) == 2, vehicle=vehicle, source=tel.source)
        new_id, items = station.downloads[1]
        assert new_id != first_id and station.seen[-1] == (new_id, fence_id, 0)
        expected = mission_plan(seed, new.schedule, new.planned, new.horizon_h).items
        same_items(items, expected)
        lat, lon = geodetic_from_local(
            new.state.x_m, new.state.y_m, seed.station.latitude_deg, seed.station.longitude_deg
        )
        assert (items[0].x, items[0].y) == (round(lat * 1e7), round(lon * 1e7))  # from where it was planned
        speeds = [i.param2 for i in items if i.command == mav.MAV_CMD_DO_CHANGE_SPEED]
        assert speeds == [25.0, 26.0]  # the new legs, not the first plan's
        info_text = (mav.MAV_SEVERITY_INFO, "replanned at 00:15 (plan 1, 0.25 h ahead)")
        assert station.follow(lambda: info_text in whole_texts(station.msgs), vehicle=vehicle, source=tel.source)

        # a failed step: the same mission under the same id, and a warning naming why
        tel.on_plan(failed)
        warning = (mav.MAV_SEVERITY_WARNING, f"replanning at 00:24 failed: kept the last plan ({LONG_REASON})")
        assert station.follow(lambda: warning in whole_texts(station.msgs), vehicle=vehicle, source=tel.source)
        seen = len(station.seen)
        assert station.follow(lambda: len(station.seen) >= seen + 2, vehicle=vehicle, source=tel.source)
        assert set(station.seen[seen:]) == {(new_id, fence_id, 0)} and len(station.downloads) == 2
        station.fetch()  # asked anyway: the same mission
        assert station.follow(lambda: len(station.downloads) == 3, vehicle=vehicle, source=tel.source)
        assert station.downloads[2][0] == new_id
        same_items(station.downloads[2][1], expected)
    finally:
        vehicle.close()
        station.gcs.close()

    # the tlog: each mission announced with its id, MISSION_CURRENT naming it, the texts
    tel.finish()
    log = read_tlog_bytes(tmp_path, tel.tlog.getvalue())
    counts = [(m.mission_type, m.count, opaque_id(m)) for _, m in log.decode({mav.MAVLINK_MSG_ID_MISSION_COUNT})]
    assert counts == [
        (mav.MAV_MISSION_TYPE_FENCE, 1, fence_id),
        (mav.MAV_MISSION_TYPE_MISSION, len(mission.items), first_id),
        (mav.MAV_MISSION_TYPE_MISSION, len(expected), new_id),
    ]
    currents = [(us, plan_ids(m)[0]) for us, m in log.decode({mav.MAVLINK_MSG_ID_MISSION_CURRENT})]
    replanned_us = EPOCH_US + round(REPLAN_H * 3.6e9)
    assert {i for us, i in currents if us < replanned_us} == {first_id}
    assert {i for us, i in currents if us >= replanned_us} == {new_id} and (replanned_us, new_id) in currents
    texts = whole_texts(m for _, m in log.decode({mav.MAVLINK_MSG_ID_STATUSTEXT}))
    assert info_text in texts and warning in texts


def read_tlog_bytes(tmp_path, data):
    path = tmp_path / "plans.tlog"
    path.write_bytes(data)
    return read_tlog(path)


def test_a_download_under_way_when_the_plan_changes_gets_the_plan_it_counted(seed, plans):
    info, mission, first, new, _ = plans
    port = free_port()
    vehicle = Vehicle(open_links([f"udpin:127.0.0.1:{port}"]), info)
    tel = FlightTelemetry(seed, info, mission, vehicle=vehicle, epoch_us=EPOCH_US)
    tel.on_tick(0.0, pad(first.data[0]))
    gcs = connect(port)
    mm, src = gcs.mav, tel.source
    try:
        gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        count, _ = ask(vehicle, gcs, lambda: mm.mission_request_list_send(1, 1, 0), "MISSION_COUNT", src)
        old = info.missions[mav.MAV_MISSION_TYPE_MISSION]
        assert count.count == len(old) and opaque_id(count) == info.mission_ids[mav.MAV_MISSION_TYPE_MISSION]
        got = []
        for seq in range(count.count):
            if seq == 3:
                tel.on_plan(new)  # mid-download
            item, _ = ask(
                vehicle, gcs, lambda seq=seq: mm.mission_request_int_send(1, 1, seq, 0), "MISSION_ITEM_INT", src
            )
            got.append(item)
        same_items(got, old)  # the whole plan its MISSION_COUNT named, none of the new one's items
        mm.mission_ack_send(1, 1, mav.MAV_MISSION_ACCEPTED, 0)
        again, _ = ask(vehicle, gcs, lambda: mm.mission_request_list_send(1, 1, 0), "MISSION_COUNT", src)
        assert opaque_id(again) == tel.info.mission_ids[mav.MAV_MISSION_TYPE_MISSION] != opaque_id(count)
        item, _ = ask(vehicle, gcs, lambda: mm.mission_request_int_send(1, 1, 0, 0), "MISSION_ITEM_INT", src)
        same_items([item], tel.info.missions[mav.MAV_MISSION_TYPE_MISSION][:1])  # after the ACK: the new plan
        assert tel.info.missions[mav.MAV_MISSION_TYPE_MISSION][0] != old[0]
    finally:
        vehicle.close()
        gcs.close()


def recorded_flight(seed, plans, **telemetry):
    """The tlog of a replanned 0.5 h flight, without JSBSim: the first plan's kinematic rows as
    the record (one a minute), the new plan published at 0.25 h, the failed step at 0.4 h."""
    info, mission, first, new, failed = plans
    tel = FlightTelemetry(seed, info, mission, epoch_us=EPOCH_US, **telemetry)
    for k, row in enumerate(first.data):
        t_s = k * first.dt_s
        for record in (new, failed):
            if abs(t_s - (record.issued_h - seed.mission.start_time_h) * 3600) < 1e-6:
                tel.on_plan(record)  # as the replanner does: inside the tick, before its record
        tel.on_tick(t_s, pad(row))
    tel.finish()
    return tel


@pytest.mark.slow
def test_replay_serves_each_mission_from_where_the_tlog_announced_it(tmp_path, seed, plans):
    tel = recorded_flight(seed, plans)
    path = tmp_path / "replanned.tlog"
    path.write_bytes(tel.tlog.getvalue())
    info, _, _, new, _ = plans
    first_id, new_id = (
        info.mission_ids[mav.MAV_MISSION_TYPE_MISSION],
        tel.info.mission_ids[mav.MAV_MISSION_TYPE_MISSION],
    )
    port = free_port()
    status = {}
    worker = threading.Thread(
        target=lambda: status.setdefault(
            "rc", run(replay.main, [str(path), "--mavlink", f"udpin:127.0.0.1:{port}", "--speed", "300", "--quiet"])
        )
    )
    worker.start()
    station = PlanWatcher(connect(port))
    try:
        station.follow(lambda: not worker.is_alive(), seconds=90)
        worker.join(30)
        station.follow(lambda: False, seconds=0.3)
    finally:
        station.gcs.close()
    assert status["rc"] == 0
    ids = [d[0] for d in station.downloads]
    assert ids == [first_id, new_id]  # the first mission from the start, the new one once announced
    same_items(station.downloads[0][1], info.missions[mav.MAV_MISSION_TYPE_MISSION])
    same_items(station.downloads[1][1], mission_plan(seed, new.schedule, new.planned, new.horizon_h).items)
    named = [s[0] for s in station.seen]
    assert set(named) == {first_id, new_id} and named == sorted(named, key=[first_id, new_id].index)
    texts = whole_texts(station.msgs)
    assert (mav.MAV_SEVERITY_INFO, "replanned at 00:15 (plan 1, 0.25 h ahead)") in texts
    assert (mav.MAV_SEVERITY_WARNING, f"replanning at 00:24 failed: kept the last plan ({LONG_REASON})") in texts


def test_a_plan_text_is_not_lost_to_the_state_texts_after_it(seed, plans):
    info, mission, first, new, _ = plans
    gcs, port = ground_station()
    clock = FakeClock()
    vehicle = Vehicle(open_links([f"udpout:127.0.0.1:{port}"], clock=clock), info, clock=clock)
    tel = FlightTelemetry(seed, info, mission, vehicle=vehicle, epoch_us=EPOCH_US)
    tel.on_tick(0.0, pad(first.data[0]))  # its first mode's text
    tel.on_plan(new)
    vehicle.statustext(statustext(mav.MAV_SEVERITY_INFO, "RETURN: pulling back toward the station"))
    vehicle.statustext(statustext(mav.MAV_SEVERITY_INFO, "SCHEDULE: following the schedule"))  # replaces RETURN
    for _ in range(350):  # 3.5 s of the vehicle's clock: three texts at 1 s apart
        clock.sleep(0.01)
        vehicle.service(tel.source)
    vehicle.close()
    texts = [t for _, t in whole_texts(drain(gcs))]
    gcs.close()
    assert "replanned at 00:15 (plan 1, 0.25 h ahead)" in texts and "SCHEDULE: following the schedule" in texts
    assert "RETURN: pulling back toward the station" not in texts  # the latest of a kind wins


# ------------------------------------------------------------ the tlog streamed to a file


def test_a_streamed_tlog_is_the_in_memory_one_written_as_it_goes(tmp_path, seed, plans):
    memory = recorded_flight(seed, plans)
    data = memory.tlog.getvalue()
    path = tmp_path / "to_path.tlog"
    by_path = recorded_flight(seed, plans, tlog_file=path, tlog_buffer_bytes=4096)
    by_path.close()
    assert path.read_bytes() == data and by_path.tlog.file.closed
    assert by_path.report()["tlog"] == {**memory.report()["tlog"], "path": str(path), "write_error": None}
    with pytest.raises(ValueError, match="streamed to"):
        by_path.tlog.getvalue()

    # a file object: written block by block while the flight goes on, the buffer bounded, left open
    info, mission, first, _, _ = plans
    sizes, largest = [], 0
    with open(tmp_path / "to_file.tlog", "wb") as f:
        tel = FlightTelemetry(seed, info, mission, epoch_us=EPOCH_US, tlog_file=f, tlog_buffer_bytes=1024)
        for k, row in enumerate(first.data):
            tel.on_tick(k * first.dt_s, pad(row))
            sizes.append(os.path.getsize(f.name))
            largest = max(largest, len(tel.tlog.buf))
        tel.finish()
        assert not f.closed and os.path.getsize(f.name) == tel.report()["tlog"]["bytes"]
    assert largest < 1024 + 300  # never more than a block and a packet in memory
    assert 0 < sizes[0] < sizes[len(sizes) // 2] < sizes[-1]  # on disk as the flight goes


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_disk_never_stops_the_flight_and_is_reported(seed, plans):
    tel = recorded_flight(seed, plans, tlog_file="/dev/full", tlog_buffer_bytes=1024)
    tel.close()
    report = tel.report()["tlog"]
    assert report["packets"] > 100 and "No space left" in report["write_error"]
    assert len(tel.tlog.buf) == 0  # nothing piles up once writing has failed


def test_a_plan_without_its_path_keeps_the_mission_and_says_so(tmp_path, seed, plans):
    info, mission, first, new, _ = plans
    tel = FlightTelemetry(seed, info, mission, epoch_us=EPOCH_US)
    tel.on_tick(0.0, pad(first.data[0]))
    tel.on_plan(dataclasses.replace(new, planned=None))
    assert tel.info.mission_ids == info.mission_ids and tel.builder.mission is mission
    log = read_tlog_bytes(tmp_path, tel.tlog.getvalue())
    texts = whole_texts(m for _, m in log.decode({mav.MAVLINK_MSG_ID_STATUSTEXT}))
    assert texts[-1] == (mav.MAV_SEVERITY_INFO, "replanned at 00:15 (plan 1, 0.25 h ahead); no path: mission unchanged")
    assert [m.count for _, m in log.decode({mav.MAVLINK_MSG_ID_MISSION_COUNT})] == [1, len(mission.items)]

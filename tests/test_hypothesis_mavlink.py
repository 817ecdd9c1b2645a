"""Property-based tests of the MAVLink input path (issue 17), over real loopback sockets as in
test_mavlink_hostile: for any datagrams (random bytes; packets of any common-dialect message
with any field values, MAVLink 1 or 2, signed with the vehicle's key, another or none; packets
with bytes changed, cut short, glued together or behind junk; floods of one datagram, or of a
request it answers) from any of more peers than the vehicle keeps, and for any TCP byte stream
cut anywhere,
``Vehicle.service`` never raises; within a bounded number of calls every datagram and every
byte is read and counted (accepted, unsigned, bad signature or malformed), what the vehicle
sends back is whole MAVLink packets of its own; and its per-peer state, queues and buffers
stay within their bounds, so that the memory a long hostile session holds stops growing
(tracemalloc).

The vehicle runs on a fake clock: each ``service`` call is one poll; no property depends on
wall time. Fixed seed (``derandomize``), no example database and a bounded number of examples
per property, so that CI runs the same examples every time; AETHER_HYPOTHESIS_SCALE multiplies
the counts for a longer search by hand.
"""

import gc
import math
import os
import select
import socket
import time
import tracemalloc
from typing import NamedTuple

os.environ["MAVLINK20"] = "1"  # before pymavlink picks its wire protocol

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st
from hypothesis_ci import ci
from pymavlink.dialects.v20 import common as mav
from test_mavlink import KEY, SCHEDULE, WRONG_KEY, setup_flight

from aether_fdm.mavlink import FlightTelemetry, Vehicle, open_links
from aether_fdm.mavlink.links import MAX_PEERS, TCP_READ_BYTES
from aether_fdm.mavlink.vehicle import (
    MAX_OUTPUTS,
    MAX_PACKETS_PER_POLL,
    POLL_INTERVAL_S,
    REPLY_QUEUE,
    SIGNING_EPOCH_S,
    SIGNING_WINDOW,
)
from aether_fdm.planning.kinematics import simulate_schedule
from aether_fdm.planning.trajectory import FDM_CHANNELS

SENDERS = MAX_OUTPUTS + 4  # more peers than the vehicle keeps a parser and a destination for
MIN_PACKET = mav.HEADER_LEN_V1 + 2  # bytes of the shortest packet (MAVLink 1, empty payload)
MAX_PACKET = mav.HEADER_LEN_V2 + 255 + 2 + mav.MAVLINK_SIGNATURE_BLOCK_LEN
RCVBUF = 4 * 1024**2  # the vehicle's socket holds a whole burst: what it does not read is its own doing
LATE_POLLS = 20  # extra polls, each after waiting for the kernel, for datagrams still on their way

# ------------------------------------------------------------------ packets
INTEGERS = {
    t: st.integers(lo, hi)
    for t, lo, hi in (("uint8_t", 0, 2**8 - 1), ("int8_t", -(2**7), 2**7 - 1), ("uint16_t", 0, 2**16 - 1),
                      ("int16_t", -(2**15), 2**15 - 1), ("uint32_t", 0, 2**32 - 1), ("int32_t", -(2**31), 2**31 - 1),
                      ("uint64_t", 0, 2**64 - 1), ("int64_t", -(2**63), 2**63 - 1))
}  # fmt: skip
FIELD_VALUES = {**INTEGERS, "float": st.floats(width=32), "double": st.floats()}
# values the vehicle's handlers look at: its own ids, the requests it answers, the missions it has
HINTS = {
    "target_system": st.sampled_from([0, 1, 2, 255]),
    "target_component": st.sampled_from([0, 1, 190]),
    "command": st.sampled_from([mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_GET_HOME_POSITION,
                                mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, mav.MAV_CMD_NAV_TAKEOFF]),
    "param1": st.sampled_from([0.0, 148.0, 242.0, 30.0, 1e30, math.nan, math.inf, -1.0, 2.0**31]),
    "mission_type": st.sampled_from([0, 1, 2, 255]),
    "seq": st.sampled_from([0, 1, 2, 3, 65535]),
    "param_index": st.sampled_from([-1, 0, 1, 52, 53, 32767]),
    "param_id": st.sampled_from([b"BATT_CAP_WH", b"STN_RADIUS_M", b"NO_SUCH_PARAM", b"", b"\xff" * 16]),
    "type": st.sampled_from([mav.MAV_TYPE_GCS]),
}  # fmt: skip
HANDLED = [mav.mavlink_map[getattr(mav, f"MAVLINK_MSG_ID_{name}")] for name in (
    "HEARTBEAT", "COMMAND_LONG", "COMMAND_INT", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET",
    "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_COUNT",
    "MISSION_CLEAR_ALL", "MISSION_ITEM_INT", "MISSION_ITEM", "FILE_TRANSFER_PROTOCOL", "PING",
)]  # fmt: skip
EVERY = sorted(mav.mavlink_map.values(), key=lambda cls: cls.id)
ANSWERED = [
    mav.mavlink_map[getattr(mav, f"MAVLINK_MSG_ID_{name}")]
    for name in (
        "COMMAND_LONG",
        "COMMAND_INT",
        "PARAM_REQUEST_READ",
        "PARAM_SET",
        "MISSION_REQUEST_LIST",
        "MISSION_REQUEST_INT",
        "MISSION_COUNT",
        "FILE_TRANSFER_PROTOCOL",
        "PING",
    )
]  # fmt: skip  each one the vehicle answers (PING: with target_system 0)


def field_values(cls, name, kind, length):
    if kind == "char":
        values = st.binary(max_size=length) if length else st.binary(min_size=1, max_size=1)
    elif length:
        values = st.lists(FIELD_VALUES[kind], min_size=length, max_size=length)
    else:
        values = FIELD_VALUES[kind]
    return st.one_of(HINTS[name], values) if name in HINTS and cls in HANDLED else values


@st.composite
def messages(draw, classes=None, fixed=None):
    """A message of the common dialect with any field values, mostly one the vehicle handles;
    of one of ``classes``, with the ``fixed`` field values, if given."""
    cls = draw(st.sampled_from(classes) if classes else st.one_of(st.sampled_from(HANDLED), st.sampled_from(EVERY)))
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    values = {n: draw(field_values(cls, n, t, lengths[n])) for n, t in zip(cls.fieldnames, cls.fieldtypes)}
    return cls(**{**values, **{n: v for n, v in (fixed or {}).items() if n in values}})


class Packet(NamedTuple):
    data: bytes
    key: bytes | None  # signed with it


@st.composite
def packets(draw):
    """A packet as a ground station (or anyone) packs it: MAVLink 2, signed or not, or 1."""
    msg = draw(messages())
    encoder = mav.MAVLink(None, draw(st.sampled_from([255, 254, 1, 0])), draw(st.sampled_from([190, 1, 0, 250])))
    encoder.seq = draw(st.integers(0, 255))
    key = draw(st.sampled_from([None, None, KEY, WRONG_KEY]))
    if key is not None:
        s = encoder.signing
        s.secret_key, s.sign_outgoing, s.link_id = key, True, draw(st.integers(0, 255))
        now = int((time.time() - SIGNING_EPOCH_S) * 1e5)
        s.timestamp = now + draw(st.sampled_from([0, 1000, -SIGNING_WINDOW // 2, -2 * SIGNING_WINDOW, 2**40]))
    v1 = key is None and msg.get_msgId() < 256 and draw(st.integers(0, 4)) == 0
    return Packet(msg.pack(encoder, force_mavlink1=v1), key)


class Datagram(NamedTuple):
    data: bytes
    intact: tuple = ()  # the Packets it is made of, when it is nothing but whole packets


@st.composite
def datagrams(draw):
    how = draw(st.sampled_from(["packet", "packet", "packets", "changed", "cut", "behind junk", "junk", "empty"]))
    if how == "junk":
        return Datagram(draw(st.binary(min_size=1, max_size=300)))
    if how == "empty":
        return Datagram(b"")
    p = draw(packets())
    if how == "packet":
        return Datagram(p.data, (p,))
    if how == "packets":
        more = draw(st.lists(packets(), min_size=1, max_size=3))
        return Datagram(b"".join(x.data for x in (p, *more)), (p, *more))
    data = bytearray(p.data)
    if how == "changed":
        for _ in range(draw(st.integers(1, 3))):
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
        return Datagram(bytes(data))
    if how == "cut":
        return Datagram(bytes(data[: draw(st.integers(1, len(data) - 1))]))
    return Datagram(draw(st.binary(min_size=1, max_size=40)) + bytes(data))


@st.composite
def requests(draw):
    """A whole unsigned packet that the vehicle answers: a request addressed to it."""
    msg = draw(messages(ANSWERED, {"target_system": 1, "target_component": 1}))
    if msg.get_type() == "PING":
        msg.target_system = 0  # a ping request, not a reply
    p = Packet(msg.pack(mav.MAVLink(None, 255, 190)), None)
    return Datagram(p.data, (p,))


@st.composite
def bursts(draw, max_datagrams=12):
    """Datagrams that arrive between two polls, from SENDERS peers: a few different ones, or a
    flood of one (up to 15 polls' worth; of requests, more replies than a queue holds)."""
    if draw(st.integers(0, 5)) == 0:
        flood = draw(st.one_of(datagrams(), requests()))
        return [(draw(st.integers(0, SENDERS - 1)), flood)] * draw(st.integers(2, 15 * MAX_PACKETS_PER_POLL))
    return draw(st.lists(st.tuples(st.integers(0, SENDERS - 1), datagrams()), min_size=1, max_size=max_datagrams))


def expected_counts(burst, signed):
    """Lower bounds on how each counter grows when ``burst`` is read: every non-empty datagram
    is counted at least once; a whole unsigned packet is accepted by a vehicle without a key and
    counted unsigned by one with a key, a whole one signed with the wrong key counted as a bad
    signature, one signed with the right key accepted or (a replay, too old) a bad signature."""
    want = {"counted": 0, "accepted": 0, "unsigned": 0, "bad_signature": 0, "right_key": 0}
    for _, d in burst:
        want["counted"] += bool(d.data)
        for p in d.intact:
            if not signed:
                want["accepted"] += 1
            elif p.key is None:
                want["unsigned"] += 1
            elif p.key == WRONG_KEY:
                want["bad_signature"] += 1
            else:
                want["right_key"] += 1
    return want


# ------------------------------------------------------------------ the vehicle under test
class Clock:
    """A clock the test advances: one POLL_INTERVAL_S per service call."""

    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


class Flight(NamedTuple):
    info: object
    source: object

    def __repr__(self):  # what a failing example prints
        return "Flight(seed, first tick)"


@pytest.fixture(scope="module")
def flight(seed):
    """The VehicleInfo and the source of a flight's first tick: what a vehicle serves."""
    info, mission = setup_flight(seed)
    tel = FlightTelemetry(seed, info, mission)
    row = simulate_schedule(seed, SCHEDULE, hours=0.01).data[0]
    tel.on_tick(0.0, np.concatenate([row, np.zeros(len(FDM_CHANNELS) - len(row))]))
    return Flight(info, tel.source)


@pytest.fixture(scope="module")
def senders():
    socks = []
    for _ in range(SENDERS):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        socks.append(s)
    yield socks
    for s in socks:
        s.close()


class UdpVehicle:
    """A vehicle on udpin, on its own fake clock, and the peers that send to it."""

    def __init__(self, info, source, senders, key=None):
        self.clock, self.source, self.senders = Clock(), source, senders
        self.vehicle = Vehicle(open_links(["udpin:127.0.0.1:0"], clock=self.clock), info, key=key, clock=self.clock)
        link = self.vehicle.channels[0].link
        link.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF)
        self.sock, self.address = link.sock, link.local_address

    def counts(self):
        v = self.vehicle
        return {"accepted": v.accepted, "unsigned": v.unsigned, "bad_signature": v.bad_signature,
                "malformed": v.malformed}  # fmt: skip

    def service(self):
        self.clock.now += POLL_INTERVAL_S  # every call polls
        self.vehicle.service(self.source)

    def feed(self, burst):
        """Send ``burst``, then serve until all of it has been read; the counters' growth."""
        before = self.counts()
        for sender, d in burst:
            self.senders[sender].sendto(d.data, self.address)
        want = expected_counts(burst, self.vehicle.signing)["counted"]
        polls = math.ceil(len(burst) / MAX_PACKETS_PER_POLL) + 1
        for _ in range(polls + LATE_POLLS):
            self.service()
            counted = sum(self.counts().values()) - sum(before.values())
            if not readable(self.sock, 0.0):
                if counted >= want:
                    break
                readable(self.sock, 0.5)  # a datagram still on its way through the kernel
        assert not readable(self.sock, 0.0), "datagrams left unread"
        return {k: v - before[k] for k, v in self.counts().items()}

    def replies(self):
        """What the senders received since the last call, each datagram parsed on its own."""
        got = []
        for s in self.senders:
            while True:
                try:
                    data = s.recv(65535)
                except (BlockingIOError, InterruptedError):
                    break
                parser = mav.MAVLink(None, 0, 0)
                parser.robust_parsing = True
                got.append((data, parser.parse_buffer(data) or [], parser.buf_len()))
        return got

    def close(self):
        self.vehicle.close()


def readable(sock, timeout):
    return bool(select.select([sock], [], [], timeout)[0])


def assert_bounded(vehicle):
    """The vehicle's per-peer state, queues and buffers are within their bounds."""
    for ch in vehicle.channels:
        assert len(ch.parsers) <= MAX_OUTPUTS and len(ch.outputs) <= MAX_OUTPUTS
        if getattr(ch.link, "datagrams", False):  # a datagram's partial packet is dropped; a stream's waits
            assert all(p.buf_len() == 0 for p in ch.parsers.values())
        for out in ch.outputs.values():
            assert len(out.replies) <= REPLY_QUEUE and len(out.downloads) <= 256  # one per mission type
        assert len(getattr(ch.link, "peers", ())) <= MAX_PEERS
    assert len(vehicle._texts) <= 2  # one per kind


def check_burst(udp, burst):
    """Feed ``burst`` to ``udp`` (a UdpVehicle) and check what it counted, sent and holds."""
    grew = udp.feed(burst)
    want = expected_counts(burst, udp.vehicle.signing)
    total = sum(grew.values())
    assert total >= want["counted"], (grew, want)
    assert grew["accepted"] * MIN_PACKET <= sum(len(d.data) for _, d in burst), grew  # no packet out of nothing
    assert grew["accepted"] >= want["accepted"] and grew["unsigned"] >= want["unsigned"], (grew, want)
    assert grew["bad_signature"] >= want["bad_signature"], (grew, want)
    assert grew["accepted"] + grew["bad_signature"] >= want["right_key"] + want["bad_signature"], (grew, want)
    for data, msgs, left in udp.replies():
        assert msgs and left == 0, data  # whole packets ...
        for m in msgs:
            assert m.get_type() != "BAD_DATA" and (m.get_srcSystem(), m.get_srcComponent()) == (1, 1), data
    assert_bounded(udp.vehicle)
    return grew


# ------------------------------------------------------------------ the properties
@pytest.mark.slow
@ci(150)
@given(signed=st.booleans(), session=st.lists(bursts(), min_size=1, max_size=4))
def test_any_datagrams_are_read_counted_and_answered_in_bounded_polls(flight, senders, signed, session):
    vehicle = UdpVehicle(flight.info, flight.source, senders, KEY if signed else None)
    try:
        vehicle.replies()  # what an earlier example's vehicle sent
        for burst in session:
            grew = check_burst(vehicle, burst)
            event("a burst with accepted packets" if grew["accepted"] else "a burst without")
    finally:
        vehicle.close()


def settle(udp):
    """Serve until the replies the vehicle may send are sent: the number still waiting (for
    peers not yet proven)."""
    ch = udp.vehicle.channels[0]
    for _ in range(REPLY_QUEUE * MAX_OUTPUTS):
        if not any(out.replies and ch.link.proven(out.target) for out in ch.outputs.values()):
            break
        udp.service()
    udp.replies()
    return sum(len(out.replies) for out in ch.outputs.values())


def vehicle_memory():
    """Bytes held by the traced allocations made in the vehicle, its links and pymavlink."""
    gc.collect()
    snapshot = tracemalloc.take_snapshot().filter_traces(
        [tracemalloc.Filter(True, "*aether_fdm/mavlink/*"), tracemalloc.Filter(True, "*pymavlink/*")]
    )
    return sum(stat.size for stat in snapshot.statistics("filename"))


@pytest.mark.slow
def test_a_long_hostile_session_keeps_the_vehicle_s_memory_bounded(flight, senders):
    """Bursts as the property above draws them, fed one after the other to one vehicle (without a
    key: every packet reaches the handlers) under tracemalloc: every burst passes the same checks
    and costs at most a bounded peak, and once every peer has been seen the memory the vehicle
    holds with no reply waiting (its queues are bounded, their contents come and go) stops
    growing. The bursts are drawn first and replayed (tracing the drawing too would make this
    many examples too slow), so a failure names its burst instead of shrinking it."""
    session = []

    @ci(300)
    @given(burst=bursts(max_datagrams=32))
    def draw(burst):
        session.append(burst)

    draw()
    settled = len(session) // 3  # every one of SENDERS peers has spoken by then
    tracemalloc.start()
    vehicle = UdpVehicle(flight.info, flight.source, senders)
    peaks, held = [], []
    try:
        for k, burst in enumerate(session):
            start = tracemalloc.get_traced_memory()[0]
            tracemalloc.reset_peak()
            try:
                check_burst(vehicle, burst)
            except AssertionError as exc:
                raise AssertionError(f"burst {k} of {len(session)}: {burst!r:.2000}") from exc
            peaks.append(tracemalloc.get_traced_memory()[1] - start)
            if k >= settled and k % 20 == 0 and settle(vehicle) == 0:
                held.append(vehicle_memory())
    finally:
        tracemalloc.stop()
        vehicle.close()
    assert max(peaks) < 4 * 1024**2, max(peaks)  # a flood of 240 datagrams, their parsing and replies
    assert len(held) >= 2 and max(held) < 1024**2, held  # 16 parsers and 16 destinations: some 130 kB
    assert held[-1] - held[0] < 32 * 1024, held  # the rest of the session adds no per-packet state


@st.composite
def streams(draw):
    """(chunks, packets): a TCP byte stream of packets and junk cut anywhere into chunks, and
    the number of its packets when it has no junk (None otherwise)."""
    pieces = draw(st.lists(st.one_of(packets().map(lambda p: (p.data, 1)), st.binary(min_size=1, max_size=300).map(
        lambda junk: (junk, 0))), min_size=1, max_size=12))  # fmt: skip
    data = b"".join(piece for piece, _ in pieces)
    cuts = sorted(draw(st.sets(st.integers(1, len(data) - 1), max_size=8))) if len(data) > 1 else []
    chunks = [data[a:b] for a, b in zip([0, *cuts], [*cuts, len(data)])]
    return chunks, (len(pieces) if all(n for _, n in pieces) else None)


@pytest.mark.slow
@ci(100)
@given(stream=streams())
def test_any_tcp_byte_stream_is_read_and_parsed_with_a_bounded_buffer(flight, stream):
    """tcpin: a client's stream cut anywhere is read (at most TCP_READ_BYTES per poll) and
    parsed to the last byte, the parser holding less than a packet between reads; a stream of
    nothing but packets is accepted packet for packet, however it is cut."""
    chunks, whole = stream
    clock = Clock()
    vehicle = Vehicle(open_links(["tcpin:127.0.0.1:0"], clock=clock), flight.info, clock=clock)
    link = vehicle.channels[0].link
    client = socket.create_connection(link.local_address, timeout=2)
    try:
        sent = 0
        for chunk in chunks:
            client.sendall(chunk)
            sent += len(chunk)
            for _ in range(sent // TCP_READ_BYTES + 1 + LATE_POLLS):
                clock.now += POLL_INTERVAL_S
                vehicle.service(flight.source)
                parsers = list(vehicle.channels[0].parsers.values())
                if parsers and parsers[0].total_bytes_received == sent:
                    break
                select.select([c.sock for c in link.clients.values()] or [link.sock], [], [], 0.5)  # bytes on their way
            assert len(parsers) == 1 and parsers[0].total_bytes_received == sent
            assert parsers[0].buf_len() < MAX_PACKET
            assert_bounded(vehicle)
        if whole is not None:
            assert vehicle.accepted == whole and vehicle.malformed == 0, (vehicle.accepted, vehicle.malformed, whole)
    finally:
        client.close()
        vehicle.close()

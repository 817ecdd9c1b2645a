"""The MAVLink vehicle: telemetry streams at wall-clock rates, and the answers a ground station
expects, over any number of links; best-effort and bounded, it never blocks its caller.

``Vehicle.service(source)`` is called often (the flight calls it every guidance tick, the
pacing loop while it waits). It sends every stream whose period has passed, built by
``source(name)`` from the latest state (so faster than real time the streams are
decimated in simulated time), reads inbound packets at most every POLL_INTERVAL_S, and
sends queued replies at most REPLY_RATE_HZ per link. Work per wall second is therefore
bounded whatever arrives: a flood costs at most MAX_PACKETS_PER_POLL parses per poll.
Replies go to the peer that asked; a destination the link cannot vouch for (a udpin address
before its ground station's heartbeat: it may be forged) is sent at most REPLY_CREDIT times
the bytes it sent, the rest waits.

Inbound (see docs/mavlink.md): COMMAND_LONG/COMMAND_INT (REQUEST_MESSAGE for
AUTOPILOT_VERSION, HOME_POSITION and every streamed message, GET_HOME_POSITION,
REQUEST_AUTOPILOT_CAPABILITIES; anything else: COMMAND_ACK UNSUPPORTED), the parameter
protocol (read-only: PARAM_SET is answered with the unchanged value), mission download
(MISSION and FENCE, each MISSION_COUNT with the plan's opaque id; a plan replaced in flight,
``set_mission``, does not change a download under way; uploads and clears are DENIED), PING,
and MAVLink FTP (NAKed: no files). With a signing key, unsigned and wrongly signed packets are
dropped and counted.
"""

import hashlib
import hmac
import math
import struct
import time
from collections import OrderedDict, deque
from dataclasses import dataclass, field, replace

from .messages import (
    COMPONENT_ID,
    SYSTEM_ID,
    MissionItem,
    autopilot_version,
    mavlink,
    mission_count,
    param_value,
    with_extensions,
)

LIVE_RATES_HZ = {
    "HEARTBEAT": 1.0,
    "ATTITUDE": 15.0,
    "GLOBAL_POSITION_INT": 5.0,
    "VFR_HUD": 4.0,
    "BATTERY_STATUS": 1.0,
    "SYS_STATUS": 1.0,
    "GPS_RAW_INT": 1.0,
    "EXTENDED_SYS_STATE": 1.0,
    "SYSTEM_TIME": 1.0,
    "MISSION_CURRENT": 1.0,
    "HOME_POSITION": 0.5,
    "WIND_COV": 0.5,
}  # fmt: skip  PX4's "normal" link rates, but BATTERY_STATUS with SYS_STATUS and just before it (as
# ArduPilot streams them, together): MAVSDK takes its battery from SYS_STATUS until it has seen a
# BATTERY_STATUS and reads SYS_STATUS's "not sent" voltage (UINT16_MAX, a pack above 65.534 V) as
# 65.535 V, so a ground station that starts listening at any time sees BATTERY_STATUS first
HIGH_LATENCY_RATES_HZ = {"HIGH_LATENCY2": 0.2}  # every 5 s, as ArduPilot on a satellite link
POLL_INTERVAL_S = 0.01
MAX_PACKETS_PER_POLL = 16  # datagrams (or TCP reads) per link and poll
REPLY_RATE_HZ = 400.0  # replies per link and second (token bucket) ...
REPLY_BURST = 100  # ... of this depth
REPLY_QUEUE = 256  # replies waiting per destination; beyond it the oldest are dropped and counted
MAX_OUTPUTS = 16  # destinations and parsers kept per link (peers that spoke lately)
REPLY_CREDIT = 3  # an unproven address is sent at most 3x the bytes it sent (QUIC's limit, RFC 9000 8.1)
STATUSTEXT_INTERVAL_S = 1.0  # live STATUSTEXT at most this often; the latest one wins
SIGNING_EPOCH_S = 1420070400  # MAVLink 2 signing timestamps count 10 us from 2015-01-01
SIGNING_WINDOW = 6_000_000  # 1 min in 10 us: how far behind the receiver a new stream may start

# MAVLink FTP (payload: seq u16, session u8, opcode u8, size u8, req_opcode u8, burst u8, pad u8, offset u32, data)
FTP_HEADER = struct.Struct("<HBBBBBBI")
FTP_NAK = 129
FTP_FILE_NOT_FOUND, FTP_INVALID_SESSION, FTP_UNKNOWN_COMMAND = 10, 4, 7
_FTP_ERRORS = {
    3: FTP_FILE_NOT_FOUND,
    4: FTP_FILE_NOT_FOUND,
    8: FTP_FILE_NOT_FOUND,
    10: FTP_FILE_NOT_FOUND,
    12: FTP_FILE_NOT_FOUND,
    13: FTP_FILE_NOT_FOUND,
    14: FTP_FILE_NOT_FOUND,
    1: FTP_INVALID_SESSION,
    5: FTP_INVALID_SESSION,
    7: FTP_INVALID_SESSION,
    15: FTP_INVALID_SESSION,
}


def stream_rates(high_latency=None):
    """Stream rates [Hz] for ``high_latency`` None (full stream), "also" or "only"."""
    if high_latency is None:
        return dict(LIVE_RATES_HZ)
    if high_latency == "only":
        return dict(HIGH_LATENCY_RATES_HZ)
    return {**LIVE_RATES_HZ, **HIGH_LATENCY_RATES_HZ}


def signing_key(data):
    """32-byte MAVLink 2 signing key from a key file's bytes: 64 hex digits, or a passphrase
    (printable text, hashed with SHA-256 as MAVProxy's and QGroundControl's signing setup
    do), or 32 raw bytes. ValueError otherwise."""
    stripped = data.strip()
    if len(stripped) == 64 and all(c in b"0123456789abcdefABCDEF" for c in stripped):
        return bytes.fromhex(stripped.decode("ascii"))
    try:
        text = data.decode("utf-8").strip()
    except UnicodeDecodeError:
        text = None
    if text and text.isprintable():
        return hashlib.sha256(text.encode("utf-8")).digest()
    if len(data) == 32:
        return bytes(data)
    raise ValueError("expected 64 hex digits, a passphrase on one line, or 32 raw bytes")


def _signing_now():
    return int((max(time.time(), SIGNING_EPOCH_S) - SIGNING_EPOCH_S) * 100_000)


class InboundSigning:
    """The checks of signed inbound packets (mavlink.io, "Message signing"), one for the whole
    vehicle, in place of pymavlink's ``check_signature``. That one stores the sender's timestamp
    before it verifies the signature (one wrongly signed packet with a far-future timestamp then
    locks the real sender out), and the vehicle kept one per peer address (a captured packet
    resent from another port was a new stream, accepted). Here the signature is verified first
    and only a good one touches any state; the last timestamp is kept per stream, the
    (link id, system id, component id) of the sender, whatever address it comes from."""

    def __init__(self, key):
        self.key = key
        self.timestamp = _signing_now()  # the receiver's own: the wall clock, or the newest accepted packet's
        self.streams = {}  # (link id, system, component) -> timestamp of its last accepted packet

    def now(self):
        """The receiver's timestamp [10 us since 2015]."""
        self.timestamp = max(self.timestamp, _signing_now())
        return self.timestamp

    def check(self, msgbuf, system, component):
        """Whether a signed packet (header .. CRC, link id, 48-bit timestamp, signature) is
        accepted: (1) its signature is SHA-256(key + packet up to the timestamp)[:6]; (2) its
        timestamp is at most one minute behind the receiver's (for a new stream's first packet
        too); (3) it is newer than the last accepted one of its stream. An accepted timestamp
        ahead of the receiver's becomes the receiver's."""
        digest = hashlib.sha256(self.key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            return False
        stream = (msgbuf[-13], system, component)
        timestamp = int.from_bytes(msgbuf[-12:-6], "little")
        if timestamp + SIGNING_WINDOW < self.now():
            return False  # more than a minute old
        if timestamp <= self.streams.get(stream, -1):
            return False  # a replay, or older than what the stream has sent
        self.streams[stream] = timestamp  # grows only with correctly signed packets: key holders
        self.timestamp = max(self.timestamp, timestamp)
        return True


@dataclass(frozen=True)
class VehicleInfo:
    """What the vehicle serves on request: parameters ((name, value), ...), missions
    {MAV_MISSION_TYPE: (MissionItem, ...)}, AUTOPILOT_VERSION and HOME_POSITION messages, and
    the missions' opaque ids {MAV_MISSION_TYPE: id} (MISSION_COUNT.opaque_id; 0 or absent: not
    known)."""

    params: tuple = ()
    missions: dict = field(default_factory=dict)
    autopilot_version: object = None
    home: object = None
    mission_ids: dict = field(default_factory=dict)


class _Output:
    """One destination of a link (``link.targets()``, ``link.reply_target(peer)``): its own
    encoder, so that sequence numbers and signing timestamps run per destination as a ground
    station counts them (a reply to another peer leaves no gap), the replies waiting for it and
    a parameter list on its way to it, and what it may be sent before it is proven."""

    def __init__(self, target, link_id, key):
        self.target = target
        self.encoder = mavlink.MAVLink(None, SYSTEM_ID, COMPONENT_ID)
        if key is not None:
            s = self.encoder.signing
            s.secret_key, s.sign_outgoing, s.link_id, s.timestamp = key, True, link_id, _signing_now()
        self.replies = deque()
        self.param_next = None  # index of the next PARAM_VALUE of a PARAM_REQUEST_LIST
        self.downloads = {}  # mission_type -> the items its last MISSION_COUNT counted, until its MISSION_ACK
        self.credit = 0  # bytes it may still be sent while unproven (link.proven)

    def pending(self):
        return bool(self.replies) or self.param_next is not None


class _Channel:
    """One link: its destinations, a parser per peer, and the reply budget (a token bucket)."""

    def __init__(self, link, link_id, key, inbound):
        self.link, self.link_id, self.key, self.inbound = link, link_id, key, inbound
        self.outputs = OrderedDict()  # target -> _Output, least recently used first
        self.parsers = {}
        self.tokens = float(REPLY_BURST)
        self.refilled = None  # clock time of the last token refill

    def output(self, target):
        out = self.outputs.get(target)
        if out is not None:
            self.outputs.move_to_end(target)
            return out
        if len(self.outputs) >= MAX_OUTPUTS:  # bounded: a spoofer cannot grow it, nor evict a streamed-to peer
            live = set(self.link.targets())
            stale = [t for t in self.outputs if t not in live]
            self.outputs.pop(stale[0] if stale else next(iter(self.outputs)))
        out = self.outputs[target] = _Output(target, self.link_id, self.key)
        return out

    def parser(self, peer):
        p = self.parsers.get(peer)
        if p is None:
            if len(self.parsers) >= MAX_OUTPUTS:  # bounded: a spoofer cannot grow it
                self.parsers.pop(next(iter(self.parsers)))
            p = mavlink.MAVLink(None, 0, 0)
            p.robust_parsing = True
            if self.inbound is not None:
                p.signing.secret_key = self.inbound.key  # pymavlink then calls check_signature on signed packets
                p.check_signature = self.inbound.check
            self.parsers[peer] = p
        return p


class Vehicle:
    """A MAVLink vehicle on ``links`` (from links.open_links), serving ``info``."""

    def __init__(self, links, info, key=None, rates=None, clock=time.monotonic):
        self.clock = clock
        self.info = info
        self.rates = stream_rates() if rates is None else dict(rates)
        self.inbound = None if key is None else InboundSigning(key)
        self.channels = [_Channel(link, i, key, self.inbound) for i, link in enumerate(links)]
        self.signing = key is not None
        now = clock()
        self._due = {name: now for name in self.rates}  # everything at once on the first call
        self._next_stream = now
        self._next_poll = now
        self._texts = OrderedDict()  # kind -> the STATUSTEXT(s) waiting for their turn, longest waiting first
        self._next_text = now
        self._source = lambda name: None
        self.accepted = self.unsigned = self.bad_signature = self.malformed = 0
        self.answered = self.replies_dropped = self.encode_errors = 0
        self.last_encode_error = None

    # ------------------------------------------------------------ outgoing
    def _send(self, ch, out, msg, limited=False):
        """Pack ``msg`` with ``out``'s encoder and send it to its destination; with ``limited``,
        only within ``out.credit`` (False: withheld, to wait for credit or proof)."""
        try:
            packet = msg.pack(out.encoder)
        except Exception as exc:  # a value out of a field's range: skip the packet, never the flight
            self.encode_errors += 1
            self.last_encode_error = f"{msg.get_type()}: {type(exc).__name__}: {exc}"
            return True
        if limited:
            if len(packet) > out.credit:
                return False
            out.credit -= len(packet)
        out.encoder.seq = (out.encoder.seq + 1) % 256
        ch.link.send(packet, out.target)
        return True

    def _broadcast(self, ch, msg):
        """Send ``msg`` to every destination of the link that gets telemetry."""
        targets = ch.link.targets()
        if not targets:
            ch.link.counters.send_dropped += 1  # nobody to send to yet (udpin, tcpin)
        for target in targets:
            self._send(ch, ch.output(target), msg)

    def send_all(self, msg):
        """Send ``msg`` on every link now."""
        if self.signing:
            self._sync_signing()
        for ch in self.channels:
            self._broadcast(ch, msg)

    def statustext(self, msg, kind="state"):
        """Queue a STATUSTEXT, or the chunks of one long text (a sequence); a text goes out at most
        every STATUSTEXT_INTERVAL_S, the kind waiting longest first, and a newer text of the same
        ``kind`` ("state": modes and battery, "plan": the plans) replaces one still waiting."""
        self._texts.pop(kind, None)
        self._texts[kind] = (msg,) if isinstance(msg, mavlink.MAVLink_message) else tuple(msg)

    def _send_text(self):
        for msg in self._texts.popitem(last=False)[1]:
            self.send_all(msg)

    def flush_text(self):
        """Send the waiting STATUSTEXTs now (at the end: nothing comes after them)."""
        while self._texts:
            self._send_text()

    def set_mission(self, mission_type, items, opaque_id):
        """Serve ``items`` as the ``mission_type`` plan from now on, named ``opaque_id`` (a new
        plan in flight). A download that began before (its MISSION_COUNT sent) goes on with the
        items it counted, so every download is the plan its MISSION_COUNT.opaque_id names."""
        self.info = replace(
            self.info,
            missions={**self.info.missions, mission_type: tuple(items)},
            mission_ids={**self.info.mission_ids, mission_type: int(opaque_id)},
        )

    def _sync_signing(self):
        now = self.inbound.now()  # the wall clock, or a newer accepted timestamp (the signing rules)
        for ch in self.channels:
            for out in ch.outputs.values():
                s = out.encoder.signing
                s.timestamp = max(s.timestamp, now)

    def next_deadline(self):
        """Clock time by which ``service`` should run again."""
        deadline = min(self._next_stream, self._next_poll)
        return min(deadline, self._next_text) if self._texts else deadline

    def service(self, source, now=None):
        """Send due streams from ``source(name) -> message or None``, read inbound, send replies."""
        now = self.clock() if now is None else now
        self._source = source
        if now >= self._next_stream:
            if self.signing:
                self._sync_signing()
            nearest = math.inf
            for name, rate in self.rates.items():
                due = self._due[name]
                if now >= due:
                    msg = source(name)
                    if msg is not None:
                        for ch in self.channels:
                            self._broadcast(ch, msg)
                    period = 1.0 / rate
                    due = due + period if due + period > now else now + period  # no bursts after a stall
                    self._due[name] = due
                nearest = min(nearest, due)
            self._next_stream = nearest
        if self._texts and now >= self._next_text:
            self._send_text()
            self._next_text = now + STATUSTEXT_INTERVAL_S
        if now >= self._next_poll:
            self._next_poll = now + POLL_INTERVAL_S
            for ch in self.channels:
                self._poll(ch)
                self._flush(ch, now)

    # ------------------------------------------------------------ inbound
    def _poll(self, ch):
        try:
            received = ch.link.receive(MAX_PACKETS_PER_POLL)
        except Exception:  # never let a socket surprise reach the flight
            return
        datagrams = getattr(ch.link, "datagrams", False)
        for peer, data in received:
            parser = ch.parser(peer)
            try:
                msgs = parser.parse_buffer(data) or ()
            except Exception:  # the parser's own guards missed it: count and move on
                self.malformed += 1
                ch.parsers.pop(peer, None)
                continue
            if datagrams and parser.buf_len() > 0:
                # a UDP datagram holds whole packets: a partial one at its end is junk, and must
                # not swallow the start of the next datagram
                self.malformed += 1
                parser.buf, parser.buf_index = bytearray(), 0
                parser.expected_length = mavlink.HEADER_LEN_V1 + 2
            for msg in msgs:
                self._classify(ch, peer, msg)

    def _classify(self, ch, peer, msg):
        kind = msg.get_type()
        if kind == "BAD_DATA":
            data = bytes(msg.data)
            if msg.reason == "Invalid signature":
                if len(data) > 2 and data[0] == mavlink.PROTOCOL_MARKER_V2 and data[2] & mavlink.MAVLINK_IFLAG_SIGNED:
                    self.bad_signature += 1
                else:
                    self.unsigned += 1
            else:
                self.malformed += 1
            return
        if kind.startswith("UNKNOWN_"):  # an id outside the common dialect: its signature is never checked
            self.malformed += 1
            return
        self.accepted += 1
        if msg.get_srcSystem() == SYSTEM_ID and msg.get_srcComponent() == COMPONENT_ID:
            return  # our own packets echoed back (broadcast)
        ch.link.heard(peer, kind == "HEARTBEAT" and msg.type == mavlink.MAV_TYPE_GCS)
        out = ch.output(ch.link.reply_target(peer))  # replies go to the asker
        out.credit += REPLY_CREDIT * len(msg.get_msgbuf())
        try:
            self._handle(out, msg, kind)
        except Exception:  # hostile field values (e.g. NaN indices): ignore the request
            self.malformed += 1

    def _for_us(self, msg):
        system = getattr(msg, "target_system", 0)
        component = getattr(msg, "target_component", 0)
        return system in (0, SYSTEM_ID) and component in (0, COMPONENT_ID)

    def _reply(self, out, msg):
        if len(out.replies) >= REPLY_QUEUE:
            out.replies.popleft()
            self.replies_dropped += 1
        out.replies.append(msg)

    def _flush(self, ch, now):
        last = now if ch.refilled is None else ch.refilled
        ch.tokens = min(REPLY_BURST, ch.tokens + (now - last) * REPLY_RATE_HZ)
        ch.refilled = now
        for target in [t for t in ch.outputs if not ch.link.has(t)]:
            ch.outputs.pop(target)  # a TCP client that has gone, with whatever it was waiting for
        pending = [out for out in ch.outputs.values() if out.pending()]
        if pending and self.signing:
            self._sync_signing()
        params = self.info.params
        while pending and ch.tokens >= 1.0:  # one packet per destination in turn
            withheld = set()
            for out in pending:
                if ch.tokens < 1.0:
                    break
                msg = out.replies[0] if out.replies else param_value(params, out.param_next)
                if not self._send(ch, out, msg, limited=not ch.link.proven(out.target)):
                    withheld.add(out)  # it waits in its queue
                    continue
                if out.replies:
                    out.replies.popleft()
                else:
                    out.param_next = out.param_next + 1 if out.param_next + 1 < len(params) else None
                ch.tokens -= 1.0
                self.answered += 1
            pending = [out for out in pending if out.pending() and out not in withheld]

    def _handle(self, out, msg, kind):
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind == "HEARTBEAT" or not self._for_us(msg):
            return
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(out, msg, src)
        elif kind == "PARAM_REQUEST_LIST":
            if out.param_next is None and self.info.params:  # a list on its way is not restarted by repeats
                out.param_next = 0
        elif kind in ("PARAM_REQUEST_READ", "PARAM_SET"):
            self._param(out, msg, kind, src)
        elif kind == "MISSION_REQUEST_LIST":
            mission_type = msg.mission_type
            items = self.info.missions.get(mission_type, ())
            if mission_type in self.info.missions:
                out.downloads[mission_type] = items
            opaque_id = self.info.mission_ids.get(mission_type, 0)
            self._reply(out, mission_count(*src, len(items), mission_type, opaque_id))
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            items = out.downloads.get(msg.mission_type)
            if items is None:
                items = self.info.missions.get(msg.mission_type, ())
            if 0 <= msg.seq < len(items):
                item = items[msg.seq]
                build = item.message if kind == "MISSION_REQUEST_INT" else item.float_message
                self._reply(out, build(msg.seq, msg.mission_type, *src))
            else:
                self._reply(
                    out,
                    mavlink.MAVLink_mission_ack_message(*src, mavlink.MAV_MISSION_INVALID_SEQUENCE, msg.mission_type),
                )
        elif kind == "MISSION_ACK":  # the end of a download
            out.downloads.pop(msg.mission_type, None)
        elif kind in ("MISSION_COUNT", "MISSION_CLEAR_ALL", "MISSION_ITEM_INT", "MISSION_ITEM"):
            # the mission is the schedule's: read-only (the ACK's opaque_id stays 0: it would name
            # the plan an accepted upload made, and a ground station would take its refused plan
            # for the vehicle's)
            self._reply(out, mavlink.MAVLink_mission_ack_message(*src, mavlink.MAV_MISSION_DENIED, msg.mission_type))
        elif kind == "FILE_TRANSFER_PROTOCOL":
            self._ftp_nak(out, msg, src)
        elif kind == "PING" and msg.target_system == 0:  # a ping request, not a reply
            self._reply(out, mavlink.MAVLink_ping_message(msg.time_usec, msg.seq, *src))
        # REQUEST_DATA_STREAM, SET_MESSAGE_INTERVAL (a command), SETUP_SIGNING ...: the rates and
        # the key are fixed by the operator

    def _command(self, out, msg, src):
        cmd = msg.command
        answer = None
        if cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            answer = self._message_by_id(msg.param1)
        elif cmd == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            answer = self._message_by_id(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
        elif cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
            answer = self._message_by_id(mavlink.MAVLINK_MSG_ID_HOME_POSITION)
        result = mavlink.MAV_RESULT_UNSUPPORTED if answer is None else mavlink.MAV_RESULT_ACCEPTED
        self._reply(out, mavlink.MAVLink_command_ack_message(cmd, result, 0, 0, *src))
        if answer is not None:
            self._reply(out, answer)  # the spec's order: the ACK, then the message

    def _message_by_id(self, msg_id):
        if not (isinstance(msg_id, (int, float)) and math.isfinite(msg_id)):
            return None
        cls = mavlink.mavlink_map.get(int(msg_id))
        if cls is None:
            return None
        name = cls.msgname
        if name == "AUTOPILOT_VERSION":
            version = self.info.autopilot_version
            return version if version is not None else autopilot_version()
        msg = self._source(name) if name in self.rates or name == "HOME_POSITION" else None
        if msg is None and name == "HOME_POSITION":
            msg = self.info.home
        return msg

    def _param(self, out, msg, kind, src):
        params = self.info.params
        name = msg.param_id.decode("ascii", "replace") if isinstance(msg.param_id, bytes) else str(msg.param_id)
        index = msg.param_index if kind == "PARAM_REQUEST_READ" else -1
        if index < 0:
            index = next((i for i, (n, _) in enumerate(params) if n == name), -1)
        if 0 <= index < len(params):
            self._reply(out, param_value(params, index))  # PARAM_SET too: the unchanged value
        elif hasattr(mavlink, "MAVLink_param_error_message"):  # a pymavlink without it: no answer, as before it
            self._reply(
                out,
                mavlink.MAVLink_param_error_message(
                    *src,
                    name.encode("ascii", "replace")[:16],
                    msg.param_index if kind == "PARAM_REQUEST_READ" else -1,
                    mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST,
                ),
            )

    def _ftp_nak(self, out, msg, src):
        payload = bytes(msg.payload)
        if len(payload) < FTP_HEADER.size:
            payload = payload + bytes(FTP_HEADER.size - len(payload))
        seq, session, opcode = FTP_HEADER.unpack_from(payload)[:3]
        error = _FTP_ERRORS.get(opcode, FTP_UNKNOWN_COMMAND)
        nak = FTP_HEADER.pack((seq + 1) & 0xFFFF, session, FTP_NAK, 1, opcode, 0, 0, 0) + bytes([error])
        self._reply(out, mavlink.MAVLink_file_transfer_protocol_message(0, *src, list(nak.ljust(251, b"\0"))))

    # ------------------------------------------------------------ the end
    def close(self):
        for ch in self.channels:
            try:
                ch.link.close()
            except OSError:
                pass

    def report(self):
        outputs = []
        for ch in self.channels:
            c = ch.link.counters
            outputs.append(
                {
                    "url": ch.link.endpoint.text,
                    "packets_sent": c.packets_sent,
                    "bytes_sent": c.bytes_sent,
                    "send_errors": c.send_errors,
                    "send_dropped": c.send_dropped,
                    "last_error": c.last_error,
                    **ch.link.describe(),
                }
            )
        total = lambda key: sum(o[key] for o in outputs)  # noqa: E731
        return {
            "outputs": outputs,
            "signing": self.signing,
            "streams_hz": dict(self.rates),
            "packets_sent": total("packets_sent"),
            "bytes_sent": total("bytes_sent"),
            "send_errors": total("send_errors"),
            "send_dropped": total("send_dropped"),
            "encode_errors": self.encode_errors,
            "last_encode_error": self.last_encode_error,
            "inbound_accepted": self.accepted,
            "inbound_rejected": {
                "unsigned": self.unsigned,
                "bad_signature": self.bad_signature,
                "malformed": self.malformed,
            },
            "replies_sent": self.answered,
            "replies_dropped": self.replies_dropped,
        }


class MissionLog:
    """The plans a vehicle announced in a log, in order: a MISSION_COUNT (with its opaque id) and
    the items it counts make one, and ``add(msg)`` returns (mission_type, items, opaque id) when its
    last item arrives. Items that no MISSION_COUNT announced (tlogs of older versions, other tools'
    logs) are kept by sequence number in ``loose`` {mission_type: {seq: MissionItem}}."""

    def __init__(self):
        self.pending = {}  # mission_type -> (count, opaque id, {seq: MissionItem})
        self.loose = {}

    def add(self, msg):
        kind, mission_type = msg.get_type(), msg.mission_type
        if kind == "MISSION_COUNT":
            msg = with_extensions(msg)
            if msg.count == 0:
                self.pending.pop(mission_type, None)
                return mission_type, (), msg.opaque_id
            self.pending[mission_type] = (msg.count, msg.opaque_id, {})
            return None
        pending = self.pending.get(mission_type)
        if pending is None:
            self.loose.setdefault(mission_type, {})[msg.seq] = MissionItem.from_message(msg)
            return None
        count, opaque_id, items = pending
        if msg.seq < count:
            items[msg.seq] = MissionItem.from_message(msg)
        if len(items) < count:
            return None
        del self.pending[mission_type]
        return mission_type, tuple(items[seq] for seq in range(count)), opaque_id

    def loose_missions(self):
        """{mission_type: (MissionItem, ...)} of the loose items, in sequence order."""
        return {t: tuple(items[s] for s in sorted(items)) for t, items in self.loose.items()}

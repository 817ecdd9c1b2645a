"""Telemetry logs (.tlog): [8-byte big-endian Unix time in us][MAVLink packet], repeated.

``TlogWriter`` records in simulated time (no socket, no clock): the timestamp of a packet
is the flight's epoch plus its simulated time, so a 24 h flight computed in a minute
replays as 24 h. ``read_tlog`` frames a tlog (ours or another tool's) for the replay.
"""

import struct
from collections import Counter

from ..errors import InputError
from ..storage import read_input
from .messages import COMPONENT_ID, SYSTEM_ID, mavlink

_TIME = struct.Struct(">Q")


class TlogWriter:
    """Packets in memory (bytes at the end); unsigned (the file is local; replay signs)."""

    def __init__(self, epoch_us):
        self.epoch_us = int(epoch_us)
        self.buf = bytearray()
        self.encoder = mavlink.MAVLink(None, SYSTEM_ID, COMPONENT_ID)
        self.counts = Counter()
        self.encode_errors = 0
        self._last_us = 0

    def record(self, t_s, msg):
        try:
            packet = msg.pack(self.encoder)  # packed first: a failure leaves no orphan timestamp
        except Exception:
            self.encode_errors += 1
            return
        self.encoder.seq = (self.encoder.seq + 1) % 256
        us = max(self._last_us, self.epoch_us + int(round(t_s * 1e6)))  # never backwards
        self._last_us = us
        self.buf += _TIME.pack(us)
        self.buf += packet
        self.counts[msg.get_type()] += 1

    def getvalue(self):
        return bytes(self.buf)

    def report(self):
        return {
            "packets": sum(self.counts.values()),
            "bytes": len(self.buf),
            "messages": dict(sorted(self.counts.items())),
            "encode_errors": self.encode_errors,
        }


def _packet_size(data, i):
    """Length of the MAVLink packet starting at ``data[i]``: None when none starts there, -1
    when the file ends inside its header."""
    magic = data[i]
    if magic == mavlink.PROTOCOL_MARKER_V2:
        if i + 3 > len(data):
            return -1
        return (
            12
            + data[i + 1]
            + (mavlink.MAVLINK_SIGNATURE_BLOCK_LEN if data[i + 2] & mavlink.MAVLINK_IFLAG_SIGNED else 0)
        )
    if magic == mavlink.PROTOCOL_MARKER_V1:
        if i + 2 > len(data):
            return -1
        return 8 + data[i + 1]
    return None


def packet_msgid(packet):
    if packet[0] == mavlink.PROTOCOL_MARKER_V2:
        return packet[7] | packet[8] << 8 | packet[9] << 16
    return packet[5]


class Tlog:
    """A framed tlog: ``records`` [(time_us, packet bytes)], and whether a truncated last
    record was dropped."""

    def __init__(self, records, truncated):
        self.records = records
        self.truncated = truncated

    def decode(self, ids=None):
        """(time_us, message) of every record (with ``ids``, of those message ids only)
        that decodes; undecodable ones are skipped."""
        parser = mavlink.MAVLink(None, 0, 0)
        for us, packet in self.records:
            if ids is not None and packet_msgid(packet) not in ids:
                continue
            try:
                yield us, parser.decode(bytearray(packet))
            except Exception:
                continue


def read_tlog(path):
    """Frame a tlog file; InputError when it is missing, unreadable, empty or corrupt (a
    truncated last record, as a killed logger leaves, is dropped)."""
    label = str(path)
    data = read_input(path, "tlog")
    records, i, n = [], 0, len(data)
    while i < n:
        if i + 9 > n:
            break  # truncated: a timestamp without a packet
        size = _packet_size(data, i + 8)
        if size is None:
            raise InputError(f"{label}: not a tlog (no MAVLink packet at byte {i + 8})")
        if size < 0 or i + 8 + size > n:
            break
        records.append((_TIME.unpack_from(data, i)[0], data[i + 8 : i + 8 + size]))
        i += 8 + size
    if not records:
        raise InputError(f"{label}: empty tlog (no complete MAVLink packet)")
    return Tlog(records, truncated=i < n)

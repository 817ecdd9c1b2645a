"""Telemetry logs (.tlog): [8-byte big-endian Unix time in us][MAVLink packet], repeated.

``TlogWriter`` records in simulated time (no socket, no clock): the timestamp of a packet
is the flight's epoch plus its simulated time, so a 24 h flight computed in a minute
replays as 24 h. It keeps the log in memory, or streams it to a file through a bounded
buffer (a 744 h flight's log at the full rate is about 120 MB; a flight of days logs at
``telemetry.LONG_TLOG``'s lower rate). ``read_tlog`` frames a tlog (ours or another
tool's) for the replay, and ``Tlog.timeline`` gives the clock it is replayed by.
"""

import os
import struct
from collections import Counter

from ..errors import InputError
from ..io.files import read_input
from .messages import COMPONENT_ID, SYSTEM_ID, mavlink

_TIME = struct.Struct(">Q")
MAX_STEP_S = 3600.0  # a tlog's clock jumping further ahead between two records is not waited for
BUFFER_BYTES = 1 << 16  # a streamed tlog is written out in blocks of about this size


class TlogWriter:
    """A tlog in simulated time; unsigned (the file is local; replay signs).

    ``out``: None keeps the packets in memory (``getvalue()``); a binary file object open for
    writing, or a path (created or truncated, closed by ``close()``), streams them: they wait
    in a buffer that is written out whenever it holds ``buffer_bytes``, and by ``flush()`` and
    ``close()``. A failed write (a full disk) never reaches the flight: it is kept in ``error``
    (and the report), and nothing more is written. ``packets`` and ``bytes`` count what was
    recorded either way.
    """

    def __init__(self, epoch_us, out=None, buffer_bytes=BUFFER_BYTES):
        self.epoch_us = int(epoch_us)
        self.buf = bytearray()
        self.encoder = mavlink.MAVLink(None, SYSTEM_ID, COMPONENT_ID)
        self.counts = Counter()
        self.encode_errors = 0
        self.bytes = 0  # recorded, buffered or written
        self.error = None  # the first failed write, as text
        self._last_us = 0
        self.buffer_bytes = max(1, int(buffer_bytes))
        self._owned = isinstance(out, (str, os.PathLike))
        self.file = open(out, "wb") if self._owned else out  # closed by close()
        self.path = os.fspath(out) if self._owned else getattr(out, "name", None)

    @property
    def packets(self):
        return sum(self.counts.values())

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
        self.bytes += _TIME.size + len(packet)
        self.counts[msg.get_type()] += 1
        if self.file is not None and len(self.buf) >= self.buffer_bytes:
            self.flush()

    def flush(self):
        """Write the buffer out (streamed; nothing in memory mode)."""
        if self.file is None or not self.buf:
            return
        if self.error is None:
            try:
                self.file.write(self.buf)
                self.file.flush()
            except (OSError, ValueError) as exc:  # a full disk, a closed file
                self.error = f"{type(exc).__name__}: {exc}"
        self.buf.clear()

    def close(self):
        """Flush, and close the file if it was opened from a path (a file object given stays open)."""
        if self.file is None:
            return
        self.flush()
        if self._owned and not self.file.closed:
            try:
                self.file.close()
            except OSError as exc:
                self.error = self.error or f"{type(exc).__name__}: {exc}"

    def getvalue(self):
        """The whole tlog (memory mode only)."""
        if self.file is not None:
            raise ValueError(f"the tlog was streamed to {self.path or 'a file'}: read it there")
        return bytes(self.buf)

    def report(self):
        out = {
            "packets": self.packets,
            "bytes": self.bytes,
            "messages": dict(sorted(self.counts.items())),
            "encode_errors": self.encode_errors,
        }
        if self.file is not None:
            out.update(path=self.path, write_error=self.error)
        return out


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

    def decode(self, ids=None, times=None):
        """(time_us, message) of every record (with ``ids``, of those message ids only)
        that decodes; undecodable ones are skipped. ``times``: the records' times to give
        instead of their own (``timeline()``'s)."""
        parser = mavlink.MAVLink(None, 0, 0)
        for i, (us, packet) in enumerate(self.records):
            if ids is not None and packet_msgid(packet) not in ids:
                continue
            try:
                yield (us if times is None else times[i]), parser.decode(bytearray(packet))
            except Exception:
                continue

    def timeline(self, max_step_s=MAX_STEP_S):
        """(times, jumps): the replay clock of every record [us after the first record], and the
        indices of the records where the tlog's clock stepped back or jumped more than
        ``max_step_s`` ahead (a clock being set, or a corrupt or hostile timestamp such as
        2**63 - 1). Such a step takes no time on the replay clock, which then follows the
        record's clock: a wrong timestamp costs no wait, a clock that was set costs no rush."""
        max_step_us = int(max_step_s * 1e6)
        times, jumps = [], []
        t_us, previous = 0, self.records[0][0]
        for i, (us, _) in enumerate(self.records):
            step = us - previous
            if 0 <= step <= max_step_us:
                t_us += step
            else:
                jumps.append(i)
            times.append(t_us)
            previous = us
        return times, jumps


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

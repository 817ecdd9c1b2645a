"""Network links for the vehicle, from pymavlink-style connection strings; never blocking.

    udpout:HOST:PORT    send to a ground station listening there (QGroundControl listens on
                        udp 14550); its replies are read on the same socket
    udpin:HOST:PORT     listen (``udp:`` is the same); stream to every peer that has shown it is
                        a ground station (a HEARTBEAT of type GCS) and was heard in the last
                        PEER_TIMEOUT_S (at most MAX_PEERS); answer others within a credit
    udpbcast:ADDR:PORT  broadcast to ADDR (e.g. 192.168.1.255)
    tcp:HOST:PORT       connect to a TCP server; refused or dropped connections are retried
                        every TCP_RETRY_S
    tcpin:HOST:PORT     accept up to MAX_PEERS TCP clients

HOST is a name, an IPv4 address or an IPv6 address in brackets (``udpout:[::1]:14550``; not
for udpbcast: IPv6 has no broadcast). A name is used by its IPv4 address when it has one.

Every link sends to destinations (``targets()``: telemetry goes to each) and names the one a
reply to a peer goes to (``reply_target(peer)``): the fixed destination of udpout, udpbcast and
tcp (None), the asking peer of udpin and tcpin. ``proven(target)`` says whether a destination
is known to want what it is sent: a UDP source address can be forged, so a udpin peer is proven
only by its ground station's heartbeats; the vehicle answers an unproven one in proportion to
what it sent, and streams nothing to it (no reflection of a forged packet into a flood).

Sockets are non-blocking: a send that would block is dropped and counted, an OSError is
counted and swallowed, so no listener, a refused or unreachable destination or a slow TCP
reader never stalls the flight. Serial ports and files are not links here (a blocking
write could stall the flight; the tlog is the file). Host names are resolved once, at open.
"""

import contextlib
import errno
import socket
import time
from collections import OrderedDict
from typing import NamedTuple

from ..errors import InputError

KINDS = {"udpout": "udpout", "udpin": "udpin", "udp": "udpin", "udpbcast": "udpbcast", "tcp": "tcp", "tcpin": "tcpin"}
PEER_TIMEOUT_S = 10.0  # a ground station heartbeats at 1 Hz: ten missed ones
MAX_PEERS = 8
TCP_RETRY_S = 2.0
TCP_BUFFER_BYTES = 64 * 1024  # unsent bytes kept per TCP peer; beyond it new packets are dropped
UDP_MAX_DATAGRAM = 65535
TCP_READ_BYTES = 4096  # per peer and poll: bounds the work a flood can cause


class Endpoint(NamedTuple):
    kind: str  # udpout, udpin, udpbcast, tcp, tcpin
    host: str
    port: int
    text: str  # as given


def parse_endpoint(text):
    """Endpoint of a connection string; InputError naming what is wrong."""
    scheme, sep, rest = str(text).partition(":")
    if not sep or scheme.lower() not in KINDS:
        raise InputError(
            f"--mavlink {text!r}: expected udpout:HOST:PORT, udpin:HOST:PORT, udpbcast:ADDR:PORT, "
            "tcp:HOST:PORT or tcpin:HOST:PORT (serial ports and files are not supported)"
        )
    kind = KINDS[scheme.lower()]
    if rest.startswith("["):  # [IPv6]:PORT
        host, sep, port_text = rest[1:].partition("]")
        if not sep or not host or not port_text.startswith(":"):
            raise InputError(f"--mavlink {text!r}: expected {scheme}:[IPv6 address]:PORT")
        port_text = port_text[1:]
        if kind == "udpbcast":
            raise InputError(f"--mavlink {text!r}: udpbcast needs an IPv4 broadcast address (IPv6 has no broadcast)")
    else:
        host, sep, port_text = rest.rpartition(":")
        if not sep or not host:
            raise InputError(f"--mavlink {text!r}: expected {scheme}:HOST:PORT")
        if ":" in host:
            raise InputError(f"--mavlink {text!r}: an IPv6 address goes in brackets: {scheme}:[{host}]:{port_text}")
    try:
        port = int(port_text)
    except ValueError:
        raise InputError(f"--mavlink {text!r}: port {port_text!r} is not a number") from None
    lowest = 0 if kind in ("udpin", "tcpin") else 1  # 0: any free port (listening links)
    if not lowest <= port <= 65535:
        raise InputError(f"--mavlink {text!r}: port {port} is outside {lowest}-65535")
    return Endpoint(kind, host, port, str(text))


def _resolve(endpoint, sock_type):
    """(address family, socket address) of an endpoint: an IPv6 literal as itself, a name or IPv4
    address by its first IPv4 address, else its first IPv6 one (ground stations listen on IPv4)."""
    family = socket.AF_INET6 if ":" in endpoint.host else socket.AF_UNSPEC
    try:
        infos = socket.getaddrinfo(endpoint.host, endpoint.port, family, sock_type)
    except (socket.gaierror, UnicodeError) as exc:
        raise InputError(f"--mavlink {endpoint.text!r}: cannot resolve {endpoint.host!r}: {exc}") from None
    info = next((i for i in infos if i[0] == socket.AF_INET), infos[0])
    return info[0], info[4]


def _socket(endpoint, family, sock_type):
    try:
        return socket.socket(family, sock_type)
    except OSError as exc:  # e.g. IPv6 disabled on this machine
        raise InputError(f"--mavlink {endpoint.text!r}: {exc.strerror or exc}") from None


class Counters:
    def __init__(self):
        self.packets_sent = self.bytes_sent = self.send_errors = self.send_dropped = 0
        self.last_error = None

    def error(self, exc):
        self.send_errors += 1
        self.last_error = f"{type(exc).__name__}: {exc}"


@contextlib.contextmanager
def _closed_on_failure(sock, endpoint):
    """Close ``sock`` if opening the endpoint fails; an OSError becomes a one-line InputError."""
    try:
        yield
    except OSError as exc:
        sock.close()
        raise InputError(f"--mavlink {endpoint.text!r}: {exc.strerror or exc}") from None


class _UdpLink:
    """udpout / udpbcast (fixed destination) and udpin (peers that spoke to us)."""

    datagrams = True  # every read is whole packets

    def __init__(self, endpoint, clock=time.monotonic):
        self.endpoint, self.clock, self.counters = endpoint, clock, Counters()
        family, address = _resolve(endpoint, socket.SOCK_DGRAM)
        self.sock = _socket(endpoint, family, socket.SOCK_DGRAM)
        self.peers = OrderedDict()  # udpin: address -> last time heard [clock s]
        self.destination = None
        with _closed_on_failure(self.sock, endpoint):
            self.sock.setblocking(False)
            if endpoint.kind == "udpin":
                # no SO_REUSEADDR: on UDP it would let a second listener (ours or a ground station's)
                # bind the same port and take part of its datagrams; UDP has no TIME_WAIT to wait out
                self.sock.bind(address)
            else:
                if endpoint.kind == "udpbcast":
                    self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
                self.sock.bind(("::" if family == socket.AF_INET6 else "0.0.0.0", 0))
                self.destination = address

    @property
    def local_address(self):
        return self.sock.getsockname()

    def targets(self):
        """Where telemetry goes: (None,), the fixed destination, or udpin's peers."""
        if self.destination is not None:
            return (None,)
        now = self.clock()
        while self.peers and next(iter(self.peers.values())) < now - PEER_TIMEOUT_S:
            self.peers.popitem(last=False)
        return tuple(self.peers)

    def reply_target(self, peer):
        return peer if self.destination is None else None

    def has(self, target):
        return True  # an address can always be sent to

    def proven(self, target):
        return target is None or target in self.targets()

    def send(self, packet, target):
        """Send ``packet`` to ``target`` (a peer's address, or None: the fixed destination)."""
        c = self.counters
        try:
            self.sock.sendto(packet, self.destination if target is None else target)
            c.packets_sent += 1
            c.bytes_sent += len(packet)
        except BlockingIOError:
            c.send_dropped += 1
        except OSError as exc:  # unreachable network, ICMP refusals reported late, ...
            c.error(exc)

    def receive(self, max_packets):
        """Up to ``max_packets`` (peer, datagram); never blocks."""
        out = []
        for _ in range(max_packets):
            try:
                data, address = self.sock.recvfrom(UDP_MAX_DATAGRAM)
            except BlockingIOError:
                break
            except OSError:  # e.g. ECONNREFUSED from an earlier send: nothing to read
                continue
            out.append((address, data))
        return out

    def heard(self, peer, ground_station):
        """A peer whose MAVLink was accepted: on udpin, a ``ground_station`` (its packet was a GCS
        heartbeat) gets telemetry from now on, and any accepted packet keeps a streamed-to peer."""
        if self.endpoint.kind != "udpin" or not (ground_station or peer in self.peers):
            return
        self.peers[peer] = self.clock()
        self.peers.move_to_end(peer)
        while len(self.peers) > MAX_PEERS:
            self.peers.popitem(last=False)

    def close(self):
        self.sock.close()

    def describe(self):
        return {"peers": len(self.targets())}


def _stream_socket(sock):
    sock.setblocking(False)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return sock


class _TcpStream:
    """One connected TCP socket with a bounded output buffer."""

    def __init__(self, sock):
        self.sock = sock
        self.out = bytearray()
        self.alive = True

    def queue(self, packet, counters):
        if len(self.out) + len(packet) > TCP_BUFFER_BYTES:
            counters.send_dropped += 1  # a slow reader: drop whole packets, keep the framing
            return
        self.out += packet
        counters.packets_sent += 1
        counters.bytes_sent += len(packet)
        self.flush(counters)

    def flush(self, counters):
        while self.out and self.alive:
            try:
                n = self.sock.send(self.out)
            except BlockingIOError:
                return
            except OSError as exc:
                counters.error(exc)
                self.alive = False
                return
            del self.out[:n]

    def read(self):
        try:
            data = self.sock.recv(TCP_READ_BYTES)
        except BlockingIOError:
            return b""
        except OSError:
            self.alive = False
            return b""
        if not data:
            self.alive = False
        return data

    def close(self):
        self.alive = False
        self.sock.close()


class _TcpClient:
    def __init__(self, endpoint, clock=time.monotonic):
        self.endpoint, self.clock, self.counters = endpoint, clock, Counters()
        self.family, self.address = _resolve(endpoint, socket.SOCK_STREAM)
        self.stream = None
        self.connecting = _stream_socket(_socket(endpoint, self.family, socket.SOCK_STREAM))  # a connect in progress
        self.retry_at = 0.0
        self._advance()

    def _advance(self):
        """Drive the non-blocking connect; reconnect TCP_RETRY_S after a failure."""
        if self.stream is not None:
            if self.stream.alive:
                return
            self.stream.close()
            self.stream, self.retry_at = None, self.clock() + TCP_RETRY_S
        if self.connecting is None:
            if self.clock() < self.retry_at:
                return
            try:
                self.connecting = _stream_socket(socket.socket(self.family, socket.SOCK_STREAM))
            except OSError as exc:  # e.g. out of file descriptors: count it, retry later
                self.counters.error(exc)
                self.retry_at = self.clock() + TCP_RETRY_S
                return
        code = self.connecting.connect_ex(self.address)
        if code in (0, errno.EISCONN):
            self.stream, self.connecting = _TcpStream(self.connecting), None
        elif code not in (errno.EINPROGRESS, errno.EALREADY, errno.EWOULDBLOCK):
            self.counters.error(OSError(code, errno.errorcode.get(code, str(code))))
            self.connecting.close()
            self.connecting, self.retry_at = None, self.clock() + TCP_RETRY_S

    def targets(self):
        return (None,)

    def reply_target(self, peer):
        return None

    def has(self, target):
        return True

    def proven(self, target):
        return True  # a destination the operator chose

    def send(self, packet, target):
        self._advance()
        if self.stream is None:
            self.counters.send_dropped += 1  # not connected (yet)
            return
        self.stream.queue(packet, self.counters)

    def receive(self, max_packets):
        self._advance()
        if self.stream is None:
            return []
        self.stream.flush(self.counters)
        data = self.stream.read()
        return [("tcp", data)] if data else []

    def heard(self, peer, ground_station):
        pass

    def close(self):
        if self.connecting is not None:
            self.connecting.close()
        if self.stream is not None:
            self.stream.close()

    def describe(self):
        return {"connected": self.stream is not None and self.stream.alive}


class _TcpServer:
    def __init__(self, endpoint, clock=time.monotonic):
        self.endpoint, self.clock, self.counters = endpoint, clock, Counters()
        family, address = _resolve(endpoint, socket.SOCK_STREAM)
        self.sock = _socket(endpoint, family, socket.SOCK_STREAM)
        with _closed_on_failure(self.sock, endpoint):
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self.sock.bind(address)
            self.sock.listen(MAX_PEERS)
            self.sock.setblocking(False)
        self.clients = OrderedDict()  # client number -> _TcpStream, oldest first
        self._accepted = 0  # clients accepted so far: numbers are never reused

    @property
    def local_address(self):
        return self.sock.getsockname()

    def _accept(self):
        while True:
            try:
                sock, _ = self.sock.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            self._accepted += 1
            self.clients[self._accepted] = _TcpStream(_stream_socket(sock))
            while len(self.clients) > MAX_PEERS:
                self.clients.popitem(last=False)[1].close()

    def _prune(self):
        for number in [n for n, c in self.clients.items() if not c.alive]:
            self.clients.pop(number).close()

    def targets(self):
        """The connected clients (by number): telemetry goes to every one."""
        self._prune()
        return tuple(self.clients)

    def reply_target(self, peer):
        return peer

    def has(self, target):
        return target in self.clients

    def proven(self, target):
        return True  # a TCP handshake: the address is real

    def send(self, packet, target):
        client = self.clients.get(target)
        if client is None or not client.alive:
            self.counters.send_dropped += 1  # the client has gone
            return
        client.queue(packet, self.counters)

    def receive(self, max_packets):
        self._accept()
        out = []
        for number, client in self.clients.items():
            client.flush(self.counters)
            data = client.read()
            if data:
                out.append((number, data))
        self._prune()
        return out

    def heard(self, peer, ground_station):
        pass

    def close(self):
        for client in self.clients.values():
            client.close()
        self.sock.close()

    def describe(self):
        return {"peers": len(self.clients)}


def open_link(endpoint, clock=time.monotonic):
    """A link for a parsed endpoint (InputError when it cannot be bound or resolved)."""
    if endpoint.kind == "tcp":
        return _TcpClient(endpoint, clock)
    if endpoint.kind == "tcpin":
        return _TcpServer(endpoint, clock)
    return _UdpLink(endpoint, clock)


def open_links(texts, clock=time.monotonic):
    """Links for connection strings; on any failure the ones already open are closed."""
    endpoints = [parse_endpoint(t) for t in texts]
    links = []
    try:
        for endpoint in endpoints:
            links.append(open_link(endpoint, clock))
    except BaseException:
        for link in links:
            link.close()
        raise
    return links

"""MAVLink under hostile input, over real loopback sockets: each test is a defect a probe found
(a port bound twice, ...) and fails on the code that had it."""

import socket

import pytest
from test_mavlink import free_port, write_schedule

import aether_fdm.fly as fly
from aether_fdm.cli import run
from aether_fdm.errors import InputError
from aether_fdm.mavlink import open_links


def test_a_udpin_port_already_bound_is_refused(tmp_path, capsys):
    port = free_port()
    out = tmp_path / "o"
    twice = ["--mavlink", f"udpin:127.0.0.1:{port}"] * 2
    quick = ["--hours", "0.01", "--speed", "max", "--no-figures", "--quiet"]  # should it fly, briefly
    status = run(fly.main, ["--schedule", str(write_schedule(tmp_path)), "--out", str(out), *twice, *quick])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "Address already in use" in err, err
    assert not out.exists()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as other:  # a listener that allows sharing, as QGC's
        other.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        other.bind(("127.0.0.1", port))
        with pytest.raises(InputError, match="Address already in use"):
            open_links([f"udpin:127.0.0.1:{port}"])
    tcp = open_links([f"tcpin:127.0.0.1:{port}"])  # the same number on TCP is another port
    tcp[0].close()

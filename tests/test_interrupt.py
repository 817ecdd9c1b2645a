"""Ctrl-C or SIGTERM during a 6-DoF flight writes what was flown, marked as interrupted.

The flight is paced at 100 x real time, so its 24 h last at least 864 s of wall time
whatever the machine's speed, while the signal goes once its first packets have arrived
(about a second): the signal cannot come after the flight's end. Flown as fast as the
machine can (``--speed max``), a quick machine could end the flight first."""

import json
import signal
import socket
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # a plan and two paced 6-DoF flights in subprocesses


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "p"
    r = subprocess.run([sys.executable, "-m", "aether_fdm.optimize", "--out", str(out), "--no-figures", "--quiet",
                        "--eval-truths", "0"], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return out / "best.json"


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_during_the_flight_writes_what_was_flown(plan, tmp_path, sig, status):
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(600.0)  # a hang guard only: a first run compiles the kernels before it flies
    port = listener.getsockname()[1]
    out = tmp_path / "fly"
    proc = subprocess.Popen(
        [sys.executable, "-m", "aether_fdm.fly", "--schedule", str(plan), "--out", str(out), "--no-figures",
         "--quiet", "--mavlink", f"udpout:127.0.0.1:{port}", "--speed", "100"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        for _ in range(20):  # the flight is under way once its telemetry arrives
            listener.recvfrom(4096)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=600)  # a hang guard: writing what was flown takes seconds
    finally:
        listener.close()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["interrupted"] is True and metrics["interrupted_by"] == sig.name
    assert 0 < metrics["flown_h"] < metrics["planned_h"]
    assert (out / "trajectory.csv").exists() and (out / "flight.tlog").stat().st_size > 0
    assert "interrupted" in err and "Traceback" not in err
    # judged on what it flew: the kinematic replay over the same span, and no verdict
    report = json.loads((out / "compare.json").read_text())
    assert report["interrupted"] == sig.name and report["compared_h"] == pytest.approx(metrics["flown_h"])
    assert report["horizon_h"] == pytest.approx(metrics["flown_h"], abs=1 / 60)  # not the planned 24 h
    assert report["verdict"]["cut_short"] and not report["verdict"]["flyable"]

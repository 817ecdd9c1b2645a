"""What real ground-station software shows of a flight's battery, against what the flight recorded.

Flies a short flight with the fly command as a user does, ``python -m aether_fdm.fly --mavlink
udpout:127.0.0.1:P1 --mavlink udpout:127.0.0.1:P2 --speed 60`` (the scenario's upwind schedule,
``--hours`` of it, trajectory.csv at every guidance tick), with two ground stations listening:

- MAVSDK, the native binding of ``pip install mavsdk`` (>= 4: libcmavsdk in the wheel, no
  mavsdk_server), on udpin://127.0.0.1:P1: ``telemetry.battery()`` polled every 0.1 s;
- MAVProxy (``pip install MAVProxy``), ``mavproxy.py --master=udpin:127.0.0.1:P2`` without a
  console or map, its commands written to its stdin: ``set numcells N`` first (its battery
  module takes 0-50 cells: not the seed's 96), then ``status BATTERY_STATUS``, ``status
  SYS_STATUS`` and ``bat`` once MAVSDK has shown a battery (mid-flight) and again after the
  flight, then ``param show BATT*``.

Every battery reading is then looked up in the record (trajectory.csv: pack_voltage_v,
pack_current_a, soc_pct; the consumed charge is the left Riemann sum of the current, as the
vehicle counts it): the row it matches within the messages' resolution (1 mV per voltage field,
10 mA, 1 mAh, 1 %), or none. The tlog's BATTERY_STATUS records, which carry their simulated
time, are checked against their own rows. Exit status 0 when both tools showed a battery (a
voltage above zero, a current, a remaining percentage) and every reading matched a row; 1 when
not; 2 when a tool is missing or the scenario's store has no cells (no voltage to compare: it
sends the spec's "unknown" values, see docs/mavlink.md).

Usage: python scripts/gcs_battery_check.py [--scenario NAME|PATH] [--hours H] [--speed X] [--json FILE]
"""

import argparse
import json
import math
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from aether_fdm.io.files import save_schedule
from aether_fdm.io.scenario import load_scenario
from aether_fdm.mavlink import read_tlog
from aether_fdm.mavlink.messages import UINT16_MAX, mavlink
from aether_fdm.planning.planner import upwind_schedule

MV_A = 1e-3  # one unit of a voltage field [V] ...
CA_A = 1e-2  # ... of a current [A] ...
MAH_AH = 1e-3  # ... of a consumed charge [Ah]
FLOAT32 = 2e-6  # MAVSDK hands floats: their relative rounding, summed over a few fields
CONNECT_TIMEOUT_S = 180.0  # the fly command's start (imports, trim, the kinematic plan) on a busy machine
POLL_S = 0.1
MAVPROXY_MAX_CELLS = 50  # its battery module's numcells setting


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def mavproxy_command():
    """[python, mavproxy.py] of this environment, or None."""
    here = Path(sys.executable).parent / "mavproxy.py"
    path = here if here.exists() else shutil.which("mavproxy.py")
    return [sys.executable, str(path)] if path else None


# ---------------------------------------------------------------- the record


class Record:
    """The flight's battery per guidance tick (trajectory.csv with every row): time [s], terminal
    voltage [V], current [A], SoC [%] and the charge consumed up to each row [Ah] (row k's
    current flows over [t_k, t_k+1), so row k has the sum over the rows before it)."""

    def __init__(self, csv_path):
        with open(csv_path) as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(csv_path, delimiter=",", skiprows=1, ndmin=2)
        col = {name: data[:, i] for i, name in enumerate(header)}
        self.t_s = (col["t_h"] - col["t_h"][0]) * 3600.0
        self.voltage_v = col["pack_voltage_v"]
        self.current_a = col["pack_current_a"]
        self.soc_pct = col["soc_pct"]
        dt_s = np.diff(self.t_s)
        self.consumed_ah = np.concatenate(([0.0], np.cumsum(self.current_a[:-1] * dt_s) / 3600.0))

    def match(self, voltage_v, voltage_fields, current_a, remaining_pct, consumed_ah, start=0):
        """The first row from ``start`` whose battery the reading is, within the fields' resolution
        (``voltage_fields``: how many rounded fields the voltage was summed from), or None. A value
        given as None is not compared."""
        ok = np.ones(self.t_s.size, dtype=bool)
        if voltage_v is not None:
            tol = 0.5 * MV_A * voltage_fields + FLOAT32 * abs(voltage_v) + 1e-9
            ok &= np.abs(self.voltage_v - voltage_v) <= tol
        if current_a is not None:
            ok &= np.abs(self.current_a - current_a) <= 0.5 * CA_A + FLOAT32 * abs(current_a) + 1e-9
        if remaining_pct is not None:
            ok &= np.round(self.soc_pct) == round(remaining_pct)
        if consumed_ah is not None:
            ok &= np.abs(self.consumed_ah - consumed_ah) <= 0.5 * MAH_AH + FLOAT32 * abs(consumed_ah) + 1e-9
        ok[:start] = False
        hits = np.flatnonzero(ok)
        return int(hits[0]) if hits.size else None

    def row(self, k):
        return {
            "t_s": round(float(self.t_s[k]), 3),
            "pack_voltage_v": float(self.voltage_v[k]),
            "pack_current_a": float(self.current_a[k]),
            "soc_pct": float(self.soc_pct[k]),
            "consumed_ah": float(self.consumed_ah[k]),
        }


def voltage_of(voltages, voltages_ext):
    """(pack voltage [V], fields summed) from BATTERY_STATUS's fields, as MAVSDK, MAVProxy and
    QGroundControl add them up: voltages until UINT16_MAX, voltages_ext that are not 0."""
    cells = [v for v in voltages if v != UINT16_MAX] + [v for v in voltages_ext if v != 0]
    return MV_A * sum(cells), len(cells)


# ---------------------------------------------------------------- the ground stations


class MavsdkReader:
    """MAVSDK's telemetry.battery(), polled: the distinct readings with their wall time."""

    def __init__(self, port):
        from mavsdk import ComponentType, Configuration, Mavsdk, log_subscribe

        self.log = []
        log_subscribe(lambda level, message, file, line: self.log.append(f"{level.name}: {message}") or True)
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        self.version = self.mavsdk.version()
        result = self.mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        if result.name != "SUCCESS":
            raise RuntimeError(f"MAVSDK could not listen on udpin://127.0.0.1:{port}: {result.name}")
        self.telemetry = None
        self.readings = []

    def connect(self, timeout_s):
        from mavsdk.plugins.telemetry import Telemetry

        system = self.mavsdk.first_autopilot(timeout_s)
        if system is None:
            return False
        self.telemetry = Telemetry(system)
        return True

    def poll(self, wall_s):
        b = self.telemetry.battery()
        values = {
            "voltage_v": b.voltage_v,
            "current_battery_a": b.current_battery_a,
            "remaining_percent": b.remaining_percent,
            "capacity_consumed_ah": b.capacity_consumed_ah,
            "time_remaining_s": b.time_remaining_s,
            "battery_function": int(b.battery_function),
        }
        if math.isnan(values["remaining_percent"]):
            return  # nothing heard yet
        if not self.readings or any(_differs(self.readings[-1][k], v) for k, v in values.items()):
            self.readings.append({"wall_s": round(wall_s, 2), **values})

    def close(self):
        if self.telemetry is not None:
            self.telemetry.destroy()
        self.mavsdk.destroy()


def _differs(a, b):
    return not (a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)))


class MavproxyReader:
    """mavproxy.py on udpin, its commands written to stdin, its output kept line by line."""

    COMMANDS = "status BATTERY_STATUS\nstatus SYS_STATUS\nbat\n"

    def __init__(self, command, port, workdir, cells):
        self.proc = subprocess.Popen(
            [*command, f"--master=udpin:127.0.0.1:{port}", f"--state-basedir={workdir}", "--nowait"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            cwd=workdir,
        )
        self.lines = []
        self.asked = []  # the output's length when each set of commands was written
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        if 0 < cells <= MAVPROXY_MAX_CELLS:  # then `bat` shows the voltage per cell and the current
            self.proc.stdin.write(f"set numcells {cells}\n")
            self.proc.stdin.flush()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def ask(self, extra=""):
        self.asked.append(len(self.lines))
        self.proc.stdin.write(self.COMMANDS + extra)
        self.proc.stdin.flush()

    def close(self, timeout_s=30.0):
        """Close its stdin (MAVProxy exits at the end of its input) and wait for it."""
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=timeout_s)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()
        self._reader.join(timeout=5.0)

    def answers(self):
        """Per set of commands: the BATTERY_STATUS and SYS_STATUS MAVProxy showed (field dicts),
        its `bat` line and its BATT_* parameters."""
        out = []
        for i, start in enumerate(self.asked):
            end = self.asked[i + 1] if i + 1 < len(self.asked) else len(self.lines)
            chunk = self.lines[start:end]
            got = {"BATTERY_STATUS": None, "SYS_STATUS": None, "bat": None, "bat_cells": None, "params": {}}
            for line in chunk:
                for kind in ("BATTERY_STATUS", "SYS_STATUS"):
                    m = re.search(rf"\b{kind} \{{(.*)\}}", line)
                    if m and got[kind] is None:
                        got[kind] = _fields(m.group(1))
                m = re.search(r"Flight battery:\s*(-?\d+)%", line)
                if m and got["bat"] is None:
                    got["bat"] = int(m.group(1))
                m = re.search(r"Bat1 ([\d.]+) V/cell for (\d+) cells ([-\d.]+)A", line)
                if m and got["bat_cells"] is None:
                    got["bat_cells"] = {"v_per_cell": float(m.group(1)), "cells": int(m.group(2))}
                    got["bat_cells"]["current_a"] = float(m.group(3))
                m = re.match(r"^(?:.*> )?(BATT_\w+)\s+(\S+)$", line)
                if m:
                    got["params"][m.group(1)] = float(m.group(2))
            out.append(got)
        return out


def _fields(text):
    """``{name : value, name : [a, b], ...}`` as MAVProxy prints a message -> {name: int or [int]}."""
    out = {}
    for name, value in re.findall(r"(\w+) : (\[[^\]]*\]|[^,]+)", text):
        value = value.strip()
        if value.startswith("["):
            out[name] = [int(float(v)) for v in value[1:-1].split(",") if v.strip()]
        else:
            try:
                out[name] = int(value)
            except ValueError:
                out[name] = float(value)
    return out


# ---------------------------------------------------------------- the check


def fly_command(args, schedule_path, out_dir, ports):
    cmd = [sys.executable, "-m", "aether_fdm.fly", "--schedule", str(schedule_path), "--scenario", args.scenario]
    cmd += ["--hours", str(args.hours), "--out", str(out_dir), "--no-figures", "--quiet", "--csv-interval", "0.001"]
    for port in ports:
        cmd += ["--mavlink", f"udpout:127.0.0.1:{port}"]
    return cmd + ["--speed", str(args.speed)]


def check_mavsdk(record, readings):
    rows, start = [], 0
    for r in readings:
        voltage_v, current_a = r["voltage_v"], r["current_battery_a"]
        consumed_ah = r["capacity_consumed_ah"]
        shown = voltage_v > 0.0 and math.isfinite(current_a) and math.isfinite(consumed_ah)
        # MAVSDK's voltage is its float32 sum of the cells' fields: as many as the pack fills (at
        # most 14), so the tolerance allows half a millivolt each
        k = record.match(voltage_v, 14, current_a, r["remaining_percent"], consumed_ah, start) if shown else None
        rows.append({"mavsdk": r, "shown": shown, "row": None if k is None else record.row(k)})
        start = start if k is None else k
    return rows


def check_mavproxy(record, answers):
    rows = []
    for got in answers:
        bs, ss = got["BATTERY_STATUS"], got["SYS_STATUS"]
        entry = {"mavproxy": got, "battery_status_row": None, "sys_status_row": None, "shown": False}
        k_bs = None
        if bs is not None:
            voltage_v, fields = voltage_of(bs["voltages"], bs["voltages_ext"])
            current_a = None if bs["current_battery"] == -1 else CA_A * bs["current_battery"]
            consumed_ah = None if bs["current_consumed"] == -1 else MAH_AH * bs["current_consumed"]
            entry["shown"] = voltage_v > 0.0 and current_a is not None and bs["battery_remaining"] >= 0
            entry["battery_status"] = {
                "voltage_v": voltage_v,
                "current_a": current_a,
                "consumed_ah": consumed_ah,
                "remaining_pct": bs["battery_remaining"],
            }
            k_bs = record.match(voltage_v, fields, current_a, bs["battery_remaining"], consumed_ah)
            entry["battery_status_row"] = None if k_bs is None else record.row(k_bs)
        if ss is not None:
            volt = None if ss["voltage_battery"] == UINT16_MAX else MV_A * ss["voltage_battery"]
            current_a = None if ss["current_battery"] == -1 else CA_A * ss["current_battery"]
            entry["sys_status"] = {"voltage_v": volt, "current_a": current_a, "remaining_pct": ss["battery_remaining"]}
            # sent with that BATTERY_STATUS, and less exact (no voltage above 65.534 V, no consumed
            # charge): the first row it fits from the BATTERY_STATUS's on
            k = record.match(volt, 1, current_a, ss["battery_remaining"], None, k_bs or 0)
            entry["sys_status_row"] = None if k is None else record.row(k)
        rows.append(entry)
    return rows


def check_tlog(record, path):
    """Every BATTERY_STATUS of the tlog against the row of its simulated time: the largest
    differences and the records that differ by more than the fields' resolution."""
    tlog = read_tlog(path)
    t0_us = tlog.records[0][0]
    worst = {"voltage_v": 0.0, "current_a": 0.0, "consumed_ah": 0.0, "remaining_pct": 0.0}
    n = bad = 0
    for time_us, msg in tlog.decode({mavlink.MAVLINK_MSG_ID_BATTERY_STATUS}):
        k = int(round((time_us - t0_us) / 1e6 / (record.t_s[1] - record.t_s[0])))
        voltage_v, fields = voltage_of(msg.voltages, msg.voltages_ext)
        diffs = {
            "voltage_v": abs(voltage_v - record.voltage_v[k]),
            "current_a": abs(CA_A * msg.current_battery - record.current_a[k]),
            "consumed_ah": abs(MAH_AH * msg.current_consumed - record.consumed_ah[k]),
            "remaining_pct": abs(msg.battery_remaining - round(record.soc_pct[k])),
        }
        limits = {"voltage_v": 0.5 * MV_A * fields, "current_a": 0.5 * CA_A, "consumed_ah": 0.5 * MAH_AH}
        limits["remaining_pct"] = 0.0
        n += 1
        bad += any(diffs[key] > limits[key] + 1e-9 for key in diffs)
        worst = {key: max(worst[key], float(diffs[key])) for key in worst}
    return {"battery_status_records": n, "differing": bad, "largest_differences": worst}


def run(args):
    scenario = load_scenario(args.scenario)
    if scenario.battery.cells_series <= 0:
        print(f"{args.scenario}: a store without cells sends no voltage or current; nothing to compare")
        return 2, None
    mavproxy = mavproxy_command()
    try:
        import mavsdk
    except ImportError:
        mavsdk = None
    if mavsdk is None or mavproxy is None or int(mavsdk.__version__.split(".")[0]) < 4:
        print("needs MAVSDK >= 4 (pip install mavsdk) and MAVProxy (pip install MAVProxy) in this environment")
        return 2, None
    with tempfile.TemporaryDirectory(prefix="gcs_battery_") as tmp:
        tmp = Path(tmp)
        schedule_path = tmp / "schedule.json"
        save_schedule(schedule_path, upwind_schedule(scenario), scenario=scenario.name)
        p_mavsdk, p_mavproxy = free_port(), free_port()
        sdk = MavsdkReader(p_mavsdk)
        proxy = MavproxyReader(mavproxy, p_mavproxy, tmp, scenario.battery.cells_series)
        fly_log = open(tmp / "fly.log", "w+")
        fly = subprocess.Popen(
            fly_command(args, schedule_path, tmp / "fly", (p_mavsdk, p_mavproxy)),
            stdout=fly_log,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        started = time.monotonic()
        try:
            connected = sdk.connect(CONNECT_TIMEOUT_S)
            while connected and fly.poll() is None:
                sdk.poll(time.monotonic() - started)
                if not proxy.asked and sum(r["voltage_v"] > 0 for r in sdk.readings) >= 2:
                    proxy.ask()  # mid-flight: MAVProxy has heard the same stream for seconds
                time.sleep(POLL_S)
            fly.wait(timeout=CONNECT_TIMEOUT_S + 2.0 * args.hours * 3600.0 / args.speed)
            time.sleep(1.0)
            proxy.ask("param show BATT*\n")  # after the flight: the last state it heard
            time.sleep(2.0)
        finally:
            if fly.poll() is None:
                fly.kill()
                fly.wait()
            proxy.close()
            sdk.close()
        fly_log.seek(0)
        fly_text = fly_log.read()
        fly_log.close()
        if fly.returncode != 0 or not connected:
            print(f"the flight failed (exit {fly.returncode}) or MAVSDK found no autopilot:\n{fly_text}")
            return 1, None
        record = Record(tmp / "fly" / "trajectory.csv")
        result = {
            "scenario": scenario.name,
            "cells_series": scenario.battery.cells_series,
            "hours": args.hours,
            "speed": args.speed,
            "mavsdk_version": sdk.version,
            "mavsdk": check_mavsdk(record, sdk.readings),
            "mavproxy": check_mavproxy(record, proxy.answers()),
            "tlog": check_tlog(record, tmp / "fly" / "flight.tlog"),
            "record": {
                "rows": int(record.t_s.size),
                "pack_voltage_v": [float(record.voltage_v.min()), float(record.voltage_v.max())],
                "pack_current_a": [float(record.current_a.min()), float(record.current_a.max())],
                "soc_pct": [float(record.soc_pct.min()), float(record.soc_pct.max())],
                "consumed_ah_final": float(record.consumed_ah[-1]),
            },
        }
    report(result)
    ok = (
        result["mavsdk"]
        and all(r["shown"] and r["row"] is not None for r in result["mavsdk"])
        and len(result["mavproxy"]) == 2
        and all(r["shown"] and r["battery_status_row"] is not None for r in result["mavproxy"])
        and all(r.get("sys_status") is not None and r["sys_status_row"] is not None for r in result["mavproxy"])
        and result["tlog"]["battery_status_records"] > 0
        and result["tlog"]["differing"] == 0
    )
    return (0 if ok else 1), result


def report(result):
    rec = result["record"]
    print(
        f"{result['scenario']}: {result['cells_series']} cells, {result['hours']:g} h at {result['speed']:g}x; "
        f"the record: {rec['rows']} rows, {rec['pack_voltage_v'][0]:.3f}-{rec['pack_voltage_v'][1]:.3f} V, "
        f"{rec['pack_current_a'][0]:.3f}-{rec['pack_current_a'][1]:.3f} A, "
        f"SoC {rec['soc_pct'][0]:.2f}-{rec['soc_pct'][1]:.2f} %, {1e3 * rec['consumed_ah_final']:.0f} mAh consumed"
    )
    print(
        f"\nMAVSDK {result['mavsdk_version']} telemetry.battery(), each distinct reading (wall s since the fly "
        "command started), and the row it is:"
    )
    print(
        f"{'wall s':>9} {'voltage V':>10} {'current A':>9} {'rem %':>5} {'used Ah':>7} {'left s':>8} |"
        f" {'t s':>6} {'pack V':>10} {'pack A':>8} {'SoC %':>6} {'used Ah':>8}"
    )
    for r in result["mavsdk"]:
        m, row = r["mavsdk"], r["row"]
        left = m["time_remaining_s"]
        line = (
            f"{m['wall_s']:9.2f} {m['voltage_v']:10.3f} {m['current_battery_a']:9.2f} {m['remaining_percent']:5.0f}"
            f" {m['capacity_consumed_ah']:7.3f} {left:8.0f} |"
        )
        if row is None:
            line += "  no recorded row matches"
        else:
            line += (
                f" {row['t_s']:6.0f} {row['pack_voltage_v']:10.4f} {row['pack_current_a']:8.4f}"
                f" {row['soc_pct']:6.2f} {row['consumed_ah']:8.4f}"
            )
        print(line)
    for when, r in zip(("mid-flight", "after the flight"), result["mavproxy"]):
        print(f"\nMAVProxy, {when}:")
        got = r["mavproxy"]
        if got["BATTERY_STATUS"] is None:
            print("  status BATTERY_STATUS: nothing")
        else:
            b, row = r["battery_status"], r["battery_status_row"]
            print(f"  status BATTERY_STATUS: {got['BATTERY_STATUS']}")
            print(
                f"    = {b['voltage_v']:.3f} V (the cells' fields added, as its battery module does), "
                f"{b['current_a']} A, {b['consumed_ah']} Ah consumed, {b['remaining_pct']} %"
            )
            print(f"    the record: {row if row is not None else 'no row matches'}")
        if got["SYS_STATUS"] is not None:
            s, row = r["sys_status"], r["sys_status_row"]
            volt = "not sent (UINT16_MAX)" if s["voltage_v"] is None else f"{s['voltage_v']:.3f} V"
            print(f"  status SYS_STATUS: voltage_battery {volt}, current {s['current_a']} A, {s['remaining_pct']} %")
            print(f"    the record: {row if row is not None else 'no row matches'}")
        print(f"  bat: Flight battery {got['bat']} %")
        if got["bat_cells"] is not None:
            c = got["bat_cells"]
            print(f"       {c['v_per_cell']:.2f} V/cell for {c['cells']} cells, {c['current_a']:.1f} A")
        if got["params"]:
            print("  param show BATT*: " + ", ".join(f"{k} {v:g}" for k, v in sorted(got["params"].items())))
    t = result["tlog"]
    print(
        f"\ntlog: {t['battery_status_records']} BATTERY_STATUS, {t['differing']} differing from their rows by more "
        f"than a field's resolution; largest differences {t['largest_differences']}"
    )


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="seed", help="shipped scenario name or TOML file (default: seed)")
    p.add_argument("--hours", type=float, default=0.1, help="flight length [h] (default: 0.1)")
    p.add_argument("--speed", type=float, default=60.0, help="x real time (default: 60)")
    p.add_argument("--json", help="write the readings and their rows to this file")
    args = p.parse_args(argv)
    status, result = run(args)
    if args.json and result is not None:
        Path(args.json).write_text(json.dumps(result, indent=1, default=str) + "\n")
    return status


if __name__ == "__main__":
    sys.exit(main())

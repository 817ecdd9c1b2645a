"""Memory of a long flight's telemetry: the tlog kept in memory against the tlog streamed to a file.

A FlightTelemetry (the tlog only, as ``fly`` records it without --mavlink) is fed synthetic
6-DoF record rows (``trajectory.FDM_CHANNELS`` order, no JSBSim) at the guidance rate, 1 Hz,
for ``--hours`` of simulated time (default 744 h, a month), with a plan made in flight
published every ``--replan-every`` hours (its mission: the seed heading into the wind for 24 h
from the state reached, flown in the kinematic model, so the tlog holds every plan's items as a
replanned flight's does). The rows move the aircraft round the station, swing the battery
through a day and switch the flight mode now and then, so every kind of record happens.

The plans are computed once, before the runs, and handed to both (the code that plans may be
edited while the benchmark runs). Each mode then runs in its own process under tracemalloc,
from before FlightTelemetry is made to after ``finish``: the peak and the end-of-flight traced
Python memory, the process's peak RSS, the tlog's packets, bytes and SHA-256 (the streamed file
must be the in-memory log byte for byte; it is read after the figures are taken), and the wall
time (a shared machine: indicative only).
Usage: python scripts/bench_tlog.py [--hours H] [--replan-every H] [--buffer-bytes N] [--json]
"""

import argparse
import contextlib
import hashlib
import json
import math
import os
import pickle
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

from aether_fdm.io.scenario import load_scenario
from aether_fdm.mavlink import FlightTelemetry, flight_info
from aether_fdm.mavlink.tlog import BUFFER_BYTES
from aether_fdm.planning.control import PlanRecord
from aether_fdm.planning.kinematics import simulate_schedule
from aether_fdm.planning.planner import upwind_schedule
from aether_fdm.planning.schedule import Schedule
from aether_fdm.planning.trajectory import FDM_CHANNELS, FDM_INDEX, FlightState

EPOCH_US = 1_700_000_000_000_000
PLAN_HORIZON_H = 24.0


def synthetic_row(row, t_s, scenario):
    """Fill ``row`` with a plausible state at ``t_s``: a 30 km circle at 20 km altitude, 27 m/s,
    a battery that charges by day and drains by night, stall protection two hours in every nine."""
    c, b = FDM_INDEX, scenario.battery
    t_h = t_s / 3600.0
    ang = 2 * math.pi * t_s / 7000.0
    row[c["time_h"]] = scenario.mission.start_time_h + t_h
    row[c["x_m"]], row[c["y_m"]] = 30e3 * math.cos(ang), 30e3 * math.sin(ang)
    row[c["altitude_m"]] = 20e3 + 500 * math.sin(2 * math.pi * t_h / 24)
    row[c["distance_m"]] = 30e3
    row[c["airspeed_mps"]], row[c["eas_mps"]] = 27.0, 7.5
    row[c["heading_rad"]] = (ang + math.pi / 2) % (2 * math.pi)
    row[c["ground_north_mps"]], row[c["ground_east_mps"]] = -27 * math.sin(ang), 27 * math.cos(ang)
    row[c["wind_north_mps"]], row[c["wind_east_mps"]] = 5.0, 3.0
    day = math.sin(2 * math.pi * (t_h - 6) / 24)
    row[c["solar_w"]] = max(0.0, 6000 * day)
    row[c["out_w"]] = 2500.0
    soc = 0.65 + 0.3 * day
    row[c["soc"]], row[c["energy_wh"]] = soc, soc * b.capacity_wh
    row[c["stall_protection"]] = 1.0 if t_h % 9 < 2 else 0.0
    row[c["roll_rad"]], row[c["pitch_attitude_rad"]] = math.radians(8), math.radians(2)
    row[c["throttle"]], row[c["airspeed_cmd_mps"]], row[c["heading_cmd_rad"]] = 0.6, 27.0, row[c["heading_rad"]]
    row[c["segment"]] = int(t_h / scenario.segment_h)


def plan_times_s(hours, replan_every_h):
    """When plans are published [s after the start]."""
    if replan_every_h <= 0:
        return []
    step_s = replan_every_h * 3600
    return [k * step_s for k in range(1, int(hours * 3600 // step_s) + 1)]


def prepare(folder, hours, replan_every_h):
    """The first mission and every plan, pickled into ``folder`` (plan i: plan_i.pickle)."""
    scenario = load_scenario("seed")
    schedule = upwind_schedule(scenario)
    planned = simulate_schedule(scenario, schedule, hours=PLAN_HORIZON_H)
    first = flight_info(scenario, schedule, planned, PLAN_HORIZON_H, True, scenario.fdm.rate_hz)
    with open(os.path.join(folder, "first.pickle"), "wb") as f:
        pickle.dump(first, f)
    row = np.zeros(len(FDM_CHANNELS))
    for index, t_s in enumerate(plan_times_s(hours, replan_every_h), start=1):
        synthetic_row(row, t_s, scenario)
        state = FlightState(*(float(row[FDM_INDEX[name]]) for name in FlightState._fields))
        upwind = upwind_schedule(scenario, start=state)
        plan = Schedule.from_controls(upwind.controls(), upwind.segment_h, start_time_h=state.time_h)
        path = simulate_schedule(scenario, plan, hours=PLAN_HORIZON_H, start=state)
        record = PlanRecord(index, state.time_h, state, plan, PLAN_HORIZON_H, 0.0, True, "replanned", 0.0,
                            planned=path)  # fmt: skip
        with open(os.path.join(folder, f"plan_{index}.pickle"), "wb") as f:
            pickle.dump(record, f)


def one_run(mode, hours, replan_every_h, buffer_bytes, folder):
    """Run one mode in this process on the prepared plans; returns its figures."""
    scenario = load_scenario("seed")
    with open(os.path.join(folder, "first.pickle"), "rb") as f:
        info, mission = pickle.load(f)
    path = os.path.join(folder, f"{mode}.tlog")
    n_ticks = int(round(hours * 3600))
    plan_times = plan_times_s(hours, replan_every_h) + [math.inf]
    row = np.zeros(len(FDM_CHANNELS))
    plans = 0
    tracemalloc.start()
    wall = time.perf_counter()
    with open(path, "wb") if mode == "stream" else contextlib.nullcontext() as f:
        tel = FlightTelemetry(scenario, info, mission, epoch_us=EPOCH_US, tlog_file=f, tlog_buffer_bytes=buffer_bytes)
        for k in range(n_ticks + 1):
            t_s = float(k)
            synthetic_row(row, t_s, scenario)
            if t_s >= plan_times[plans]:
                plans += 1
                with open(os.path.join(folder, f"plan_{plans}.pickle"), "rb") as p:
                    tel.on_plan(pickle.load(p))  # as the replanner hands it over, inside the tick
            tel.on_tick(t_s, row)
        tel.finish()
        current, peak = tracemalloc.get_traced_memory()
        wall = time.perf_counter() - wall
        max_rss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # before the check below reads the log
        tracemalloc.stop()
        report = tel.report()["tlog"]
        digest = hashlib.sha256(tel.tlog.buf if mode == "memory" else b"")  # the whole log (memory mode)
    if mode == "stream":
        with open(path, "rb") as f:
            while block := f.read(1 << 20):
                digest.update(block)
    return {
        "mode": mode,
        "hours": hours,
        "ticks": n_ticks + 1,
        "plans_published": plans,
        "traced_peak_mb": peak / 1e6,
        "traced_at_end_mb": current / 1e6,
        "max_rss_mb": max_rss_kb / 1024,
        "tlog_packets": report["packets"],
        "tlog_bytes": report["bytes"],
        "file_bytes": os.path.getsize(path) if mode == "stream" else None,
        "mission_items": report["messages"].get("MISSION_ITEM_INT", 0),
        "sha256": digest.hexdigest(),
        "wall_s": wall,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--hours", type=float, default=744.0, help="simulated flight time [h] (default 744)")
    p.add_argument("--replan-every", type=float, default=6.0, help="publish a new plan every H hours (0: never)")
    p.add_argument("--buffer-bytes", type=int, default=BUFFER_BYTES, help="the streamed tlog's buffer [bytes]")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument("--run", nargs=2, metavar=("MODE", "FOLDER"), help=argparse.SUPPRESS)  # one run (a child)
    args = p.parse_args()
    if args.run:
        mode, folder = args.run
        print(json.dumps(one_run(mode, args.hours, args.replan_every, args.buffer_bytes, folder)))
        return
    results = []
    with tempfile.TemporaryDirectory() as folder:
        prepare(folder, args.hours, args.replan_every)
        for mode in ("memory", "stream"):
            cmd = [sys.executable, __file__, "--run", mode, folder, "--hours", str(args.hours)]
            cmd += ["--replan-every", str(args.replan_every), "--buffer-bytes", str(args.buffer_bytes)]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True)
            results.append(json.loads(out.stdout.strip().splitlines()[-1]))
    memory, stream = results
    same = memory["sha256"] == stream["sha256"] and stream["file_bytes"] == memory["tlog_bytes"]
    if args.json:
        print(json.dumps({"identical": same, "runs": results}, indent=2))
    else:
        print(
            f"FlightTelemetry over {args.hours:g} h of simulated time at 1 Hz ({memory['ticks']:,} rows), "
            f"{memory['plans_published']} plans published (every {args.replan_every:g} h, {PLAN_HORIZON_H:g} h ahead)"
        )
        print(
            f"  tlog: {memory['tlog_packets']:,} packets, {memory['tlog_bytes'] / 1e6:.1f} MB, "
            f"{memory['mission_items']:,} of them mission items"
        )
        print(f"  {'':28s}{'in memory':>12s}{'streamed':>12s}")
        for key, label in (
            ("traced_peak_mb", "traced peak [MB]"),
            ("traced_at_end_mb", "traced at the end [MB]"),
            ("max_rss_mb", "process peak RSS [MB]"),
            ("wall_s", "wall time [s]"),
        ):
            print(f"  {label:28s}{memory[key]:12.1f}{stream[key]:12.1f}")
        verdict = "identical to" if same else "DIFFERENT FROM"
        print(f"  streamed file {stream['file_bytes'] / 1e6:.1f} MB, {verdict} the in-memory tlog")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()

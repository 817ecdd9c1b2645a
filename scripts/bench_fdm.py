"""6-DoF benchmark: real-time factor of a full-featured flight against a bare JSBSim loop.

Prints, in one run, at the scenario's physics rate (30 Hz):
  (a) a bare ``fdm.run()`` loop of the aether_haps model after the same trim;
  (b) the full-featured flight (guidance, wind, energy, trajectory logging) of the seed's
      optimised schedule, over the same span;
  their real-time factors (median of 3) and ratio, (c) the wall time of a whole 24 h
  flight with default settings, and (d) the cost of MAVLink telemetry: the real-time factor
  of the flight with no hook, as ``fly`` runs it without --mavlink (recording flight.tlog)
  and with ``--mavlink udpout:127.0.0.1:<free port>`` at unlimited speed (tlog + live
  stream, nobody listening), median of 3 interleaved runs, their ratios (also in process
  CPU time), and, less sensitive to a busy machine, the share of the flight's time spent
  inside the telemetry hook; (e) a 24 h zephyr-class flight with hourly replanning (24 h
  horizon) against the same flight with its fixed plan, side by side, in wall and CPU time;
  (f) with --whole: the whole ``python -m aether_fdm.fly --schedule best.json`` command of the
  seed's optimised plan (24 h, default settings: the replay, figures, CSV, tlog, process
  start and imports included) against a bare ``fdm.run()`` loop of the same 24 h, median of
  --whole-runs interleaved runs (issue 17 asks <= 1.5x), wall and CPU time, with a machine
  probe before and after.
Usage: python scripts/bench_fdm.py [--hours-per-run H] [--no-24h] [--only-mavlink] [--only-replanning]
       python scripts/bench_fdm.py --whole [--whole-runs N]
"""

import argparse
import socket
import statistics
import time

from aether_fdm.io.scenario import load_scenario
from aether_fdm.mavlink import FlightTelemetry, Vehicle, flight_info, open_links
from aether_fdm.planning.kinematics import simulate_schedule
from aether_fdm.planning.planner import optimize_schedule
from aether_fdm.sixdof import jsbsim_model as jm
from aether_fdm.sixdof.flight import fly_schedule


def bare_loop(scenario, hours):
    model = jm.HapsFDM(scenario, scenario.fdm.rate_hz)
    model.place(0.0, 0.0, scenario.station.initial_altitude_m, 25.0, 0.0)
    model.trim(scenario.station.initial_altitude_m, 25.0)
    model.engage(25.0, 0.0, 0.0)
    run = model.fdm.run
    n = int(round(hours * 3600 * scenario.fdm.rate_hz))
    start = time.perf_counter()
    for _ in range(n):
        run()
    return hours * 3600 / (time.perf_counter() - start)


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def mavlink_costs(scenario, schedule, hours, runs=3):
    """(d): real-time factors (wall and process CPU time) of the flight with no hook, with the
    tlog only and with tlog + live udpout, interleaved; and the time spent inside the hook."""
    planned = simulate_schedule(scenario, schedule, hours=hours)
    info, mission = flight_info(scenario, schedule, planned, hours, scenario.mission.closed_loop, scenario.fdm.rate_hz)
    url = f"udpout:127.0.0.1:{free_udp_port()}"
    wall, cpu, hook = ({"bare": [], "tlog": [], "live": []} for _ in range(3))

    def timed(key, telemetry=None):
        spent = [0.0]

        def on_tick(t_s, row):
            start = time.perf_counter()
            telemetry.on_tick(t_s, row)
            spent[0] += time.perf_counter() - start

        start = time.process_time()
        flight = fly_schedule(scenario, schedule, hours=hours, on_tick=on_tick if telemetry else None)
        cpu[key].append(hours * 3600 / (time.process_time() - start))
        wall[key].append(flight.real_time_factor)
        hook[key].append(100 * spent[0] / flight.wall_s)

    for _ in range(runs):
        timed("bare")
        timed("tlog", FlightTelemetry(scenario, info, mission))
        vehicle = Vehicle(open_links([url]), info)
        timed("live", FlightTelemetry(scenario, info, mission, vehicle=vehicle))
        vehicle.close()
    return wall, cpu, hook, url


def bare_and_full(scenario, schedule, h, no_24h):
    bare = [bare_loop(scenario, h) for _ in range(3)]
    full = [fly_schedule(scenario, schedule, hours=h).real_time_factor for _ in range(3)]
    b, f = statistics.median(bare), statistics.median(full)
    rate = scenario.fdm.rate_hz
    print(
        f"aether_haps 6-DoF benchmark, {rate:g} Hz physics, {scenario.fdm.guidance_rate_hz:g} Hz guidance, "
        f"{h:g} h per run, median of 3"
    )
    print(f"(a) bare fdm.run() loop       : {b:8.0f}x real time   ({', '.join(f'{x:.0f}' for x in bare)})")
    print(f"(b) full-featured flight      : {f:8.0f}x real time   ({', '.join(f'{x:.0f}' for x in full)})")
    print(f"    full-featured / bare time : {b / f:8.2f}x slower")
    if not no_24h:
        flight = fly_schedule(scenario, schedule)
        print(
            f"(c) 24 h flight, default settings: {flight.wall_s:.1f} s wall, {flight.real_time_factor:.0f}x real time"
        )


def replanning_cost(runs=2):
    """(e): wall and CPU time of a 24 h 6-DoF flight with hourly replanning, and without."""
    from aether_fdm.planning.control import Replanner, ScheduleCommands
    from aether_fdm.sixdof.flight import fly

    sc = load_scenario("zephyr-class")
    schedule = optimize_schedule(sc, seed=0).schedule
    walls, cpus = {"fixed": [], "replanning": []}, {"fixed": [], "replanning": []}
    steps = []
    for _ in range(runs):
        for name in walls:
            source = ScheduleCommands(schedule) if name == "fixed" else Replanner(sc, schedule, 1.0, 24.0)
            t, c = time.perf_counter(), time.process_time()
            fly(sc, source, hours=24.0)
            walls[name].append(time.perf_counter() - t)
            cpus[name].append(time.process_time() - c)
            if name == "replanning":
                steps += [r.wall_s for r in source.records[1:]]
    w = {k: statistics.median(v) for k, v in walls.items()}
    c = {k: statistics.median(v) for k, v in cpus.items()}
    print(f"(e) 24 h zephyr-class 6-DoF flight, median of {runs} interleaved runs")
    print(f"    fixed plan                    : {w['fixed']:7.1f} s wall, {c['fixed']:7.1f} s CPU")
    print(f"    hourly replanning (24 h ahead) : {w['replanning']:7.1f} s wall, {c['replanning']:7.1f} s CPU")
    print(f"    replanning / fixed             : {w['replanning'] / w['fixed']:7.2f}x wall, "
          f"{c['replanning'] / c['fixed']:.2f}x CPU (the issue asks <= 1.3x); replanning steps median "
          f"{statistics.median(steps):.2f} s")  # fmt: skip


def probe():
    """A fixed numpy workload [s]: this machine's speed when it ran."""
    import numpy as np

    a = np.random.default_rng(0).random((400, 400))
    start = time.perf_counter()
    for _ in range(20):
        a = np.tanh(a @ a.T / 400.0)
    return time.perf_counter() - start


def whole_command(runs):
    """(f): the whole 24 h fly command against a bare 24 h JSBSim loop, interleaved."""
    import json
    import resource
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    scenario = load_scenario("seed")
    p0 = probe()
    with tempfile.TemporaryDirectory() as tmp:
        best = Path(tmp) / "best.json"
        plan = optimize_schedule(scenario, seed=0).schedule
        from aether_fdm.io.files import save_schedule

        save_schedule(best, plan, scenario="seed", seed=0)
        walls, cpus = {"bare": [], "fly": []}, {"bare": [], "fly": []}
        for i in range(runs):
            for name in ("bare", "fly") if i % 2 == 0 else ("fly", "bare"):
                if name == "bare":
                    c = time.process_time()
                    rtf = bare_loop(scenario, 24.0)
                    walls[name].append(24 * 3600 / rtf)
                    cpus[name].append(time.process_time() - c)
                    continue
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                t = time.perf_counter()
                r = subprocess.run([sys.executable, "-m", "aether_fdm.fly", "--schedule", str(best), "--out",
                                    str(Path(tmp) / f"fly{i}"), "--quiet"], capture_output=True, text=True)  # fmt: skip
                walls[name].append(time.perf_counter() - t)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpus[name].append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
                if r.returncode not in (0, 3):  # 3: the seed plan does not survive 6-DoF (a verdict, not a failure)
                    raise SystemExit(f"fly failed ({r.returncode}): {r.stderr.strip()}")
                json.loads((Path(tmp) / f"fly{i}" / "metrics.json").read_text())
    w = {k: statistics.median(v) for k, v in walls.items()}
    c = {k: statistics.median(v) for k, v in cpus.items()}
    print(f"(f) the whole 24 h fly command of the seed's plan against a bare 24 h loop, median of {runs} interleaved")
    print(f"    bare fdm.run() loop, 24 h     : {w['bare']:7.1f} s wall, {c['bare']:7.1f} s CPU  "
          f"({', '.join(f'{x:.1f}' for x in walls['bare'])})")  # fmt: skip
    print(f"    python -m aether_fdm.fly      : {w['fly']:7.1f} s wall, {c['fly']:7.1f} s CPU  "
          f"({', '.join(f'{x:.1f}' for x in walls['fly'])})")  # fmt: skip
    print(f"    fly / bare                    : {w['fly'] / w['bare']:7.2f}x wall, {c['fly'] / c['bare']:.2f}x CPU "
          "(issue 17 asks <= 1.5x)")  # fmt: skip
    print(f"    machine probe                 : {p0:.3f} s before, {probe():.3f} s after")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours-per-run", type=float, default=2.0, help="simulated hours per timed run (default: 2)")
    ap.add_argument("--no-24h", action="store_true", help="skip the whole 24 h flight")
    ap.add_argument("--only-mavlink", action="store_true", help="run (d) only")
    ap.add_argument("--only-replanning", action="store_true", help="run (e) only")
    ap.add_argument("--whole", action="store_true", help="run (f) only: the whole fly command against the bare loop")
    ap.add_argument("--whole-runs", type=int, default=3, help="interleaved runs of (f) (default: 3)")
    args = ap.parse_args()
    if args.whole:
        whole_command(args.whole_runs)
        return
    if args.only_replanning:
        replanning_cost()
        return
    scenario = load_scenario("seed")
    schedule = optimize_schedule(scenario, seed=0).schedule
    h = args.hours_per_run
    if not args.only_mavlink:
        bare_and_full(scenario, schedule, h, args.no_24h)
    wall, cpu, hook, url = mavlink_costs(scenario, schedule, h)
    med = {k: statistics.median(v) for k, v in wall.items()}
    cmed = {k: statistics.median(v) for k, v in cpu.items()}
    print(f"(d) MAVLink telemetry, {h:g} h per run, median of 3 interleaved runs, unlimited speed")
    for key, label in (
        ("bare", "no telemetry hook"),
        ("tlog", "fly without --mavlink (tlog)"),
        ("live", f"fly --mavlink {url}"),
    ):
        print(f"    {label:<38}: {med[key]:8.0f}x real time   ({', '.join(f'{x:.0f}' for x in wall[key])})")
    print(f"    {'with --mavlink / without':<38}: {med['live'] / med['tlog']:8.3f}  (the issue asks >= 0.90)")
    print(f"    {'tlog only / no hook':<38}: {med['tlog'] / med['bare']:8.3f}")
    print(
        f"    {'the same two ratios in CPU time':<38}: {cmed['live'] / cmed['tlog']:8.3f}, "
        f"{cmed['tlog'] / cmed['bare']:.3f}"
    )
    for key, label in (("tlog", "time in the hook, tlog only"), ("live", "time in the hook, tlog + live")):
        print(f"    {label:<38}: {statistics.median(hook[key]):8.2f} % of the flight's wall time")
    replanning_cost()


if __name__ == "__main__":
    main()

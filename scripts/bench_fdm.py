"""6-DoF benchmark: real-time factor of a full-featured flight against a bare JSBSim loop.

Prints, in one run, at the scenario's physics rate (30 Hz):
  (a) a bare ``fdm.run()`` loop of the aether_haps model after the same trim;
  (b) the full-featured flight (guidance, wind, energy, trajectory logging) of the seed's
      optimised schedule, over the same span;
  their real-time factors (median of 3) and ratio, and (c) the wall time of a whole 24 h
  flight with default settings.
Usage: python scripts/bench_fdm.py [--hours-per-run H] [--no-24h]
"""

import argparse
import statistics
import time

from aether_fdm import jsbsim_model as jm
from aether_fdm.flight import fly_schedule
from aether_fdm.planner import optimize_schedule
from aether_fdm.scenario import load_scenario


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


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hours-per-run", type=float, default=2.0, help="simulated hours per timed run (default: 2)")
    ap.add_argument("--no-24h", action="store_true", help="skip the whole 24 h flight")
    args = ap.parse_args()
    scenario = load_scenario("seed")
    schedule = optimize_schedule(scenario, seed=0).schedule
    h = args.hours_per_run
    bare = [bare_loop(scenario, h) for _ in range(3)]
    full = [fly_schedule(scenario, schedule, hours=h).real_time_factor for _ in range(3)]
    b, f = statistics.median(bare), statistics.median(full)
    rate = scenario.fdm.rate_hz
    print(f"aether_haps 6-DoF benchmark, {rate:g} Hz physics, {scenario.fdm.guidance_rate_hz:g} Hz guidance, "
          f"{h:g} h per run, median of 3")  # fmt: skip
    print(f"(a) bare fdm.run() loop       : {b:8.0f}x real time   ({', '.join(f'{x:.0f}' for x in bare)})")
    print(f"(b) full-featured flight      : {f:8.0f}x real time   ({', '.join(f'{x:.0f}' for x in full)})")
    print(f"    full-featured / bare time : {b / f:8.2f}x slower")
    if not args.no_24h:
        flight = fly_schedule(scenario, schedule)
        print(f"(c) 24 h flight, default settings: {flight.wall_s:.1f} s wall, {flight.real_time_factor:.0f}x real time")


if __name__ == "__main__":
    main()

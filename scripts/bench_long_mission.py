"""Long-mission benchmark: a 64-day replanned kinematic flight, this code beside a release.

The flight is the zephyr-2022 campaign's case: zephyr-class from Yuma, launched 15 June (day
166), generative weather situation --wind-seed with forecast error, truth 0, replanned hourly
over a 24 h horizon when the plan no longer holds (``--replan-when changed``, the default of
flights over 48 h), to its first failure, numba on one thread (as a campaign worker flies it).

Each flight runs in its own process, from this checkout or from ``--release DIR`` (a checkout
of an older commit: ``git worktree add /tmp/release <commit>``), so both pay their own
compilation outside the timed flight and neither sees the other's caches. Printed, in one run
with a machine probe before and after (this machine's speed swings):
- per flight: wall and CPU time, replanning times, plans made and kept, the median time of a
  replanning step that made a plan, of a check that the plan still holds (``Replanner.change``,
  its forecast included) and of the forecast of an hour alone (``Weather.forecast_issued``,
  timed after the flight at 48 issue times it had not built);
- the verdict: days aloft, the failure, the worst day's lowest SoC; and how the two codes'
  verdicts differ;
- the ratio of the release's median wall time to this code's.

Usage: python scripts/bench_long_mission.py [--days 64] [--release DIR] [--repeats N] [--wind-seed S]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
from bench_planner import machine_probe  # noqa: E402

CHILD = r"""
import json, statistics, sys, time
import numba
import numpy as np
from aether_fdm.evaluation.endurance import day_rows, fly_mission
from aether_fdm.io.scenario import load_scenario
from aether_fdm.planning import control
from aether_fdm.planning.planner import optimize_schedule

days, wind_seed = float(sys.argv[1]), int(sys.argv[2])
day = load_scenario("zephyr-class").with_options(day_of_year=166, periodic=True)
day = day.with_wind("generative", wind_seed, None)
flight = day.with_options(hours=24.0 * days)
plan = optimize_schedule(day, seed=0)
truth = flight.weather.truth(0)
numba.set_num_threads(1)
checks = []
change = control.Replanner.change
def timed_change(self, *args):
    t = time.perf_counter()
    out = change(self, *args)
    checks.append(time.perf_counter() - t)
    return out
control.Replanner.change = timed_change
r = control.Replanner(flight, plan.schedule, every_h=1.0, horizon_h=24.0, truth_seed=0, seed=0, when="changed",
                      hours=flight.mission.duration_h)
t, cpu = time.perf_counter(), time.process_time()
traj, failure = fly_mission(flight, plan.schedule, flight.mission.duration_h, wind=truth, replanner=r)
wall, cpu = time.perf_counter() - t, time.process_time() - cpu
forecasts = []
for k in range(48):  # issue times the flight did not use: built, not found in the cache
    issued = flight.mission.start_time_h + 0.5 + k * min(1.0, max(0.01, (traj.time_h[-1] - 26.0) / 48))
    t = time.perf_counter()
    flight.weather.forecast_issued(issued, 0, 24.0)
    forecasts.append(time.perf_counter() - t)
rows = day_rows(flight, traj)
worst = min(rows, key=lambda d: d["min_soc_pct"])
made = [x.wall_s for x in r.records[1:]]
print(json.dumps({
    "wall_s": wall, "cpu_s": cpu, "made": len(made), "kept": r.kept,
    "replan_s": statistics.median(made) if made else float("nan"),
    "check_s": statistics.median(checks) if checks else float("nan"),
    "forecast_s": statistics.median(forecasts),
    "days": (traj.time_h[-1] - traj.time_h[0]) / 24.0,
    "failure": None if failure is None else [failure.kind, failure.time_h, failure.detail],
    "worst_day": worst["day"], "worst_soc_pct": worst["min_soc_pct"],
    "day_min_soc_pct": [d["min_soc_pct"] for d in rows],
}))
"""


def run(where, days, wind_seed):
    env = dict(os.environ, PYTHONPATH=where)
    out = subprocess.run([sys.executable, "-c", CHILD, str(days), str(wind_seed)], cwd=where, env=env,
                         capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def describe(label, r):
    lasted = f"{r['failure'][0]} failure at {r['failure'][1]:.1f} h" if r["failure"] else "no failure"
    print(
        f"  {label}: {r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU; {r['made']} plans made, {r['kept']} kept; "
        f"median replan {1000 * r['replan_s']:.0f} ms, check {1000 * r['check_s']:.2f} ms, forecast "
        f"{1000 * r['forecast_s']:.2f} ms; {r['days']:.2f} days aloft, {lasted}; worst day {r['worst_day']} "
        f"lowest SoC {r['worst_soc_pct']:.2f} %"
    )


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--days", type=float, default=64.0)
    p.add_argument("--release", default=None, help="a checkout of the release to compare with")
    p.add_argument("--repeats", type=int, default=1, help="flights of each code (medians)")
    p.add_argument("--wind-seed", type=int, default=0)
    args = p.parse_args()
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    print(f"machine probe: {machine_probe()}")
    codes = [("this code", here)] + ([("release", os.path.abspath(args.release))] if args.release else [])
    results = {label: [] for label, _ in codes}
    for _ in range(args.repeats):
        for label, where in codes:  # interleaved: both see the same machine
            results[label].append(run(where, args.days, args.wind_seed))
            describe(label, results[label][-1])
    print(f"machine probe: {machine_probe()}")
    if args.release:
        new, old = results["this code"], results["release"]
        ratio = statistics.median(r["wall_s"] for r in old) / statistics.median(r["wall_s"] for r in new)
        a, b = new[0], old[0]
        print(
            f"  release / this code: {ratio:.1f}x the wall time (medians of {args.repeats}); verdicts: days aloft "
            f"{a['days']:.2f} / {b['days']:.2f}, failure {a['failure'] and a['failure'][0]} / "
            f"{b['failure'] and b['failure'][0]}, worst day's lowest SoC {a['worst_soc_pct']:.2f} / "
            f"{b['worst_soc_pct']:.2f} % ({a['worst_soc_pct'] - b['worst_soc_pct']:+.2f} pp)"
        )


if __name__ == "__main__":
    main()

"""Issue 23, item 3: does resolving dawn and dusk pay? zephyr-class's periodic day (from solar
noon with a full battery at the band's floor), planned with the mission's 1-h segments and
with ``optimizer.dawn_dusk_minutes`` segments within ``dawn_dusk_window`` of sunrise and
sunset, seed by seed, the two plans of a seed made one after the other (wall and CPU time of
each, so their ratio is measured side by side on a noisy machine), and the gravity rule.

    python scripts/dawn_dusk.py --seeds 0 1 2 --minutes 15
    python scripts/dawn_dusk.py --warm --latitude 40 --day-of-year 120

The finer plan is made as ``optimize_schedule`` makes it: the 1-h plan first, then the finer
search from it (``planner.plan_stages``), so its time includes both. ``--warm`` also makes it
from the 1-h plan made beside it (its rows at the finer segments' starts), as the script did
before the planner made the two searches itself: the two must agree.
"""

import argparse
import json
import time

import aether_fdm as ae
from aether_fdm.planning.planner import segment_layout
from aether_fdm.planning.rules import rule_schedule

NOON_FULL = {
    "mission.start_time": {"value": 12, "unit": "h"},
    "battery.initial_soc": {"value": 100, "unit": "%"},
    "station.initial_altitude": {"value": 18, "unit": "km"},
}


def outcome(scenario, schedule):
    m = ae.compute_metrics(scenario, ae.simulate_schedule(scenario, schedule))
    return {"min_soc_pct": m["min_soc_pct"], "final_total_energy_kwh": m["final_total_energy_kwh"]}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--minutes", type=int, default=15, help="dawn_dusk_minutes of the finer plan")
    p.add_argument("--window", type=float, default=2.0, help="dawn_dusk_window [h]")
    p.add_argument("--warm", action="store_true", help="also the finer plan warm started from the 1-h plan")
    p.add_argument("--latitude", type=float, help="station latitude [deg]")
    p.add_argument("--day-of-year", type=int)
    args = p.parse_args()
    moved = dict(day_of_year=args.day_of_year, latitude_deg=args.latitude)
    coarse = ae.load_scenario("zephyr-class", NOON_FULL).with_options(**moved)
    window = {"value": args.window, "unit": "h"}
    fine = ae.load_scenario(
        "zephyr-class", {**NOON_FULL, "optimizer.dawn_dusk_minutes": args.minutes, "optimizer.dawn_dusk_window": window}
    ).with_options(**moved)
    print(json.dumps({"plan": "gravity", **outcome(coarse, rule_schedule(coarse, "gravity"))}), flush=True)
    ae.optimize_schedule(coarse, seed=0, iterations=1, refine_rounds=0)  # compile before the clock runs
    layout = segment_layout(fine, fine.mission.start_time_h, fine.mission.n_segments)
    in_coarse = layout.within(coarse.segment_h)  # the 1-h segment each starts in
    for seed in args.seeds:
        runs = [("1h", coarse), (f"{args.minutes}min", fine)]
        runs = runs if seed % 2 == 0 else runs[::-1]
        runs += [(f"{args.minutes}min warm", fine)] if args.warm else []
        plans = {}
        for name, sc in runs:
            warm = plans["1h"].schedule.rows[in_coarse] if name.endswith("warm") else None
            wall, cpu = time.perf_counter(), time.process_time()
            plan = plans[name] = ae.optimize_schedule(sc, seed=seed, warm_start=warm)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            row = {"plan": name, "seed": seed, "segments": len(plan.schedule.segment_hours), "variables": plan.x.size,
                   "wall_s": wall, "cpu_s": cpu, "cost": plan.fun, **outcome(sc, plan.schedule)}  # fmt: skip
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()

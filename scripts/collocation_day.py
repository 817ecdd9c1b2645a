"""The swarm's plans against direct collocation on zephyr-class's periodic day.

The periodic day (solar noon, full battery, at the band's floor; kinematic, no forecast
error): the gravity rule, the swarm's plans of ``--seeds`` seeds, and the collocation
(``aether_fdm.planning.collocation``) from each of ``--starts`` (gravity, orbit, swarm: the
first seed's plan), each for at most ``--seconds`` of IPOPT; each collocation's own minimum
SoC and end-of-day energy and those of its schedule flown by the kernel. ``--json`` keeps
the collocation's schedules (format 2, one-minute heading segments).

``--own-start`` flies the scenario's own start instead (byu-aquila's: BYU's winter day from
dawn at 20 %); ``--latitude`` and ``--day-of-year`` move the station.

    python scripts/collocation_day.py
    python scripts/collocation_day.py --starts gravity swarm --seconds 900 --json /tmp/col
    python scripts/collocation_day.py --latitude 40 --day-of-year 120
    python scripts/collocation_day.py --scenario byu-aquila --own-start
"""

import argparse
import json
import os
import time

import aether_fdm as ae
from aether_fdm.planning import collocation as co
from aether_fdm.planning.rules import rule_schedule

NOON_FULL = {
    "mission.start_time": {"value": 12, "unit": "h"},
    "battery.initial_soc": {"value": 100, "unit": "%"},
    "station.initial_altitude": {"value": 18, "unit": "km"},
}


def line(name, m, extra=""):
    energy = m["final_total_energy_kwh"]
    return f"  {name:<22s} min SoC {m['min_soc_pct']:6.2f} %  total energy at the end {energy:.3f} kWh{extra}"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="zephyr-class")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--starts", nargs="+", default=["gravity"], choices=("gravity", "orbit", "swarm"))
    p.add_argument("--seconds", type=float, default=600.0, help="IPOPT's wall-time limit per start [s]")
    p.add_argument("--json", help="a folder for the collocation's schedules")
    p.add_argument("--own-start", action="store_true", help="the scenario's own start, not the periodic noon day")
    p.add_argument("--latitude", type=float, help="station latitude [deg]")
    p.add_argument("--day-of-year", type=int)
    args = p.parse_args()
    sc = ae.load_scenario(args.scenario, None if args.own_start else NOON_FULL).with_options(
        day_of_year=args.day_of_year, latitude_deg=args.latitude
    )
    measure = lambda schedule: ae.compute_metrics(sc, ae.simulate_schedule(sc, schedule))  # noqa: E731
    day = "its own start" if args.own_start else "periodic day (noon, full battery, at the floor)"
    print(f"{sc.name} {day}, day {sc.sun.day_of_year:g}, kinematic, no forecast error")
    print(line("gravity rule", measure(rule_schedule(sc, "gravity"))))
    plans = {}
    for seed in range(args.seeds):
        t0 = time.perf_counter()
        plans[seed] = ae.optimize_schedule(sc, seed=seed).schedule
        print(line(f"swarm, seed {seed}", measure(plans[seed]), f"  planned in {time.perf_counter() - t0:.1f} s"))
    starts = [(s, plans[0] if s == "swarm" else rule_schedule(sc, s)) for s in args.starts]
    flight_metrics = lambda flight: ae.compute_metrics(sc, flight)  # noqa: E731
    refinement = co.refine(sc, starts, flight_metrics, max_wall_s=args.seconds)
    for r, m in zip(refinement.results, refinement.flown):
        print(
            f"  collocation from {r.start_name}: IPOPT {r.status}, {r.iterations} iterations, {r.wall_s:.0f} s; own "
            f"min SoC {100 * r.min_soc:.2f} %, total energy {r.final_total_pp:.2f} % of capacity"
        )
        if m is None:  # no feasible iterate: nothing to fly
            continue
        print(line("  flown by the kernel", m))
        schedule, name = r.schedule(sc.mission.start_time_h), r.start_name
        if args.json:
            os.makedirs(args.json, exist_ok=True)
            with open(os.path.join(args.json, f"collocation-{name}.json"), "w") as f:
                json.dump(schedule.to_dict(scenario=sc.name), f)


if __name__ == "__main__":
    main()

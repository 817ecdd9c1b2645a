"""Season sweep: is 24 h of station keeping feasible at the solstices and equinoxes?

For each date, optimises the scenario's periodic, stall-aware day at its station and
prints the day length, the harvest, the consumption, the dawn minimum of SoC and its
margin over the floor, the end-of-day SoC against the start, and the verdict: feasible
when the battery never falls below its floor, the day ends with at least the SoC it began
with (so it can repeat), the aircraft stays within the station radius and the altitude
band, and no planned step is above CL_max.
Usage: python scripts/sweep_season.py [--scenario zephyr-class] [--latitude DEG] [--seed N]
"""

import argparse
import math

from aether_fdm.kinematics import simulate_schedule
from aether_fdm.metrics import compute_metrics
from aether_fdm.planner import optimize_schedule
from aether_fdm.scenario import load_scenario
from aether_fdm.solar import daily_energy_wh, day_length_h

DATES = ((80, "March equinox"), (172, "June solstice"), (266, "September equinox"), (355, "December solstice"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="zephyr-class")
    ap.add_argument("--latitude", type=float, help="station latitude [deg] (default: the scenario's)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    base = load_scenario(args.scenario)
    lat = base.station.latitude_deg if args.latitude is None else args.latitude
    floor_pct = 100 * base.battery.min_soc
    print(
        f"{base.name}: station {lat:.1f} deg, {base.battery.capacity_wh / 1000:.1f} kWh battery from "
        f"{100 * base.battery.initial_soc:.0f} % at midnight, floor {floor_pct:.0f} %, seed {args.seed}"
    )
    print(
        f"{'date':<19s} {'day':>4s} {'daylight':>8s} {'harvest':>8s} {'consumed':>8s} {'min SoC':>8s} "
        f"{'dawn margin':>16s} {'end SoC':>8s} {'TWR50':>6s} {'avg km':>6s}  verdict"
    )
    for day, name in DATES:
        sc = base.with_options(day_of_year=day, latitude_deg=lat, periodic=True, stall_aware=True)
        plan = optimize_schedule(sc, seed=args.seed)
        m = compute_metrics(sc, simulate_schedule(sc, plan.schedule))
        margin_pp = m["min_soc_pct"] - floor_pct
        margin_kwh = margin_pp / 100 * sc.battery.capacity_wh / 1000
        repeats = m["final_soc_pct"] >= 100 * sc.battery.initial_soc - 0.5
        ok = m["battery_ok"] and m["station_ok"] and m["altitude_ok"] and repeats and m["stall_time_pct"] == 0
        why = (
            []
            if ok
            else [
                w
                for w, bad in (
                    ("SoC below floor", not m["battery_ok"]),
                    ("ends lower", not repeats),
                    ("off station", not m["station_ok"]),
                    ("off band", not m["altitude_ok"]),
                    ("stall", m["stall_time_pct"] > 0),
                )
                if bad
            ]
        )
        print(
            f"{name:<19s} {day:>4d} {day_length_h(math.radians(lat), day):>6.2f} h "
            f"{daily_energy_wh(sc.sun) / 1000:>5.1f} kWh "
            f"{m['consumed_energy_kwh']:>5.1f} kWh {m['min_soc_pct']:>6.1f} % {margin_pp:>+6.1f} pp "
            f"{margin_kwh:>+5.2f} kWh "
            f"{m['final_soc_pct']:>6.1f} % {m['time_in_station_pct']:>5.1f}% {m['avg_distance_km']:>6.1f}  "
            f"{'feasible' if ok else 'NOT feasible: ' + ', '.join(why)}"
        )


if __name__ == "__main__":
    main()

"""BYU's published case (byu-aquila) in four seasons: this project's figures beside theirs.

For each of their four days (Martin et al. 2019, github BYU-PRISM/hale-trajectory, Results/
Paper <Season>/: their start at dawn, 24 h), in the kinematic model without wind:
- the operator's orbit against their steady orbit (ss_results_*.xlsx): harvest, power
  needed, end-of-day battery;
- the gravity rule, and the energy plan (``optimize_schedule``), against their optimised
  flight (opt_results_*.xlsx): end-of-day total energy and the gain over the orbit in points
  of capacity, with the time the plan took on this machine (theirs: 10-15 h a day on a
  remote IPOPT server).
Their figures are integrals of their 8 s tables (shared/notes/station-keeping.md; a check of
them by this project: harvest = sum of p_solar dt, need = sum of p_n dt).
With --panel byu both flights use BYU's panel efficiency as a function of the irradiance
(solar.panel_model = "byu", as their optimised flights did), else the constant 25 %.
Usage: python scripts/byu_seasons.py [--seed N] [--seasons winter,summer] [--panel byu]
"""

import argparse
import time

import aether_fdm as ae
from aether_fdm.planning.rules import rule_schedule

# season -> (their start in UTC: 07:15:10 / 06:14:00 / 04:57:10 / 05:58:10 MST, at dawn)
STARTS = {
    "winter": "2016-12-21T14:15:10Z",
    "spring": "2016-03-19T13:14:00Z",
    "summer": "2016-06-20T11:57:10Z",
    "fall": "2016-09-22T12:58:10Z",
}
# their steady orbit: harvest, need [MJ a day], end-of-day battery [MJ]; their optimised end [MJ]
BYU = {
    "winter": (232.9, 247.4, 19.84, 33.98),
    "spring": (439.7, 247.4, 45.18, 59.31),
    "summer": (595.0, 247.4, 69.03, 82.96),
    "fall": (433.6, 247.4, 45.19, 59.25),
}
MJ_PER_KWH = 3.6


def season(name, seed, panel="constant"):
    overrides = {"mission.start_utc": STARTS[name]}
    if panel == "byu":
        overrides["solar.panel_model"] = "byu"
    sc = ae.load_scenario("byu-aquila", overrides)
    cap_mj = sc.battery.capacity_wh * MJ_PER_KWH / 1000.0
    flown = {}
    for rule in ("orbit", "gravity"):
        flown[rule] = ae.compute_metrics(sc, ae.simulate_schedule(sc, rule_schedule(sc, rule)))
    t0 = time.perf_counter()
    plan = ae.optimize_schedule(sc, seed=seed)
    wall = time.perf_counter() - t0
    flown["plan"] = ae.compute_metrics(sc, ae.simulate_schedule(sc, plan.schedule))
    harvest, need, ss_end, opt_end = BYU[name]
    orbit = flown["orbit"]

    def end_mj(m):
        return m["final_total_energy_kwh"] * MJ_PER_KWH

    def gain_pp(m):
        return 100.0 * (end_mj(m) - end_mj(orbit)) / cap_mj

    return {
        "season": name,
        "harvest": (orbit["solar_energy_kwh"] * MJ_PER_KWH, harvest),
        "need": (orbit["consumed_energy_kwh"] * MJ_PER_KWH, need),
        "orbit_end": (end_mj(orbit), ss_end),
        "gravity_gain": gain_pp(flown["gravity"]),
        "plan_end": (end_mj(flown["plan"]), opt_end),
        "plan_gain": (gain_pp(flown["plan"]), 100.0 * (opt_end - ss_end) / 172.24),
        "plan_min_soc": (flown["plan"]["min_soc_pct"], orbit["min_soc_pct"]),
        "wall_s": wall,
        "power_w": orbit["consumed_energy_kwh"] * 1000.0 / orbit["duration_h"],
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--seasons", default=",".join(STARTS))
    p.add_argument("--panel", choices=("constant", "byu"), default="constant", help="the panels' efficiency model")
    args = p.parse_args()
    print(f"byu-aquila, kinematic, no wind, {args.panel} panel efficiency; ours / BYU's (MJ; gains in points of "
          "the 172.24 MJ capacity)")  # fmt: skip
    print(f"{'season':8s} {'harvest':>15s} {'need':>15s} {'orbit end':>13s} {'gravity':>8s} "
          f"{'plan end':>13s} {'plan gain':>13s} {'plan min SoC':>13s} {'plan s':>7s}")  # fmt: skip
    for name in args.seasons.split(","):
        r = season(name, args.seed, args.panel)
        h, n, o, e, g = r["harvest"], r["need"], r["orbit_end"], r["plan_end"], r["plan_gain"]
        print(
            f"{name:8s} {h[0]:6.1f} / {h[1]:6.1f} {n[0]:6.1f} / {n[1]:6.1f} {o[0]:5.2f} / {o[1]:5.2f} "
            f"{r['gravity_gain']:+7.2f} {e[0]:5.2f} / {e[1]:5.2f} {g[0]:+5.2f} / {g[1]:+5.2f} "
            f"{r['plan_min_soc'][0]:5.1f} / {r['plan_min_soc'][1]:5.1f} {r['wall_s']:7.1f}"
        )
        print(f"{'':8s} orbit power {r['power_w']:.0f} W (BYU 2,863 W); harvest {100 * (h[0] / h[1] - 1):+.1f} %, "
              f"need {100 * (n[0] / n[1] - 1):+.1f} %")  # fmt: skip


if __name__ == "__main__":
    main()

"""Nominal against robust plans, judged on truths neither saw.

For each weather situation (``--situations``, generative winds on ``--scenario``) a nominal
plan (the central forecast, one member) and a robust plan (``--members`` members,
``--risk``) are optimised with the same seed, and both are flown in the same
``--truths`` held-out truths. Prints TWR50, average distance, minimum SoC and survival as
median / 10th percentile / worst (on the bad side) over all flights, per plan, and writes
every flight's metrics to ``--json``. Also the seed scenario under the default forecast
error: how much of its forecast performance survives.

    python scripts/robust_vs_nominal.py                        # 10 situations x 20 truths
    python scripts/robust_vs_nominal.py --situations 3 --truths 5 --json /tmp/r.json
    python scripts/robust_vs_nominal.py --situations 3 --near-bound 30   # winds near the airspeed bound

``--near-bound W`` adds a uniform wind, along its own mean wind, to each situation's wind (the forecast; the
truths are drawn about it with the scenario's forecast-error model) so that its calmest
altitude's strongest wind over the station during the mission is W m/s: a day on which
the aircraft must choose its altitude to hold station at all.
"""

import argparse
import json
import time

import numpy as np

import aether_fdm as ae
from aether_fdm.evaluation.truths import DISTRIBUTION_KEYS, distribution, evaluate_on_truths, survived
from aether_fdm.winds import base_field
from aether_fdm.winds.fields import GridWind


def pooled(rows):
    out = {k: distribution([r[k] for r in rows], bad) for k, bad in DISTRIBUTION_KEYS.items()}
    out["survived_pct"] = 100.0 * float(np.mean([r["survived"] for r in rows]))
    return out


def flights(scenario, schedule, truths, situation, plan):
    ev = evaluate_on_truths(scenario, schedule, truths)
    return [
        {"situation": situation, "plan": plan, "truth_seed": s, **{k: m[k] for k in DISTRIBUTION_KEYS},
         "survived": survived(m)}
        for s, m in zip(ev.seeds, ev.metrics)
    ]  # fmt: skip


def near_bound(scenario, wind_mps):
    """``scenario`` with a uniform wind added to its generative wind, along the situation's
    own mean wind over the station, so that the calmest altitude of the band sees at most
    ``wind_mps`` there during the mission: the situation's shear and variability kept, its
    mean flow a strong one. Returns the scenario and the speed added [m/s]."""
    field = base_field(scenario.wind, scenario.wind_request())
    t, z, x, y = field.grid_axes.nodes()
    st, mis = scenario.station, scenario.mission
    t0 = mis.start_time_h
    in_t = (t >= t0 - 1.0) & (t <= t0 + mis.duration_h + 1.0)
    in_z = (z >= st.altitude_min_m) & (z <= st.altitude_max_m)
    in_xy = np.hypot(x[:, None], y[None, :]) <= st.radius_m
    north, east = (field.values[..., k][np.ix_(in_t, in_z)] for k in (0, 1))

    mean = np.array([north[..., in_xy].mean(), east[..., in_xy].mean()])
    d = mean / np.hypot(*mean)

    def calmest(u):
        return np.where(in_xy, np.hypot(north + u * d[0], east + u * d[1]), 0.0).max(axis=(0, 2, 3)).min()

    lo, hi = 0.0, 2.0 * wind_mps
    for _ in range(50):  # the calmest altitude's strongest wind grows with the speed added
        lo, hi = ((lo + hi) / 2, hi) if calmest((lo + hi) / 2) < wind_mps else (lo, (lo + hi) / 2)
    values = field.values.copy()
    values[..., 0] += lo * d[0]
    values[..., 1] += lo * d[1]
    bearing = np.degrees(np.arctan2(d[1], d[0])) % 360.0
    scaled = GridWind(field.grid_axes, values, f"{field.name} + {lo:.1f} m/s toward {bearing:.0f} deg")
    return scenario.with_wind(scaled, scenario.wind.wind_seed, scenario.forecast_error_model), lo


def line(name, d):
    def t(key, fmt):
        v = d[key]
        return f"{v['median']:{fmt}} / {v['p10']:{fmt}} / {v['worst']:{fmt}}"

    return (
        f"  {name:<22s} TWR50 {t('time_in_station_pct', '6.1f')} %   avg distance {t('avg_distance_km', '6.2f')} km   "
        f"min SoC {t('min_soc_pct', '5.1f')} %   survived {d['survived_pct']:5.1f} %"
    )


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="zephyr-class")
    p.add_argument("--situations", type=int, default=10)
    p.add_argument("--truths", type=int, default=20)
    p.add_argument("--members", type=int, default=16)
    p.add_argument("--risk", default="cvar:0.9")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default=None)
    p.add_argument("--near-bound", type=float, default=None, metavar="W",
                   help="add a mean wind: W m/s at each situation's calmest altitude (m/s)")  # fmt: skip
    args = p.parse_args()

    rows, walls = [], {"nominal": [], "robust": []}
    base = ae.load_scenario(args.scenario)
    for situation in range(args.situations):
        sc = base.with_wind("generative", situation)
        if args.near_bound is not None:
            sc, _ = near_bound(sc, args.near_bound)
            print(f"situation {situation}: {sc.wind.field.name} ({args.near_bound:g} m/s at its calmest altitude)")
        for plan, members in (("nominal", 1), ("robust", args.members)):
            t = time.perf_counter()
            result = ae.optimize_schedule(sc, seed=args.seed, members=members, risk=args.risk)
            walls[plan].append(time.perf_counter() - t)
            rows += flights(sc, result.schedule, args.truths, situation, plan)
        nom = pooled([r for r in rows if r["situation"] == situation and r["plan"] == "nominal"])
        rob = pooled([r for r in rows if r["situation"] == situation and r["plan"] == "robust"])
        print(
            f"situation {situation}: planning {walls['nominal'][-1]:.1f} s nominal, {walls['robust'][-1]:.1f} s robust"
        )
        print(line("nominal", nom))
        print(line("robust", rob), flush=True)

    print(f"\n{args.scenario}, generative winds, {args.situations} situations x {args.truths} truths "
          f"(median / p10 / worst over {args.situations * args.truths} flights per plan)")  # fmt: skip
    summary = {}
    for plan in ("nominal", "robust"):
        summary[plan] = pooled([r for r in rows if r["plan"] == plan])
        print(line(f"{plan} ({'1 member' if plan == 'nominal' else f'{args.members} members, {args.risk}'})",
                   summary[plan]))  # fmt: skip
    med = {k: float(np.median(v)) for k, v in walls.items()}
    print(f"  planning wall time, median: nominal {med['nominal']:.1f} s, robust {med['robust']:.1f} s")

    seed = ae.load_scenario("seed").with_wind(error_model="lead-time")
    plan = ae.optimize_schedule(seed, seed=args.seed)
    on_forecast = ae.compute_metrics(seed, ae.simulate_schedule(seed, plan.schedule))
    seed_rows = flights(seed, plan.schedule, args.truths, -1, "seed")
    summary["seed"] = pooled(seed_rows)
    print(
        f"\nseed scenario, its default plan: {on_forecast['avg_distance_km']:.2f} km average distance on the forecast"
    )
    print(line("seed under forecast error", summary["seed"]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "summary": summary, "flights": rows + seed_rows, "walls_s": walls}, f,
                      indent=1)  # fmt: skip


if __name__ == "__main__":
    main()

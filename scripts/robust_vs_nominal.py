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
"""

import argparse
import json
import time

import numpy as np

import aether_fdm as ae
from aether_fdm.evaluation.truths import DISTRIBUTION_KEYS, distribution, evaluate_on_truths, survived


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
    args = p.parse_args()

    rows, walls = [], {"nominal": [], "robust": []}
    base = ae.load_scenario(args.scenario)
    for situation in range(args.situations):
        sc = base.with_wind("generative", situation)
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

"""Fixed plans against replanning, judged on the same truths neither saw.

For each weather situation (generative winds on ``--scenario``) the nominal plan (central
forecast) and the robust plan (``--members`` members, cvar:0.9) are made before take-off;
then each truth is flown four ways in the kinematic model: the fixed nominal plan, the
fixed robust plan, hourly replanning from the nominal plan, and hourly robust replanning
(``--replan-members`` members) from the robust plan. Every flight's metrics go to
``--jsonl`` as they come (a rerun skips the flights already there), and the summary
(median / 10th percentile / worst on the bad side) is printed at the end. ``--no-error``
flies the scenario's own forecast instead: without forecast error, replanning has nothing
to learn.

    python scripts/replanning_acceptance.py --jsonl /tmp/rep.jsonl
    python scripts/replanning_acceptance.py --situations 2 --truths 3 --robust-truths 1
    python scripts/replanning_acceptance.py --first 5 --jsonl /tmp/rep-b.jsonl   # situations 5-9 beside 0-9
    python scripts/replanning_acceptance.py --no-error --scenario seed
"""

import argparse
import json
import os
import time

import numpy as np

import aether_fdm as ae
from aether_fdm.evaluation.truths import DISTRIBUTION_KEYS, distribution, survived
from aether_fdm.planning.control import Replanner, fly_replanned

CONTROLLERS = ("fixed nominal", "fixed robust", "replanning", "robust replanning")


def measure(scenario, traj):
    m = ae.compute_metrics(scenario, traj)
    return {**{k: m[k] for k in DISTRIBUTION_KEYS}, "survived": survived(m)}


def pooled(rows):
    out = {k: distribution([r[k] for r in rows], bad) for k, bad in DISTRIBUTION_KEYS.items()}
    out["survived_pct"] = 100.0 * float(np.mean([r["survived"] for r in rows]))
    out["count"] = len(rows)
    return out


def line(name, d):
    def t(key, fmt):
        v = d[key]
        return f"{v['median']:{fmt}} / {v['p10']:{fmt}} / {v['worst']:{fmt}}"

    return (
        f"  {name:<18s} {d['count']:>4d}  TWR50 {t('time_in_station_pct', '5.1f')} %  avg distance "
        f"{t('avg_distance_km', '5.2f')} km  min SoC {t('min_soc_pct', '5.2f')} %  survived {d['survived_pct']:.0f} %"
    )


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="zephyr-class")
    p.add_argument("--situations", type=int, default=10)
    p.add_argument("--first", type=int, default=0, help="first situation (to share the situations between processes)")
    p.add_argument("--truths", type=int, default=20)
    p.add_argument("--robust-truths", type=int, default=None, help="truths per situation for robust replanning")
    p.add_argument("--members", type=int, default=16)
    p.add_argument("--replan-members", type=int, default=8)
    p.add_argument("--every", type=float, default=1.0)
    p.add_argument("--horizon", type=float, default=24.0)
    p.add_argument("--no-error", action="store_true", help="fly the forecast itself (no forecast error)")
    p.add_argument("--jsonl", default=None)
    args = p.parse_args()
    robust_truths = args.truths if args.robust_truths is None else args.robust_truths

    done, rows = set(), []
    if args.jsonl and os.path.exists(args.jsonl):
        with open(args.jsonl) as f:
            rows = [json.loads(line) for line in f if line.strip()]
        done = {(r["situation"], r["truth_seed"], r["controller"]) for r in rows}
    out = open(args.jsonl, "a") if args.jsonl else None

    def record(row):
        rows.append(row)
        if out:
            out.write(json.dumps(row) + "\n")
            out.flush()

    base = ae.load_scenario(args.scenario)
    situations = [None] if args.no_error else range(args.first, args.situations)
    for situation in situations:
        sc = base if args.no_error else base.with_wind("generative", situation)
        key = -1 if situation is None else situation
        truths = [0] if args.no_error else range(args.truths)
        controllers = ("fixed nominal", "replanning") if args.no_error else CONTROLLERS  # no error: no robust
        wanted = {(key, t, c) for t in truths for c in controllers if c != "robust replanning" or t < robust_truths}
        if wanted <= done:
            continue  # flown already (the summary comes from the rows)
        plans = {}
        for name, members in (("nominal", 1), ("robust", args.members))[: 1 if args.no_error else 2]:
            t = time.perf_counter()
            plans[name] = ae.optimize_schedule(sc, seed=0, members=members, risk="cvar:0.9").schedule
            print(f"situation {key}: {name} plan in {time.perf_counter() - t:.1f} s", flush=True)
        for truth in truths:
            wind = sc.weather.truth(truth)
            for controller in controllers:
                if (key, truth, controller) in done:
                    continue
                if controller == "robust replanning" and truth >= robust_truths:
                    continue
                t = time.perf_counter()
                if controller.startswith("fixed"):
                    traj = ae.simulate_schedule(sc, plans[controller.split()[1]], wind=wind)
                    steps = None
                else:
                    robust = controller == "robust replanning"
                    rp = Replanner(sc, plans["robust" if robust else "nominal"], args.every, args.horizon,
                                   members=args.replan_members if robust else 1, truth_seed=truth)  # fmt: skip
                    traj = fly_replanned(sc, rp, wind=wind)
                    steps = [r.wall_s for r in rp.records[1:]]
                row = {"situation": key, "truth_seed": truth, "controller": controller, **measure(sc, traj),
                       "wall_s": time.perf_counter() - t}  # fmt: skip
                if steps:
                    row["replan_step_s_median"] = float(np.median(steps))
                    row["replans_failed"] = sum(not r.success for r in rp.records[1:])
                record(row)
            print(f"situation {key}, truth {truth}: done", flush=True)

    label = "the forecast itself" if args.no_error else f"{args.situations} situations x {args.truths} truths"
    print(f"\n{base.name}, {label}: median / p10 / worst on the bad side")
    for controller in CONTROLLERS:
        sel = [r for r in rows if r["controller"] == controller]
        if sel:
            print(line(controller, pooled(sel)))
    common = {(r["situation"], r["truth_seed"]) for r in rows if r["controller"] == "robust replanning"}
    if common and len(common) < len({(r["situation"], r["truth_seed"]) for r in rows}):
        print(f"on the {len(common)} truths that robust replanning flew:")
        for controller in CONTROLLERS:
            sel = [r for r in rows if r["controller"] == controller and (r["situation"], r["truth_seed"]) in common]
            print(line(controller, pooled(sel)))
    steps = [
        r["replan_step_s_median"] for r in rows if r.get("replan_step_s_median") and r["controller"] == "replanning"
    ]
    if steps:
        print(f"  replanning step: median of the flights' medians {np.median(steps):.2f} s")


if __name__ == "__main__":
    main()

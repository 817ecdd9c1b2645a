"""Campaign benchmark: 6-DoF cases on a 2-worker local Dask cluster against the same cases run
one after another in one process, side by side in one run.

The cases are the first ``--cases`` weather situations of the tiny suite (zephyr-class,
generative winds, truth 0), planned nominally and flown in 6-DoF for ``--hours`` (default
24 h): each plans (PSO on the central forecast), builds its JSBSim FDM, flies, replays the
plan kinematically and judges. Both sides are warm (kernels loaded, one short case run
first in this process and on each worker). Prints, per round (``--rounds``):
  (a) one after another in this process (``run_case``; numba's default thread count):
      total wall time, cases per hour;
  (b) the same cases on a LocalCluster of ``--workers`` single-threaded worker processes
      through the campaign runner (``run_cases``): the makespan from submission to the
      last row received, cases per hour, and the throughput ratio (b) / (a);
  (c) the scheduler and transfer overhead per case: the gap between a case's submission
      (or the end of its worker's previous case) and its start on the worker, plus the
      time from its end on the worker to its row in this process, as a share of the case's
      own run time (median and worst); and the cluster's use of its workers (sum of case
      run times / (makespan x workers));
  (d) per-case time (planning, 6-DoF flight, whole case) and memory (peak resident set of
      each worker process and of this process);
and, with ``--results PATH`` (a campaign's results.parquet, e.g. the small suite's), the
projection of the ``big`` suite (1,000 weather cases x that table's controllers and
models) on N workers from the table's mean run time per controller and model.
Usage: python scripts/bench_campaign.py [--cases 6] [--hours 24] [--workers 2] [--rounds 1] [--results PATH]
"""

import argparse
import os
import resource
import statistics
import time

import numpy as np

from aether_fdm.campaign import read_results, run_case, spec_from_dict
from aether_fdm.campaign.cases import execute
from aether_fdm.campaign.runner import check_workers, dask_client, run_cases


def bench_cases(n, hours):
    doc = {"name": "bench", "suite": "tiny", "axes": {"scenario": "zephyr-class", "model": "6dof"}}
    if hours is not None:
        doc["settings"] = {"hours": hours}
    cases = spec_from_dict(doc).cases()
    if n > len(cases):
        raise SystemExit(f"--cases: at most {len(cases)}")
    return cases[:n]


def warm_case():
    """A short case that loads every kernel and JSBSim (not timed)."""
    doc = {
        "name": "warm",
        "axes": {
            "scenario": "zephyr-class",
            "model": "6dof",
            "wind_seed": 0,
            "optimizer": {"particles": 8, "iterations": 3, "refine_rounds": 1},
        },
        "settings": {"hours": 0.25},
    }
    return spec_from_dict(doc).cases()[0]


def serial(cases):
    rows, t0 = [], time.perf_counter()
    for case in cases:
        rows.append(run_case(case))
    return rows, time.perf_counter() - t0


def on_cluster(client, cases):
    rows = []
    run_cases(client, cases, rows.extend)
    makespan = max(r["received_unix"] for r in rows) - min(r["submitted_unix"] for r in rows)
    return rows, makespan


def overheads(rows):
    """Per case: (dispatch gap + result latency) / the case's run time; see the module doc."""
    out = []
    for worker in {r["worker"] for r in rows}:
        mine = sorted((r for r in rows if r["worker"] == worker), key=lambda r: r["started_unix"])
        previous_end = None
        for r in mine:
            ready = r["submitted_unix"] if previous_end is None else max(r["submitted_unix"], previous_end)
            gap = r["started_unix"] - ready
            latency = r["received_unix"] - r["finished_unix"]
            out.append((gap, latency, (gap + latency) / r["wall_s"]))
            previous_end = r["finished_unix"]
    return out


def med(values):
    return statistics.median(values) if values else float("nan")


def projection(path, workers=(2, 8, 32, 128, 512)):
    """The big suite's time on N single-threaded workers from a results table's per-case cost
    (CPU time when the table has it: a whole core per worker; else the run time here)."""
    rows, meta = read_results(path)
    walls, cpus = {}, {}
    for r in rows:
        if r.get("wall_s") is not None and not r.get("error"):
            walls.setdefault((r["controller"], r["model"]), []).append(r["wall_s"])
            if r.get("cpu_s") is not None:
                cpus.setdefault((r["controller"], r["model"]), []).append(r["cpu_s"])
    print(f"(e) projection of the big suite (1,000 weather cases) from {path} ({meta.get('name')}, {len(rows)} rows)")
    total_wall = total_cpu = 0.0
    with_cpu = all(len(cpus.get(k, [])) == len(w) for k, w in walls.items())
    for (controller, model), w in sorted(walls.items()):
        total_wall += 1000 * float(np.mean(w))
        line = (
            f"    {controller:>10s} / {model:<9s}: {len(w):4d} cases, run time per case median {np.median(w):6.1f} s, "
            f"mean {np.mean(w):6.1f} s, p90 {np.percentile(w, 90):6.1f} s"
        )
        if with_cpu:
            c = cpus[controller, model]
            total_cpu += 1000 * float(np.mean(c))
            line += f"; CPU time per case median {np.median(c):6.1f} s, mean {np.mean(c):6.1f} s"
        print(line)
    peak = max((r.get("peak_rss_mb") or 0.0) for r in rows)
    total = total_cpu if with_cpu else total_wall
    basis = "the CPU time (a whole core per worker)" if with_cpu else "the run time on this machine"
    print(f"    big = {1000 * len(walls)} cases, {total / 3600:.1f} core-hours from {basis}; peak worker memory "
          f"{peak:.0f} MB")  # fmt: skip
    longest = max(max(w) for w in walls.values())
    for n in workers:
        print(f"    on {n:4d} single-threaded workers: {total / n / 3600:7.2f} h (plus the tail, at most the longest "
              f"case, {longest:.0f} s here)")  # fmt: skip


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=6, help="6-DoF cases per side (default 6)")
    ap.add_argument("--hours", type=float, default=None, help="flight length [h] (default: the mission's 24 h)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=1, help="serial then cluster, this many times (default 1)")
    ap.add_argument("--results", help="a results.parquet to project the big suite from")
    ap.add_argument("--only-projection", action="store_true")
    args = ap.parse_args()
    if args.only_projection:
        projection(args.results)
        return
    cases = bench_cases(args.cases, args.hours)
    hours = args.hours or 24.0
    print(
        f"aether_fdm campaign benchmark: {len(cases)} 6-DoF cases (tiny suite situations 0-{len(cases) - 1}, "
        f"nominal plan, {hours:g} h), {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start"
    )
    run_case(warm_case())
    ratios = []
    with dask_client(workers=args.workers) as client:
        check_workers(client)
        warm = warm_case()
        for addr in client.nthreads():
            client.submit(execute, warm, workers=[addr], pure=False, allow_other_workers=False).result()
        for k in range(args.rounds):
            s_rows, s_wall = serial(cases)
            c_rows, c_wall = on_cluster(client, cases)
            ratio = s_wall / c_wall
            ratios.append(ratio)
            print(f"round {k + 1}")
            print(f"(a) one after another in one process : {s_wall:8.1f} s, {3600 * len(cases) / s_wall:6.1f} cases/h")
            print(
                f"(b) {args.workers}-worker local cluster           : {c_wall:8.1f} s, "
                f"{3600 * len(cases) / c_wall:6.1f} cases/h   throughput ratio {ratio:.2f}x"
            )
            over = overheads(c_rows)
            share = [o[2] for o in over]
            busy = sum(r["wall_s"] for r in c_rows) / (c_wall * args.workers)
            print(
                f"(c) overhead per case: dispatch gap median {1e3 * med([o[0] for o in over]):.1f} ms, result "
                f"latency median {1e3 * med([o[1] for o in over]):.1f} ms; share of the case's run time median "
                f"{100 * med(share):.3f} %, worst {100 * max(share):.3f} %; workers busy {100 * busy:.1f} % of the "
                f"makespan"
            )
            cores = {label: med([r["cpu_s"] / r["wall_s"] for r in rows]) for label, rows in
                     (("one process", s_rows), ("cluster", c_rows))}  # fmt: skip
            print(f"    cores a case had (CPU time / run time, median; 1.0 = a whole core): one process "
                  f"{cores['one process']:.2f}, each cluster worker {cores['cluster']:.2f}")  # fmt: skip
            for label, rows in (("one process", s_rows), ("cluster", c_rows)):
                print(
                    f"(d) {label:<11s}: per case median plan {med([r['plan_s'] for r in rows]):6.1f} s, 6-DoF "
                    f"{med([r['fdm_s'] for r in rows]):6.1f} s, whole case {med([r['wall_s'] for r in rows]):6.1f} s "
                    f"(min {min(r['wall_s'] for r in rows):.1f}, max {max(r['wall_s'] for r in rows):.1f})"
                )
            errors = [r["error"] for r in s_rows + c_rows if r["error"]]
            if errors:
                print(f"    errors: {errors}")
            same = all(
                a["time_in_station_pct"] == b["time_in_station_pct"] and a["min_soc_pct"] == b["min_soc_pct"]
                for a, b in zip(s_rows, sorted(c_rows, key=lambda r: [c["case_id"] for c in cases].index(r["case_id"])))
            )
            print(f"    the same rows on both sides: {'yes' if same else 'NO'}")
        peaks = {r["worker"]: r["peak_rss_mb"] for r in c_rows}
    mine = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"(d) peak memory: workers {', '.join(f'{v:.0f}' for v in peaks.values())} MB, this process {mine:.0f} MB")
    if len(ratios) > 1:
        print(
            f"throughput ratio over {len(ratios)} rounds: median {med(ratios):.2f}x "
            f"({', '.join(f'{r:.2f}' for r in ratios)})"
        )
    print(f"load average at the end {os.getloadavg()[0]:.1f}")
    if args.results:
        projection(args.results)


if __name__ == "__main__":
    main()

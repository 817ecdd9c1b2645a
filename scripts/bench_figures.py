"""Figure benchmark: what the figures add to the three commands that draw them.

Runs ``optimize``, ``simulate --schedule best.json`` and ``fly --schedule best.json --hours H``
as a user does (fresh processes, default options, ``--quiet``), each with its figures and
with ``--no-figures``, side by side: one untimed warm-up of every variant (the numba cache
and matplotlib's font cache are warm afterwards), then ``--repeats`` rounds in which each
command runs with and without figures back to back (the order flips every round, so a
machine that speeds up or slows down favours neither). Prints the median wall times, their
ratio (with figures / without) per command, the same for the processes' CPU time (user +
system, less disturbed by other load than wall time), and a machine probe, a fixed compiled
loop timed at the start and the end: this machine is shared and its speed changes within
minutes, so only ratios measured in one run mean anything.

Works from a clean checkout: ``best.json`` comes from ``optimize --no-figures`` into a
temporary folder, and every output goes there too.
Usage: python scripts/bench_figures.py [--repeats N] [--fly-hours H]
"""

import argparse
import math
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

FIGURES = {  # the figures each command writes at least: a run that skipped one would be no benchmark
    "optimize": ["fig1_convergence.png", "fig2_energy.png", "fig3_trajectory.png", "fig4_distributions.png"],
    "simulate": ["fig1_convergence.png", "fig2_energy.png", "fig3_trajectory.png", "fig4_distributions.png"],
    "fly": [
        "fig1_convergence.png",
        "fig2_energy.png",
        "fig3_trajectory.png",
        "fig4_distributions.png",
        "fig5_compare.png",
    ],
}


@numba.njit(cache=True, parallel=True)
def _probe_loop(n, out):
    for p in numba.prange(out.size):
        s = 0.0
        for k in range(n):
            s += math.sin(k * 1e-3 + p) * math.exp(-k * 1e-7)
        out[p] = s


def machine_probe():
    """Seconds for a fixed compiled loop (64 x 2e5 sin + exp), median of 5, on all threads
    and on one (a quiet 2-core machine here: about 0.075 s and 0.15 s)."""
    out = np.empty(64)
    _probe_loop(10, out)  # compiled (or loaded from the cache) before timing
    threads = numba.get_num_threads()
    times = {}
    for n_threads in (threads, 1):
        numba.set_num_threads(n_threads)
        runs = []
        for _ in range(5):
            start = time.perf_counter()
            _probe_loop(200_000, out)
            runs.append(time.perf_counter() - start)
        times[n_threads] = statistics.median(runs)
    numba.set_num_threads(threads)
    return f"{times[threads]:.3f} s on {threads} threads, {times[1]:.3f} s on 1"


def run_command(argv, out_dir, figures):
    """Wall and CPU time [s] of one command in a fresh interpreter, writing into ``out_dir``;
    checks that it wrote its figures (or none with ``--no-figures``)."""
    cmd = [sys.executable, "-m", f"aether_fdm.{argv[0]}", *argv[1:], "--out", str(out_dir), "--quiet"]
    if not figures:
        cmd.append("--no-figures")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    result = subprocess.run(cmd, capture_output=True, text=True)
    wall_s = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if result.returncode not in (0, 3, 4):  # 3: aircraft lost, 4: not flyable; both still write everything
        sys.exit(f"{' '.join(cmd)} failed ({result.returncode}):\n{result.stderr}")
    written = sorted(p.name for p in Path(out_dir).glob("*.png"))
    if (figures and not set(FIGURES[argv[0]]) <= set(written)) or (not figures and written):
        sys.exit(f"{' '.join(cmd)} wrote figures {written}, expected {FIGURES[argv[0]] if figures else 'none'}")
    return wall_s, cpu_s


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3, help="timed rounds (default 3)")
    parser.add_argument("--fly-hours", type=float, default=2.0, help="length of the 6-DoF flight [h] (default 2)")
    args = parser.parse_args()

    print(f"aether_fdm figure benchmark; {numba.get_num_threads()} threads; machine probe {machine_probe()}")
    with tempfile.TemporaryDirectory(prefix="bench-figures-") as tmp:
        tmp = Path(tmp)
        run_command(["optimize"], tmp / "plan", figures=False)
        best = str(tmp / "plan" / "best.json")
        commands = {
            "optimize": ["optimize"],
            "simulate": ["simulate", "--schedule", best],
            "fly": ["fly", "--schedule", best, "--hours", f"{args.fly_hours:g}"],
        }
        times = {(name, figures): [] for name in commands for figures in (True, False)}
        count = 0

        def timed(name, figures):
            nonlocal count
            count += 1
            return run_command(commands[name], tmp / f"run{count}", figures)

        for name in commands:  # warm-up, untimed
            for figures in (True, False):
                timed(name, figures)
        for r in range(args.repeats):
            for name in commands:
                for figures in (True, False) if r % 2 == 0 else (False, True):
                    times[name, figures].append(timed(name, figures))

    print(f"median of {args.repeats} interleaved runs after one warm-up each, the whole command [s]")
    for k, what in enumerate(("wall time", "CPU time (user + system)")):
        print(f"  {what:<44} {'figures':>8} {'--no-figures':>13} {'ratio':>6}")
        for name, argv in commands.items():
            label = " ".join(argv).replace(best, "best.json")
            runs = {f: [t[k] for t in times[name, f]] for f in (True, False)}
            with_s, without_s = (statistics.median(runs[f]) for f in (True, False))
            spread = ", ".join(
                f"{'figures' if f else 'none'} {min(runs[f]):.2f}-{max(runs[f]):.2f}" for f in (True, False)
            )
            print(f"    {label:<42} {with_s:8.2f} {without_s:13.2f} {with_s / without_s:6.2f}   (range: {spread})")
    print(f"machine probe at the end: {machine_probe()}")


if __name__ == "__main__":
    main()

"""Planner benchmark: simulator throughput, optimisation time and quality against peers.

Prints, in one run:
  (a) compiled swarm simulator throughput [particle-steps/s], 64 particles, 1-min steps,
      on all cores and on one core;
  (b) the same swarm flown by a straightforward per-particle Python loop, and the ratio;
  (c) wall time of the default optimisation and of the whole default command;
  (d) best seed-scenario cost at an equal budget of evaluations for this planner, a plain
      PSO (same update rule, random start, no refinement), pyswarms' GlobalBestPSO and
      scipy's differential_evolution: median over 5 seeds;
  (e) weather: the ensemble kernel's throughput per trajectory-step (48 particles x 16
      members) against the single-member kernel, a gridded wind against the analytic one,
      and the default robust optimisation (48 x 16, cvar:0.9) beside the nominal one;
  (f) replanning: one replanning step (warm start, 24 h horizon at 1-minute steps, the
      default swarm and the replanning budget) on the seed and zephyr-class scenarios;
  (g) patterns: the kernel's throughput per trajectory-step flying orbits and sun-aligned
      racetracks against the document's schedules on the same scenario (the format-1 path is
      the release's kernel), and, with --baseline DIR (a checkout of the release, e.g. `git
      worktree add /tmp/release 49eca01`), the default zephyr-class optimize command of this
      checkout against the release's, interleaved, wall and CPU time.
Needs the bench extra: pip install ".[bench]".
Usage: python scripts/bench_planner.py [--quick] [--only a,b,c,d,e,f,g] [--baseline DIR]
"""

import argparse
import logging
import math
import statistics
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

from aether_fdm.evaluation.metrics import compute_metrics
from aether_fdm.io.scenario import load_scenario
from aether_fdm.physics.aerodynamics import flight_power
from aether_fdm.physics.atmosphere import density_scalar
from aether_fdm.physics.battery import battery_step
from aether_fdm.physics.solar import solar_power_w
from aether_fdm.planning import kinematics as kin
from aether_fdm.planning import trajectory as tr
from aether_fdm.planning.guidance import guidance
from aether_fdm.planning.planner import initial_swarm, optimize_schedule, search_box, swarm_cost, upwind_schedule
from aether_fdm.planning.pso import PSOOptions, minimize, project
from aether_fdm.winds.fields import wind_velocity


@numba.njit(cache=True, parallel=True)
def _probe_loop(n, out):
    for p in numba.prange(out.size):
        s = 0.0
        for k in range(n):
            s += math.sin(k * 1e-3 + p) * math.exp(-k * 1e-7)
        out[p] = s


def machine_probe():
    """Seconds for a fixed compiled loop (64 x 2e5 sin + exp) on all threads and on one:
    shared machines change speed, and this says how fast this one was during the run (a
    quiet 2-core machine here: about 0.075 s and 0.146 s)."""
    out = np.empty(64)
    _probe_loop(10, out)
    threads = numba.get_num_threads()
    t_all = median_time(lambda: _probe_loop(200_000, out), 5)
    numba.set_num_threads(1)
    t_one = median_time(lambda: _probe_loop(200_000, out), 5)
    numba.set_num_threads(threads)
    return f"{t_all:.3f} s on {threads} threads, {t_one:.3f} s on 1"


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def python_loop(scenario, controls, segment_h):
    """The obvious implementation: one particle at a time, one step at a time, in Python,
    calling the package's physics as plain Python (``.py_func``, no compilation)."""
    dens, power, sun, bat, guide, wind = (
        f.py_func for f in (density_scalar, flight_power, solar_power_w, battery_step, guidance, wind_velocity)
    )
    st, b, m = scenario.station, scenario.battery, scenario.mission
    n_steps = kin.step_count(controls.shape[1] * segment_h, m.time_step_s)
    dt_s = controls.shape[1] * segment_h * 3600.0 / n_steps
    results = []
    for c in controls:
        x, y, z, e = 0.0, 0.0, st.initial_altitude_m, b.initial_soc * b.capacity_wh
        dist_int, side = 0.0, 0.0
        for k in range(n_steps):
            t_h = m.start_time_h + k * dt_s / 3600.0
            seg = min(int(k * dt_s / (segment_h * 3600.0)), len(c) - 1)
            v, psi, theta, _, _, side = guide(scenario.guidance, c[seg, 0], c[seg, 1], c[seg, 2], x, y, z, side)
            w = scenario.weather.forecast
            w_n, w_e = wind(w.kind, w.params, w.axes, w.grid, x, y, z, t_h)
            out_w = power(scenario.airframe, dens(z), v, theta)[4]
            e = bat(b, e, sun(scenario.sun, t_h), out_w, dt_s / 3600.0)[0]
            dist_int += math.hypot(x, y) * dt_s
            x += (v * math.cos(theta) * math.cos(psi) + w_n) * dt_s
            y += (v * math.cos(theta) * math.sin(psi) + w_e) * dt_s
            z += v * math.sin(theta) * dt_s
        results.append((x, y, z, e, dist_int))
    return results


def swarms(scenario):
    """64-particle swarms: the optimiser's own initial swarm, and two extremes. Steps cost
    more when guidance is active and the aircraft climbs (trigonometry, density per step)."""
    rng = np.random.default_rng(0)
    lower, upper, circular = search_box(scenario, 12)
    uniform = lower + rng.random((64, lower.size)) * (upper - lower)
    initial = uniform.copy()
    guided = initial_swarm(scenario, 12, rng)
    initial[: len(guided)] = project(guided, lower, upper, circular)
    base = upwind_schedule(scenario).controls().ravel()
    return {
        "optimiser's initial swarm (half near upwind, half uniform)": initial.reshape(64, 12, 3),
        "uniform in the box (guidance and altitude hold busy)": uniform.reshape(64, 12, 3),
        "64 copies of the upwind schedule (level, no guidance)": np.tile(base, (64, 1)).reshape(64, 12, 3),
    }


def bench_simulator(scenario, repeats):
    steps = 64 * kin.step_count(24.0, scenario.mission.time_step_s)
    threads = numba.get_num_threads()
    print(f"(a) compiled swarm simulator, 64 particles x 1440 one-minute steps, particle-steps/s (median of {repeats})")
    rates = {}
    for name, controls in swarms(scenario).items():
        kin.fly_swarm(scenario, controls, 2.0)  # compile / load cache
        t_all = median_time(lambda c=controls: kin.fly_swarm(scenario, c, 2.0), repeats)
        numba.set_num_threads(1)
        t_one = median_time(lambda c=controls: kin.fly_swarm(scenario, c, 2.0), repeats)
        numba.set_num_threads(threads)
        rates[name] = (steps / t_all, steps / t_one, controls)
        print(
            f"    {name:<58s} {threads} threads {steps / t_all / 1e6:6.1f} M/s, 1 thread {steps / t_one / 1e6:6.1f} M/s"
        )
    name = next(iter(rates))
    rate_all, rate_one, controls = rates[name]
    n_py = 4
    t_py = median_time(lambda: python_loop(scenario, controls[:n_py], 2.0), 3)
    # the plain loop is the same model: check it lands where the compiled one does
    _, traj = kin.fly_swarm(scenario, controls[:n_py], 2.0, record=True)
    for p, (x, _, _, e, _) in enumerate(python_loop(scenario, controls[:n_py], 2.0)):
        assert abs(x - traj[p, -1, tr.C_X]) < 1e-6 and abs(e - traj[p, -1, tr.C_ENERGY]) < 1e-6
    rate_py = n_py * steps / 64 / t_py
    print(
        f"(b) per-particle Python loop (same physics, interpreted), first {n_py} particles of the "
        "initial swarm, median of 3"
    )
    print(
        f"    {rate_py / 1e3:8.1f} k particle-steps/s   compiled/Python = {rate_all / rate_py:,.0f}x "
        f"({rate_one / rate_py:,.0f}x on one thread)"
    )


def bench_optimisation(scenario, seeds):
    times, plans = [], []
    optimize_schedule(scenario, seed=0)  # warm
    for s in seeds:
        plan = optimize_schedule(scenario, seed=s)
        times.append(plan.wall_s)
        plans.append(plan)
    o = scenario.optimizer
    print(
        f"(c) default optimisation ({o.n_particles} particles x {o.n_iterations} iterations + {o.refine_rounds} "
        f"refinement rounds, {plans[0].nfev} schedules x 1440 steps)"
    )
    print(
        f"    optimisation wall time: median {statistics.median(times):.3f} s over seeds {list(seeds)} "
        f"(min {min(times):.3f}, max {max(times):.3f}); "
        f"{plans[0].nfev * 1440 / statistics.median(times) / 1e6:.1f} M particle-steps/s including the PSO"
    )
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "aether_fdm.optimize", "--quiet", "--force", "--out", tmp]
        subprocess.run(cmd, check=True)  # warm caches
        walls = []
        for _ in range(3):
            t = time.perf_counter()
            subprocess.run(cmd, check=True)
            walls.append(time.perf_counter() - t)
    print(
        "    whole command `python -m aether_fdm.optimize` (figures included): median "
        f"{statistics.median(walls):.2f} s of 3"
    )
    return plans


def bench_quality(scenario, plans, seeds):
    budget = plans[0].nfev
    seg_h = scenario.segment_h
    lower, upper, circular = search_box(scenario, scenario.mission.n_segments)
    cost = swarm_cost(scenario, seg_h)
    o = scenario.optimizer
    rows = {"this planner (PSO + physics start + compass search)": [p.fun for p in plans]}
    avg_km = [compute_metrics(scenario, kin.simulate_schedule(scenario, p.schedule))["avg_distance_km"] for p in plans]
    feasible = [compute_metrics(scenario, kin.simulate_schedule(scenario, p.schedule)) for p in plans]
    feasible = [m["battery_ok"] and m["altitude_ok"] and m["station_ok"] for m in feasible]
    n_plain_it = budget // o.n_particles - 1
    plain = [
        minimize(
            cost, lower, upper, PSOOptions(o.n_particles, n_plain_it), np.random.default_rng(s), circular=circular
        ).fun
        for s in seeds
    ]
    rows["plain PSO (document's rule, random start, same budget)"] = plain
    try:
        import pyswarms

        logging.getLogger("pyswarms").setLevel(logging.ERROR)
        ps = []
        for s in seeds:
            np.random.seed(s)  # noqa: NPY002 (pyswarms draws from numpy's global generator)
            opt = pyswarms.single.GlobalBestPSO(
                o.n_particles, lower.size, {"w": 0.5, "c1": 1.5, "c2": 1.5}, bounds=(lower, upper)
            )
            ps.append(opt.optimize(cost, n_plain_it + 1, verbose=False)[0])
        rows["pyswarms GlobalBestPSO (w 0.5, c1 c2 1.5)"] = ps
    except ImportError:
        print("    pyswarms not installed (pip install '.[bench]'): skipped")
    from scipy.optimize import differential_evolution

    popsize = 2  # population = 2 x 36 = 72
    maxiter = budget // (popsize * lower.size) - 1
    de = []
    for s in seeds:
        res = differential_evolution(
            lambda x: cost(np.atleast_2d(x.T)),
            list(zip(lower, upper)),
            popsize=popsize,
            maxiter=maxiter,
            seed=s,
            polish=False,
            vectorized=True,
            updating="deferred",
            tol=0,
        )
        de.append(res.fun)
    rows["scipy differential_evolution (polish off)"] = de
    print(f"(d) best seed-scenario cost at an equal budget of {budget} evaluations, median over seeds {list(seeds)}")
    for name, values in rows.items():
        print(f"    {name:<56s} median {statistics.median(values):14.4f}   ({', '.join(f'{v:.4g}' for v in values)})")
    print(
        f"    this planner: average distance median {statistics.median(avg_km):.3f} km "
        f"({', '.join(f'{v:.3f}' for v in avg_km)}), every constraint met in {sum(feasible)} of {len(feasible)} runs"
    )


def bench_weather(repeats, seeds):
    """(e): the ensemble kernel, gridded winds and the robust optimisation."""
    sc = load_scenario("seed").with_wind(error_model="lead-time")
    weather = sc.weather
    rng = np.random.default_rng(0)
    lower, upper, circular = search_box(sc, 12)
    x = lower + rng.random((48, lower.size)) * (upper - lower)
    guided = initial_swarm(sc, 12, rng)
    x[: len(guided)] = project(guided, lower, upper, circular)
    controls = x.reshape(48, 12, 3)
    steps = kin.step_count(24.0, sc.mission.time_step_s) + 1
    cases = {
        "analytic forecast, 1 member": weather.forecast,
        "gridded truth, 1 member": weather.truth(0),
        "gridded ensemble, 16 members": weather.ensemble(16),
    }
    rates = {}
    for name, wind in cases.items():
        kin.fly_swarm(sc, controls, 2.0, wind=wind)
        t = median_time(lambda w=wind: kin.fly_swarm(sc, controls, 2.0, wind=w), repeats)
        rates[name] = 48 * getattr(wind, "size", 1) * steps / t
    print(f"(e) weather: the optimiser's initial swarm (48 particles) x 1441 steps, median of {repeats}")
    for name, rate in rates.items():
        print(f"    {name:<32s} {rate / 1e6:6.1f} M trajectory-steps/s")
    a, g, e = rates.values()
    print(f"    gridded / analytic cost per step {a / g:.2f}x; ensemble / single-member throughput {e / a:.2f}x")
    walls = {"nominal (1 member)": [], "robust (16 members, cvar:0.9)": []}
    for seed in seeds:
        for name, members in zip(walls, (1, 16)):
            t = time.perf_counter()
            optimize_schedule(sc, seed=seed, members=members, risk="cvar:0.9")
            walls[name].append(time.perf_counter() - t)
    for name, w in walls.items():
        print(f"    default optimisation, {name:<30s} median {statistics.median(w):6.2f} s over seeds {list(seeds)}")
    nom, rob = (statistics.median(w) for w in walls.values())
    print(f"    robust / nominal wall time {rob / nom:.1f}x (16x the trajectories)")


def bench_replanning(repeats):
    """(f): one replanning step, as a flight makes it at 01:00 with a 24 h horizon."""
    from aether_fdm.planning.control import Replanner

    print(f"(f) one replanning step: warm start, 24 h horizon, 1-minute steps, median of {repeats}")
    for name in ("seed", "zephyr-class"):
        sc = load_scenario(name).with_options(hours=25.0)
        plan = optimize_schedule(sc, seed=0)
        rp = Replanner(sc, plan.schedule, 1.0, 24.0)
        traj = kin.simulate_schedule(sc, plan.schedule)
        k = 60  # the state at 01:00 as the fixed plan reaches it
        state = tr.FlightState(traj.time_h[k], traj.x_m[k], traj.y_m[k], traj.altitude_m[k], traj.energy_wh[k])
        walls = []
        for _ in range(repeats):
            rp.next_s = 3600.0
            walls.append(rp.replan(3600.0, state).wall_s)
        o = sc.optimizer
        print(
            f"    {name:<14s} {sc.mission.n_segments} segments: median {statistics.median(walls):.3f} s "
            f"(min {min(walls):.3f}, max {max(walls):.3f}); {o.n_particles} particles x {o.replan_iterations} "
            f"iterations + {o.replan_refine_rounds} refinement rounds"
        )


def bench_patterns(repeats, baseline=None):
    """(g): pattern rows against format-1 rows in the kernel; the zephyr-class command against a release's."""
    from aether_fdm.planning import guidance as gd
    from aether_fdm.planning.planner import ENERGY_VARS, energy_box, energy_rows

    sc = load_scenario("zephyr-class")
    rng = np.random.default_rng(0)
    n_p, n_seg = 64, 24
    steps = n_p * kin.step_count(24.0, sc.mission.time_step_s)
    document = np.stack([rng.uniform(22, 30, (n_p, n_seg)), rng.uniform(0, 2 * np.pi, (n_p, n_seg)),
                         rng.uniform(-0.05, 0.05, (n_p, n_seg))], axis=-1)  # fmt: skip
    lower, upper, _ = energy_box(sc, n_seg)
    x = lower + rng.random((n_p, lower.size)) * (upper - lower)
    x[:, 3::ENERGY_VARS] = 0.0  # targets, not the gravity rule
    x[:, 2::ENERGY_VARS] = 1.0  # ratio 1: an orbit
    x[:, 4::ENERGY_VARS] = 0.0  # no sun climb
    x[:, 5::ENERGY_VARS] = sc.station.orbit_radius_m  # the operator's 3 km
    orbits = energy_rows(sc, x)
    x[:, 2::ENERGY_VARS] = rng.uniform(1.1, 1.6, (n_p, n_seg))
    racetracks = energy_rows(sc, x)
    gravity = orbits.copy()
    gravity[..., gd.K_ALTITUDE] = gd.GRAVITY
    print(f"(g) patterns: zephyr-class, 64 trajectories x 1440 one-minute steps, median of {repeats}, all threads")
    rates = {}
    for name, c in (("document's schedules (format 1)", document), ("3 km orbits, random targets", orbits),
                    ("sun-aligned racetracks", racetracks), ("orbits, the gravity rule", gravity)):  # fmt: skip
        kin.fly_swarm(sc, c, 1.0)
        rates[name] = steps / median_time(lambda c=c: kin.fly_swarm(sc, c, 1.0), repeats)
    base = rates["document's schedules (format 1)"]
    for name, rate in rates.items():
        print(f"    {name:<34s} {rate / 1e6:6.2f} M trajectory-steps/s  ({rate / base:.2f}x format 1)")
    if baseline is None:
        return
    import os
    import resource

    def command(env_path):
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "aether_fdm.optimize", "--scenario", "zephyr-class", "--quiet", "--out", tmp]
            env = {**os.environ, "PYTHONPATH": env_path} if env_path else None
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run(cmd, check=True, env=env, cwd=env_path or None)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            return time.perf_counter() - t, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)

    command(None), command(baseline)  # warm both caches
    this, release = [], []
    for _ in range(repeats):
        this.append(command(None))
        release.append(command(baseline))
    med = lambda v, i: statistics.median(x[i] for x in v)  # noqa: E731
    print(
        f"    optimize --scenario zephyr-class (figures included), median of {repeats} interleaved: this "
        f"{med(this, 0):.2f} s wall / {med(this, 1):.2f} s CPU, release {med(release, 0):.2f} s / "
        f"{med(release, 1):.2f} s: ratio {med(this, 0) / med(release, 0):.2f}x wall, "
        f"{med(this, 1) / med(release, 1):.2f}x CPU"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and seeds (a smoke run)")
    ap.add_argument("--only", default="a,b,c,d,e,f,g", help="the sections to run, e.g. e,f")
    ap.add_argument("--baseline", help="a checkout of the release to compare the zephyr-class command with (g)")
    args = ap.parse_args()
    only = set(args.only.split(","))
    scenario = load_scenario("seed")
    seeds = range(2) if args.quick else range(5)
    print(
        f"aether_fdm planner benchmark; numba {numba.__version__}, {numba.config.NUMBA_NUM_THREADS} cores; "
        f"machine probe {machine_probe()}"
    )
    if only & {"a", "b"}:
        bench_simulator(scenario, 5 if args.quick else 30)
    if only & {"c", "d"}:
        plans = bench_optimisation(scenario, seeds)
        if "d" in only:
            bench_quality(scenario, plans, seeds)
    if "e" in only:
        bench_weather(5 if args.quick else 15, range(1) if args.quick else range(3))
    if "f" in only:
        bench_replanning(3 if args.quick else 7)
    if "g" in only:
        bench_patterns(3 if args.quick else 9, args.baseline)
    print(f"machine probe at the end: {machine_probe()}")


if __name__ == "__main__":
    main()

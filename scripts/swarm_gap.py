"""Which freedom pays: the swarm's plan and the collocation's trajectory, traded part for part.

On the periodic day of ``scripts/collocation_day.py`` (noon, full battery, at the floor;
kinematic, no forecast error), flies in the kernel:

- the swarm's plan (``--seed``) and the collocation's schedule (``--collocation``, a file
  that ``collocation_day.py --json`` wrote: one-minute heading segments);
- **swarm's track, collocation's profile**: the swarm's patterns, minute by minute, with
  the airspeed and altitude targets of the collocation's schedule (no sun climb, one airspeed
  on both legs): what the collocation's vertical and speed profile is worth on the swarm's
  track;
- **collocation's track, swarm's profile**: the collocation's headings with the airspeed
  and altitude the swarm's plan flew each minute: what its track is worth;
- **collocation, its profile held per --hold minutes**: its headings, its airspeed and
  altitude targets averaged over blocks of that many minutes: whether the minute scale of
  the profile pays.

Then when the collocation gets ahead (each flight's minimum and first light, the energy
difference around the minimum). Each line gives minimum SoC and total energy at the end, and the difference from the
collocation's schedule.

    python scripts/swarm_gap.py --collocation /tmp/col/collocation-orbit.json
    python scripts/swarm_gap.py --collocation /tmp/col40/collocation-gravity.json --latitude 40 --day-of-year 120
"""

import argparse
import time

import numpy as np
from collocation_day import NOON_FULL, line

import aether_fdm as ae
from aether_fdm.planning import guidance as gd
from aether_fdm.planning import trajectory as tr
from aether_fdm.planning.schedule import PatternSchedule, load_schedule

MINUTE_H = 1.0 / 60.0


def minute_rows(schedule, n_minutes):
    """(n_minutes, N_COMMAND) a pattern schedule's command rows, one per minute of its grid."""
    per_cell = int(round(schedule.segment_h / MINUTE_H))
    if abs(per_cell * MINUTE_H - schedule.segment_h) > 1e-9:
        raise ValueError(f"a segment of {schedule.segment_h} h is not a whole number of minutes")
    return np.repeat(schedule.controls(), per_cell, axis=0)[:n_minutes].copy()


def flown(traj, name):
    return np.asarray(traj.data[:, tr.CHANNELS.index(name)], dtype=float)


def where(col_traj, swarm_traj, every_h=0.25):
    """When the collocation's energy gets ahead: each flight's minimum and first light, and the
    collocation's energy less the swarm's every ``every_h`` from 3 h before the later minimum
    to 1 h after it."""
    day = lambda t: t % 24.0  # noqa: E731
    for name, traj in (("collocation", col_traj), ("swarm", swarm_traj)):
        t, soc, solar = flown(traj, "time_h"), flown(traj, "soc"), flown(traj, "solar_w")
        i = int(np.argmin(soc))
        lit = np.flatnonzero((solar > 0.0) & (t > t[i] - 6.0))  # after the night's middle
        first = t[lit[0]] if lit.size else t[i]
        lit = f"panels lit again from {day(first):5.2f} h"
        print(f"  {name:<12s} minimum SoC {100 * soc[i]:.2f} % at {day(t[i]):5.2f} h; {lit}")
    t = flown(col_traj, "time_h")
    diff = flown(col_traj, "energy_wh") - flown(swarm_traj, "energy_wh")
    hours = np.arange(np.ceil(t[0]), t[-1] + 1e-9, 1.0)
    cells = [f"{day(h):02.0f}h {diff[int(np.searchsorted(t, h))]:+.0f}" for h in hours]
    print("  E collocation - swarm [Wh] by the hour:")
    for k in range(0, len(cells), 8):
        print("    " + ", ".join(cells[k : k + 8]))
    t_min = max(t[int(np.argmin(flown(tr_, "soc")))] for tr_ in (col_traj, swarm_traj))
    print("  h      E collocation - swarm [Wh]   solar [W] col / swarm   out [W] col / swarm")
    for h in np.arange(t_min - 3.0, t_min + 1.0 + 1e-9, every_h):
        i = int(np.searchsorted(t, h))
        d = [flown(tr_, k)[i] for tr_ in (col_traj, swarm_traj) for k in ("energy_wh", "solar_w", "out_w")]
        print(f"  {day(t[i]):5.2f}  {d[0] - d[3]:+8.0f}                     {d[1]:5.0f} / {d[4]:5.0f}           "
              f"{d[2]:5.0f} / {d[5]:5.0f}")  # fmt: skip


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--collocation", required=True, help="the collocation's schedule (collocation_day.py --json)")
    p.add_argument("--scenario", default="zephyr-class")
    p.add_argument("--seed", type=int, default=2, help="the swarm's seed")
    p.add_argument("--hold", type=int, nargs="+", default=[15, 60], help="minutes the profile is held for")
    p.add_argument("--latitude", type=float, help="station latitude [deg]")
    p.add_argument("--day-of-year", type=int)
    args = p.parse_args()
    sc = ae.load_scenario(args.scenario, NOON_FULL).with_options(day_of_year=args.day_of_year,
                                                                 latitude_deg=args.latitude)  # fmt: skip
    measure = lambda schedule: ae.compute_metrics(sc, ae.simulate_schedule(sc, schedule))  # noqa: E731
    start_h = sc.mission.start_time_h
    col = load_schedule(args.collocation, sc)
    n = col.n_segments
    t0 = time.perf_counter()
    swarm = ae.optimize_schedule(sc, seed=args.seed).schedule
    print(f"{sc.name} periodic day, day {sc.sun.day_of_year:g}, latitude {sc.station.latitude_deg:g} deg; "
          f"the swarm's seed {args.seed} planned in {time.perf_counter() - t0:.1f} s")  # fmt: skip
    ref = measure(col)

    def show(name, m):
        d_soc = m["min_soc_pct"] - ref["min_soc_pct"]
        d_e = 1e3 * (m["final_total_energy_kwh"] - ref["final_total_energy_kwh"])
        print(line(name, m, f"   {d_soc:+6.2f} pp, {d_e:+6.1f} Wh against the collocation"))

    show("collocation", ref)
    show("swarm", measure(swarm))

    col_rows = col.controls()
    swarm_traj = ae.simulate_schedule(sc, swarm)
    where(ae.simulate_schedule(sc, col), swarm_traj)
    # the swarm's flight sampled at the end of each minute (the kernel records every step)
    t_h = flown(swarm_traj, "time_h")
    ends = start_h + MINUTE_H * np.arange(1, n + 1)
    at = lambda name: np.interp(ends, t_h, flown(swarm_traj, name))  # noqa: E731
    mid = lambda name: np.interp(ends - 0.5 * MINUTE_H, t_h, flown(swarm_traj, name))  # noqa: E731

    hybrid = minute_rows(swarm, n)
    hybrid[:, gd.K_AIRSPEED] = col_rows[:, gd.K_AIRSPEED]
    hybrid[:, gd.K_ALTITUDE] = col_rows[:, gd.K_ALTITUDE]
    hybrid[:, gd.K_SUN_CLIMB] = 0.0
    hybrid[:, gd.K_AIRSPEED_TOWARD] = 0.0
    show("swarm's track, collocation's profile", measure(PatternSchedule(MINUTE_H, hybrid, start_h)))

    rows = col_rows.copy()
    rows[:, gd.K_AIRSPEED] = mid("airspeed_mps")
    rows[:, gd.K_ALTITUDE] = at("altitude_m")
    show("collocation's track, swarm's profile", measure(PatternSchedule(MINUTE_H, rows, start_h)))

    for hold in args.hold:
        rows = col_rows.copy()
        for b in np.array_split(np.arange(n), int(np.ceil(n / hold))):
            rows[b, gd.K_AIRSPEED] = rows[b, gd.K_AIRSPEED].mean()
            rows[b, gd.K_ALTITUDE] = rows[b[-1], gd.K_ALTITUDE]
        show(f"collocation, profile per {hold} min", measure(PatternSchedule(MINUTE_H, rows, start_h)))


if __name__ == "__main__":
    main()

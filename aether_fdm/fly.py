"""``python -m aether_fdm.fly``: fly a schedule in JSBSim's 6-DoF dynamics and compare it with the plan."""

import argparse
import math
import sys

from .cli import Parser, add_common, default_out, nonnegative_int, run, summary_table, write_outputs
from .compare import compare_flights
from .kinematics import simulate_schedule
from .metrics import compute_metrics
from .scenario import load_scenario, shipped_scenarios
from .schedule import read_schedule_document, schedule_from_dict
from .storage import json_text

EXIT_LOST = 3
EXAMPLES = """
examples:
  python -m aether_fdm.fly --schedule runs/s3/best.json
  python -m aether_fdm.fly --schedule best.json --hours 2 --out runs/fly2h
  python -m aether_fdm.fly --schedule best.json --rate-hz 60 --turbulence 6 --seed 4

the scenario is --scenario, else the schedule's "scenario" key when it names a shipped
scenario, else seed. writes metrics.json, trajectory.csv (every --csv-interval s), the
four figures, compare.json and fig5_compare.png (6-DoF vs the kinematic replay).
exit status: 0 flown to the end, 3 aircraft lost before the end (all data up to then is
written), 2 bad input or a start that cannot be trimmed (nothing written).
"""


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def parser():
    p = Parser(
        prog="python -m aether_fdm.fly",
        description="Fly a schedule in the JSBSim 6-DoF model through the planner's guidance layer, "
        "in the same wind and energy model, and compare it with the kinematic replay.",
        epilog=EXAMPLES,
        formatter_class=lambda prog: argparse.RawDescriptionHelpFormatter(prog, max_help_position=32),
    )
    p.add_argument("--schedule", required=True, metavar="FILE", help="schedule JSON (aether-schedule/1)")
    add_common(p)
    p.add_argument("--hours", type=positive_float, help="flight length [h] (default: the schedule's horizon)")
    p.add_argument("--rate-hz", type=positive_float, help="JSBSim physics rate [Hz] (default: the scenario's, 30)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="JSBSim random seed, for turbulence (default: 0)")
    p.add_argument("--turbulence", type=nonnegative_int, default=0, choices=range(8), metavar="0-7",
                   help="MIL-F-8785C Dryden turbulence severity (default: 0, off)")  # fmt: skip
    p.add_argument("--open-loop", action="store_true", help="fly the commands without the guidance layer")
    p.add_argument("--csv-interval", type=positive_float, default=10.0, metavar="S",
                   help="seconds between trajectory.csv rows (default: 10; metrics use every guidance tick)")  # fmt: skip
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    doc = read_schedule_document(args.schedule)
    named = doc.get("scenario") if isinstance(doc, dict) else None
    scenario = load_scenario(args.scenario or (named if named in shipped_scenarios() else "seed"))
    schedule = schedule_from_dict(doc, args.schedule, scenario)
    if args.hours is not None and args.hours > 24 * 31:
        from .errors import InputError

        raise InputError(f"--hours: {args.hours:g} h is longer than the 744 h limit")
    if args.rate_hz is not None and not 10 <= args.rate_hz <= 1000:
        from .errors import InputError

        raise InputError(f"--rate-hz: {args.rate_hz:g} Hz is outside 10-1000 Hz")
    out_dir = args.out or default_out(scenario.name, "fly")
    from .flight import fdm_metrics, fly_schedule
    from .storage import check_output_dir

    names = ["metrics.json", "trajectory.csv", "compare.json"]
    check_output_dir(out_dir, names, args.force)
    closed_loop = False if args.open_loop else None
    bar = None
    hours = schedule.duration_h if args.hours is None else args.hours
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=round(hours * 3600), desc="flying", unit="sim-s", unit_scale=True, file=sys.stderr,
                   dynamic_ncols=True, disable=None)  # fmt: skip

    def progress(sim_s, wall_s):
        if bar is not None:
            bar.update(round(sim_s) - bar.n)
            bar.set_postfix_str(f"t {sim_s / 3600:5.2f} h, {sim_s / max(wall_s, 1e-9):.0f}x real time")

    try:
        flight = fly_schedule(scenario, schedule, hours=args.hours, rate_hz=args.rate_hz, closed_loop=closed_loop,
                              seed=args.seed, turbulence=args.turbulence, progress=progress)  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    traj = flight.trajectory
    metrics = compute_metrics(scenario, traj)
    extra = fdm_metrics(scenario, flight)
    kinematic = simulate_schedule(scenario, schedule, closed_loop=traj.closed_loop, hours=hours)
    kin_metrics = compute_metrics(scenario, kinematic)
    report, series = compare_flights(scenario, kinematic, flight, kin_metrics, metrics)
    out_metrics = {"scenario": scenario.name, "scenario_source": scenario.source, "schedule": str(args.schedule),
                   "model": "6-DoF JSBSim " + scenario.fdm.aircraft, **metrics, **extra,
                   "run": {"wall_s": flight.wall_s, "real_time_factor": flight.real_time_factor}}  # fmt: skip

    def comparison_figure():
        from .plots import plot_comparison

        return {"fig5_compare.png": plot_comparison(scenario, report, series)}

    every = max(1, int(round(args.csv_interval / traj.dt_s)))
    out = write_outputs(out_dir, args.force, {"compare.json": json_text(report)}, scenario, traj, out_metrics,
                        schedule=schedule, figures=not args.no_figures, extra_figures=comparison_figure,
                        csv_every=every)  # fmt: skip
    if not args.quiet:
        loop = "closed loop (guidance on)" if traj.closed_loop else "open loop"
        print(f"Aether 6-DoF flight: {args.schedule} on {scenario.name}, {flight.flown_h:.2f} of {hours:g} h, {loop}, "
              f"{flight.rate_hz:g} Hz physics: {flight.wall_s:.1f} s wall, {flight.real_time_factor:.0f}x real time")  # fmt: skip
        print(summary_table(scenario, metrics))
        print(f"  6-DoF                  min airspeed margin over stall {extra['min_airspeed_margin_pct']:.1f} %, "
              f"max bank {extra['max_bank_deg']:.1f} deg, {extra['stall_events']} stall events; "
              f"stall protection {extra['stall_protection_pct']:.0f} %, power limit {extra['power_limit_pct']:.0f} % of the time")  # fmt: skip
        m = report["metrics"]
        print(f"  vs kinematic           avg distance {m['avg_distance_km']['fdm']:.2f} vs {m['avg_distance_km']['kinematic']:.2f} km, "
              f"TWR50 {m['time_in_station_pct']['fdm']:.1f} vs {m['time_in_station_pct']['kinematic']:.1f} %, "
              f"min SoC {m['min_soc_pct']['fdm']:.1f} vs {m['min_soc_pct']['kinematic']:.1f} %, "
              f"separation max {report['differences']['separation_km']['max_abs']:.1f} km")  # fmt: skip
        for seg in report["stall_protected_segments"]:
            print(f"  segment {seg['segment']:2d}: commanded airspeed below the stall floor for "
                  f"{seg['stall_protection_pct']:.0f} % of it (stall protection held the floor)")
        for e in extra["events"]:
            if e["ends_flight"]:
                print(f"  LOST at {e['time_h']:.3f} h: {e['detail']}")
        print(f"wrote {out}/")
    return EXIT_LOST if flight.lost else 0


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

"""``python -m aether_fdm.fly``: fly a schedule in JSBSim's 6-DoF dynamics and compare it with the plan."""

import signal
import sys
from typing import NamedTuple

from .evaluation.endurance import day_rows, days_csv_text, endurance_metrics, first_failure
from .evaluation.metrics import compute_metrics
from .evaluation.truths import rule_report
from .io.cli import (
    add_common,
    add_length_options,
    add_mavlink_options,
    add_replan_options,
    add_schedule_options,
    add_weather_options,
    apply_weather_options,
    default_out,
    flight_mission,
    flown_label,
    make_parser,
    make_replanner,
    mavlink_settings,
    nonnegative_int,
    positive_float,
    replanning_report,
    replans,
    run,
    schedule_document,
    schedule_inputs,
    turbulence_option,
)
from .io.files import json_text
from .io.outputs import write_outputs
from .io.report import (
    endurance_line,
    expected_line,
    mavlink_summary,
    replanning_line,
    rule_line,
    sixdof_lines,
    summary_table,
    verdict_table,
)
from .planning.kinematics import simulate_schedule
from .planning.schedule import repeated, wind_record
from .planning.trajectory import LONG_FLIGHT_H, LONG_RECORD_S
from .winds.turbulence import Turbulence

EXIT_LOST = 3
EXAMPLES = """
examples:
  python -m aether_fdm.fly --schedule runs/s3/best.json
  python -m aether_fdm.fly --schedule best.json --hours 2 --out runs/fly2h
  python -m aether_fdm.fly --schedule best.json --rate-hz 60 --turbulence layers --seed 4
  python -m aether_fdm.fly --schedule best.json --mavlink udpout:127.0.0.1:14550 --speed 60
  python -m aether_fdm.fly --schedule best.json --mavlink udpout:127.0.0.1:14550 --signing-key gcs.key
  python -m aether_fdm.fly --schedule best.json --truth-seed 3 --replan-every 1h --horizon 24h
  python -m aether_fdm.fly --controller orbit --scenario zephyr-class --hours 2   # the operator's rule
  python -m aether_fdm.fly --schedule best.json --days 7 --replan-every 1h   # a week, to its first failure

the scenario is --scenario, else the schedule's "scenario" key when it names a shipped
scenario, else seed. writes metrics.json, trajectory.csv (every --csv-interval s), the
four figures, compare.json and fig5_compare.png (6-DoF vs the kinematic replay), days.csv,
and flight.tlog (MAVLink telemetry in simulated time: python -m aether_fdm.replay streams it to
ground stations). --mavlink mirrors the flight to ground stations while it flies
(QGroundControl listens on udp 14550); see docs/mavlink.md.
exit status: 0 flown to the end, 3 aircraft lost before the end (all data up to then is
written), 2 bad input or a start that cannot be trimmed (nothing written), 130 / 143 Ctrl-C /
SIGTERM during the flight (what was flown so far is written, "interrupted" in metrics.json).
"""


def parser():
    p = make_parser(
        "python -m aether_fdm.fly",
        "Fly a schedule in the JSBSim 6-DoF model through the planner's guidance layer, in the same wind "
        "and energy model, and compare it with the kinematic replay.",
        EXAMPLES,
    )
    add_schedule_options(p)
    add_common(p)
    add_length_options(p)
    p.add_argument("--rate-hz", type=positive_float, help="JSBSim physics rate [Hz] (default: the scenario's, 30)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="JSBSim random seed, for turbulence (default: 0)")
    p.add_argument(
        "--turbulence",
        type=turbulence_option,
        default=0,
        metavar="0-7|layers[:EPS]",
        help="layers: the stratosphere's turbulent layers (15-130 m thick, 60-270 m apart, 0.011-0.034 W/kg "
        "inside; Haack et al. 2014) with Dryden gusts, drawn from --seed; layers:EPS every layer at EPS W/kg; "
        "0-7: JSBSim's MIL-F-8785C severity, silent at 20 km up to 4 (default: 0, off)",
    )
    p.add_argument("--open-loop", action="store_true", help="fly the commands without the guidance layer")
    p.add_argument(
        "--csv-interval",
        type=positive_float,
        metavar="S",
        help=f"seconds between trajectory.csv rows (default: 10, and {LONG_RECORD_S:g} for flights over "
        f"{LONG_FLIGHT_H:g} h; metrics use every recorded row)",
    )
    add_weather_options(p, truth=True, evaluate=False)
    add_replan_options(p)
    add_mavlink_options(p, "flight")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    endpoints, key, speed = mavlink_settings(args)
    scenario, schedule = schedule_inputs(args)
    scenario, hours = flight_mission(args, scenario, schedule)
    schedule = repeated(schedule, hours)
    scenario = apply_weather_options(scenario, args)
    truth = scenario.weather.truth(args.truth_seed)
    out_dir = args.out or default_out(scenario.name, "fly")
    from .io.files import check_output_dir
    from .mavlink import LONG_TLOG, FlightTelemetry, Vehicle, flight_info, open_links, stream_rates

    names = ["metrics.json", "trajectory.csv", "compare.json", "days.csv", "flight.tlog"]
    expected = check_output_dir(out_dir, names, args.force)
    closed_loop = False if args.open_loop else scenario.mission.closed_loop
    # the kinematic replays first: the path planned on the forecast is the mission the vehicle
    # serves; the replay in the same truth is what the 6-DoF flight is compared with
    planned = simulate_schedule(scenario, schedule, closed_loop=closed_loop, hours=hours)
    has_error = scenario.weather.has_error
    doc = schedule_document(args)
    if not replans(scenario, args):  # checks the options first
        replanner, kinematic = (
            None,
            (
                simulate_schedule(scenario, schedule, closed_loop=closed_loop, hours=hours, wind=truth)
                if has_error
                else planned
            ),
        )
    else:  # each model replans on its own flown state: the kinematic flight is flown after the 6-DoF one
        made = []  # the 6-DoF flight's replanner first, then the kinematic one's

        def replanner():
            made.append(make_replanner(scenario, schedule, args, doc, closed_loop))
            if len(made) == 1:  # the 6-DoF flight's plans go to the ground stations as new missions
                made[0].on_plan = telemetry.on_plan
            return made[-1]

        kinematic = None
    rate_hz = scenario.fdm.rate_hz if args.rate_hz is None else args.rate_hz
    info, mission = flight_info(scenario, schedule, planned, hours, closed_loop, rate_hz)
    if mission.dropped:
        total = len(mission.items) + mission.dropped
        print(f"MAVLink: the mission has {total:,} items, more than the 65,535 a MISSION_COUNT can count: the "
              "ground stations and flight.tlog get the first 65,535", file=sys.stderr)  # fmt: skip
    vehicle = None
    if endpoints:
        vehicle = Vehicle(open_links([e.text for e in endpoints]), info, key=key, rates=stream_rates(args.high_latency))
    from .io.files import OutputDir

    # the output folder is staged before the flight: the tlog streams into it as the flight goes
    staging = OutputDir(out_dir, expected)
    try:
        telemetry = FlightTelemetry(
            scenario,
            info,
            mission,
            vehicle=vehicle,
            speed=speed,
            high_latency=args.high_latency is not None,
            tlog_file=staging.file("flight.tlog"),
            **(LONG_TLOG if hours > LONG_FLIGHT_H else {}),
        )
    except BaseException:
        staging.discard()
        if vehicle is not None:
            vehicle.close()
        raise
    try:
        plans = made if replanner else None
        setup = Setup(scenario, schedule, truth, planned, kinematic, replanner, plans, telemetry, closed_loop, hours,
                      has_error, expected, staging)  # fmt: skip
        return _fly_and_write(args, setup)
    except BaseException:
        staging.discard()
        raise
    finally:
        telemetry.close()
        if vehicle is not None:
            vehicle.close()


class Setup(NamedTuple):
    """What ``main`` prepared for the flight."""

    scenario: object
    schedule: object  # the schedule repeated over the flight
    truth: object  # the wind field flown in
    planned: object  # the kinematic replay on the forecast (the mission the vehicle serves)
    kinematic: object  # the kinematic replay in the truth (None when each model replans)
    replanner: object  # None, or a function that makes a Replanner (the 6-DoF flight's first)
    made: list  # the Replanners made (None without replanning)
    telemetry: object  # the FlightTelemetry hook (tlog, live links)
    closed_loop: bool
    hours: float
    has_error: bool  # the truth differs from the forecast
    expected: object  # what check_output_dir saw in the output folder
    staging: object  # the OutputDir the tlog streams into


def _fly_and_write(args, setup):
    """The flight, its comparison and its outputs, into the staging folder the tlog streams to."""
    from .sixdof.validation import validate_schedule

    (scenario, schedule, truth, planned, kinematic, replanner, made, telemetry, closed_loop, hours, has_error,
     expected, staging) = setup  # fmt: skip

    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(
            total=round(hours * 3600),
            desc="flying",
            unit="sim-s",
            unit_scale=True,
            file=sys.stderr,
            dynamic_ncols=True,
            disable=None,
        )

    def progress(sim_s, wall_s):
        if bar is not None:
            bar.update(round(sim_s) - bar.n)
            bar.set_postfix_str(f"t {sim_s / 3600:5.2f} h, {sim_s / max(wall_s, 1e-9):.0f}x real time")

    def finish(flight):
        lost = [e.detail for e in flight.events if e.ends_flight]
        telemetry.finish(flight.lost, lost[0] if lost else None)

    long_flight = hours > LONG_FLIGHT_H
    turbulence = args.turbulence
    if isinstance(turbulence, tuple):  # the stratosphere's layers, drawn from the flight's seed
        turbulence = Turbulence(args.seed, turbulence[1])
    try:
        v = validate_schedule(
            scenario,
            schedule,
            hours=hours,
            rate_hz=args.rate_hz,
            closed_loop=closed_loop,
            seed=args.seed,
            turbulence=turbulence,
            progress=progress,
            on_tick=telemetry.on_tick,
            kinematic=kinematic,
            finish=finish,
            wind=truth,
            replanner=replanner,
            record_s=LONG_RECORD_S if long_flight else None,
            stop_at_failure=args.days is not None,
        )
    finally:
        if bar is not None:
            bar.close()
    flight, metrics, extra, report, series = v.flight, v.metrics, v.fdm_metrics, v.report, v.series
    traj = flight.trajectory

    def planned_over(flight):
        """The plan on its forecast over what was flown (all of it unless a signal or, with
        --days, a failure cut it short)."""
        if flight.lost or flight.flown_h >= flight.planned_h - 1e-9:
            return planned
        return simulate_schedule(scenario, schedule, closed_loop=closed_loop, hours=flight.flown_h)

    out_metrics = {
        "scenario": scenario.name,
        "scenario_source": scenario.source,
        "schedule": flown_label(args),
        "model": "6-DoF JSBSim " + scenario.fdm.aircraft,
        "weather": {"wind": wind_record(scenario), "truth_seed": args.truth_seed, "truth_is_forecast": not has_error},
        **metrics,
        # with --hours the flight does not stop at its first failure, but reports it as simulate does
        **endurance_metrics(traj, flight.failure or (first_failure(scenario, traj) if args.days is None else None)),
        **extra,
        "run": {"wall_s": flight.wall_s, "real_time_factor": flight.real_time_factor},
        "interrupted": bool(flight.interrupted),
        "interrupted_by": flight.interrupted or None,
        "mavlink": _in_run_folder(telemetry.report()),
        **({"replanning": replanning_report(made[0].records, args, made[0])} if replanner else {}),
        "expected": expectation(compute_metrics(scenario, planned_over(flight)), v.kinematic_metrics, metrics),
        "rule": rule_report(scenario, metrics, wind=truth, hours=flight.flown_h, endurance=args.days is not None),
    }

    def comparison_figure():
        from .io.figures import plot_comparison

        figs = {"fig5_compare.png": lambda: plot_comparison(scenario, report, series)}
        if len(days) > 1:
            from .io.figures import plot_days

            figs["fig9_days.png"] = lambda: plot_days(scenario, days, out_metrics["failure"])
        if replanner is not None:
            from .io.figures import plot_replans

            figs["fig7_replans.png"] = lambda: plot_replans(scenario, traj, made[0].records)
        return figs

    csv_s = args.csv_interval if args.csv_interval is not None else (LONG_RECORD_S if long_flight else 10.0)
    every = max(1, int(round(csv_s / traj.dt_s)))
    telemetry.close()
    days = day_rows(scenario, traj)
    files = {"compare.json": json_text(report), "days.csv": days_csv_text(days)}
    if replanner is not None:
        from .planning.control import plans_jsonl_text

        files["plans.jsonl"] = plans_jsonl_text(made[0].records)
    out = write_outputs(
        staging.path,
        args.force,
        files,
        scenario,
        traj,
        out_metrics,
        schedule=schedule,
        figures=not args.no_figures,
        extra_figures=comparison_figure,
        csv_every=every,
        expected=expected,
        output=staging,
    )
    if not args.quiet:
        print("\n".join(summary_lines(args, setup, v, out_metrics, days)))
        print(f"wrote {out}/")
    if flight.interrupted:
        print(
            f"interrupted ({flight.interrupted}) at {flight.flown_h:.2f} h: what was flown is in {out}/",
            file=sys.stderr,
        )
        return 128 + (signal.SIGINT if flight.interrupted == "SIGINT" else signal.SIGTERM)
    return EXIT_LOST if flight.lost else 0


def _in_run_folder(report):
    """The MAVLink report with the tlog named as it is in the run folder (it was streamed into
    the run's staging folder, whose name metrics.json must not keep)."""
    if "path" in report["tlog"]:
        report["tlog"]["path"] = "flight.tlog"
    return report


def summary_lines(args, setup, v, out_metrics, days):
    """What fly prints of the flight (``v``: its validation.Validation), its metrics.json
    (``out_metrics``) and its day rows: the indicators and every line of io/report."""
    flight, extra, report = v.flight, v.fdm_metrics, v.report
    loop = "closed loop (guidance on)" if flight.trajectory.closed_loop else "open loop"
    lines = [
        f"Aether 6-DoF flight: {flown_label(args)} on {setup.scenario.name}, {flight.flown_h:.2f} of "
        f"{setup.hours:g} h, {loop}, {flight.rate_hz:g} Hz physics: {flight.wall_s:.1f} s wall, "
        f"{flight.real_time_factor:.0f}x real time",
        summary_table(setup.scenario, v.metrics),
        endurance_line(out_metrics, days),
        rule_line(out_metrics["rule"]),
    ]
    if setup.has_error:
        lines.append(expected_line(out_metrics["expected"], args.truth_seed))
    lines += sixdof_lines(extra, report)
    if setup.replanner is not None:
        lines.append(replanning_line(out_metrics["replanning"], total=True))
    lines.append(mavlink_summary(out_metrics["mavlink"]))
    lines += ["  " + line for line in verdict_table(report["verdict"])]
    return lines


EXPECTATION_KEYS = ("time_in_station_pct", "avg_distance_km", "max_distance_km", "min_soc_pct", "final_soc_pct")


def expectation(planned, kinematic, fdm):
    """What the planner expected (the kinematic model on its forecast) against what happened
    (the kinematic model and the 6-DoF flight in the truth), metric by metric."""
    return {k: {"planned": planned[k], "kinematic_truth": kinematic[k], "fdm_truth": fdm[k]} for k in EXPECTATION_KEYS}


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

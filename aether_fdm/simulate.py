"""``python -m aether_fdm.simulate``: replay a schedule in the kinematic model and report it."""

import sys

from .evaluation.endurance import day_rows, days_csv_text, endurance_metrics, first_failure, fly_mission
from .evaluation.metrics import compute_metrics
from .evaluation.truths import evaluate_on_members, evaluate_on_truths, rule_report
from .io.cli import (
    add_common,
    add_length_options,
    add_replan_options,
    add_schedule_options,
    add_weather_options,
    apply_weather_options,
    default_out,
    flight_mission,
    flown_label,
    make_parser,
    make_replanner,
    replanning_report,
    run,
    schedule_document,
    schedule_inputs,
)
from .io.figures import truth_figures
from .io.outputs import write_outputs
from .io.report import (
    endurance_line,
    evaluation_lines,
    forecast_line,
    replanning_line,
    rule_line,
    summary_table,
)
from .planning.kinematics import simulate_schedule
from .planning.schedule import planned_members, repeated, wind_record

EXAMPLES = """
examples:
  python -m aether_fdm.simulate --schedule runs/s3/best.json
  python -m aether_fdm.simulate --schedule best.json --open-loop --out runs/open
  python -m aether_fdm.simulate --schedule best.json --scenario my_haps.toml
  python -m aether_fdm.simulate --schedule best.json --truth-seed 7 --eval-truths 50
  python -m aether_fdm.simulate --schedule best.json --replan-every 1h --horizon 24h
  python -m aether_fdm.simulate --schedule best.json --replan-every 1h --members 16 --risk cvar:0.9
  python -m aether_fdm.simulate --controller gravity --scenario zephyr-class   # the operator's rule
  python -m aether_fdm.simulate --schedule best.json --days 30 --replan-every 1h   # a month, to its first failure

the scenario is --scenario, else the schedule's "scenario" key when it names a shipped
scenario, else seed; a schedule planned stall-aware ("planning": {"stall_aware": true})
is replayed stall-aware, and in the wind it was planned in ("planning": {"wind": ...}).
The flight is in truth --truth-seed (the forecast itself when the scenario has no
forecast-error model); metrics.json also holds the plan on the central forecast
("forecast"), on the planner's members when it had several ("members") and on
--eval-truths held-out truths ("truths"). With --replan-every the flight replans from the
state it reached on the forecast issued then (plans.jsonl, fig7_replans.png, "replanning").
writes metrics.json, trajectory.csv, the four figures and fig6_truths.png.
exit status: 0 done, 2 bad input (nothing written).
"""

FORECAST_KEYS = ("avg_distance_km", "max_distance_km", "time_in_station_pct", "min_soc_pct", "final_soc_pct")


def parser():
    p = make_parser(
        "python -m aether_fdm.simulate",
        "Fly a schedule file in the kinematic model and write its metrics, trajectory and figures.",
        EXAMPLES,
    )
    add_schedule_options(p)
    add_common(p)
    add_length_options(p)
    p.add_argument("--open-loop", action="store_true", help="fly the commands as they are, without the guidance layer")
    add_weather_options(p, truth=True)
    add_replan_options(p)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    scenario, schedule = schedule_inputs(args)
    scenario, hours = flight_mission(args, scenario, schedule)
    scenario = apply_weather_options(scenario, args)
    doc = schedule_document(args)
    n_members = planned_members(doc)
    closed_loop = False if args.open_loop else None
    replanner = make_replanner(scenario, schedule, args, doc, closed_loop)
    weather = scenario.weather
    truth = weather.truth(args.truth_seed)
    if args.days is not None:  # a mission measured in days: it ends at its first failure
        traj, failure = fly_mission(scenario, schedule, hours, wind=truth, replanner=replanner, closed_loop=closed_loop)
    elif replanner is None:
        traj = simulate_schedule(scenario, repeated(schedule, hours), closed_loop=closed_loop, hours=hours, wind=truth)
    else:
        from .planning.control import fly_replanned

        traj = fly_replanned(scenario, replanner, wind=truth, hours=hours, closed_loop=closed_loop)
    if args.days is None:
        failure = first_failure(scenario, traj)
    days = day_rows(scenario, traj)
    metrics = {**compute_metrics(scenario, traj), **endurance_metrics(traj, failure)}
    planned = compute_metrics(scenario, simulate_schedule(scenario, schedule, closed_loop=closed_loop))
    members = evaluate_on_members(scenario, schedule, n_members, closed_loop) if n_members > 1 else None
    truths = (
        evaluate_on_truths(scenario, schedule, args.eval_truths, closed_loop=closed_loop) if args.eval_truths else None
    )
    report = {
        "scenario": scenario.name,
        "scenario_source": scenario.source,
        "schedule": flown_label(args),
        "weather": {
            "wind": wind_record(scenario),
            "truth_seed": args.truth_seed,
            "truth_is_forecast": not weather.has_error,
        },
        **metrics,
        "forecast": {k: planned[k] for k in FORECAST_KEYS},
        **({"members": members.summary()} if members else {}),
        **({"truths": truths.summary()} if truths else {}),
        **({"replanning": replanning_report(replanner.records, args, replanner)} if replanner else {}),
        "rule": rule_report(scenario, metrics, wind=truth, hours=hours, endurance=args.days is not None),
    }
    files = {"days.csv": days_csv_text(days)}
    if replanner is not None:
        from .planning.control import plans_jsonl_text

        files["plans.jsonl"] = plans_jsonl_text(replanner.records)

    def truth_figure():
        figs = truth_figures(scenario, truths, traj)
        if len(days) > 1:
            from .io.figures import plot_days

            figs["fig9_days.png"] = lambda: plot_days(scenario, days, metrics["failure"])
        if replanner is not None:
            from .io.figures import plot_replans

            figs["fig7_replans.png"] = lambda: plot_replans(scenario, traj, replanner.records)
        return figs

    out_dir = args.out or default_out(scenario.name, "sim")
    out = write_outputs(
        out_dir,
        args.force,
        files,
        scenario,
        traj,
        report,
        schedule=schedule,
        figures=not args.no_figures,
        extra_figures=truth_figure,
    )
    if not args.quiet:
        loop = "closed loop (guidance on)" if traj.closed_loop else "open loop"
        flown = f"truth {args.truth_seed}" if weather.has_error else "the forecast (no forecast error)"
        print(f"Aether kinematic flight: {flown_label(args)} on {scenario.name}, {hours:g} h, {loop}, in {flown}")
        print(summary_table(scenario, metrics))
        print(endurance_line(metrics, days))
        print(rule_line(report["rule"]))
        if weather.has_error:
            print(forecast_line(report["forecast"]))
        if replanner is not None:
            print(replanning_line(report["replanning"]))
        for line in evaluation_lines(scenario, members, truths):
            print(line)
        print(f"wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

"""``python -m aether_fdm.simulate``: replay a schedule in the kinematic model and report it."""

import sys

from .cli import (
    add_common,
    add_weather_options,
    apply_weather_options,
    default_out,
    distribution_line,
    make_parser,
    run,
    schedule_inputs,
    summary_table,
    wind_record,
    write_outputs,
)
from .evaluation import evaluate_on_members, evaluate_on_truths
from .kinematics import simulate_schedule
from .metrics import compute_metrics

EXAMPLES = """
examples:
  python -m aether_fdm.simulate --schedule runs/s3/best.json
  python -m aether_fdm.simulate --schedule best.json --open-loop --out runs/open
  python -m aether_fdm.simulate --schedule best.json --scenario my_haps.toml
  python -m aether_fdm.simulate --schedule best.json --truth-seed 7 --eval-truths 50

the scenario is --scenario, else the schedule's "scenario" key when it names a shipped
scenario, else seed; a schedule planned stall-aware ("planning": {"stall_aware": true})
is replayed stall-aware, and in the wind it was planned in ("planning": {"wind": ...}).
The flight is in truth --truth-seed (the forecast itself when the scenario has no
forecast-error model); metrics.json also holds the plan on the central forecast
("forecast"), on the planner's members when it had several ("members") and on
--eval-truths held-out truths ("truths").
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
    p.add_argument("--schedule", required=True, metavar="FILE", help="schedule JSON (aether-schedule/1)")
    add_common(p)
    p.add_argument("--open-loop", action="store_true", help="fly the commands as they are, without the guidance layer")
    add_weather_options(p, truth=True)
    return p


def planned_members(doc):
    """The number of forecast members a schedule file says it was planned against (1 if none)."""
    planning = doc.get("planning") if isinstance(doc, dict) else None
    m = planning.get("members") if isinstance(planning, dict) else None
    return m if isinstance(m, int) and not isinstance(m, bool) and 1 <= m <= 1000 else 1


def main(argv=None):
    args = parser().parse_args(argv)
    scenario, schedule = schedule_inputs(args)
    scenario = apply_weather_options(scenario, args)
    from .schedule import read_schedule_document

    n_members = planned_members(read_schedule_document(args.schedule))
    closed_loop = False if args.open_loop else None
    weather = scenario.weather
    traj = simulate_schedule(scenario, schedule, closed_loop=closed_loop, wind=weather.truth(args.truth_seed))
    metrics = compute_metrics(scenario, traj)
    planned = compute_metrics(scenario, simulate_schedule(scenario, schedule, closed_loop=closed_loop))
    members = evaluate_on_members(scenario, schedule, n_members, closed_loop) if n_members > 1 else None
    truths = (
        evaluate_on_truths(scenario, schedule, args.eval_truths, closed_loop=closed_loop) if args.eval_truths else None
    )
    report = {
        "scenario": scenario.name,
        "scenario_source": scenario.source,
        "schedule": str(args.schedule),
        "weather": {
            "wind": wind_record(scenario),
            "truth_seed": args.truth_seed,
            "truth_is_forecast": not weather.has_error,
        },
        **metrics,
        "forecast": {k: planned[k] for k in FORECAST_KEYS},
        **({"members": members.summary()} if members else {}),
        **({"truths": truths.summary()} if truths else {}),
    }

    def truth_figure():
        from .plots import plot_truths

        return {"fig6_truths.png": plot_truths(scenario, truths, traj)} if truths and scenario.weather.has_error else {}

    out_dir = args.out or default_out(scenario.name, "sim")
    out = write_outputs(
        out_dir,
        args.force,
        {},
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
        print(f"Aether replay: {args.schedule} on {scenario.name}, {schedule.duration_h:g} h, {loop}, in {flown}")
        print(summary_table(scenario, metrics))
        if weather.has_error:
            f = report["forecast"]
            print(
                f"  Planned (forecast)     avg {f['avg_distance_km']:.2f} km, max {f['max_distance_km']:.2f} km, "
                f"TWR50 {f['time_in_station_pct']:.1f} %, min SoC {f['min_soc_pct']:.1f} %"
            )
        if members:
            print(distribution_line("Members", members.summary()))
        if truths and not scenario.weather.has_error:
            print("  Held-out truths        none differ: this scenario has no forecast-error model (truth = forecast)")
        elif truths:
            print(distribution_line("Held-out truths", truths.summary()))
        print(f"wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

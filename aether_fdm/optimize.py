"""``python -m aether_fdm.optimize``: optimise a station-keeping schedule and write its report."""

import argparse
import sys
from pathlib import Path

from . import __version__
from .errors import InputError
from .evaluation.metrics import compute_metrics
from .evaluation.truths import evaluate_on_members, evaluate_on_truths, rule_report
from .io.cli import (
    add_common,
    add_weather_options,
    apply_weather_options,
    default_out,
    make_parser,
    nonnegative_int,
    output_folder,
    positive_float,
    positive_int,
    run,
)
from .io.figures import truth_figures
from .io.files import check_output_dir, check_output_file, convergence_csv_text, json_text, write_atomic
from .io.outputs import write_outputs
from .io.report import collocation_lines, evaluation_lines, rule_line, summary_table
from .io.scenario import load_scenario
from .planning.kinematics import simulate_schedule
from .planning.planner import MAX_PLAN_SEGMENTS, optimize_schedule, plan_stages
from .planning.schedule import planning_block, wind_record

EXAMPLES = """
examples:
  python -m aether_fdm.optimize                          # seed scenario, seed 0, runs/seed-plan-<time>/
  python -m aether_fdm.optimize --seed 3 --out runs/s3   # reproducible bit for bit
  python -m aether_fdm.optimize --particles 96 --iterations 300 --segments 24
  python -m aether_fdm.optimize --scenario my_haps.toml  # a scenario file (see README)
  python -m aether_fdm.optimize --stall-aware            # no planned airspeed below the stall margin
  python -m aether_fdm.optimize --hours 72 --periodic    # three days, ending as it started
  python -m aether_fdm.optimize --scenario zephyr-class --wind generative --wind-seed 3
  python -m aether_fdm.optimize --scenario zephyr-class --wind generative --members 16 --risk cvar:0.9
  python -m aether_fdm.optimize --scenario zephyr-class --day-of-year 355   # the December solstice
  python -m aether_fdm.optimize --scenario zephyr-class --export-qgc zephyr.plan  # for QGroundControl
  python -m aether_fdm.optimize --scenario zephyr-class --method collocation     # the swarm's gap to an optimum

writes best.json (the schedule), metrics.json, trajectory.csv, convergence.csv and
fig1_convergence.png, fig2_energy.png, fig3_trajectory.png, fig4_distributions.png.
exit status: 0 done, 2 bad input (nothing written).
"""


def parser():
    p = make_parser(
        "python -m aether_fdm.optimize",
        "Optimise a 24 h station-keeping schedule (PSO on the kinematic model) and report it.",
        EXAMPLES,
    )
    add_common(p)
    p.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default: 0)")
    p.add_argument("--particles", type=positive_int, help="swarm size (default: the scenario's)")
    p.add_argument("--iterations", type=nonnegative_int, help="PSO iterations (default: the scenario's)")
    p.add_argument("--segments", type=positive_int, help="schedule segments over the horizon (default: the scenario's)")
    p.add_argument(
        "--hours",
        type=positive_float,
        help="planning horizon [h], e.g. 72 (default: the scenario's; "
        "keeps the segment length unless --segments is given)",
    )
    p.add_argument(
        "--stall-aware", action="store_true", help="plan no airspeed below the stall margin (fdm.stall_margin)"
    )
    p.add_argument("--periodic", action="store_true", help="end the horizon with the starting SoC, over the station")
    p.add_argument(
        "--day-of-year",
        type=day_of_year,
        metavar="DAY",
        help="date of t = 0, 1-366 (geometric sun only; default: the scenario's)",
    )
    p.add_argument("--latitude", type=latitude, metavar="DEG", help="station latitude [deg] (geometric sun only)")
    p.add_argument(
        "--export-qgc",
        type=output_folder,
        metavar="FILE.plan",
        help="also write the plan as a QGroundControl .plan file (loiter items, speed changes; MAVProxy reads its "
        "mission too); an existing file is replaced only with --force",
    )
    p.add_argument(
        "--method",
        choices=("swarm", "collocation"),
        default="swarm",
        help="swarm: the particle swarm (default); collocation: the swarm, then direct collocation (CasADi, IPOPT) "
        "from its plan and from the gravity rule, a local optimum flown as one-minute heading segments: best.json is "
        "the better of the two and the report prints the swarm's gap (needs aether_fdm[collocation])",
    )
    add_weather_options(p, planning=True)
    return p


def day_of_year(text):
    value = positive_float(text)
    if not 1 <= value < 367:
        raise argparse.ArgumentTypeError(f"must be in [1, 366], got {text}")
    return value


def latitude(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not -90 < value < 90:
        raise argparse.ArgumentTypeError(f"must be in (-90, 90) deg, got {text}")
    return value


def planned_segments(schedule):
    """How many segments a plan has as its file writes them (segments with hours: their number)."""
    runs = getattr(schedule, "runs", None)
    return schedule.n_segments if runs is None else len(runs)


def main(argv=None):
    args = parser().parse_args(argv)
    scenario = load_scenario(args.scenario or "seed").with_options(
        args.particles,
        args.iterations,
        args.segments,
        hours=args.hours,
        stall_aware=True if args.stall_aware else None,
        periodic=True if args.periodic else None,
        day_of_year=args.day_of_year,
        latitude_deg=args.latitude,
    )
    scenario = apply_weather_options(scenario, args)
    if scenario.mission.n_segments > MAX_PLAN_SEGMENTS:  # a mission of days flies a day's plan (or replans)
        flag = f"--segments {args.segments}" if args.segments is not None else scenario.source or scenario.name
        raise InputError(
            f"{flag}: mission.segments: the optimiser plans at most {MAX_PLAN_SEGMENTS} segments at once, got "
            f"{scenario.mission.n_segments} (plan a day and fly it for days: simulate --days N)"
        )
    from .planning.planner import parse_risk

    risk = parse_risk(args.risk)
    if args.method == "collocation":
        from .planning.collocation import check_supported

        check_supported(scenario, args.members)
    out_dir = args.out or default_out(scenario.name, "plan")
    expected = check_output_dir(out_dir, ["best.json", "metrics.json", "trajectory.csv", "convergence.csv"], args.force)
    if args.export_qgc is not None:
        check_output_file(args.export_qgc, "--export-qgc", args.force)
        if Path(args.export_qgc).resolve().parent == Path(out_dir).resolve():  # the run's folder is written whole
            raise InputError(f"--export-qgc {args.export_qgc}: inside --out {out_dir} (the run's own folder): "
                             "choose a path outside it")  # fmt: skip
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        total = plan_stages(scenario) * (scenario.optimizer.n_iterations + scenario.optimizer.refine_rounds)
        bar = tqdm(total=total, desc="optimising", unit="it", file=sys.stderr, dynamic_ncols=True, disable=None)

    def progress(iteration, best):
        if bar is not None:
            bar.update(iteration - bar.n)
            bar.set_postfix_str(f"cost {best:.4g}")

    try:
        plan = optimize_schedule(scenario, seed=args.seed, callback=progress, members=args.members, risk=risk)
    finally:
        if bar is not None:
            bar.close()
    schedule = plan.schedule
    traj = simulate_schedule(scenario, schedule)
    metrics = compute_metrics(scenario, traj)
    collocation = None
    if args.method == "collocation":
        from .planning.collocation import refine
        from .planning.rules import rule_schedule

        if not args.quiet:
            print("collocating from the swarm's plan and from the gravity rule (IPOPT) ...", file=sys.stderr)
        starts = [("swarm", schedule), ("gravity", rule_schedule(scenario, "gravity"))]
        refinement = refine(scenario, starts, lambda flight: compute_metrics(scenario, flight))
        collocation = refinement.report(metrics)
        if refinement.best is not None and refinement.better_than(scenario, metrics):
            schedule = refinement.schedule(scenario.mission.start_time_h)
            traj = simulate_schedule(scenario, schedule)
            metrics = compute_metrics(scenario, traj)
            collocation["written"] = "collocation"
        else:
            collocation["written"] = "swarm"
    weather = {"wind": wind_record(scenario), "members": plan.members, "risk": plan.risk}
    members = evaluate_on_members(scenario, schedule, args.members) if plan.members > 1 else None
    truths = evaluate_on_truths(scenario, schedule, args.eval_truths) if args.eval_truths else None
    report = {
        "scenario": scenario.name,
        "scenario_source": scenario.source,
        "seed": plan.seed,
        "evaluations": plan.nfev,
        "pso_cost": plan.pso_fun,
        **metrics,
        "weather": weather,
        **({"members": members.summary()} if members else {}),
        **({"truths": truths.summary()} if truths else {}),
        "rule": rule_report(scenario, metrics, hours=schedule.duration_h),
        **({"collocation": collocation} if collocation is not None else {}),
    }
    keep = ("avg_distance_km", "max_distance_km", "time_in_station_pct", "min_soc_pct", "final_soc_pct", "cost")
    best = schedule.to_dict(
        scenario=scenario.name,
        seed=plan.seed,
        generator=f"aether_fdm {__version__}",
        planning=planning_block(scenario, plan.members, plan.risk),
        metrics={k: metrics[k] for k in keep},
    )
    files = {"best.json": json_text(best), "convergence.csv": convergence_csv_text(plan)}

    def truth_figure():
        return truth_figures(scenario, truths, traj)

    out = write_outputs(
        out_dir,
        args.force,
        files,
        scenario,
        traj,
        report,
        plan=plan,
        figures=not args.no_figures,
        extra_figures=truth_figure,
        expected=expected,
    )
    if args.export_qgc is not None:
        from .mavlink.messages import mission_plan
        from .mavlink.qgc_plan import qgc_plan_text

        write_atomic(args.export_qgc, qgc_plan_text(scenario, mission_plan(scenario, schedule, traj)))
    if not args.quiet:
        against = f", against {plan.members} members ({plan.risk})" if plan.members > 1 else ""
        print(
            f"Aether plan: {scenario.name}, {plan.schedule.duration_h:g} h in "
            f"{planned_segments(plan.schedule)} segments, "
            f"seed {plan.seed}{against}: {plan.nfev} schedules evaluated in {plan.wall_s:.2f} s"
        )
        if collocation is not None:
            for line in collocation_lines(collocation):
                print(line)
        print(summary_table(scenario, metrics))
        print(rule_line(report["rule"]))
        for line in evaluation_lines(scenario, members, truths):
            print(line)
        print(f"wrote {out}/" + (f" and {args.export_qgc}" if args.export_qgc is not None else ""))
    return 0


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

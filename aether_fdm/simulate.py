"""``python -m aether_fdm.simulate``: replay a schedule in the kinematic model and report it."""

import sys

from .cli import add_common, default_out, make_parser, run, schedule_inputs, summary_table, write_outputs
from .kinematics import simulate_schedule
from .metrics import compute_metrics

EXAMPLES = """
examples:
  python -m aether_fdm.simulate --schedule runs/s3/best.json
  python -m aether_fdm.simulate --schedule best.json --open-loop --out runs/open
  python -m aether_fdm.simulate --schedule best.json --scenario my_haps.toml

the scenario is --scenario, else the schedule's "scenario" key when it names a shipped
scenario, else seed; a schedule planned stall-aware ("planning": {"stall_aware": true})
is replayed stall-aware. writes metrics.json, trajectory.csv and the four figures.
exit status: 0 done, 2 bad input (nothing written).
"""


def parser():
    p = make_parser(
        "python -m aether_fdm.simulate",
        "Fly a schedule file in the kinematic model and write its metrics, trajectory and figures.",
        EXAMPLES,
    )
    p.add_argument("--schedule", required=True, metavar="FILE", help="schedule JSON (aether-schedule/1)")
    add_common(p)
    p.add_argument("--open-loop", action="store_true", help="fly the commands as they are, without the guidance layer")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    scenario, schedule = schedule_inputs(args)
    closed_loop = False if args.open_loop else None
    traj = simulate_schedule(scenario, schedule, closed_loop=closed_loop)
    metrics = compute_metrics(scenario, traj)
    report = {"scenario": scenario.name, "scenario_source": scenario.source, "schedule": str(args.schedule), **metrics}
    out_dir = args.out or default_out(scenario.name, "sim")
    out = write_outputs(out_dir, args.force, {}, scenario, traj, report, schedule=schedule, figures=not args.no_figures)
    if not args.quiet:
        loop = "closed loop (guidance on)" if traj.closed_loop else "open loop"
        print(f"Aether replay: {args.schedule} on {scenario.name}, {schedule.duration_h:g} h, {loop}")
        print(summary_table(scenario, metrics))
        print(f"wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

"""``python -m aether_fdm.campaign``: run a campaign of many flights on Dask, or redraw its report."""

import signal
import sys
from pathlib import Path

from ..errors import InputError
from ..io.cli import Terminated, make_parser, output_folder, positive_int, run
from .spec import SUITES, load_spec, shipped_specs

EXAMPLES = f"""
examples:
  python -m aether_fdm.campaign --suite small                 # 100 weather cases x 3 controllers, kinematic
  python -m aether_fdm.campaign feasibility-map --workers 2   # a shipped spec ({", ".join(shipped_specs())})
  python -m aether_fdm.campaign my_campaign.toml --out runs/mine
  python -m aether_fdm.campaign my_campaign.toml --scheduler tcp://head:8786
  python -m aether_fdm.campaign --report runs/mine/results.parquet
  python -m aether_fdm.campaign --report runs/campaign-envelope/results.parquet --fleet fleet-yuma

A campaign is the product of the axes of its spec (see docs/campaigns.md). Every finished
case is appended to --out/results.parquet as it arrives; running the same command again
skips the finished cases (Ctrl-C keeps them). A case that fails is a row with its error.
The report (summary table, TWR50 distribution, feasibility map, sensitivity chart) goes to
--out/report/.
exit status: 0 done, 2 bad input (nothing run), 130 interrupted (Ctrl-C), 143 terminated.
"""


def parser():
    p = make_parser("python -m aether_fdm.campaign", "Run a campaign of flights on Dask.", EXAMPLES)
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("spec", nargs="?", metavar="SPEC", help="campaign spec: a TOML file or a shipped spec's name")
    what.add_argument("--suite", choices=sorted(SUITES, key=SUITES.get), help="a shipped evaluation suite")
    what.add_argument("--report", metavar="RESULTS", help="redraw the report of a results.parquet (into --out)")
    p.add_argument(
        "--out",
        type=output_folder,
        metavar="DIR",
        help="campaign folder (default: runs/campaign-<name>; with --report: report/ beside the table)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, metavar="N", help="local cluster: N worker processes "
                       "(default: one per core)")  # fmt: skip
    where.add_argument("--scheduler", metavar="ADDRESS", help="a Dask cluster's scheduler, e.g. tcp://host:8786 "
                       "(default: DASK_SCHEDULER_ADDRESS, else a local cluster)")  # fmt: skip
    p.add_argument(
        "--fleet",
        metavar="SPEC",
        help="with --report: the fleet a station needs, by the [fleet] table of "
        "SPEC (a TOML file or a shipped spec's name), from the table's days aloft",
    )
    p.add_argument("--dashboard", action="store_true", help="serve the local cluster's dashboard (needs bokeh)")
    p.add_argument("--retry-failed", action="store_true", help="run the cases whose row has an error again")
    p.add_argument("--dry-run", action="store_true", help="list the cases and exit (nothing run or written)")
    p.add_argument("--no-report", action="store_true", help="write no report after the campaign")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    return p


def _check_dependencies():
    """The campaign extra's packages, or a one-line error saying how to install them."""
    import importlib.util

    missing = [m for m in ("dask", "distributed", "pyarrow") if importlib.util.find_spec(m) is None]
    if missing:
        raise InputError(f'campaigns need {", ".join(missing)}: pip install "aether_fdm[campaign]"')


def main(argv=None):
    args = parser().parse_args(argv)
    _check_dependencies()
    if args.fleet is not None and args.report is None:
        raise InputError("--fleet: only with --report RESULTS (a campaign's fleet is its spec's [fleet] table)")
    if args.report is not None:
        return report_command(args)
    name = args.spec if args.spec is not None else args.suite
    spec = load_spec(name)
    if args.dry_run:
        print("\n".join(dry_run_lines(spec)))
        return 0
    text = _spec_text(name)
    out = args.out or Path("runs") / f"campaign-{spec.name}"
    from .runner import run_campaign

    try:
        result = run_campaign(
            spec,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            retry_failed=args.retry_failed,
            progress=not args.quiet,
            spec_text=text,
            dashboard=args.dashboard,
        )
    except (KeyboardInterrupt, Terminated) as exc:
        return _interrupted(out, exc)
    if not args.quiet:
        print(
            f"campaign {spec.name}: {result.total} cases, {result.skipped} finished before, {result.ran} run now "
            f"({result.failed} failed) in {result.wall_s:.0f} s on {result.workers or '-'} workers"
        )
    if not args.no_report:
        from .report import REPORT, summary_lines, write_report
        from .results import read_results

        rows, meta = read_results(result.results)
        folder, entries = write_report(rows, meta, out / REPORT)
        if not args.quiet:
            print("\n".join(summary_lines(entries)))
            print(f"wrote {result.results} ({len(rows)} rows), {folder}/")
    elif not args.quiet:
        print(f"wrote {result.results}")
    return 0


def _spec_text(name):
    """The spec's text, kept in the campaign folder as spec.toml."""
    from importlib import resources

    if str(name) in shipped_specs():
        return (resources.files("aether_fdm.campaign") / "specs" / f"{name}.toml").read_text(encoding="utf-8")
    return Path(name).read_text(encoding="utf-8")


def _interrupted(out, exc):
    from .results import RESULTS, read_results

    path = Path(out) / RESULTS
    try:
        kept = len(read_results(path)[0]) if path.exists() else 0
    except InputError:
        kept = 0
    what, status = ("terminated", 128 + signal.SIGTERM) if isinstance(exc, Terminated) else ("interrupted", 130)
    print(f"{what}: {kept} finished cases kept in {path}; run the same command again to resume", file=sys.stderr)
    return status


def report_command(args):
    from .report import REPORT, summary_lines, write_report
    from .results import read_results

    rows, meta = read_results(args.report)
    if args.fleet is not None:
        meta = {**meta, "fleet": _fleet_table(args.fleet, args.report, rows)}
    folder = args.out or Path(args.report).resolve().parent / REPORT
    written, entries = write_report(rows, meta, folder)
    print("\n".join(summary_lines(entries)))
    print(f"wrote {written}/")
    return 0


def _fleet_table(name, results, rows):
    """The [fleet] table of the spec ``name`` for the rows of ``results``; InputError naming both."""
    from .endurance import endurance_rows

    fleet = load_spec(name).fleet
    if fleet is None:
        raise InputError(f"--fleet {name}: the spec has no [fleet] table (see docs/endurance.md)")
    if not endurance_rows(rows):
        raise InputError(f"{results}: no missions of days (settings.days) to fly a fleet on")
    return fleet


def dry_run_lines(spec):
    cases = spec.cases()
    lines = [f"campaign {spec.name} ({spec.label}): {len(cases)} cases, design {spec.design}"]
    for a in spec.axes:
        shown = ", ".join("scenario's" if v is None else (f"{v:g}" if isinstance(v, float) else str(v))
                          for v in a.values[:8])  # fmt: skip
        more = f", ... ({len(a.values)} values)" if len(a.values) > 8 else ""
        lines.append(f"  {a.name:<28s} {shown}{more}" + (f" [{a.unit}]" if a.unit else ""))
    set_ = ", ".join(f"{k} = {v}" for k, v in spec.settings.items() if v is not None)
    lines.append(f"  settings: {set_}")
    for c in cases[:5]:
        lines.append(
            f"  case {c['case_id']}: " + ", ".join(f"{k}={v}" for k, v in {**c["axes"], **c["parameters"]}.items())
        )
    if len(cases) > 5:
        lines.append(f"  ... {len(cases) - 5} more")
    return lines


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

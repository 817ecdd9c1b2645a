"""Shared pieces of the command-line tools: options, errors, output folders, the summary."""

import argparse
import contextlib
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

from .. import __version__
from ..errors import InputError, Terminated
from ..evaluation.endurance import LONG_FLIGHT_H
from ..planning.schedule import MAX_HORIZON_H, MAX_MISSION_DAYS
from .files import OutputDir, check_output_dir, json_text, trajectory_csv_text

EXIT_INPUT = 2  # bad input: one-line error, nothing written


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors that point to --help."""

    def error(self, message):
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def _whole_number(minimum):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    return parse


positive_int = _whole_number(1)
nonnegative_int = _whole_number(0)


def output_folder(text):
    """--out: a folder's path; an empty one would mean the current folder."""
    if not text:
        raise argparse.ArgumentTypeError("must name a folder (an empty one would write into the current folder)")
    return Path(text)


def positive_float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def make_parser(prog, description, examples):
    """A Parser whose help ends with the examples, formatted as written."""
    return Parser(
        prog=prog,
        description=description,
        epilog=examples,
        formatter_class=lambda prog: argparse.RawDescriptionHelpFormatter(prog, max_help_position=32),
    )


def add_common(parser):
    parser.add_argument("--scenario", metavar="NAME|PATH", help="shipped scenario name or TOML file (default: seed)")
    parser.add_argument(
        "--out", metavar="DIR", type=output_folder, help="output folder (default: runs/<scenario>-<kind>-<time>)"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace the run already in --out as a whole (refused where --out also holds files no Aether run writes)",
    )
    parser.add_argument("--no-figures", action="store_true", help="skip the four PNG figures")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    parser.add_argument("--version", action="version", version=f"aether_fdm {__version__}")


def scenario_for_schedule(scenario_option, doc):
    """The scenario a schedule file is flown in: ``--scenario``, else the file's ``scenario``
    key when it names a shipped scenario, else seed; with the file's planning options
    (``planning``: stall_aware, and for the geometric sun day_of_year and latitude_deg)
    applied, so a replay flies what was planned."""
    from ..physics.solar import GEOMETRIC
    from .scenario import load_scenario, shipped_scenarios

    named = doc.get("scenario") if isinstance(doc, dict) else None
    scenario = load_scenario(scenario_option or (named if named in shipped_scenarios() else "seed"))
    planning = doc.get("planning") if isinstance(doc, dict) else None
    if isinstance(planning, dict) and isinstance(planning.get("stall_aware"), bool):
        scenario = scenario.with_options(stall_aware=planning["stall_aware"])
    if isinstance(planning, dict) and scenario.sun.model == GEOMETRIC:
        day, lat = planning.get("day_of_year"), planning.get("latitude_deg")
        scenario = scenario.with_options(
            day_of_year=day if isinstance(day, (int, float)) and 1 <= day < 367 else None,
            latitude_deg=lat if isinstance(lat, (int, float)) and -90 < lat < 90 else None,
        )
    wind = planning.get("wind") if isinstance(planning, dict) else None
    if isinstance(wind, dict):
        scenario = _planned_wind(scenario, wind)
    return scenario


def _planned_wind(scenario, wind):
    """``scenario`` with the wind a schedule was planned in (its ``planning.wind``), where the
    schedule names a kind or file that can be used here; else the scenario's own."""
    from ..winds import ERA5, ERROR_MODELS, GENERATIVE, PROFILE

    kind, seed, path = wind.get("kind"), wind.get("wind_seed"), wind.get("path")
    seed = seed if isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**32 else None
    error_model = wind.get("error_model") if wind.get("error_model") in ERROR_MODELS else None
    if kind == GENERATIVE:
        return scenario.with_wind(GENERATIVE, seed, error_model)
    if kind in (PROFILE, ERA5) and isinstance(path, str) and Path(path).exists():
        return scenario.with_wind(path, seed, error_model)
    if kind == scenario.wind.kind and error_model not in (None, scenario.forecast_error_model):
        return scenario.with_wind(None, None, error_model)
    return scenario


def add_weather_options(parser, planning=False, truth=False, evaluate=True):
    """The wind options: --wind, --wind-seed; a planner's --members, --risk; --eval-truths
    unless ``evaluate`` is False; a flight's --truth-seed."""
    g = parser.add_argument_group("weather: the forecast the planner sees and the truth the aircraft flies in")
    g.add_argument(
        "--wind",
        metavar="KIND|PATH",
        help="wind field: linear-shear, generative, or a wind file (.csv/.toml profile, .nc ERA5) "
        "(default: the scenario's [wind])",
    )
    g.add_argument(
        "--wind-seed",
        type=nonnegative_int,
        metavar="N",
        help="weather situation of a generative wind (default: the scenario's)",
    )
    if planning:
        g.add_argument(
            "--members",
            type=positive_int,
            default=1,
            metavar="M",
            help="optimise against M forecast members at once (default: 1, the central forecast)",
        )
        g.add_argument(
            "--risk",
            default="cvar:0.9",
            metavar="mean|cvar:A|worst",
            help="risk measure over the members (default: cvar:0.9, the mean of the worst 10 %%)",
        )
    if evaluate:
        g.add_argument(
            "--eval-truths",
            type=nonnegative_int,
            metavar="K",
            help="judge the plan on K truths it never saw (default: 20, or 0 for a replanned flight, where "
            "each truth is a whole replanned flight; 0: none)",
        )
    if truth:
        g.add_argument(
            "--truth-seed",
            type=nonnegative_int,
            default=0,
            metavar="N",
            help="the truth the aircraft flies in (default: 0; the forecast itself without a forecast-error model)",
        )


def apply_weather_options(scenario, args):
    """``scenario`` with --wind and --wind-seed applied and its wind read (InputError now,
    before anything runs or is written)."""
    wind, seed = getattr(args, "wind", None), getattr(args, "wind_seed", None)
    if wind is not None or seed is not None:
        from ..winds import GENERATIVE

        if wind is None and seed is not None and scenario.wind.kind != GENERATIVE:
            raise InputError(
                f"--wind-seed: the {scenario.wind.kind} wind has no weather situations (use --wind generative)"
            )
        scenario = scenario.with_wind(wind, seed)
    _ = scenario.weather.forecast  # read the wind file / decode the situation now
    members = getattr(args, "members", 1)
    if members > 1000:
        raise InputError(f"--members: {members} is more than 1000")
    if hasattr(args, "eval_truths") and args.eval_truths is None:
        args.eval_truths = 0 if getattr(args, "replan_every", None) else 20
    if getattr(args, "eval_truths", 0) > 1000:
        raise InputError(f"--eval-truths: {args.eval_truths} is more than 1000")
    return scenario


def wind_record(scenario):
    """The schedule file's ``planning.wind``: what a replay needs to fly the planned wind."""
    w = scenario.wind
    out = {"kind": w.kind, "error_model": scenario.forecast_error_model}
    if w.kind == "generative":
        out["wind_seed"] = w.wind_seed
    if w.path:
        out["path"] = str(Path(w.path).resolve())
    return out


def evaluation_lines(scenario, members, truths):
    """The summary's lines (a list) of the members' spread and the held-out truths (Evaluations or None)."""
    lines = []
    if members:
        lines.append(distribution_line("Members", members.summary()))
    if truths and not scenario.weather.has_error:
        lines.append(
            "  Held-out truths        none differ: this scenario has no forecast-error model (truth = forecast)"
        )
    elif truths:
        lines.append(distribution_line("Held-out truths", truths.summary()))
    return lines


def truth_figures(scenario, truths, planned):
    """{"fig6_truths.png": figure} when there are truths that differ from the forecast."""
    if not truths or not scenario.weather.has_error:
        return {}
    from .figures import plot_truths

    return {"fig6_truths.png": plot_truths(scenario, truths, planned)}


def distribution_line(label, summary):
    """One line of a truths/members distribution (median / p10 / worst)."""
    d = summary

    def triple(key, fmt):
        v = d[key]
        return f"{v['median']:{fmt}} / {v['p10']:{fmt}} / {v['worst']:{fmt}}"

    return (
        f"  {label:<16s} {d['count']} flights, median / p10 / worst: TWR50 {triple('time_in_station_pct', '.1f')} %, "
        f"avg distance {triple('avg_distance_km', '.2f')} km, min SoC {triple('min_soc_pct', '.1f')} %, "
        f"survived {d['survived_pct']:.0f} %"
    )


def add_schedule_options(parser):
    """--schedule FILE or --controller NAME: what a flight flies (one of them)."""
    from ..planning.control import CONTROLLERS

    g = parser.add_mutually_exclusive_group(required=True)
    g.add_argument("--schedule", metavar="FILE", help="schedule JSON (aether-schedule/1 or /2)")
    g.add_argument(
        "--controller",
        choices=CONTROLLERS,
        help="fly an operator's rule instead of a schedule: orbit (a steady orbit at the band's floor) or gravity "
        "(the same orbit, climbing with the power the full battery would curtail, gliding back at night)",
    )


def flown_label(args):
    """What a flight flies, for its report: the schedule file or the controller."""
    return str(args.schedule) if getattr(args, "schedule", None) else f"controller {args.controller}"


def schedule_document(args):
    """The parsed --schedule file ({} when the flight flies a --controller)."""
    from ..planning.schedule import read_schedule_document

    return read_schedule_document(args.schedule) if getattr(args, "schedule", None) else {}


def schedule_inputs(args):
    """(scenario, schedule) of a command's --schedule (or --controller) and --scenario, with
    --hours and --rate-hz checked where the command has them; InputError before anything
    runs. A controller flies in --scenario (default seed) for --hours (default the mission)."""
    from ..planning.schedule import schedule_from_dict

    hours = getattr(args, "hours", None)
    if hours is not None and hours > MAX_HORIZON_H:
        raise InputError(f"--hours: {hours:g} h is longer than the {MAX_HORIZON_H:g} h limit (90 days)")
    if getattr(args, "controller", None):
        from ..planning.control import rule_schedule
        from .scenario import load_scenario

        scenario = load_scenario(args.scenario or "seed")
        schedule = rule_schedule(scenario, args.controller, hours)
    else:
        doc = schedule_document(args)
        scenario = scenario_for_schedule(args.scenario, doc)
        schedule = schedule_from_dict(doc, args.schedule, scenario)
    rate_hz = getattr(args, "rate_hz", None)
    if rate_hz is not None and not 10 <= rate_hz <= 1000:
        raise InputError(f"--rate-hz: {rate_hz:g} Hz is outside 10-1000 Hz")
    return scenario, schedule


def default_out(scenario_name, kind):
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = Path("runs") / f"{scenario_name}-{kind}-{stamp}"
    out, n = base, 1
    while out.exists():
        n += 1
        out = base.with_name(f"{base.name}-{n}")
    return out


def _terminate(signum, frame):
    raise Terminated


def run(main, argv):
    """Call ``main(argv)``; bad input becomes one line on stderr and exit status 2, Ctrl-C
    (SIGINT) exit status 130 and SIGTERM 143, with what was written."""
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return main(argv)
    except SystemExit as exc:  # argparse: --help, --version and option errors
        return exc.code
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt as exc:
        return _stopped("interrupted", 128 + signal.SIGINT, exc)
    except Terminated as exc:
        return _stopped("terminated", 128 + signal.SIGTERM, exc)
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): stop quietly
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _stopped(what, status, exc):
    # a signal that came while an output folder was moved into place is raised after the
    # move, with the folder (storage.OutputDir.commit): it is complete
    written = getattr(exc, "written", None)
    print(f"{what}: " + (f"{written}/ was complete and is kept" if written else "nothing written"), file=sys.stderr)
    return status


def write_outputs(
    out_dir,
    force,
    files,
    scenario,
    traj,
    metrics,
    plan=None,
    schedule=None,
    figures=True,
    extra_figures=None,
    csv_every=1,
    expected=None,
    output=None,
):
    """Write ``files`` {name: text}, trajectory.csv, metrics.json and the figures atomically.
    ``extra_figures()`` returns more {name: figure} when figures are drawn. ``expected`` is
    what the command's first check_output_dir saw in ``out_dir``: --force replaces that run,
    and the write fails if another run wrote there since. ``output``: an OutputDir the
    command opened already (files streamed into it while it ran), committed here."""
    figs = {}
    if figures:
        from .figures import figures as make_figures  # matplotlib only when figures are drawn
        from .figures import save_figure

        figs = make_figures(scenario, traj, metrics, plan=plan, schedule=schedule)
        if extra_figures is not None:
            figs.update(extra_figures())
    names = list(files) + ["trajectory.csv", "metrics.json"]
    if output is None:
        checked = check_output_dir(out_dir, names + list(figs), force)
        output = OutputDir(out_dir, checked if expected is None else expected)
    with output as out:
        for name, text in files.items():
            out.write(name, text)
        out.write("trajectory.csv", trajectory_csv_text(traj, csv_every))
        out.write("metrics.json", json_text(metrics))
        for name, fig in figs.items():
            save_figure(fig, out.file(name))
        return out.commit()


def _ok(flag):
    return "OK  " if flag else "FAIL"


def summary_table(scenario, metrics):
    """The document's mission success indicators, as lines of text."""
    m, st = metrics, scenario.station
    t_min = m["min_soc_time_h"]
    stall_note = "penalised" if scenario.cost.stall_penalty else "not penalised"
    return "\n".join(
        [
            "Mission success indicators",
            f"  Battery          {_ok(m['battery_ok'])}  min SoC {m['min_soc_pct']:.1f} % at "
            f"{int(t_min) % 24:02d}:{int(round(60 * (t_min % 1))) % 60:02d} (day {int(t_min // 24) + 1}), "
            f"final {m['final_soc_pct']:.1f} % (floor {100 * scenario.battery.min_soc:g} %)",
            f"  Altitude         {_ok(m['altitude_ok'])}  {m['altitude_min_m'] / 1000:.2f} - "
            f"{m['altitude_max_m'] / 1000:.2f} km "
            f"(band {st.altitude_min_m / 1000:g} - {st.altitude_max_m / 1000:g} km), "
            f"{m['altitude_violation_s']:.0f} s outside",
            f"  Station-keeping  {_ok(m['station_ok'])}  avg {m['avg_distance_km']:.2f} km, max "
            f"{m['max_distance_km']:.2f} km, "
            f"TWR50 {m['time_in_station_pct']:.1f} % (radius {st.radius_m / 1000:g} km)",
            f"  Stall                  {m['stall_time_pct']:.1f} % of the time above CL_max "
            f"{scenario.airframe.cl_max:g} "
            f"(max CL {m['max_cl']:.2f}, {stall_note})",
            f"  Energy                 solar {m['solar_energy_kwh']:.2f} kWh, consumed "
            f"{m['consumed_energy_kwh']:.2f} kWh, "
            f"curtailed {m['curtailed_energy_kwh']:.2f} kWh, ledger error {m['energy_ledger_error_pct']:.1e} %",
            f"  Total energy           {m['initial_total_energy_kwh']:.2f} -> {m['final_total_energy_kwh']:.2f} kWh "
            f"(battery plus height above the floor; height {m['final_potential_energy_kwh']:.2f} kWh at the end)",
            f"  Cost                   {m['cost']:.6g}" + ("" if math.isfinite(m["cost"]) else " (not finite)"),
        ]
    )


def endurance_line(metrics, days):
    """The summary's line of a flight's days: endurance, the failure, the worst day."""
    f = metrics["failure"]
    ended = f"{f['kind']} failure at {f['time_h']:.2f} h: {f['detail']}" if f else "no failure"
    worst = min(days, key=lambda d: d["min_soc_pct"]) if days else None
    low = f", lowest SoC {worst['min_soc_pct']:.1f} % on day {worst['day']}" if worst and len(days) > 1 else ""
    return f"  Endurance              {metrics['endurance_days']:.2f} days, {ended}{low}"


def rule_line(rule):
    """The summary's line of the better operator's rule on the same weather
    (``evaluation.rule_report``) and what the plan gained over it."""
    g = rule["gain"]
    return (
        f"  Operator's rule        {rule['controller']} ({rule['model']}, same weather): min SoC "
        f"{rule['min_soc_pct']:.1f} % (this {g['min_soc_pct']:+.2f} pp), total energy at the end "
        f"{rule['final_total_energy_kwh']:.2f} kWh (this {g['final_total_energy_kwh']:+.2f}), avg distance "
        f"{rule['avg_distance_km']:.2f} km"
    )


def duration_h(text):
    """A duration with its unit, as --replan-every and --horizon take it: ``1h``, ``90min``,
    ``600s`` (a bare number is hours) -> hours."""
    t = str(text).strip().lower()
    for suffix, scale in (("min", 1 / 60), ("h", 1.0), ("s", 1 / 3600)):
        if t.endswith(suffix):
            t, factor = t[: -len(suffix)].strip(), scale
            break
    else:
        factor = 1.0
    try:
        value = float(t) * factor
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a duration such as 1h, 30min or 600s, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a duration > 0, got {text}")
    return value


def add_replan_options(parser):
    """--replan-every, --horizon and, for robust replanning, --members and --risk."""
    g = parser.add_argument_group("replanning in flight (receding horizon)")
    g.add_argument(
        "--replan-every",
        type=duration_h,
        metavar="T",
        help="re-optimise every T of flight time from the state flown, on the forecast issued then (e.g. 1h)",
    )
    g.add_argument(
        "--horizon",
        type=duration_h,
        default=24.0,
        metavar="T",
        help="how far each replan looks ahead, cut at the mission's end (default: 24h)",
    )
    g.add_argument(
        "--members", type=positive_int, default=1, metavar="M", help="replan against M forecast members (default: 1)"
    )
    g.add_argument(
        "--risk", default="cvar:0.9", metavar="mean|cvar:A|worst", help="risk over the members (default: cvar:0.9)"
    )
    g.add_argument(
        "--replan-when",
        choices=("always", "changed"),
        help="replan at every interval, or only when the plan no longer holds (its horizon runs out, the state "
        "drifted from it, or in the new forecast it ends worse); default: changed for flights over 48 h, else always",
    )


def mission_days(text):
    """--days: a number of days in (0, MAX_MISSION_DAYS]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of days, got {text!r}") from None
    if not 0 < value <= MAX_MISSION_DAYS:  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be in (0, {MAX_MISSION_DAYS}] days, got {text}")
    return value


def add_length_options(parser, what="flight"):
    """--hours H or --days N: how long the flight is (default: its schedule's horizon); a
    longer flight flies a day's schedule day after day and, with --days, ends at its first
    failure (``endurance``)."""
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--hours", type=positive_float, help=f"{what} length [h] (default: the schedule's horizon)")
    g.add_argument(
        "--days",
        type=mission_days,
        metavar="N",
        help=f"a mission of N days (up to {MAX_MISSION_DAYS}) that ends at its first failure: the schedule flown day "
        "after day, days.csv and the days figure (see docs/endurance.md)",
    )


def flight_hours(args, schedule):
    """The flight's length [h] from --days / --hours, or the schedule's horizon; --days also
    sets args.hours, which the replanner and the reports read."""
    if getattr(args, "days", None) is not None:
        args.hours = 24.0 * args.days
    hours = getattr(args, "hours", None)
    return schedule.duration_h if hours is None else float(hours)


def flight_mission(args, scenario, schedule):
    """(scenario, hours): the flight's length (``flight_hours``) and the scenario with its
    mission, and so its weather, stretched over the flight when the flight is longer."""
    hours = flight_hours(args, schedule)
    if hours > scenario.mission.duration_h + 1e-9:
        scenario = scenario.with_options(hours=hours)
    return scenario, hours


def make_replanner(scenario, schedule, args, doc=None, closed_loop=None):
    """The Replanner of the command's --replan-every/--horizon/--members/--risk (None without
    --replan-every); InputError when they do not fit the mission. Its optimiser seed is the
    schedule file's ``seed`` (0 when it has none)."""
    if args.replan_every is None:
        for flag, value, default in (
            ("--horizon", args.horizon, 24.0),
            ("--members", args.members, 1),
            ("--replan-when", args.replan_when, None),
        ):
            if value != default:
                raise InputError(f"{flag}: needs --replan-every")
        return None
    from ..planning.control import Replanner

    seed = doc.get("seed") if isinstance(doc, dict) else None
    seed = seed if isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**32 else 0
    return Replanner(
        scenario,
        schedule,
        args.replan_every,
        args.horizon,
        members=args.members,
        risk=args.risk,
        truth_seed=getattr(args, "truth_seed", 0),
        seed=seed,
        closed_loop=closed_loop,
        hours=getattr(args, "hours", None) or schedule.duration_h,
        when=args.replan_when or ("changed" if (getattr(args, "hours", None) or 0) > LONG_FLIGHT_H else "always"),
    )


def replanning_report(records, args, replanner=None):
    """metrics.json's "replanning" object: the plans (``control.PlanRecord``, the first made
    before take-off) of the command's --replan-every / --horizon / --members / --risk; with
    the ``replanner``, when it replanned and how many replanning times kept the plan."""
    from ..evaluation.truths import distribution

    kept = {} if replanner is None else {"when": replanner.when, "kept": replanner.kept}
    records = list(records)[1:]
    walls = [r.wall_s for r in records]
    return {
        "every_h": args.replan_every,
        "horizon_h": args.horizon,
        "members": args.members,
        "risk": args.risk,
        "plans": len(records),
        "failed": sum(not r.success for r in records),
        "wall_s_total": float(sum(walls)),
        "wall_s_median": distribution(walls, "high")["median"] if walls else 0.0,
        "wall_s_max": float(max(walls)) if walls else 0.0,
        **kept,
    }


def add_mavlink_options(p, what):
    """The live-telemetry options of fly and replay."""
    g = p.add_argument_group("MAVLink telemetry (docs/mavlink.md)")
    g.add_argument(
        "--mavlink",
        action="append",
        metavar="URL",
        help=f"stream the {what} to a ground station: udpout:HOST:PORT (QGroundControl on this "
        "machine: udpout:127.0.0.1:14550), udpin:HOST:PORT, udpbcast:ADDR:PORT, tcp:HOST:PORT or "
        "tcpin:HOST:PORT; repeatable",
    )
    unpaced = "; without --mavlink the flight runs as fast as it can" if what == "flight" else ""
    g.add_argument(
        "--speed",
        type=_parse_speed,
        metavar="X|max",
        help=f"with --mavlink: X times real time (default: 1, real time; max: as fast as it can{unpaced})",
    )
    g.add_argument(
        "--high-latency",
        nargs="?",
        const="also",
        choices=("also", "only"),
        help="with --mavlink: send HIGH_LATENCY2 every 5 s of wall time besides the full stream "
        "(only: instead of it, as over a satellite link)",
    )
    g.add_argument(
        "--signing-key",
        metavar="FILE",
        help="with --mavlink: sign every packet (MAVLink 2) and drop inbound packets that are unsigned "
        "or signed with another key; FILE holds 64 hex digits, a passphrase (hashed with SHA-256, "
        "as QGroundControl and MAVProxy do) or 32 raw bytes",
    )


def mavlink_settings(args):
    """(endpoints, signing key or None, speed or None for unpaced) of the telemetry options;
    InputError when they are unusable, before anything is flown or written."""
    from ..mavlink import load_signing_key, parse_endpoint

    if not args.mavlink:
        for flag, value in (
            ("--speed", args.speed),
            ("--high-latency", args.high_latency),
            ("--signing-key", args.signing_key),
        ):
            if value is not None:
                raise InputError(f"{flag} needs --mavlink (without it the flight runs as fast as it can)")
        return (), None, None
    endpoints = [parse_endpoint(url) for url in args.mavlink]
    key = load_signing_key(args.signing_key) if args.signing_key else None
    speed = 1.0 if args.speed is None else args.speed
    return endpoints, key, (None if math.isinf(speed) else speed)


def mavlink_summary(report, tlog_label="flight.tlog"):
    """The MAVLink report as text lines (tlog, then every live output and the inbound counts)."""
    t = report["tlog"]
    lines = [f"  MAVLink                {tlog_label} {t['packets']} packets, {t['bytes'] / 1e6:.2f} MB"]
    for o in report.get("outputs", ()):
        lines.append(
            f"  {o['url']:<22} {o['packets_sent']} packets sent, {o['send_errors']} send errors, "
            f"{o['send_dropped']} dropped" + (f" (last error: {o['last_error']})" if o["last_error"] else "")
        )
    if "outputs" in report:
        r = report["inbound_rejected"]
        lines.append(
            f"  {'inbound':<22} {report['inbound_accepted']} accepted, {sum(r.values())} rejected "
            f"({r['unsigned']} unsigned, {r['bad_signature']} bad signature, {r['malformed']} malformed); "
            f"{report['replies_sent']} replies" + (", signed" if report["signing"] else "")
        )
    return "\n".join(lines)


def _parse_speed(text):
    from ..mavlink.telemetry import parse_speed  # MAVLink only when it is asked for

    return parse_speed(text)

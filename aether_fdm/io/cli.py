"""The command-line tools' arguments: options, their checks, and running a command (errors as one
line, signals, exit statuses)."""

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
from ..planning.schedule import MAX_HORIZON_H, MAX_MISSION_DAYS, MIN_SEGMENT_H
from ..winds.turbulence import MAX_DISSIPATION_WKG

MIN_FLIGHT_H = MIN_SEGMENT_H  # the shortest flight: a minute, the kinematic model's step

EXIT_INPUT = 2  # bad input: one-line error, nothing written


_INVOKED_AS = {}  # the command's module name -> what the user typed (``aether fly``), set by ``aether``


def invoked_as(module_prog, typed):
    """Name the command ``typed`` in the help and errors of the parser whose prog is ``module_prog``."""
    _INVOKED_AS[module_prog] = typed


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors that point to --help; its usage and examples name the
    command as the user typed it (``aether fly`` or ``python -m aether_fdm.fly``)."""

    def __init__(self, prog=None, epilog=None, **kwargs):
        typed = _INVOKED_AS.get(prog)
        if typed:
            epilog = epilog.replace(prog + " ", typed + " ") if epilog else epilog
            prog = typed
        super().__init__(prog=prog, epilog=epilog, **kwargs)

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


def turbulence_option(text):
    """--turbulence: JSBSim's MIL-F-8785C severity 0-7, ``layers`` (the stratosphere's turbulent
    layers at their measured dissipation rates) or ``layers:EPS`` (every layer at EPS W/kg);
    returns the severity or ("layers", EPS or None)."""
    name, _, rate = text.partition(":")
    if name == "layers":
        if not rate:
            return ("layers", None)
        try:
            eps = float(rate)
        except ValueError:
            raise argparse.ArgumentTypeError(f"layers:EPS wants a dissipation rate in W/kg, got {rate!r}") from None
        if not (math.isfinite(eps) and 0 < eps <= MAX_DISSIPATION_WKG):
            raise argparse.ArgumentTypeError(f"layers:EPS must be in (0, {MAX_DISSIPATION_WKG:g}] W/kg, got {rate}")
        return ("layers", eps)
    if text.isdigit() and int(text) <= 7:
        return int(text)
    raise argparse.ArgumentTypeError(f"expected a severity 0-7, layers or layers:EPS, got {text!r}")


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


def add_schedule_options(parser):
    """--schedule FILE or --controller NAME: what a flight flies (one of them)."""
    from ..planning.rules import CONTROLLERS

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
    from .scenario import scenario_for_schedule

    hours = getattr(args, "hours", None)
    if hours is not None and hours > MAX_HORIZON_H:
        raise InputError(f"--hours: {hours:g} h is longer than the {MAX_HORIZON_H:g} h limit (90 days)")
    if getattr(args, "controller", None):
        from ..planning.rules import rule_schedule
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
    """--days: a number of days in [one minute, MAX_MISSION_DAYS]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of days, got {text!r}") from None
    if not MIN_FLIGHT_H / 24.0 <= value <= MAX_MISSION_DAYS:  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be in [{MIN_FLIGHT_H / 24.0:.3g}, {MAX_MISSION_DAYS}] days (one minute "
                                         f"to {MAX_MISSION_DAYS} days), got {text}")  # fmt: skip
    return value


def flight_length_h(text):
    """--hours: a flight of at least a minute (the models' step), in hours."""
    value = positive_float(text)
    if value < MIN_FLIGHT_H:
        raise argparse.ArgumentTypeError(f"must be at least one minute ({MIN_FLIGHT_H:.4g} h), got {text}")
    return value


def add_length_options(parser, what="flight"):
    """--hours H or --days N: how long the flight is (default: its schedule's horizon); a
    longer flight flies a day's schedule day after day and, with --days, ends at its first
    failure (``endurance``)."""
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--hours", type=flight_length_h, help=f"{what} length [h] (default: the schedule's horizon)")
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


def _parse_speed(text):
    from ..mavlink.telemetry import parse_speed  # MAVLink only when it is asked for

    return parse_speed(text)


def replans(scenario, args):
    """Whether the command replans (--replan-every), its --horizon/--members/--risk/
    --replan-when checked against the mission first (InputError naming the option; without
    --replan-every the others are refused): what ``make_replanner`` checks, without making
    one (a Replanner flies the plan before take-off over the whole mission)."""
    if args.replan_every is None:
        for flag, value, default in (
            ("--horizon", args.horizon, 24.0),
            ("--members", args.members, 1),
            ("--replan-when", args.replan_when, None),
        ):
            if value != default:
                raise InputError(f"{flag}: needs --replan-every")
        return False
    from ..planning.control import REPLAN_WHEN, check_replanning
    from ..planning.planner import parse_risk

    check_replanning(scenario, args.replan_every, args.horizon)
    if args.replan_when is not None and args.replan_when not in REPLAN_WHEN:
        raise InputError(f"--replan-when: {args.replan_when!r}: expected one of {', '.join(REPLAN_WHEN)}")
    parse_risk(args.risk)
    return True


def make_replanner(scenario, schedule, args, doc=None, closed_loop=None):
    """The Replanner of the command's --replan-every/--horizon/--members/--risk (None without
    --replan-every); InputError when they do not fit the mission (``replans``). Its optimiser
    seed is the schedule file's ``seed`` (0 when it has none)."""
    if not replans(scenario, args):
        return None
    from ..planning.control import Replanner, default_when
    from ..planning.schedule import planned_seed

    return Replanner(
        scenario,
        schedule,
        args.replan_every,
        args.horizon,
        members=args.members,
        risk=args.risk,
        truth_seed=getattr(args, "truth_seed", 0),
        seed=planned_seed(doc),
        closed_loop=closed_loop,
        hours=getattr(args, "hours", None) or schedule.duration_h,
        when=args.replan_when or default_when(getattr(args, "hours", None)),
    )


def replanning_report(records, args, replanner=None):
    """metrics.json's "replanning" object of the command's --replan-every / --horizon /
    --members / --risk (``metrics.replanning_report``)."""
    from ..evaluation.metrics import replanning_report as report

    return report(records, args.replan_every, args.horizon, args.members, args.risk, replanner)

"""``python -m aether_fdm.replay``: replay a flight.tlog to ground stations, as the vehicle would.

The replayed vehicle behaves like the live one (docs/mavlink.md): the tlog's latest state
of every streamed message goes out at the live wall-clock rates, STATUSTEXTs as they come,
and requests are answered from what the tlog holds (its parameters, mission and fence
items, AUTOPILOT_VERSION, HOME_POSITION). A replanned flight's tlog announces each new
mission (a MISSION_COUNT with its opaque id, then its items): the replay serves each from
the record that announced it, so the mission a ground station downloads is always the one
the replayed MISSION_CURRENT names, as it was in flight.
"""

import argparse
import sys
import time

from .errors import InputError
from .io.cli import (
    Parser,
    add_mavlink_options,
    run,
)
from .io.report import mavlink_summary

EXAMPLES = """
examples:
  python -m aether_fdm.replay runs/fly/flight.tlog --mavlink udpout:127.0.0.1:14550
  python -m aether_fdm.replay flight.tlog --mavlink udpout:127.0.0.1:14550 --speed 120
  python -m aether_fdm.replay flight.tlog --mavlink tcpin:0.0.0.0:5760 --high-latency only

the tlog's time is simulated time: --speed 1 replays a 24 h flight in 24 h, --speed 120 in
12 min. exit status: 0 replayed to the end, 130 interrupted (Ctrl-C), 2 bad input (a
missing or corrupt tlog, a bad connection string or key file: one line on stderr).
"""


def parser():
    p = Parser(
        prog="python -m aether_fdm.replay",
        description="Replay a flight.tlog (written by python -m aether_fdm.fly, or another tool's tlog) to "
        "MAVLink ground stations at a chosen speed.",
        epilog=EXAMPLES,
        formatter_class=lambda prog: argparse.RawDescriptionHelpFormatter(prog, max_help_position=32),
    )
    p.add_argument("tlog", metavar="FILE.tlog", help="the telemetry log")
    p.add_argument("--quiet", action="store_true", help="no report at the end")
    add_mavlink_options(p, "replay")
    return p


MISSION_KINDS = ("MISSION_COUNT", "MISSION_ITEM_INT")


def vehicle_system(tlog):
    """The system id of the tlog's vehicle (its first heartbeat that is not a ground station's), or None."""
    from .mavlink.messages import mavlink

    for _, msg in tlog.decode({mavlink.MAVLINK_MSG_ID_HEARTBEAT}):
        if msg.type != mavlink.MAV_TYPE_GCS:
            return msg.get_srcSystem()
    return None


def vehicle_info(tlog, system=None):
    """VehicleInfo of the start of a tlog: the last value of each parameter, the first mission
    of each type it announced (MISSION_COUNT and items: its opaque id too), or else the items it
    holds of that type (older tlogs, other tools'); only ``system``'s messages when given."""
    from .mavlink import VehicleInfo, autopilot_version
    from .mavlink.messages import mavlink
    from .mavlink.vehicle import MissionLog

    ids = {
        mavlink.MAVLINK_MSG_ID_PARAM_VALUE,
        mavlink.MAVLINK_MSG_ID_MISSION_COUNT,
        mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT,
        mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
        mavlink.MAVLINK_MSG_ID_HOME_POSITION,
    }
    params, version, home = {}, None, None
    log, missions, mission_ids = MissionLog(), {}, {}
    for _, msg in tlog.decode(ids):
        if system is not None and msg.get_srcSystem() != system:
            continue
        kind = msg.get_type()
        if kind == "PARAM_VALUE":
            params[msg.param_id] = (msg.param_index, float(msg.param_value))
        elif kind in MISSION_KINDS:
            plan = log.add(msg)
            if plan is not None and plan[0] not in missions:  # the first of its type: the start's
                mission_type, items, opaque_id = plan
                missions[mission_type], mission_ids[mission_type] = items, opaque_id
        elif kind == "AUTOPILOT_VERSION":
            version = msg
        elif home is None:
            home = msg
    ordered = tuple((name, value) for name, (_, value) in sorted(params.items(), key=lambda kv: kv[1][0]))
    missions = {**log.loose_missions(), **missions}
    return VehicleInfo(ordered, missions, version or autopilot_version(), home, mission_ids)


class TextChunks:
    """STATUSTEXTs as whole texts: one with id 0 is whole, the chunks of an id are whole at the
    first shorter than 50 characters. A few texts wait at once, each of a bounded length."""

    MAX_WAITING, MAX_CHUNKS = 8, 16

    def __init__(self):
        self.waiting = {}  # id -> [chunk messages]

    def add(self, msg):
        if not msg.id:
            return (msg,)
        chunks = self.waiting.pop(msg.id, [])[: self.MAX_CHUNKS - 1] + [msg]
        if len(msg.text) < 50:
            return tuple(chunks)
        self.waiting[msg.id] = chunks  # the latest last
        if len(self.waiting) > self.MAX_WAITING:
            self.waiting.pop(next(iter(self.waiting)))
        return None


def main(argv=None):
    args = parser().parse_args(argv)
    from .io.cli import mavlink_settings
    from .mavlink import Vehicle, open_links, read_tlog, stream_rates
    from .mavlink.messages import with_extensions
    from .mavlink.telemetry import text_kind, wait_until
    from .mavlink.tlog import MAX_STEP_S
    from .mavlink.vehicle import MissionLog

    if not args.mavlink:
        raise InputError("--mavlink: give at least one ground station to replay to (e.g. udpout:127.0.0.1:14550)")
    endpoints, key, speed = mavlink_settings(args)
    tlog = read_tlog(args.tlog)
    rates = stream_rates(args.high_latency)
    from .mavlink.messages import mavlink

    if args.high_latency and not any(True for _ in tlog.decode({mavlink.MAVLINK_MSG_ID_HIGH_LATENCY2})):
        raise InputError(f"{args.tlog}: holds no HIGH_LATENCY2; fly with --high-latency to record them")
    info = vehicle_info(tlog, vehicle_system(tlog))
    times, jumps = tlog.timeline()
    if jumps:
        print(
            f"warning: {args.tlog}: the log's clock steps back or more than {MAX_STEP_S / 3600:g} h ahead at "
            f"{len(jumps)} record(s) (the first: record {jumps[0] + 1}); replayed without waiting for those steps",
            file=sys.stderr,
        )
    vehicle = Vehicle(open_links([e.text for e in endpoints]), info, key=key, rates=rates)
    latest = {}
    source = latest.get
    missions, texts = MissionLog(), TextChunks()
    t0 = time.monotonic()
    replayed = skipped = 0
    status = 0
    system = None  # the vehicle's system id: the first autopilot heartbeat's
    last_us = 0  # on the replay clock (timeline): us after the first record
    try:
        for last_us, msg in tlog.decode(times=times):
            if system is None and msg.get_type() == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS:
                system = msg.get_srcSystem()
            if system is not None and msg.get_srcSystem() != system:
                skipped += 1  # a ground station's packets in the log
                continue
            if speed is not None:
                wait_until(t0 + last_us / 1e6 / speed, vehicle, source)
            kind = msg.get_type()
            if kind == "STATUSTEXT":
                whole = texts.add(msg)
                if whole is not None:
                    vehicle.statustext(whole, kind=text_kind("".join(m.text for m in whole)))
            elif kind in rates or kind == "HOME_POSITION":
                latest[kind] = with_extensions(msg)  # MISSION_CURRENT with its plan ids
            elif kind in MISSION_KINDS:
                plan = missions.add(msg)
                if plan is not None:  # a mission the flight announced: served from here on
                    vehicle.set_mission(*plan)
            replayed += 1
            vehicle.service(source)
        vehicle.flush_text()  # the last STATUSTEXT (flight ended / lost) may still be waiting
        if "HEARTBEAT" in latest:
            vehicle.send_all(latest["HEARTBEAT"])  # the final state (POWEROFF / EMERGENCY) once more
    except KeyboardInterrupt:
        status = 130
    finally:
        vehicle.close()
    if not args.quiet:
        span_h = last_us / 3.6e9
        wall = time.monotonic() - t0
        pace = "as fast as it can" if speed is None else f"{speed:g}x real time"
        print(
            f"Aether replay: {args.tlog}, {span_h:.2f} h of flight in {wall:.1f} s ({pace}), {replayed} messages"
            + (f", {skipped} from other systems skipped" if skipped else "")
            + (", truncated last record dropped" if tlog.truncated else "")
            + (", interrupted" if status else "")
        )
        size = {"packets": len(tlog.records), "bytes": sum(len(p) + 8 for _, p in tlog.records)}
        print(mavlink_summary({"tlog": size, **vehicle.report()}, "tlog"))
    return status


if __name__ == "__main__":
    sys.exit(run(main, sys.argv[1:]))

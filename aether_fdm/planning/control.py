"""Command sources: what a flight asks, every guidance tick, for its commands.

A flight (kinematic or 6-DoF) asks its command source ``command(t_s, state)`` for the
schedule's (airspeed, heading, pitch) and segment at ``t_s`` seconds after the flight's
start, given the state it measured. Two sources:

- ``ScheduleCommands``: a schedule fixed before take-off (the behaviour of every flight
  before replanning existed, unchanged);
- ``Replanner``: receding-horizon control. Every ``every_h`` of flight time it re-optimises
  from the measured state (time, position, altitude, stored energy) over the next
  ``horizon_h`` (cut at the mission's end), on the forecast issued at that time (for a
  truth: truth minus a new error that grows from that issue time, ``Weather.
  forecast_issued``; with ``members`` > 1 an ensemble of draws around it), warm-started
  from its last plan shifted to now (plus the usual upwind-seeded particles; an energy plan
  with dawn and dusk segments, ``planner.segment_layout``, sampled at the new step's own
  segments). A horizon
  that ends before the mission does carries a terminal cost standing for the rest of the
  mission: lambda_periodic (max(0, SoC_ref - SoC_end)^2 + d_end^2), with SoC_ref the state
  of charge the plan made before take-off has at that hour; a horizon that reaches the
  mission's end has the scenario's own cost (its periodic term when it has one), so
  without forecast error a replan has nothing to change. A replanning step that fails (an
  error, or no finite cost) keeps the last plan and says so in its record; it never stops
  the flight. With ``when = "changed"`` (long missions) a replanning time replans only when
  the plan no longer holds (``Replanner.change``: its horizon runs out, the state drifted
  from what it predicted, or flown in the forecast issued now it would end worse than it was
  made to); else it keeps the plan.

Every plan is a ``PlanRecord`` (issue time, the state it started from, its schedule with
``start_time_h``, cost, success); ``plans.jsonl`` holds one per line.

The operator's rules, the baselines every plan is judged against, are ``rules``.
"""

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from . import guidance as gd
from .kinematics import command_rows, fly_swarm, initial_state, simulate_schedule, summarize
from .planner import Terminal, optimize_schedule, parse_risk, segment_layout
from .rules import CONTROLLERS, rule_schedule
from .schedule import PatternSchedule, repeated, schedule_from_dict
from .trajectory import CHANNELS, LONG_FLIGHT_H, FlightState, Trajectory

PLANS_FORMAT = "aether-plans/1"
REPLAN_WHEN = ("always", "changed")  # --replan-when: every interval, or when the plan no longer holds
DRIFT_SOC = 0.01  # the battery 1 point of SoC off the plan's prediction: replan
DRIFT_ALTITUDE_M = 200.0  # the altitude this far off the plan's
DRIFT_DISTANCE_M = 2000.0  # the distance from the station this far off the plan's
OUTCOME_PP = 0.5  # the plan flown in the new forecast this much worse (SoC, total energy) than planned
EPS_S = 1e-6  # clock tolerance when a replanning time is reached [s]


class ScheduleCommands:
    """A schedule fixed before take-off; segment k holds over [k, k + 1) segment_h after
    the schedule's start (``offset_s`` after the flight's)."""

    def __init__(self, schedule, offset_s=0.0):
        self.schedule = schedule
        self.controls = schedule.controls()  # the schedule's own: (K, 3) for format 1, command rows for 2
        self.rows = command_rows(self.controls[None])[0]
        self.segment_s = schedule.segment_h * 3600.0
        self.offset_s = float(offset_s)

    def segment(self, t_s, state=None):
        """(command row (``guidance.K_...``), segment) at ``t_s`` after the flight's start."""
        seg = min(int((t_s - self.offset_s) / self.segment_s), len(self.rows) - 1)
        return self.rows[seg], seg

    def command(self, t_s, state=None):
        """(airspeed [m/s], heading [rad], pitch [rad], segment) of a format-1 schedule at ``t_s``."""
        row, seg = self.segment(t_s, state)
        return row[gd.K_AIRSPEED], row[gd.K_HEADING], row[gd.K_PITCH], seg

    @property
    def records(self):
        return ()


@dataclass(frozen=True)
class PlanRecord:
    """One plan of a replanned flight."""

    index: int  # 0 = the plan made before take-off
    issued_h: float  # model time of issue [h]
    state: FlightState  # the state it was planned from
    schedule: object  # the plan (a Schedule or PatternSchedule), with its start_time_h
    horizon_h: float  # how far ahead it was optimised [h]
    cost: float  # its cost on the forecast it was planned on
    success: bool  # False: the step failed and the last plan was kept
    message: str  # what happened
    wall_s: float  # time the replanning step took [s]
    members: int = 1
    risk: str = "mean"
    planned: object = field(default=None, compare=False, repr=False)  # Trajectory: the plan flown on its forecast

    def to_dict(self):
        return {
            "index": self.index,
            "issued_h": self.issued_h,
            "state": {k: float(v) for k, v in self.state._asdict().items() if math.isfinite(v)},  # nan: not known
            "horizon_h": self.horizon_h,
            "cost": self.cost if math.isfinite(self.cost) else None,
            "success": self.success,
            "message": self.message,
            "wall_s": self.wall_s,
            "members": self.members,
            "risk": self.risk,
            "schedule": self.schedule.to_dict(),
        }


def plans_jsonl_text(records):
    """plans.jsonl: a header line, then one plan per line."""
    lines = [json.dumps({"format": PLANS_FORMAT, "plans": len(records)})]
    lines += [json.dumps(r.to_dict(), allow_nan=False) for r in records]
    return "\n".join(lines) + "\n"


def read_plans(path, scenario=None):
    """The PlanRecords of a plans.jsonl file (InputError naming the file and line)."""
    from ..io.files import read_input

    label = str(path)
    lines = read_input(path, "plans", text=True).splitlines()
    if not lines:
        raise InputError(f"{label}: empty plans file")
    try:
        header = json.loads(lines[0])
    except json.JSONDecodeError as exc:
        raise InputError(f"{label}: line 1: invalid JSON: {exc}") from None
    if not isinstance(header, dict) or header.get("format") != PLANS_FORMAT:
        raise InputError(f'{label}: line 1: format: expected "{PLANS_FORMAT}"')
    out = []
    for n, line in enumerate(lines[1:], start=2):
        where = f"{label}: line {n}"
        try:
            doc = json.loads(line)
            st = doc["state"]
            given = [k for k in FlightState._fields if k in st or k in FlightState._fields[:5]]  # older files: 5 fields
            state = FlightState(**{k: float(st[k]) for k in given})
            schedule = schedule_from_dict(doc["schedule"], f"{where}: schedule", scenario)
            cost = math.inf if doc["cost"] is None else float(doc["cost"])
            out.append(
                PlanRecord(
                    int(doc["index"]),
                    float(doc["issued_h"]),
                    state,
                    schedule,
                    float(doc["horizon_h"]),
                    cost,
                    bool(doc["success"]),
                    str(doc["message"]),
                    float(doc["wall_s"]),
                    int(doc["members"]),
                    str(doc["risk"]),
                )  # fmt: skip
            )
        except json.JSONDecodeError as exc:
            raise InputError(f"{where}: invalid JSON: {exc}") from None
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: not a plan record ({exc})") from None
    if len(out) != header.get("plans"):
        raise InputError(f"{label}: plans: the header says {header.get('plans')}, the file holds {len(out)}")
    return out


class Replanner:
    """Receding-horizon control (see the module doc): a command source that replans, every
    ``every_h`` until the flight's end (``hours`` after the start, default the mission's)."""

    def __init__(
        self,
        scenario,
        schedule,
        every_h,
        horizon_h,
        members=1,
        risk="cvar:0.9",
        truth_seed=0,
        seed=0,
        closed_loop=None,
        planner=optimize_schedule,
        hours=None,
        when="always",
    ):
        check_replanning(scenario, every_h, horizon_h)
        if when not in REPLAN_WHEN:
            raise InputError(f"--replan-when: {when!r}: expected one of {', '.join(REPLAN_WHEN)}")
        self.when = when
        self.kept = 0  # replanning times at which ``when = "changed"`` kept the plan
        self.scenario = scenario
        self.every_s = every_h * 3600.0
        self.horizon_h = float(horizon_h)
        self.members = int(members)
        self.risk = parse_risk(risk)
        self.truth_seed = int(truth_seed)
        self.seed = int(seed)
        self.closed_loop = closed_loop
        self.planner = planner
        self.flight_start_h = scenario.mission.start_time_h
        self.mission_end_h = self.flight_start_h + scenario.mission.duration_h
        self.flight_end_h = self.flight_start_h + (scenario.mission.duration_h if hours is None else float(hours))
        opt = scenario.optimizer
        self.iterations, self.refine_rounds = opt.replan_iterations, opt.replan_refine_rounds
        self.particles = opt.replan_particles  # warm started, a step needs less search than the plan before take-off
        # the plan made before take-off (a day's, flown day after day on a longer mission): the
        # reference whose SoC the terminal cost asks for
        schedule = repeated(schedule, self.flight_end_h - schedule.start_h(self.flight_start_h))
        self.reference = simulate_schedule(
            scenario, schedule, closed_loop=closed_loop, hours=scenario.mission.duration_h
        )
        self.current = ScheduleCommands(
            schedule, offset_s=(schedule.start_h(self.flight_start_h) - self.flight_start_h) * 3600.0
        )
        start = initial_state(scenario)
        first = PlanRecord(0, self.flight_start_h, start, schedule, schedule.duration_h, math.nan, True,
                           "plan made before take-off", 0.0, self.members, self.risk.text, self.reference)  # fmt: skip
        self.records = [first]
        self.next_s = self.every_s
        self.on_plan = None  # called with each new PlanRecord (telemetry publishes it)

    @property
    def schedule(self):
        return self.current.schedule

    def due(self, t_s):
        return t_s >= self.next_s - EPS_S and self.flight_start_h + t_s / 3600.0 < self.flight_end_h - 1e-9

    def segment(self, t_s, state):
        """The command row and segment at ``t_s`` after the flight's start; replans first
        when it is time."""
        if self.due(t_s):
            self.replan(t_s, state)
        return self.current.segment(t_s, state)

    def command(self, t_s, state):
        """``segment`` as (airspeed, heading, pitch, segment) of a format-1 plan."""
        row, seg = self.segment(t_s, state)
        return row[gd.K_AIRSPEED], row[gd.K_HEADING], row[gd.K_PITCH], seg

    def _reference_soc(self, time_h):
        """The plan before take-off's SoC at ``time_h`` [fraction]; for energy plans its
        total energy (battery plus height above the floor, a fraction of the capacity)."""
        ref, sc = self.reference, self.scenario
        soc = ref.soc
        if sc.optimizer.plan == "energy":
            soc = soc + ref.potential_wh / sc.battery.capacity_wh
        return float(np.interp(time_h, ref.time_h, soc))

    def terminal_target(self, t_h, horizon_h, state, central):
        """The terminal target of a horizon that ends before the mission does: the plan
        before take-off's SoC (energy plans: total energy) at the horizon's end, or, for an
        energy plan, what the better operator's rule flown from ``state`` in the ``central``
        forecast ends the horizon with, when that is lower. The swarm starts from the rules
        exactly, so the target is one a plan can meet: a target out of reach (the days
        shortened since take-off, a windy week) would make its quadratic penalty outweigh
        the lowest SoC, and the swarm would trade the night's energy for hundredths of a
        point at the horizon's end."""
        sc = self.scenario
        target = self._reference_soc(t_h + horizon_h)
        if sc.optimizer.plan != "energy":
            return target
        ends = []
        for name in CONTROLLERS:
            rule = PatternSchedule(horizon_h, rule_schedule(sc, name).rows, t_h)
            flown = simulate_schedule(sc, rule, self.closed_loop, horizon_h, wind=central, start=state)
            ends.append((flown.energy_wh[-1] + flown.potential_wh[-1]) / sc.battery.capacity_wh)
        return min(target, max(ends))

    def _warm_start(self, t_h, starts_h):
        """The current plan's commands at the new segments' starts, ``starts_h`` after ``t_h``
        (its last held beyond it)."""
        cur = self.current
        t_s = (t_h - self.flight_start_h) * 3600.0 + starts_h * 3600.0
        idx = np.minimum(((t_s - cur.offset_s) / cur.segment_s).astype(int), len(cur.controls) - 1)
        return cur.controls[np.maximum(idx, 0)]

    def change(self, t_h, state, horizon_h):
        """Why the plan should be made again at ``t_h`` (a text), or "" when it still holds:
        its horizon ends within half a horizon; the state has drifted from what it predicted
        (SoC by DRIFT_SOC, altitude by DRIFT_ALTITUDE_M, distance from the station by
        DRIFT_DISTANCE_M: where on its orbit the aircraft is does not matter); or,
        flown from the state reached in the forecast issued now (one kinematic flight), it no
        longer does what it was made to: a lowest SoC or a total energy at the horizon more
        than OUTCOME_PP points below what it predicted, or a step beyond the station radius."""
        sc = self.scenario
        last = next((r for r in reversed(self.records) if r.success and r.planned is not None), None)
        if last is None:
            return "no plan to compare with"
        end_h = min(last.issued_h + last.horizon_h, t_h + horizon_h)
        if last.issued_h + last.horizon_h - t_h < 0.5 * self.horizon_h:
            return "the plan's horizon runs out"
        p = last.planned
        at = lambda a, t=t_h: float(np.interp(t, p.time_h, a))  # noqa: E731
        if abs(state.energy_wh / sc.battery.capacity_wh - at(p.soc)) > DRIFT_SOC:
            return "the battery drifted from the plan"
        if abs(state.altitude_m - at(p.altitude_m)) > DRIFT_ALTITUDE_M:
            return "the altitude drifted from the plan"
        if abs(math.hypot(state.x_m, state.y_m) - at(p.distance_m)) > DRIFT_DISTANCE_M:  # a pattern's phase is free
            return "the distance from the station drifted from the plan"
        cur = self.current
        new = sc.weather.forecast_issued(t_h, self.truth_seed, horizon_h)
        ahead = simulate_schedule(sc, cur.schedule, self.closed_loop, end_h - t_h, wind=new, start=state,
                                  offset_h=t_h - self.flight_start_h - cur.offset_s / 3600.0)  # fmt: skip
        window = (p.time_h >= t_h - 1e-9) & (p.time_h <= end_h + 1e-9)
        total = lambda tr: (tr.energy_wh + tr.potential_wh) / sc.battery.capacity_wh  # noqa: E731
        if 100.0 * (ahead.soc.min() - p.soc[window].min()) < -OUTCOME_PP:
            return "in the new forecast the plan's lowest SoC is lower"
        if 100.0 * (total(ahead)[-1] - at(total(p), end_h)) < -OUTCOME_PP:
            return "in the new forecast the plan ends with less energy"
        if ahead.distance_m.max() > sc.station.radius_m:
            return "in the new forecast the plan leaves the station"
        return ""

    def replan(self, t_s, state):
        """Re-optimise from ``state`` at ``t_s``; keep the last plan when the step fails (and,
        with ``when = "changed"``, when ``change`` finds nothing to replan for: None)."""
        sc = self.scenario
        t_h = self.flight_start_h + t_s / 3600.0
        state = FlightState(t_h, *state[1:])
        horizon_h = min(self.horizon_h, self.mission_end_h - t_h)
        if self.when == "changed" and not self.change(t_h, state, horizon_h):
            self.kept += 1
            self.next_s += self.every_s
            return None
        seg_h = sc.segment_h
        # segments stay on the mission's segment clock: the new plan's first segment began at
        # the last boundary (part of it is flown already), so an unchanged plan is the old one
        plan_start_h = self.flight_start_h + seg_h * math.floor((t_h - self.flight_start_h) / seg_h + 1e-9)
        offset_h = t_h - plan_start_h
        n_seg = max(1, math.ceil((offset_h + horizon_h) / seg_h - 1e-9))
        starts_h = np.arange(n_seg) * seg_h  # the new plan's segments (dawn and dusk: those the planner lays out)
        if sc.optimizer.plan == "energy" and sc.optimizer.dawn_dusk_minutes:
            starts_h = segment_layout(sc, t_h - offset_h, n_seg, seg_h).starts_h
        weather = sc.weather
        central = weather.forecast_issued(t_h, self.truth_seed, horizon_h)  # over the horizon only
        terminal = None
        if t_h + horizon_h < self.mission_end_h - 1e-9:
            terminal = Terminal(self.terminal_target(t_h, horizon_h, state, central), sc.cost.lambda_periodic)
        wind = central if self.members <= 1 else weather.ensemble(self.members, t_h, self.truth_seed, horizon_h)
        index = len(self.records)
        wall = time.perf_counter()
        try:
            plan = self.planner(
                sc,
                seed=self.seed + index,
                wind=wind,
                risk=self.risk,
                start=state,
                horizon_h=horizon_h,
                warm_start=self._warm_start(plan_start_h, starts_h),
                terminal=terminal,
                particles=self.particles,
                iterations=self.iterations,
                refine_rounds=self.refine_rounds,
                central=central,
                offset_h=offset_h,
            )
            ok = bool(np.isfinite(plan.fun))
            message = "replanned" if ok else "no plan with a finite cost"
        except (InputError, ValueError, ArithmeticError) as exc:
            plan, ok, message = None, False, f"{type(exc).__name__}: {exc}"
        wall = time.perf_counter() - wall
        if ok:
            schedule = plan.schedule.with_start(plan_start_h)
            self.current = ScheduleCommands(schedule, offset_s=(plan_start_h - self.flight_start_h) * 3600.0)
            planned = simulate_schedule(
                sc, schedule, self.closed_loop, horizon_h, wind=central, start=state, offset_h=offset_h
            )
            record = PlanRecord(index, t_h, state, schedule, horizon_h, float(plan.fun), True, message, wall,
                                getattr(wind, "size", 1), self.risk.text, planned)  # fmt: skip
        else:
            kept = f"kept the last plan: {message}"
            record = PlanRecord(index, t_h, state, self.current.schedule, horizon_h, math.inf, False, kept, wall,
                                getattr(wind, "size", 1), self.risk.text)  # fmt: skip
        self.records.append(record)
        self.next_s += self.every_s
        if self.on_plan is not None:
            self.on_plan(record)
        return record


def check_replanning(scenario, every_h, horizon_h):
    """InputError unless the interval and horizon fit the mission and its wind data."""
    if not every_h > 0:
        raise InputError(f"--replan-every: must be > 0 (got {every_h:g} h)")
    if not horizon_h > 0:
        raise InputError(f"--horizon: must be > 0 (got {horizon_h:g} h)")
    if horizon_h < every_h:
        raise InputError(
            f"--horizon: {horizon_h:g} h is shorter than the replanning interval --replan-every {every_h:g} h"
        )
    duration = scenario.mission.duration_h
    if horizon_h > duration + 1e-9:
        raise InputError(
            f"--horizon: {horizon_h:g} h is longer than the wind data, which cover the {duration:g} h mission "
            "(plan a longer mission with --hours)"
        )
    if every_h >= duration:
        raise InputError(f"--replan-every: {every_h:g} h leaves no replanning in the {duration:g} h mission")
    steps = every_h * 3600.0 / scenario.mission.time_step_s
    if abs(steps - round(steps)) > 1e-6:
        raise InputError(
            f"--replan-every: {every_h * 60:g} min is not a whole number of the "
            f"{scenario.mission.time_step_s:g} s time steps"
        )


def fly_replanned(scenario, replanner, wind=None, hours=None, closed_loop=None, stop=None):
    """The kinematic model flown with a command source that replans: between replanning
    times the current plan is flown from the state reached (one swarm-kernel call per
    interval), the replanner is asked at each replanning time with the state the flight
    measured. Returns the stitched Trajectory (one row per time step). ``stop(rows)``, asked
    with each interval's rows (CHANNELS) as they are flown, ends the flight early when true."""
    mission = scenario.mission
    hours = mission.duration_h if hours is None else float(hours)
    closed_loop = mission.closed_loop if closed_loop is None else bool(closed_loop)
    wind = scenario.weather.forecast if wind is None else wind
    dt_s = mission.time_step_s
    state = initial_state(scenario)
    chunks, t_s, end_s = [], 0.0, hours * 3600.0
    while t_s < end_s - EPS_S:
        if replanner.due(t_s):
            replanner.replan(t_s, state)
        source = replanner.current
        stop_s = min(replanner.next_s, end_s)
        chunk_h = (stop_s - t_s) / 3600.0
        _, traj = fly_swarm(
            scenario, source.controls[None], source.segment_s / 3600.0, closed_loop, True, chunk_h, wind, state,
            offset_h=(t_s - source.offset_s) / 3600.0,
        )  # fmt: skip
        data = traj[0]
        chunks.append(data[:-1])
        last = data[-1]
        names = ("time_h", "x_m", "y_m", "altitude_m", "energy_wh", "pack_temperature_k", "pack_cycles")
        state = FlightState(*(last[CHANNELS.index(name)] for name in names))
        t_s = stop_s
        if stop is not None and stop(data[:-1]):
            break
    data = np.concatenate(chunks + [last[None]])
    return Trajectory(data, summarize(data, dt_s, scenario.station, scenario.airframe.cl_max), dt_s, closed_loop)


def default_when(hours):
    """When a flight of ``hours`` replans: "always" (every replanning time), "changed" (only
    when its plan no longer holds) for flights over LONG_FLIGHT_H."""
    return "changed" if (hours or 0.0) > LONG_FLIGHT_H else "always"

"""Schedules and their JSON file formats.

Format 1, the document's: N segments of (airspeed, heading, pitch):
    {"format": "aether-schedule/1", "segment_hours": 2.0,
     "segments": [{"airspeed_mps": 25.0, "heading_deg": 180.0, "pitch_deg": 0.0}, ...]}

Format 2, patterns: each segment a pattern with its parameters, an airspeed and a target
altitude anywhere in the band (or the gravity rule):
    {"format": "aether-schedule/2", "segment_hours": 1.0, "segments": [
      {"pattern": "orbit", "center_north_m": 0.0, "center_east_m": 0.0, "radius_m": 3000.0,
       "turn": "cw", "airspeed_mps": 21.4, "altitude_m": 18000.0},
      {"pattern": "racetrack", "center_north_m": 0.0, "center_east_m": 0.0, "radius_m": 1000.0,
       "length_m": 3000.0, "axis_deg": 0.0, "axis_reference": "sun", "turn": "cw",
       "airspeed_mps": 21.4, "toward_sun_airspeed_mps": 26.0, "altitude_m": 18500.0},
      {"pattern": "heading", "heading_deg": 90.0, "airspeed_mps": 24.0, "altitude": "gravity"}]}
``turn`` is "cw" (clockwise seen from above: right turns) or "ccw"; a racetrack's straight
legs are ``length_m`` long along ``axis_deg`` (a compass direction, or relative to the sun's
azimuth with ``axis_reference = "sun"``), its ends half circles of ``radius_m``; with
``toward_sun_airspeed_mps`` it flies that airspeed on the half of its way toward the sun.
``"altitude": "gravity"`` flies the operator's rule (climb with the power the full battery
would curtail, glide back to the floor: ``guidance.gravity_climb``) instead of a target.
A format-2 segment may carry its length, ``"hours"`` (every segment or none): each a whole
multiple of ``segment_hours``, the grid (short segments where the sun is low, long ones
elsewhere). Inside, such a schedule is the uniform grid with each segment's row repeated
(``PatternSchedule.runs`` remembers the lengths, so the file is written back as it was read),
and the models fly it as they fly any other; a plan whose ``planning`` block says it is
periodic spans 24 h.

Both formats may carry optional top-level keys (``scenario``, ``metrics``, ``seed`` ...)
that readers ignore. ``start_time_h`` (optional) says when segment 0 starts on the model's
clock (hours after local solar midnight of day 0); a plan made in flight carries it, and
without it a schedule starts at the mission's start. Inside, angles are radians and
segments are command rows (``guidance.K_...``); degrees exist only in the file.
"""

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.files import parse_json, read_input, shown
from ..physics.angles import compass_deg, wrap_2pi
from ..physics.solar import GEOMETRIC
from . import guidance as gd

FORMAT = "aether-schedule/1"
FORMAT_2 = "aether-schedule/2"
SEGMENT_FIELDS = ("airspeed_mps", "heading_deg", "pitch_deg")
PATTERNS = {"heading": gd.HEADING, "orbit": gd.ORBIT, "racetrack": gd.RACETRACK}
PATTERN_NAMES = {code: name for name, code in PATTERNS.items()}
TURNS = {"cw": 1.0, "ccw": -1.0}
# format-2 fields by pattern, besides airspeed_mps and altitude_m / altitude (every pattern)
PATTERN_FIELDS = {
    "heading": ("heading_deg",),
    "orbit": ("center_north_m", "center_east_m", "radius_m", "turn"),
    "racetrack": ("center_north_m", "center_east_m", "radius_m", "turn", "length_m", "axis_deg"),
}
OPTIONAL_FIELDS = {
    "orbit": ("sun_climb_deg",),
    "racetrack": ("axis_reference", "toward_sun_airspeed_mps", "sun_climb_deg"),
}
MAX_MISSION_DAYS = 90  # the longest mission: a schedule, a flight, a campaign case [d]
MAX_HORIZON_H = 24.0 * MAX_MISSION_DAYS  # longest horizon a schedule may span [h]
MIN_SEGMENT_H = 1.0 / 60.0  # the shortest segment: a minute, the kinematic model's step [h]
PERIODIC_DAY_H = 24.0  # the span of a periodic plan whose segments give their hours [h]
CELL_TOLERANCE = 1e-6  # a segment's hours within this many grid cells of a whole number of them [-]


@dataclass(frozen=True)
class Schedule:
    """Piecewise-constant commands; segment k holds over [k, k + 1) segment_h after the
    schedule's start: ``start_time_h`` on the model's clock, or the mission's start (None)."""

    segment_h: float
    airspeed_mps: np.ndarray  # (K,) true airspeed [m/s]
    heading_rad: np.ndarray  # (K,) compass heading, clockwise from north [rad]
    pitch_rad: np.ndarray  # (K,) flight-path angle [rad]
    start_time_h: float | None = None  # when segment 0 starts [h, model clock]; None: the mission's start

    @classmethod
    def from_controls(cls, controls, segment_h, start_time_h=None):
        """From a (K, 3) array of (airspeed [m/s], heading [rad], pitch [rad])."""
        c = np.array(controls, dtype=float).reshape(-1, 3)
        start = None if start_time_h is None else float(start_time_h)
        return cls(float(segment_h), c[:, 0].copy(), wrap_2pi(c[:, 1]), c[:, 2].copy(), start)

    def start_h(self, mission_start_h):
        """When segment 0 starts [h], given the mission's start."""
        return mission_start_h if self.start_time_h is None else self.start_time_h

    def with_start(self, start_time_h):
        return Schedule.from_controls(self.controls(), self.segment_h, start_time_h)

    def controls(self):
        """(K, 3) array of (airspeed [m/s], heading [rad], pitch [rad])."""
        return np.column_stack([self.airspeed_mps, self.heading_rad, self.pitch_rad])

    @property
    def n_segments(self):
        return len(self.airspeed_mps)

    @property
    def duration_h(self):
        return self.n_segments * self.segment_h

    def to_dict(self, **extra):
        """The JSON document; ``extra`` adds optional top-level keys."""
        segments = [
            {"airspeed_mps": float(v), "heading_deg": float(compass_deg(h)), "pitch_deg": float(np.degrees(p))}
            for v, h, p in zip(self.airspeed_mps, self.heading_rad, self.pitch_rad)
        ]
        start = {} if self.start_time_h is None else {"start_time_h": float(self.start_time_h)}
        return {"format": FORMAT, "segment_hours": float(self.segment_h), **start, "segments": segments, **extra}


def _number(label, where, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{label}: {where}: expected a number, got {shown(value)}")
    if not abs(value) <= sys.float_info.max:  # NaN, an infinity, or an integer beyond the float range (JSON has any)
        raise InputError(f"{label}: {where}: must be finite")
    return float(value)


def schedule_from_dict(doc, label="schedule", scenario=None):
    """Validate a parsed schedule document; with ``scenario``, check its bounds too."""
    if not isinstance(doc, dict):
        raise InputError(f"{label}: expected a JSON object with format, segment_hours and segments")
    for key in ("format", "segment_hours", "segments"):
        if key not in doc:
            raise InputError(f"{label}: {key}: missing")
    if doc["format"] not in (FORMAT, FORMAT_2):
        raise InputError(f'{label}: format: expected "{FORMAT}" or "{FORMAT_2}", got {shown(doc["format"])}')
    segment_h = _number(label, "segment_hours", doc["segment_hours"])
    if not segment_h >= MIN_SEGMENT_H:
        raise InputError(
            f"{label}: segment_hours: must be at least a minute ({MIN_SEGMENT_H:.4g} h, the model's step), "
            f"got {segment_h:g}"
        )
    segments = doc["segments"]
    if not isinstance(segments, list) or not segments:
        raise InputError(f"{label}: segments: expected a non-empty list")
    if len(segments) * segment_h > MAX_HORIZON_H:
        raise InputError(f"{label}: segments: {len(segments)} x {segment_h:g} h exceeds the {MAX_HORIZON_H:g} h limit")
    start = doc.get("start_time_h")
    if start is not None:
        start = _number(label, "start_time_h", start)
        if not -1e4 <= start <= 1e4:
            raise InputError(f"{label}: start_time_h: {start:g} h is not a time of the mission")
    if doc["format"] == FORMAT_2:
        schedule = pattern_schedule_from_dict(doc, label, segment_h, start)
        if scenario is not None:
            check_pattern_bounds(schedule, scenario, label)
        return schedule
    values = np.empty((len(segments), 3))
    for i, seg in enumerate(segments):
        where = f"segments[{i}]"
        if not isinstance(seg, dict):
            raise InputError(f"{label}: {where}: expected an object with {', '.join(SEGMENT_FIELDS)}")
        for key in seg:
            if key not in SEGMENT_FIELDS:
                name = key if key.isprintable() and len(key) <= 60 else shown(key)
                raise InputError(f"{label}: {where}.{name}: unknown field (expected {', '.join(SEGMENT_FIELDS)})")
        for j, key in enumerate(SEGMENT_FIELDS):
            if key not in seg:
                raise InputError(f"{label}: {where}.{key}: missing")
            values[i, j] = _number(label, f"{where}.{key}", seg[key])
        if not 0.0 <= values[i, 1] <= 360.0:
            raise InputError(f"{label}: {where}.heading_deg: {values[i, 1]:g} deg is outside [0, 360]")
    schedule = Schedule(segment_h, values[:, 0], wrap_2pi(np.radians(values[:, 1])), np.radians(values[:, 2]), start)
    if scenario is not None:
        check_bounds(schedule, scenario, label)
    return schedule


def check_bounds(schedule, scenario, label="schedule"):
    """Raise InputError at the first segment outside the scenario's airspeed or pitch bounds
    (format 2: ``check_pattern_bounds``)."""
    if isinstance(schedule, PatternSchedule):
        return check_pattern_bounds(schedule, scenario, label)
    b = scenario.bounds
    tol = 1e-9
    for i, (v, p) in enumerate(zip(schedule.airspeed_mps, schedule.pitch_rad)):
        if not b.airspeed_min_mps - tol <= v <= b.airspeed_max_mps + tol:
            raise InputError(
                f"{label}: segments[{i}].airspeed_mps: {v:g} m/s is outside the scenario's "
                f"{b.airspeed_min_mps:g}-{b.airspeed_max_mps:g} m/s ({scenario.name})"
            )
        if not b.pitch_min_rad - tol <= p <= b.pitch_max_rad + tol:
            raise InputError(
                f"{label}: segments[{i}].pitch_deg: {math.degrees(p):g} deg is outside the scenario's "
                f"{math.degrees(b.pitch_min_rad):g} to {math.degrees(b.pitch_max_rad):g} deg ({scenario.name})"
            )


def read_schedule_document(path):
    """Parse a schedule file's JSON (InputError when missing, unreadable, too large, malformed
    or giving a key twice)."""
    return parse_json(read_input(path, "schedule", text=True), str(path))


def load_schedule(path, scenario=None):
    """Read and validate a schedule file; with ``scenario``, check its bounds."""
    return schedule_from_dict(read_schedule_document(path), str(path), scenario)


@dataclass(frozen=True)
class PatternSchedule:
    """Format 2: piecewise-constant command rows (``guidance.K_...``, SI units and radians;
    K_ALTITUDE NaN for the gravity rule); segment k holds over [k, k + 1) segment_h after the
    schedule's start (``start_time_h``, or the mission's start when None)."""

    segment_h: float
    rows: np.ndarray  # (K, guidance.N_COMMAND)
    start_time_h: float | None = None
    # segments of several grid cells (format 2's ``hours``): the cells of each, in order,
    # summing to K; None: every segment one cell
    runs: tuple | None = None

    @classmethod
    def from_segments(cls, rows, cells, segment_h, start_time_h=None):
        """From one command row per segment (S, N_COMMAND) and each segment's length in grid
        cells of ``segment_h`` (S,): the uniform grid with each row repeated."""
        cells = tuple(int(c) for c in cells)
        grid = np.repeat(np.asarray(rows, dtype=float), cells, axis=0)
        return cls(float(segment_h), grid, None if start_time_h is None else float(start_time_h), cells)

    def start_h(self, mission_start_h):
        """When segment 0 starts [h], given the mission's start."""
        return mission_start_h if self.start_time_h is None else self.start_time_h

    def controls(self):
        """(K, N_COMMAND) command rows on the uniform grid (a copy)."""
        return np.array(self.rows, dtype=float)

    def segment_rows(self):
        """(S, N_COMMAND) one command row per segment as written (``rows`` without ``runs``)."""
        if self.runs is None:
            return self.rows
        return self.rows[np.concatenate([[0], np.cumsum(self.runs[:-1])]).astype(int)]

    @property
    def segment_hours(self):
        """(S,) the length of each segment as written [h] (``segment_h`` each without ``runs``)."""
        cells = np.ones(self.n_segments) if self.runs is None else np.array(self.runs, dtype=float)
        return cells * self.segment_h

    @property
    def n_segments(self):
        return len(self.rows)

    @property
    def duration_h(self):
        return self.n_segments * self.segment_h

    @property
    def airspeed_mps(self):
        return self.rows[:, gd.K_AIRSPEED]

    @property
    def altitude_m(self):
        """(K,) target altitude [m], NaN where the segment flies the gravity rule."""
        return self.rows[:, gd.K_ALTITUDE]

    def with_start(self, start_time_h):
        start = None if start_time_h is None else float(start_time_h)
        return PatternSchedule(self.segment_h, self.rows, start, self.runs)

    def to_dict(self, **extra):
        """The JSON document (with ``runs``: one segment per run, with its ``hours``); ``extra``
        adds optional top-level keys."""
        start = {} if self.start_time_h is None else {"start_time_h": float(self.start_time_h)}
        segments = [segment_dict(row) for row in self.segment_rows()]
        if self.runs is not None:
            segments = [{**seg, "hours": float(c * self.segment_h)} for seg, c in zip(segments, self.runs)]
        return {"format": FORMAT_2, "segment_hours": float(self.segment_h), **start, "segments": segments, **extra}


def segment_dict(row):
    """A format-2 segment's JSON object from its command row."""
    name = PATTERN_NAMES[int(row[gd.K_KIND])]
    out = {"pattern": name}
    if name == "heading":
        out["heading_deg"] = float(compass_deg(row[gd.K_HEADING]))
    else:
        out["center_north_m"], out["center_east_m"] = float(row[gd.K_CENTER_N]), float(row[gd.K_CENTER_E])
        out["radius_m"] = float(row[gd.K_RADIUS])
        out["turn"] = "cw" if row[gd.K_TURN] > 0 else "ccw"
    if name == "racetrack":
        out["length_m"] = 2.0 * float(row[gd.K_HALF_LENGTH])
        out["axis_deg"] = float(compass_deg(row[gd.K_HEADING]))
        out["axis_reference"] = "sun" if row[gd.K_SUN_AXIS] else "north"
        if row[gd.K_AIRSPEED_TOWARD] > 0:
            out["toward_sun_airspeed_mps"] = float(row[gd.K_AIRSPEED_TOWARD])
    if name != "heading" and row[gd.K_SUN_CLIMB] > 0:
        out["sun_climb_deg"] = math.degrees(float(row[gd.K_SUN_CLIMB]))
    out["airspeed_mps"] = float(row[gd.K_AIRSPEED])
    if math.isnan(row[gd.K_ALTITUDE]):
        out["altitude"] = "gravity"
    else:
        out["altitude_m"] = float(row[gd.K_ALTITUDE])
    return out


def command_row(pattern, airspeed_mps, altitude_m, heading_rad=0.0, center_n_m=0.0, center_e_m=0.0, radius_m=0.0,
                turn=1.0, length_m=0.0, sun_axis=False, toward_sun_airspeed_mps=0.0, sun_climb_rad=0.0):  # fmt: skip
    """A format-2 command row (``guidance.K_...``) from its parts: ``pattern`` a name of
    PATTERNS, ``altitude_m`` a target [m] or ``guidance.GRAVITY`` (NaN) for the rule,
    ``sun_climb_rad`` the flight-path angle climbed away from the sun and given back toward it."""
    row = np.zeros(gd.N_COMMAND)
    row[gd.K_KIND] = PATTERNS[pattern]
    row[gd.K_AIRSPEED], row[gd.K_ALTITUDE] = airspeed_mps, altitude_m
    row[gd.K_HEADING] = wrap_2pi(heading_rad)
    row[gd.K_CENTER_N], row[gd.K_CENTER_E], row[gd.K_RADIUS], row[gd.K_TURN] = center_n_m, center_e_m, radius_m, turn
    row[gd.K_HALF_LENGTH] = 0.5 * length_m
    row[gd.K_SUN_AXIS] = 1.0 if sun_axis else 0.0
    row[gd.K_AIRSPEED_TOWARD] = toward_sun_airspeed_mps
    row[gd.K_SUN_CLIMB] = sun_climb_rad
    return row


def _text(label, where, value, choices):
    if value not in choices:
        raise InputError(f"{label}: {where}: expected one of {', '.join(repr(c) for c in choices)}, got {shown(value)}")
    return value


def _pattern_segment(label, i, seg):
    """The command row of format-2 segment ``seg`` (a parsed JSON object)."""
    where = f"segments[{i}]"
    if not isinstance(seg, dict):
        raise InputError(f"{label}: {where}: expected an object with pattern, airspeed_mps and altitude_m")
    if "pattern" not in seg:
        raise InputError(f"{label}: {where}.pattern: missing")
    pattern = _text(label, f"{where}.pattern", seg["pattern"], tuple(PATTERNS))
    fields = ("pattern", *PATTERN_FIELDS[pattern], *OPTIONAL_FIELDS.get(pattern, ()), "airspeed_mps", "altitude_m",
              "altitude")  # fmt: skip
    for key in seg:
        if key not in fields:
            name = key if key.isprintable() and len(key) <= 60 else shown(key)
            raise InputError(f"{label}: {where}.{name}: unknown field for a {pattern} (expected {', '.join(fields)})")
    for key in (*PATTERN_FIELDS[pattern], "airspeed_mps"):
        if key not in seg:
            raise InputError(f"{label}: {where}.{key}: missing (a {pattern} needs it)")
    if ("altitude_m" in seg) == ("altitude" in seg):
        raise InputError(f'{label}: {where}.altitude_m: give a target altitude_m or "altitude": "gravity"')
    number = {k: _number(label, f"{where}.{k}", seg[k]) for k in seg if k.endswith(("_m", "_mps", "_deg"))}
    if "altitude" in seg:
        _text(label, f"{where}.altitude", seg["altitude"], ("gravity",))
    altitude = gd.GRAVITY if "altitude" in seg else number["altitude_m"]
    turn = TURNS[_text(label, f"{where}.turn", seg["turn"], tuple(TURNS))] if "turn" in seg else 1.0
    reference = _text(label, f"{where}.axis_reference", seg.get("axis_reference", "north"), ("north", "sun"))
    for key in ("heading_deg", "axis_deg"):
        if key in number and not 0.0 <= number[key] <= 360.0:
            raise InputError(f"{label}: {where}.{key}: {number[key]:g} deg is outside [0, 360]")
    for key in ("radius_m", "airspeed_mps"):
        if key in number and not number[key] > 0:
            raise InputError(f"{label}: {where}.{key}: must be > 0 (got {number[key]:g})")
    for key in ("length_m", "toward_sun_airspeed_mps"):
        if key in number and not number[key] >= 0:
            raise InputError(f"{label}: {where}.{key}: must be >= 0 (got {number[key]:g})")
    if "sun_climb_deg" in number and not 0.0 <= number["sun_climb_deg"] <= 45.0:
        raise InputError(f"{label}: {where}.sun_climb_deg: {number['sun_climb_deg']:g} deg is outside [0, 45]")
    return command_row(
        pattern, number["airspeed_mps"], altitude, math.radians(number.get("heading_deg", number.get("axis_deg", 0.0))),
        number.get("center_north_m", 0.0), number.get("center_east_m", 0.0), number.get("radius_m", 0.0), turn,
        number.get("length_m", 0.0), reference == "sun", number.get("toward_sun_airspeed_mps", 0.0),
        math.radians(number.get("sun_climb_deg", 0.0)),
    )  # fmt: skip


def check_pattern_bounds(schedule, scenario, label="schedule"):
    """InputError at the first format-2 segment the scenario cannot fly: an airspeed outside
    its bounds, a target outside the altitude band, a pattern reaching beyond the station
    radius, or a radius the bank limit cannot turn at the lowest airspeed it flies."""
    from .guidance import stall_floor_mps

    b, st, g = scenario.bounds, scenario.station, scenario.guidance
    tol = 1e-9
    v_low = max(b.airspeed_min_mps, stall_floor_mps(g, st.altitude_min_m))
    for i, row in enumerate(schedule.segment_rows()):  # as the file numbers them
        where = f"{label}: segments[{i}]"
        for key, v in (("airspeed_mps", row[gd.K_AIRSPEED]), ("toward_sun_airspeed_mps", row[gd.K_AIRSPEED_TOWARD])):
            if (key == "airspeed_mps" or v > 0) and not b.airspeed_min_mps - tol <= v <= b.airspeed_max_mps + tol:
                raise InputError(
                    f"{where}.{key}: {v:g} m/s is outside the scenario's "
                    f"{b.airspeed_min_mps:g}-{b.airspeed_max_mps:g} m/s ({scenario.name})"
                )
        climb = row[gd.K_SUN_CLIMB]
        if climb > b.pitch_max_rad + tol:
            raise InputError(
                f"{where}.sun_climb_deg: {math.degrees(climb):g} deg is steeper than the scenario's pitch bound "
                f"{math.degrees(b.pitch_max_rad):g} deg ({scenario.name})"
            )
        z = row[gd.K_ALTITUDE]
        if not math.isnan(z) and not st.altitude_min_m - tol <= z <= st.altitude_max_m + tol:
            raise InputError(
                f"{where}.altitude_m: {z:g} m is outside the altitude band "
                f"{st.altitude_min_m:g}-{st.altitude_max_m:g} m ({scenario.name})"
            )
        if int(row[gd.K_KIND]) == gd.HEADING:
            continue
        reach = math.hypot(row[gd.K_CENTER_N], row[gd.K_CENTER_E]) + row[gd.K_RADIUS] + row[gd.K_HALF_LENGTH]
        if reach > st.radius_m + tol:
            raise InputError(
                f"{where}.radius_m: the pattern reaches {reach / 1000:g} km from the station, beyond its "
                f"{st.radius_m / 1000:g} km radius ({scenario.name})"
            )
        tightest = gd.tightest_radius_m(g, v_low)  # at the lowest airspeed
        if row[gd.K_RADIUS] < tightest - tol:
            raise InputError(
                f"{where}.radius_m: {row[gd.K_RADIUS]:g} m is tighter than the bank limit "
                f"{math.degrees(scenario.fdm.bank_limit_rad):g} deg can fly at {v_low:.1f} m/s, the lowest "
                f"airspeed ({tightest:.0f} m; {scenario.name})"
            )


def pattern_schedule_from_dict(doc, label, segment_h, start):
    segments = doc["segments"]
    timed = [isinstance(seg, dict) and "hours" in seg for seg in segments]
    if not any(timed):
        rows = np.array([_pattern_segment(label, i, seg) for i, seg in enumerate(segments)])
        return PatternSchedule(segment_h, rows, start)
    cells = [_segment_cells(label, i, seg, segment_h, timed[0]) for i, seg in enumerate(segments)]
    untimed = [{k: v for k, v in seg.items() if k != "hours"} if isinstance(seg, dict) else seg for seg in segments]
    rows = np.array([_pattern_segment(label, i, seg) for i, seg in enumerate(untimed)])
    total_h = sum(cells) * segment_h
    if total_h > MAX_HORIZON_H:
        raise InputError(f"{label}: segments: their hours add up to {total_h:g} h, beyond the {MAX_HORIZON_H:g} h "
                         "limit")  # fmt: skip
    planning = doc.get("planning")
    if isinstance(planning, dict) and planning.get("periodic") is True and abs(total_h - PERIODIC_DAY_H) > 1e-9:
        raise InputError(
            f"{label}: segments[{len(segments) - 1}].hours: the segments' hours add up to {total_h:g} h; "
            f"a periodic plan (planning.periodic) spans {PERIODIC_DAY_H:g} h"
        )
    return PatternSchedule.from_segments(rows, cells, segment_h, start)


def _segment_cells(label, i, seg, segment_h, first_timed):
    """How many grid cells of ``segment_h`` format-2 segment ``seg`` spans (its ``hours``)."""
    where = f"{label}: segments[{i}].hours"
    if not isinstance(seg, dict):
        return 1  # _pattern_segment says what is wrong with it
    if "hours" not in seg:
        given = "segments[0] has" if first_timed else "other segments have"
        raise InputError(f"{where}: missing ({given} hours: give every segment its hours or none)")
    hours = _number(label, f"segments[{i}].hours", seg["hours"])
    if not 0 < hours <= MAX_HORIZON_H:
        raise InputError(f"{where}: must be in (0, {MAX_HORIZON_H:g}] h (got {hours:g})")
    if hours < MIN_SEGMENT_H - 1e-12:
        raise InputError(f"{where}: must be at least a minute ({MIN_SEGMENT_H:.4g} h, the model's step), got {hours:g}")
    cells = hours / segment_h
    if abs(cells - round(cells)) > CELL_TOLERANCE or round(cells) < 1:
        raise InputError(f"{where}: {hours:g} h is not a whole number of segment_hours ({segment_h:g} h, the grid)")
    return int(round(cells))


def repeated(schedule, hours):
    """``schedule`` flown day after day (its segments again and again) for ``hours``: a plan
    of one day is the plan of every day of a longer mission. A schedule that already covers
    ``hours`` is returned as it is."""
    copies = max(1, math.ceil(hours / schedule.duration_h - 1e-9))
    if copies == 1:
        return schedule
    if isinstance(schedule, PatternSchedule):
        runs = None if schedule.runs is None else schedule.runs * copies
        return PatternSchedule(schedule.segment_h, np.tile(schedule.rows, (copies, 1)), schedule.start_time_h, runs)
    return Schedule.from_controls(np.tile(schedule.controls(), (copies, 1)), schedule.segment_h, schedule.start_time_h)


# ---------------------------------------------------------------------------- the planning block
# A schedule file's optional "planning" object says how it was planned, so that a replay flies
# what was planned: stall_aware, periodic, for the geometric sun day_of_year and latitude_deg,
# the wind (kind, error model, wind seed, path) and, for a robust plan, members and risk.


def wind_record(scenario):
    """The schedule file's ``planning.wind``: what a replay needs to fly the planned wind."""
    w = scenario.wind
    out = {"kind": w.kind, "error_model": scenario.forecast_error_model}
    if w.kind == "generative":
        out["wind_seed"] = w.wind_seed
    if w.path:
        out["path"] = str(Path(w.path).resolve())
    return out


def planning_block(scenario, members=1, risk="mean"):
    """The schedule file's ``planning`` object of a plan made in ``scenario`` (against
    ``members`` forecast members with ``risk``)."""
    wind = wind_record(scenario)
    geometric = scenario.sun.model == GEOMETRIC
    return {
        "stall_aware": scenario.bounds.stall_aware,
        "periodic": scenario.cost.periodic,
        **(
            {"day_of_year": scenario.sun.day_of_year, "latitude_deg": scenario.station.latitude_deg}
            if geometric
            else {}
        ),  # fmt: skip
        # the seed document's wind, known exactly, adds nothing (its files stay as they were)
        **({} if wind == {"kind": "linear-shear", "error_model": "none"} else {"wind": wind}),
        **({"members": members, "risk": risk} if members > 1 else {}),
    }


def planned_scenario(scenario, doc):
    """``scenario`` with a schedule file's planning options (its ``planning`` block:
    stall_aware, for the geometric sun day_of_year and latitude_deg, the wind) applied, so a
    replay flies what was planned; what the block does not say, or says out of range, is
    the scenario's own."""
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


def planned_members(doc):
    """The number of forecast members a schedule file says it was planned against (1 if none)."""
    planning = doc.get("planning") if isinstance(doc, dict) else None
    m = planning.get("members") if isinstance(planning, dict) else None
    return m if isinstance(m, int) and not isinstance(m, bool) and 1 <= m <= 1000 else 1


def planned_seed(doc):
    """The optimiser seed a schedule file records (``seed``; 0 when it has none): replanning
    goes on with it."""
    seed = doc.get("seed") if isinstance(doc, dict) else None
    return seed if isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**32 else 0

"""Schedules: N segments of (airspeed, heading, pitch), and their JSON file format.

The format is part of the interface:
    {"format": "aether-schedule/1", "segment_hours": 2.0,
     "segments": [{"airspeed_mps": 25.0, "heading_deg": 180.0, "pitch_deg": 0.0}, ...]}
plus optional top-level keys (``scenario``, ``metrics``, ``seed`` ...) that readers ignore.
``start_time_h`` (optional) says when segment 0 starts on the model's clock (hours after
local solar midnight of day 0); a plan made in flight carries it, and without it a schedule
starts at the mission's start. Inside, angles are radians; degrees exist only in the file.
"""

import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .storage import parse_json, read_input, shown

FORMAT = "aether-schedule/1"
SEGMENT_FIELDS = ("airspeed_mps", "heading_deg", "pitch_deg")
MAX_HORIZON_H = 24.0 * 31  # longest horizon a schedule may span [h]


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
        return cls(float(segment_h), c[:, 0].copy(), c[:, 1] % (2 * math.pi), c[:, 2].copy(), start)

    def start_h(self, mission_start_h):
        """When segment 0 starts [h], given the mission's start."""
        return mission_start_h if self.start_time_h is None else self.start_time_h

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
            {"airspeed_mps": float(v), "heading_deg": float(np.degrees(h)) % 360.0, "pitch_deg": float(np.degrees(p))}
            for v, h, p in zip(self.airspeed_mps, self.heading_rad, self.pitch_rad)
        ]
        start = {} if self.start_time_h is None else {"start_time_h": float(self.start_time_h)}
        return {"format": FORMAT, "segment_hours": float(self.segment_h), **start, "segments": segments, **extra}


def _number(label, where, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{label}: {where}: expected a number, got {shown(value)}")
    if not math.isfinite(value):
        raise InputError(f"{label}: {where}: must be finite")
    return float(value)


def schedule_from_dict(doc, label="schedule", scenario=None):
    """Validate a parsed schedule document; with ``scenario``, check its bounds too."""
    if not isinstance(doc, dict):
        raise InputError(f"{label}: expected a JSON object with format, segment_hours and segments")
    for key in ("format", "segment_hours", "segments"):
        if key not in doc:
            raise InputError(f"{label}: {key}: missing")
    if doc["format"] != FORMAT:
        raise InputError(f'{label}: format: expected "{FORMAT}", got {shown(doc["format"])}')
    segment_h = _number(label, "segment_hours", doc["segment_hours"])
    if segment_h <= 0:
        raise InputError(f"{label}: segment_hours: must be > 0 (got {segment_h:g})")
    segments = doc["segments"]
    if not isinstance(segments, list) or not segments:
        raise InputError(f"{label}: segments: expected a non-empty list")
    if len(segments) * segment_h > MAX_HORIZON_H:
        raise InputError(f"{label}: segments: {len(segments)} x {segment_h:g} h exceeds the {MAX_HORIZON_H:g} h limit")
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
    start = doc.get("start_time_h")
    if start is not None:
        start = _number(label, "start_time_h", start)
        if not -1e4 <= start <= 1e4:
            raise InputError(f"{label}: start_time_h: {start:g} h is not a time of the mission")
    schedule = Schedule(
        segment_h, values[:, 0], np.radians(values[:, 1]) % (2 * math.pi), np.radians(values[:, 2]), start
    )
    if scenario is not None:
        check_bounds(schedule, scenario, label)
    return schedule


def check_bounds(schedule, scenario, label="schedule"):
    """Raise InputError at the first segment outside the scenario's airspeed or pitch bounds."""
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

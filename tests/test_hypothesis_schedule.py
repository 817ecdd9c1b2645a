"""Property-based tests of the schedule reader, both formats (issue 17): for any parsed JSON
document and any file, ``schedule_from_dict`` and ``load_schedule`` give a Schedule or a
PatternSchedule, or an InputError of one line; a schedule they give is written back by
``to_dict`` and read again to the same controls.

Fixed seed (``derandomize``), no example database and a bounded number of examples per
property, so that CI runs the same examples every time; AETHER_HYPOTHESIS_SCALE multiplies
the counts for a longer search by hand.
"""

import json
import math
import re
from functools import cache

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st
from hypothesis_ci import ci

from aether_fdm.errors import InputError
from aether_fdm.io.files import json_text, parse_json
from aether_fdm.io.scenario import load_scenario
from aether_fdm.planning import guidance as gd
from aether_fdm.planning.schedule import (
    FORMAT,
    FORMAT_2,
    OPTIONAL_FIELDS,
    PATTERN_FIELDS,
    PatternSchedule,
    Schedule,
    load_schedule,
    schedule_from_dict,
)


@cache
def scenario(name):
    return None if name is None else load_scenario(name)


SCENARIOS = st.sampled_from([None, "seed", "zephyr-class"])

# ------------------------------------------------------------------ documents
# Numbers a reader must survive: JSON's unbounded integers, NaN and infinities (Python's json
# reads NaN and Infinity), the float extremes and subnormals.
EXTREMES = st.sampled_from([
    0, -0.0, 1, -1, 2**53 + 1, 2**63, -(2**63) - 1, 2**64, 10**308, 10**309, -(10**400), 10**400,
    1e308, -1e308, 1.7976931348623157e308, -1.7976931348623157e308, 5e-324, -5e-324, 2.2250738585072014e-308,
    math.nan, math.inf, -math.inf, 360.0, 360.0000000000001, 359.99999999999994, -1e-300,
])  # fmt: skip
NUMBERS = st.one_of(st.integers(), st.floats(), EXTREMES)
SCALARS = st.one_of(st.none(), st.booleans(), NUMBERS, st.text(max_size=20))
JSON_VALUES = st.recursive(
    SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=12), inner, max_size=4),
    max_leaves=12,
)  # fmt: skip
TEXTS = st.one_of(st.text(max_size=20), st.sampled_from(["cw", "ccw", "north", "sun", "gravity", "orbit", ""]))


WEIRD = st.one_of(NUMBERS, TEXTS, JSON_VALUES)
SEGMENT_1 = {
    "airspeed_mps": st.floats(10.0, 40.0),
    "heading_deg": st.floats(0.0, 360.0),
    "pitch_deg": st.floats(-6.0, 6.0),
}
SEGMENT_2 = {
    "heading_deg": st.floats(0.0, 360.0), "axis_deg": st.floats(0.0, 360.0),
    "center_north_m": st.floats(-5e3, 5e3), "center_east_m": st.floats(-5e3, 5e3),
    "radius_m": st.floats(100.0, 2e4), "length_m": st.floats(0.0, 2e4),
    "turn": st.sampled_from(["cw", "ccw"]), "axis_reference": st.sampled_from(["north", "sun"]),
    "toward_sun_airspeed_mps": st.floats(0.0, 40.0), "airspeed_mps": st.floats(10.0, 40.0),
    "altitude_m": st.floats(17e3, 23e3), "altitude": st.just("gravity"), "sun_climb_deg": st.floats(-1.0, 8.0),
}  # fmt: skip
FIELDS = sorted({"pattern", *SEGMENT_1, *SEGMENT_2, "format", "segment_hours", "segments", "start_time_h"})


@st.composite
def segment_1(draw):
    return {key: draw(values) for key, values in SEGMENT_1.items()}


@st.composite
def segment_2(draw):
    pattern = draw(st.sampled_from(sorted(PATTERN_FIELDS)))
    optional = [k for k in OPTIONAL_FIELDS.get(pattern, ()) if draw(st.booleans())]
    altitude = draw(st.sampled_from(["altitude_m", "altitude"]))
    keys = (*PATTERN_FIELDS[pattern], *optional, "airspeed_mps", altitude)
    return {"pattern": pattern, **{key: draw(SEGMENT_2[key]) for key in keys}}


@st.composite
def valid_documents(draw):
    version = draw(st.sampled_from([FORMAT, FORMAT_2]))
    segment = segment_1() if version == FORMAT else segment_2()
    doc = {
        "format": version,
        "segment_hours": draw(st.floats(0.05, 6.0)),
        "segments": draw(st.lists(segment, min_size=1, max_size=8)),
    }
    if draw(st.booleans()):
        doc["start_time_h"] = draw(st.floats(-48.0, 48.0))
    for key in draw(st.lists(st.sampled_from(["scenario", "metrics", "seed", "note"]), max_size=2)):
        doc[key] = draw(JSON_VALUES)  # optional keys readers ignore
    return doc


@st.composite
def near_valid_documents(draw):
    """A valid document of either format with up to three faults: a field of the document or
    of a segment replaced by an extreme or any JSON value, dropped, or a field added."""
    doc = draw(valid_documents())
    for _ in range(draw(st.integers(0, 3))):
        target, segments = doc, doc.get("segments")
        if isinstance(segments, list) and segments and draw(st.booleans()):
            target = segments[draw(st.integers(0, len(segments) - 1))]
        action = draw(st.sampled_from(["replace", "replace", "drop", "add"]))
        if action != "add" and isinstance(target, dict) and target:
            key = draw(st.sampled_from(sorted(target)))
            if action == "drop":
                del target[key]
            else:
                target[key] = draw(WEIRD)
        elif isinstance(target, dict):
            target[draw(st.one_of(st.sampled_from(FIELDS), st.text(max_size=70)))] = draw(WEIRD)
    return doc


DOCUMENTS = st.one_of(JSON_VALUES, near_valid_documents(), near_valid_documents(), near_valid_documents())


# ------------------------------------------------------------------ the properties
def read_or_refuse(read, label):
    """``read()``'s schedule, or None when it raised an InputError of one line naming ``label``;
    anything else it raises fails the property."""
    try:
        schedule = read()
    except InputError as exc:
        message = str(exc)
        assert len(message.splitlines()) == 1, message
        assert message.startswith(f"{label}: "), message
        where = re.sub(r"\[\d+\]", "[]", message[len(label) + 2 :].split(": ")[0])
        event("refused: " + (where if where.isidentifier() or where.startswith("segments") else "the document"))
        return None
    assert isinstance(schedule, Schedule | PatternSchedule), schedule
    event(f"read: {type(schedule).__name__}")
    return schedule


def assert_same_controls(a, b):
    """Two schedules with the same commands: headings equal on the circle, NaN (the gravity
    rule) where the other has NaN."""
    assert type(a) is type(b) and a.segment_h == b.segment_h and a.start_time_h == b.start_time_h
    ca, cb = a.controls(), b.controls()
    assert ca.shape == cb.shape
    angles = [gd.K_HEADING] if isinstance(a, PatternSchedule) else [1]
    others = [j for j in range(ca.shape[1]) if j not in angles]
    np.testing.assert_allclose(ca[:, others], cb[:, others], rtol=1e-12, atol=1e-300, equal_nan=True)
    turn = np.angle(np.exp(1j * (ca[:, angles] - cb[:, angles])))
    assert np.all(np.abs(turn) <= 1e-12), (ca[:, angles], cb[:, angles])


def assert_round_trips(schedule, label, plan):
    """to_dict, as it is and through the JSON file text, reads back to the same controls."""
    doc = schedule.to_dict()
    again = schedule_from_dict(doc, label, plan)
    assert_same_controls(schedule, again)
    from_file = schedule_from_dict(parse_json(json_text(doc), label), label, plan)
    assert_same_controls(schedule, from_file)


@pytest.mark.slow
@ci(1000)
@given(doc=DOCUMENTS, name=SCENARIOS)
def test_any_document_is_a_schedule_or_one_line_error_and_round_trips(doc, name):
    plan = scenario(name)
    schedule = read_or_refuse(lambda: schedule_from_dict(doc, "plan.json", plan), "plan.json")
    if schedule is not None:
        assert schedule.n_segments == len(doc["segments"]) and schedule.segment_h > 0
        assert_round_trips(schedule, "plan.json", plan)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("hypothesis-schedules")


def file_bytes(doc, how):
    """A document as a file's bytes: JSON as Python writes it (NaN and Infinity literals), or
    one of the ways a file gets damaged."""
    text = json.dumps(doc, allow_nan=True)
    if how == "json":
        return text.encode()
    if how == "truncated":
        return text[: len(text) // 2].encode()
    if how == "bom":
        return b"\xef\xbb\xbf" + text.encode()
    if how == "latin-1":
        return text.encode() + b"\xe9"
    if how == "duplicate key":
        return (text[:-1] + ', "segments": []}').encode() if text.endswith("}") else text.encode()
    return ("[" * 100_000 + "]" * 100_000).encode()  # nested deeper than Python's stack


@pytest.mark.slow
@ci(400)
@given(
    content=st.one_of(
        st.tuples(DOCUMENTS, st.sampled_from(["json", "json", "json", "truncated", "bom", "latin-1", "duplicate key"])),
        st.tuples(st.none(), st.just("deep")),
        st.binary(max_size=300),
        st.text(max_size=300).map(str.encode),
    ),
    name=SCENARIOS,
)
def test_any_file_is_a_schedule_or_one_line_error(folder, content, name):
    path = folder / "plan.json"
    path.write_bytes(file_bytes(*content) if isinstance(content, tuple) else content)
    plan = scenario(name)
    schedule = read_or_refuse(lambda: load_schedule(path, plan), str(path))
    if schedule is not None:
        assert_round_trips(schedule, str(path), plan)

"""The mission as files that ground stations open: a QGroundControl ``.plan`` and QGC WPL 110 text.

Pure: a MissionPlan (``messages.mission_plan``) in, the file's text out; the caller writes it.

- ``qgc_plan_text``: QGroundControl's JSON plan (QGroundControl developer guide, "Plan File
  Format"; the keys and values as QGroundControl itself saves them): the mission's items one
  SimpleItem each, its fence as circles, no rally points. QGroundControl opens it (Plan view,
  Open). MAVProxy and pymavlink read no ``.plan`` (MAVProxy's ``wp load`` is pymavlink's
  ``mavwp.MAVWPLoader``, which reads QGC WPL text only), hence:
- ``wpl_text``: the same items as "QGC WPL 110" text (mavlink.io, "File Formats"), the lines a
  MISSION_ITEM download of the mission gives, read by MAVProxy's ``wp load`` and by
  QGroundControl. Tools of the ArduPilot convention take item 0 for home: a plan's item 0 is
  the waypoint where it starts.

Coordinates are degrees (MISSION_ITEM's, the items' degE7 / 1e7) and altitudes metres above mean
sea level (MAV_FRAME_GLOBAL), as on the wire.
"""

import json
import math

from .messages import AUTOPILOT, VEHICLE_TYPE, mavlink

PLAN_VERSION, MISSION_VERSION, GEOFENCE_VERSION, CIRCLE_VERSION, RALLY_VERSION = 1, 2, 2, 1, 2
# QGroundControl's AltitudeMode (QGroundControlQmlGlobal::AltMode: 0 mixed, 1 relative to home,
# 2 absolute, 3 above terrain from its data, 4 terrain frame) of a MAV_FRAME_GLOBAL item
ALTITUDE_MODE_ABSOLUTE = 2


def _number(value):
    """A JSON number, or null for NaN (QGroundControl's "not set", read back as NaN)."""
    return None if math.isnan(value) else value


def qgc_plan_text(scenario, mission):
    """The QGroundControl ``.plan`` of ``mission`` (a MissionPlan) flown in ``scenario``.

    mission: version 2; firmwareType and vehicleType what the vehicle's HEARTBEAT says
    (MAV_AUTOPILOT_GENERIC, MAV_TYPE_FIXED_WING); cruiseSpeed the plan's first airspeed, its
    first DO_CHANGE_SPEED's [m/s] (hoverSpeed too: a fixed wing does not hover);
    plannedHomePosition the station at its initial altitude [deg, deg, m]; items one
    SimpleItem per MissionItem (command, frame, params 1-4 and x, y, z with NaN as null,
    autoContinue, doJumpId 1..n: QGroundControl's item 0 is the planned home), those with a
    position with Altitude (z), AltitudeMode absolute and AMSLAltAboveTerrain null, as
    QGroundControl saves them. geoFence: the mission's fence circles (the station circle, an
    inclusion). rallyPoints: none."""
    st = scenario.station
    items = []
    for seq, item in enumerate(mission.items):
        m = item.float_message(seq, mavlink.MAV_MISSION_TYPE_MISSION)  # degrees
        simple = {
            "type": "SimpleItem",
            "command": m.command,
            "frame": m.frame,
            "params": [_number(v) for v in (m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z)],
            "autoContinue": bool(m.autocontinue),
            "doJumpId": seq + 1,
        }
        if m.frame == mavlink.MAV_FRAME_GLOBAL:
            simple.update(Altitude=_number(m.z), AltitudeMode=ALTITUDE_MODE_ABSOLUTE, AMSLAltAboveTerrain=None)
        items.append(simple)
    circles = []
    for seq, item in enumerate(mission.fence):
        m = item.float_message(seq, mavlink.MAV_MISSION_TYPE_FENCE)
        circles.append(
            {
                "circle": {"center": [m.x, m.y], "radius": m.param1},
                "inclusion": m.command == mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                "version": CIRCLE_VERSION,
            }
        )
    cruise_mps = next(i.param2 for i in mission.items if i.command == mavlink.MAV_CMD_DO_CHANGE_SPEED)
    plan = {
        "fileType": "Plan",
        "version": PLAN_VERSION,
        "groundStation": "QGroundControl",
        "mission": {
            "version": MISSION_VERSION,
            "firmwareType": AUTOPILOT,
            "vehicleType": VEHICLE_TYPE,
            "cruiseSpeed": cruise_mps,
            "hoverSpeed": cruise_mps,
            "globalPlanAltitudeMode": ALTITUDE_MODE_ABSOLUTE,
            "items": items,
            "plannedHomePosition": [st.latitude_deg, st.longitude_deg, st.initial_altitude_m],
        },
        "geoFence": {"version": GEOFENCE_VERSION, "circles": circles, "polygons": []},
        "rallyPoints": {"version": RALLY_VERSION, "points": []},
    }
    return json.dumps(plan, indent=4, sort_keys=True, allow_nan=False) + "\n"


def wpl_text(mission):
    """``mission``'s items as QGC WPL 110 text: a line per item, tab-separated, of seq, current,
    frame, command, param1-4, x (latitude [deg]), y (longitude [deg]), z (altitude [m]),
    autocontinue. Numbers are written in full (Python's shortest exact form; NaN as "nan",
    which pymavlink's reader, Python's float, takes back as NaN)."""
    lines = ["QGC WPL 110"]
    for seq, item in enumerate(mission.items):
        m = item.float_message(seq, mavlink.MAV_MISSION_TYPE_MISSION)  # degrees
        ints = (seq, m.current, m.frame, m.command)
        floats = (m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z)
        lines.append("\t".join([*(str(int(v)) for v in ints), *(repr(float(v)) for v in floats), str(m.autocontinue)]))
    return "\n".join(lines) + "\n"

"""MAVLink messages from the 6-DoF record: every unit conversion and scaling, in one place.

Pure: a record row (``trajectory.FDM_CHANNELS`` order, SI units, radians) and the scenario in,
pymavlink message objects out. No sockets, no clocks: times are the flight's simulated
seconds ``t_s`` plus a fixed Unix epoch chosen by the caller.

What the vehicle is (see docs/mavlink.md):
- system 1, component 1 (MAV_COMP_ID_AUTOPILOT1), MAV_TYPE_FIXED_WING,
  MAV_AUTOPILOT_GENERIC: no real firmware's modes or parameters are pretended;
- base_mode = custom mode enabled | auto | stabilize | armed, always (the aircraft flies
  its schedule by itself from the first tick to the last);
- custom_mode = what the guidance layer is doing (``flight_mode``), highest that applies:
  100 SCHEDULE, 101 RETURN (alpha > 0), 102 ALT_HOLD (beta > 0), 103 STALL_PROTECT,
  104 BATTERY_EMPTY. From 100 on because pymavlink (MAVProxy) reads the custom modes of
  any non-PX4 fixed wing as ArduPlane's (0 MANUAL ... 25): 0-4 would show as MANUAL,
  CIRCLE, STABILIZE, TRAINING, ACRO; 100-104 show as Mode(100) ...;
- system_status ACTIVE, CRITICAL while the state of charge is below the scenario's floor;
  the last heartbeat of a flight says POWEROFF, or EMERGENCY when the aircraft was lost.

The battery (SYS_STATUS, BATTERY_STATUS) is the scenario's pack as the record has it: terminal
voltage and current (positive discharging), the state of charge, and the charge that has flowed
out of it since the start (``MessageBuilder.count_charge``, the one thing kept from tick to
tick). A store without cells (``cells_series`` 0) has no voltage or current: the spec's
"unknown" values.
"""

import bisect
import math
import struct
import zlib
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
from pymavlink.dialects.v20 import common as mavlink  # MAVLink 2 whatever MAVLINK20 says

from .. import __version__
from ..physics.angles import compass_deg, wrap_pi
from ..physics.atmosphere import temperature_pressure_scalar
from ..physics.battery import pack
from ..physics.geodesy import geodetic_from_local
from ..physics.solar import CONSTANT_EFFICIENCY
from ..planning import guidance as gd
from ..planning.schedule import PatternSchedule
from ..planning.trajectory import FDM_INDEX as _COL

SYSTEM_ID = 1
COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1
VEHICLE_TYPE = mavlink.MAV_TYPE_FIXED_WING
AUTOPILOT = mavlink.MAV_AUTOPILOT_GENERIC  # no real firmware's modes or parameters are pretended

MODE_SCHEDULE, MODE_RETURN, MODE_ALT_HOLD, MODE_STALL_PROTECT, MODE_BATTERY_EMPTY = range(100, 105)
MODES = {  # custom_mode: (name, STATUSTEXT "NAME: text" on a change, <= 50 characters)
    MODE_SCHEDULE: ("SCHEDULE", "following the schedule"),
    MODE_RETURN: ("RETURN", "pulling back toward the station"),
    MODE_ALT_HOLD: ("ALT_HOLD", "holding the target altitude"),
    MODE_STALL_PROTECT: ("STALL_PROTECT", "holding the stall airspeed floor"),
    MODE_BATTERY_EMPTY: ("BATTERY_EMPTY", "motors on spare solar power only"),
}
BASE_MODE = (
    mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
    | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
)
LOW_SOC_MARGIN = 0.10  # BATTERY_STATUS says LOW within 10 points above the scenario's floor
# sensors and controllers the simulated aircraft has (SYS_STATUS), all enabled and healthy
# except the battery below its floor
SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
)
# AUTOPILOT_VERSION.capabilities; not FTP, which is NAKed (MAVProxy then asks PARAM_REQUEST_LIST)
CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
)

UINT16_MAX = 65535
INT16_MAX = 32767
INT32_MAX = 2**31 - 1
MV_MAX = UINT16_MAX - 1  # the largest voltage a uint16 voltage field carries [mV]
CELL_FIELDS = 10  # BATTERY_STATUS.voltages: cells 1-10 ...
CELL_EXT_FIELDS = 4  # ... voltages_ext: cells 11-14
BATTERY_TYPES = {"nmc": mavlink.MAV_BATTERY_TYPE_LION, "lfp": mavlink.MAV_BATTERY_TYPE_LIFE}  # by OCV curve

# record columns
_T_H, _X, _Y, _Z, _DIST = _COL["time_h"], _COL["x_m"], _COL["y_m"], _COL["altitude_m"], _COL["distance_m"]
_TAS, _EAS, _HDG, _VN, _VE, _VZ = (
    _COL[c] for c in ("airspeed_mps", "eas_mps", "heading_rad", "ground_north_mps", "ground_east_mps", "climb_mps")
)
_WN, _WE, _SOLAR, _OUT, _ENERGY, _SOC = (
    _COL[c] for c in ("wind_north_mps", "wind_east_mps", "solar_w", "out_w", "energy_wh", "soc")
)
_ALPHA, _BETA, _SEG, _ROLL, _PITCH = (_COL[c] for c in ("alpha", "beta", "segment", "roll_rad", "pitch_attitude_rad"))
_THROTTLE, _STALL_PROT, _AS_CMD, _HDG_CMD = (
    _COL[c] for c in ("throttle", "stall_protection", "airspeed_cmd_mps", "heading_cmd_rad")
)
_VOLT, _AMP = _COL["pack_voltage_v"], _COL["pack_current_a"]


def _int(value, lo, hi, invalid):
    """Rounded and clamped to [lo, hi]; ``invalid`` when not finite (a lost aircraft's NaN)."""
    if not math.isfinite(value):
        return invalid
    return min(hi, max(lo, int(round(value))))


def _deg360(angle_rad):
    return float(compass_deg(angle_rad)) if math.isfinite(angle_rad) else math.nan


def _cdeg(angle_rad):
    """Compass angle [cdeg] in 0..35999; UINT16_MAX (unknown) when not finite."""
    return int(round(100.0 * _deg360(angle_rad))) % 36000 if math.isfinite(angle_rad) else UINT16_MAX


def _measured(value, lo, hi, unknown):
    """A measurement rounded and clamped to [lo, hi] (not rolled over): ``unknown`` (the field's
    "not provided") when not finite, and one that rounds to ``unknown`` sent one less (a measured
    -1 cA as -2: the spec's own way for voltages_ext, where a measured 0 is sent as 1)."""
    if not math.isfinite(value):
        return unknown
    v = min(hi, max(lo, int(round(value))))
    return v - 1 if v == unknown else v


def battery_type(battery):
    """MAV_BATTERY_TYPE of a scenario's battery: the chemistry whose OCV curve its pack's table is
    (LION for NMC, LIFE for LiFePO4, built by ``battery.pack`` as the scenario builds it);
    UNKNOWN for a store without cells or a table of no known curve."""
    n = battery.cells_series
    if n <= 0:
        return mavlink.MAV_BATTERY_TYPE_UNKNOWN
    for chemistry, mav_type in BATTERY_TYPES.items():
        ocv_v = pack(1.0, 0.5, 0.0, 1.0, 1.0, chemistry, n, 0.0, 1.0, battery.usable_fraction).ocv_v
        if ocv_v.shape == battery.ocv_v.shape and np.allclose(ocv_v, battery.ocv_v, rtol=1e-9, atol=0.0):
            return mav_type
    return mavlink.MAV_BATTERY_TYPE_UNKNOWN


def cell_voltages_mv(cells_series, voltage_v):
    """BATTERY_STATUS (voltages [10], voltages_ext [4]) [mV] of a pack of ``cells_series`` cells at
    the terminal voltage ``voltage_v`` [V], as common.xml asks:

    - up to 14 cells: each at voltage_v / cells_series (the cells of a series string share the
      pack's voltage evenly: the model has one OCV curve and one resistance for them all);
    - more cells than the message has fields (the seed's 96): their voltages cannot be sent one by
      one, so the pack's, in the form for cells not measured one by one: in cell 0, and when above
      UINT16_MAX - 1 mV, that much in cell 0, 1, ... and the rest in the next cell (to 917 V with
      voltages_ext, which receivers add up as they do voltages);
    - no cells, a voltage not finite or beyond that: unknown.

    Unused cells are UINT16_MAX in ``voltages`` and 0 ("not present") in ``voltages_ext``, where a
    measured 0 is sent as 1."""
    unknown = [UINT16_MAX] * CELL_FIELDS, [0] * CELL_EXT_FIELDS
    if cells_series <= 0 or not math.isfinite(voltage_v) or voltage_v < 0.0:
        return unknown
    if cells_series <= CELL_FIELDS + CELL_EXT_FIELDS:
        cells = [min(MV_MAX, int(round(1e3 * voltage_v / cells_series)))] * cells_series
    else:
        total_mv = int(round(1e3 * voltage_v))
        full, rest = divmod(total_mv, MV_MAX)
        cells = [MV_MAX] * full + ([rest] if rest or not full else [])
        if len(cells) > CELL_FIELDS + CELL_EXT_FIELDS:
            return unknown
    voltages = cells[:CELL_FIELDS] + [UINT16_MAX] * (CELL_FIELDS - len(cells[:CELL_FIELDS]))
    ext = [max(1, v) for v in cells[CELL_FIELDS:]]
    return voltages, ext + [0] * (CELL_EXT_FIELDS - len(ext))


def centiamps(current_a):
    """A current [A] as SYS_STATUS/BATTERY_STATUS.current_battery [cA], int16, positive discharging,
    negative charging: clamped to the field (not rolled over), -1 ("not measured") when not
    finite, and a measured -1 cA sent as -2."""
    return _measured(100.0 * current_a, -INT16_MAX - 1, INT16_MAX, -1)


def flight_mode(row):
    """custom_mode of a record row: the highest of the modes that apply."""
    if row[_SOC] <= 0.0:
        return MODE_BATTERY_EMPTY
    if row[_STALL_PROT] > 0.5:
        return MODE_STALL_PROTECT
    if row[_BETA] > 0.0:
        return MODE_ALT_HOLD
    if row[_ALPHA] > 0.0:
        return MODE_RETURN
    return MODE_SCHEDULE


def charge_state(row, battery):
    """MAV_BATTERY_CHARGE_STATE of a row: CHARGING while the sun more than covers the load
    and the battery is not full, else by the state of charge against the floor."""
    soc = row[_SOC]
    if row[_SOLAR] > row[_OUT] and row[_ENERGY] < battery.capacity_wh:
        return mavlink.MAV_BATTERY_CHARGE_STATE_CHARGING
    if soc <= 0.0:
        return mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY
    if soc < battery.min_soc:
        return mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL
    if soc < battery.min_soc + LOW_SOC_MARGIN:
        return mavlink.MAV_BATTERY_CHARGE_STATE_LOW
    return mavlink.MAV_BATTERY_CHARGE_STATE_OK


def system_status(row, battery):
    return mavlink.MAV_STATE_CRITICAL if row[_SOC] < battery.min_soc else mavlink.MAV_STATE_ACTIVE


def vehicle_state(row, battery):
    """(custom_mode, system_status, charge_state): what a change of is worth recording at once."""
    return flight_mode(row), system_status(row, battery), charge_state(row, battery)


def heartbeat(custom_mode, status):
    return mavlink.MAVLink_heartbeat_message(VEHICLE_TYPE, AUTOPILOT, BASE_MODE, custom_mode, status, 3)


def statustext(severity, text):
    return mavlink.MAVLink_statustext_message(severity, text.encode("ascii", "replace")[:50], 0, 0)


STATUSTEXT_CHARS = 50  # STATUSTEXT.text
MAX_TEXT_CHARS = 200  # a long text is cut here (four chunks)


def statustext_chunks(severity, text, text_id):
    """A text as STATUSTEXT messages: one (id 0) when it fits in 50 characters, else chunks of
    50 with ``text_id`` (1..65535, unique among the long texts of a flight) and chunk_seq 0, 1 ...
    A receiver takes a chunk shorter than 50 characters for the last one (MAVLink 2 STATUSTEXT;
    MAVProxy and QGroundControl join them), so an empty chunk ends a text whose length is a
    multiple of 50."""
    data = text.encode("ascii", "replace")
    if len(data) <= STATUSTEXT_CHARS:
        return (statustext(severity, text),)
    if len(data) > MAX_TEXT_CHARS:
        data = data[: MAX_TEXT_CHARS - 3] + b"..."
    chunks = [data[i : i + STATUSTEXT_CHARS] for i in range(0, len(data), STATUSTEXT_CHARS)]
    if len(chunks[-1]) == STATUSTEXT_CHARS:
        chunks.append(b"")
    return tuple(mavlink.MAVLink_statustext_message(severity, c, text_id, i) for i, c in enumerate(chunks))


# ---------------------------------------------------------------- plan ids (MAVLink 2 extensions)
# The mission protocol's plan ids (mavlink.io, "Mission Protocol: Detecting Mission/Plan Changes";
# common.xml since mavlink/mavlink#2012, 2023-11): MISSION_COUNT.opaque_id names the plan a
# download gets, MISSION_CURRENT.mission_id / fence_id / rally_points_id the plans on the vehicle
# now; a ground station that sees an id other than the one it downloaded fetches that plan again.
# pymavlink 2.4.50's common dialect predates them, so the messages are built here with those
# fields appended. Extension fields go on the wire after the others, in declaration order, and are
# not part of crc_extra: the packets are the current dialect's, and a receiver with an older one
# (pymavlink's) decodes them without the ids.


def _with_extensions(base, fields):
    """The pymavlink message class ``base`` with the extension ``fields`` ((name, C type, struct
    code), ...) appended; ``base`` itself when its dialect has them already."""
    missing = [f for f in fields if f[0] not in base.fieldnames]
    if not missing:
        return base
    names = [name for name, _, _ in missing]
    fmt = base.native_format.decode("ascii") + "".join(code for _, _, code in missing)
    n = len(base.fieldnames)

    class Extended(base):
        fieldnames = base.fieldnames + names
        ordered_fieldnames = base.ordered_fieldnames + names
        fieldtypes = base.fieldtypes + [ctype for _, ctype, _ in missing]
        native_format = bytearray(fmt, "ascii")
        orders = base.orders + list(range(n, n + len(names)))
        lengths = base.lengths + [1] * len(names)
        array_lengths = base.array_lengths + [0] * len(names)
        unpacker = struct.Struct(fmt)

        def __init__(self, *args, **extensions):
            base.__init__(self, *args)
            self._fieldnames = type(self).fieldnames
            for name in names:
                setattr(self, name, extensions.get(name, 0))

        def pack(self, mav, force_mavlink1=False):
            values = [getattr(self, name) for name in self.ordered_fieldnames]
            return self._pack(mav, self.crc_extra, self.unpacker.pack(*values), force_mavlink1=force_mavlink1)

    Extended.__name__ = Extended.__qualname__ = base.__name__
    return Extended


_U32 = "uint32_t", "I"
MissionCount = _with_extensions(mavlink.MAVLink_mission_count_message, [("opaque_id", *_U32)])
MissionCurrent = _with_extensions(
    mavlink.MAVLink_mission_current_message,
    [("mission_id", *_U32), ("fence_id", *_U32), ("rally_points_id", *_U32)],
)
_EXTENDED = {cls.id: cls for cls in (MissionCount, MissionCurrent)}


def mission_count(target_system, target_component, count, mission_type, opaque_id):
    """MISSION_COUNT with the plan's ``opaque_id`` (0: not known)."""
    return MissionCount(target_system, target_component, count, mission_type, opaque_id=opaque_id)


def mission_current(seq, total, mission_id, fence_id, rally_points_id=0):
    """MISSION_CURRENT of a vehicle flying its mission (ACTIVE, in mission mode) with the plans' ids
    (0: no such plan)."""
    return MissionCurrent(
        seq,
        total,
        mavlink.MISSION_STATE_ACTIVE,
        1,
        mission_id=mission_id,
        fence_id=fence_id,
        rally_points_id=rally_points_id,
    )


def with_extensions(msg):
    """A decoded MISSION_COUNT or MISSION_CURRENT with its plan ids, read from the packet (0 where
    the sender left them out); any other message as it is."""
    cls = _EXTENDED.get(msg.get_msgId())
    if cls is None or isinstance(msg, cls):
        return msg
    buf = msg.get_msgbuf()
    start = mavlink.HEADER_LEN_V2 if buf[0] == mavlink.PROTOCOL_MARKER_V2 else mavlink.HEADER_LEN_V1
    size = cls.unpacker.size
    values = dict(
        zip(cls.ordered_fieldnames, cls.unpacker.unpack(bytes(buf[start : start + buf[1]]).ljust(size, b"\0")[:size]))
    )
    base = type(msg)
    out = cls(
        *(values[name] for name in base.fieldnames), **{k: values[k] for k in cls.fieldnames[len(base.fieldnames) :]}
    )
    out.__dict__.update((k, v) for k, v in vars(msg).items() if k.startswith("_") and k != "_fieldnames")
    return out


def version_number(version=__version__):
    """AUTOPILOT_VERSION.flight_sw_version: major, minor, patch, FIRMWARE_VERSION_TYPE bytes."""
    parts = [int(p) if p.isdigit() else 0 for p in version.split(".")[:3]] + [0, 0, 0]
    return (
        (parts[0] & 255) << 24 | (parts[1] & 255) << 16 | (parts[2] & 255) << 8 | mavlink.FIRMWARE_VERSION_TYPE_OFFICIAL
    )


def autopilot_version():
    return mavlink.MAVLink_autopilot_version_message(
        CAPABILITIES, version_number(), 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0, [0] * 18
    )


def home_position(station, time_usec=0):
    """HOME_POSITION: the station's ground point, at sea level (the scenario has no terrain), so
    that a ground station's relative altitude is the altitude above mean sea level."""
    lat, lon = _e7(station.latitude_deg), _e7(station.longitude_deg)
    return mavlink.MAVLink_home_position_message(
        lat, lon, 0, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, time_usec
    )


def _e7(deg):
    return _int(deg * 1e7, -(2**31), 2**31 - 1, 0)


# ---------------------------------------------------------------- parameters


def scenario_parameters(scenario, schedule, hours, closed_loop, rate_hz):
    """The read-only PARAM set: (name <= 16 characters, value) of the scenario as flown,
    units in the names (percentages as %). Served as MAV_PARAM_TYPE_REAL32 in this order
    (the index)."""
    a, b, s, st, bd, g, f = (
        scenario.airframe,
        scenario.battery,
        scenario.sun,
        scenario.station,
        scenario.bounds,
        scenario.guidance,
        scenario.fdm,
    )
    deg = math.degrees
    params = [
        ("AIR_MASS_KG", a.mass_kg),
        ("AIR_WING_M2", a.wing_area_m2),
        ("AIR_ASPECT", a.aspect_ratio),
        ("AIR_OSWALD", a.oswald_efficiency),
        ("AIR_CD0", a.cd0),
        ("AIR_CL_MAX", a.cl_max),
        ("AIR_PROP_EFF_PCT", 100 * a.prop_efficiency),
        ("AIR_AVIONICS_W", a.avionics_power_w),
        ("BATT_CAP_WH", b.capacity_wh),
        ("BATT_SOC0_PCT", 100 * b.initial_soc),
        ("BATT_FLOOR_PCT", 100 * b.min_soc),
        ("BATT_CHG_EFF_PCT", 100 * b.charge_efficiency),
        ("BATT_DIS_EFF_PCT", 100 * b.discharge_efficiency),
        ("BATT_CELLS", b.cells_series),  # 0: an ideal store without cells, and no more BATT_ values
        ("BATT_CAP_AH", b.capacity_ah if b.cells_series else None),
        ("BATT_RES_MOHM", 1e3 * b.resistance_ohm if b.cells_series else None),
        ("BATT_USABLE_PCT", 100 * b.usable_fraction if b.cells_series else None),
        ("SUN_PANEL_M2", s.panel_area_m2),
        ("SUN_EFF_PCT", 100 * s.panel_efficiency if s.panel_model == CONSTANT_EFFICIENCY else None),
        ("SUN_IRRAD_WPM2", s.irradiance_wpm2),
        ("SUN_RISE_H", getattr(s, "sunrise_h", None)),
        ("SUN_SET_H", getattr(s, "sunset_h", None)),
        ("SUN_DAY_OF_YEAR", getattr(s, "day_of_year", None)),
        ("STN_LAT_DEG", st.latitude_deg),
        ("STN_LON_DEG", st.longitude_deg),
        ("STN_RADIUS_M", st.radius_m),
        ("STN_ALT_MIN_M", st.altitude_min_m),
        ("STN_ALT_MAX_M", st.altitude_max_m),
        ("STN_ALT_INIT_M", st.initial_altitude_m),
        ("STN_ALT_TGT_M", st.target_altitude_m),
        ("LIM_AS_MIN_MPS", bd.airspeed_min_mps),
        ("LIM_AS_MAX_MPS", bd.airspeed_max_mps),
        ("LIM_PIT_MIN_DEG", deg(bd.pitch_min_rad)),
        ("LIM_PIT_MAX_DEG", deg(bd.pitch_max_rad)),
        ("GUID_ENABLED", 1.0 if closed_loop else 0.0),
        ("GUID_A_START_M", g.alpha_start_m),
        ("GUID_A_FULL_M", g.alpha_full_m),
        ("GUID_KP_RAD_M", g.kp_rad_per_m),
        ("GUID_B_START_M", g.beta_start_m),
        ("GUID_B_FULL_M", g.beta_full_m),
        ("FDM_RATE_HZ", rate_hz),
        ("FDM_GUID_RATE_HZ", f.guidance_rate_hz),
        ("FDM_STALL_MARGIN", f.stall_margin),
        ("FDM_BANK_LIM_DEG", deg(f.bank_limit_rad)),
        ("FDM_MOT_EFF_PCT", 100 * f.motor_efficiency),
        ("FDM_LOST_ALT_M", f.lost_altitude_m),
        ("SCHED_SEGMENTS", schedule.n_segments),
        ("SCHED_SEG_H", schedule.segment_h),
        ("SCHED_START_H", scenario.mission.start_time_h),
        ("FLIGHT_H", hours),
    ]
    w = scenario.wind.field if scenario.wind.kind == "linear-shear" else None
    if w is not None:  # the parameters of a linear-shear field
        params += [
            ("WIND_BASE_MPS", w.base_mps),
            ("WIND_AMP_MPS", w.amplitude_mps),
            ("WIND_PHASE_H", w.phase_h),
            ("WIND_PERIOD_H", w.period_h),
            ("WIND_SHR_MPS_KM", 1e3 * w.shear_per_s),
            ("WIND_REF_ALT_M", w.reference_altitude_m),
            ("WIND_DIR_DEG", deg(w.direction_rad)),
        ]
    # what a model does not use (a half-sine day has no day of year) is left out
    return tuple((name, float(v)) for name, v in params if v is not None and math.isfinite(float(v)))


def param_value(params, index):
    name, value = params[index]
    return mavlink.MAVLink_param_value_message(
        name.encode("ascii"), value, mavlink.MAV_PARAM_TYPE_REAL32, len(params), index
    )


# ---------------------------------------------------------------- mission


class MissionItem(NamedTuple):
    """One MISSION_ITEM_INT without its addressing and sequence number."""

    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int  # latitude [degE7] (or 0)
    y: int  # longitude [degE7] (or 0)
    z: float  # altitude [m above mean sea level] (or 0)
    current: int = 0
    autocontinue: int = 1

    def message(self, seq, mission_type, target_system=0, target_component=0):
        return mavlink.MAVLink_mission_item_int_message(
            target_system,
            target_component,
            seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            self.param1,
            self.param2,
            self.param3,
            self.param4,
            self.x,
            self.y,
            self.z,
            mission_type,
        )

    def float_message(self, seq, mission_type, target_system=0, target_component=0):
        """The deprecated MISSION_ITEM (degrees as floats), for ground stations that ask for it and
        for mission files. Degrees are degE7 / 1e7, the double nearest the decimal (32.7, where
        degE7 x 1e-7 gives 32.699999999999996; the same float32 on the wire)."""
        per_unit = 1e7 if self.frame == mavlink.MAV_FRAME_GLOBAL else 1.0
        return mavlink.MAVLink_mission_item_message(
            target_system,
            target_component,
            seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            self.param1,
            self.param2,
            self.param3,
            self.param4,
            self.x / per_unit,
            self.y / per_unit,
            self.z,
            mission_type,
        )

    @classmethod
    def from_message(cls, msg):
        return cls(
            msg.frame,
            msg.command,
            msg.param1,
            msg.param2,
            msg.param3,
            msg.param4,
            msg.x,
            msg.y,
            msg.z,
            msg.current,
            msg.autocontinue,
        )


@dataclass(frozen=True)
class MissionPlan:
    """The schedule's plan as mission items, and which item is current when.

    ``items`` (``mission_plan`` gives the layout): waypoint 0 where the plan starts, then the
    segments: DO_CHANGE_SPEEDs with their commanded (true) airspeeds and the navigation items
    that fly them, waypoints on the planned path (format 1), loiters and waypoints (format 2).
    ``waypoint_times_s``/``waypoint_seqs``: the planned time each navigation item is done (a
    waypoint reached, a loiter's time over) and its sequence number; MISSION_CURRENT names the
    first not yet done. ``fence``: the station circle as one inclusion circle (display: the
    guidance layer, not a fence action, keeps the aircraft there).
    """

    items: tuple
    waypoint_times_s: tuple
    waypoint_seqs: tuple
    fence: tuple
    dropped: int = 0  # items beyond what MISSION_COUNT can count (``carried``), not in ``items``

    def carried(self):
        """The plan as MAVLink can carry it: MISSION_COUNT is a uint16, so a mission of more
        than 65,535 items keeps its first 65,535 (``dropped`` says how many went)."""
        if len(self.items) <= UINT16_MAX:
            return self
        keep = [(t, s) for t, s in zip(self.waypoint_times_s, self.waypoint_seqs) if s < UINT16_MAX]
        return MissionPlan(self.items[:UINT16_MAX], tuple(t for t, _ in keep), tuple(s for _, s in keep), self.fence,
                           len(self.items) - UINT16_MAX)  # fmt: skip

    def current_seq(self, t_s):
        if not self.waypoint_seqs:
            return 0
        i = min(bisect.bisect_right(self.waypoint_times_s, t_s + 1e-6), len(self.waypoint_seqs) - 1)
        return self.waypoint_seqs[i]

    def items_of(self, mission_type):
        if mission_type == mavlink.MAV_MISSION_TYPE_MISSION:
            return self.items
        if mission_type == mavlink.MAV_MISSION_TYPE_FENCE:
            return self.fence
        return ()

    @cached_property
    def mission_id(self):
        return plan_id(self.items)

    @cached_property
    def fence_id(self):
        return plan_id(self.fence)

    def ids(self):
        """{mission_type: opaque id} of the mission and the fence."""
        return {mavlink.MAV_MISSION_TYPE_MISSION: self.mission_id, mavlink.MAV_MISSION_TYPE_FENCE: self.fence_id}


def plan_id(items):
    """The opaque id of a plan (MISSION_COUNT.opaque_id, MISSION_CURRENT.mission_id/fence_id): a
    CRC-32 of its items, so the same items always have the same id and other items (almost
    surely) another; never 0, which means "no plan"; 0 for no items."""
    return (zlib.crc32(repr(tuple(items)).encode()) or 1) if items else 0


MISSION_SPACING_S = 900.0  # format 1: planned-path waypoints every 15 min of the plan ...
MISSION_MAX_WAYPOINTS = 400  # ... widened for long flights to keep the mission this short
ALTITUDE_CHANGE_M = 1.0  # format 2: a loiter this close to the altitude before it needs no LOITER_TO_ALT [m]


def mission_plan(scenario, schedule, planned, hours=None):
    """MissionPlan from a schedule and its kinematic replay ``planned`` (a Trajectory, the same
    closed loop as the flight) over ``hours`` (default: all of ``planned``), from where
    ``planned`` starts: the flight's start for the plan made before take-off, the state a plan
    made in flight started from for a replanned one. Times are the flight's (s after its start).
    Item 0 is a NAV_WAYPOINT where ``planned`` starts (current; the home slot of the tools that
    take item 0 for home), and a plan that starts mid-segment begins with that segment's airspeed.

    Format 1 (``Schedule``): the planned path sampled, per segment a DO_CHANGE_SPEED and then
    NAV_WAYPOINTs where the path is on the flight's clock, every ``MISSION_SPACING_S`` (fewer
    for long flights); segments start on that clock too.

    Format 2 (``PatternSchedule``): the plan as an autopilot flies it, segment by segment
    (the last holding on to the end, as the guidance flies it):

    - a DO_CHANGE_SPEED (airspeed) when the airspeed changes;
    - an orbit: a NAV_LOITER_TO_ALT (param2 the radius, negative anticlockwise as MAVLink
      signs loiter radii; the centre; z the target) when its altitude is not the one before
      it, then a NAV_LOITER_TIME (param1 its time [s], param3 the signed radius, the centre,
      z the target); consecutive segments of the same loiter and airspeed are one loiter of
      their total time;
    - a racetrack has no MAVLink item: it loiters about its centre on the circle that
      contains it (radius + half the straight legs' length), at its airspeed (its airspeed
      toward the sun and its axis are not in the mission);
    - a gravity segment has no fixed altitude: its loiter is at the band's floor, where the
      rule glides back to;
    - a heading segment: a NAV_WAYPOINT where the planned path is at its end.

    The plan changes altitude while it loiters, so a loiter's time is its segments' time and
    MISSION_CURRENT names the LOITER_TIME from its start; an autopilot flying the mission
    reaches the altitude in the LOITER_TO_ALT before it counts that time."""
    st = scenario.station
    flight_start_h = scenario.mission.start_time_h
    t0_s = (float(planned.time_h[0]) - flight_start_h) * 3600.0
    horizon_s = planned.n_steps * planned.dt_s if hours is None else hours * 3600.0
    end_s = t0_s + horizon_s
    segment_s = schedule.segment_h * 3600.0
    schedule_s = (schedule.start_h(flight_start_h) - flight_start_h) * 3600.0  # when its segment 0 starts

    def waypoint(t_s):
        k = min(planned.n_steps, max(0, int(round((t_s - t0_s) / planned.dt_s))))
        lat, lon = geodetic_from_local(planned.x_m[k], planned.y_m[k], st.latitude_deg, st.longitude_deg)
        return MissionItem(
            mavlink.MAV_FRAME_GLOBAL,
            mavlink.MAV_CMD_NAV_WAYPOINT,
            0.0,
            0.0,
            0.0,
            math.nan,
            _e7(lat),
            _e7(lon),
            float(planned.altitude_m[k]),
        )

    if isinstance(schedule, PatternSchedule):
        spans = _segment_spans(schedule.n_segments, t0_s, end_s, segment_s, schedule_s)
        items, wp_times, wp_seqs = _pattern_items(scenario, schedule, spans, waypoint)
    else:
        items, wp_times, wp_seqs = _sampled_items(schedule, waypoint, t0_s, end_s, segment_s, schedule_s)
    fence = (
        MissionItem(
            mavlink.MAV_FRAME_GLOBAL,
            mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
            float(st.radius_m),
            0.0,
            0.0,
            0.0,
            _e7(st.latitude_deg),
            _e7(st.longitude_deg),
            0.0,
        ),
    )
    return MissionPlan(tuple(items), tuple(wp_times), tuple(wp_seqs), fence)


def _speed_item(airspeed_mps):
    """DO_CHANGE_SPEED to an airspeed (param1 0: airspeed; param3 -1: throttle unchanged)."""
    return MissionItem(
        mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_CHANGE_SPEED, 0.0, float(airspeed_mps), -1.0, 0.0, 0, 0, 0.0
    )


def _sampled_items(schedule, waypoint, t0_s, end_s, segment_s, schedule_s):
    """Format 1's (items, waypoint times, waypoint seqs): ``waypoint(t_s)`` every spacing."""
    horizon_s = end_s - t0_s
    per_segment = max(1, int(round(segment_s / MISSION_SPACING_S)))
    spacing_s = segment_s / per_segment
    if horizon_s / spacing_s > MISSION_MAX_WAYPOINTS:
        spacing_s = horizon_s / MISSION_MAX_WAYPOINTS
    first = math.floor((t0_s + 1e-6) / spacing_s) + 1  # the first point of the clock's grid after t0
    last = math.ceil((end_s - 1e-6) / spacing_s)  # ... and the first at or after the end
    times = [t0_s] + [j * spacing_s for j in range(first, last)] + [end_s]
    items, wp_times, wp_seqs = [waypoint(t0_s)._replace(current=1)], [t0_s], [0]
    speed_segment = -1
    for j in range(1, len(times)):
        seg = min(max(0, int((times[j - 1] - schedule_s) / segment_s + 1e-9)), schedule.n_segments - 1)
        if seg != speed_segment:  # a new segment starts before this waypoint: its airspeed first
            speed_segment = seg
            items.append(_speed_item(schedule.airspeed_mps[seg]))
        wp_seqs.append(len(items))
        wp_times.append(times[j])
        items.append(waypoint(times[j]))
    return items, wp_times, wp_seqs


def _segment_spans(n_segments, t0_s, end_s, segment_s, schedule_s):
    """[(segment, start_s, end_s)] flown over [t0_s, end_s): from the segment flying at t0_s
    (segment 0 before the schedule starts), the last one holding on to the end."""
    k = min(max(0, int((t0_s - schedule_s) / segment_s + 1e-9)), n_segments - 1)
    spans, start_s = [], t0_s
    while start_s < end_s - 1e-6:
        stop_s = end_s if k == n_segments - 1 else min(end_s, schedule_s + (k + 1) * segment_s)
        if stop_s - start_s > 1e-6:  # not the sliver of a t0 that rounds onto a segment's end
            spans.append((k, start_s, stop_s))
        k, start_s = k + 1, max(start_s, stop_s)
    return spans


def _loiter_of(row, floor_m):
    """The loiter flying format-2 command ``row``: (pattern, centre north [m], centre east [m],
    radius [m] signed by direction (+ clockwise), airspeed [m/s], altitude [m]; the band's floor
    ``floor_m`` for the gravity rule), or None for a heading segment. A racetrack's circle
    contains it: radius + half length."""
    kind = int(row[gd.K_KIND])
    if kind == gd.HEADING:
        return None
    radius_m = float(row[gd.K_RADIUS]) + (float(row[gd.K_HALF_LENGTH]) if kind == gd.RACETRACK else 0.0)
    altitude_m = floor_m if math.isnan(row[gd.K_ALTITUDE]) else float(row[gd.K_ALTITUDE])
    return (
        kind,
        float(row[gd.K_CENTER_N]),
        float(row[gd.K_CENTER_E]),
        math.copysign(radius_m, row[gd.K_TURN]),
        float(row[gd.K_AIRSPEED]),
        altitude_m,
    )


def _pattern_items(scenario, schedule, spans, waypoint):
    """Format 2's (items, navigation item times, their seqs) for ``spans`` (``_segment_spans``):
    the layout ``mission_plan`` describes."""
    st = scenario.station
    loiters = []  # [loiter or None, segment, start_s, end_s], consecutive equal loiters merged
    for k, start_s, stop_s in spans:
        loiter = _loiter_of(schedule.rows[k], st.altitude_min_m)
        if loiter is not None and loiters and loiters[-1][0] == loiter:
            loiters[-1][3] = stop_s
        else:
            loiters.append([loiter, k, start_s, stop_s])
    t0_s = spans[0][1]
    items, times, seqs = [waypoint(t0_s)._replace(current=1)], [t0_s], [0]
    airspeed_mps = math.nan  # not yet commanded: the first segment's airspeed always goes in
    for loiter, k, start_s, stop_s in loiters:
        altitude_before_m = items[seqs[-1]].z  # where the last navigation item leaves the aircraft
        v = float(schedule.rows[k, gd.K_AIRSPEED])
        if v != airspeed_mps:
            airspeed_mps = v
            items.append(_speed_item(v))
        if loiter is None:
            items.append(waypoint(stop_s))
        else:
            _, north_m, east_m, radius_m, _, altitude_m = loiter
            lat, lon = geodetic_from_local(north_m, east_m, st.latitude_deg, st.longitude_deg)
            x, y = _e7(lat), _e7(lon)
            if abs(altitude_m - altitude_before_m) > ALTITUDE_CHANGE_M:
                # param1 0: done once at the altitude; param4 0: the track out starts at the centre
                items.append(
                    MissionItem(
                        mavlink.MAV_FRAME_GLOBAL,
                        mavlink.MAV_CMD_NAV_LOITER_TO_ALT,
                        0.0,
                        radius_m,
                        0.0,
                        0.0,
                        x,
                        y,
                        altitude_m,
                    )
                )
            items.append(
                MissionItem(
                    mavlink.MAV_FRAME_GLOBAL,
                    mavlink.MAV_CMD_NAV_LOITER_TIME,
                    stop_s - start_s,
                    0.0,
                    radius_m,
                    0.0,
                    x,
                    y,
                    altitude_m,
                )
            )
        seqs.append(len(items) - 1)
        times.append(stop_s)
    return items, times, seqs


# ---------------------------------------------------------------- telemetry from a row


class MessageBuilder:
    """Telemetry messages of one record row: ``build(name, t_s, row, prev)``.

    ``epoch_us``: Unix time [us] of t_s = 0 (time_usec fields, SYSTEM_TIME, the tlog);
    ``prev``: the row before, for the attitude rates (Euler-angle rates over the last
    guidance tick: the record holds no body rates). Missing ``prev`` gives zero rates.
    ``mission``: the MissionPlan on the vehicle (MISSION_CURRENT, HIGH_LATENCY2.wp_num); a new
    plan in flight replaces it. ``consumed_ah``: the charge that has flowed out of the pack since
    the start [Ah], net of what the sun put in (BATTERY_STATUS.current_consumed), as
    ``count_charge`` is told of every row.
    """

    NAMES = (
        "HEARTBEAT",
        "SYS_STATUS",
        "SYSTEM_TIME",
        "GPS_RAW_INT",
        "ATTITUDE",
        "GLOBAL_POSITION_INT",
        "VFR_HUD",
        "BATTERY_STATUS",
        "HOME_POSITION",
        "EXTENDED_SYS_STATE",
        "WIND_COV",
        "MISSION_CURRENT",
        "HIGH_LATENCY2",
    )

    def __init__(self, scenario, epoch_us, mission=None):
        self.scenario = scenario
        self.battery = scenario.battery
        self.station = scenario.station
        self.epoch_us = int(epoch_us)
        self.mission = mission
        self._build = {name: getattr(self, "_" + name.lower()) for name in self.NAMES}
        self._ll_key, self._ll = None, (0, 0)  # the last position converted: messages of a tick share it
        self.battery_type = battery_type(self.battery)
        self.consumed_ah = 0.0
        self._counted = None  # (t_s, current [A]) of the last row counted

    def count_charge(self, t_s, row):
        """Count the charge up to the row at ``t_s`` (call it with every row, in order, before
        building its messages): the last row's current flowed until t_s (row k's current acts
        over [t_k, t_k+1), trajectory.py), so ``consumed_ah`` is the record's left Riemann sum of
        the current, discharge positive, charge negative. A current that is not finite (a lost
        aircraft's) adds nothing."""
        if self._counted is not None:
            t0_s, current_a = self._counted
            if math.isfinite(current_a) and t_s > t0_s:
                self.consumed_ah += current_a * (t_s - t0_s) / 3600.0
        self._counted = float(t_s), float(row[_AMP])

    def build(self, name, t_s, row, prev=None):
        """The message ``name`` (a MAVLink message type name) for the row at ``t_s``, or None
        for one this vehicle does not have (MISSION_CURRENT without a mission). Rows may be
        arrays or lists (a list is faster when several messages are built from one row)."""
        return self._build[name](t_s, row, prev)

    # helpers
    def _time_usec(self, t_s):
        return self.epoch_us + int(round(t_s * 1e6))

    @staticmethod
    def _boot_ms(t_s):
        return int(round(t_s * 1e3)) & 0xFFFFFFFF

    def _lat_lon_e7(self, row):
        x, y = row[_X], row[_Y]
        if (x, y) == self._ll_key:
            return self._ll
        if not (math.isfinite(x) and math.isfinite(y)):
            return 0, 0
        lat, lon = geodetic_from_local(x, y, self.station.latitude_deg, self.station.longitude_deg)
        self._ll_key, self._ll = (x, y), (_e7(lat), _e7(lon))
        return self._ll

    # messages
    def _heartbeat(self, t_s, row, prev):
        return heartbeat(flight_mode(row), system_status(row, self.battery))

    def _sys_status(self, t_s, row, prev):
        b = self.battery
        health = SENSORS & ~mavlink.MAV_SYS_STATUS_SENSOR_BATTERY if row[_SOC] < b.min_soc else SENSORS
        # the pack's terminal voltage [mV] and current [cA]; "not sent" (UINT16_MAX, -1) without
        # cells, and the voltage of a pack above 65.534 V too (BATTERY_STATUS carries it)
        cells = b.cells_series > 0
        volt_mv = _int(1e3 * row[_VOLT], 0, UINT16_MAX, UINT16_MAX) if cells else UINT16_MAX
        return mavlink.MAVLink_sys_status_message(
            SENSORS,
            SENSORS,
            health,
            0,
            volt_mv,
            centiamps(row[_AMP]) if cells else -1,
            _int(100 * row[_SOC], 0, 100, -1),
            0,
            0,
            0,
            0,
            0,
            0,
        )

    def _system_time(self, t_s, row, prev):
        return mavlink.MAVLink_system_time_message(self._time_usec(t_s), self._boot_ms(t_s))

    def _gps_raw_int(self, t_s, row, prev):
        lat, lon = self._lat_lon_e7(row)
        vn, ve = row[_VN], row[_VE]
        # the simulated truth: a 3D fix of unknown accuracy and satellite count
        return mavlink.MAVLink_gps_raw_int_message(
            self._time_usec(t_s),
            mavlink.GPS_FIX_TYPE_3D_FIX,
            lat,
            lon,
            _int(row[_Z] * 1e3, -(2**31), 2**31 - 1, 0),
            UINT16_MAX,
            UINT16_MAX,
            _int(100 * math.hypot(vn, ve), 0, UINT16_MAX - 1, UINT16_MAX),
            _cdeg(math.atan2(ve, vn)),
            255,
        )

    def _attitude(self, t_s, row, prev):
        roll, pitch, heading = row[_ROLL], row[_PITCH], row[_HDG]
        rates = (0.0, 0.0, 0.0)
        if prev is not None:
            dt_s = (row[_T_H] - prev[_T_H]) * 3600.0
            if dt_s > 0:
                rates = (
                    (roll - prev[_ROLL]) / dt_s,
                    (pitch - prev[_PITCH]) / dt_s,
                    wrap_pi(heading - prev[_HDG]) / dt_s,
                )
        return mavlink.MAVLink_attitude_message(self._boot_ms(t_s), roll, pitch, wrap_pi(heading), *rates)

    def _global_position_int(self, t_s, row, prev):
        lat, lon = self._lat_lon_e7(row)
        alt_mm = _int(row[_Z] * 1e3, -(2**31), 2**31 - 1, 0)
        cms = lambda v: _int(100 * v, -INT16_MAX, INT16_MAX, 0)  # noqa: E731
        # home is at sea level: relative altitude = altitude above mean sea level
        return mavlink.MAVLink_global_position_int_message(
            self._boot_ms(t_s), lat, lon, alt_mm, alt_mm, cms(row[_VN]), cms(row[_VE]), cms(-row[_VZ]), _cdeg(row[_HDG])
        )

    def _vfr_hud(self, t_s, row, prev):
        # airspeed: equivalent airspeed (~ calibrated at HAPS Mach numbers), what MAVLink asks for
        return mavlink.MAVLink_vfr_hud_message(
            row[_EAS],
            math.hypot(row[_VN], row[_VE]),
            _int(_deg360(row[_HDG]), 0, 360, 0) % 360,
            _int(100 * row[_THROTTLE], 0, 100, 0),
            row[_Z],
            row[_VZ],
        )

    def _battery_status(self, t_s, row, prev):
        b = self.battery
        cells = b.cells_series > 0
        energy_wh, volt_v, current_a = row[_ENERGY], row[_VOLT], row[_AMP]
        # the power drawn from the cells [W]: OCV I = (V + I R) I for a pack, the bus's net draw
        # through the converter for a store without cells; seconds until empty at that power
        # (0 = no estimate: charging, balanced, or already empty)
        if cells:
            drawn_w = (volt_v + current_a * b.resistance_ohm) * current_a
        else:
            drawn_w = (row[_OUT] - row[_SOLAR]) / b.discharge_efficiency
        remaining_s = _int(energy_wh * 3600.0 / drawn_w, 1, INT32_MAX, 0) if drawn_w > 0 and energy_wh > 0 else 0
        # the energy the cells have lost since the start (negative when the sun put more in) [hJ],
        # 1 Wh = 36 hJ; the charge that flowed out of them [mAh]: both net of charging
        consumed_hj = _measured((b.initial_soc * b.capacity_wh - energy_wh) * 36.0, -INT32_MAX, INT32_MAX, -1)
        consumed_mah = _measured(1e3 * self.consumed_ah, -INT32_MAX, INT32_MAX, -1) if cells else -1
        voltages, voltages_ext = cell_voltages_mv(b.cells_series, volt_v)
        return mavlink.MAVLink_battery_status_message(
            0,
            mavlink.MAV_BATTERY_FUNCTION_ALL,
            self.battery_type,
            INT16_MAX,  # no thermal model: unknown
            voltages,
            centiamps(current_a) if cells else -1,
            consumed_mah,
            consumed_hj,
            _int(100 * row[_SOC], 0, 100, -1),
            remaining_s,
            charge_state(row, b),
            voltages_ext,
            mavlink.MAV_BATTERY_MODE_UNKNOWN,
            0,
        )

    def _home_position(self, t_s, row, prev):
        return home_position(self.station, self._time_usec(t_s))

    def _extended_sys_state(self, t_s, row, prev):
        return mavlink.MAVLink_extended_sys_state_message(
            mavlink.MAV_VTOL_STATE_UNDEFINED, mavlink.MAV_LANDED_STATE_IN_AIR
        )

    def _wind_cov(self, t_s, row, prev):
        # the wind the model blows (toward north/east); no variability or accuracy estimate
        return mavlink.MAVLink_wind_cov_message(
            self._time_usec(t_s), row[_WN], row[_WE], 0.0, math.nan, math.nan, row[_Z], 0.0, 0.0
        )

    def _mission_current(self, t_s, row, prev):
        m = self.mission
        if m is None or not m.items:
            return None
        return mission_current(m.current_seq(t_s), len(m.items), m.mission_id, m.fence_id)  # no rally points: 0

    def _high_latency2(self, t_s, row, prev):
        lat, lon = self._lat_lon_e7(row)
        tas, eas = row[_TAS], row[_EAS]
        ratio = eas / tas if tas > 0 else 1.0
        half_deg = lambda rad: _int(_deg360(rad) / 2.0, 0, 180, 0) % 180  # noqa: E731  [deg/2], 0..179
        x5 = lambda mps: _int(5.0 * mps, 0, 255, 0)  # noqa: E731  [(m/s) * 5]
        wn, we = row[_WN], row[_WE]
        temp_k = temperature_pressure_scalar(row[_Z])[0] if math.isfinite(row[_Z]) else math.nan
        mode = flight_mode(row)
        failures = mavlink.HL_FAILURE_FLAG_BATTERY if row[_SOC] < self.battery.min_soc else 0
        int8 = lambda v: (v + 128) % 256 - 128  # noqa: E731  custom fields are int8: wrap
        return mavlink.MAVLink_high_latency2_message(
            self._boot_ms(t_s),
            VEHICLE_TYPE,
            AUTOPILOT,
            mode,
            lat,
            lon,
            _int(row[_Z], -INT16_MAX, INT16_MAX, 0),
            _int(self.station.target_altitude_m, -INT16_MAX, INT16_MAX, 0),
            half_deg(row[_HDG]),
            half_deg(row[_HDG_CMD]),
            _int(row[_DIST] / 10.0, 0, UINT16_MAX, UINT16_MAX),
            _int(100 * row[_THROTTLE], 0, 100, 0),
            x5(eas),
            x5(row[_AS_CMD] * ratio),
            x5(math.hypot(row[_VN], row[_VE])),
            x5(math.hypot(wn, we)),
            half_deg(math.atan2(-we, -wn)),
            0,
            0,
            _int(temp_k - 273.15, -128, 127, 0),
            _int(10 * row[_VZ], -128, 127, 0),
            _int(100 * row[_SOC], 0, 100, -1),
            self.mission.current_seq(t_s) if self.mission is not None else 0,
            failures,
            _int(100 * row[_ALPHA], 0, 100, 0),
            _int(100 * row[_BETA], 0, 100, 0),
            int8(_int(row[_SEG], 0, 2**16, 0)),
        )

"""Scenarios: every parameter of a planning problem, read from a TOML file with units.

A physical quantity is written with its unit, ``mass = { value = 75.0, unit = "kg" }``;
a compatible unit is converted (``unit = "kWh"`` for an energy, ``"deg"`` for an angle,
``"%"`` for a fraction). Pure numbers (aspect ratio, CD0, cost weights, counts), switches
and names are written plainly. Unknown sections or keys, a physical quantity without a
unit and a unit of the wrong kind are errors. ``base = "seed"`` starts from a shipped
scenario and overrides what the file gives.
"""

import math
import os
import sys
import tomllib
from dataclasses import dataclass, replace
from functools import cached_property
from importlib import resources
from typing import NamedTuple

from .. import winds
from ..errors import InputError
from ..physics.aerodynamics import (
    AETHER_HAPS_CL0,
    AETHER_HAPS_LIFT_SLOPE_PER_RAD,
    NO_POLAR,
    NO_PROPELLER,
    Airframe,
    stall_speed_mps,
)
from ..physics.atmosphere import G0_MPS2, RHO0_KGPM3, pressure_pa
from ..physics.battery import OCV_CURVES, Battery, pack
from ..physics.solar import GEOMETRIC, HALF_SINE, Sun, geometric_sun, half_sine_sun, solar_clock_from_utc
from ..physics.thermal import CAPACITY_SLOPE_C14_PER_K, KELVIN, RANGES, pack_thermal
from ..planning.guidance import GuidanceParams
from ..planning.schedule import MAX_HORIZON_H, planned_scenario
from .files import parse_error, read_input, shown

# unit -> (dimension, factor to the SI/base unit of that dimension)
UNITS = {
    "kg": ("mass", 1.0), "g": ("mass", 1e-3),
    "m": ("length", 1.0), "km": ("length", 1e3), "ft": ("length", 0.3048),
    "m2": ("area", 1.0),
    "m/s": ("speed", 1.0), "km/h": ("speed", 1 / 3.6), "kn": ("speed", 1852 / 3600),
    "W": ("power", 1.0), "kW": ("power", 1e3),
    "Wh": ("energy", 1.0), "kWh": ("energy", 1e3), "J": ("energy", 1 / 3600), "MJ": ("energy", 1e6 / 3600),
    "W/m2": ("irradiance", 1.0),
    "Wh/kg": ("specific_energy", 1.0), "J/kg": ("specific_energy", 1 / 3600),
    "s": ("time", 1.0), "min": ("time", 60.0), "h": ("time", 3600.0),
    "rad": ("angle", 1.0), "deg": ("angle", math.pi / 180),
    "1": ("fraction", 1.0), "%": ("fraction", 0.01),
    "1/s": ("shear", 1.0), "m/s/km": ("shear", 1e-3),
    "rad/m": ("gain", 1.0), "deg/m": ("gain", math.pi / 180),
    "Hz": ("frequency", 1.0),
    "Ah": ("charge", 1.0), "mAh": ("charge", 1e-3),
    "ohm": ("resistance", 1.0), "mohm": ("resistance", 1e-3),
    "1/rad": ("lift_slope", 1.0), "1/deg": ("lift_slope", 180 / math.pi),
    "K": ("temperature", 1.0), "W/K": ("conductance", 1.0), "J/kg/K": ("specific_heat", 1.0),
    "1/K": ("per_kelvin", 1.0), "%/K": ("per_kelvin", 0.01),
}  # fmt: skip

# The orbit of the operator's rule when a scenario names none: a 3 km circle (BYU's +-3 km box,
# FBHALETO's baseline circle)
DEFAULT_ORBIT_RADIUS_M = 3000.0
PLANS = ("document", "energy")  # optimizer.plan

# Kinds of entry that are not physical quantities.
NUMBER, INTEGER, BOOL, TEXT = "number", "integer", "bool", "text"

# Entries a file may leave out: either/or alternatives and the optional mass budget; the
# rules that tie them together are in ``load_scenario``.
OPTIONAL = {
    "description",
    "base",
    "battery.capacity",
    "battery.chemistry",
    "battery.cells_series",
    "battery.cell_capacity",
    "battery.cell_resistance",
    "battery.usable_fraction",
    *(f"battery.{k}" for k in ("insulation", "cell_specific_heat", "heater_setpoint", "heater_power",
                               "initial_temperature", "capacity_temperature_slope", "fade_cycles",
                               "initial_cycles")),
    "battery.cell_mass",
    "battery.specific_energy",
    "solar.sunrise",
    "solar.sunset",
    "solar.day_of_year",
    "mass.structure",
    "mass.solar_panels",
    "mass.battery",
    "mass.propulsion",
    "mass.avionics_payload",
    "mass.other",
    "mission.start_utc",
    "guidance.turn_hysteresis",
    "aircraft.cl0",
    "aircraft.lift_slope",
    "aircraft.aspect_ratio",
    "aircraft.oswald_efficiency",
    "aircraft.cd0",
    "aircraft.cl_max",
    "aircraft.drag_scale",
    "aircraft.prop_efficiency",
    "aircraft.propeller_radius",
    "station.orbit_radius",
    "optimizer.plan",
    "solar.tilting",
    "solar.panel_model",
    "solar.panel_efficiency",
    "optimizer.replan_particles",
    "optimizer.replan_iterations",
    "optimizer.replan_refine_rounds",
    "optimizer.dawn_dusk_minutes",
    "optimizer.dawn_dusk_window",
    *(f"wind.{k}" for k in ("kind", "model", "path", "wind_seed", "base", "amplitude", "phase", "period", "shear",
                            "reference_altitude", "direction", "vertical")),
    *(f"forecast.{k}" for k in ("error_model", "sigma_issue", "sigma_reference", "reference_lead",
                                "sigma_saturation", "correlation_time", "correlation_height", "correlation_length",
                                "vertical_rms")),
}  # fmt: skip

# section -> key -> (kind, unit the model uses, lowest, highest): kind is a dimension from
# UNITS or one of the above; a number must lie in [lowest, highest] in that unit (the one place
# every scenario number's physical range is checked; rules that tie keys together are in
# Scenario.validate and load_scenario). A range says what can be physical, not what is typical.
DEG = math.pi / 180
SCHEMA = {
    "": {"name": (TEXT, None), "description": (TEXT, None), "base": (TEXT, None)},
    "aircraft": {
        "mass": ("mass", "kg", 0.1, 10_000), "wing_area": ("area", "m2", 0.05, 2_000),
        "aspect_ratio": (NUMBER, None, 1, 100), "oswald_efficiency": (NUMBER, None, 0.1, 1),
        "cd0": (NUMBER, None, 1e-4, 0.5), "cl_max": (NUMBER, None, 0.1, 5),
        "prop_efficiency": ("fraction", "1", 0.05, 1), "avionics_power": ("power", "W", 0, 100_000),
        "cl0": (NUMBER, None, -1, 3), "lift_slope": ("lift_slope", "1/rad", 0.5, 10),
        "propeller_radius": ("length", "m", 0, 20), "drag_scale": (NUMBER, None, 0.5, 3),
    },
    "battery": {
        "capacity": ("energy", "Wh", 1, 1e7), "cell_mass": ("mass", "kg", 0.001, 10_000),
        "specific_energy": ("specific_energy", "Wh/kg", 1, 2_000),
        "initial_soc": ("fraction", "1", 0, 1), "min_soc": ("fraction", "1", 0, 0.99),
        "charge_efficiency": ("fraction", "1", 0.05, 1), "discharge_efficiency": ("fraction", "1", 0.05, 1),
        "chemistry": (TEXT, None), "cells_series": (INTEGER, None, 1, 1000),
        "cell_capacity": ("charge", "Ah", 0.01, 1000), "cell_resistance": ("resistance", "ohm", 0, 1),
        "usable_fraction": ("fraction", "1", 0.3, 1),
        # the pack's thermal model (physics/thermal.py), its ranges pack_thermal's
        "insulation": ("conductance", "W/K", *RANGES["conductance_wpk"][:2]),
        "cell_specific_heat": ("specific_heat", "J/kg/K", *RANGES["specific_heat_jpkgk"][:2]),
        "heater_setpoint": ("temperature", "K", *RANGES["heater_setpoint_k"][:2]),
        "heater_power": ("power", "W", *RANGES["heater_max_w"][:2]),
        "initial_temperature": ("temperature", "K", KELVIN - 70.0, KELVIN + 60.0),
        "capacity_temperature_slope": ("per_kelvin", "1/K", *RANGES["capacity_slope_per_k"][:2]),
        "fade_cycles": (NUMBER, None, *RANGES["fade_cycles_80"][:2]),
        "initial_cycles": (NUMBER, None, 0, 100_000),  # the pack's age at launch, equivalent full cycles
    },
    "solar": {
        "model": (TEXT, None), "panel_area": ("area", "m2", 0, 2_000), "panel_efficiency": ("fraction", "1", 0, 1),
        "irradiance": ("irradiance", "W/m2", 0, 2_000), "sunrise": ("time", "h", 0, 24), "sunset": ("time", "h", 0, 24),
        "day_of_year": (NUMBER, None, 1, 366.999), "tilting": (BOOL, None), "panel_model": (TEXT, None),
    },
    "wind": {
        "kind": (TEXT, None), "model": (TEXT, None), "path": (TEXT, None),
        "wind_seed": (INTEGER, None, 0, 2**32 - 1),
        "base": ("speed", "m/s", -200, 200), "amplitude": ("speed", "m/s", 0, 200),
        "phase": ("time", "h", -1e4, 1e4), "period": ("time", "h", 0.01, 1e4), "shear": ("shear", "1/s", -0.1, 0.1),
        "reference_altitude": ("length", "m", -1_000, 86_000), "direction": ("angle", "rad", -2 * math.pi, 4 * math.pi),
        "vertical": ("speed", "m/s", -winds.VERTICAL_MAX_MPS, winds.VERTICAL_MAX_MPS),  # steady, upward > 0
    },
    "mass": {
        "structure": ("mass", "kg", 0, 10_000), "solar_panels": ("mass", "kg", 0, 10_000),
        "battery": ("mass", "kg", 0, 10_000), "propulsion": ("mass", "kg", 0, 10_000),
        "avionics_payload": ("mass", "kg", 0, 10_000), "other": ("mass", "kg", 0, 10_000),
    },
    "station": {
        "radius": ("length", "m", 10, 1e7), "altitude_min": ("length", "m", 0, 86_000),
        "altitude_max": ("length", "m", 0, 86_000), "initial_altitude": ("length", "m", 0, 86_000),
        "target_altitude": ("length", "m", 0, 86_000), "latitude": ("angle", "deg", -89.999, 89.999),
        "longitude": ("angle", "deg", -180, 360), "orbit_radius": ("length", "m", 1, 1e7),
    },
    "bounds": {
        "airspeed_min": ("speed", "m/s", 0.1, 300), "airspeed_max": ("speed", "m/s", 0.1, 300),
        "pitch_min": ("angle", "rad", -89 * DEG, 89 * DEG), "pitch_max": ("angle", "rad", -89 * DEG, 89 * DEG),
        "stall_aware": (BOOL, None),
    },
    "guidance": {
        "enabled": (BOOL, None), "alpha_start": ("length", "m", 0, 1e7), "alpha_full": ("length", "m", 0, 1e7),
        "kp": ("gain", "rad/m", 0, 1), "beta_start": ("length", "m", 0, 1e5), "beta_full": ("length", "m", 0, 1e5),
        "turn_hysteresis": ("angle", "rad", 0, 90 * DEG),
    },
    "mission": {
        "start_utc": (TEXT, None), "start_time": ("time", "h", -1e4, 1e4), "duration": ("time", "h", 1 / 60, 2160),
        "segments": (INTEGER, None, 1, 10_000), "time_step": ("time", "s", 1, 3600),
    },
    "forecast": {
        "error_model": (TEXT, None), "sigma_issue": ("speed", "m/s", 0, 100),
        "sigma_reference": ("speed", "m/s", 0, 100), "reference_lead": ("time", "s", 1, 1e7),
        "sigma_saturation": ("speed", "m/s", 0, 100), "correlation_time": ("time", "s", 1, 1e8),
        "correlation_height": ("length", "m", 1, 1e6), "correlation_length": ("length", "m", 1, 1e8),
        "vertical_rms": ("speed", "m/s", 0, 1),  # the truths' gravity waves (winds.gravity_waves)
    },
    "cost": {
        "lambda_soc": (NUMBER, None, 0, 1e15), "lambda_dist": (NUMBER, None, 0, 1e15),
        "lambda_avg": (NUMBER, None, 0, 1e15), "avg_limit": ("length", "m", 0, 1e7),
        "lambda_alt": (NUMBER, None, 0, 1e15), "lambda_count": (NUMBER, None, 0, 1e15),
        "stall_penalty": (BOOL, None), "lambda_stall": (NUMBER, None, 0, 1e15),
        "periodic": (BOOL, None), "lambda_periodic": (NUMBER, None, 0, 1e15),
    },
    "fdm": {
        "aircraft": (TEXT, None), "rate": ("frequency", "Hz", 10, 1000),
        "guidance_rate": ("frequency", "Hz", 0.01, 1000),
        "stall_margin": (NUMBER, None, 1, 2), "bank_limit": ("angle", "rad", 1 * DEG, 60 * DEG),
        "wind_ramp": ("time", "s", 1, 3600), "motor_efficiency": ("fraction", "1", 0.05, 1),
        "lost_altitude": ("length", "m", 0, 86_000),
    },
    "optimizer": {
        "particles": (INTEGER, None, 2, 100_000), "iterations": (INTEGER, None, 0, 1_000_000),
        "inertia": (NUMBER, None, 0, 2), "cognitive": (NUMBER, None, 0, 10), "social": (NUMBER, None, 0, 10),
        "velocity_clamp": ("fraction", "1", 0.001, 1), "guided_fraction": ("fraction", "1", 0, 1),
        "guided_spread": ("fraction", "1", 0, 1), "refine_rounds": (INTEGER, None, 0, 100_000),
        "replan_particles": (INTEGER, None, 2, 100_000), "replan_iterations": (INTEGER, None, 0, 100_000),
        "replan_refine_rounds": (INTEGER, None, 0, 100_000),
        "plan": (TEXT, None),
        "dawn_dusk_minutes": (INTEGER, None, 0, 1440), "dawn_dusk_window": ("time", "h", 1 / 60, 12),
    },
}  # fmt: skip


class CostWeights(NamedTuple):
    lambda_soc: float  # per (percentage point)^2 below the SoC floor
    lambda_dist: float  # per km^2 of maximum distance beyond the station radius
    lambda_avg: float  # per km^2 of average distance beyond avg_limit_m
    avg_limit_m: float  # average distance above which lambda_avg applies [m]
    lambda_alt: float  # per (km h)^2 of integrated altitude-band violation
    lambda_count: float  # per minute spent outside the altitude band
    stall_penalty: bool  # add J_stall
    lambda_stall: float  # per h^2 of integrated relative CL excess
    periodic: bool = False  # add J_periodic
    lambda_periodic: float = 0.0  # per (percentage point)^2 of SoC lost and per km^2 of final distance


class OptimizerSettings(NamedTuple):
    n_particles: int
    n_iterations: int
    inertia: float
    cognitive: float
    social: float
    velocity_clamp: float  # fraction of each variable's range
    guided_fraction: float  # fraction of particles started near the upwind schedule
    guided_spread: float  # their standard deviation, fraction of each range
    refine_rounds: int
    replan_iterations: int = 10  # PSO iterations of a replanning step (warm started)
    replan_refine_rounds: int = 0  # its compass-search rounds
    plan: str = "document"  # "document": the document's heading schedule; "energy": patterns, height, energy
    replan_particles: int = 16  # the swarm of a replanning step
    dawn_dusk_minutes: int = 0  # energy plans: segments this long [min] near sunrise and sunset (0: off)
    dawn_dusk_window_h: float = 2.0  # ... within this many hours either side of them [h]


class Station(NamedTuple):
    radius_m: float  # station-keeping radius (horizontal) [m]
    altitude_min_m: float  # altitude band [m]
    altitude_max_m: float
    initial_altitude_m: float  # z at t = 0; the aircraft starts over the station [m]
    target_altitude_m: float  # altitude the guidance layer holds [m]
    latitude_deg: float  # geodetic latitude of the station (x = y = 0) [deg]
    longitude_deg: float  # longitude of the station [deg]
    orbit_radius_m: float = DEFAULT_ORBIT_RADIUS_M  # the operator's orbit about the station [m]


class FdmSettings(NamedTuple):
    """How the 6-DoF validation flies (``python -m aether_fdm.fly``)."""

    aircraft: str  # JSBSim model under aircraft/
    rate_hz: float  # JSBSim physics rate [Hz]
    guidance_rate_hz: float  # rate of the Python guidance, wind and battery updates [Hz]
    stall_margin: float  # autopilot airspeed floor = margin x V_stall(rho, bank) [-]
    bank_limit_rad: float  # autopilot bank limit [rad]
    wind_ramp_s: float  # the wind is ramped in over this time after the still-air trim [s]
    motor_efficiency: float  # motor + controller, electrical -> shaft [-]
    lost_altitude_m: float  # below this altitude the aircraft counts as lost and the flight ends [m]


class Bounds(NamedTuple):
    airspeed_min_mps: float
    airspeed_max_mps: float
    pitch_min_rad: float
    pitch_max_rad: float
    stall_aware: bool  # plan no airspeed below fdm.stall_margin x V_stall at the planned altitude


class Mission(NamedTuple):
    start_time_h: float  # time of day at t = 0 [h after local midnight]
    duration_h: float  # planning horizon [h]
    n_segments: int  # schedule segments over the horizon
    time_step_s: float  # simulation step [s]
    closed_loop: bool  # guidance layer on
    start_utc: str = ""  # the mission start in UTC (ISO 8601) when the scenario gives it or an ERA5 file implies it


# with_options' overrides: the scenario keys each sets, and the command-line option that gives it
# (segments before hours: with both given, a bad segment count is --segments')
OVERRIDES = {
    "particles": (("optimizer.particles",), "--particles"),
    "iterations": (("optimizer.iterations",), "--iterations"),
    "segments": (("mission.segments",), "--segments"),
    "hours": (("mission.duration", "mission.segments"), "--hours"),
    "day_of_year": (("solar.day_of_year",), "--day-of-year"),
    "latitude_deg": (("station.latitude",), "--latitude"),
}


@dataclass(frozen=True)
class Scenario:
    """A complete planning problem. Construct it with ``load_scenario``; ``replace`` to vary it."""

    name: str
    description: str
    airframe: Airframe
    battery: Battery
    sun: Sun
    wind: winds.WindSpec  # the [wind] section: the central forecast's kind and source
    station: Station
    bounds: Bounds
    guidance: GuidanceParams
    mission: Mission
    cost: CostWeights
    optimizer: OptimizerSettings
    fdm: FdmSettings
    mass_budget: tuple = ()  # ((item, kg), ...) when the file gives a [mass] budget
    geometry: object = None  # the [airframe] (aether_fdm.airframe.geometry.Geometry) the aircraft is built from
    source: str = ""
    forecast_error_model: str = winds.NONE  # [forecast] error_model: "none" or "lead-time"
    forecast_error: winds.LeadTimeError = winds.DEFAULT_LEAD_TIME  # its parameters

    @property
    def segment_h(self):
        return self.mission.duration_h / self.mission.n_segments

    @cached_property
    def weather(self):
        """The forecast and the truths (``winds.Weather``): built on first use, from the
        [wind] and [forecast] sections; reading a wind file happens here."""
        error = self.forecast_error if self.forecast_error_model == winds.LEAD_TIME else None
        return winds.build_weather(self.wind, self.wind_request(), error)

    def wind_request(self):
        """What this scenario's winds are built for (``winds.WindRequest``): its station, band
        and mission span."""
        st, mis = self.station, self.mission
        utc = _parse_utc(self.source or self.name, "mission.start_utc", mis.start_utc) if mis.start_utc else None
        return winds.WindRequest(st.latitude_deg, st.longitude_deg, st.altitude_min_m, st.altitude_max_m,
                                 mis.start_time_h, mis.duration_h, utc, self.source or self.name)  # fmt: skip

    def with_wind(self, source=None, wind_seed=None, error_model=None):
        """A copy with another wind: ``source`` a kind name (``"generative"``), a wind file
        (.csv/.toml profile, .nc ERA5) or a wind-field object, ``wind_seed`` the weather situation, ``error_model``
        "none" or "lead-time" (None keeps each; a new kind without an explicit error model
        takes that kind's default: on except for linear-shear). An ERA5 file without a
        ``mission.start_utc`` starts the mission at its first hour."""
        label = "--wind" if source is not None else "--wind-seed"
        spec = winds.wind_spec(source, wind_seed, self.wind, label)
        if error_model is None:
            error_model = self.forecast_error_model if spec.kind == self.wind.kind else _default_error_model(spec.kind)
        if error_model not in winds.ERROR_MODELS:
            raise InputError(
                f'forecast.error_model: unknown model "{error_model}" (known: {", ".join(winds.ERROR_MODELS)})'
            )
        out = replace(self, wind=spec, forecast_error_model=error_model)
        if spec.kind == winds.ERA5 and not out.mission.start_utc:
            out = _era5_start(out, spec.path)
        return out

    def with_options(
        self,
        particles=None,
        iterations=None,
        segments=None,
        closed_loop=None,
        hours=None,
        stall_aware=None,
        periodic=None,
        day_of_year=None,
        latitude_deg=None,
    ):
        """A copy with the optimiser/mission overrides that the CLIs offer (None keeps); an
        override out of range is an InputError naming its option (OVERRIDES).

        ``hours`` changes the horizon and, unless ``segments`` is given too, keeps the
        segment length (24 h in 12 segments -> 72 h in 36)."""
        opt, mis, bounds, cost, guide = self.optimizer, self.mission, self.bounds, self.cost, self.guidance
        if hours is not None:
            n = segments if segments is not None else max(1, int(round(hours / self.segment_h)))
            mis = mis._replace(duration_h=float(hours), n_segments=int(n))
        if stall_aware is not None:
            bounds = bounds._replace(stall_aware=bool(stall_aware))
            guide = guide._replace(stall_margin=self.fdm.stall_margin if stall_aware else 0.0)
        if periodic is not None:
            cost = cost._replace(periodic=bool(periodic))
        sun, station = self.sun, self.station
        if (day_of_year is not None or latitude_deg is not None) and sun.model != GEOMETRIC:
            raise InputError(
                f"{self.source or self.name}: solar.model: --day-of-year and --latitude need the "
                f"geometric sun (this scenario has the half-sine day)"
            )
        if day_of_year is not None:
            sun = sun._replace(day_of_year=float(day_of_year))
        if latitude_deg is not None:
            station = station._replace(latitude_deg=float(latitude_deg))
            sun = sun._replace(latitude_rad=math.radians(latitude_deg))
        if particles is not None:
            opt = opt._replace(n_particles=int(particles))
        if iterations is not None:
            opt = opt._replace(n_iterations=int(iterations))
        if segments is not None:
            mis = mis._replace(n_segments=int(segments))
        if closed_loop is not None:
            mis = mis._replace(closed_loop=bool(closed_loop))
        try:
            return replace(  # __post_init__ validates
                self, optimizer=opt, mission=mis, bounds=bounds, cost=cost, guidance=guide, sun=sun, station=station
            )
        except InputError as exc:
            given = {"particles": particles, "iterations": iterations, "segments": segments, "hours": hours}
            given.update(day_of_year=day_of_year, latitude_deg=latitude_deg)
            raise self._override_error(exc, given) from None

    def _override_error(self, exc, given):
        """``exc`` from validating overridden values, naming the option that set the key at
        fault (``--particles 1: optimizer.particles must be in [2, 100000]``), not the file."""
        prefix = f"{self.source or self.name}: "
        for name, (keys, flag) in OVERRIDES.items():
            for key in keys:
                if given[name] is not None and str(exc).startswith(f"{prefix}{key}: "):
                    why = str(exc)[len(f"{prefix}{key}: ") :]
                    value = given[name] if isinstance(given[name], int) else f"{given[name]:g}"
                    return InputError(f"{flag} {value}: {key} {why}")
        return exc

    def __post_init__(self):
        self.validate()

    def validate(self):
        """Raise InputError naming the first parameter that is out of its physical range."""
        a, b, s, st, bd, g, m, o = (
            self.airframe,
            self.battery,
            self.sun,
            self.station,
            self.bounds,
            self.guidance,
            self.mission,
            self.optimizer,
        )
        checks = [
            ("aircraft.mass", a.mass_kg > 0, "must be > 0"),
            ("aircraft.wing_area", a.wing_area_m2 > 0, "must be > 0"),
            ("aircraft.aspect_ratio", a.aspect_ratio > 0, "must be > 0"),
            ("aircraft.oswald_efficiency", 0 < a.oswald_efficiency <= 1, "must be in (0, 1]"),
            ("aircraft.cd0", a.cd0 > 0, "must be > 0"),
            ("aircraft.cl_max", a.cl_max > 0, "must be > 0"),
            ("aircraft.prop_efficiency", 0 < a.prop_efficiency <= 1, "must be in (0, 1]"),
            ("aircraft.avionics_power", a.avionics_power_w >= 0, "must be >= 0"),
            ("aircraft.cl0", -1 <= a.cl0 < a.cl_max, "must be in [-1, cl_max)"),
            ("aircraft.lift_slope", 0.5 <= a.lift_slope_per_rad <= 10, "must be in [0.5, 10] per rad"),
            ("aircraft.propeller_radius", 0 <= a.prop_disk_area_m2 <= math.pi * 20**2, "must be in [0, 20] m"),
            ("station.orbit_radius", 0 < st.orbit_radius_m <= st.radius_m, "must be in (0, station.radius]"),
            ("optimizer.plan", o.plan in PLANS, f"must be one of {', '.join(PLANS)}"),
            ("battery.capacity", b.capacity_wh > 0, "must be > 0"),
            ("battery.initial_soc", 0 <= b.initial_soc <= 1, "must be in [0, 100] %"),
            ("battery.min_soc", 0 <= b.min_soc < 1, "must be in [0, 100) %"),
            ("battery.charge_efficiency", 0 < b.charge_efficiency <= 1, "must be in (0, 100] %"),
            ("battery.discharge_efficiency", 0 < b.discharge_efficiency <= 1, "must be in (0, 100] %"),
            ("solar.panel_area", s.panel_area_m2 >= 0, "must be >= 0"),
            ("solar.panel_efficiency", 0 <= s.panel_efficiency <= 1, "must be in [0, 100] %"),
            ("solar.irradiance", s.irradiance_wpm2 >= 0, "must be >= 0"),
            (
                "solar.sunset",
                s.model != HALF_SINE or 0 <= s.sunrise_h < s.sunset_h <= 24,
                "needs 0 <= sunrise < sunset <= 24 h",
            ),
            ("solar.day_of_year", s.model != GEOMETRIC or 1 <= s.day_of_year < 367, "must be in [1, 366]"),
            ("station.radius", st.radius_m > 0, "must be > 0"),
            ("station.altitude_max", st.altitude_min_m < st.altitude_max_m, "must exceed altitude_min"),
            (
                "station.initial_altitude",
                st.altitude_min_m <= st.initial_altitude_m <= st.altitude_max_m,
                "must lie in the altitude band",
            ),
            (
                "station.target_altitude",
                st.altitude_min_m <= st.target_altitude_m <= st.altitude_max_m,
                "must lie in the altitude band",
            ),
            (
                "bounds.airspeed_min",
                0 < bd.airspeed_min_mps < bd.airspeed_max_mps,
                "needs 0 < airspeed_min < airspeed_max",
            ),
            (
                "bounds.pitch_min",
                -math.pi / 2 < bd.pitch_min_rad <= bd.pitch_max_rad < math.pi / 2,
                "needs -90 deg < pitch_min <= pitch_max < 90 deg",
            ),
            ("guidance.alpha_full", 0 <= g.alpha_start_m < g.alpha_full_m, "needs 0 <= alpha_start < alpha_full"),
            ("guidance.beta_full", 0 <= g.beta_start_m < g.beta_full_m, "needs 0 <= beta_start < beta_full"),
            ("guidance.kp", g.kp_rad_per_m >= 0, "must be >= 0"),
            ("guidance.turn_hysteresis", 0 <= g.turn_hysteresis_rad <= math.pi / 2, "must be in [0, 90] deg"),
            ("mission.duration", 0 < m.duration_h <= MAX_HORIZON_H, f"must be in (0, {MAX_HORIZON_H:g}] h"),
            ("mission.segments", 1 <= m.n_segments <= 10_000, "must be in [1, 10000]"),
            ("mission.time_step", 1 <= m.time_step_s <= 3600, "must be in [1, 3600] s"),
            ("station.latitude", -90 < st.latitude_deg < 90, "must be in (-90, 90) deg"),
            ("station.longitude", -180 <= st.longitude_deg <= 360, "must be in [-180, 360] deg"),
            ("fdm.rate", 10 <= self.fdm.rate_hz <= 1000, "must be in [10, 1000] Hz"),
            ("fdm.guidance_rate", 0 < self.fdm.guidance_rate_hz <= self.fdm.rate_hz, "must be in (0, fdm.rate] Hz"),
            ("fdm.stall_margin", 1 <= self.fdm.stall_margin <= 2, "must be in [1, 2]"),
            (
                "fdm.bank_limit",
                math.radians(1) <= self.fdm.bank_limit_rad <= math.radians(60),
                "must be in [1, 60] deg",
            ),
            ("fdm.wind_ramp", 1 <= self.fdm.wind_ramp_s <= 3600, "must be in [1, 3600] s"),
            ("fdm.motor_efficiency", 0 < self.fdm.motor_efficiency <= 1, "must be in (0, 100] %"),
            (
                "fdm.lost_altitude",
                0 <= self.fdm.lost_altitude_m < st.altitude_min_m,
                "must be >= 0 and below station.altitude_min",
            ),
            ("optimizer.particles", 2 <= o.n_particles <= 100000, "must be in [2, 100000]"),
            ("optimizer.iterations", 0 <= o.n_iterations <= 1000000, "must be in [0, 1000000]"),
            ("optimizer.velocity_clamp", 0 < o.velocity_clamp <= 1, "must be in (0, 100] %"),
            ("optimizer.guided_fraction", 0 <= o.guided_fraction <= 1, "must be in [0, 100] %"),
            ("optimizer.refine_rounds", 0 <= o.refine_rounds <= 100000, "must be in [0, 100000]"),
            ("optimizer.replan_particles", 2 <= o.replan_particles <= 100000, "must be in [2, 100000]"),
            ("optimizer.replan_iterations", 0 <= o.replan_iterations <= 100000, "must be in [0, 100000]"),
            ("optimizer.replan_refine_rounds", 0 <= o.replan_refine_rounds <= 100000, "must be in [0, 100000]"),
            ("optimizer.dawn_dusk_minutes", 0 <= o.dawn_dusk_minutes <= 1440, "must be in [0, 1440] min"),
            (
                "optimizer.dawn_dusk_minutes",
                o.dawn_dusk_minutes == 0 or o.plan == "energy",
                'needs optimizer.plan = "energy" (the document\'s plans have segments of one length)',
            ),
            ("optimizer.dawn_dusk_window", 1 / 60 <= o.dawn_dusk_window_h <= 12, "must be in [1 min, 12 h]"),
        ]
        for key, ok, why in checks:
            if not ok:
                raise InputError(f"{self.source or self.name}: {key}: {why}")
        if g.pitch_min_rad != bd.pitch_min_rad or g.pitch_max_rad != bd.pitch_max_rad:
            raise InputError(f"{self.source or self.name}: guidance pitch limits must equal bounds.pitch_min/max")


def shipped_scenarios():
    """Names of the scenarios that ship with the package."""
    return sorted(p.name[:-5] for p in resources.files("aether_fdm.scenarios").iterdir() if p.name.endswith(".toml"))


def _shipped_label(name):
    return f"{name}.toml (shipped)"


def _read_toml(name_or_path, referrer=None):
    """(label, document) of a shipped scenario by name or of a TOML file by path. ``referrer``
    is the label of the scenario whose ``base`` names this one: a relative path is then
    relative to that file's folder, and errors name that file's base key."""
    shipped = shipped_scenarios()
    if str(name_or_path) in shipped:
        res = resources.files("aether_fdm.scenarios") / f"{name_or_path}.toml"
        label, text = _shipped_label(name_or_path), res.read_text(encoding="utf-8")
    elif referrer is None:
        label = str(name_or_path)
        text = read_input(name_or_path, "scenario", hint=f" (shipped scenarios: {', '.join(shipped)})", text=True)
    else:
        where = f"{referrer}: base"
        from_shipped = referrer in {_shipped_label(n) for n in shipped}  # a shipped base is shipped too
        path = os.path.join(os.path.dirname(referrer), name_or_path)
        if from_shipped or not os.path.lexists(path):
            raise InputError(f"{where}: no such scenario {shown(name_or_path)} (shipped: {', '.join(shipped)})")
        label = path
        text = read_input(path, "scenario", label=f"{where}: {path}", text=True)
    try:
        return label, tomllib.loads(text)
    except (ValueError, RecursionError) as exc:  # tomllib.TOMLDecodeError is a ValueError
        raise parse_error(label, "TOML", exc) from None


def _convert(label, key, entry, raw):
    """The value of entry ``key`` (its SCHEMA entry: kind, unit, range) as the model uses it;
    InputError naming the file, the key, the value and the range when it lies outside it."""
    kind, unit = entry[:2]
    value = _converted(label, key, kind, unit, raw)
    if len(entry) == 4 and not entry[2] <= value <= entry[3]:
        raise InputError(f"{label}: {key}: {_in_file_unit(value, kind, unit, raw)} is outside {_range(entry, raw)}")
    return value


def _file_unit(kind, unit, raw):
    """The unit the file wrote a value in (the model's when it wrote a plain number)."""
    given = raw.get("unit") if isinstance(raw, dict) else None
    return given if given in UNITS and UNITS[given][0] == kind else unit


def _in_file_unit(value, kind, unit, raw):
    """``value`` (in the model's ``unit``) as the file wrote it: number and unit."""
    if unit is None:
        return f"{value:g}" if abs(value) <= sys.float_info.max else shown(value)  # an integer beyond the float range
    given = _file_unit(kind, unit, raw)
    return f"{value * UNITS[unit][1] / UNITS[given][1]:g} {given}"


def _range(entry, raw):
    kind, unit, lo, hi = entry
    if unit is None:
        return f"[{lo:g}, {hi:g}]"
    given = _file_unit(kind, unit, raw)
    scale = UNITS[unit][1] / UNITS[given][1]
    return f"[{lo * scale:g}, {hi * scale:g}] {given}"


def _converted(label, key, kind, unit, raw):
    where = f"{label}: {key}"
    if kind == TEXT:
        if not isinstance(raw, str):
            raise InputError(f"{where}: expected a text value")
        return raw
    if kind == BOOL:
        if not isinstance(raw, bool):
            raise InputError(f"{where}: expected true or false")
        return raw
    if kind == INTEGER:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise InputError(f"{where}: expected a whole number")
        return raw
    # here and below, not abs(x) <= max: NaN, an infinity or an integer beyond the float range (TOML's are unbounded)
    if kind == NUMBER:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not abs(raw) <= sys.float_info.max:
            raise InputError(f"{where}: expected a finite number")
        return float(raw)
    # a physical quantity: { value = ..., unit = "..." }
    accepted = ", ".join(f'"{u}"' for u, (dim, _) in UNITS.items() if dim == kind)
    if not isinstance(raw, dict):
        raise InputError(f'{where}: missing unit; write {{ value = {raw!r}, unit = "{unit}" }} (units: {accepted})')
    if set(raw) != {"value", "unit"}:
        raise InputError(f"{where}: expected exactly the fields value and unit, got {sorted(raw)}")
    value, given = raw["value"], raw["unit"]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= sys.float_info.max:
        raise InputError(f"{where}: value must be a finite number")
    if not isinstance(given, str) or given not in UNITS or UNITS[given][0] != kind:
        raise InputError(f"{where}: unit {shown(given)} is not a unit of {kind} (use one of {accepted})")
    return value * UNITS[given][1] / UNITS[unit][1]


def _raw_tables(label, doc, depth=0):
    """Flatten a TOML document (following ``base``) into {section: {key: raw}}."""
    tables = {"": {k: v for k, v in doc.items() if not isinstance(v, dict) or k not in SCHEMA and k != "airframe"}}
    airframe = doc.get("airframe")
    for section, body in doc.items():
        if section in SCHEMA and section and isinstance(body, dict):
            tables[section] = dict(body)
    for section, body in tables.items():
        for key in body:
            if key not in SCHEMA.get(section, {}):
                name = key if key.isprintable() and 0 < len(key) <= 60 else shown(key)  # one line, however named
                where = f"{section}.{name}" if section else name
                raise InputError(f"{label}: {where}: unknown {'key' if section or key in SCHEMA else 'section or key'}")
    _resolve_wind_path(label, tables)
    if airframe is not None:
        tables[AIRFRAME] = {"table": airframe, "label": label}  # read whole by aether_fdm.airframe.geometry
    base = tables[""].get("base")
    if base is None:
        return tables
    if depth > 4 or not isinstance(base, str):
        raise InputError(f"{label}: base: must name a scenario (chains of at most 5)")
    base_label, base_doc = _read_toml(base, referrer=label)
    merged = _raw_tables(base_label, base_doc, depth + 1)
    for section, body in tables.items():
        merged.setdefault(section, {}).update(body)
    merged[""].pop("base", None)
    model = tables.get("solar", {}).get("model")
    for other, keys in SOLAR_MODEL_KEYS.items():  # a new sun model drops the base's keys of the old one
        if model is not None and other != model:
            for key in keys:
                if key not in tables["solar"]:
                    merged["solar"].pop(key, None)
    _drop_rated_efficiency(merged.setdefault("solar", {}), tables.get("solar", {}))
    kind = tables.get("wind", {}).get("kind")
    if isinstance(kind, str) and kind in winds.KIND_KEYS:  # a new wind kind drops the base's keys of the old one
        for key in (
            {k for keys in winds.KIND_KEYS.values() for k in keys} - set(winds.KIND_KEYS[kind]) - set(tables["wind"])
        ):
            merged["wind"].pop(key, None)
    return merged


AIRFRAME = "airframe"  # the [airframe] table: the aircraft as built (aether_fdm.airframe.geometry)
# the keys an [airframe] derives (from the built aircraft's fit); a scenario that gives them
# anyway sets the planner's model apart from the aircraft (the parabola through cd0 and e)
DERIVED = ("aspect_ratio", "oswald_efficiency", "cd0", "cl_max", "cl0", "lift_slope")  # and prop_efficiency
SOLAR_MODEL_KEYS = {"half-sine": ("sunrise", "sunset"), "geometric": ("day_of_year",)}
PANEL_MODELS = ("constant", "byu")  # solar.panel_model: eta_s = solar.panel_efficiency, or BYU's eta(G)


def _drop_rated_efficiency(solar, given):
    """BYU's panel model has no rated efficiency: a ``panel_model = "byu"`` given without a
    ``panel_efficiency`` beside it drops the one it overrides (the base's, the file's)."""
    if given.get("panel_model") == "byu" and "panel_efficiency" not in given:
        solar.pop("panel_efficiency", None)


def _resolve_wind_path(label, tables):
    """A relative ``wind.path`` is relative to the scenario file that gives it."""
    path = tables.get("wind", {}).get("path")
    if isinstance(path, str) and path and not os.path.isabs(path):
        folder = (
            os.path.dirname(label) if not label.endswith("(shipped)") else str(resources.files("aether_fdm.scenarios"))
        )
        tables["wind"]["path"] = os.path.join(folder, path)


def _default_error_model(kind):
    """The forecast-error model a wind kind has unless the scenario says otherwise: the
    seed document's analytic wind is known exactly; every other kind is a forecast."""
    return winds.NONE if kind == winds.LINEAR_SHEAR else winds.LEAD_TIME


def _wind(label, values):
    """The [wind] section: its kind, with the keys that kind needs and no others."""
    if "wind.model" in values:
        raise InputError(f"{label}: wind.model: renamed to wind.kind (kind = {shown(values['wind.model'])})")
    kind = values.get("wind.kind")
    if kind is None:
        raise InputError(f"{label}: wind.kind: missing")
    if kind not in winds.KINDS:
        raise winds.kind_error(label, kind)
    for key in winds.KIND_KEYS[kind]:
        if f"wind.{key}" not in values and key not in winds.KIND_OPTIONAL:
            raise InputError(f"{label}: wind.{key}: missing (the {kind} wind needs it)")
    for keys in winds.KIND_KEYS.values():
        for key in keys:
            if key not in winds.KIND_KEYS[kind] and f"wind.{key}" in values:
                raise InputError(f"{label}: wind.{key}: not used by the {kind} wind")
    v = values.get
    if kind == winds.LINEAR_SHEAR:
        if not v("wind.period") > 0:
            raise InputError(f"{label}: wind.period: must be > 0")
        linear = winds.LinearShearWind(v("wind.base"), v("wind.amplitude"), v("wind.phase"), v("wind.period"),
                                       v("wind.shear"), v("wind.reference_altitude"), v("wind.direction"),
                                       v("wind.vertical", 0.0))  # fmt: skip
        return winds.WindSpec(kind, field=linear)
    if kind == winds.GENERATIVE:
        if not 0 <= v("wind.wind_seed") < 2**32:
            raise InputError(f"{label}: wind.wind_seed: must be in [0, 2^32)")
        return winds.WindSpec(kind, wind_seed=v("wind.wind_seed"))
    path = v("wind.path")
    if not os.path.exists(path):
        raise InputError(f"{label}: wind.path: no such wind file {path if path.isprintable() else shown(path)}")
    return winds.WindSpec(kind, path=path)


FORECAST_KEYS = {
    "sigma_issue": "sigma_issue_mps", "sigma_reference": "sigma_reference_mps", "reference_lead": "reference_lead_s",
    "sigma_saturation": "sigma_saturation_mps", "correlation_time": "correlation_time_s",
    "correlation_height": "correlation_height_m", "correlation_length": "correlation_length_m",
    "vertical_rms": "vertical_rms_mps",
}  # fmt: skip


def _forecast(label, values, kind):
    """The [forecast] section: the error model (default by wind kind) and its parameters
    (defaults: winds.DEFAULT_LEAD_TIME)."""
    model = values.get("forecast.error_model", _default_error_model(kind))
    if model not in winds.ERROR_MODELS:
        known = ", ".join(f'"{m}"' for m in winds.ERROR_MODELS)
        raise InputError(f"{label}: forecast.error_model: unknown model {shown(model)} (known: {known})")
    given = {field: values[f"forecast.{key}"] for key, field in FORECAST_KEYS.items() if f"forecast.{key}" in values}
    error = winds.DEFAULT_LEAD_TIME._replace(**given)
    bad = error.check()
    if bad is not None:
        raise InputError(f"{label}: forecast.{bad[0]}: {bad[1]}")
    return model, error


def _start(label, values, sun):
    """(start_utc, start_time_h, sun) of the [mission] section: ``start_utc`` (ISO 8601) sets
    the local apparent solar time of the start and, for the geometric sun, its date."""
    text = values.get("mission.start_utc")
    if text is None:
        return "", values["mission.start_time"], sun
    utc = _parse_utc(label, "mission.start_utc", text)
    day, solar_h = solar_clock_from_utc(utc, values["station.longitude"])
    if sun.model == GEOMETRIC:
        sun = sun._replace(day_of_year=day)
    return utc.strftime("%Y-%m-%dT%H:%M:%SZ"), solar_h, sun


def _parse_utc(label, key, text):
    import datetime as dt

    try:
        utc = dt.datetime.fromisoformat(str(text).replace("Z", "+00:00"))
    except ValueError:
        raise InputError(f'{label}: {key}: expected an ISO 8601 time such as "2024-06-20T07:38:00Z"') from None
    if utc.tzinfo is None:
        raise InputError(f'{label}: {key}: give the time zone (e.g. "2024-06-20T07:38:00Z" for UTC)')
    if not 2 <= utc.year <= 9998:  # a day off the ends of datetime's years 1-9999 (in UTC, on the solar clock)
        raise InputError(f"{label}: {key}: the year must be in 2-9998")
    return utc.astimezone(dt.UTC)


def _era5_start(scenario, path):
    """``scenario`` starting at the first hour of its ERA5 file (no mission.start_utc given)."""
    utc = winds.era5_start_utc(path, scenario.wind_request())
    day, solar_h = solar_clock_from_utc(utc, scenario.station.longitude_deg)
    sun = scenario.sun._replace(day_of_year=day) if scenario.sun.model == GEOMETRIC else scenario.sun
    mission = scenario.mission._replace(start_time_h=solar_h, start_utc=utc.strftime("%Y-%m-%dT%H:%M:%SZ"))
    return replace(scenario, mission=mission, sun=sun)


def load_wind(source, scenario=None, wind_seed=0):
    """A wind field from a file (.csv/.toml profile, .nc ERA5) or a kind name, for
    ``scenario``'s station and mission (ERA5 and generative winds need them; default: the
    shipped ``seed`` scenario's)."""
    scenario = load_scenario("seed") if scenario is None else scenario
    return winds.load_wind(source, scenario.wind_request(), wind_seed, scenario.wind)


def _sun(label, values):
    """The [solar] section's model, with the keys that model needs and no others."""
    model = values["solar.model"]
    if model not in SOLAR_MODEL_KEYS:
        raise InputError(f'{label}: solar.model: unknown model {shown(model)} (known: "half-sine", "geometric")')
    for key in SOLAR_MODEL_KEYS[model]:
        if f"solar.{key}" not in values:
            raise InputError(f"{label}: solar.{key}: missing (the {model} model needs it)")
    for other, keys in SOLAR_MODEL_KEYS.items():
        for key in keys:
            if other != model and f"solar.{key}" in values:
                raise InputError(f"{label}: solar.{key}: not used by the {model} model")
    panel = values.get("solar.panel_model", "constant")
    if panel not in PANEL_MODELS:
        raise InputError(f'{label}: solar.panel_model: unknown model {shown(panel)} (known: "constant", "byu")')
    byu = panel == "byu"
    if byu and "solar.panel_efficiency" in values:
        raise InputError(
            f"{label}: solar.panel_efficiency: not used by the byu panel model (its efficiency is a function "
            "of the irradiance on the panel); remove it"
        )
    if not byu and "solar.panel_efficiency" not in values:
        raise InputError(f"{label}: solar.panel_efficiency: missing (the constant panel model needs it)")
    area, eff, irradiance = (
        values["solar.panel_area"],
        values.get("solar.panel_efficiency", 1.0),
        values["solar.irradiance"],
    )
    if model == "half-sine":
        if "solar.tilting" in values:
            raise InputError(f"{label}: solar.tilting: the half-sine day has no sun direction to tilt against")
        return half_sine_sun(area, eff, irradiance, values["solar.sunrise"], values["solar.sunset"], byu)
    day = values["solar.day_of_year"]
    if not 1 <= day < 367:
        raise InputError(f"{label}: solar.day_of_year: must be in [1, 366], got {day:g}")
    return geometric_sun(
        area,
        eff,
        math.radians(values["station.latitude"]),
        day,
        _pressure_ratio(values["station.target_altitude"]),
        irradiance,
        values.get("solar.tilting", True),
        values["station.target_altitude"],
        byu,
    )


def _pressure_ratio(altitude_m):
    """p / p0 at the planning altitude: the transmittance of the air above the panels."""
    return pressure_pa(altitude_m) / 101325.0


def _battery_capacity(label, values):
    """battery.capacity, or battery.cell_mass x battery.specific_energy (not both)."""
    given = [k for k in ("battery.capacity", "battery.cell_mass", "battery.specific_energy") if k in values]
    if given == ["battery.capacity"]:
        return values["battery.capacity"]
    if given == ["battery.cell_mass", "battery.specific_energy"]:
        return values["battery.cell_mass"] * values["battery.specific_energy"]
    raise InputError(f"{label}: battery.capacity: give either capacity, or cell_mass and specific_energy")


PACK_KEYS = ("chemistry", "cells_series", "cell_capacity", "cell_resistance")


def _battery(label, values, cells_wh):
    """The [battery] section: an ideal store, or a pack of cells (every PACK_KEYS given) whose
    usable capacity is usable_fraction of the cells' energy ``cells_wh``."""
    v = values.get
    given = [k for k in PACK_KEYS if f"battery.{k}" in values]
    usable = v("battery.usable_fraction", 1.0)
    if not 0.3 <= usable <= 1.0:
        raise InputError(f"{label}: battery.usable_fraction: must be in [30, 100] %")
    common = (usable * cells_wh, v("battery.initial_soc"), v("battery.min_soc"), v("battery.charge_efficiency"),
              v("battery.discharge_efficiency"))  # fmt: skip
    if not given:
        return Battery(*common, usable_fraction=usable)
    missing = [k for k in PACK_KEYS if k not in given]
    if missing:
        raise InputError(f"{label}: battery.{missing[0]}: missing (a pack needs {', '.join(PACK_KEYS)})")
    chemistry = v("battery.chemistry")
    if chemistry not in OCV_CURVES:
        known = ", ".join(f'"{c}"' for c in OCV_CURVES)
        raise InputError(f"{label}: battery.chemistry: unknown chemistry {shown(chemistry)} (known: {known})")
    checks = [
        ("cells_series", 1 <= v("battery.cells_series") <= 1000, "must be in [1, 1000]"),
        ("cell_capacity", 0.01 <= v("battery.cell_capacity") <= 1000, "must be in [0.01, 1000] Ah"),
        ("cell_resistance", 0 <= v("battery.cell_resistance") <= 1.0, "must be in [0, 1] ohm"),
    ]
    for key, ok, why in checks:
        if not ok:
            raise InputError(f"{label}: battery.{key}: {why}")
    battery = pack(*common, chemistry, v("battery.cells_series"), v("battery.cell_resistance"),
                   v("battery.cell_capacity"), usable)  # fmt: skip
    return _thermal(label, values, battery)


THERMAL_KEYS = {  # [battery] key -> pack_thermal's parameter (physics/thermal.py)
    "cell_specific_heat": "specific_heat_jpkgk", "insulation": "conductance_wpk",
    "heater_setpoint": "heater_setpoint_k", "heater_power": "heater_max_w",
    "capacity_temperature_slope": "capacity_slope_per_k", "fade_cycles": "fade_cycles_80",
}  # fmt: skip


def _thermal(label, values, battery):
    """The pack's thermal model when [battery] gives its insulation (and its cells' mass):
    physics.thermal.pack_thermal with the keys given, zephyr-class's laws for the rest; the
    cells start at battery.initial_temperature (default: the heater's set point), the pack
    aged by battery.initial_cycles (default 0: new)."""
    given = [k for k in THERMAL_KEYS if f"battery.{k}" in values] + [
        k for k in ("initial_temperature", "initial_cycles") if f"battery.{k}" in values
    ]
    if "battery.insulation" not in values:
        if given:
            raise InputError(f"{label}: battery.{given[0]}: needs battery.insulation (the pack's thermal model)")
        return battery
    if "battery.cell_mass" not in values:
        raise InputError(f"{label}: battery.insulation: the thermal model needs battery.cell_mass (its heat capacity)")
    kwargs = {"capacity_slope_per_k": CAPACITY_SLOPE_C14_PER_K}
    kwargs |= {THERMAL_KEYS[k]: values[f"battery.{k}"] for k in given if k in THERMAL_KEYS}
    thermal = pack_thermal(values["battery.cell_mass"], **kwargs)  # the ranges are SCHEMA's: within pack_thermal's
    start = values.get("battery.initial_temperature", thermal.heater_setpoint_k)
    cycles = values.get("battery.initial_cycles", 0.0)
    return battery._replace(initial_temperature_k=start, initial_cycles=cycles, **thermal._asdict())


def _mass_budget(label, values):
    """The optional [mass] budget: every item, adding up to aircraft.mass, the battery item
    equal to battery.cell_mass, and the panels fitting on the wing."""
    keys = [k for k in SCHEMA["mass"] if f"mass.{k}" in values]
    if not keys:
        return ()
    missing = [k for k in SCHEMA["mass"] if k not in keys]
    if missing:
        raise InputError(f"{label}: mass.{missing[0]}: missing (a mass budget lists every item)")
    budget = tuple((k, values[f"mass.{k}"]) for k in keys)
    total = sum(m for _, m in budget)
    if abs(total - values["aircraft.mass"]) > 0.005 * values["aircraft.mass"]:
        raise InputError(
            f"{label}: mass: the items add up to {total:g} kg, not aircraft.mass {values['aircraft.mass']:g} kg"
        )
    cells = values.get("battery.cell_mass")
    if cells is not None and abs(cells - values["mass.battery"]) > 1e-9:
        raise InputError(
            f"{label}: mass.battery: {values['mass.battery']:g} kg differs from battery.cell_mass {cells:g} kg"
        )
    if values["solar.panel_area"] > values["aircraft.wing_area"]:
        raise InputError(
            f"{label}: solar.panel_area: {values['solar.panel_area']:g} m2 does not fit on the "
            f"{values['aircraft.wing_area']:g} m2 wing"
        )
    return budget


def load_scenario(name_or_path="seed", overrides=None):
    """Load a shipped scenario by name (``"seed"``) or a TOML file by path.

    ``overrides`` {"section.key": value} replaces entries as the file would write them
    (``{"aircraft.cd0": 0.02, "battery.usable_fraction": {"value": 85, "unit": "%"}}``),
    checked like the file's own; the scenario's name is kept."""
    label, tables, values = _values(name_or_path, overrides)
    v = values.get
    capacity_wh = _battery_capacity(label, values)
    mass_budget = _mass_budget(label, values)
    sun = _sun(label, values)
    wind = _wind(label, values)
    error_model, error = _forecast(label, values, wind.kind)
    start_utc, start_time_h, sun = _start(label, values, sun)
    geometry, airframe = _airframe(label, tables, values, mass_budget)
    scenario = Scenario(
        name=v("name"),
        description=v("description", ""),
        airframe=airframe,
        geometry=geometry,
        battery=_battery(label, values, capacity_wh),
        sun=sun,
        wind=wind,
        station=Station(
            v("station.radius"),
            v("station.altitude_min"),
            v("station.altitude_max"),
            v("station.initial_altitude"),
            v("station.target_altitude"),
            v("station.latitude"),
            v("station.longitude"),
            v("station.orbit_radius", DEFAULT_ORBIT_RADIUS_M),
        ),
        bounds=Bounds(
            v("bounds.airspeed_min"),
            v("bounds.airspeed_max"),
            v("bounds.pitch_min"),
            v("bounds.pitch_max"),
            v("bounds.stall_aware"),
        ),
        guidance=GuidanceParams(
            v("guidance.alpha_start"),
            v("guidance.alpha_full"),
            v("guidance.kp"),
            v("guidance.beta_start"),
            v("guidance.beta_full"),
            v("station.target_altitude"),
            v("bounds.pitch_min"),
            v("bounds.pitch_max"),
            v("fdm.stall_margin") if v("bounds.stall_aware") else 0.0,
            stall_speed_mps(airframe, RHO0_KGPM3),
            v("guidance.turn_hysteresis", 0.0),
            G0_MPS2 * math.tan(v("fdm.bank_limit")),
            v("bounds.airspeed_max"),
            v("station.altitude_min"),
            v("station.altitude_max"),
        ),
        mission=Mission(
            start_time_h,
            v("mission.duration"),
            v("mission.segments"),
            v("mission.time_step"),
            v("guidance.enabled"),
            start_utc,
        ),
        cost=CostWeights(
            v("cost.lambda_soc"),
            v("cost.lambda_dist"),
            v("cost.lambda_avg"),
            v("cost.avg_limit"),
            v("cost.lambda_alt"),
            v("cost.lambda_count"),
            v("cost.stall_penalty"),
            v("cost.lambda_stall"),
            v("cost.periodic"),
            v("cost.lambda_periodic"),
        ),
        optimizer=OptimizerSettings(
            v("optimizer.particles"),
            v("optimizer.iterations"),
            v("optimizer.inertia"),
            v("optimizer.cognitive"),
            v("optimizer.social"),
            v("optimizer.velocity_clamp"),
            v("optimizer.guided_fraction"),
            v("optimizer.guided_spread"),
            v("optimizer.refine_rounds"),
            v("optimizer.replan_iterations", 10),
            v("optimizer.replan_refine_rounds", 0),
            v("optimizer.plan", "document"),
            v("optimizer.replan_particles", 16),
            v("optimizer.dawn_dusk_minutes", 0),
            v("optimizer.dawn_dusk_window", 2.0),
        ),
        fdm=FdmSettings(
            v("fdm.aircraft"),
            v("fdm.rate"),
            v("fdm.guidance_rate"),
            v("fdm.stall_margin"),
            v("fdm.bank_limit"),
            v("fdm.wind_ramp"),
            v("fdm.motor_efficiency"),
            v("fdm.lost_altitude"),
        ),
        mass_budget=mass_budget,
        source=label,
        forecast_error_model=error_model,
        forecast_error=error,
    )
    if wind.kind == winds.ERA5 and not start_utc:
        scenario = _era5_start(scenario, wind.path)
    return scenario


def _airframe(label, tables, values, mass_budget):
    """(geometry or None, Airframe): the [aircraft] keys, or, with an [airframe], the built
    aircraft's fit (checked to come from this geometry) under the keys the file gives."""
    v = values.get
    geometry = None
    if AIRFRAME not in tables:
        for key in (*DERIVED[:4], "prop_efficiency"):
            if v(f"aircraft.{key}") is None:
                raise InputError(f"{label}: aircraft.{key}: missing (or an [airframe] to build the aircraft from)")
        return None, Airframe(
            v("aircraft.mass"),
            v("aircraft.wing_area"),
            v("aircraft.aspect_ratio"),
            v("aircraft.oswald_efficiency"),
            v("aircraft.cd0"),
            v("aircraft.cl_max"),
            v("aircraft.prop_efficiency"),
            v("aircraft.avionics_power"),
            v("aircraft.cl0", AETHER_HAPS_CL0),
            v("aircraft.lift_slope", AETHER_HAPS_LIFT_SLOPE_PER_RAD),
            math.pi * v("aircraft.propeller_radius", 0.0) ** 2,
            drag_scale=v("aircraft.drag_scale", 1.0),
        )
    from ..airframe.geometry import read_geometry
    from ..airframe.store import read_fit

    where = tables[AIRFRAME]["label"]
    geometry = read_geometry(where, tables[AIRFRAME]["table"], _convert, mass_budget, v("aircraft.wing_area"))
    if v("aircraft.aspect_ratio") is not None and abs(v("aircraft.aspect_ratio") - geometry.aspect_ratio) > 0.01 * (
        geometry.aspect_ratio
    ):
        raise InputError(
            f"{label}: aircraft.aspect_ratio: {v('aircraft.aspect_ratio'):g} differs from the airframe's "
            f"{geometry.aspect_ratio:.4g} (span^2 / area)"
        )
    fit = read_fit(label, v("fdm.aircraft"), geometry)
    fields = fit.airframe_fields()
    motor_or_total = v("fdm.motor_efficiency")  # the motor's share of the aircraft's propeller table
    if v("aircraft.prop_efficiency") is not None:  # a fixed efficiency in place of the aircraft's propeller
        fields["prop_table"], motor_or_total = NO_PROPELLER, v("aircraft.prop_efficiency")
    if v("aircraft.cd0") is not None or v("aircraft.oswald_efficiency") is not None:
        fields["polar"] = NO_POLAR  # the parabola through what the file gives (the fit's equivalent for the other)
    for key, field in (("cd0", "cd0"), ("oswald_efficiency", "oswald_efficiency"), ("cl_max", "cl_max"),
                       ("cl0", "cl0"), ("lift_slope", "lift_slope_per_rad")):  # fmt: skip
        if v(f"aircraft.{key}") is not None:
            fields[field] = v(f"aircraft.{key}")
    airframe = Airframe(v("aircraft.mass"), geometry.wing.area_m2, geometry.aspect_ratio,
                        fields.pop("oswald_efficiency"), fields.pop("cd0"), fields.pop("cl_max"), motor_or_total,
                        v("aircraft.avionics_power"), fields.pop("cl0"), fields.pop("lift_slope_per_rad"),
                        math.pi * v("aircraft.propeller_radius", 0.0) ** 2, **fields,
                        drag_scale=v("aircraft.drag_scale", 1.0))  # fmt: skip
    return geometry, airframe


def airframe_geometry(name_or_path, overrides=None):
    """(label, Geometry, values) of a scenario with an [airframe], read without its built
    aircraft (what ``python -m aether_fdm.airframe build`` starts from)."""
    from ..airframe.geometry import read_geometry

    label, tables, values = _values(name_or_path, overrides)
    if AIRFRAME not in tables:
        raise InputError(f"{label}: airframe: missing (the scenario describes no airframe to build)")
    mass_budget = _mass_budget(label, values)
    where = tables[AIRFRAME]["label"]
    return label, read_geometry(where, tables[AIRFRAME]["table"], _convert, mass_budget,
                                values["aircraft.wing_area"]), values  # fmt: skip


def _values(name_or_path, overrides):
    """(label, raw tables, converted values {"section.key": value}) of a scenario and its overrides."""
    label, doc = _read_toml(name_or_path)
    tables = _raw_tables(label, doc)
    for dotted, raw in (overrides or {}).items():
        section, _, key = str(dotted).rpartition(".")
        if section not in SCHEMA or key not in SCHEMA[section] or not section:
            where = dotted if str(dotted).isprintable() and len(str(dotted)) <= 60 else shown(dotted)  # one line
            raise InputError(f"{label}: {where}: unknown scenario parameter (section.key, e.g. aircraft.cd0)")
        tables.setdefault(section, {})[key] = raw
    given = {k.rpartition(".")[2]: v for k, v in (overrides or {}).items() if str(k).startswith("solar.")}
    _drop_rated_efficiency(tables.setdefault("solar", {}), given)
    values = {}
    for section, keys in SCHEMA.items():
        for key, entry in keys.items():
            where = f"{section}.{key}" if section else key
            if key not in tables.get(section, {}):
                if where in OPTIONAL:
                    continue
                raise InputError(f"{label}: {where}: missing")
            values[where] = _convert(label, where, entry, tables[section][key])
    return label, tables, values


def scenario_for_schedule(scenario_option, doc):
    """The scenario a schedule file is flown in: ``--scenario``, else the file's ``scenario``
    key when it names a shipped scenario, else seed; with the file's planning options
    (``planning``: stall_aware, and for the geometric sun day_of_year and latitude_deg)
    applied, so a replay flies what was planned."""
    named = doc.get("scenario") if isinstance(doc, dict) else None
    scenario = load_scenario(scenario_option or (named if named in shipped_scenarios() else "seed"))
    return planned_scenario(scenario, doc)

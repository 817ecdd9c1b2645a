"""Wind fields: what the planner knows (forecasts) and what the aircraft flies in (truth).

Kinds of wind field, chosen by name in a scenario's ``[wind]`` section (``kind = ...``):

- ``linear-shear``: the seed document's analytic field (``fields.LinearShearWind``);
- ``profile``: an operator's table of wind against altitude and time (``profile``);
- ``era5``: ERA5 pressure-level reanalysis from a NetCDF file (``era5``; ``pip install
  "aether_fdm[era5]"``);
- ``generative``: weather situations from the Balloon Learning Environment's wind VAE
  (``generative``; weights by ``python -m aether_fdm.winds fetch``).

The scenario's ``[forecast]`` section adds a forecast-error model (``error``) so that the
aircraft flies in a truth the planner never saw (``weather.Weather``). Each kind becomes
one compiled field (``fields``): analytic, or one uniform grid the swarm kernel reads.
"""

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..storage import shown
from .error import DEFAULT_LEAD_TIME, ERROR_MODELS, LEAD_TIME, NONE, LeadTimeError
from .fields import GridAxes, GridWind, LinearShearWind, WindField, WindSet
from .weather import Weather, planning_axes

LINEAR_SHEAR, PROFILE, ERA5, GENERATIVE = "linear-shear", "profile", "era5", "generative"
KINDS = (LINEAR_SHEAR, PROFILE, ERA5, GENERATIVE)
GIVEN = "given"  # a field object handed to Scenario.with_wind in Python (not a scenario-file kind)
# the keys of [wind] that each kind uses (and no other kind may be given)
KIND_KEYS = {
    LINEAR_SHEAR: ("base", "amplitude", "phase", "period", "shear", "reference_altitude", "direction"),
    PROFILE: ("path",),
    ERA5: ("path",),
    GENERATIVE: ("wind_seed",),
}
FILE_KINDS = {".csv": PROFILE, ".toml": PROFILE, ".nc": ERA5, ".nc4": ERA5, ".netcdf": ERA5}
ERA5_ALTITUDE_STEP_M = 250.0

__all__ = [
    "DEFAULT_LEAD_TIME", "ERA5", "ERROR_MODELS", "GENERATIVE", "KINDS", "LEAD_TIME", "LINEAR_SHEAR", "NONE",
    "PROFILE", "GridAxes", "GridWind", "LeadTimeError", "LinearShearWind", "Weather", "WindField", "WindSet",
    "WindSpec", "build_weather", "load_wind", "wind_spec",
]  # fmt: skip


class WindSpec(NamedTuple):
    """A scenario's ``[wind]`` section: the kind and what that kind needs."""

    kind: str  # one of KINDS, or GIVEN for a field object handed over in Python
    field: object = None  # the LinearShearWind of linear-shear, or the given field
    path: str = ""  # the file (profile, era5), absolute or relative to the working folder
    wind_seed: int = 0  # the weather situation (generative; it also keys the error draws)


def kind_error(label, kind):
    known = ", ".join(f'"{k}"' for k in KINDS)
    return InputError(f"{label}: wind.kind: unknown kind {shown(kind)} (known: {known})")


def wind_spec(source, wind_seed=None, base=None, label="--wind"):
    """A WindSpec for ``source``: a kind name (``"generative"``, ...), a wind file whose
    suffix names its kind (.csv/.toml profile, .nc ERA5), or a field object. ``base`` (a WindSpec) supplies
    what the source does not say (a linear-shear field, the wind seed)."""
    base = base or WindSpec(LINEAR_SHEAR)
    seed = base.wind_seed if wind_seed is None else int(wind_seed)
    if source is None:
        return base._replace(wind_seed=seed)
    if isinstance(source, WindField):
        return WindSpec(LINEAR_SHEAR if isinstance(source, LinearShearWind) else GIVEN, source, "", seed)
    text = str(source)
    if text in KINDS:
        if text == LINEAR_SHEAR and base.field is None:
            raise InputError(f"{label}: linear-shear needs its parameters in the scenario's [wind] section")
        if text in (PROFILE, ERA5):
            raise InputError(f"{label}: {text} needs a file: give its path (--wind PATH)")
        return WindSpec(text, base.field, "", seed)
    kind = FILE_KINDS.get(Path(text).suffix.lower())
    if kind is None:
        known = ", ".join(KINDS)
        raise InputError(f"{label}: {text}: neither a wind kind ({known}) nor a .csv/.toml/.nc wind file")
    if not Path(text).exists():
        raise InputError(f"{label}: {text}: no such wind file")
    return WindSpec(kind, base.field, text, seed)


def _era5_field(spec, scenario):
    """An ERA5 cut as a GridWind on the model clock, every column resampled to 250 m
    altitude nodes (linear in altitude between the file's levels, held beyond them)."""
    from .era5 import read_era5

    st, mis = scenario.station, scenario.mission
    cut = read_era5(spec.path, st.latitude_deg, st.longitude_deg, _utc(mis.start_utc), mis.duration_h,
                    st.altitude_min_m, st.altitude_max_m)  # fmt: skip
    steps = np.diff(cut.time_h)
    if len(steps) and not np.allclose(steps, steps[0], rtol=1e-6, atol=0.0):
        raise InputError(f"{spec.path}: time: the hours in the file are unevenly spaced")
    z_lo = ERA5_ALTITUDE_STEP_M * math.floor((st.altitude_min_m - 1000.0) / ERA5_ALTITUDE_STEP_M)
    z_hi = ERA5_ALTITUDE_STEP_M * math.ceil((st.altitude_max_m + 1000.0) / ERA5_ALTITUDE_STEP_M)
    z_nodes = np.arange(z_lo, z_hi + 0.5 * ERA5_ALTITUDE_STEP_M, ERA5_ALTITUDE_STEP_M)
    nt, _, nx, ny = cut.altitude_m.shape
    values = np.empty((nt, len(z_nodes), nx, ny, 2))
    for t in range(nt):
        for i in range(nx):
            for j in range(ny):
                z = cut.altitude_m[t, :, i, j]
                values[t, :, i, j, 0] = np.interp(z_nodes, z, cut.north_mps[t, :, i, j])
                values[t, :, i, j, 1] = np.interp(z_nodes, z, cut.east_mps[t, :, i, j])

    def axis(nodes):
        return (float(nodes[0]), float(nodes[1] - nodes[0]) if len(nodes) > 1 else 1.0, len(nodes))

    axes = GridAxes(
        axis(mis.start_time_h + cut.time_h),
        (float(z_lo), ERA5_ALTITUDE_STEP_M, len(z_nodes)),
        axis(cut.north_m),
        axis(cut.east_m),
    )
    return GridWind(axes, values, f"era5 {Path(spec.path).name}")


def _utc(text):
    import datetime as dt

    return None if not text else dt.datetime.fromisoformat(text.replace("Z", "+00:00")).astimezone(dt.UTC)


def base_field(spec, scenario):
    """The central forecast of a WindSpec for ``scenario``'s station and mission."""
    st, mis = scenario.station, scenario.mission
    if spec.kind in (LINEAR_SHEAR, GIVEN):
        return spec.field
    if spec.kind == PROFILE:
        from .profile import read_profile

        return read_profile(spec.path)
    if spec.kind == ERA5:
        return _era5_field(spec, scenario)
    if spec.kind == GENERATIVE:
        from .generative import generative_wind

        return generative_wind(spec.wind_seed, mis.start_time_h, mis.duration_h, st.altitude_min_m, st.altitude_max_m)
    raise kind_error(scenario.source or scenario.name, spec.kind)


def build_weather(scenario, horizon_h=None):
    """The scenario's Weather: its central forecast and, with an error model, its truths
    and ensembles, on a grid covering the mission (or ``horizon_h`` hours from its start)."""
    st, mis = scenario.station, scenario.mission
    forecast = base_field(scenario.wind, scenario)
    end_h = mis.start_time_h + (mis.duration_h if horizon_h is None else horizon_h)
    axes = planning_axes(forecast, mis.start_time_h, end_h, st.altitude_min_m, st.altitude_max_m)
    model = scenario.forecast_error if scenario.forecast_error_model == LEAD_TIME else None
    return Weather(forecast, model, mis.start_time_h, axes, scenario.wind.wind_seed)


def load_wind(source, scenario=None, wind_seed=0):
    """A wind field from a file (.csv/.toml profile, .nc ERA5) or a kind name, for
    ``scenario``'s station and mission (ERA5 and generative winds need them; default: the
    shipped ``seed`` scenario's)."""
    from ..scenario import load_scenario

    scenario = load_scenario("seed") if scenario is None else scenario
    return base_field(wind_spec(source, wind_seed, scenario.wind), scenario)

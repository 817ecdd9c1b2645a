"""Wind profiles: an operator's table of wind against altitude (and time), from CSV or TOML.

What an operator types in from a radiosonde ascent or a forecast bulletin. Units are in the
column (key) names; the wind is the velocity the air moves *toward* (north, east):

CSV (``#`` starts a comment; one row per altitude and time; ``time_h`` optional)::

    time_h,altitude_km,wind_north_mps,wind_east_mps
    0,18,1.5,-6.0
    0,20,2.0,-7.5
    ...

TOML::

    time_h = [0.0, 12.0]                   # optional: hours on the model's clock
    altitude_km = [18.0, 20.0, 22.0]
    wind_north_mps = [[1.5, 2.0, 2.2], [1.0, 1.8, 2.5]]   # [time][altitude]
    wind_east_mps = [[-6.0, -7.5, -9.0], [-5.0, -7.0, -8.8]]

Accepted names: ``altitude_m`` or ``altitude_km``; ``wind_north_mps`` / ``wind_east_mps`` or
``..._kn``; ``time_h``. Time is the model's clock (hours after local solar midnight of day 0,
as ``mission.start_time``). The table must be complete (every altitude at every time), with
at least two altitudes. The field is uniform horizontally and linear between rows. The
compiled kernel reads uniform grids, so rows that are unevenly spaced are resampled onto an
even grid at the greatest common divisor of their spacings (to 1 m and 1 min), on which
every row is a node and the field between rows is exactly the linear one; only when that
takes more than 2000 nodes is the grid at the smallest spacing (then exact only at the rows
that fall on it).
"""

import csv
import io
import math
import tomllib

import numpy as np

from ..errors import InputError
from ..io.files import parse_error, read_input
from .fields import GridAxes, GridWind

ALTITUDE = {"altitude_m": 1.0, "altitude_km": 1000.0}
NORTH = {"wind_north_mps": 1.0, "wind_north_kn": 1852.0 / 3600.0}
EAST = {"wind_east_mps": 1.0, "wind_east_kn": 1852.0 / 3600.0}
TIME = {"time_h": 1.0}
MAX_NODES = 2000  # nodes per axis of the resampled table
MAX_SPEED_MPS = 150.0  # no stratospheric wind comes near it: a larger value is a typing error


def _pick(label, names, choices, what):
    found = [n for n in names if n in choices]
    if len(found) != 1:
        listed = " or ".join(choices)
        raise InputError(f"{label}: {what}: expected one column named {listed}" + (f", got {found}" if found else ""))
    return found[0]


def _axis(label, name, values):
    """Sorted unique values of a table axis; InputError unless they are finite and ascending."""
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        raise InputError(f"{label}: {name}: values must be finite")
    axis = np.unique(values)
    return axis


def _table_from_rows(label, header, rows):
    alt_key = _pick(label, header, ALTITUDE, "altitude")
    n_key = _pick(label, header, NORTH, "wind north")
    e_key = _pick(label, header, EAST, "wind east")
    t_key = next((n for n in header if n in TIME), None)
    unknown = [n for n in header if n not in (alt_key, n_key, e_key, t_key)]
    if unknown:
        raise InputError(
            f"{label}: {unknown[0]}: unknown column (known: time_h, altitude_m|km, wind_north_*, wind_east_*)"
        )
    cols = {name: i for i, name in enumerate(header)}
    values = np.empty((len(rows), 4))
    for r, row in enumerate(rows):
        if len(row) != len(header):
            raise InputError(f"{label}: row {r + 2}: expected {len(header)} values, got {len(row)}")
        for j, key in enumerate((t_key, alt_key, n_key, e_key)):
            if key is None:
                values[r, j] = 0.0
                continue
            try:
                values[r, j] = float(row[cols[key]])
            except ValueError:
                raise InputError(f"{label}: row {r + 2}: {key}: expected a number, got {row[cols[key]]!r}") from None
            if not math.isfinite(values[r, j]):
                raise InputError(f"{label}: row {r + 2}: {key}: must be finite")
    times = _axis(label, t_key or "time_h", values[:, 0] * (TIME[t_key] if t_key else 1.0))
    alts = _axis(label, alt_key, values[:, 1] * ALTITUDE[alt_key])
    north = np.full((len(times), len(alts)), np.nan)
    east = np.full((len(times), len(alts)), np.nan)
    it = np.searchsorted(times, values[:, 0] * (TIME[t_key] if t_key else 1.0))
    ia = np.searchsorted(alts, values[:, 1] * ALTITUDE[alt_key])
    for r, (i, a) in enumerate(zip(it, ia)):
        if not math.isnan(north[i, a]):
            raise InputError(f"{label}: row {r + 2}: {alt_key}: a second row for the same altitude and time")
        north[i, a] = values[r, 2] * NORTH[n_key]
        east[i, a] = values[r, 3] * EAST[e_key]
    if np.isnan(north).any():
        i, a = np.argwhere(np.isnan(north))[0]
        raise InputError(
            f"{label}: {alt_key}: the table is incomplete: no row for altitude {alts[a]:g} m at time {times[i]:g} h"
        )
    return times, alts, north, east


def _read_csv(label, text):
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{label}: empty wind profile")
    reader = csv.reader(io.StringIO("\n".join(lines)))
    header = [h.strip() for h in next(reader)]
    rows = [[v.strip() for v in row] for row in reader]
    if not rows:
        raise InputError(f"{label}: no rows after the header")
    return _table_from_rows(label, header, rows)


def _read_toml(label, text):
    try:
        doc = tomllib.loads(text)
    except (ValueError, RecursionError) as exc:  # TOMLDecodeError is a ValueError; deep nesting, huge numbers
        raise parse_error(label, "TOML", exc) from None
    alt_key = _pick(label, list(doc), ALTITUDE, "altitude")
    n_key = _pick(label, list(doc), NORTH, "wind north")
    e_key = _pick(label, list(doc), EAST, "wind east")
    t_key = next((n for n in doc if n in TIME), None)
    unknown = [n for n in doc if n not in (alt_key, n_key, e_key, t_key)]
    if unknown:
        raise InputError(
            f"{label}: {unknown[0]}: unknown key (known: time_h, altitude_m|km, wind_north_*, wind_east_*)"
        )

    def numbers(key, ndim):
        try:
            arr = np.array(doc[key], dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"{label}: {key}: expected {'a list' if ndim == 1 else 'a list of lists'} of numbers"
            ) from None
        if arr.ndim != ndim or not np.all(np.isfinite(arr)):
            raise InputError(
                f"{label}: {key}: expected {'a list' if ndim == 1 else 'a list of lists'} of finite numbers"
            )
        return arr

    alts = numbers(alt_key, 1) * ALTITUDE[alt_key]
    times = numbers(t_key, 1) * TIME[t_key] if t_key else np.zeros(1)
    ndim = 2 if t_key else 1
    north = numbers(n_key, ndim).reshape(len(times), -1) * NORTH[n_key]
    east = numbers(e_key, ndim).reshape(len(times), -1) * EAST[e_key]
    for key, arr in ((n_key, north), (e_key, east)):
        if arr.shape != (len(times), len(alts)):
            raise InputError(f"{label}: {key}: expected {len(times)} x {len(alts)} values ([time][altitude])")
    for key, axis in ((alt_key, alts), (t_key, times)):
        if key and np.any(np.diff(axis) <= 0):
            raise InputError(f"{label}: {key}: values must be strictly ascending")
    return times, alts, north, east


def _uniform(values, resolution):
    """(origin, step, count) of an even grid through ``values``: the values themselves when
    they are evenly spaced, else a grid at the greatest common divisor of their offsets
    (rounded to ``resolution``), so that every row is a node, unless that takes more than
    MAX_NODES nodes; then at their smallest spacing."""
    if len(values) == 1:
        return float(values[0]), 1.0, 1
    steps = np.diff(values)
    if np.allclose(steps, steps[0], rtol=1e-9, atol=0.0):
        return float(values[0]), float(steps[0]), len(values)
    offsets = np.round((values - values[0]) / resolution).astype(np.int64)
    step = int(np.gcd.reduce(offsets[1:])) * resolution
    span = values[-1] - values[0]
    if step <= 0 or span / step + 1 > MAX_NODES:
        step = steps.min()
    n = int(math.ceil(span / step - 1e-9)) + 1
    return float(values[0]), float(span / (n - 1)), n


def read_profile(path, label=None):
    """A ``GridWind`` from a profile file (``.csv`` or ``.toml``); InputError naming the file
    and the field when it is missing, malformed or out of range."""
    label = str(path) if label is None else label
    suffix = str(path).lower().rsplit(".", 1)[-1]
    if suffix not in ("csv", "toml"):
        raise InputError(f"{label}: a wind profile is a .csv or .toml file")
    text = read_input(path, "wind profile", label=label, text=True)
    times, alts, north, east = (_read_csv if suffix == "csv" else _read_toml)(label, text)
    if len(alts) < 2:
        raise InputError(f"{label}: altitude: a profile needs at least two altitudes")
    if not (0.0 <= alts[0] and alts[-1] <= 80e3):
        raise InputError(f"{label}: altitude: must lie in 0-80 km")
    if max(np.abs(north).max(), np.abs(east).max()) > MAX_SPEED_MPS:
        raise InputError(f"{label}: wind: a component exceeds {MAX_SPEED_MPS:g} m/s")
    t_axis, z_axis = _uniform(times, 1.0 / 60.0), _uniform(alts, 1.0)
    t_nodes = t_axis[0] + t_axis[1] * np.arange(t_axis[2])
    z_nodes = z_axis[0] + z_axis[1] * np.arange(z_axis[2])
    values = np.empty((t_axis[2], z_axis[2], 1, 1, 2))
    for table, c in ((north, 0), (east, 1)):
        by_alt = np.array([np.interp(z_nodes, alts, row) for row in table])  # (nt_file, nz)
        values[:, :, 0, 0, c] = np.array([np.interp(t_nodes, times, col) for col in by_alt.T]).T
    axes = GridAxes(t_axis, z_axis, (0.0, 1.0, 1), (0.0, 1.0, 1))
    return GridWind(axes, values, f"profile {label}")

"""ERA5 pressure-level winds, read lazily for one station and one plan.

An ERA5 pressure-level file (NetCDF from the Copernicus Climate Data Store) holds ``u``
(toward east) and ``v`` (toward north) [m/s] and ``z`` geopotential [m^2/s^2] on
(time, pressure level, latitude, longitude). New CDS downloads name the axes
``valid_time``/``pressure_level``, old ones ``time``/``level``; latitude usually runs
north to south; longitude is 0..360 or -180..180; old NetCDF3 files pack the values as
int16 with ``scale_factor``/``add_offset`` (xarray unpacks them).

``read_era5`` opens the file with xarray without loading it and reads from disk only the
hyperslab a plan needs: the hours of the plan, the latitude rows and longitude columns of
a +-half-width box around the station, and the levels that span the altitude band. Each
of the three axes is first rounded outward to the file's grid (so every point of the
plan lies between two grid points) and then widened by one more grid point each side
where the file has it (the margin that cubic interpolation or a centred difference at the
edge needs). Before the box is read, the geopotential of the station's column (all
levels, the plan's hours) picks the levels; the box's own geopotential then confirms them
and adds a level where the band is not covered everywhere in the box.

The cut is returned in the planner's frame: x north, y east [m] from the station, every
axis ascending (time, altitude, north, east), winds as the velocity the air moves toward,
(north, east) = (v, u) [m/s]. A pressure level is not at one altitude: its geometric
altitude is given per hour and cell, so that vertical interpolation is along
``altitude_m[t, :, i, j]``. On a regular latitude/longitude grid ``north_m`` and
``east_m`` are uniformly spaced. Everything is float64: a 24 h cut at 0.25 deg is a few
MB, and the compiled wind kernels take float64.
"""

import math
import warnings
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..physics.angles import wrap_180
from ..physics.atmosphere import EARTH_RADIUS_M as US76_EARTH_RADIUS_M
from ..physics.atmosphere import G0_MPS2
from ..physics.geodesy import MEAN_EARTH_RADIUS_M  # for the equirectangular offsets

TIME_NAMES = ("valid_time", "time")  # new CDS, old CDS
LEVEL_NAMES = ("pressure_level", "level")
LATITUDE_NAME = "latitude"
LONGITUDE_NAME = "longitude"
WIND_VARIABLES = {"u": "u-component of wind [m/s]", "v": "v-component of wind [m/s]", "z": "geopotential [m^2/s^2]"}
_LEVEL_UNITS_PA = {"hpa": 100.0, "millibars": 100.0, "millibar": 100.0, "mbar": 100.0, "mb": 100.0, "pa": 1.0}
_SIGNATURES = {b"CDF\x01": "NetCDF3", b"CDF\x02": "NetCDF3", b"CDF\x05": "NetCDF3", b"\x89HDF\r\n\x1a\n": "NetCDF4"}
_GAP_FACTOR = 1.5  # a spacing above 1.5 grid steps is a hole in the region (e.g. across a longitude seam)


@dataclass(frozen=True)
class Era5Cut:
    """The part of an ERA5 file a plan needs, on the station's local tangent plane.

    Horizontal offsets are equirectangular at the station: north = R (lat - lat0),
    east = R (lon - lon0) cos(lat0), R = 6371008.8 m, angles in radians. That keeps the
    grid rectilinear (every row has the same east offsets), at a cost against the
    planner's WGS 84 frame (``aether_fdm.physics.geodesy``): a cell sits at most 2.3 km from its
    true place at the equator, 14.5 km at 30 deg, 25 km at 45 deg and 44 km at 60 deg at
    the corners of a +-400 km box, almost all of it eastward and growing as
    tan(lat0) * north / R (the meridians converge); inside a 50 km station circle it is
    below 0.9 km up to 60 deg. Winds at 20 km change over hundreds of kilometres, so this
    misplaces the wind by a fraction of a 0.25 deg cell.

    Attributes
    ----------
    path : str
        The file that was read.
    start_utc : numpy.datetime64
        Mission start [s, UTC]; ``time_h`` counts from it.
    time_h : ndarray (T,)
        Hours of the selected file times after ``start_utc`` [h], ascending; the first is
        negative when the file had an hour before the plan.
    north_m : ndarray (NX,)
        North offsets of the latitude rows from the station [m], ascending.
    east_m : ndarray (NY,)
        East offsets of the longitude columns from the station [m], ascending.
    pressure_pa : ndarray (L,)
        Pressure of the levels [Pa], in ascending-altitude (descending-pressure) order.
    altitude_m : ndarray (T, L, NX, NY)
        Geometric altitude of each level at each hour and cell [m], from the geopotential.
    north_mps, east_mps : ndarray (T, L, NX, NY)
        Wind toward north (ERA5 ``v``) and toward east (ERA5 ``u``) [m/s].
    latitude_deg : ndarray (NX,)
        Latitude of the rows [deg].
    longitude_deg : ndarray (NY,)
        Longitude of the columns [deg], continuous across the 0/360 or +-180 seam and in
        the convention the station was given in (so it may leave that range by the box).
    station_latitude_deg, station_longitude_deg : float
        The station [deg], as given.
    half_width_m : float
        Half-width of the square around the station that the cut covers [m]: the one asked
        for, or less when the file's region ends closer to the station.
    """

    path: str
    start_utc: np.datetime64
    time_h: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    pressure_pa: np.ndarray
    altitude_m: np.ndarray
    north_mps: np.ndarray
    east_mps: np.ndarray
    latitude_deg: np.ndarray
    longitude_deg: np.ndarray
    station_latitude_deg: float
    station_longitude_deg: float
    half_width_m: float

    def __post_init__(self):
        for value in vars(self).values():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False


def geometric_altitude_m(geopotential_m2ps2):
    """Geometric altitude [m] from geopotential [m^2/s^2] (US Standard Atmosphere 1976).

    Geopotential height H = z / g0, then h = r0 H / (r0 - H), the inverse of the US76
    relation H = r0 h / (r0 + h), g0 = 9.80665 m/s^2, r0 = 6356766 m.
    """
    h_gp = np.asarray(geopotential_m2ps2, dtype=np.float64) / G0_MPS2
    return US76_EARTH_RADIUS_M * h_gp / (US76_EARTH_RADIUS_M - h_gp)


def read_era5(
    path,
    latitude_deg,
    longitude_deg,
    start_utc=None,
    duration_h=24.0,
    altitude_min_m=18000.0,
    altitude_max_m=22000.0,
    half_width_m=400e3,
):
    """Read the winds of one station and one plan from an ERA5 pressure-level NetCDF file.

    Parameters
    ----------
    path : str or os.PathLike
        ERA5 pressure-level file (NetCDF3 or NetCDF4) with ``u``, ``v`` and ``z``.
    latitude_deg, longitude_deg : float
        Station [deg]; longitude in either -180..180 or 0..360, whatever the file uses.
    start_utc : datetime (timezone-aware), numpy.datetime64 (UTC) or None
        Mission start; None starts at the file's first hour.
    duration_h : float
        Length of the plan [h].
    altitude_min_m, altitude_max_m : float
        Geometric altitude band the plan flies in [m]; every cell and hour of the cut has
        a level at or below the bottom and one at or above the top.
    half_width_m : float
        Half-width of the square box around the station [m]. A file whose region is
        smaller but contains the station is used as it is; ``Era5Cut.half_width_m`` then
        says how far it reaches.

    Returns
    -------
    Era5Cut

    Raises
    ------
    InputError
        One line naming the file and the field: missing or non-NetCDF file, no ``u``,
        ``v`` or ``z``, axes missing or unreadable, a region without the station, a period
        without the plan, levels that do not span the band, or missing values in the cut.
        xarray not installed is reported the same way.
    """
    label = str(path)
    lat0, lon0, duration_s, altitude_min_m, altitude_max_m, half_width_m = _check_request(
        label, latitude_deg, longitude_deg, duration_h, altitude_min_m, altitude_max_m, half_width_m
    )
    start = _start_datetime64(label, start_utc)
    _check_signature(path, label)
    xr = _import_xarray(label)
    try:
        ds = xr.open_dataset(path, decode_times=False, cache=False)
    except (OSError, ValueError, RuntimeError, KeyError, IndexError, TypeError) as exc:
        raise InputError(f"{label}: cannot open as NetCDF: {_first_line(exc)}") from None
    with ds:
        dims, extra = _layout(ds, label)
        tdim, ldim, latdim, londim = dims

        # Time: the plan's hours, rounded outward to the file's times, plus one each side.
        times = _decode_times(xr, ds, tdim, label)
        start = times[0] if start is None else start
        rel_s = (times - start).astype(np.int64)
        if rel_s[0] > 0 or rel_s[-1] < duration_s:
            end = start + np.timedelta64(round(duration_s), "s")
            raise InputError(
                f"{label}: {tdim}: the file covers {_iso(times[0])} .. {_iso(times[-1])}, "
                f"not the plan {_iso(start)} .. {_iso(end)}"
            )
        t0, t1 = _bracket(rel_s.astype(np.float64), 0.0, duration_s, tol=0.5)
        t_pick = np.arange(t0, t1 + 1)

        # Horizontal box: rows and columns in the stretch of the grid that holds the station.
        half_lat_deg = math.degrees(half_width_m / MEAN_EARTH_RADIUS_M)
        half_lon_deg = min(math.degrees(half_width_m / (MEAN_EARTH_RADIUS_M * math.cos(math.radians(lat0)))), 179.0)
        lat_file = _coordinate(ds, latdim, label)
        lon_file = _coordinate(ds, londim, label)
        lat_pick, lat_off = _box_axis(lat_file - lat0, half_lat_deg, label, latdim, lat_file, latitude_deg)
        lon_rel = wrap_180(lon_file - lon0)  # the file's longitudes seen from the station
        lon_pick, lon_off = _box_axis(lon_rel, half_lon_deg, label, londim, lon_file, longitude_deg)
        north_m = MEAN_EARTH_RADIUS_M * np.radians(lat_off)
        east_m = MEAN_EARTH_RADIUS_M * math.cos(math.radians(lat0)) * np.radians(lon_off)

        # Levels, from the geopotential: the station's column chooses them, the box confirms.
        pressure_file_pa = _levels_pa(ds, ldim, label)
        station_cell = (lat_pick[np.argmin(np.abs(lat_off))], lon_pick[np.argmin(np.abs(lon_off))])
        read_z = lambda levels, rows, columns: geometric_altitude_m(
            _read(label, "z", ds["z"], dims, extra, (t_pick, levels, rows, columns))
        )
        level_pick, altitude_m = _choose_levels(
            read_z, pressure_file_pa, lat_pick, lon_pick, station_cell, altitude_min_m, altitude_max_m, label, ldim
        )

        # Winds: u toward east, v toward north.
        picks = (t_pick, level_pick, lat_pick, lon_pick)
        east_mps = _read(label, "u", ds["u"], dims, extra, picks)
        north_mps = _read(label, "v", ds["v"], dims, extra, picks)

    return Era5Cut(
        path=label,
        start_utc=start,
        time_h=rel_s[t_pick] / 3600.0,
        north_m=north_m,
        east_m=east_m,
        pressure_pa=pressure_file_pa[level_pick],
        altitude_m=altitude_m,
        north_mps=north_mps,
        east_mps=east_mps,
        latitude_deg=lat_off + lat0,
        longitude_deg=lon_off + float(longitude_deg),
        station_latitude_deg=float(latitude_deg),
        station_longitude_deg=float(longitude_deg),
        half_width_m=float(min(half_width_m, -north_m[0], north_m[-1], -east_m[0], east_m[-1])),
    )


def _check_request(label, latitude_deg, longitude_deg, duration_h, altitude_min_m, altitude_max_m, half_width_m):
    values = {
        "latitude_deg": latitude_deg,
        "longitude_deg": longitude_deg,
        "duration_h": duration_h,
        "altitude_min_m": altitude_min_m,
        "altitude_max_m": altitude_max_m,
        "half_width_m": half_width_m,
    }
    for name, value in values.items():
        try:
            ok = math.isfinite(float(value))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise InputError(f"{label}: {name}: expected a finite number, got {value!r}")
    if not -90.0 < float(latitude_deg) < 90.0:
        raise InputError(f"{label}: latitude_deg: {latitude_deg} is not strictly between -90 and 90")
    if float(duration_h) <= 0.0:
        raise InputError(f"{label}: duration_h: {duration_h} is not positive")
    if float(half_width_m) <= 0.0:
        raise InputError(f"{label}: half_width_m: {half_width_m} is not positive")
    if float(altitude_min_m) >= float(altitude_max_m):
        raise InputError(f"{label}: altitude_min_m: {altitude_min_m} is not below altitude_max_m {altitude_max_m}")
    lon0 = wrap_180(float(longitude_deg))
    return (
        float(latitude_deg),
        lon0,
        float(duration_h) * 3600.0,
        float(altitude_min_m),
        float(altitude_max_m),
        float(half_width_m),
    )


def _start_datetime64(label, start_utc):
    """The mission start as numpy datetime64[s] in UTC, or None."""
    if start_utc is None:
        return None
    if isinstance(start_utc, datetime):
        if start_utc.tzinfo is None or start_utc.utcoffset() is None:
            raise InputError(f"{label}: start_utc: {start_utc} has no time zone; pass tzinfo=timezone.utc")
        naive = start_utc.astimezone(UTC).replace(tzinfo=None)
        return np.datetime64(naive, "s")
    if isinstance(start_utc, np.datetime64) and not np.isnat(start_utc):
        return start_utc.astype("datetime64[s]")
    raise InputError(
        f"{label}: start_utc: expected a timezone-aware datetime, numpy.datetime64 or None, got {start_utc!r}"
    )


def _import_xarray(label):
    try:
        import xarray
    except ImportError:
        raise InputError(
            f'{label}: reading ERA5 files needs xarray and netCDF4: pip install "aether_fdm[era5]"'
        ) from None
    return xarray


def _check_signature(path, label):
    """Refuse a missing, empty or non-NetCDF file before xarray guesses at it."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{label}: no such ERA5 file")
    if not p.is_file():
        raise InputError(f"{label}: not a file")
    try:
        with p.open("rb") as f:
            head = f.read(8)
    except OSError as exc:
        raise InputError(f"{label}: cannot read: {exc.strerror or exc}") from None
    if not head:
        raise InputError(f"{label}: empty file, not NetCDF")
    if head[:4] in _SIGNATURES or head in _SIGNATURES:
        return
    if head[:4] == b"GRIB":
        raise InputError(f"{label}: a GRIB file, not NetCDF; download ERA5 with format netcdf")
    raise InputError(f"{label}: not a NetCDF file (it starts with {head[:8]!r}, neither NetCDF3 'CDF' nor HDF5)")


def _layout(ds, label):
    """Names of the (time, level, latitude, longitude) dimensions and the length-1 extras to drop."""
    for name, what in WIND_VARIABLES.items():
        if name not in ds.data_vars:
            found = ", ".join(sorted(str(v) for v in ds.data_vars)) or "none"
            raise InputError(f"{label}: {name}: no variable '{name}' ({what}); the file has: {found}")
    dims = ds["u"].dims
    for name in ("v", "z"):
        if ds[name].dims != dims:
            raise InputError(f"{label}: {name}: dimensions {ds[name].dims} differ from u's {dims}")
    roles = {}
    extra = {}
    for dim in dims:
        for role, names in (
            ("time", TIME_NAMES),
            ("level", LEVEL_NAMES),
            ("latitude", (LATITUDE_NAME,)),
            ("longitude", (LONGITUDE_NAME,)),
        ):
            if dim in names:
                roles[role] = dim
                break
        else:
            size = ds.sizes[dim]
            if size != 1:
                hint = "; ERA5 and ERA5T mixed: combine them first" if dim == "expver" else ""
                raise InputError(f"{label}: u: dimension '{dim}' has {size} entries, only 1 can be read{hint}")
            extra[dim] = 0
    expected = {
        "time": " or ".join(TIME_NAMES),
        "level": " or ".join(LEVEL_NAMES),
        "latitude": LATITUDE_NAME,
        "longitude": LONGITUDE_NAME,
    }
    for role, names in expected.items():
        if role not in roles:
            raise InputError(f"{label}: u: no {role} dimension ({names}); its dimensions are {dims}")
    return (roles["time"], roles["level"], roles["latitude"], roles["longitude"]), extra


def _coordinate(ds, dim, label):
    """A dimension's coordinate values as float64; refuses a missing, non-finite or repeated one."""
    if dim not in ds.variables:
        raise InputError(f"{label}: {dim}: the dimension has no coordinate values")
    try:
        values = np.asarray(ds[dim].values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{label}: {dim}: the coordinate is not numeric") from None
    if values.ndim != 1 or values.size == 0:
        raise InputError(f"{label}: {dim}: the coordinate is empty or not one-dimensional")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{label}: {dim}: the coordinate has missing or non-finite values")
    if np.unique(values).size != values.size:
        raise InputError(f"{label}: {dim}: the coordinate repeats values")
    return values


def _decode_times(xr, ds, tdim, label):
    """The file's times as datetime64[s], strictly increasing."""
    if tdim not in ds.variables:
        raise InputError(f"{label}: {tdim}: the dimension has no coordinate values")
    raw = ds[tdim].variable
    units = raw.attrs.get("units", "")
    if "since" not in str(units):
        raise InputError(f"{label}: {tdim}: cannot read the times: units {units!r} are not '<unit> since <date>'")
    calendar = raw.attrs.get("calendar", "standard")
    why = f"{label}: {tdim}: cannot read the times as UTC dates (units {units!r}, calendar {calendar!r})"
    try:
        with warnings.catch_warnings():  # a calendar numpy cannot hold: refused below, not warned about
            warnings.simplefilter("ignore")
            decoded = xr.decode_cf(xr.Dataset(coords={tdim: raw}))[tdim].values
    except (ValueError, TypeError, OverflowError, OSError):
        raise InputError(why) from None
    if decoded.dtype.kind != "M":
        raise InputError(why)
    times = decoded.astype("datetime64[s]")
    if np.any(np.isnat(times)):
        raise InputError(f"{label}: {tdim}: the times have missing values")
    if times.ndim != 1 or times.size == 0:
        raise InputError(f"{label}: {tdim}: the file has no times")
    if np.any(np.diff(times) <= np.timedelta64(0, "s")):
        raise InputError(f"{label}: {tdim}: the times are not strictly increasing")
    return times


def _levels_pa(ds, ldim, label):
    values = _coordinate(ds, ldim, label)
    units = str(ds[ldim].attrs.get("units", "hPa"))  # ERA5 writes hPa (new) or millibars (old)
    scale = _LEVEL_UNITS_PA.get(units.strip().lower())
    if scale is None:
        raise InputError(f"{label}: {ldim}: unknown pressure units {units!r} (expected hPa, millibars or Pa)")
    pressure_pa = values * scale
    if np.any(pressure_pa <= 0.0):
        raise InputError(f"{label}: {ldim}: pressures must be positive")
    return pressure_pa


def _bracket(offsets, lo, hi, tol):
    """Positions (i0, i1) of ascending ``offsets`` that span [lo, hi]: rounded outward to
    the grid, then one more grid point each side where there is one."""
    below = np.flatnonzero(offsets <= lo + tol)
    above = np.flatnonzero(offsets >= hi - tol)
    i0 = below[-1] if below.size else 0
    i1 = above[0] if above.size else offsets.size - 1
    return max(int(i0) - 1, 0), min(int(i1) + 1, offsets.size - 1)


def _box_axis(offsets_deg, half_deg, label, dim, coordinate_deg, station_deg):
    """File indices (ascending offset) and offsets [deg] of the grid points within
    +-half_deg of the station, in the gap-free stretch of the grid that holds it."""
    order = np.argsort(offsets_deg, kind="stable")
    off = offsets_deg[order]
    tol = 1e-9
    span = f"{dim}: the file covers {np.min(coordinate_deg):g} .. {np.max(coordinate_deg):g}"
    p = int(np.searchsorted(off, tol, side="right")) - 1  # last grid point at or before the station
    if p < 0 or (p == off.size - 1 and off[p] < -tol):
        raise InputError(f"{label}: {span}, not the station's {station_deg:g}")
    first = last = p
    if off.size > 1:
        gaps = np.diff(off)
        broken = gaps > _GAP_FACTOR * np.median(gaps)
        if off[p] < -tol and broken[p]:
            raise InputError(f"{label}: {span} with a gap at the station's {station_deg:g}")
        while first > 0 and not broken[first - 1]:
            first -= 1
        while last < off.size - 1 and not broken[last]:
            last += 1
    i0, i1 = _bracket(off[first : last + 1], -half_deg, half_deg, tol)
    keep = slice(first + i0, first + i1 + 1)
    return order[keep], off[keep]


def _choose_levels(read_z, pressure_pa, lat_pick, lon_pick, station_cell, altitude_min_m, altitude_max_m, label, ldim):
    """File indices of the levels (ascending altitude) that span the band everywhere in
    the box plus one each side, and their altitudes (T, L, NX, NY) [m].

    ``read_z(levels, rows, columns)`` reads the geometric altitude of those file indices.
    The station's column (every level, a few hundred values) makes the first choice; the
    box's altitudes then add a level wherever the band leaves it uncovered somewhere.
    """
    by_altitude = np.argsort(-pressure_pa, kind="stable")
    sorted_pa = pressure_pa[by_altitude]
    column_m = read_z(by_altitude, np.array([station_cell[0]]), np.array([station_cell[1]]))
    k0, k1 = _level_range(column_m, 0, altitude_min_m, altitude_max_m, label, ldim, sorted_pa)
    while True:
        altitude_m = read_z(by_altitude[k0 : k1 + 1], lat_pick, lon_pick)
        n0, n1 = _level_range(altitude_m, k0, altitude_min_m, altitude_max_m, label, ldim, sorted_pa)
        if n0 >= k0 and n1 <= k1:  # the box needs no level beyond those read
            altitude_m = altitude_m[:, n0 - k0 : n1 - k0 + 1]
            break
        k0, k1 = min(n0, k0), max(n1, k1)
    if np.any(np.diff(altitude_m, axis=1) <= 0.0):
        raise InputError(f"{label}: z: the geopotential does not increase upward through the levels")
    return by_altitude[n0 : n1 + 1], altitude_m


def _level_range(altitude_m, k_first, altitude_min_m, altitude_max_m, label, ldim, pressure_pa):
    """Ascending-altitude level positions (k0, k1) that span the band at every hour and cell
    of ``altitude_m`` (T, L, ...), whose level 0 is position ``k_first``, plus one level each
    side; a position outside the given levels means: read that level too."""
    n_file = pressure_pa.size
    axes = tuple(a for a in range(altitude_m.ndim) if a != 1)
    below = np.flatnonzero(np.max(altitude_m, axis=axes) <= altitude_min_m) + k_first
    above = np.flatnonzero(np.min(altitude_m, axis=axes) >= altitude_max_m) + k_first
    k_last = k_first + altitude_m.shape[1] - 1
    if (not below.size and k_first == 0) or (not above.size and k_last == n_file - 1):
        lo, hi = np.min(altitude_m), np.max(altitude_m)
        raise InputError(
            f"{label}: {ldim}: the levels {pressure_pa[k_first] / 100:g} .. {pressure_pa[k_last] / 100:g} hPa "
            f"lie at {lo / 1e3:.1f} .. {hi / 1e3:.1f} km, not everywhere below {altitude_min_m / 1e3:g} km "
            f"and above {altitude_max_m / 1e3:g} km"
        )
    k0 = below[-1] - 1 if below.size else k_first - 1
    k1 = above[0] + 1 if above.size else k_last + 1
    return max(int(k0), 0), min(int(k1), n_file - 1)


def _runs(indices):
    """Split file indices into runs of consecutive ones: (slice, reversed) per run."""
    runs = []
    i = 0
    while i < len(indices):
        j = i + 1
        step = int(indices[j] - indices[i]) if j < len(indices) else 1
        while j < len(indices) and abs(step) == 1 and indices[j] - indices[j - 1] == step:
            j += 1
        a, b = int(indices[i]), int(indices[j - 1])
        runs.append((slice(min(a, b), max(a, b) + 1), b < a))
        i = j
    return runs


def _read(label, name, var, dims, extra, picks):
    """Values of ``var`` at the outer product of per-axis file indices ``picks`` (in the
    order of ``dims``), as float64 in that order; only those hyperslabs are read."""
    runs = [_runs(p) for p in picks]

    def block(key):
        selection = dict(extra)
        selection.update({d: run for d, (run, _) in zip(dims, key)})
        values = var.isel(selection).transpose(*dims).values
        flipped = tuple(axis for axis, (_, rev) in enumerate(key) if rev)
        return np.flip(values, flipped) if flipped else values

    def assemble(axis, key):
        if axis == len(dims):
            return block(key)
        return np.concatenate([assemble(axis + 1, (*key, run)) for run in runs[axis]], axis=axis)

    try:
        values = np.asarray(assemble(0, ()), dtype=np.float64)
    except (OSError, RuntimeError, ValueError, IndexError) as exc:
        raise InputError(f"{label}: {name}: cannot read: {_first_line(exc)}") from None
    missing = int(np.count_nonzero(~np.isfinite(values)))
    if missing:
        raise InputError(f"{label}: {name}: {missing} of {values.size} values the plan needs are missing")
    return values


def _iso(t):
    return str(np.datetime64(t, "s")) + "Z"


def _first_line(exc):
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]

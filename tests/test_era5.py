"""ERA5 pressure-level reader: layout, frame, hours, longitudes, laziness and bad input.

The files are written here in ERA5's layouts: new CDS downloads (NetCDF4, ``valid_time``,
``pressure_level`` in hPa, a scalar ``number`` and an ``expver`` string per time) and old
ones (NetCDF3, ``time`` in hours since 1900, ``level`` in millibars, int16 packed with
scale_factor/add_offset); latitude north to south as ERA5 writes it. The winds and the
geopotential are closed-form functions of hour, pressure, latitude and longitude, so every
value read back is checked against the function at its own grid point.
"""

import math
import sys
from datetime import UTC, datetime, timedelta, timezone

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
netCDF4 = pytest.importorskip("netCDF4")

from xarray.backends import netCDF4_  # noqa: E402

from aether_fdm.errors import InputError  # noqa: E402
from aether_fdm.physics.atmosphere import pressure_pa  # noqa: E402
from aether_fdm.winds.era5 import MEAN_EARTH_RADIUS_M, Era5Cut, geometric_altitude_m, read_era5  # noqa: E402

G0 = 9.80665  # standard gravity [m/s^2]
R0 = 6356766.0  # US76 Earth radius [m]
FILE_START = np.datetime64("2024-01-01T00:00:00", "s")
LEVELS_HPA = [1000.0, 500.0, 150.0, 125.0, 100.0, 70.0, 50.0, 30.0, 20.0, 10.0]  # a subset of ERA5's 37
STATION = (45.0, 0.0)


def us76_altitude_m(p_hpa):
    """Geometric altitude [m] of a pressure [hPa] in the US Standard Atmosphere."""
    h = np.linspace(0.0, 50000.0, 50001)
    return np.interp(-np.log(np.asarray(p_hpa) * 100.0), -np.log(pressure_pa(h)), h)


def fields(hours, p_hpa, lat_deg, lon_deg, z_per_deg_m=20.0):
    """u, v [m/s] and z [m^2/s^2] of the synthetic atmosphere (arguments broadcast).

    u grows with latitude and v with longitude, so a swapped pair or axis shows; z is the
    US76 geopotential of the level, tilted by ``z_per_deg_m`` per degree north and 5 m/h.
    """
    lon_w = (np.asarray(lon_deg) + 180.0) % 360.0 - 180.0
    u = 5.0 + 0.1 * hours + 0.02 * p_hpa + 0.3 * (lat_deg - 45.0)
    v = -3.0 + 0.05 * hours - 0.01 * p_hpa + 0.2 * lon_w
    h = us76_altitude_m(p_hpa)
    z = G0 * (R0 * h / (R0 + h) + z_per_deg_m * (lat_deg - 45.0) + 5.0 * hours)
    return u, v, z


def era5_dataset(
    naming="new",
    lat=None,
    lon=None,
    levels_hpa=LEVELS_HPA,
    hours=48,
    z_per_deg_m=20.0,
    variables=("u", "v", "z"),
):
    """A Dataset in ERA5's layout: (time, level, latitude, longitude), latitude descending."""
    lat = np.arange(50.0, 39.99, -0.25) if lat is None else np.asarray(lat, dtype=float)
    lon = np.arange(-5.0, 5.001, 0.25) if lon is None else np.asarray(lon, dtype=float)
    p = np.asarray(levels_hpa, dtype=float)
    t_h = np.arange(hours, dtype=float)
    u, v, z = fields(
        t_h[:, None, None, None],
        p[None, :, None, None],
        lat[None, None, :, None],
        lon[None, None, None, :],
        z_per_deg_m,
    )
    shape = (t_h.size, p.size, lat.size, lon.size)
    data = {"u": u, "v": v, "z": z}
    attrs = {
        "u": {"units": "m s**-1", "long_name": "U component of wind"},
        "v": {"units": "m s**-1", "long_name": "V component of wind"},
        "z": {"units": "m**2 s**-2", "long_name": "Geopotential"},
    }
    times = FILE_START + np.arange(hours) * np.timedelta64(1, "h")
    if naming == "new":
        dims = ("valid_time", "pressure_level", "latitude", "longitude")
        coords = {
            "valid_time": times.astype("datetime64[ns]"),
            "pressure_level": ("pressure_level", p, {"units": "hPa"}),
            "latitude": ("latitude", lat, {"units": "degrees_north"}),
            "longitude": ("longitude", lon, {"units": "degrees_east"}),
            "number": 0,
            "expver": ("valid_time", np.array(["0001"] * hours)),
        }
    else:
        dims = ("time", "level", "latitude", "longitude")
        coords = {
            "time": times.astype("datetime64[ns]"),
            "level": ("level", p.astype(np.int32), {"units": "millibars"}),
            "latitude": ("latitude", lat.astype(np.float32), {"units": "degrees_north"}),
            "longitude": ("longitude", lon.astype(np.float32), {"units": "degrees_east"}),
        }
    data_vars = {name: (dims, np.broadcast_to(data[name], shape).astype(np.float32), attrs[name]) for name in variables}
    return xr.Dataset(data_vars, coords=coords)


def write_new(ds, path):
    """NetCDF4, compressed, int64 seconds since 1970: as the CDS writes since 2024."""
    encoding = {name: {"zlib": True, "complevel": 1} for name in ds.data_vars}
    encoding["valid_time"] = {"units": "seconds since 1970-01-01", "calendar": "proleptic_gregorian", "dtype": "int64"}
    ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)
    return path


def int16_packing(values):
    """scale_factor and add_offset as old CDS files pack a variable into int16."""
    lo, hi = float(np.min(values)), float(np.max(values))
    return (hi - lo) / (2**16 - 2), 0.5 * (hi + lo)


def write_old(ds, path):
    """NetCDF3 64-bit offset, int16 packed, int32 hours since 1900: as the old CDS wrote."""
    encoding = {"time": {"units": "hours since 1900-01-01 00:00:00.0", "calendar": "gregorian", "dtype": "int32"}}
    for name in ds.data_vars:
        scale, offset = int16_packing(ds[name].values)
        encoding[name] = {
            "dtype": "int16",
            "scale_factor": scale,
            "add_offset": offset,
            "_FillValue": np.int16(-32767),
            "missing_value": np.int16(-32767),
        }
    ds.to_netcdf(path, engine="netcdf4", format="NETCDF3_64BIT", encoding=encoding)
    return path


def expected(cut, z_per_deg_m=20.0):
    """u, v, z of the synthetic atmosphere at the cut's grid points, shaped (T, L, NX, NY)."""
    hours = (cut.start_utc - FILE_START) / np.timedelta64(1, "h") + cut.time_h
    values = fields(
        hours[:, None, None, None],
        cut.pressure_pa[None, :, None, None] / 100.0,
        cut.latitude_deg[None, None, :, None],
        cut.longitude_deg[None, None, None, :],
        z_per_deg_m,
    )
    return tuple(np.broadcast_to(value, cut.east_mps.shape) for value in values)


@pytest.fixture
def new_file(tmp_path):
    return write_new(era5_dataset("new"), tmp_path / "era5_new.nc")


@pytest.fixture
def old_file(tmp_path):
    return write_old(era5_dataset("old", levels_hpa=sorted(LEVELS_HPA)), tmp_path / "era5_old.nc")


@pytest.fixture
def backend_reads(monkeypatch):
    """Every array xarray's netCDF4 backend hands out: (variable, shape)."""
    reads = []
    getitem = netCDF4_.NetCDF4ArrayWrapper._getitem

    def spy(self, key):
        values = getitem(self, key)
        reads.append((self.variable_name, np.shape(values)))
        return values

    monkeypatch.setattr(netCDF4_.NetCDF4ArrayWrapper, "_getitem", spy)
    return reads


# --- values, frame and axes -----------------------------------------------------------------------


def test_new_layout_reads_back_what_was_written_in_the_planners_frame(new_file):
    cut = read_era5(new_file, *STATION, start_utc=datetime(2024, 1, 1, 6, tzinfo=UTC), duration_h=12.0)
    assert isinstance(cut, Era5Cut) and cut.path == str(new_file)
    u, v, z = expected(cut)
    np.testing.assert_allclose(cut.east_mps, u, atol=1e-5)  # u is toward east
    np.testing.assert_allclose(cut.north_mps, v, atol=1e-5)  # v is toward north
    np.testing.assert_allclose(cut.altitude_m, geometric_altitude_m(z), atol=0.05)
    # Latitude rows become ascending north offsets, R * (lat - lat0), though the file runs north to south.
    assert np.all(np.diff(cut.latitude_deg) > 0) and np.all(np.diff(cut.north_m) > 0)
    np.testing.assert_allclose(cut.north_m, MEAN_EARTH_RADIUS_M * np.radians(cut.latitude_deg - 45.0))
    np.testing.assert_allclose(
        cut.east_m, MEAN_EARTH_RADIUS_M * math.cos(math.radians(45.0)) * np.radians(cut.longitude_deg)
    )
    # Levels ascend in altitude: pressure falls along the level axis, altitude rises in every column.
    assert np.all(np.diff(cut.pressure_pa) < 0) and np.all(np.diff(cut.altitude_m, axis=1) > 0)
    for name in ("time_h", "north_m", "east_m", "pressure_pa", "altitude_m", "north_mps", "east_mps"):
        assert getattr(cut, name).dtype == np.float64
    assert cut.altitude_m.shape == cut.north_mps.shape == cut.east_mps.shape
    assert cut.altitude_m.shape == (cut.time_h.size, cut.pressure_pa.size, cut.north_m.size, cut.east_m.size)
    with pytest.raises(ValueError):
        cut.east_mps[0, 0, 0, 0] = 0.0  # the result is frozen, arrays included


def test_a_northward_wind_is_north_and_an_eastward_wind_is_east(tmp_path):
    ds = era5_dataset("new", hours=6)
    ds["u"][:] = 0.0
    ds["v"][:] = 7.0  # air moving toward north
    cut = read_era5(write_new(ds, tmp_path / "north.nc"), *STATION, duration_h=3.0, half_width_m=100e3)
    assert np.all(cut.north_mps == 7.0) and np.all(cut.east_mps == 0.0)


def test_the_cut_is_the_box_the_levels_and_the_hours_with_one_point_of_margin(new_file):
    cut = read_era5(
        new_file, *STATION, start_utc=np.datetime64("2024-01-01T06:00"), duration_h=12.0, half_width_m=200e3
    )
    # 200 km north is 1.80 deg: rounded out to 2.00 on the 0.25 deg grid, then one row more.
    np.testing.assert_allclose(cut.latitude_deg[[0, -1]], [42.75, 47.25])
    # 200 km east at 45 N is 2.54 deg: rounded out to 2.75, then one column more.
    np.testing.assert_allclose(cut.longitude_deg[[0, -1]], [-3.0, 3.0])
    # 18 km lies between 100 hPa (16.2 km) and 70 hPa (18.5 km); 22 km between 50 (20.6) and 30 hPa (23.9):
    # the levels spanning the band are 100 .. 30 hPa, plus 125 and 20 hPa.
    np.testing.assert_allclose(cut.pressure_pa, [12500.0, 10000.0, 7000.0, 5000.0, 3000.0, 2000.0])
    assert np.all(cut.altitude_m[:, 1] <= 18000.0) and np.all(cut.altitude_m[:, -2] >= 22000.0)
    assert cut.half_width_m == 200e3


def test_old_netcdf3_int16_packed_file_reads_as_the_new_one(old_file, new_file):
    raw = netCDF4.Dataset(old_file)
    try:
        assert raw.file_format == "NETCDF3_64BIT_OFFSET" and raw["u"].dtype == np.int16
        raw.set_auto_maskandscale(False)
        assert "scale_factor" in raw["z"].ncattrs() and raw["level"].units == "millibars"
    finally:
        raw.close()
    start = datetime(2024, 1, 1, 6, tzinfo=UTC)
    old = read_era5(old_file, *STATION, start_utc=start, duration_h=12.0)
    new = read_era5(new_file, *STATION, start_utc=start, duration_h=12.0)
    u, v, z = expected(old)
    ds = era5_dataset("old", levels_hpa=sorted(LEVELS_HPA))
    half_step = {name: 0.5 * int16_packing(ds[name].values)[0] + 1e-4 for name in ("u", "v", "z")}
    np.testing.assert_allclose(old.east_mps, u, atol=half_step["u"])
    np.testing.assert_allclose(old.north_mps, v, atol=half_step["v"])
    np.testing.assert_allclose(old.altitude_m, geometric_altitude_m(z), atol=half_step["z"] / G0 * 1.01 + 0.05)
    for name in ("time_h", "north_m", "east_m", "pressure_pa", "latitude_deg", "longitude_deg"):
        np.testing.assert_allclose(getattr(old, name), getattr(new, name), err_msg=name)
    assert old.start_utc == new.start_utc


def test_geometric_altitude_from_geopotential_by_hand():
    # z = g0 * 20000 m^2/s^2 is a geopotential height of 20 000 m; h = r0 H / (r0 - H)
    # = 6356766 * 20000 / 6336766 = 20063.124 m.
    assert geometric_altitude_m(9.80665 * 20000.0) == pytest.approx(20063.1237, abs=1e-3)
    assert geometric_altitude_m(0.0) == 0.0
    # The inverse of the US76 relation H = r0 h / (r0 + h).
    h = np.array([18000.0, 20000.0, 22000.0])
    np.testing.assert_allclose(geometric_altitude_m(G0 * R0 * h / (R0 + h)), h)


def test_altitudes_of_the_cut_come_from_its_own_geopotential(tmp_path):
    ds = era5_dataset("new", hours=4, levels_hpa=[125.0, 100.0, 70.0, 50.0, 30.0, 20.0])
    ds["z"][:] = G0 * 20000.0
    ds["z"][:, 0] = G0 * 10000.0
    ds["z"][:, 1] = G0 * 15000.0
    ds["z"][:, 3] = G0 * 21000.0
    ds["z"][:, 4] = G0 * 25000.0
    ds["z"][:, 5] = G0 * 30000.0
    cut = read_era5(write_new(ds, tmp_path / "z.nc"), *STATION, duration_h=2.0, half_width_m=50e3)
    by_hand = [R0 * H / (R0 - H) for H in (10000.0, 15000.0, 20000.0, 21000.0, 25000.0, 30000.0)]
    np.testing.assert_allclose(cut.altitude_m[0, :, 0, 0], by_hand, atol=0.01)


# --- hours ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "start",
    [
        datetime(2024, 1, 1, 6, tzinfo=UTC),
        datetime(2024, 1, 1, 8, tzinfo=timezone(timedelta(hours=2))),  # the same instant in UTC+2
        np.datetime64("2024-01-01T06:00:00"),
    ],
)
def test_hours_of_the_plan_with_one_hour_each_side(new_file, start):
    cut = read_era5(new_file, *STATION, start_utc=start, duration_h=12.0, half_width_m=100e3)
    assert cut.start_utc == np.datetime64("2024-01-01T06:00:00", "s")
    assert cut.start_utc.dtype == np.dtype("datetime64[s]")
    np.testing.assert_array_equal(cut.time_h, np.arange(-1.0, 14.0))


def test_start_between_hours_brackets_the_plan_then_adds_one_hour(new_file):
    cut = read_era5(new_file, *STATION, start_utc=datetime(2024, 1, 1, 6, 30, tzinfo=UTC), duration_h=12.0)
    np.testing.assert_array_equal(cut.time_h, np.arange(-1.5, 14.0))  # 05:00 .. 20:00


def test_no_start_means_the_first_hour_and_no_hour_before(new_file):
    cut = read_era5(new_file, *STATION, duration_h=24.0, half_width_m=100e3)
    assert cut.start_utc == FILE_START
    np.testing.assert_array_equal(cut.time_h, np.arange(0.0, 26.0))


def test_plan_ending_on_the_last_hour_has_no_hour_after(new_file):
    cut = read_era5(new_file, *STATION, start_utc=np.datetime64("2024-01-02T00:00"), duration_h=23.0)
    np.testing.assert_array_equal(cut.time_h, np.arange(-1.0, 24.0))


# --- longitudes, regions --------------------------------------------------------------------------


@pytest.mark.parametrize("station_lon", [1.0, 361.0, -359.0])
def test_station_longitude_in_any_convention_on_a_minus180_180_file(new_file, station_lon):
    reference = read_era5(new_file, 45.0, 1.0, duration_h=3.0, half_width_m=150e3)
    cut = read_era5(new_file, 45.0, station_lon, duration_h=3.0, half_width_m=150e3)
    np.testing.assert_allclose(cut.east_m, reference.east_m, atol=1e-6)
    np.testing.assert_array_equal(cut.east_mps, reference.east_mps)
    np.testing.assert_array_equal(cut.north_mps, reference.north_mps)
    np.testing.assert_allclose(cut.longitude_deg - station_lon, reference.longitude_deg - 1.0, atol=1e-9)


@pytest.mark.parametrize(
    "station_lon, first, last, reads",
    [
        (0.0, -4.0, 4.0, 2),
        (0.5, -4.0, 5.0, 2),
        (-0.5, -5.0, 4.0, 2),
        (359.5, 355.0, 364.0, 2),
        (180.0, 176.0, 184.0, 1),
    ],
)
def test_a_0_360_global_file_is_read_across_its_seam(tmp_path, backend_reads, station_lon, first, last, reads):
    ds = era5_dataset("new", lat=np.arange(50.0, 39.9, -1.0), lon=np.arange(0.0, 360.0, 1.0), hours=6)
    path = write_new(ds, tmp_path / "global.nc")
    backend_reads.clear()
    cut = read_era5(path, 45.0, station_lon, duration_h=3.0, half_width_m=200e3)
    # 200 km east at 45 N is 2.54 deg: the columns within it, one beyond it, and one of margin each side,
    # numbered continuously across the seam in the station's convention.
    np.testing.assert_allclose(cut.longitude_deg, np.arange(first, last + 0.5, 1.0))
    assert np.all(np.diff(cut.east_m) > 0)
    u, v, _ = expected(cut)
    np.testing.assert_allclose(cut.east_mps, u, atol=1e-5)
    np.testing.assert_allclose(cut.north_mps, v, atol=1e-5)
    u_reads = [shape for name, shape in backend_reads if name == "u"]
    assert len(u_reads) == reads  # one hyperslab each side of the seam, and only the cut's columns
    assert sum(shape[-1] for shape in u_reads) == cut.east_m.size


def test_a_region_smaller_than_the_box_is_used_and_says_how_far_it_reaches(tmp_path):
    ds = era5_dataset("new", lat=np.arange(46.0, 43.99, -0.25), lon=np.arange(-1.0, 1.001, 0.25), hours=6)
    cut = read_era5(write_new(ds, tmp_path / "small.nc"), *STATION, duration_h=3.0, half_width_m=400e3)
    np.testing.assert_allclose(cut.latitude_deg[[0, -1]], [44.0, 46.0])
    np.testing.assert_allclose(cut.longitude_deg[[0, -1]], [-1.0, 1.0])
    east_reach_m = MEAN_EARTH_RADIUS_M * math.cos(math.radians(45.0)) * math.radians(1.0)  # 78.6 km
    assert cut.half_width_m == pytest.approx(east_reach_m)


def test_ascending_latitudes_give_the_same_cut(tmp_path, new_file):
    ds = era5_dataset("new", hours=6)
    flipped = write_new(ds.isel(latitude=slice(None, None, -1)), tmp_path / "south_to_north.nc")
    with xr.open_dataset(flipped) as check:
        assert np.all(np.diff(check["latitude"].values) > 0)
    a = read_era5(flipped, *STATION, duration_h=3.0, half_width_m=150e3)
    b = read_era5(new_file, *STATION, duration_h=3.0, half_width_m=150e3)
    for name in ("north_m", "latitude_deg", "altitude_m", "north_mps", "east_mps"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_a_station_on_the_edge_of_the_region_covers_no_half_width(new_file):
    cut = read_era5(new_file, 50.0, 0.0, duration_h=3.0, half_width_m=100e3)
    assert cut.north_m[-1] == 0.0 and cut.north_m[0] < -100e3
    assert cut.half_width_m == 0.0


def test_a_station_off_the_grid_centre_is_still_bracketed(new_file):
    cut = read_era5(new_file, 45.1, 0.3, duration_h=3.0, half_width_m=100e3)
    assert cut.north_m[0] < -100e3 and cut.north_m[-1] > 100e3
    assert cut.east_m[0] < -100e3 and cut.east_m[-1] > 100e3
    u, v, _ = expected(cut)
    np.testing.assert_allclose(cut.east_mps, u, atol=1e-5)


# --- levels ---------------------------------------------------------------------------------------


def test_levels_are_added_where_the_box_leaves_the_band_uncovered(tmp_path):
    # 400 m of geopotential per degree north: 100 hPa (16.2 km at the station) climbs above 17 km
    # within 2 deg, so the box needs 125 hPa below the band, and 150 hPa as its margin.
    ds = era5_dataset("new", hours=6, z_per_deg_m=400.0)
    path = write_new(ds, tmp_path / "tilted.nc")
    column = read_era5(path, *STATION, duration_h=3.0, altitude_min_m=17000.0, half_width_m=10e3)
    np.testing.assert_allclose(column.pressure_pa[:2], [12500.0, 10000.0])
    cut = read_era5(path, *STATION, duration_h=3.0, altitude_min_m=17000.0, half_width_m=200e3)
    np.testing.assert_allclose(cut.pressure_pa[:3], [15000.0, 12500.0, 10000.0])
    assert np.all(cut.altitude_m[:, 1] <= 17000.0) and np.all(cut.altitude_m[:, -2] >= 22000.0)
    _, _, z = expected(cut, z_per_deg_m=400.0)
    np.testing.assert_allclose(cut.altitude_m, geometric_altitude_m(z), atol=0.05)


def test_a_band_reaching_the_files_top_level_needs_no_level_beyond(tmp_path):
    ds = era5_dataset("new", hours=4, levels_hpa=[150.0, 125.0, 100.0, 70.0, 50.0, 30.0])
    cut = read_era5(write_new(ds, tmp_path / "top.nc"), *STATION, duration_h=2.0, half_width_m=50e3)
    np.testing.assert_allclose(cut.pressure_pa, [12500.0, 10000.0, 7000.0, 5000.0, 3000.0])


def test_length_one_extra_dimensions_are_dropped(tmp_path):
    ds = era5_dataset("new", hours=4).drop_vars(["number", "expver"])
    ds = ds.expand_dims(number=[0]).expand_dims(expver=["0001"], axis=2)
    assert ds["u"].dims == ("number", "valid_time", "expver", "pressure_level", "latitude", "longitude")
    cut = read_era5(write_new(ds, tmp_path / "extra.nc"), *STATION, duration_h=2.0, half_width_m=50e3)
    u, v, _ = expected(cut)
    np.testing.assert_allclose(cut.east_mps, u, atol=1e-5)
    np.testing.assert_allclose(cut.north_mps, v, atol=1e-5)


def test_extra_variables_are_ignored(tmp_path):
    ds = era5_dataset("new", hours=4)
    ds["t"] = ds["u"] * 0.0 + 216.65
    ds["q"] = ds["u"] * 0.0
    cut = read_era5(write_new(ds, tmp_path / "more.nc"), *STATION, duration_h=2.0, half_width_m=50e3)
    np.testing.assert_allclose(cut.east_mps, expected(cut)[0], atol=1e-5)


# --- laziness -------------------------------------------------------------------------------------


def test_only_the_cut_is_read_from_disk(new_file, backend_reads):
    backend_reads.clear()
    cut = read_era5(
        new_file, *STATION, start_utc=np.datetime64("2024-01-01T06:00"), duration_h=12.0, half_width_m=200e3
    )
    shape = cut.east_mps.shape
    assert shape == (15, 6, 19, 25)
    reads = {}
    for name, got in backend_reads:
        reads.setdefault(name, []).append(got)
    # The winds: one hyperslab each, exactly the cut.
    assert reads["u"] == [shape] and reads["v"] == [shape]
    # The geopotential: the station's column at all 10 levels (to choose the levels), then the cut.
    assert reads["z"] == [(15, 10, 1, 1), shape]
    # Besides them only 1-D coordinates were read (xarray reads them on opening).
    assert all(len(s) <= 1 and math.prod(s) <= 48 for name in set(reads) - set("uvz") for s in reads[name])
    full = 48 * 10 * 41 * 41
    read_values = sum(math.prod(s) for name in "uvz" for s in reads[name])
    assert read_values < 0.07 * 3 * full  # 6 % of the file's values


# --- bad input: each one line naming the file and the field ---------------------------------------


def refused(path, *args, **kwargs):
    with pytest.raises(InputError) as info:
        read_era5(path, *args, **kwargs)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


def test_missing_file(tmp_path):
    assert "no such ERA5 file" in refused(tmp_path / "absent.nc", *STATION)


def test_a_folder_is_not_a_file(tmp_path):
    assert "not a file" in refused(tmp_path, *STATION)


@pytest.mark.parametrize(
    "content, why",
    [
        (b"", "empty file"),
        (b"time,u,v\n2024-01-01T00:00,1.0,2.0\n", "not a NetCDF file"),
        (b"ERA5 winds, see attached\n", "not a NetCDF file"),
        (b"GRIB\x00\x00\x00\x02", "GRIB"),
    ],
)
def test_files_that_are_not_netcdf(tmp_path, content, why):
    path = tmp_path / "winds.nc"
    path.write_bytes(content)
    assert why in refused(path, *STATION)


@pytest.mark.parametrize("writer, keep", [(write_new, 0.3), (write_new, 0.9), (write_old, 0.3), (write_old, 0.9)])
def test_truncated_file(tmp_path, writer, keep):
    path = writer(era5_dataset("new" if writer is write_new else "old"), tmp_path / "whole.nc")
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    # HDF5 notices; NetCDF3 reads past its end as fill values: refused as missing values or bad times.
    message = refused(path, *STATION, duration_h=3.0)
    assert "cannot" in message or "missing" in message or "times" in message


@pytest.mark.parametrize("missing", ["u", "v", "z"])
def test_a_variable_is_missing(tmp_path, missing):
    ds = era5_dataset("new", hours=4, variables=tuple(n for n in ("u", "v", "z") if n != missing))
    message = refused(write_new(ds, tmp_path / "partial.nc"), *STATION)
    assert f": {missing}: no variable '{missing}'" in message


def test_a_single_level_file_is_refused(tmp_path):
    ds = era5_dataset("new", hours=4).isel(pressure_level=0)
    assert "no level dimension" in refused(write_new(ds, tmp_path / "single.nc"), *STATION)


@pytest.mark.parametrize(
    "levels, band",
    [
        ([70.0, 50.0], (18000.0, 22000.0)),  # 18.5 .. 20.6 km: the band reaches out of both ends
        ([100.0, 70.0, 50.0], (18000.0, 22000.0)),  # nothing above 22 km
        ([1000.0, 500.0, 150.0], (18000.0, 22000.0)),  # all of it below the band
    ],
)
def test_levels_that_do_not_cover_the_band(tmp_path, levels, band):
    ds = era5_dataset("new", hours=4, levels_hpa=levels)
    path = write_new(ds, tmp_path / "levels.nc")
    message = refused(path, *STATION, duration_h=2.0, altitude_min_m=band[0], altitude_max_m=band[1])
    assert ": pressure_level: the levels" in message and "18 km" in message


@pytest.mark.parametrize(
    "station, field",
    [((52.0, 0.0), "latitude"), ((30.0, 0.0), "latitude"), ((45.0, 8.0), "longitude"), ((45.0, 180.0), "longitude")],
)
def test_a_region_without_the_station(new_file, station, field):
    message = refused(new_file, *station)
    assert f": {field}: the file covers" in message


def test_a_station_in_the_gap_of_a_region(tmp_path):
    ds = era5_dataset("new", hours=4, lon=np.concatenate([np.arange(-5.0, -0.9, 0.25), np.arange(1.0, 5.01, 0.25)]))
    assert "gap" in refused(write_new(ds, tmp_path / "gap.nc"), 45.0, 0.0)


@pytest.mark.parametrize(
    "start, duration_h",
    [
        (datetime(2023, 12, 31, 23, tzinfo=UTC), 3.0),  # starts an hour before the file
        (datetime(2024, 1, 2, 12, tzinfo=UTC), 24.0),  # ends 12 h after it
        (None, 48.0),  # 0 .. 48 h needs 49 hours; the file has 48
    ],
)
def test_a_period_without_the_plan(new_file, start, duration_h):
    message = refused(new_file, *STATION, start_utc=start, duration_h=duration_h)
    assert ": valid_time: the file covers 2024-01-01T00:00:00Z .. 2024-01-02T23:00:00Z, not the plan" in message


@pytest.mark.parametrize(
    "attrs",
    [
        {"units": "hours since garbage"},
        {"units": "fortnights since 1900-01-01"},
        {"units": "hours since 1900-01-01", "calendar": "360_day"},
        {},
    ],
)
def test_unreadable_times(tmp_path, attrs):
    path = tmp_path / "times.nc"
    write_old(era5_dataset("old", hours=4), path)
    with netCDF4.Dataset(path, "a") as nc:
        time = nc["time"]
        for name in time.ncattrs():
            time.delncattr(name)
        for name, value in attrs.items():
            time.setncattr(name, value)
    assert ": time: cannot read the times" in refused(path, *STATION, duration_h=2.0)


def test_times_not_increasing(tmp_path):
    path = tmp_path / "times.nc"
    write_old(era5_dataset("old", hours=4), path)
    with netCDF4.Dataset(path, "a") as nc:
        nc["time"][:] = nc["time"][:][::-1]
    assert ": time: the times are not strictly increasing" in refused(path, *STATION, duration_h=2.0)


def test_missing_values_in_the_cut(tmp_path):
    ds = era5_dataset("new", hours=4)
    ds["v"][1, 6, 20, 20] = np.nan  # 50 hPa over the station
    assert ": v: 1 of" in refused(write_new(ds, tmp_path / "nan.nc"), *STATION, duration_h=2.0)


def test_geopotential_that_does_not_increase_upward(tmp_path):
    ds = era5_dataset("new", hours=4, levels_hpa=[150.0, 125.0, 100.0, 70.0, 50.0, 30.0, 20.0])
    ds["z"][:, 4] = ds["z"][:, 3] - 1.0  # 50 hPa just below 70 hPa
    assert ": z: the geopotential does not increase upward" in refused(
        write_new(ds, tmp_path / "z.nc"), *STATION, duration_h=2.0
    )


def test_an_extra_dimension_longer_than_one(tmp_path):
    ds = era5_dataset("new", hours=4).drop_vars(["expver"])
    ds = xr.concat([ds, ds], dim="expver").assign_coords(expver=["0001", "0005"])
    assert ": u: dimension 'expver' has 2 entries" in refused(write_new(ds, tmp_path / "expver.nc"), *STATION)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"duration_h": 0.0}, "duration_h"),
        ({"duration_h": float("nan")}, "duration_h"),
        ({"half_width_m": -1.0}, "half_width_m"),
        ({"altitude_min_m": 22000.0, "altitude_max_m": 18000.0}, "altitude_min_m"),
        ({"start_utc": datetime(2024, 1, 1, 6)}, "start_utc"),  # naive: which zone?
        ({"start_utc": "2024-01-01T06:00"}, "start_utc"),
        ({"start_utc": np.datetime64("NaT")}, "start_utc"),
    ],
)
def test_bad_request(new_file, kwargs, field):
    assert f": {field}:" in refused(new_file, *STATION, **kwargs)


@pytest.mark.parametrize("station, field", [((91.0, 0.0), "latitude_deg"), ((45.0, None), "longitude_deg")])
def test_bad_station(new_file, station, field):
    assert f": {field}:" in refused(new_file, *station)


def test_without_xarray_the_error_says_what_to_install(new_file, monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray now raises ImportError
    assert 'pip install "aether_fdm[era5]"' in refused(new_file, *STATION)


# --- the era5 kind in a scenario ------------------------------------------------------------------


def era5_scenario(tmp_path, extra=""):
    (tmp_path / "winds").mkdir(exist_ok=True)
    write_new(era5_dataset("new"), tmp_path / "winds" / "jan.nc")
    f = tmp_path / "era5.toml"
    f.write_text(
        'base = "zephyr-class"\nname = "era5-test"\n'
        '[wind]\nkind = "era5"\npath = "winds/jan.nc"\n'
        '[station]\nlatitude = { value = 45.0, unit = "deg" }\nlongitude = { value = 0.0, unit = "deg" }\n'
        "[optimizer]\nparticles = 8\niterations = 3\nrefine_rounds = 1\n" + extra
    )
    return f


def test_an_era5_scenario_starts_at_the_files_first_hour_on_the_solar_clock(tmp_path):
    from aether_fdm.io.scenario import load_scenario
    from aether_fdm.physics.solar import equation_of_time_min

    sc = load_scenario(era5_scenario(tmp_path))
    assert sc.wind.kind == "era5" and sc.wind.path.endswith("winds/jan.nc")  # relative to the scenario file
    assert sc.mission.start_utc == "2024-01-01T00:00:00Z"
    # 00:00 UTC on the Greenwich meridian is local mean midnight; apparent time is EoT earlier
    eot_h = equation_of_time_min(1.0) / 60.0
    assert eot_h < 0 and sc.mission.start_time_h == pytest.approx(24.0 + eot_h, abs=1e-3)
    assert sc.sun.day_of_year == 365.0  # still 31 December in apparent solar time
    assert sc.forecast_error_model == "lead-time"  # a forecast, not the truth


def test_an_era5_scenarios_forecast_is_the_files_wind_at_the_station(tmp_path):
    from aether_fdm.io.scenario import load_scenario

    sc = load_scenario(era5_scenario(tmp_path, '[mission]\nstart_utc = "2024-01-01T06:00:00Z"\n'))
    cut = read_era5(tmp_path / "winds" / "jan.nc", 45.0, 0.0, np.datetime64("2024-01-01T06:00:00"), 24.0)
    i, j = int(np.argmin(np.abs(cut.north_m))), int(np.argmin(np.abs(cut.east_m)))
    t0 = int(np.argmin(np.abs(cut.time_h)))
    for z in (18500.0, 20000.0, 21250.0):  # on the 250 m nodes the resampling is the file's own interpolation
        north = np.interp(z, cut.altitude_m[t0, :, i, j], cut.north_mps[t0, :, i, j])
        east = np.interp(z, cut.altitude_m[t0, :, i, j], cut.east_mps[t0, :, i, j])
        got = sc.weather.forecast.velocity_mps(cut.north_m[i], cut.east_m[j], z, sc.mission.start_time_h)
        assert got == pytest.approx((north, east), abs=1e-4)


@pytest.mark.slow
def test_optimize_with_an_era5_wind_end_to_end(tmp_path):
    import json
    import subprocess
    import sys

    out = tmp_path / "plan"
    r = subprocess.run([sys.executable, "-m", "aether_fdm.optimize", "--scenario", str(era5_scenario(tmp_path)),
                        "--hours", "6", "--eval-truths", "2", "--out", str(out), "--no-figures", "--quiet"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    best = json.loads((out / "best.json").read_text())
    assert best["planning"]["wind"]["kind"] == "era5" and best["planning"]["wind"]["path"].endswith("jan.nc")
    assert json.loads((out / "metrics.json").read_text())["truths"]["count"] == 2


@pytest.mark.slow
def test_a_wind_file_without_the_plans_period_is_refused_by_the_command(tmp_path):
    import subprocess
    import sys

    f = era5_scenario(tmp_path, '[mission]\nstart_utc = "2024-03-01T00:00:00Z"\n')
    r = subprocess.run([sys.executable, "-m", "aether_fdm.optimize", "--scenario", str(f), "--out", str(tmp_path / "o"),
                        "--no-figures"], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "jan.nc" in r.stderr and "not the plan" in r.stderr and r.stderr.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_a_wind_file_shorter_than_the_mission_of_days_is_refused(tmp_path, capsys):
    from aether_fdm import simulate
    from aether_fdm.io.cli import run

    out = tmp_path / "o"
    args = ["--controller", "orbit", "--scenario", str(era5_scenario(tmp_path)), "--days", "3", "--out", str(out)]
    assert run(simulate.main, args) == 2  # the file holds 48 h; the mission is 72 h
    err = capsys.readouterr().err
    assert "jan.nc" in err and "not the plan" in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()

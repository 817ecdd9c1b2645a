"""Memory of reading one station's 24 h plan from a month of ERA5, against loading the file.

Writes a synthetic file in ERA5's pressure-level layout: a month of hourly u, v, z on a
10 x 10 deg region at 0.25 deg (41 x 41 cells) and ERA5's 37 pressure levels 1..1000 hPa,
in either of the CDS's formats: NetCDF4 float32 with zlib as the new CDS writes it (one
chunk per hour and level is our assumption of its chunking), or NetCDF3 int16 packed as
the old one did. The values are smooth fields plus noise, so that
compression sees something like real data. The file is written hour by hour with netCDF4
directly, so that writing it does not need it in memory.

Then, each in a fresh interpreter, it measures
- ``cut``: ``read_era5`` for a 24 h plan at the region's centre (+-400 km, 18..22 km);
- ``full``: ``xarray.open_dataset(...).load()`` of the whole file;
- ``open``: opening and closing the file, the libraries' fixed cost in both;
the peak of Python allocations (tracemalloc, which numpy reports to) and the growth of the
peak resident set (VmHWM) over the interpreter after its imports, and the wall time.

Usage: python scripts/era5_memory.py [--format netcdf4|netcdf3] [--days 31] [--dir DIR] [--keep]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ERA5_LEVELS_HPA = [
    1, 2, 3, 5, 7, 10, 20, 30, 50, 70, 100, 125, 150, 175, 200, 225, 250, 300, 350,
    400, 450, 500, 550, 600, 650, 700, 750, 775, 800, 825, 850, 875, 900, 925, 950, 975, 1000,
]  # fmt: skip
LAT_NORTH_DEG, LON_WEST_DEG, SIZE_DEG, STEP_DEG = 40.0, 30.0, 10.0, 0.25  # region 30..40 N, 30..40 E
MONTH_START = np.datetime64("2024-01-01T00:00:00", "s")
G0_MPS2 = 9.80665
SCALE_HEIGHT_M = 7000.0  # z = g0 H, H = -7 km ln(p / 1000 hPa): a rough profile is enough here


def synthetic_hour(hour, lat_deg, lon_deg, p_hpa, rng):
    """u, v, z (L, NX, NY) of one hour: jet-like profiles, travelling waves, noise."""
    p = p_hpa[:, None, None]
    lat = lat_deg[None, :, None]
    lon = lon_deg[None, None, :]
    wave = np.sin(np.radians(20.0 * lon + 30.0 * lat) - 2.0 * np.pi * hour / 96.0)
    jet = np.exp(-(np.log(p / 200.0) ** 2))  # peaks near 200 hPa
    u = 30.0 * jet + 5.0 * wave + rng.normal(0.0, 0.3, (p.size, lat.size, lon.size))
    v = 10.0 * jet * np.cos(np.radians(lon * 10.0)) + 3.0 * wave + rng.normal(0.0, 0.3, u.shape)
    height_m = -SCALE_HEIGHT_M * np.log(p / 1000.0) + 100.0 * wave + 50.0 * (lat - 35.0)
    z = G0_MPS2 * (height_m + rng.normal(0.0, 2.0, u.shape))
    return u, v, z


def write_month(path, fmt, days):
    """An ERA5-layout file of ``days`` days of hourly data, written hour by hour."""
    import netCDF4

    lat = np.arange(LAT_NORTH_DEG, LAT_NORTH_DEG - SIZE_DEG - 1e-9, -STEP_DEG)  # north to south, as ERA5
    lon = np.arange(LON_WEST_DEG, LON_WEST_DEG + SIZE_DEG + 1e-9, STEP_DEG)
    rng = np.random.default_rng(0)
    hours = 24 * days
    if fmt == "netcdf4":
        p_hpa = np.array(ERA5_LEVELS_HPA[::-1], dtype=np.float64)  # new CDS: 1000 .. 1 hPa
        names = ("valid_time", "pressure_level")
    else:
        p_hpa = np.array(ERA5_LEVELS_HPA, dtype=np.float64)  # old CDS: 1 .. 1000 millibars
        names = ("time", "level")
    nc_format = "NETCDF4" if fmt == "netcdf4" else "NETCDF3_64BIT_OFFSET"
    with netCDF4.Dataset(path, "w", format=nc_format) as nc:
        nc.createDimension(names[0], hours)
        nc.createDimension(names[1], p_hpa.size)
        nc.createDimension("latitude", lat.size)
        nc.createDimension("longitude", lon.size)
        if fmt == "netcdf4":
            t = nc.createVariable("valid_time", "i8", (names[0],))
            t.units, t.calendar = "seconds since 1970-01-01", "proleptic_gregorian"
            t[:] = MONTH_START.astype(np.int64) + 3600 * np.arange(hours)
            lev = nc.createVariable("pressure_level", "f8", (names[1],))
            lev.units = "hPa"
        else:
            t = nc.createVariable("time", "i4", (names[0],))
            t.units, t.calendar = "hours since 1900-01-01 00:00:00.0", "gregorian"
            t[:] = (MONTH_START - np.datetime64("1900-01-01T00:00:00", "s")).astype(np.int64) // 3600 + np.arange(hours)
            lev = nc.createVariable("level", "i4", (names[1],))
            lev.units = "millibars"
        lev[:] = p_hpa
        la = nc.createVariable("latitude", "f8" if fmt == "netcdf4" else "f4", ("latitude",))
        la.units, la[:] = "degrees_north", lat
        lo = nc.createVariable("longitude", "f8" if fmt == "netcdf4" else "f4", ("longitude",))
        lo.units, lo[:] = "degrees_east", lon
        dims = (*names, "latitude", "longitude")
        packing = {"u": (0.0025, 20.0), "v": (0.0025, 0.0), "z": (8.0, 2.6e5)}  # int16: -32766 .. 32766
        variables = {}
        for name in ("u", "v", "z"):
            if fmt == "netcdf4":
                # One chunk per hour and level, as a GRIB-to-NetCDF conversion writes fields.
                var = nc.createVariable(name, "f4", dims, zlib=True, complevel=1, chunksizes=(1, 1, lat.size, lon.size))
            else:
                var = nc.createVariable(name, "i2", dims, fill_value=np.int16(-32767))
                var.scale_factor, var.add_offset = packing[name]
                var.missing_value = np.int16(-32767)
            variables[name] = var
        for hour in range(hours):
            for name, values in zip(("u", "v", "z"), synthetic_hour(hour, lat, lon, p_hpa, rng)):
                variables[name][hour] = values
    return lat, lon


def rss_kib(field):
    """VmRSS or VmHWM of this process [KiB]."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise RuntimeError(f"no {field} in /proc/self/status")


def measure(mode, path, start):
    """Run in a fresh interpreter: peak Python allocations and peak-RSS growth of one read."""
    import tracemalloc

    import xarray

    from aether_fdm.winds.era5 import read_era5

    base_rss = rss_kib("VmRSS")
    tracemalloc.start()
    t0 = time.perf_counter()
    if mode == "cut":
        cut = read_era5(path, 35.0, 35.0, start_utc=np.datetime64(start), duration_h=24.0)
        held = sum(v.nbytes for v in vars(cut).values() if isinstance(v, np.ndarray))
        shape = list(cut.east_mps.shape)
        extra = {"half_width_km": cut.half_width_m / 1e3, "levels_hpa": (cut.pressure_pa / 100.0).tolist()}
    elif mode == "open":  # the fixed cost: the NetCDF/HDF5 libraries' first open, the coordinates
        with xarray.open_dataset(path) as ds:
            held = int(sum(ds[name].nbytes for name in ds.coords))
            shape = list(ds["u"].shape)
        extra = {}
    else:
        with xarray.open_dataset(path) as ds:
            ds.load()
            held = int(sum(ds[name].nbytes for name in ds.variables))
            shape = list(ds["u"].shape)
        extra = {}
    wall_s = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    out = {"mode": mode, "shape": shape, "held_bytes": held, "tracemalloc_peak_bytes": peak}
    out |= {"rss_growth_bytes": (rss_kib("VmHWM") - base_rss) * 1024, "wall_s": wall_s, **extra}
    print(json.dumps(out))


def mib(n):
    return f"{n / 2**20:8.1f} MiB"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--format", choices=("netcdf4", "netcdf3"), default="netcdf4")
    ap.add_argument("--days", type=int, default=31)
    ap.add_argument("--dir", type=Path, help="where to write the file (default: a temporary folder)")
    ap.add_argument("--keep", action="store_true", help="keep the file")
    ap.add_argument("--measure", nargs=3, metavar=("MODE", "PATH", "START"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure:
        measure(*args.measure)
        return
    if args.days < 2:
        ap.error("--days: at least 2 (the plan is 24 h in the middle of the file)")
    folder = Path(tempfile.mkdtemp(prefix="era5_memory_", dir=args.dir))
    path = folder / f"era5_{args.format}_{args.days}d.nc"
    try:
        report(args, path)
    finally:
        if args.keep:
            print(f"kept {path}")
        else:
            path.unlink(missing_ok=True)
            folder.rmdir()


def report(args, path):
    start = str(MONTH_START + np.timedelta64(min(14, args.days // 2 - 1) * 24, "h"))  # mid-month, 24 h before the end
    t0 = time.perf_counter()
    lat, lon = write_month(path, args.format, args.days)
    write_s = time.perf_counter() - t0
    size = path.stat().st_size
    values = 3 * 24 * args.days * len(ERA5_LEVELS_HPA) * lat.size * lon.size
    print(f"file: {path.name}: {args.format}, {args.days} d hourly, {len(ERA5_LEVELS_HPA)} levels 1..1000 hPa,")
    print(
        f"      {lat.size} x {lon.size} cells ({lat[-1]:g}..{lat[0]:g} N, {lon[0]:g}..{lon[-1]:g} E at {STEP_DEG} deg)"
    )
    print(f"      u, v, z: {values:,} values; on disk {mib(size)} (written in {write_s:.0f} s)")
    results = {}
    for mode in ("open", "cut", "full"):
        run = subprocess.run(
            [sys.executable, __file__, "--measure", mode, str(path), start],
            capture_output=True,
            text=True,
            env=os.environ | {"PYTHONWARNINGS": "ignore"},
        )
        if run.returncode:
            sys.exit(f"measuring {mode} failed:\n{run.stderr}")
        results[mode] = json.loads(run.stdout.strip().splitlines()[-1])
    cut = results["cut"]
    print(f"plan: 24 h from {start}Z at 35 N 35 E, +-400 km, 18..22 km: cut of shape {tuple(cut['shape'])}")
    print(f"      levels {cut['levels_hpa']} hPa, covered half-width {cut['half_width_km']:.0f} km")
    print(f"{'':14}{'held':>13}{'tracemalloc peak':>19}{'peak RSS growth':>19}{'time':>9}")
    for mode, label in (("open", "open only"), ("cut", "read_era5"), ("full", "whole file")):
        r = results[mode]
        print(
            f"{label:14}{mib(r['held_bytes']):>13}{mib(r['tracemalloc_peak_bytes']):>19}"
            f"{mib(r['rss_growth_bytes']):>19}{r['wall_s']:8.2f}s"
        )
    ratio = results["full"]["tracemalloc_peak_bytes"] / results["cut"]["tracemalloc_peak_bytes"]
    print(f"whole file / cut (tracemalloc peak): {ratio:.0f} x")


if __name__ == "__main__":
    main()

"""The planner's local frame and geodetic coordinates, converted in one place.

The planner flies on a flat local frame at the station: x north, y east [m], z = altitude
above mean sea level [m]. Geodetic latitude and longitude map onto it along the WGS 84
ellipsoid: x is the meridian arc from the station's latitude (radius of curvature M of
the mean latitude), y the arc along the current parallel (N cos(latitude)). Both are
exact to second order; over the 50 km station circle the error in horizontal distance is
below a metre. Altitude passes through unchanged.
"""

import math

from .angles import wrap_180

WGS84_A_M = 6378137.0  # semi-major axis [m]
MEAN_EARTH_RADIUS_M = 6371008.8  # IUGG mean Earth radius R1: a spherical Earth's radius [m]
WGS84_F = 1.0 / 298.257223563  # flattening [-]
_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared [-]


def radii_m(latitude_rad):
    """Meridian (M) and prime-vertical (N) radii of curvature [m] at a latitude."""
    s2 = math.sin(latitude_rad) ** 2
    w = math.sqrt(1.0 - _E2 * s2)
    return WGS84_A_M * (1.0 - _E2) / w**3, WGS84_A_M / w


def local_from_geodetic(latitude_deg, longitude_deg, station_latitude_deg, station_longitude_deg):
    """(x north, y east) [m] of a geodetic position relative to the station."""
    lat, lat0 = math.radians(latitude_deg), math.radians(station_latitude_deg)
    m_mid, _ = radii_m(0.5 * (lat + lat0))
    _, n = radii_m(lat)
    dlon = wrap_180(longitude_deg - station_longitude_deg)
    return (lat - lat0) * m_mid, math.radians(dlon) * n * math.cos(lat)


def geodetic_from_local(x_m, y_m, station_latitude_deg, station_longitude_deg):
    """(latitude, longitude) [deg] of a local (x north, y east) position [m]."""
    lat0 = math.radians(station_latitude_deg)
    lat = lat0 + x_m / radii_m(lat0)[0]
    for _ in range(3):  # M at the mean latitude: a fixed point, converged to < 1 mm in 3
        lat = lat0 + x_m / radii_m(0.5 * (lat + lat0))[0]
    _, n = radii_m(lat)
    lon = station_longitude_deg + math.degrees(y_m / (n * math.cos(lat)))
    return math.degrees(lat), wrap_180(lon)

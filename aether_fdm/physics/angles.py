"""Angles wrapped into one turn, written once for the whole package.

Headings are compass angles in radians (clockwise from north) inside the models; files and
MAVLink messages carry degrees. The wraps use floor, not fmod: several times faster in the
swarm loop, and the same numbers as Python's ``%`` for angles within a turn or two of the
range. Scalars and numpy arrays alike; NaN stays NaN.
"""

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def wrap_pi(angle_rad):
    """Angle wrapped to [-pi, pi) [rad]."""
    return angle_rad - TWO_PI * np.floor((angle_rad + math.pi) / TWO_PI)


@njit(cache=True)
def wrap_2pi(angle_rad):
    """Angle wrapped to [0, 2 pi) [rad]."""
    return angle_rad - TWO_PI * np.floor(angle_rad / TWO_PI)


def compass_deg(angle_rad):
    """Compass angle [deg] in [0, 360) of an angle [rad] (scalar or array)."""
    return np.degrees(angle_rad) % 360.0


def wrap_180(angle_deg):
    """Angle [deg] wrapped to [-180, 180): a longitude, or a difference of longitudes."""
    return (angle_deg + 180.0) % 360.0 - 180.0

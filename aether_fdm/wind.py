"""Wind fields.

A wind field gives the velocity of the air mass (the direction it blows *toward*) as
(north, east) components [m/s] at a position x north / y east [m], geometric altitude [m]
and time [h]. Every field has a compiled evaluation, ``wind_velocity(kind, params, ...)``,
that the swarm simulator calls per particle and step and that the 6-DoF wrapper calls at
its guidance rate, and a vectorised ``velocity_mps`` method for whole swarms or time series.
A new field adds a ``kind`` code, a branch in ``wind_velocity`` and a class that packs its
parameters into a flat float array.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

LINEAR_SHEAR = 0  # kind code of LinearShearWind


@njit(cache=True)
def wind_velocity(kind, params, x_m, y_m, altitude_m, time_h):
    """(north, east) wind [m/s] of the field ``kind`` with packed ``params``."""
    if kind == LINEAR_SHEAR:
        # W(z, t) = W_base + W_amp sin(2 pi (t - t_phase) / T) + k_shear (z - z_ref)
        speed = (
            params[0]
            + params[1] * math.sin(2.0 * math.pi * (time_h - params[2]) / params[3])
            + params[4] * (altitude_m - params[5])
        )
        return speed * params[6], speed * params[7]
    return math.nan, math.nan


@njit(cache=True)
def _velocity_array(kind, params, x_m, y_m, altitude_m, time_h):
    north = np.empty(x_m.size)
    east = np.empty(x_m.size)
    for i in range(x_m.size):
        north[i], east[i] = wind_velocity(kind, params, x_m[i], y_m[i], altitude_m[i], time_h[i])
    return north, east


class WindField:
    """Base of all wind fields: subclasses set ``kind`` and ``params``."""

    kind: int
    params: np.ndarray

    def velocity_mps(self, x_m, y_m, altitude_m, time_h):
        """(north, east) wind [m/s]; the arguments broadcast against each other."""
        x, y, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x_m, y_m, altitude_m, time_h)))
        north, east = _velocity_array(self.kind, self.params, x.ravel(), y.ravel(), z.ravel(), t.ravel())
        if x.ndim == 0:
            return float(north[0]), float(east[0])
        return north.reshape(x.shape), east.reshape(x.shape)


@dataclass(frozen=True)
class LinearShearWind(WindField):
    """The seed document's wind: uniform in x/y, diurnal in time, linear in altitude.

    W(z, t) = base + amplitude sin(2 pi (t - phase) / period) + shear (z - reference)
    blowing toward ``direction_rad`` (compass, 0 = toward north as in the seed).
    """

    base_mps: float
    amplitude_mps: float
    phase_h: float
    period_h: float
    shear_per_s: float  # dW/dz [(m/s) / m]
    reference_altitude_m: float
    direction_rad: float = 0.0
    kind: int = field(default=LINEAR_SHEAR, init=False)
    params: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        packed = [
            self.base_mps,
            self.amplitude_mps,
            self.phase_h,
            self.period_h,
            self.shear_per_s,
            self.reference_altitude_m,
            math.cos(self.direction_rad),
            math.sin(self.direction_rad),
        ]
        object.__setattr__(self, "params", np.array(packed, dtype=float))

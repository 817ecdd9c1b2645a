"""Solar power in: the seed document's half-sine day.

P_in(t) = eta_s A I_sc sin(pi (t - t_rise) / (t_set - t_rise)) for t_rise <= t <= t_set
(local solar time of day, hours), else 0. The seed uses t_rise = 6 h, t_set = 18 h.
"""

import math
from typing import NamedTuple

from numba import njit


class HalfSineSun(NamedTuple):
    """Panel and irradiance parameters of the half-sine day model."""

    panel_area_m2: float  # illuminated panel area A [m^2]
    panel_efficiency: float  # eta_s, solar -> electrical, including MPPT [-]
    irradiance_wpm2: float  # I_sc, irradiance on the panels at solar noon [W/m^2]
    sunrise_h: float  # local solar time of sunrise [h]
    sunset_h: float  # local solar time of sunset [h]


@njit(cache=True)
def peak_power_w(sun):
    """P_max = eta_s A I_sc [W]."""
    return sun.panel_efficiency * sun.panel_area_m2 * sun.irradiance_wpm2


@njit(cache=True)
def solar_power_w(sun, time_h):
    """Electrical power from the panels [W] at ``time_h`` hours after midnight (day 0)."""
    tod = time_h % 24.0
    if tod < sun.sunrise_h or tod > sun.sunset_h:
        return 0.0
    return peak_power_w(sun) * math.sin(math.pi * (tod - sun.sunrise_h) / (sun.sunset_h - sun.sunrise_h))


def daily_energy_wh(sun):
    """Closed-form daily harvest: (2 / pi) P_max (t_set - t_rise) [Wh]."""
    return 2.0 / math.pi * peak_power_w(sun) * (sun.sunset_h - sun.sunrise_h)

"""Lift, drag polar, stall speed and electrical power of the airframe.

Conventions: airspeed is true airspeed [m/s]; the flight-path angle gamma [rad] is the
angle of the air-relative velocity above the horizon (the seed's "pitch", v_z = V sin gamma).
"""

import math
from typing import NamedTuple

from numba import njit

from .atmosphere import G0_MPS2 as G_MPS2  # gravitational acceleration used by the model [m/s^2]


class Airframe(NamedTuple):
    """Airframe and propulsion parameters (immutable; passable to compiled kernels)."""

    mass_kg: float  # total mass [kg]
    wing_area_m2: float  # reference wing area S [m^2]
    aspect_ratio: float  # b^2 / S [-]
    oswald_efficiency: float  # e [-]
    cd0: float  # zero-lift drag coefficient [-]
    cl_max: float  # maximum lift coefficient; above it the wing stalls [-]
    prop_efficiency: float  # electrical power -> thrust power, motor and propeller [-]
    avionics_power_w: float  # avionics and payload power, always drawn [W]


@njit(cache=True)
def lift_coefficient(airframe, density_kgpm3, airspeed_mps, gamma_rad):
    """CL for steady flight: L = m g cos(gamma) = 1/2 rho V^2 S CL."""
    return flight_power(airframe, density_kgpm3, airspeed_mps, gamma_rad)[0]


@njit(cache=True)
def drag_coefficient(airframe, cl):
    """Parabolic drag polar CD = CD0 + CL^2 / (pi e AR)."""
    return airframe.cd0 + cl * cl / (math.pi * airframe.oswald_efficiency * airframe.aspect_ratio)


@njit(cache=True)
def flight_power_cs(airframe, density_kgpm3, airspeed_mps, cos_gamma, sin_gamma):
    """``flight_power`` with cos and sin of the flight-path angle given (the simulator
    reuses them from its kinematics)."""
    q = 0.5 * density_kgpm3 * airspeed_mps * airspeed_mps
    cl = airframe.mass_kg * G_MPS2 * cos_gamma / (q * airframe.wing_area_m2)
    cd = drag_coefficient(airframe, cl)
    drag_n = q * airframe.wing_area_m2 * cd
    shaft_w = drag_n * airspeed_mps + airframe.mass_kg * G_MPS2 * airspeed_mps * sin_gamma
    prop_w = max(0.0, shaft_w) / airframe.prop_efficiency
    return cl, cd, drag_n, prop_w, prop_w + airframe.avionics_power_w


@njit(cache=True)
def flight_power(airframe, density_kgpm3, airspeed_mps, gamma_rad):
    """Aerodynamic state and electrical power of steady flight.

    Returns (CL, CD, drag [N], propulsion electrical power [W], total power out [W]) with
    CL = m g cos(gamma) / (1/2 rho V^2 S), D = 1/2 rho V^2 S CD and
    P_prop = max(0, D V + m g V sin(gamma)) / eta_prop: a descent steeper than the glide
    path needs no power (the model glides, it does not regenerate).
    P_out = P_prop + P_avionics.
    """
    return flight_power_cs(airframe, density_kgpm3, airspeed_mps, math.cos(gamma_rad), math.sin(gamma_rad))


@njit(cache=True)
def stall_speed_mps(airframe, density_kgpm3):
    """True airspeed at which level flight needs CL_max: sqrt(2 m g / (rho S CL_max))."""
    return math.sqrt(2.0 * airframe.mass_kg * G_MPS2 / (density_kgpm3 * airframe.wing_area_m2 * airframe.cl_max))

"""The guidance layer: blends the schedule's command with feedback toward the station.

One plain function of (schedule command, state), ``guidance``, used by the kinematic
swarm simulator and by the 6-DoF wrapper alike.

Heading: psi_eff = psi_cmd + alpha(d) wrap(psi_target - psi_cmd), the blend
(1 - alpha) psi_cmd + alpha psi_target taken on the circle, with psi_target = atan2(-y, -x)
the compass bearing to the station and alpha ramping 0 -> 1 between ``alpha_start_m`` and
``alpha_full_m`` of horizontal distance (30 and 45 km in the seed). The document's blend is
undefined where the bearing home is opposite the command: taken the short way round it flips
between turning left and right as the bearing crosses the opposite. The turn therefore keeps
its side (hysteresis) until the bearing is ``turn_hysteresis_rad`` past the opposite (30 deg
in the shipped scenarios); outside that band the blend is the document's, bit for bit.

Pitch (flight-path angle): theta_eff = (1 - beta) theta_cmd + beta Kp (z_target - z),
clamped to the pitch bounds, with beta ramping 0 -> 1 as the altitude error |z_target - z|
grows from ``beta_start_m`` to ``beta_full_m`` (the same shape as alpha; 1200 and 1800 m
in the seed, i.e. 60 % and 90 % of the 2 km half-band, as 30 and 45 km are 60 % and 90 %
of the 50 km station radius).

Airspeed: the command passes through, except that a stall-aware scenario never flies
below ``stall_margin`` x the stall speed at the current altitude, in equivalent-airspeed
terms: V >= margin V_s,EAS sqrt(rho_0 / rho(z)) (the same floor as the 6-DoF autopilot's
stall protection). ``stall_margin`` = 0 turns the floor off (the seed document has none).
"""

import math
from typing import NamedTuple

from numba import njit

from .atmosphere import RHO0_KGPM3, density_scalar

TWO_PI = 2.0 * math.pi


class GuidanceParams(NamedTuple):
    """Gains and thresholds of the guidance layer (SI units, radians)."""

    alpha_start_m: float  # distance where the heading blend starts [m]
    alpha_full_m: float  # distance where the aircraft heads straight home [m]
    kp_rad_per_m: float  # altitude-hold gain Kp [rad/m]
    beta_start_m: float  # altitude error where the pitch blend starts [m]
    beta_full_m: float  # altitude error where altitude hold takes over fully [m]
    target_altitude_m: float  # z_target [m]
    pitch_min_rad: float  # lower pitch bound [rad]
    pitch_max_rad: float  # upper pitch bound [rad]
    stall_margin: float = 0.0  # airspeed floor / stall speed; 0 = no floor [-]
    stall_speed_eas_mps: float = 0.0  # level-flight stall speed, equivalent airspeed [m/s]
    turn_hysteresis_rad: float = 0.0  # the turn keeps its side until the way home is this far past the other [rad]


@njit(cache=True)
def stall_floor_mps(params, altitude_m):
    """Lowest true airspeed the guidance flies at ``altitude_m`` (0 when the floor is off)."""
    if params.stall_margin <= 0.0:
        return 0.0
    return params.stall_margin * params.stall_speed_eas_mps * math.sqrt(RHO0_KGPM3 / density_scalar(altitude_m))


@njit(cache=True)
def wrap_pi(angle_rad):
    """Angle wrapped to [-pi, pi) (floor, not fmod: several times faster in the swarm loop)."""
    return angle_rad - TWO_PI * math.floor((angle_rad + math.pi) / TWO_PI)


@njit(cache=True)
def wrap_2pi(angle_rad):
    """Angle wrapped to [0, 2 pi)."""
    return angle_rad - TWO_PI * math.floor(angle_rad / TWO_PI)


@njit(cache=True)
def ramp(value, start, full):
    """0 below ``start``, 1 above ``full``, linear in between."""
    if value <= start:
        return 0.0
    if value >= full:
        return 1.0
    return (value - start) / (full - start)


@njit(cache=True)
def blend_heading(heading_a_rad, heading_b_rad, weight_b):
    """(1 - w) a + w b on the circle: moves from a toward b the short way round."""
    return wrap_2pi(heading_a_rad + weight_b * wrap_pi(heading_b_rad - heading_a_rad))


@njit(cache=True)
def guidance(params, airspeed_cmd_mps, heading_cmd_rad, pitch_cmd_rad, x_m, y_m, altitude_m, side=0.0):
    """Effective (airspeed [m/s], heading [rad], pitch [rad], alpha, beta, side) for a state.

    Airspeed passes through (above the stall floor when it is on); heading and pitch are
    blended as the module describes. ``side`` is the way the heading blend turned at the
    previous call (+1 clockwise, -1 anticlockwise, 0 none): when the way home is nearly
    opposite the command, the blend keeps turning that way until the bearing has moved
    ``turn_hysteresis_rad`` past the opposite, instead of flipping from one call to the next.
    """
    alpha = ramp(math.sqrt(x_m * x_m + y_m * y_m), params.alpha_start_m, params.alpha_full_m)
    heading = heading_cmd_rad
    if not 0.0 <= heading < TWO_PI:
        heading = wrap_2pi(heading)
    if alpha > 0.0:
        turn = wrap_pi(math.atan2(-y_m, -x_m) - heading)  # the short way to the bearing home
        if side * turn < 0.0 and abs(turn) > math.pi - params.turn_hysteresis_rad:
            turn += TWO_PI * side  # the way it was turning: the long way round, by less than the band
        heading = wrap_2pi(heading + alpha * turn)
        if turn != 0.0:
            side = 1.0 if turn > 0.0 else -1.0
    else:
        side = 0.0
    error_m = params.target_altitude_m - altitude_m
    beta = ramp(abs(error_m), params.beta_start_m, params.beta_full_m)
    pitch = (1.0 - beta) * pitch_cmd_rad + beta * params.kp_rad_per_m * error_m
    pitch = min(max(pitch, params.pitch_min_rad), params.pitch_max_rad)
    airspeed = airspeed_cmd_mps
    if params.stall_margin > 0.0:
        airspeed = max(airspeed, stall_floor_mps(params, altitude_m))
    return airspeed, heading, pitch, alpha, beta, side

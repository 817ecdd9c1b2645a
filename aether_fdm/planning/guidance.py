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

Patterns (schedules of format 2, ``pattern_command``): a circle (orbit) or a racetrack
(a stadium: two half circles joined by straight legs) about a centre, with a radius and a
turn direction, followed as a vector field on the ground (Nelson et al., "Vector field path
following for miniature air vehicles", IEEE Trans. Robotics 2007; the structure of
ArduPlane's L1 loiter and PX4's NPFG): with e the distance outside the path and L the
look-ahead, the desired ground course points along the path's tangent turned inward by
atan(e / L), so far away it heads for the path and on it it follows the tangent. The
course's rate along the ground track it asks for (the centripetal term, from the ground
speed: v / rho on a curve, plus the flare of the capture) is fed forward as a turn rate,
the radial error is the feedback. Wind enters through the wind triangle: the air heading
whose air velocity plus the wind points along the course. When the wind leaves no such
heading, the airspeed rises toward ``airspeed_max_mps``; when even that is not enough the
aircraft heads into the wind (it holds upwind instead of drifting). The turn rate is
limited by the bank limit, tan(phi) = V psi_dot / g. The look-ahead is at least the
distance flown between two calls of the law (the kinematic model calls it every minute,
the 6-DoF every second), so both fly one stable law at their own update interval.

Altitude (format 2): a target anywhere in the band, reached at the vertical speed
(z_target - z) / max(interval, tau) within the climb and descent limits; a descent is at
most the power-off glide (no energy thrown away by braking). The band is a hard limit: a
target is inside it. An orbit or racetrack with a sun climb (K_SUN_CLIMB, gamma_s) adds
V sin(gamma_s) through the air on the half of its way that heads away from the sun and takes
it off on the half toward it (``leg_climb``): nose up with the sun behind, nose down with it
ahead, the panels tilt toward a low sun on both halves, and the target's law holds the
mean height. ``gravity_climb`` is the operator's rule of climbing with the power
the full battery would curtail and gliding back to the floor at night.
"""

import math
from typing import NamedTuple

from numba import njit

from ..physics.aerodynamics import flight_power_turn, propulsive_efficiency
from ..physics.angles import TWO_PI, wrap_2pi, wrap_pi
from ..physics.atmosphere import RHO0_KGPM3, density_scalar

LOOKAHEAD_MIN_M = 150.0  # about ArduPlane's L1 distance at 25 m/s (period 20 s, damping 0.75) [m]
ALTITUDE_TAU_S = 30.0  # the 6-DoF flight-path loop settles in about 10 s: a three times slower approach [s]
HOLD_SOC = 0.99  # gravity rule: above the floor it holds its height until the battery is below 99 % (BYU)
G_MPS2 = 9.80665

# Pattern kinds of a schedule's segment (controls column K_KIND)
DOCUMENT, HEADING, ORBIT, RACETRACK = 0, 1, 2, 3
# Columns of a segment's command row (the format-2 controls; format 1 uses K_KIND..K_PITCH)
(K_KIND, K_AIRSPEED, K_HEADING, K_PITCH, K_ALTITUDE, K_CENTER_N, K_CENTER_E, K_RADIUS, K_HALF_LENGTH, K_TURN,
 K_SUN_AXIS, K_AIRSPEED_TOWARD, K_SUN_CLIMB) = range(13)  # fmt: skip
N_COMMAND = 13
GRAVITY = math.nan  # K_ALTITUDE of a segment flying the gravity rule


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
    lateral_accel_max_mps2: float = G_MPS2 * math.tan(math.radians(15.0))  # patterns: g tan(bank limit) [m/s^2]
    airspeed_max_mps: float = math.inf  # patterns: the airspeed may rise to this in strong wind [m/s]
    altitude_min_m: float = -math.inf  # the altitude band, a hard limit of format-2 targets [m]
    altitude_max_m: float = math.inf
    lookahead_m: float = LOOKAHEAD_MIN_M  # patterns: shortest look-ahead L [m]
    altitude_tau_s: float = ALTITUDE_TAU_S  # format 2: time constant of the approach to a target altitude [s]


@njit(cache=True)
def stall_floor_mps(params, altitude_m):
    """Lowest true airspeed the guidance flies at ``altitude_m`` (0 when the floor is off)."""
    if params.stall_margin <= 0.0:
        return 0.0
    return stall_floor_at_density(params, density_scalar(altitude_m))


@njit(cache=True)
def stall_floor_at_density(params, density_kgpm3):
    """``stall_floor_mps`` in air of density ``density_kgpm3``: margin V_s,EAS sqrt(rho_0 / rho)."""
    if params.stall_margin <= 0.0:
        return 0.0
    return params.stall_margin * params.stall_speed_eas_mps * math.sqrt(RHO0_KGPM3 / density_kgpm3)


@njit(cache=True, inline="always")
def small_cos_sin(angle_rad):
    """(cos, sin) of an angle of at most about 0.6 rad by their Taylor series to the 9th
    order (error below 1e-9 there; a few times cheaper than the library calls)."""
    a2 = angle_rad * angle_rad
    c = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (1.0 - a2 / 56.0 * (1.0 - a2 / 90.0))))
    s = angle_rad * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0))))
    return c, s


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


@njit(cache=True, inline="always")
def home_blend(params, heading_rad, x_m, y_m, side):
    """(heading [rad], alpha, side): ``heading_rad`` blended toward the bearing home by alpha
    (the distance's ramp), the turn hysteresis of ``guidance`` included: one blend for the
    document's rows and a format-2 heading segment."""
    alpha = ramp(math.sqrt(x_m * x_m + y_m * y_m), params.alpha_start_m, params.alpha_full_m)
    heading = heading_rad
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
    return heading, alpha, side


@njit(cache=True)
def guidance(params, airspeed_cmd_mps, heading_cmd_rad, pitch_cmd_rad, x_m, y_m, altitude_m, side=0.0):
    """Effective (airspeed [m/s], heading [rad], pitch [rad], alpha, beta, side) for a state.

    Airspeed passes through (above the stall floor when it is on); heading and pitch are
    blended as the module describes. ``side`` is the way the heading blend turned at the
    previous call (+1 clockwise, -1 anticlockwise, 0 none): when the way home is nearly
    opposite the command, the blend keeps turning that way until the bearing has moved
    ``turn_hysteresis_rad`` past the opposite, instead of flipping from one call to the next.
    """
    heading, alpha, side = home_blend(params, heading_cmd_rad, x_m, y_m, side)
    error_m = params.target_altitude_m - altitude_m
    beta = ramp(abs(error_m), params.beta_start_m, params.beta_full_m)
    pitch = (1.0 - beta) * pitch_cmd_rad + beta * params.kp_rad_per_m * error_m
    pitch = min(max(pitch, params.pitch_min_rad), params.pitch_max_rad)
    airspeed = airspeed_cmd_mps
    if params.stall_margin > 0.0:
        airspeed = max(airspeed, stall_floor_mps(params, altitude_m))
    return airspeed, heading, pitch, alpha, beta, side


@njit(cache=True, inline="always")
def path_course(kind, center_n, center_e, axis_n, axis_e, half_length_m, radius_m, turn, lookahead_m, x_m, y_m):
    """The desired ground course on a circle or racetrack (see the module doc).

    The racetrack is every point at ``radius_m`` from the segment of half-length
    ``half_length_m`` along the unit ``axis`` through the centre (0: a circle); ``turn``
    +1 flies it clockwise seen from above (right turns), -1 anticlockwise. Returns the unit
    course (d_n, d_e), its rate per metre flown along it [rad/m] (course rate = that x the
    ground speed) and the distance outside the path e [m].
    """
    p_n, p_e = x_m - center_n, y_m - center_e
    along = p_n * axis_n + p_e * axis_e
    curved = False
    if along > half_length_m:
        along, curved = half_length_m, True
    elif along < -half_length_m:
        along, curved = -half_length_m, True
    if half_length_m == 0.0:
        curved = True
    r_n, r_e = p_n - along * axis_n, p_e - along * axis_e
    rho = math.sqrt(r_n * r_n + r_e * r_e)
    if rho < 1e-6:  # on the centre line: any side will do
        r_n, r_e, rho = -axis_e, axis_n, 1e-6
    else:
        r_n, r_e = r_n / rho, r_e / rho
    t_n, t_e = -turn * r_e, turn * r_n  # the tangent of the path's circulation
    e = rho - radius_m
    hyp = math.sqrt(lookahead_m * lookahead_m + e * e)
    cos_c, sin_c = lookahead_m / hyp, e / hyp  # the course turned inward by atan(e / L)
    d_n, d_e = cos_c * t_n - sin_c * r_n, cos_c * t_e - sin_c * r_e
    rate = -turn * lookahead_m * sin_c / (hyp * hyp)  # the capture's flare: d atan(e/L)/dt = -(L / hyp^2) v sin_c
    if curved:
        rate += turn * cos_c / rho  # the tangent turns with the bearing from the centre
    return d_n, d_e, rate, e


@njit(cache=True, inline="always")
def wind_triangle(d_n, d_e, wind_n, wind_e, airspeed_mps, airspeed_max_mps):
    """Air heading and airspeed that make the ground velocity point along the unit course d.

    Returns (h_n, h_e, airspeed, ground speed along d, dpsi/dchi): the unit air heading,
    the airspeed (raised toward ``airspeed_max_mps`` when the wind's cross component or
    headwind leaves less than 10 % of the airspeed along the course), the ground speed and
    the heading's rate per unit course rate (1 in still air). When no airspeed up to the
    maximum can fly the course, the heading is into the wind at the maximum airspeed and the
    ground speed along d is what is left (negative: the aircraft drifts, as little as it can).
    """
    along = wind_n * d_n + wind_e * d_e
    w2 = wind_n * wind_n + wind_e * wind_e
    perp2 = max(0.0, w2 - along * along)
    v = airspeed_mps
    s_min = 0.1 * airspeed_mps
    if v * v < perp2 or along + math.sqrt(v * v - perp2) < s_min:
        v = min(airspeed_max_mps, math.sqrt(perp2 + max(0.0, s_min - along) ** 2) * (1.0 + 1e-9))
    root2 = v * v - perp2
    if root2 <= 0.0 or along + math.sqrt(root2) <= 0.0:
        w = math.sqrt(w2)
        return -wind_n / w, -wind_e / w, v, (v - w) * (-(wind_n * d_n + wind_e * d_e) / w), 0.0
    root = math.sqrt(root2)
    s = along + root
    a_n, a_e = s * d_n - wind_n, s * d_e - wind_e
    # d a / d chi = s' d + s d_perp, d_perp = (-d_e, d_n), s' = along' (1 + along / root)
    along_rate = -wind_n * d_e + wind_e * d_n
    s_rate = along_rate * (1.0 + along / root)
    da_n, da_e = s_rate * d_n - s * d_e, s_rate * d_e + s * d_n
    return a_n / v, a_e / v, v, s, (a_n * da_e - a_e * da_n) / (v * v)


@njit(cache=True, inline="always")
def bank_limited_turn(params, airspeed_mps, heading_rate_rad_s):
    """Turn rate [rad/s] of a coordinated turn at ``heading_rate_rad_s`` within the bank
    limit: V psi_dot = g tan(phi) <= ``lateral_accel_max_mps2``."""
    limit = params.lateral_accel_max_mps2 / airspeed_mps
    return min(max(heading_rate_rad_s, -limit), limit)


def tightest_radius_m(params, airspeed_mps):
    """The tightest circle the bank limit flies at ``airspeed_mps``: R = V^2 / (g tan(phi_max)) [m]."""
    return airspeed_mps**2 / params.lateral_accel_max_mps2


@njit(cache=True, inline="always")
def racetrack_axis(row, sun_n, sun_e):
    """Unit direction (north, east) of a racetrack's legs: K_HEADING as a compass direction,
    or with K_SUN_AXIS turned from the sun's azimuth (``sun_n, sun_e``: its horizontal
    direction, zero at night: then the compass direction)."""
    axis = row[K_HEADING]
    if row[K_SUN_AXIS] != 0.0 and (sun_n != 0.0 or sun_e != 0.0):
        axis += math.atan2(sun_e, sun_n)
    return math.cos(axis), math.sin(axis)


@njit(cache=True, inline="always")
def pattern_command(params, row, x_m, y_m, floor_mps, wind_n, wind_e, sun_n, sun_e, interval_s, side=0.0):
    """Lateral command of a format-2 segment ``row`` (columns K_...): the unit air heading
    (h_n, h_e), the airspeed [m/s], the turn rate [rad/s] (within the bank limit), the
    heading blend's turn side (``home_blend``; carried from call to call, as ``guidance``'s)
    and the leg: +1 where the desired course heads toward the sun, -1 away from it, 0 at
    night and on a heading segment.

    HEADING flies the row's heading with the station-ward blend of ``guidance`` (its alpha
    and its turn hysteresis: ``home_blend``); ORBIT
    and RACETRACK follow their path in the wind (``path_course``, ``wind_triangle``). A
    racetrack with K_SUN_AXIS lays its legs along the sun's azimuth (unit horizontal
    direction ``sun_n, sun_e``, zero at night: then along the row's K_HEADING) turned by
    K_HEADING, and flies K_AIRSPEED_TOWARD (when > 0) on the half of its way that heads
    toward the sun. ``interval_s`` is the time until the law is called again; no airspeed
    below ``floor_mps`` (the stall floor where the aircraft is, ``stall_floor_at_density``).
    """
    kind = int(row[K_KIND])
    v_cmd = max(row[K_AIRSPEED], floor_mps)
    if kind == HEADING:
        heading, _, side = home_blend(params, row[K_HEADING], x_m, y_m, side)
        return math.cos(heading), math.sin(heading), v_cmd, 0.0, side, 0.0
    axis_n, axis_e, half = 1.0, 0.0, 0.0  # a circle has no axis
    if kind == RACETRACK:
        axis_n, axis_e = racetrack_axis(row, sun_n, sun_e)
        half = row[K_HALF_LENGTH]
    lookahead = max(params.lookahead_m, v_cmd * interval_s)
    d_n, d_e, rate, _ = path_course(kind, row[K_CENTER_N], row[K_CENTER_E], axis_n, axis_e, half, row[K_RADIUS],
                                    row[K_TURN], lookahead, x_m, y_m)  # fmt: skip
    sunward = d_n * sun_n + d_e * sun_e
    if kind == RACETRACK and row[K_AIRSPEED_TOWARD] > 0.0 and sunward > 0.0:
        v_cmd = max(row[K_AIRSPEED_TOWARD], floor_mps)
    leg = 1.0 if sunward > 0.0 else (-1.0 if sunward < 0.0 else 0.0)
    h_n, h_e, v, ground, dpsi_dchi = wind_triangle(d_n, d_e, wind_n, wind_e, v_cmd, params.airspeed_max_mps)
    return h_n, h_e, v, bank_limited_turn(params, v, dpsi_dchi * rate * max(ground, 0.0)), side, leg


@njit(cache=True, inline="always")
def air_climb_limited(params, air_mps, airspeed_mps, glide_sin):
    """A vertical speed through the air [m/s] within the climb and descent limits: at most
    V sin(pitch_max) up, at most V max(sin(pitch_min), glide) down (``glide_sin``: sin of the
    power-off glide path, negative)."""
    hi = airspeed_mps * math.sin(params.pitch_max_rad)
    lo = airspeed_mps * max(math.sin(params.pitch_min_rad), glide_sin)
    return min(max(air_mps, lo), hi)


@njit(cache=True)
def vertical_speed(
    params, target_m, altitude_m, airspeed_mps, glide_sin, interval_s, wind_up_mps=0.0, cap_mps=math.inf
):
    """(over the ground, through the air) vertical speeds [m/s] toward ``target_m`` (clamped
    into the band): (target - z) / max(interval, tau) over the ground, the air-relative rate
    that needs in an upward wind ``wind_up_mps`` at most V sin(pitch_max) up and
    V max(sin(pitch_min), glide) down (``glide_sin``: sin of the power-off glide path,
    negative), and the ground rate at most ``cap_mps`` (a climb the power allows)."""
    target = min(max(target_m, params.altitude_min_m), params.altitude_max_m)
    rate = (target - altitude_m) / max(interval_s, params.altitude_tau_s) if abs(target - altitude_m) > 1e-6 else 0.0
    air = air_climb_limited(params, rate - wind_up_mps, airspeed_mps, glide_sin)
    ground = min(air + wind_up_mps, cap_mps)
    return ground, ground - wind_up_mps


@njit(cache=True)
def held_target(target_m, altitude_m, full, surplus_w):
    """A plan's altitude target, held off while it lies below the aircraft and the battery is
    full with power to spare (``surplus_w`` > 0, curtailed): descending then would turn the
    height stored as energy into power that is curtailed. The height is kept (the target is
    the altitude) until the battery can take the glide's saving."""
    if target_m < altitude_m and full and surplus_w > 0.0:
        return altitude_m
    return target_m


class Command(NamedTuple):
    """What a schedule's row commands at a flight's state: one choice for both models
    (``flight_command``)."""

    airspeed_mps: float
    heading_rad: float  # compass heading of a document row; nan for a pattern (its unit heading below)
    heading_n: float  # a pattern's unit air heading, north and east; nan for a document row
    heading_e: float
    flight_path_rad: float  # the flight-path angle through the air [rad] (what lift and power follow)
    vertical_speed_mps: float  # over the ground: V sin(flight path) + the upward wind [m/s]
    turn_rate_rad_s: float  # a pattern's turn rate (fed forward to the 6-DoF autopilot); 0 for a document row
    alpha: float  # the heading and pitch blends' weights (a document row closed-loop)
    beta: float
    side: float  # the heading blend's turn side, carried to the next call
    level_prop_w: float  # a pattern's level-flight propulsion power at this speed and turn; inf for a document row
    holding: bool  # the gravity rule's state, carried to the next call


@njit(cache=True)
def flight_command(params, airframe, row, x_m, y_m, altitude_m, wind_n, wind_e, wind_up, density_kgpm3, mu_pas, sun_n,
                   sun_e, soc, full, surplus_w, holding, side, closed_loop, interval_s, climb_interval_s):  # fmt: skip
    """The Command of schedule row ``row`` at a state: a document row's airspeed, heading and
    pitch through ``guidance`` (closed loop) or as they are; a pattern's path law
    (``pattern_command`` over ``interval_s``) and altitude law (``pattern_climb`` over
    ``climb_interval_s``). The kinematic model and the 6-DoF flight both call it."""
    if row[K_KIND] == DOCUMENT:
        v, psi, theta, alpha, beta = row[K_AIRSPEED], row[K_HEADING], row[K_PITCH], 0.0, 0.0
        if closed_loop:
            v, psi, theta, alpha, beta, side = guidance(params, v, psi, theta, x_m, y_m, altitude_m, side)
        return Command(v, psi, math.nan, math.nan, theta, v * math.sin(theta) + wind_up, 0.0, alpha, beta, side,
                       math.inf, holding)  # fmt: skip
    floor = stall_floor_at_density(params, density_kgpm3)
    h_n, h_e, v, turn, side, leg = pattern_command(params, row, x_m, y_m, floor, wind_n, wind_e, sun_n, sun_e,
                                                   interval_s, side)  # fmt: skip
    v_z, v_air, level_w, holding = pattern_climb(params, airframe, row, altitude_m, v, turn, density_kgpm3, mu_pas, soc,
                                                 full, surplus_w, holding, climb_interval_s, wind_up, leg)  # fmt: skip
    gamma = math.asin(max(-1.0, min(1.0, v_air / v)))
    return Command(v, math.nan, h_n, h_e, gamma, v_z, turn, 0.0, 0.0, side, level_w, holding)


@njit(cache=True)
def pattern_climb(params, airframe, row, altitude_m, airspeed_mps, turn_rate_rad_s, density_kgpm3, mu_pas, soc, full,
                  surplus_w, holding, interval_s, wind_up_mps, leg=0.0):  # fmt: skip
    """The altitude law of a pattern segment, one for both models: (vertical speed over the
    ground and through the air [m/s] in the upward wind ``wind_up_mps``, the level flight's
    propulsion power at this speed and turn [W], the gravity rule's holding).

    The row's target altitude (``held_target`` while the battery is full with power to spare)
    or, without one, the gravity rule, through ``vertical_speed`` over ``interval_s``; the
    descent no steeper than the power-off glide of this speed and turn; on a ``leg`` (+1
    toward the sun, -1 away) the row's sun climb on top (``leg_climb``). The level power is
    what the caller's surplus (curtailed power and the motors' spending beyond level flight)
    is measured from."""
    tan_phi = airspeed_mps * turn_rate_rad_s / G_MPS2
    load = math.sqrt(1.0 + tan_phi * tan_phi)
    _, _, drag_n, level_prop_w, _ = flight_power_turn(airframe, density_kgpm3, airspeed_mps, 1.0, 0.0, load, mu_pas)
    glide = -drag_n / (airframe.mass_kg * G_MPS2)  # sin of the power-off glide path
    target, cap = row[K_ALTITUDE], math.inf
    if math.isnan(target):
        eta = propulsive_efficiency(airframe, density_kgpm3, airspeed_mps, drag_n * airspeed_mps)
        target, cap, holding = gravity_climb(params, altitude_m, soc, full, surplus_w, eta, airframe.mass_kg, holding)
    else:
        target = held_target(target, altitude_m, full, surplus_w)
    ground, air = vertical_speed(params, target, altitude_m, airspeed_mps, glide, interval_s, wind_up_mps, cap)
    if row[K_SUN_CLIMB] > 0.0 and leg != 0.0:
        air = leg_climb(params, row[K_SUN_CLIMB], leg, air, altitude_m, airspeed_mps, glide, interval_s, wind_up_mps)
        ground = air + wind_up_mps
    return ground, air, level_prop_w, holding


@njit(cache=True)
def leg_climb(params, sun_climb_rad, leg, air_mps, altitude_m, airspeed_mps, glide_sin, interval_s, wind_up_mps):
    """The vertical speed through the air [m/s] of a sun climb: ``air_mps`` (the target's law)
    plus V sin(gamma_s) on the leg away from the sun (``leg`` -1), minus it on the leg toward
    it (+1); within the pitch bounds, no steeper than the power-off glide (``glide_sin``), and
    inside the band over ``interval_s`` (the ground rate, with the upward wind, reaches the
    band's edge at most)."""
    air = air_climb_limited(params, air_mps - leg * airspeed_mps * math.sin(sun_climb_rad), airspeed_mps, glide_sin)
    step = max(interval_s, 1e-9)
    top = (params.altitude_max_m - altitude_m) / step - wind_up_mps
    bottom = (params.altitude_min_m - altitude_m) / step - wind_up_mps
    return min(max(air, min(bottom, air_mps)), max(top, air_mps))


@njit(cache=True)
def gravity_climb(params, altitude_m, soc, full, surplus_w, climb_efficiency, mass_kg, holding):
    """The operator's rule for height as an energy store (BYU's steady_state.py, climb and
    glide): (target altitude [m], vertical-speed cap [m/s], holding).

    With the battery ``full``, climb toward the band's top with the power it would curtail,
    v_z = surplus eta / (m g); once it is no longer full, hold the height (``holding``)
    until the SoC falls below HOLD_SOC, then glide back to the floor (a power-off glide,
    ``vertical_speed``) and fly level there until the battery is full again."""
    if full and surplus_w > 0.0:
        return params.altitude_max_m, surplus_w * climb_efficiency / (mass_kg * G_MPS2), True
    if holding and soc >= HOLD_SOC and altitude_m > params.altitude_min_m:
        return altitude_m, 0.0, True
    return params.altitude_min_m, math.inf, False

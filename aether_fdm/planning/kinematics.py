"""The kinematic planning model, simulated for a whole swarm of schedules at once.

State: position x north, y east, z up [m] and stored energy E [Wh]. Per step of dt:
1. the schedule segment gives the command (V, psi, theta); the guidance layer blends it;
2. ground velocity = air velocity + wind:
   v_n = V cos(theta) cos(psi) + W_n,  v_e = V cos(theta) sin(psi) + W_e,  v_z = V sin(theta);
3. the drag polar at the ISA density of z gives P_out; the sun gives P_in (with tilting
   panels, at the commanded flight-path angle along the heading with the wings level: the
   kinematic model has no attitude, and its heading changes without a turn);
4. the battery integrates P_in - P_out (saturating, with curtailed and unserved power);
5. explicit Euler: x += v_n dt, y += v_e dt, z += v_z dt.
The swarm is P schedules, each flown in each of M wind fields (an ensemble of forecasts,
or of truths), from one start state; the recorded channels and the summary are those of
``trajectory``.
"""

import math

import numba
import numpy as np
from numba import njit, prange

from ..physics.aerodynamics import (
    G_MPS2,
    angle_of_attack_rad,
    flight_power_turn,
    potential_energy_wh,
)
from ..physics.angles import wrap_2pi
from ..physics.atmosphere import air_state_scalar
from ..physics.battery import PackState, is_full, pack_step
from ..physics.solar import GEOMETRIC, incidence, panel_power_w, solar_power_w, sun_beam
from ..winds.fields import WindSet, vertical_wind, wind_velocity
from . import trajectory as tr
from .guidance import (
    DOCUMENT,
    HEADING,
    K_AIRSPEED,
    K_AIRSPEED_TOWARD,
    K_HEADING,
    K_KIND,
    K_PITCH,
    K_RADIUS,
    N_COMMAND,
    flight_command,
    pattern_command,
    small_cos_sin,
    stall_floor_at_density,
)
from .trajectory import CHANNELS, SUMMARY, FlightState, Trajectory

CHUNK_PARTICLES = 2  # trajectories per scheduling chunk of the parallel swarm loop
ARC_MAX_RAD = 0.75  # a pattern's step turns at most about this much per sub-step (43 deg) [rad]


@njit(cache=True, inline="always")
def pattern_substeps(row, wind_n, wind_e, dt_s):
    """Sub-steps of a pattern's step: as many as keep each turn under ARC_MAX_RAD (from the
    fastest turn of the path: ground speed at most V + |W| on its radius)."""
    fastest = (max(row[K_AIRSPEED], row[K_AIRSPEED_TOWARD]) + math.sqrt(wind_n * wind_n + wind_e * wind_e)) / row[
        K_RADIUS
    ]
    return max(1, int(math.ceil(fastest * dt_s / ARC_MAX_RAD))) if row[K_KIND] != HEADING else 1


@njit(cache=True, inline="always")
def pattern_step(guide, airframe, row, command, n_sub, x, y, w_n, w_e, w_up, rho, mu, sun_n, sun_e, sun_u, beam,
                 solar_level, sun, dt_s):  # fmt: skip
    """One step of a pattern segment (``row``) from its ``command`` (``guidance.flight_command``
    over the first of ``n_sub`` sub-steps): the path law in each sub-step, each flown as a
    coordinated turn at a constant rate (an arc of the air path, exact for a circle in still
    air) plus the wind's drift; the command's vertical speed for the whole step (through the
    air: the upward wind ``w_up`` carries the rest).

    Returns the heading at the step's start (unit north and east), tan(bank), sin and cos of
    the flight path, CL, CD, drag, the powers averaged over the step (propulsion, out, solar),
    the horizontal displacement and the heading blend's turn side at the step's end. Wind,
    density and sun are those of the step's start.
    """
    sub_s = dt_s / n_sub
    tilting = sun.model == GEOMETRIC and sun.tilting
    floor = stall_floor_at_density(guide, rho)
    h_n, h_e, v, turn_rate = command.heading_n, command.heading_e, command.airspeed_mps, command.turn_rate_rad_s
    side = command.side
    v_z = command.vertical_speed_mps - w_up  # through the air: what lift and power follow
    xs, ys = x, y
    prop_sum = out_sum = solar_sum = 0.0
    first = (0.0,) * 8
    for j in range(n_sub):
        if j > 0:
            h_n, h_e, v, turn_rate, side, _ = pattern_command(guide, row, xs, ys, floor, w_n, w_e, sun_n, sun_e, sub_s,
                                                              side)  # fmt: skip
        tan_phi = v * turn_rate / G_MPS2
        load = math.sqrt(1.0 + tan_phi * tan_phi)  # n = 1 / cos(bank)
        sin_g = min(1.0, max(-1.0, v_z / v))
        cos_g = math.sqrt(1.0 - sin_g * sin_g)
        cl, cd, drag, prop_w, out_w = flight_power_turn(airframe, rho, v, cos_g, sin_g, load, mu)
        c_half, s_half = small_cos_sin(0.5 * turn_rate * sub_s)
        if tilting:  # panels at the pitch attitude, banked, along the heading half-way through the turn
            aoa = angle_of_attack_rad(airframe, cl)
            c_aoa, s_aoa = small_cos_sin(aoa)
            mid_n, mid_e = h_n * c_half - h_e * s_half, h_e * c_half + h_n * s_half
            cos_i = incidence(sun_n, sun_e, sun_u, mid_n, mid_e, cos_g * c_aoa - sin_g * s_aoa,
                              sin_g * c_aoa + cos_g * s_aoa, 1.0 / load, tan_phi / load)  # fmt: skip
            solar_w = panel_power_w(sun, beam * max(0.0, cos_i))
        else:
            solar_w = solar_level
        v_h = v * cos_g
        if turn_rate != 0.0:  # the arc: integral of the heading turning at turn_rate
            sin_full, one_minus_cos = 2.0 * s_half * c_half, 2.0 * s_half * s_half
            xs += v_h * (sin_full * h_n - one_minus_cos * h_e) / turn_rate + w_n * sub_s
            ys += v_h * (sin_full * h_e + one_minus_cos * h_n) / turn_rate + w_e * sub_s
        else:
            xs += (v_h * h_n + w_n) * sub_s
            ys += (v_h * h_e + w_e) * sub_s
        prop_sum += prop_w
        out_sum += out_w
        solar_sum += solar_w
        if j == 0:
            first = (h_n, h_e, tan_phi, sin_g, cos_g, cl, cd, drag)
    h0_n, h0_e, tan0, sin0, cos0, cl0, cd0, drag0 = first
    return (h0_n, h0_e, tan0, sin0, cos0, cl0, cd0, drag0, prop_sum / n_sub, out_sum / n_sub, solar_sum / n_sub,
            xs - x, ys - y, side)  # fmt: skip


# ---------------------------------------------------------------------------- the flight summary
# One implementation of the per-flight summary (trajectory.SUMMARY): the swarm kernel calls these
# at every step of a flight it flies, ``summarize`` at every row of a recorded one (a 6-DoF
# flight, a replanned one), so both give the same numbers to the bit.


@njit(cache=True, inline="always")
def _extrema(dist_max, soc_min, z_min, z_max, dist, soc, z):
    """The running extrema after a step at ``dist``, ``soc``, ``z`` (every recorded time)."""
    return max(dist_max, dist), min(soc_min, soc), min(z_min, z), max(z_max, z)


@njit(cache=True, inline="always")
def _integrate(dist_int, t_in, viol_int, viol_t, stall_t, stall_int, unserved_int, dist, z, cl, unserved_w, dt_s,
               dt_h, radius_m, altitude_min_m, altitude_max_m, cl_max):  # fmt: skip
    """The time integrals over [t_k, t_k + dt) (left Riemann sums) after step k."""
    dist_int += dist * dt_s
    if dist <= radius_m:
        t_in += dt_s
    violation = max(0.0, z - altitude_max_m, altitude_min_m - z)
    if violation > 0.0:
        viol_int += violation * dt_s
        viol_t += dt_s
    if cl > cl_max:
        stall_t += dt_s
        stall_int += (cl / cl_max - 1.0) * dt_s
    unserved_int += unserved_w * dt_h
    return dist_int, t_in, viol_int, viol_t, stall_t, stall_int, unserved_int


@njit(cache=True, inline="always")
def _finish(out, n_steps, dt_s, dist_int, dist_max, t_in, soc_min, viol_int, viol_t, stall_t, stall_int, z_min, z_max,
            soc_final, dist_final, unserved_int, z_final):  # fmt: skip
    """Fill ``out`` (len(SUMMARY),) from the accumulated values."""
    out[tr.S_DURATION] = n_steps * dt_s
    out[tr.S_DISTANCE_INTEGRAL], out[tr.S_DISTANCE_MAX], out[tr.S_TIME_IN_STATION] = dist_int, dist_max, t_in
    out[tr.S_SOC_MIN], out[tr.S_ALTITUDE_VIOLATION_INTEGRAL], out[tr.S_ALTITUDE_VIOLATION_TIME] = (
        soc_min,
        viol_int,
        viol_t,
    )
    out[tr.S_STALL_TIME], out[tr.S_STALL_INTEGRAL] = stall_t, stall_int
    out[tr.S_ALTITUDE_MIN], out[tr.S_ALTITUDE_MAX], out[tr.S_SOC_FINAL] = z_min, z_max, soc_final
    out[tr.S_DISTANCE_FINAL] = dist_final
    out[tr.S_UNSERVED] = unserved_int
    out[tr.S_ALTITUDE_FINAL] = z_final


@njit(cache=True)
def _summarize(d, z, soc, cl, unserved_w, dt_s, radius_m, altitude_min_m, altitude_max_m, cl_max, out):
    n = d.shape[0] - 1
    dt_h = dt_s / 3600.0
    dist_int = t_in = viol_int = viol_t = stall_t = stall_int = unserved_int = 0.0
    dist_max, soc_min, z_min, z_max = 0.0, soc[0], z[0], z[0]
    for k in range(n + 1):
        dist_max, soc_min, z_min, z_max = _extrema(dist_max, soc_min, z_min, z_max, d[k], soc[k], z[k])
        if k == n:
            break
        dist_int, t_in, viol_int, viol_t, stall_t, stall_int, unserved_int = _integrate(
            dist_int, t_in, viol_int, viol_t, stall_t, stall_int, unserved_int, d[k], z[k], cl[k], unserved_w[k], dt_s,
            dt_h, radius_m, altitude_min_m, altitude_max_m, cl_max,
        )  # fmt: skip
    _finish(out, n, dt_s, dist_int, dist_max, t_in, soc_min, viol_int, viol_t, stall_t, stall_int, z_min, z_max,
            soc[n], d[n], unserved_int, z[n])  # fmt: skip


def summarize(data, dt_s, station, cl_max, channels=CHANNELS):
    """The summary (len(SUMMARY),) of a recorded trajectory ``data`` (T + 1, len(channels)),
    by the swarm kernel's own accumulation. ``station`` gives the radius and the altitude
    band, ``cl_max`` the stall limit."""
    cols = [np.ascontiguousarray(data[:, channels.index(name)], dtype=np.float64)
            for name in ("distance_m", "altitude_m", "soc", "cl", "unserved_w")]  # fmt: skip
    out = np.empty(len(tr.SUMMARY))
    _summarize(*cols, float(dt_s), station.radius_m, station.altitude_min_m, station.altitude_max_m, cl_max, out)
    return out


@njit(cache=True, parallel=True)
def _fly(
    controls,
    segment_s,
    segment_offset_s,
    n_steps,
    dt_s,
    start_h,
    x0_m,
    y0_m,
    z0_m,
    energy0_wh,
    temperature0_k,
    cycles0,
    airframe,
    battery,
    sun,
    guide,
    closed_loop,
    wind_kind,
    wind_params,
    wind_axes,
    wind_grids,
    wind_verticals,
    radius_m,
    altitude_min_m,
    altitude_max_m,
    trajectory,
    summary,
):
    n_particles, n_segments = controls.shape[0], controls.shape[1]
    n_members = wind_grids.shape[0]
    record = trajectory.shape[0] == n_particles * n_members
    dt_h = dt_s / 3600.0
    solar = np.empty(n_steps + 1)  # the sun depends on time only: once for the swarm
    beam = np.empty(n_steps + 1)  # tilting panels: eta A DNI and the sun's direction (north, east, up)
    sun_n, sun_e, sun_u = np.zeros(n_steps + 1), np.zeros(n_steps + 1), np.zeros(n_steps + 1)
    tilting = sun.model == GEOMETRIC and sun.tilting
    for k in range(n_steps + 1):
        solar[k] = solar_power_w(sun, start_h + k * dt_h)
        if sun.model == GEOMETRIC:
            beam[k], sun_n[k], sun_e[k], sun_u[k] = sun_beam(sun, start_h + k * dt_h)
    for i in prange(n_particles * n_members):  # trajectory i: schedule p in wind member m
        p, m = i // n_members, i % n_members
        grid, vertical = wind_grids[m], wind_verticals[m]
        x, y, z, energy, temperature, cycles = x0_m, y0_m, z0_m, energy0_wh, temperature0_k, cycles0
        dist_int = dist_max = t_in = viol_int = viol_t = stall_t = stall_int = unserved_int = 0.0
        soc_min = energy / battery.capacity_wh
        z_min = z_max = z
        psi_last = theta_last = z_last = math.nan  # trigonometry and density are reused while they hold
        side = 0.0  # the guidance's turn side, carried from step to step
        holding, surplus_w = False, 0.0  # the gravity rule's state: holding its height; the last step's spare power
        cos_psi = sin_psi = cos_theta = sin_theta = rho = mu = t_amb = 0.0
        for k in range(n_steps + 1):
            t_h = start_h + k * dt_h
            seg = min(int((k * dt_s + segment_offset_s) / segment_s), n_segments - 1)
            w_n, w_e = wind_velocity(wind_kind, wind_params, wind_axes, grid, x, y, z, t_h)
            w_up = vertical_wind(vertical, x, y, z, t_h)
            if z != z_last:
                (rho, mu, t_amb), z_last = air_state_scalar(z), z
            row_k = controls[p, seg]
            soc_now = energy / battery.capacity_wh
            full = is_full(battery, energy, temperature, cycles)
            if row_k[K_KIND] == DOCUMENT:
                # the document's schedule: heading and flight-path angle, blended by the guidance
                cmd = flight_command(guide, airframe, row_k, x, y, z, w_n, w_e, w_up, rho, mu, 0.0, 0.0, soc_now, full,
                                     surplus_w, holding, side, closed_loop, dt_s, dt_s)  # fmt: skip
                v, psi, theta = cmd.airspeed_mps, cmd.heading_rad, cmd.flight_path_rad
                alpha, beta, side = cmd.alpha, cmd.beta, cmd.side
                if psi != psi_last:
                    if alpha == 1.0:  # heading straight home: cos and sin of atan2(-y, -x) without trigonometry
                        d_home = math.sqrt(x * x + y * y)
                        cos_psi, sin_psi, psi_last = -x / d_home, -y / d_home, psi
                    else:
                        cos_psi, sin_psi, psi_last = math.cos(psi), math.sin(psi), psi
                if theta != theta_last:
                    cos_theta, sin_theta, theta_last = math.cos(theta), math.sin(theta), theta
                v_n = v * cos_theta * cos_psi + w_n
                v_e = v * cos_theta * sin_psi + w_e
                cl, cd, drag, prop_w, out_w = flight_power_turn(airframe, rho, v, cos_theta, sin_theta, 1.0, mu)
                if tilting:  # panels at the pitch attitude (flight path + angle of attack), wings level
                    cos_att, sin_att = small_cos_sin(theta + angle_of_attack_rad(airframe, cl))
                    cos_i = incidence(sun_n[k], sun_e[k], sun_u[k], cos_psi, sin_psi, cos_att, sin_att, 1.0, 0.0)
                    solar_w = panel_power_w(sun, beam[k] * max(0.0, cos_i))
                else:
                    solar_w = solar[k]
                dx, dy, tan_phi, level_prop_w = v_n * dt_s, v_e * dt_s, 0.0, math.inf
            else:
                # a pattern: the path law in the wind, its turns resolved in sub-steps, the altitude target
                n_sub = pattern_substeps(row_k, w_n, w_e, dt_s)
                cmd = flight_command(guide, airframe, row_k, x, y, z, w_n, w_e, w_up, rho, mu, sun_n[k], sun_e[k],
                                     soc_now, full, surplus_w, holding, side, closed_loop, dt_s / n_sub,
                                     dt_s)  # fmt: skip
                v, level_prop_w, holding = cmd.airspeed_mps, cmd.level_prop_w, cmd.holding
                (cos_psi, sin_psi, tan_phi, sin_theta, cos_theta, cl, cd, drag, prop_w, out_w, solar_w, dx,
                 dy, side) = pattern_step(guide, airframe, row_k, cmd, n_sub, x, y, w_n, w_e, w_up, rho, mu, sun_n[k],
                                    sun_e[k], sun_u[k], beam[k], solar[k], sun, dt_s)  # fmt: skip
                psi = wrap_2pi(math.atan2(sin_psi, cos_psi)) if record else 0.0
                theta, alpha, beta = math.asin(sin_theta), 0.0, 0.0
                psi_last = theta_last = math.nan
                v_n = v * cos_theta * cos_psi + w_n
                v_e = v * cos_theta * sin_psi + w_e
            pack, curt_w, loss_w, unserved_w, heater_w, volt, amp = pack_step(
                battery, PackState(energy, temperature, cycles), solar_w, out_w, t_amb, dt_h
            )
            out_w += heater_w  # the heater is a load on the bus
            surplus_w = curt_w + max(0.0, prop_w - level_prop_w)  # what the gravity rule may climb with next
            v_z = v * sin_theta + w_up  # over the ground: the climb through the air and the air's own
            dist = math.sqrt(x * x + y * y)
            soc = energy / battery.capacity_wh
            dist_max, soc_min, z_min, z_max = _extrema(dist_max, soc_min, z_min, z_max, dist, soc, z)
            if record:
                row = trajectory[i, k]
                row[tr.C_TIME], row[tr.C_X], row[tr.C_Y], row[tr.C_Z], row[tr.C_DIST] = t_h, x, y, z, dist
                row[tr.C_V], row[tr.C_PSI], row[tr.C_THETA] = v, psi, theta
                row[tr.C_VN], row[tr.C_VE], row[tr.C_VZ], row[tr.C_WN], row[tr.C_WE] = v_n, v_e, v_z, w_n, w_e
                row[tr.C_RHO], row[tr.C_CL], row[tr.C_CD], row[tr.C_DRAG] = rho, cl, cd, drag
                row[tr.C_SOLAR], row[tr.C_PROP], row[tr.C_OUT] = solar_w, prop_w, out_w
                row[tr.C_CURT], row[tr.C_LOSS], row[tr.C_UNSERVED] = curt_w, loss_w, unserved_w
                row[tr.C_ENERGY], row[tr.C_SOC], row[tr.C_SEG] = energy, soc, seg
                row[tr.C_ALPHA], row[tr.C_BETA], row[tr.C_VOLT], row[tr.C_AMP] = alpha, beta, volt, amp
                row[tr.C_BANK] = math.atan(tan_phi)
                row[tr.C_POTENTIAL] = potential_energy_wh(airframe, z, altitude_min_m)
                row[tr.C_WU] = w_up
                row[tr.C_TEMP], row[tr.C_HEATER], row[tr.C_CYCLES] = temperature, heater_w, cycles
            if k == n_steps:
                break
            dist_int, t_in, viol_int, viol_t, stall_t, stall_int, unserved_int = _integrate(
                dist_int, t_in, viol_int, viol_t, stall_t, stall_int, unserved_int, dist, z, cl, unserved_w, dt_s, dt_h,
                radius_m, altitude_min_m, altitude_max_m, airframe.cl_max,
            )  # fmt: skip
            x += dx
            y += dy
            z += v_z * dt_s
            energy, temperature, cycles = pack
        _finish(summary[i], n_steps, dt_s, dist_int, dist_max, t_in, soc_min, viol_int, viol_t, stall_t, stall_int,
                z_min, z_max, energy / battery.capacity_wh, math.sqrt(x * x + y * y), unserved_int, z)  # fmt: skip


def command_rows(controls):
    """(P, K, N_COMMAND) command rows of (P, K, 3) format-1 controls (airspeed, heading,
    pitch; K_KIND = DOCUMENT) or of (P, K, N_COMMAND) rows as they are."""
    controls = np.asarray(controls, dtype=float)
    if controls.ndim == 3 and controls.shape[2] == N_COMMAND:
        return np.ascontiguousarray(controls)
    if controls.ndim != 3 or controls.shape[2] != 3:
        raise ValueError(f"controls must have shape (P, K, 3) or (P, K, {N_COMMAND}), got {controls.shape}")
    rows = np.zeros(controls.shape[:2] + (N_COMMAND,))
    rows[..., K_KIND] = DOCUMENT
    for column, k in zip((K_AIRSPEED, K_HEADING, K_PITCH), range(3)):
        rows[..., column] = controls[..., k]
    return rows


def step_count(duration_h, time_step_s):
    """Number of steps covering ``duration_h`` with steps as close to ``time_step_s`` as fits."""
    return max(1, int(round(duration_h * 3600.0 / time_step_s)))


def fly_swarm(
    scenario, controls, segment_h, closed_loop=None, record=False, hours=None, wind=None, start=None, offset_h=0.0
):
    """Fly P schedules at once, in one wind field or in each of a set of M.

    controls: (P, K, 3) array of (airspeed [m/s], heading [rad], pitch [rad]) per segment
    (format 1), or (P, K, N_COMMAND) command rows (``guidance.K_...``: patterns), each
    segment ``segment_h`` hours long, segment 0 starting at ``start.time_h``; the
    horizon is ``hours``, by default K segment_h (past the last segment its command holds).
    wind: a wind field, or a ``WindSet`` of M fields (default: the scenario's forecast).
    start: the ``FlightState`` the flights start from (default: the mission's start).
    offset_h: how far into the schedule the flights start (a plan made earlier) [h].
    Returns (summary, trajectory): summary (P, len(SUMMARY)) for one field, (P, M,
    len(SUMMARY)) for a set; trajectory (P[, M], T + 1, len(CHANNELS)), or None without
    ``record``.
    """
    controls = command_rows(controls)
    n_p, n_seg = controls.shape[:2]
    if closed_loop is None:
        closed_loop = scenario.mission.closed_loop
    wind = scenario.weather.forecast if wind is None else wind
    wind_set = wind if isinstance(wind, WindSet) else wind.as_set()
    start = initial_state(scenario) if start is None else start
    temperature0 = (
        scenario.battery.initial_temperature_k if math.isnan(start.pack_temperature_k) else (start.pack_temperature_k)
    )
    horizon_h = n_seg * segment_h if hours is None else float(hours)
    n_steps = step_count(horizon_h, scenario.mission.time_step_s)
    dt_s = horizon_h * 3600.0 / n_steps
    n_traj = n_p * wind_set.size
    trajectory = np.empty((n_traj, n_steps + 1, len(CHANNELS)) if record else (0, 0, len(CHANNELS)))
    summary = np.empty((n_traj, len(SUMMARY)))
    st, b = scenario.station, scenario.battery
    # hand trajectories to the threads a few at a time: their cost differs by 5x (guidance
    # busy or not), and the default static split can leave one thread with all the dear ones
    with numba.parallel_chunksize(CHUNK_PARTICLES):
        _fly(
            controls, segment_h * 3600.0, offset_h * 3600.0, n_steps, dt_s,
            *(float(v) for v in (start.time_h, start.x_m, start.y_m, start.altitude_m, start.energy_wh, temperature0,
                                 start.pack_cycles)),
            scenario.airframe, b, scenario.sun, scenario.guidance, bool(closed_loop),
            wind_set.kind, wind_set.params, wind_set.axes, wind_set.grids, wind_set.verticals,
            st.radius_m, st.altitude_min_m, st.altitude_max_m, trajectory, summary,
        )  # fmt: skip
    shape = (n_p,) if wind_set is not wind else (n_p, wind_set.size)
    summary = summary.reshape(*shape, len(SUMMARY))
    return summary, (trajectory.reshape(*shape, n_steps + 1, len(CHANNELS)) if record else None)


def initial_state(scenario):
    """The mission's start: over the station at the initial altitude and SoC, at the start time."""
    b = scenario.battery
    return FlightState(scenario.mission.start_time_h, 0.0, 0.0, scenario.station.initial_altitude_m,
                       b.initial_soc * b.capacity_wh, b.initial_temperature_k, b.initial_cycles)  # fmt: skip


def simulate_schedule(scenario, schedule, closed_loop=None, hours=None, wind=None, start=None, offset_h=0.0):
    """Fly one schedule in the kinematic model (for ``hours``, default its horizon), in
    ``wind`` (default: the scenario's forecast) from ``start`` (default: the mission's),
    ``offset_h`` into the schedule."""
    summary, traj = fly_swarm(
        scenario, schedule.controls()[None], schedule.segment_h, closed_loop, True, hours, wind, start, offset_h
    )
    if closed_loop is None:
        closed_loop = scenario.mission.closed_loop
    horizon_h = schedule.duration_h if hours is None else float(hours)
    return Trajectory(traj[0], summary[0], horizon_h * 3600.0 / (traj.shape[1] - 1), bool(closed_loop))

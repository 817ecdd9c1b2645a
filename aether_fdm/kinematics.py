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

from . import trajectory as tr
from .aerodynamics import flight_power_cs
from .atmosphere import density_scalar
from .battery import battery_step
from .guidance import guidance
from .solar import GEOMETRIC, solar_power_w, sun_beam
from .trajectory import CHANNELS, SUMMARY, FlightState, Trajectory
from .winds.fields import WindSet, wind_velocity

CHUNK_PARTICLES = 2  # trajectories per scheduling chunk of the parallel swarm loop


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
    airframe,
    battery,
    sun,
    guide,
    closed_loop,
    wind_kind,
    wind_params,
    wind_axes,
    wind_grids,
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
    sun_n, sun_e, sun_u = np.empty(n_steps + 1), np.empty(n_steps + 1), np.empty(n_steps + 1)
    tilting = sun.model == GEOMETRIC and sun.tilting
    for k in range(n_steps + 1):
        solar[k] = solar_power_w(sun, start_h + k * dt_h)
        if tilting:
            beam[k], sun_n[k], sun_e[k], sun_u[k] = sun_beam(sun, start_h + k * dt_h)
    for i in prange(n_particles * n_members):  # trajectory i: schedule p in wind member m
        p, m = i // n_members, i % n_members
        grid = wind_grids[m]
        x, y, z, energy = x0_m, y0_m, z0_m, energy0_wh
        dist_int = dist_max = t_in = viol_int = viol_t = stall_t = stall_int = unserved_int = 0.0
        soc_min = energy / battery.capacity_wh
        z_min = z_max = z
        psi_last = theta_last = z_last = math.nan  # trigonometry and density are reused while they hold
        side = 0.0  # the guidance's turn side, carried from step to step
        cos_psi = sin_psi = cos_theta = sin_theta = rho = 0.0
        for k in range(n_steps + 1):
            t_h = start_h + k * dt_h
            seg = min(int((k * dt_s + segment_offset_s) / segment_s), n_segments - 1)
            v_cmd, psi_cmd, theta_cmd = controls[p, seg, 0], controls[p, seg, 1], controls[p, seg, 2]
            if closed_loop:
                v, psi, theta, alpha, beta, side = guidance(guide, v_cmd, psi_cmd, theta_cmd, x, y, z, side)
            else:
                v, psi, theta, alpha, beta = v_cmd, psi_cmd, theta_cmd, 0.0, 0.0
            if psi != psi_last:
                if alpha == 1.0:  # heading straight home: cos and sin of atan2(-y, -x) without trigonometry
                    d_home = math.sqrt(x * x + y * y)
                    cos_psi, sin_psi, psi_last = -x / d_home, -y / d_home, psi
                else:
                    cos_psi, sin_psi, psi_last = math.cos(psi), math.sin(psi), psi
            if theta != theta_last:
                cos_theta, sin_theta, theta_last = math.cos(theta), math.sin(theta), theta
            w_n, w_e = wind_velocity(wind_kind, wind_params, wind_axes, grid, x, y, z, t_h)
            v_n = v * cos_theta * cos_psi + w_n
            v_e = v * cos_theta * sin_psi + w_e
            v_z = v * sin_theta
            if z != z_last:
                rho, z_last = density_scalar(z), z
            cl, cd, drag, prop_w, out_w = flight_power_cs(airframe, rho, v, cos_theta, sin_theta)
            if tilting:  # panels at the flight-path angle along the heading, wings level (module doc)
                cos_i = cos_theta * sun_u[k] - sin_theta * (cos_psi * sun_n[k] + sin_psi * sun_e[k])
                solar_w = beam[k] * max(0.0, cos_i)
            else:
                solar_w = solar[k]
            energy_next, curt_w, loss_w, unserved_w, volt, amp = battery_step(battery, energy, solar_w, out_w, dt_h)
            dist = math.sqrt(x * x + y * y)
            soc = energy / battery.capacity_wh
            dist_max = max(dist_max, dist)
            soc_min = min(soc_min, soc)
            z_min = min(z_min, z)
            z_max = max(z_max, z)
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
            if k == n_steps:
                break
            # Time integrals over [t_k, t_k + dt) (left Riemann sums).
            dist_int += dist * dt_s
            if dist <= radius_m:
                t_in += dt_s
            violation = max(0.0, z - altitude_max_m, altitude_min_m - z)
            if violation > 0.0:
                viol_int += violation * dt_s
                viol_t += dt_s
            if cl > airframe.cl_max:
                stall_t += dt_s
                stall_int += (cl / airframe.cl_max - 1.0) * dt_s
            unserved_int += unserved_w * dt_h
            x += v_n * dt_s
            y += v_e * dt_s
            z += v_z * dt_s
            energy = energy_next
        out = summary[i]
        out[tr.S_DURATION] = n_steps * dt_s
        out[tr.S_DISTANCE_INTEGRAL], out[tr.S_DISTANCE_MAX], out[tr.S_TIME_IN_STATION] = dist_int, dist_max, t_in
        out[tr.S_SOC_MIN], out[tr.S_ALTITUDE_VIOLATION_INTEGRAL], out[tr.S_ALTITUDE_VIOLATION_TIME] = (
            soc_min,
            viol_int,
            viol_t,
        )
        out[tr.S_STALL_TIME], out[tr.S_STALL_INTEGRAL] = stall_t, stall_int
        out[tr.S_ALTITUDE_MIN], out[tr.S_ALTITUDE_MAX], out[tr.S_SOC_FINAL] = z_min, z_max, energy / battery.capacity_wh
        out[tr.S_DISTANCE_FINAL] = math.sqrt(x * x + y * y)
        out[tr.S_UNSERVED] = unserved_int


def step_count(duration_h, time_step_s):
    """Number of steps covering ``duration_h`` with steps as close to ``time_step_s`` as fits."""
    return max(1, int(round(duration_h * 3600.0 / time_step_s)))


def fly_swarm(
    scenario, controls, segment_h, closed_loop=None, record=False, hours=None, wind=None, start=None, offset_h=0.0
):
    """Fly P schedules at once, in one wind field or in each of a set of M.

    controls: (P, K, 3) array of (airspeed [m/s], heading [rad], pitch [rad]) per segment,
    each segment ``segment_h`` hours long, segment 0 starting at ``start.time_h``; the
    horizon is ``hours``, by default K segment_h (past the last segment its command holds).
    wind: a wind field, or a ``WindSet`` of M fields (default: the scenario's forecast).
    start: the ``FlightState`` the flights start from (default: the mission's start).
    offset_h: how far into the schedule the flights start (a plan made earlier) [h].
    Returns (summary, trajectory): summary (P, len(SUMMARY)) for one field, (P, M,
    len(SUMMARY)) for a set; trajectory (P[, M], T + 1, len(CHANNELS)), or None without
    ``record``.
    """
    controls = np.ascontiguousarray(controls, dtype=float)
    if controls.ndim != 3 or controls.shape[2] != 3:
        raise ValueError(f"controls must have shape (P, K, 3), got {controls.shape}")
    n_p, n_seg = controls.shape[:2]
    if closed_loop is None:
        closed_loop = scenario.mission.closed_loop
    wind = scenario.weather.forecast if wind is None else wind
    wind_set = wind if isinstance(wind, WindSet) else wind.as_set()
    start = initial_state(scenario) if start is None else start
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
            start.time_h, start.x_m, start.y_m, start.altitude_m, start.energy_wh,
            scenario.airframe, b, scenario.sun, scenario.guidance, bool(closed_loop),
            wind_set.kind, wind_set.params, wind_set.axes, wind_set.grids,
            st.radius_m, st.altitude_min_m, st.altitude_max_m, trajectory, summary,
        )  # fmt: skip
    shape = (n_p,) if wind_set is not wind else (n_p, wind_set.size)
    summary = summary.reshape(*shape, len(SUMMARY))
    return summary, (trajectory.reshape(*shape, n_steps + 1, len(CHANNELS)) if record else None)


def initial_state(scenario):
    """The mission's start: over the station at the initial altitude and SoC, at the start time."""
    b = scenario.battery
    return FlightState(
        scenario.mission.start_time_h, 0.0, 0.0, scenario.station.initial_altitude_m, b.initial_soc * b.capacity_wh
    )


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

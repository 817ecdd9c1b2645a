"""The kinematic planning model, simulated for a whole swarm of schedules at once.

State: position x north, y east, z up [m] and stored energy E [Wh]. Per step of dt:
1. the schedule segment gives the command (V, psi, theta); the guidance layer blends it;
2. ground velocity = air velocity + wind:
   v_n = V cos(theta) cos(psi) + W_n,  v_e = V cos(theta) sin(psi) + W_e,  v_z = V sin(theta);
3. the drag polar at the ISA density of z gives P_out; the sun gives P_in;
4. the battery integrates P_in - P_out (saturating, with curtailed and unserved power);
5. explicit Euler: x += v_n dt, y += v_e dt, z += v_z dt.
Row k of a recorded trajectory holds the state at t_k = k dt and the rates and powers that
act over [t_k, t_k + dt); the last row (t = horizon) holds the final state and the rates
that would act next, which no integral counts.
"""

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from .aerodynamics import flight_power_cs
from .atmosphere import density_scalar
from .battery import battery_step
from .guidance import guidance
from .solar import solar_power_w
from .wind import wind_velocity

CHUNK_PARTICLES = 2  # particles per scheduling chunk of the parallel swarm loop

# Trajectory channels, in SI units and radians.
CHANNELS = (
    "time_h", "x_m", "y_m", "altitude_m", "distance_m",
    "airspeed_mps", "heading_rad", "pitch_rad",
    "ground_north_mps", "ground_east_mps", "climb_mps", "wind_north_mps", "wind_east_mps",
    "density_kgpm3", "cl", "cd", "drag_n",
    "solar_w", "prop_w", "out_w", "curtailed_w", "loss_w", "unserved_w",
    "energy_wh", "soc", "alpha", "beta", "segment",
)  # fmt: skip
(C_TIME, C_X, C_Y, C_Z, C_DIST, C_V, C_PSI, C_THETA, C_VN, C_VE, C_VZ, C_WN, C_WE,
 C_RHO, C_CL, C_CD, C_DRAG, C_SOLAR, C_PROP, C_OUT, C_CURT, C_LOSS, C_UNSERVED,
 C_ENERGY, C_SOC, C_ALPHA, C_BETA, C_SEG) = range(len(CHANNELS))  # fmt: skip

# Per-schedule summary, accumulated while flying (what the cost needs).
SUMMARY = (
    "duration_s", "distance_integral_m_s", "distance_max_m", "time_in_station_s", "soc_min",
    "altitude_violation_integral_m_s", "altitude_violation_time_s",
    "stall_time_s", "stall_integral_s", "altitude_min_m", "altitude_max_m", "soc_final", "distance_final_m",
)  # fmt: skip
(S_DURATION, S_DISTANCE_INTEGRAL, S_DISTANCE_MAX, S_TIME_IN_STATION, S_SOC_MIN,
 S_ALTITUDE_VIOLATION_INTEGRAL, S_ALTITUDE_VIOLATION_TIME, S_STALL_TIME, S_STALL_INTEGRAL,
 S_ALTITUDE_MIN, S_ALTITUDE_MAX, S_SOC_FINAL, S_DISTANCE_FINAL) = range(len(SUMMARY))  # fmt: skip


@njit(cache=True, parallel=True)
def _fly(
    controls,
    segment_s,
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
    radius_m,
    altitude_min_m,
    altitude_max_m,
    trajectory,
    summary,
):
    n_particles, n_segments = controls.shape[0], controls.shape[1]
    record = trajectory.shape[0] == n_particles
    dt_h = dt_s / 3600.0
    solar = np.empty(n_steps + 1)  # the sun depends on time only: once for the swarm
    for k in range(n_steps + 1):
        solar[k] = solar_power_w(sun, start_h + k * dt_h)
    for p in prange(n_particles):
        x, y, z, energy = x0_m, y0_m, z0_m, energy0_wh
        dist_int = dist_max = t_in = viol_int = viol_t = stall_t = stall_int = 0.0
        soc_min = energy / battery.capacity_wh
        z_min = z_max = z
        psi_last = theta_last = z_last = math.nan  # trigonometry and density are reused while they hold
        cos_psi = sin_psi = cos_theta = sin_theta = rho = 0.0
        for k in range(n_steps + 1):
            t_h = start_h + k * dt_h
            seg = min(int(k * dt_s / segment_s), n_segments - 1)
            v_cmd, psi_cmd, theta_cmd = controls[p, seg, 0], controls[p, seg, 1], controls[p, seg, 2]
            if closed_loop:
                v, psi, theta, alpha, beta = guidance(guide, v_cmd, psi_cmd, theta_cmd, x, y, z)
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
            w_n, w_e = wind_velocity(wind_kind, wind_params, x, y, z, t_h)
            v_n = v * cos_theta * cos_psi + w_n
            v_e = v * cos_theta * sin_psi + w_e
            v_z = v * sin_theta
            if z != z_last:
                rho, z_last = density_scalar(z), z
            cl, cd, drag, prop_w, out_w = flight_power_cs(airframe, rho, v, cos_theta, sin_theta)
            solar_w = solar[k]
            energy_next, curt_w, loss_w, unserved_w = battery_step(battery, energy, solar_w, out_w, dt_h)
            dist = math.sqrt(x * x + y * y)
            soc = energy / battery.capacity_wh
            dist_max = max(dist_max, dist)
            soc_min = min(soc_min, soc)
            z_min = min(z_min, z)
            z_max = max(z_max, z)
            if record:
                row = trajectory[p, k]
                row[C_TIME], row[C_X], row[C_Y], row[C_Z], row[C_DIST] = t_h, x, y, z, dist
                row[C_V], row[C_PSI], row[C_THETA] = v, psi, theta
                row[C_VN], row[C_VE], row[C_VZ], row[C_WN], row[C_WE] = v_n, v_e, v_z, w_n, w_e
                row[C_RHO], row[C_CL], row[C_CD], row[C_DRAG] = rho, cl, cd, drag
                row[C_SOLAR], row[C_PROP], row[C_OUT] = solar_w, prop_w, out_w
                row[C_CURT], row[C_LOSS], row[C_UNSERVED] = curt_w, loss_w, unserved_w
                row[C_ENERGY], row[C_SOC], row[C_ALPHA], row[C_BETA], row[C_SEG] = energy, soc, alpha, beta, seg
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
            x += v_n * dt_s
            y += v_e * dt_s
            z += v_z * dt_s
            energy = energy_next
        out = summary[p]
        out[S_DURATION] = n_steps * dt_s
        out[S_DISTANCE_INTEGRAL], out[S_DISTANCE_MAX], out[S_TIME_IN_STATION] = dist_int, dist_max, t_in
        out[S_SOC_MIN], out[S_ALTITUDE_VIOLATION_INTEGRAL], out[S_ALTITUDE_VIOLATION_TIME] = soc_min, viol_int, viol_t
        out[S_STALL_TIME], out[S_STALL_INTEGRAL] = stall_t, stall_int
        out[S_ALTITUDE_MIN], out[S_ALTITUDE_MAX], out[S_SOC_FINAL] = z_min, z_max, energy / battery.capacity_wh
        out[S_DISTANCE_FINAL] = math.sqrt(x * x + y * y)


def step_count(duration_h, time_step_s):
    """Number of steps covering ``duration_h`` with steps as close to ``time_step_s`` as fits."""
    return max(1, int(round(duration_h * 3600.0 / time_step_s)))


def fly_swarm(scenario, controls, segment_h, closed_loop=None, record=False, hours=None):
    """Fly P schedules at once.

    controls: (P, K, 3) array of (airspeed [m/s], heading [rad], pitch [rad]) per segment,
    each segment ``segment_h`` hours long; the horizon is ``hours``, by default K segment_h
    (past the last segment its command holds).
    Returns (summary (P, len(SUMMARY)), trajectory (P, T + 1, len(CHANNELS)) or None).
    """
    controls = np.ascontiguousarray(controls, dtype=float)
    if controls.ndim != 3 or controls.shape[2] != 3:
        raise ValueError(f"controls must have shape (P, K, 3), got {controls.shape}")
    n_p, n_seg = controls.shape[:2]
    if closed_loop is None:
        closed_loop = scenario.mission.closed_loop
    horizon_h = n_seg * segment_h if hours is None else float(hours)
    n_steps = step_count(horizon_h, scenario.mission.time_step_s)
    dt_s = horizon_h * 3600.0 / n_steps
    trajectory = np.empty((n_p, n_steps + 1, len(CHANNELS)) if record else (0, 0, len(CHANNELS)))
    summary = np.empty((n_p, len(SUMMARY)))
    st, b = scenario.station, scenario.battery
    # hand particles to the threads a few at a time: their cost differs by 5x (guidance busy
    # or not), and the default static split can leave one thread with all the dear ones
    with numba.parallel_chunksize(CHUNK_PARTICLES):
        _fly(
            controls,
            segment_h * 3600.0,
            n_steps,
            dt_s,
            scenario.mission.start_time_h,
            0.0,
            0.0,
            st.initial_altitude_m,
            b.initial_soc * b.capacity_wh,
            scenario.airframe,
            b,
            scenario.sun,
            scenario.guidance,
            bool(closed_loop),
            scenario.wind.kind,
            scenario.wind.params,
            st.radius_m,
            st.altitude_min_m,
            st.altitude_max_m,
            trajectory,
            summary,
        )
    return summary, (trajectory if record else None)


@dataclass(frozen=True)
class Trajectory:
    """A flown schedule: ``data`` (T + 1, len(channels)) in SI units, and its summary.

    Every channel is an attribute (``traj.altitude_m``, ``traj.soc`` ...); ``dt_s`` is the
    step, ``closed_loop`` whether the guidance layer was on. The kinematic model records
    ``CHANNELS``; the 6-DoF flight records more channels after the same ones.
    """

    data: np.ndarray
    summary: np.ndarray
    dt_s: float
    closed_loop: bool
    channels: tuple = CHANNELS

    def __getattr__(self, name):
        if name.startswith("__") or name in ("data", "channels"):  # not set yet (copy, unpickling)
            raise AttributeError(name)
        try:
            return self.data[:, self.channels.index(name)]
        except ValueError:
            raise AttributeError(name) from None

    @property
    def n_steps(self):
        return self.data.shape[0] - 1


def summarize(scenario, data, dt_s, channels=CHANNELS):
    """The flight summary of a recorded trajectory, as the simulator accumulates it
    (for trajectories flown elsewhere, e.g. in 6-DoF)."""
    col = {name: data[:, channels.index(name)] for name in ("distance_m", "altitude_m", "soc", "cl")}
    n = data.shape[0] - 1
    st = scenario.station
    d, z, cl = col["distance_m"], col["altitude_m"], col["cl"]
    violation = np.maximum(0.0, np.maximum(z[:n] - st.altitude_max_m, st.altitude_min_m - z[:n]))
    excess = np.where(cl[:n] > scenario.airframe.cl_max, cl[:n] / scenario.airframe.cl_max - 1.0, 0.0)
    out = np.empty(len(SUMMARY))
    out[S_DURATION] = n * dt_s
    out[S_DISTANCE_INTEGRAL] = np.sum(d[:n]) * dt_s
    out[S_DISTANCE_MAX] = np.max(d)
    out[S_TIME_IN_STATION] = np.count_nonzero(d[:n] <= st.radius_m) * dt_s
    out[S_SOC_MIN] = np.min(col["soc"])
    out[S_ALTITUDE_VIOLATION_INTEGRAL] = np.sum(violation) * dt_s
    out[S_ALTITUDE_VIOLATION_TIME] = np.count_nonzero(violation > 0) * dt_s
    out[S_STALL_TIME] = np.count_nonzero(excess > 0) * dt_s
    out[S_STALL_INTEGRAL] = np.sum(excess) * dt_s
    out[S_ALTITUDE_MIN], out[S_ALTITUDE_MAX] = np.min(z), np.max(z)
    out[S_SOC_FINAL] = col["soc"][-1]
    out[S_DISTANCE_FINAL] = d[-1]
    return out


def simulate_schedule(scenario, schedule, closed_loop=None, hours=None):
    """Fly one schedule in the kinematic model (for ``hours``, default its horizon)."""
    summary, traj = fly_swarm(scenario, schedule.controls()[None], schedule.segment_h, closed_loop, True, hours)
    if closed_loop is None:
        closed_loop = scenario.mission.closed_loop
    horizon_h = schedule.duration_h if hours is None else float(hours)
    return Trajectory(traj[0], summary[0], horizon_h * 3600.0 / (traj.shape[1] - 1), bool(closed_loop))

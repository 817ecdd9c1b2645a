"""The trajectory schema: recorded channels, the per-flight summary, and ``Trajectory``.

Both models record the same channels (the 6-DoF flight adds its own after them) and the
same summary, so metrics, costs, files, plots and telemetry read one schema. This module
imports neither numba nor JSBSim.

Row k of a recorded trajectory holds the state at t_k = k dt and the rates and powers that
act over [t_k, t_k + dt); the last row holds the final state and the rates that would act
next, which no integral counts. Time integrals are left Riemann sums over rows 0..T-1;
extremes include the final row.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


class FlightState(NamedTuple):
    """Where a flight is: the state a flight or a plan starts from."""

    time_h: float  # model time [h after local solar midnight of day 0]
    x_m: float  # north of the station [m]
    y_m: float  # east of the station [m]
    altitude_m: float  # geometric altitude [m]
    energy_wh: float  # stored energy [Wh]


LONG_FLIGHT_H = 48.0  # a longer flight replans only when its plan no longer holds, and records less often
LONG_RECORD_S = 60.0  # a long 6-DoF flight's record: a row a minute (the powers averaged over it) [s]

# Trajectory channels, in SI units and radians.
CHANNELS = (
    "time_h", "x_m", "y_m", "altitude_m", "distance_m",
    "airspeed_mps", "heading_rad", "pitch_rad",
    "ground_north_mps", "ground_east_mps", "climb_mps", "wind_north_mps", "wind_east_mps",
    "density_kgpm3", "cl", "cd", "drag_n",
    "solar_w", "prop_w", "out_w", "curtailed_w", "loss_w", "unserved_w",
    "energy_wh", "soc", "alpha", "beta", "segment", "pack_voltage_v", "pack_current_a",
    "bank_rad", "potential_wh",
)  # fmt: skip
(C_TIME, C_X, C_Y, C_Z, C_DIST, C_V, C_PSI, C_THETA, C_VN, C_VE, C_VZ, C_WN, C_WE,
 C_RHO, C_CL, C_CD, C_DRAG, C_SOLAR, C_PROP, C_OUT, C_CURT, C_LOSS, C_UNSERVED,
 C_ENERGY, C_SOC, C_ALPHA, C_BETA, C_SEG, C_VOLT, C_AMP, C_BANK, C_POTENTIAL) = range(len(CHANNELS))  # fmt: skip

# The channels a 6-DoF flight records after CHANNELS.
FDM_EXTRA = (
    "airspeed_cmd_mps", "heading_cmd_rad", "pitch_cmd_rad", "roll_rad", "pitch_attitude_rad",
    "angle_of_attack_rad", "eas_mps", "throttle", "motor_w", "shaft_w", "stall_speed_mps",
    "stall_protection", "bank_limited", "power_limited", "throttle_saturated", "power_available",
)  # fmt: skip
FDM_CHANNELS = CHANNELS + FDM_EXTRA
FDM_INDEX = {name: i for i, name in enumerate(FDM_CHANNELS)}

# Per-flight summary: what the cost and the headline metrics need. The swarm kernel
# accumulates it while flying; ``kinematics.summarize`` computes it, the same way, from a recorded trajectory.
SUMMARY = (
    "duration_s", "distance_integral_m_s", "distance_max_m", "time_in_station_s", "soc_min",
    "altitude_violation_integral_m_s", "altitude_violation_time_s",
    "stall_time_s", "stall_integral_s", "altitude_min_m", "altitude_max_m", "soc_final", "distance_final_m",
    "unserved_wh", "altitude_final_m",
)  # fmt: skip
(S_DURATION, S_DISTANCE_INTEGRAL, S_DISTANCE_MAX, S_TIME_IN_STATION, S_SOC_MIN,
 S_ALTITUDE_VIOLATION_INTEGRAL, S_ALTITUDE_VIOLATION_TIME, S_STALL_TIME, S_STALL_INTEGRAL,
 S_ALTITUDE_MIN, S_ALTITUDE_MAX, S_SOC_FINAL, S_DISTANCE_FINAL, S_UNSERVED,
 S_ALTITUDE_FINAL) = range(len(SUMMARY))  # fmt: skip


@dataclass(frozen=True)
class Trajectory:
    """A flown schedule: ``data`` (T + 1, len(channels)) in SI units, and its summary.

    Every channel is an attribute (``traj.altitude_m``, ``traj.soc`` ...); ``dt_s`` is the
    step, ``closed_loop`` whether the guidance layer was on. The kinematic model records
    ``CHANNELS``; the 6-DoF flight records ``FDM_CHANNELS``.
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

"""The penalised cost J_total = J_tracking + J_battery + J_distance + J_altitude (+ J_stall).

Terms and units (all dimensionless numbers once multiplied by their weights):
- J_tracking = integral of d(t) dt over the horizon                        [km h]
- J_battery  = lambda_soc max(0, SoC_floor - SoC_min)^2                    SoC in percentage points
- J_distance = lambda_dist max(0, d_max - R)^2 + lambda_avg max(0, d_avg - d_avg_limit)^2   [km]
- J_altitude = lambda_alt (integral of the band violation dt)^2 + lambda_count N_viol
               violation in [km h]; N_viol = time outside the band in minutes (the number of
               violating steps at the default 1-minute step, independent of the step)
- J_stall    = lambda_stall (integral of max(0, CL / CL_max - 1) dt)^2      [h], only when
               the scenario enables the stall penalty
- J_periodic = lambda_periodic (max(0, SoC_0 - SoC_end)^2 + d_end^2)       SoC in percentage
               points, d_end in km; only with ``periodic``: the horizon must end with at least
               the SoC it started with, back over the station, so the day can repeat
"""

import numpy as np

from . import trajectory as tr


def cost_terms(summary, weights, min_soc, radius_m, initial_soc=None):
    """Cost terms for one summary (S,) or a swarm of summaries (P, S); see the module doc.
    ``initial_soc`` [fraction] is needed when ``weights.periodic``."""
    s = np.asarray(summary, dtype=float)
    duration_s = s[..., tr.S_DURATION]
    tracking = s[..., tr.S_DISTANCE_INTEGRAL] / 1000.0 / 3600.0
    soc_short_pp = np.maximum(0.0, 100.0 * (min_soc - s[..., tr.S_SOC_MIN]))
    battery = weights.lambda_soc * soc_short_pp**2
    over_max_km = np.maximum(0.0, (s[..., tr.S_DISTANCE_MAX] - radius_m) / 1000.0)
    avg_m = s[..., tr.S_DISTANCE_INTEGRAL] / duration_s
    over_avg_km = np.maximum(0.0, (avg_m - weights.avg_limit_m) / 1000.0)
    distance = weights.lambda_dist * over_max_km**2 + weights.lambda_avg * over_avg_km**2
    violation_km_h = s[..., tr.S_ALTITUDE_VIOLATION_INTEGRAL] / 1000.0 / 3600.0
    altitude = (
        weights.lambda_alt * violation_km_h**2 + weights.lambda_count * s[..., tr.S_ALTITUDE_VIOLATION_TIME] / 60.0
    )
    stall = np.zeros_like(tracking)
    if weights.stall_penalty:
        stall = weights.lambda_stall * (s[..., tr.S_STALL_INTEGRAL] / 3600.0) ** 2
    periodic = np.zeros_like(tracking)
    if weights.periodic:
        soc_lost_pp = np.maximum(0.0, 100.0 * (initial_soc - s[..., tr.S_SOC_FINAL]))
        periodic = weights.lambda_periodic * (soc_lost_pp**2 + (s[..., tr.S_DISTANCE_FINAL] / 1000.0) ** 2)
    total = tracking + battery + distance + altitude + stall + periodic
    return {
        "tracking": tracking,
        "battery": battery,
        "distance": distance,
        "altitude": altitude,
        "stall": stall,
        "periodic": periodic,
        "total": total,
    }

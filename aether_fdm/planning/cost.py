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

Energy plans (``optimizer.plan = "energy"``, patterns) maximise the energy the aircraft
ends with and the lowest SoC it passes, in percentage points of the battery's capacity:
- J_energy   = (100 - E_end) + (100 - SoC_min), E_end = 100 (E_battery + m g (z - z_floor)) / E_max
  at the horizon's end: battery plus height above the band's floor, the total energy
- J_periodic = lambda_periodic max(0, E_0 - E_end)^2 with ``periodic`` (E_0 the total energy
  at the start), or toward a replanning step's terminal target
with J_battery, the distance term's maximum, J_altitude and J_stall as above (the patterns
hold station themselves: there is no tracking term).
"""

import numpy as np

from ..physics.atmosphere import G0_MPS2
from . import trajectory as tr


def _safety_terms(s, weights, min_soc):
    """(battery, altitude, stall) penalties of summaries ``s``, the same for both plan kinds:
    SoC below the floor, time and depth outside the band, flight above CL_max (when
    penalised)."""
    soc_short_pp = np.maximum(0.0, 100.0 * (min_soc - s[..., tr.S_SOC_MIN]))
    battery = weights.lambda_soc * soc_short_pp**2
    violation_km_h = s[..., tr.S_ALTITUDE_VIOLATION_INTEGRAL] / 1000.0 / 3600.0
    outside_min = s[..., tr.S_ALTITUDE_VIOLATION_TIME] / 60.0
    altitude = weights.lambda_alt * violation_km_h**2 + weights.lambda_count * outside_min
    stall = np.zeros_like(battery)
    if weights.stall_penalty:
        stall = weights.lambda_stall * (s[..., tr.S_STALL_INTEGRAL] / 3600.0) ** 2
    return battery, altitude, stall


def cost_terms(summary, weights, min_soc, radius_m, initial_soc=None):
    """Cost terms for one summary (S,) or a swarm of summaries (P, S); see the module doc.
    ``initial_soc`` [fraction] is needed when ``weights.periodic``."""
    s = np.asarray(summary, dtype=float)
    duration_s = s[..., tr.S_DURATION]
    tracking = s[..., tr.S_DISTANCE_INTEGRAL] / 1000.0 / 3600.0
    battery, altitude, stall = _safety_terms(s, weights, min_soc)
    over_max_km = np.maximum(0.0, (s[..., tr.S_DISTANCE_MAX] - radius_m) / 1000.0)
    avg_m = s[..., tr.S_DISTANCE_INTEGRAL] / duration_s
    over_avg_km = np.maximum(0.0, (avg_m - weights.avg_limit_m) / 1000.0)
    distance = weights.lambda_dist * over_max_km**2 + weights.lambda_avg * over_avg_km**2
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


def total_energy_pp(summary, capacity_wh, mass_kg, floor_m):
    """Battery plus height above the band's floor at the horizon's end [pp of capacity]."""
    s = np.asarray(summary, dtype=float)
    potential_wh = mass_kg * G0_MPS2 * (s[..., tr.S_ALTITUDE_FINAL] - floor_m) / 3600.0
    return 100.0 * (s[..., tr.S_SOC_FINAL] + potential_wh / capacity_wh)


def energy_cost_terms(summary, scenario, start_total_pp, target_total_pp=None, weight=None):
    """Cost terms of energy plans for one summary (S,) or a swarm (P, S); see the module doc.
    ``start_total_pp``: the total energy at the start [pp]; ``target_total_pp`` and
    ``weight``: a replanning step's terminal target in place of the periodic term."""
    s = np.asarray(summary, dtype=float)
    w, b, st = scenario.cost, scenario.battery, scenario.station
    end_pp = total_energy_pp(s, b.capacity_wh, scenario.airframe.mass_kg, st.altitude_min_m)
    energy = (100.0 - end_pp) + (100.0 - 100.0 * s[..., tr.S_SOC_MIN])
    battery, altitude, stall = _safety_terms(s, w, b.min_soc)
    over_max_km = np.maximum(0.0, (s[..., tr.S_DISTANCE_MAX] - st.radius_m) / 1000.0)
    distance = w.lambda_dist * over_max_km**2
    periodic = np.zeros_like(energy)
    if target_total_pp is not None:
        periodic = weight * np.maximum(0.0, target_total_pp - end_pp) ** 2
    elif w.periodic:
        periodic = w.lambda_periodic * np.maximum(0.0, start_total_pp - end_pp) ** 2
    total = energy + battery + distance + altitude + stall + periodic
    return {
        "energy": energy,
        "battery": battery,
        "distance": distance,
        "altitude": altitude,
        "stall": stall,
        "periodic": periodic,
        "total": total,
        "final_total_energy_pp": end_pp,
    }

"""Battery energy store with charge/discharge efficiencies, saturation and an energy ledger.

dE/dt = eta_c P_net when charging (P_net = P_in - P_out > 0), P_net / eta_d when
discharging, with 0 <= E <= E_max. What cannot be stored when full is *curtailed*
(the panels are throttled back); what cannot be delivered when empty is *unserved*.
Per step the ledger is exact:  dE = (P_in - P_out - P_curtailed - P_loss + P_unserved) dt.
"""

from typing import NamedTuple

from numba import njit


class Battery(NamedTuple):
    """Battery parameters."""

    capacity_wh: float  # usable capacity E_max [Wh]
    initial_soc: float  # state of charge at t = 0 [fraction of capacity]
    min_soc: float  # planning floor for SoC [fraction]
    charge_efficiency: float  # eta_c, bus -> cells [-]
    discharge_efficiency: float  # eta_d, cells -> bus [-]


@njit(cache=True)
def battery_step(battery, energy_wh, solar_w, load_w, dt_h):
    """Advance the stored energy over ``dt_h`` hours at constant powers.

    Returns (new energy [Wh], curtailed [W], conversion loss [W], unserved load [W]),
    the powers being averages over the step on the electrical bus side.
    """
    net_w = solar_w - load_w
    if net_w >= 0.0:
        room_w = (battery.capacity_wh - energy_wh) / dt_h  # cell-side power that fits
        stored_w = battery.charge_efficiency * net_w
        if stored_w <= room_w:  # everything is stored: no curtailment, exactly
            return energy_wh + stored_w * dt_h, 0.0, net_w - stored_w, 0.0
        accepted_w = room_w / battery.charge_efficiency
        return battery.capacity_wh, net_w - accepted_w, accepted_w - room_w, 0.0
    need_w = -net_w
    drawn_w = need_w / battery.discharge_efficiency  # cell side
    available_w = energy_wh / dt_h
    if drawn_w <= available_w:  # the load is served in full, exactly
        return energy_wh - drawn_w * dt_h, 0.0, drawn_w - need_w, 0.0
    delivered_w = available_w * battery.discharge_efficiency
    return 0.0, 0.0, available_w - delivered_w, need_w - delivered_w


def motor_power_limit(energy_wh, solar_w, avionics_w):
    """(available, limit [W]) of the electrical power the motors may draw next: everything
    while the battery holds energy; with an empty battery only what the sun gives beyond
    the avionics (nothing at night), and ``available`` 0 when that is nothing."""
    if energy_wh > 0.0:
        return 1.0, 1e6
    spare_w = max(0.0, solar_w - avionics_w)
    return (1.0 if spare_w > 0.0 else 0.0), spare_w

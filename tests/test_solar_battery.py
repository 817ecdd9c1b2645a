"""Solar harvest integral and the battery's saturation, efficiencies and ledger."""

import math

import numpy as np
import pytest

from aether_fdm.physics.battery import Battery, battery_step
from aether_fdm.physics.solar import daily_energy_wh, peak_power_w, solar_power_w


def test_peak_and_daily_harvest_of_the_seed(seed):
    assert peak_power_w(seed.sun) == pytest.approx(0.27 * 30 * 1360)
    assert daily_energy_wh(seed.sun) / 1000 == pytest.approx(84.2, abs=0.05)
    # the simulator's left Riemann sum at 1-minute steps
    t = np.arange(1440) / 60.0
    harvest = sum(solar_power_w(seed.sun, x) for x in t) / 60.0
    assert harvest == pytest.approx(daily_energy_wh(seed.sun), rel=1e-5)


def test_sun_is_down_at_night_and_peaks_at_noon(seed):
    assert solar_power_w(seed.sun, 3.0) == 0.0
    assert solar_power_w(seed.sun, 20.0) == 0.0
    assert solar_power_w(seed.sun, 12.0) == pytest.approx(peak_power_w(seed.sun))
    assert solar_power_w(seed.sun, 36.0) == pytest.approx(peak_power_w(seed.sun))  # next day's noon


BAT = Battery(capacity_wh=1000.0, initial_soc=0.5, min_soc=0.1, charge_efficiency=0.9, discharge_efficiency=0.8)


def test_charge_and_discharge_efficiencies():
    e, curt, loss, unserved = battery_step(BAT, 100.0, 600.0, 100.0, 1.0)[:4]  # 500 W net for 1 h
    assert e == pytest.approx(100.0 + 450.0) and loss == pytest.approx(50.0) and curt == 0 and unserved == 0
    e, curt, loss, unserved = battery_step(BAT, 500.0, 0.0, 200.0, 1.0)[:4]  # 200 W load for 1 h
    assert e == pytest.approx(500.0 - 250.0) and loss == pytest.approx(50.0) and unserved == 0


def test_full_battery_curtails_and_empty_battery_leaves_load_unserved():
    e, curt, loss, _ = battery_step(BAT, 990.0, 1100.0, 100.0, 1.0)[:4]  # room for 10 Wh in the cells
    assert e == pytest.approx(1000.0)
    assert loss == pytest.approx(10.0 / 0.9 - 10.0) and curt == pytest.approx(1000.0 - 10.0 / 0.9)
    e, _, loss, unserved = battery_step(BAT, 40.0, 0.0, 100.0, 1.0)[:4]  # 40 Wh can deliver 32 Wh
    assert e == pytest.approx(0.0) and unserved == pytest.approx(100.0 - 32.0) and loss == pytest.approx(8.0)


@pytest.mark.parametrize("solar_w, load_w, energy_wh", [(900, 300, 200), (900, 300, 995), (0, 500, 30), (50, 800, 600)])
def test_step_ledger_is_exact(solar_w, load_w, energy_wh):
    dt_h = 0.25
    e, curt, loss, unserved = battery_step(BAT, energy_wh, solar_w, load_w, dt_h)[:4]
    assert 0.0 <= e <= BAT.capacity_wh
    assert e - energy_wh == pytest.approx((solar_w - load_w - curt - loss + unserved) * dt_h, abs=1e-9)
    assert math.isfinite(e)


def test_a_served_load_leaves_exactly_nothing_unserved_and_nothing_curtailed():
    # round-off once made (need / eta) * eta - need = 4e-18 W "unserved": battery_ok then failed
    bat = BAT._replace(charge_efficiency=0.97, discharge_efficiency=0.97)
    rng = np.random.default_rng(3)
    for load_w, solar_w, energy_wh in rng.uniform([100, 0, 100], [1500, 1000, 900], size=(500, 3)):
        _, curt, _, unserved = battery_step(bat, energy_wh, solar_w, load_w, 1 / 60)[:4]
        assert unserved == 0.0 and curt == 0.0

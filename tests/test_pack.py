"""The battery pack: open-circuit voltage, V = OCV -+ I R, I from P = V I, losses in the ledger."""

import math

import numpy as np
import pytest

import aether_fdm as ae
from aether_fdm.errors import InputError
from aether_fdm.evaluation.metrics import energy_ledger
from aether_fdm.physics.battery import OCV_CURVES, Battery, battery_step, open_circuit_voltage_v, pack


def nmc(resistance_ohm=0.05, usable=1.0):
    # 14 s NMC, 1000 Wh usable
    return pack(1000.0, 0.5, 0.1, 1.0, 1.0, "nmc", 14, resistance_ohm, 4.2, usable)


def test_the_pack_voltage_follows_the_cell_curve():
    b = nmc(usable=1.0)
    soc, ocv = OCV_CURVES["nmc"]
    for s, v in zip(soc, ocv):
        assert open_circuit_voltage_v(b, s) == pytest.approx(14 * v, rel=1e-3)  # tabulated every 0.1 % of SoC
    # the usable window sits in the middle of the cells' range: usable 0 is cell SoC 5 %
    b90 = nmc(usable=0.9)
    assert open_circuit_voltage_v(b90, 0.0) == pytest.approx(14 * np.interp(0.05, soc, ocv), abs=2e-3)
    assert open_circuit_voltage_v(b90, 1.0) == pytest.approx(14 * np.interp(0.95, soc, ocv), abs=2e-3)


def test_discharge_obeys_v_equals_ocv_minus_i_r_and_p_equals_v_i():
    b = nmc(0.05)
    e, curt, loss, unserved, v, i = battery_step(b, 600.0, 0.0, 500.0, 0.1)
    ocv = open_circuit_voltage_v(b, 0.6)
    assert v == pytest.approx(ocv - i * b.resistance_ohm, rel=1e-12)
    assert v * i == pytest.approx(500.0, rel=1e-12)  # the terminals deliver the load (converter ideal here)
    assert loss == pytest.approx(i * i * b.resistance_ohm, rel=1e-9)
    assert e == pytest.approx(600.0 - ocv * i * 0.1, rel=1e-12) and unserved == curt == 0.0


def test_charge_obeys_v_equals_ocv_plus_i_r():
    b = nmc(0.05)
    e, curt, loss, unserved, v, i = battery_step(b, 300.0, 800.0, 300.0, 0.1)
    assert i < 0  # charging
    ocv = open_circuit_voltage_v(b, 0.3)
    assert v == pytest.approx(ocv - i * b.resistance_ohm, rel=1e-12)
    assert -v * i == pytest.approx(500.0, rel=1e-12)
    assert e == pytest.approx(300.0 + ocv * (-i) * 0.1, rel=1e-12)
    assert loss == pytest.approx(i * i * b.resistance_ohm, rel=1e-9)


def test_beyond_the_packs_maximum_power_the_rest_is_unserved():
    b = nmc(2.0)  # a tired, resistive pack: P_max = OCV^2 / (4 R)
    ocv = open_circuit_voltage_v(b, 0.5)
    p_max = ocv * ocv / (4 * b.resistance_ohm)
    _, _, _, unserved, v, i = battery_step(b, 500.0, 0.0, 2 * p_max, 0.01)
    assert v == pytest.approx(ocv / 2) and unserved == pytest.approx(p_max, rel=1e-9)


def test_an_ideal_pack_is_the_ideal_store():
    ideal = Battery(1000.0, 0.5, 0.1, 0.9, 0.8)
    cells = pack(1000.0, 0.5, 0.1, 0.9, 0.8, "lfp", 4, 0.0, 2.0)
    for args in (
        (100.0, 600.0, 100.0, 1.0),
        (500.0, 0.0, 200.0, 1.0),
        (990.0, 1100.0, 100.0, 1.0),
        (40.0, 0.0, 100.0, 1.0),
    ):
        assert battery_step(ideal, *args)[:4] == battery_step(cells, *args)[:4]
    assert battery_step(ideal, 500.0, 0.0, 200.0, 1.0)[4:] == (0.0, 0.0)  # no cells: no voltage


def test_a_zephyr_day_closes_its_ledger_with_the_packs_losses():
    sc = ae.load_scenario("zephyr-class")
    traj = ae.simulate_schedule(sc, ae.upwind_schedule(sc))
    ledger = energy_ledger(traj)
    m = ae.compute_metrics(sc, traj)
    assert m["energy_ledger_error_pct"] < 0.1 and m["energy_ledger_error_pct"] < 1e-9
    assert ledger["losses"] > 0.0
    # the terminal voltage stays within the cells' 2.5-4.2 V and falls under load
    v = traj.pack_voltage_v
    assert np.all((v > 14 * 2.5) & (v < 14 * 4.2 + 1.0))
    night = traj.solar_w[:-1] == 0.0
    ocv = np.array([open_circuit_voltage_v(sc.battery, s) for s in traj.soc[:-1]])
    assert np.all(v[:-1][night] < ocv[night]) and np.all(traj.pack_current_a[:-1][night] > 0)
    # P = V I at the terminals, through the converter
    p_terminal = traj.pack_voltage_v * traj.pack_current_a
    need = (traj.out_w - traj.solar_w) / sc.battery.discharge_efficiency
    assert p_terminal[:-1][night] == pytest.approx(need[:-1][night], rel=1e-9)


@pytest.mark.parametrize(
    "extra, message",
    [
        ('chemistry = "lead-acid"\ncells_series = 4\ncell_capacity = { value = 2, unit = "Ah" }\n'
         'cell_resistance = { value = 0.01, unit = "ohm" }\n', 'unknown chemistry "lead-acid"'),
        ('chemistry = "nmc"\ncells_series = 0\ncell_capacity = { value = 2, unit = "Ah" }\n'
         'cell_resistance = { value = 0.01, unit = "ohm" }\n', r"cells_series: 0 is outside \[1, 1000\]"),
        ('usable_fraction = { value = 10, unit = "%" }\n', r"usable_fraction: 10 % is outside \[30, 100\] %"),
        ('chemistry = "nmc"\ncells_series = 4\ncell_capacity = 2\ncell_resistance = { value = 0.01, unit = "ohm" }\n',
         "cell_capacity: missing unit"),
    ],
)  # fmt: skip
def test_bad_pack_keys_name_the_key(tmp_path, extra, message):
    f = tmp_path / "p.toml"
    f.write_text('base = "seed"\nname = "p"\n[battery]\n' + extra)
    with pytest.raises(InputError, match=message):
        ae.load_scenario(f)


def test_mean_cell_voltage_sets_the_equivalent_parallel_count():
    b = pack(1000.0, 0.5, 0.1, 1.0, 1.0, "nmc", 10, 0.02, 4.2, 1.0)
    soc, ocv = (np.asarray(a) for a in OCV_CURVES["nmc"])
    mean = np.sum(np.diff(soc) * (ocv[1:] + ocv[:-1]) / 2)
    strings = 1000.0 / (10 * mean * 4.2)
    assert b.capacity_ah == pytest.approx(strings * 4.2)
    assert b.resistance_ohm == pytest.approx(0.02 * 10 / strings)
    assert 3.6 < mean < 3.75 and not math.isnan(b.resistance_ohm)

"""Lift, drag polar and power against the closed forms and the physics notes' table."""

import math

import pytest

from aether_fdm.physics.aerodynamics import flight_power, lift_coefficient, stall_speed_mps
from aether_fdm.physics.atmosphere import density_kgpm3


def test_cl_at_20_mps_20_km_is_1_67_not_the_documents_0_85(seed):
    rho = density_kgpm3(20000.0)
    cl = lift_coefficient(seed.airframe, rho, 20.0, 0.0)
    assert cl == pytest.approx(2 * 75.0 * 9.80665 / (rho * 20.0**2 * 25.0), rel=1e-12)
    # the notes' 1.67 rounds rho to 0.088 kg/m3; ISA 1976 (0.08891) gives 1.654
    assert cl == pytest.approx(1.67, rel=0.015)
    assert cl / 0.85 == pytest.approx(2.0, rel=0.03)


@pytest.mark.parametrize("cl_max, v_stall", [(1.2, 23.6), (1.4, 21.9), (1.6, 20.4)])
def test_stall_speed_at_20_km(seed, cl_max, v_stall):
    airframe = seed.airframe._replace(cl_max=cl_max)
    assert stall_speed_mps(airframe, density_kgpm3(20000.0)) == pytest.approx(v_stall, rel=0.01)


@pytest.mark.parametrize(
    "v, cd0, p_w",
    [
        (15, 0.015, 756),
        (20, 0.015, 680),
        (25, 0.015, 734),
        (30, 0.015, 900),
        (35, 0.015, 1179),
        (25, 0.010, 627),
        (30, 0.020, 1086),
    ],
)
def test_level_flight_power_matches_physics_notes(seed, v, cd0, p_w):
    airframe = seed.airframe._replace(cd0=cd0)
    _, _, _, prop_w, out_w = flight_power(airframe, density_kgpm3(20000.0), float(v), 0.0)
    assert prop_w == pytest.approx(p_w, rel=0.01)
    assert out_w - prop_w == pytest.approx(seed.airframe.avionics_power_w)


def test_climb_adds_m_g_hdot_and_steep_descent_glides(seed):
    rho = density_kgpm3(20000.0)
    gamma = math.radians(3.0)
    _, _, drag, prop_w, _ = flight_power(seed.airframe, rho, 25.0, gamma)
    m_g_hdot = seed.airframe.mass_kg * 9.80665 * 25.0 * math.sin(gamma)
    assert prop_w == pytest.approx((drag * 25.0 + m_g_hdot) / seed.airframe.prop_efficiency)
    _, _, _, prop_w, out_w = flight_power(seed.airframe, rho, 25.0, math.radians(-5.0))
    assert prop_w == 0.0 and out_w == seed.airframe.avionics_power_w

"""Wind field contract and the guidance layer's blends."""

import math

import numpy as np
import pytest

from aether_fdm.evaluation.metrics import circular_mean_rad
from aether_fdm.physics.angles import wrap_pi
from aether_fdm.planning import guidance as gd
from aether_fdm.planning.guidance import blend_heading, guidance, pattern_command
from aether_fdm.winds.fields import LinearShearWind, wind_velocity

WIND_FIELDS = [
    LinearShearWind(20.0, 5.0, 6.0, 24.0, 5e-3, 20000.0),
    LinearShearWind(10.0, 2.0, 3.0, 12.0, -1e-3, 19000.0, direction_rad=math.radians(60.0)),
]


@pytest.mark.parametrize("wind", WIND_FIELDS)
def test_wind_field_contract_swarm_call_matches_compiled_scalar(wind):
    rng = np.random.default_rng(1)
    x, y = rng.normal(0, 2e4, (2, 8, 5))
    z = rng.uniform(18e3, 22e3, (8, 5))
    t = rng.uniform(0, 48, (8, 5))
    north, east = wind.velocity_mps(x, y, z, t)
    assert north.shape == east.shape == (8, 5)
    for idx in np.ndindex(8, 5):
        n1, e1 = wind_velocity(wind.kind, wind.params, wind.axes, wind.grid, x[idx], y[idx], z[idx], t[idx])
        assert (north[idx], east[idx]) == (n1, e1)
    n0, e0 = wind.velocity_mps(0.0, 0.0, 20000.0, 1.0)
    assert isinstance(n0, float) and isinstance(e0, float)


@pytest.mark.parametrize(
    "altitude_km, t_h, expected",
    [(20, 12, 25), (20, 0, 15), (20, 6, 20), (18, 12, 15), (18, 0, 5), (22, 12, 35), (22, 0, 25)],
)
def test_seed_wind_blows_north_with_the_documents_range(seed, altitude_km, t_h, expected):
    north, east = seed.weather.forecast.velocity_mps(0.0, 0.0, altitude_km * 1000.0, t_h)
    assert north == pytest.approx(expected) and east == pytest.approx(0.0)


def test_circular_mean_of_359_and_1_is_0():
    mean = math.degrees(circular_mean_rad(np.radians([359.0, 1.0])))
    assert min(mean, 360.0 - mean) == pytest.approx(0.0, abs=1e-9)
    assert math.degrees(circular_mean_rad(np.radians([80.0, 100.0]))) == pytest.approx(90.0)


def test_heading_blend_across_north():
    h = math.degrees(blend_heading(math.radians(350.0), math.radians(10.0), 0.5))
    assert min(h, 360.0 - h) == pytest.approx(0.0, abs=1e-9)
    assert math.degrees(blend_heading(math.radians(10.0), math.radians(350.0), 0.25)) == pytest.approx(5.0)
    assert abs(wrap_pi(math.radians(190.0))) == pytest.approx(math.radians(170.0))


def test_guidance_ignores_position_inside_30_km_and_heads_home_beyond_45_km(seed):
    g = seed.guidance
    v, psi, theta, alpha, beta, _ = guidance(g, 25.0, math.radians(90.0), 0.0, 20e3, 5e3, 20000.0)
    assert (v, psi, theta, alpha, beta) == (25.0, pytest.approx(math.radians(90.0)), 0.0, 0.0, 0.0)
    # 46 km north-east of the station: fly the bearing home, south-west (225 deg)
    d = 46e3 / math.sqrt(2)
    _, psi, _, alpha, _, _ = guidance(g, 25.0, math.radians(45.0), 0.0, d, d, 20000.0)
    assert alpha == 1.0 and math.degrees(psi) == pytest.approx(225.0)
    # halfway through the ramp (37.5 km due north, command east): halfway between 090 and 180
    _, psi, _, alpha, _, _ = guidance(g, 25.0, math.radians(90.0), 0.0, 37.5e3, 0.0, 20000.0)
    assert alpha == pytest.approx(0.5) and math.degrees(psi) == pytest.approx(135.0)


def test_altitude_hold_takes_over_near_the_band_edges(seed):
    g = seed.guidance
    cmd = math.radians(4.0)
    assert guidance(g, 25.0, 0.0, cmd, 0.0, 0.0, 20500.0)[2] == pytest.approx(cmd)  # beta = 0
    _, _, theta, _, beta, _ = guidance(g, 25.0, 0.0, cmd, 0.0, 0.0, 21900.0)
    assert beta == 1.0 and theta == pytest.approx(g.pitch_min_rad)  # Kp (-1900 m) clamped to -5 deg
    _, _, theta, _, beta, _ = guidance(g, 25.0, 0.0, 0.0, 0.0, 0.0, 20000.0 - 1500.0)
    assert beta == pytest.approx(0.5) and theta == pytest.approx(min(0.5 * 0.001 * 1500.0, g.pitch_max_rad))


def test_the_turn_keeps_its_side_near_the_opposite_bearing(seed):
    g = seed.guidance._replace(turn_hysteresis_rad=math.radians(30.0))
    d = 40e3  # north of the station, commanded north: home is (nearly) behind

    def at(bearing_home_deg):
        b = math.radians(bearing_home_deg)
        return -d * math.cos(b), -d * math.sin(b)  # the position from which home bears so

    for bearing, short_way in ((181.0, -1.0), (179.0, +1.0)):  # no history: the short way round
        _, _, _, alpha, _, side = guidance(g, 25.0, 0.0, 0.0, *at(bearing), 20000.0)
        assert 0 < alpha < 1 and side == short_way
    # having turned clockwise, a bearing 10 deg past the opposite keeps it clockwise
    short = guidance(g, 25.0, 0.0, 0.0, *at(190.0), 20000.0, 0.0)
    kept = guidance(g, 25.0, 0.0, 0.0, *at(190.0), 20000.0, 1.0)
    assert short[5] == -1.0 and kept[5] == 1.0
    alpha = kept[3]
    assert kept[1] == pytest.approx(alpha * math.radians(190.0))  # heading + alpha x (+190 deg)
    assert short[1] == pytest.approx(2 * math.pi - alpha * math.radians(170.0))  # the document's: -170 deg
    # 40 deg past the opposite (outside the 30 deg band) it turns the short way again
    assert guidance(g, 25.0, 0.0, 0.0, *at(220.0), 20000.0, 1.0)[5] == -1.0
    # with no band the blend is the document's whatever the history
    g0 = seed.guidance._replace(turn_hysteresis_rad=0.0)
    for side in (-1.0, 0.0, 1.0):
        assert guidance(g0, 25.0, 0.0, 0.0, *at(190.0), 20000.0, side)[1] == short[1]
    # a format-2 heading segment blends the same way, its side carried as guidance's is
    row = np.zeros(gd.N_COMMAND)
    row[gd.K_KIND], row[gd.K_AIRSPEED], row[gd.K_HEADING] = gd.HEADING, 25.0, 0.0
    for side, expect in ((0.0, short), (1.0, kept)):
        h_n, h_e, v, turn, side_out, leg = pattern_command(g, row, *at(190.0), 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, side)
        assert side_out == expect[5] and (h_n, h_e) == pytest.approx((math.cos(expect[1]), math.sin(expect[1])))
        assert v == 25.0 and turn == 0.0 and leg == 0.0  # a heading segment has no leg toward the sun

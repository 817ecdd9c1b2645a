"""Sun geometry and clear-sky beam against almanac values and closed forms.

References: obliquity of the ecliptic 23.44 deg and perihelion / aphelion distances
0.98329 / 1.01671 AU (Astronomical Almanac); the Almanac's low-precision formulae for the
Sun (section C, good to 0.01 deg for 1950-2050); Kasten & Young (1989) air-mass table;
ESRA beam model (Rigollier et al. 2000); daily extraterrestrial irradiation
H0 = (24 / pi) S0 E0 [cos(phi) cos(delta) sin(H0) + H0 sin(phi) sin(delta)] (Duffie & Beckman,
Solar Engineering of Thermal Processes, eq. 1.10.3).
"""

import math

import numpy as np
import pytest

from aether_fdm.physics import solar
from aether_fdm.physics.atmosphere import pressure_pa
from aether_fdm.physics.solar import (
    SOLAR_CONSTANT_WPM2,
    daily_irradiation_wh_per_m2,
    day_length_h,
    day_of_year_at,
    declination_rad,
    direct_normal_irradiance_wpm2,
    earth_sun_distance_factor,
    horizon_dip_rad,
    incidence_factor,
    irradiance_level_wpm2,
    limb_air_mass,
    relative_air_mass_kasten_young,
    sun_azimuth_rad,
    sun_elevation_rad,
    transmittance,
)

OBLIQUITY_DEG = 23.44  # Astronomical Almanac, epoch 2000-2030
PERIHELION_AU, APHELION_AU = 0.98329, 1.01671
RATIO_20KM = pressure_pa(20000.0) / 101325.0  # US76: 0.0546
rad, deg = math.radians, math.degrees


def noon_declination_rad(day_of_year):
    return declination_rad(day_of_year_at(day_of_year, 12.0))


def almanac_sun(julian_date):
    """Declination [rad] and distance [AU], Astronomical Almanac low-precision formulae."""
    n = julian_date - 2451545.0
    mean_longitude = rad((280.460 + 0.9856474 * n) % 360.0)
    g = rad((357.528 + 0.9856003 * n) % 360.0)
    ecliptic_longitude = mean_longitude + rad(1.915) * math.sin(g) + rad(0.020) * math.sin(2 * g)
    obliquity = rad(23.439 - 4e-7 * n)
    declination = math.asin(math.sin(obliquity) * math.sin(ecliptic_longitude))
    return declination, 1.00014 - 0.01671 * math.cos(g) - 0.00014 * math.cos(2 * g)


def closed_form_day_length_h(latitude_rad, declination):
    return 24.0 / math.pi * math.acos(-math.tan(latitude_rad) * math.tan(declination))


# --- declination and Earth-Sun distance ---------------------------------------------------


@pytest.mark.parametrize("day, expected_deg", [(172, OBLIQUITY_DEG), (355, -OBLIQUITY_DEG)])
def test_declination_at_the_solstices_is_the_obliquity(day, expected_deg):
    assert deg(noon_declination_rad(day)) == pytest.approx(expected_deg, abs=0.05)


@pytest.mark.parametrize("day", [80, 266])
def test_declination_is_near_zero_at_the_equinoxes(day):
    assert abs(deg(noon_declination_rad(day))) < 0.5


def test_declination_follows_the_almanac_over_a_leap_cycle():
    jd_new_year = 2459215.5  # 2021 January 1, 0 h UT
    worst_deg, worst_solstice_deg = 0.0, 0.0
    for year in range(2021, 2029):
        for day in range(1, 366):
            almanac, _ = almanac_sun(jd_new_year + day - 0.5)  # noon UT = solar noon at Greenwich
            error_deg = abs(deg(noon_declination_rad(day) - almanac))
            worst_deg = max(worst_deg, error_deg)
            if abs(day - 172) <= 3 or abs(day - 355) <= 3:
                worst_solstice_deg = max(worst_solstice_deg, error_deg)
        jd_new_year += 366 if year % 4 == 0 else 365
    assert worst_deg < 0.4  # the equinox dates drift through the leap cycle; Spencer's year does not
    assert worst_solstice_deg < 0.05


def test_declination_moves_smoothly_through_the_day():
    steps = [declination_rad(day_of_year_at(80, t)) for t in np.arange(0.0, 48.0, 0.25)]
    assert np.all(np.diff(steps) > 0)  # northward in March, no jump at midnight
    assert np.max(np.diff(steps)) < rad(0.41) / 96  # 0.4 deg a day at most


@pytest.mark.parametrize("day, distance_au", [(3, PERIHELION_AU), (185, APHELION_AU)])
def test_earth_sun_factor_at_perihelion_and_aphelion(day, distance_au):
    assert earth_sun_distance_factor(day_of_year_at(day, 12.0)) == pytest.approx(distance_au**-2, abs=0.001)


def test_earth_sun_factor_follows_the_almanac_distance():
    errors = [
        earth_sun_distance_factor(day_of_year_at(day, 12.0)) - almanac_sun(2459945.5 + day - 0.5)[1] ** -2
        for day in range(1, 366)
    ]  # 2023
    assert np.max(np.abs(errors)) < 0.0012  # Spencer's first harmonic is 0.0342, 2 e = 0.0334


def test_day_and_year_wrap():
    phi = rad(35.0)
    assert sun_elevation_rad(phi, 172, 36.0) == sun_elevation_rad(phi, 173, 12.0)
    assert day_of_year_at(365, 36.0) == pytest.approx(day_of_year_at(1, 12.0))
    assert sun_elevation_rad(phi, 365, 36.0) == pytest.approx(sun_elevation_rad(phi, 1, 12.0), abs=1e-12)


# --- elevation, azimuth, day length ---------------------------------------------------------


@pytest.mark.parametrize(
    "latitude_deg, day, expected_deg",
    [
        (35.0, 172, 90.0 - abs(35.0 - OBLIQUITY_DEG)),  # 78.44
        (35.0, 355, 90.0 - abs(35.0 + OBLIQUITY_DEG)),  # 31.56
        (-35.0, 172, 31.56),
        (0.0, 172, 66.56),
        (66.56, 355, 0.0),
    ],
)
def test_solar_noon_elevation(latitude_deg, day, expected_deg):
    assert deg(sun_elevation_rad(rad(latitude_deg), day, 12.0)) == pytest.approx(expected_deg, abs=0.05)


@pytest.mark.parametrize("day", [80, 266])
def test_sun_overhead_at_the_equator_on_the_equinox(day):
    assert deg(sun_elevation_rad(0.0, day, 12.0)) == pytest.approx(90.0, abs=0.5)
    assert deg(sun_elevation_rad(0.0, day, 9.0)) == pytest.approx(45.0, abs=0.5)  # 15 deg an hour


def test_azimuth_compass_convention():
    phi = rad(35.0)
    assert deg(sun_azimuth_rad(phi, 172, 12.0)) == pytest.approx(180.0, abs=1e-6)  # due south
    assert deg(sun_azimuth_rad(0.0, 172, 12.0)) % 360 == pytest.approx(0.0, abs=1e-6)  # due north
    assert 0.0 < deg(sun_azimuth_rad(phi, 172, 8.0)) < 180.0  # morning: east of the meridian
    assert 180.0 < deg(sun_azimuth_rad(phi, 172, 16.0)) < 360.0
    am, pm = sun_azimuth_rad(phi, 172, 9.0), sun_azimuth_rad(phi, 172, 15.0)
    assert am + pm == pytest.approx(2 * math.pi, abs=rad(0.01))  # mirror about the meridian


def test_sunrise_azimuth_at_35n_in_june():
    # at sunrise cos(az) = sin(delta) / cos(phi): 60.95 deg at 35 deg N on the June solstice
    phi = rad(35.0)
    sunrise_h = 12.0 - day_length_h(phi, 172) / 2
    expected = deg(math.acos(math.sin(rad(OBLIQUITY_DEG)) / math.cos(phi)))
    assert deg(sun_elevation_rad(phi, 172, sunrise_h)) == pytest.approx(0.0, abs=0.01)
    assert deg(sun_azimuth_rad(phi, 172, sunrise_h)) == pytest.approx(expected, abs=0.1)


@pytest.mark.parametrize("day", [172, 355])
def test_twelve_hour_day_at_the_equator(day):
    assert day_length_h(0.0, day) == pytest.approx(12.0, abs=0.1)


@pytest.mark.parametrize("day, declination_deg", [(172, OBLIQUITY_DEG), (355, -OBLIQUITY_DEG)])
def test_day_length_at_35n_at_the_solstices(day, declination_deg):
    expected = closed_form_day_length_h(rad(35.0), rad(declination_deg))  # 14.36 h and 9.64 h
    assert expected == pytest.approx(14.36 if day == 172 else 9.64, abs=0.01)
    assert day_length_h(rad(35.0), day) == pytest.approx(expected, abs=0.1)


def test_polar_day_and_polar_night():
    assert day_length_h(rad(75.0), 172) == 24.0 and day_length_h(rad(75.0), 355) == 0.0
    assert day_length_h(rad(-75.0), 172) == 0.0 and day_length_h(rad(-75.0), 355) == 24.0


@pytest.mark.parametrize("latitude_deg", [0.0, 35.0, -50.0, 60.0])
@pytest.mark.parametrize("day", [15, 80, 172, 266, 355])
def test_day_length_matches_the_sampled_elevation(latitude_deg, day):
    t = (np.arange(1440) + 0.5) / 60.0
    sunlit_h = sum(sun_elevation_rad(rad(latitude_deg), day, x) > 0.0 for x in t) / 60.0
    assert sunlit_h == pytest.approx(day_length_h(rad(latitude_deg), day), abs=2.0 / 60.0)


# --- air mass, transmittance, irradiance -----------------------------------------------------


def test_kasten_young_air_mass_table():
    assert relative_air_mass_kasten_young(rad(90.0)) == pytest.approx(1.0, abs=0.001)
    assert relative_air_mass_kasten_young(rad(30.0)) == pytest.approx(2.0, rel=0.005)  # ~ sec(60 deg)
    assert relative_air_mass_kasten_young(1e-9) == pytest.approx(37.92, rel=0.005)  # horizon
    assert relative_air_mass_kasten_young(-0.1) == math.inf


def esra_beam_transmittance(elevation_rad, pressure_ratio, linke_turbidity=2.0):
    """ESRA (Rigollier et al. 2000) with Kasten's (1996) delta_R at the pressure-corrected air mass."""
    m = pressure_ratio * relative_air_mass_kasten_young(elevation_rad)
    delta_r = 1.0 / (6.6296 + 1.7513 * m - 0.1202 * m**2 + 0.0065 * m**3 - 0.00013 * m**4)
    return math.exp(-0.8662 * linke_turbidity * m * delta_r)


def test_transmittance():
    assert transmittance(rad(90.0), 1.0) == pytest.approx(esra_beam_transmittance(rad(90.0), 1.0), rel=1e-3)
    assert transmittance(rad(90.0), RATIO_20KM) == pytest.approx(0.99, abs=0.005)
    for el_deg in (90.0, 30.0):  # at 20 km within 1 % of ESRA's air-mass dependent delta_R
        assert transmittance(rad(el_deg), RATIO_20KM) == pytest.approx(
            esra_beam_transmittance(rad(el_deg), RATIO_20KM), rel=0.01
        )
    assert transmittance(rad(40.0), 0.0) == 1.0
    assert transmittance(0.0, RATIO_20KM) == 0.0 and transmittance(rad(-3.0), RATIO_20KM) == 0.0
    values = [transmittance(rad(e), RATIO_20KM) for e in (2.0, 5.0, 10.0, 30.0, 60.0, 90.0)]
    assert np.all(np.diff(values) > 0)


# --- the sun below the horizontal, seen from altitude -----------------------------------------


@pytest.mark.parametrize("altitude_m, dip_deg", [(18000.0, 4.30), (20000.0, 4.53), (22000.0, 4.75)])
def test_the_horizon_dip_is_the_ray_tangent_to_the_earth(altitude_m, dip_deg):
    dip = horizon_dip_rad(altitude_m)
    assert deg(dip) == pytest.approx(dip_deg, abs=0.005)  # sqrt(2 h / R) to first order: 4.5 deg at 20 km
    r0 = solar.MEAN_EARTH_RADIUS_M + altitude_m  # the ray at -dip from (0, r0) passes the centre at R
    closest = abs(0.0 * math.sin(-dip) - r0 * math.cos(-dip))  # |p x d|, p = (0, r0), d = (cos, sin)
    assert closest == pytest.approx(solar.MEAN_EARTH_RADIUS_M, rel=1e-12)
    assert horizon_dip_rad(0.0) == 0.0 and horizon_dip_rad(-10.0) == 0.0


def isothermal_column(elevation_rad, altitude_m, scale_height_m):
    """Air along the ray from the aircraft to the sun over the vertical column above it [-],
    an exponential atmosphere on a spherical Earth, by quadrature."""
    from scipy.integrate import quad

    r0 = solar.MEAN_EARTH_RADIUS_M + altitude_m
    c, s = math.cos(elevation_rad), math.sin(elevation_rad)
    density = lambda x: math.exp(-(math.hypot(x * c, r0 + x * s) - r0) / scale_height_m)  # noqa: E731
    tangent = [-r0 * s] if elevation_rad < 0 else None
    return quad(density, 0.0, 4.0e6, limit=500, points=tangent)[0] / scale_height_m


def test_the_limb_air_mass_follows_the_grazing_column_of_the_stratosphere():
    h, scale = 20000.0, solar.STRATOSPHERE_SCALE_HEIGHT_M
    dip = horizon_dip_rad(h)
    at_horizon = limb_air_mass(0.0, dip) / isothermal_column(0.0, h, scale)  # Kasten & Young's 37.9 against 39.8
    assert at_horizon == pytest.approx(0.95, abs=0.01)
    for el_deg in (-0.5, -1.0, -2.0, -3.0, -4.0):  # the shape below the horizontal, within 2 %
        ratio = limb_air_mass(rad(el_deg), dip) / isothermal_column(rad(el_deg), h, scale)
        assert ratio == pytest.approx(at_horizon, rel=0.02)


def test_the_beam_fades_below_the_horizontal_and_ends_at_the_dip():
    dip = horizon_dip_rad(20000.0)
    above = transmittance(1e-9, RATIO_20KM, dip)
    assert transmittance(-1e-9, RATIO_20KM, dip) == pytest.approx(above, rel=1e-6)  # continuous at 0
    below = [transmittance(rad(e), RATIO_20KM, dip) for e in (0.0, -0.5, -1.0, -2.0, -3.0, -4.0, -4.5)]
    assert np.all(np.diff(below) < 0) and below[3] == pytest.approx(0.25, abs=0.02)  # a quarter of the beam at -2 deg
    assert transmittance(-dip, RATIO_20KM, dip) == 0.0 and transmittance(rad(-6.0), RATIO_20KM, dip) == 0.0
    assert transmittance(rad(-1.0), RATIO_20KM) == 0.0  # no dip: the sun sets at the horizontal, as before
    assert direct_normal_irradiance_wpm2(rad(-1.0), 172, RATIO_20KM, 1361.0, dip) == pytest.approx(
        1361.0 * earth_sun_distance_factor(172) * transmittance(rad(-1.0), RATIO_20KM, dip), rel=1e-12
    )


def test_only_panels_tilted_toward_a_sun_below_the_horizontal_see_it():
    import aether_fdm as ae

    sc = ae.load_scenario("zephyr-class")
    sun = sc.sun
    assert sun.horizon_dip_rad == pytest.approx(horizon_dip_rad(sc.station.target_altitude_m))
    sunset = 12.0 + day_length_h(sun.latitude_rad, sun.day_of_year) / 2.0
    t = sunset + 0.05  # 3 minutes after sunset: the sun about half a degree below the horizontal
    el, az = (
        sun_elevation_rad(sun.latitude_rad, sun.day_of_year, t),
        sun_azimuth_rad(sun.latitude_rad, sun.day_of_year, t),
    )
    assert rad(-1.0) < el < 0.0
    beam, _, _, up = solar.sun_beam(sun, t)
    assert beam > 0.5 * sun.panel_efficiency * sun.panel_area_m2 * 1361.0 and up < 0.0
    assert solar.solar_power_w(sun, t) == 0.0  # a level panel faces away from it
    away = az + math.pi  # nose up, flying away from the sun: the panel tips back toward it
    climbing = solar.solar_power_tilted_w(sun, t, 0.0, rad(8.0), away)
    assert climbing == pytest.approx(beam * incidence_factor(el, az, 0.0, rad(8.0), away), rel=1e-12) and climbing > 0
    assert solar.solar_power_tilted_w(sun, t, 0.0, rad(8.0), az) == 0.0  # nose up toward it: the panel faces away
    late = sunset + 0.5  # the sun below the dip
    assert sun_elevation_rad(sun.latitude_rad, sun.day_of_year, late) < -sun.horizon_dip_rad
    assert solar.sun_beam(sun, late) == (0.0, 0.0, 0.0, 0.0)


def test_level_irradiance_at_noon():
    phi = rad(35.0)
    el = sun_elevation_rad(phi, 172, 12.0)
    e0 = earth_sun_distance_factor(day_of_year_at(172, 12.0))
    toa = irradiance_level_wpm2(phi, 172, 12.0, 0.0)
    assert toa == pytest.approx(SOLAR_CONSTANT_WPM2 * e0 * math.sin(el), rel=1e-12)
    assert toa == pytest.approx(1361.0 / 1.01624**2 * math.sin(rad(78.44)), rel=2e-3)  # 1.01624 AU on 21 June
    at_20km = irradiance_level_wpm2(phi, 172, 12.0, RATIO_20KM)
    assert at_20km == pytest.approx(toa * transmittance(el, RATIO_20KM), rel=1e-12)
    assert irradiance_level_wpm2(phi, 172, 0.0, 0.0) == 0.0
    assert irradiance_level_wpm2(phi, 172, 12.0, 0.0, 1000.0) == pytest.approx(toa * 1000.0 / 1361.0)


def closed_form_daily_toa_wh_per_m2(latitude_rad, day):
    delta = noon_declination_rad(day)
    e0 = earth_sun_distance_factor(day_of_year_at(day, 12.0))
    h0 = math.acos(min(1.0, max(-1.0, -math.tan(latitude_rad) * math.tan(delta))))
    return (
        24.0
        / math.pi
        * SOLAR_CONSTANT_WPM2
        * e0
        * (math.cos(latitude_rad) * math.cos(delta) * math.sin(h0) + h0 * math.sin(latitude_rad) * math.sin(delta))
    )


@pytest.mark.parametrize(
    "latitude_deg, day", [(0.0, 80), (0.0, 266), (35.0, 172), (35.0, 355), (-50.0, 172), (60.0, 172)]
)
def test_daily_irradiation_at_the_top_of_the_atmosphere(latitude_deg, day):
    expected = closed_form_daily_toa_wh_per_m2(rad(latitude_deg), day)
    assert daily_irradiation_wh_per_m2(rad(latitude_deg), day, 0.0) == pytest.approx(expected, rel=0.005)


def test_equinox_equator_daily_irradiation_value():
    # S0 E0 (24 / pi) with H0 = pi / 2: 10.40 kWh/m^2 at 1 AU, times E0 = 1.008 on 21 March
    assert daily_irradiation_wh_per_m2(0.0, 80, 0.0) == pytest.approx(1361.0 * 24 / math.pi * 1.0079, rel=0.005)


@pytest.mark.parametrize(
    "latitude_deg, day, loss_min, loss_max",
    [(0.0, 80, 0.01, 0.03), (35.0, 172, 0.01, 0.03), (35.0, 355, 0.02, 0.04)],  # low winter sun: more air
)
def test_air_above_20km_takes_a_few_percent(latitude_deg, day, loss_min, loss_max):
    ratio = daily_irradiation_wh_per_m2(rad(latitude_deg), day, RATIO_20KM) / daily_irradiation_wh_per_m2(
        rad(latitude_deg), day, 0.0
    )
    assert loss_min <= 1.0 - ratio <= loss_max


def test_daily_irradiation_converges_with_steps():
    coarse = daily_irradiation_wh_per_m2(rad(35.0), 172, RATIO_20KM, SOLAR_CONSTANT_WPM2, 96)
    fine = daily_irradiation_wh_per_m2(rad(35.0), 172, RATIO_20KM, SOLAR_CONSTANT_WPM2, 14400)
    assert coarse == pytest.approx(fine, rel=1e-3)
    assert daily_irradiation_wh_per_m2(rad(35.0), 172, RATIO_20KM) == pytest.approx(fine, rel=1e-5)


# --- tilted panel ----------------------------------------------------------------------------


def panel_normal_enu(roll, pitch, heading):
    """Up axis of the aircraft in (east, north, up), by rotating the NED body frame (Z-Y-X)."""
    cr, sr, cp, sp, ch, sh = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(heading), np.sin(heading)
    rz = np.array([[ch, -sh, 0], [sh, ch, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    n_ned = -(rz @ ry @ rx)[:, 2]  # minus body z (down)
    return np.array([n_ned[1], n_ned[0], -n_ned[2]])


def test_incidence_on_a_level_panel_is_sin_elevation():
    rng = np.random.default_rng(7)
    for el, az, heading in zip(rng.uniform(-0.5, 1.6, 50), rng.uniform(0, 2 * math.pi, 50), rng.uniform(0, 6.3, 50)):
        assert incidence_factor(el, az, 0.0, 0.0, heading) == max(0.0, math.sin(el))


def test_banking_toward_the_sun_increases_incidence():
    el, sun_east = rad(30.0), rad(90.0)
    level = incidence_factor(el, sun_east, 0.0, 0.0, 0.0)
    toward = incidence_factor(el, sun_east, rad(20.0), 0.0, 0.0)  # heading north, right wing (east) down
    away = incidence_factor(el, sun_east, rad(-20.0), 0.0, 0.0)
    assert toward > level > away
    assert toward == pytest.approx(math.sin(el + rad(20.0)), abs=1e-12)
    assert away == pytest.approx(math.sin(el - rad(20.0)), abs=1e-12)
    # nose up with the sun ahead tilts the panel away from it
    assert incidence_factor(el, 0.0, 0.0, rad(5.0), 0.0) == pytest.approx(math.sin(el - rad(5.0)), abs=1e-12)
    assert incidence_factor(rad(10.0), sun_east, rad(-40.0), 0.0, 0.0) == 0.0  # sun behind the panel


def test_incidence_matches_rotation_matrices():
    rng = np.random.default_rng(3)
    for _ in range(200):
        el, az = rng.uniform(0.0, math.pi / 2), rng.uniform(0.0, 2 * math.pi)
        roll, pitch, heading = rng.uniform(-1.0, 1.0), rng.uniform(-0.5, 0.5), rng.uniform(0.0, 2 * math.pi)
        sun_enu = np.array([math.cos(el) * math.sin(az), math.cos(el) * math.cos(az), math.sin(el)])
        expected = max(0.0, float(panel_normal_enu(roll, pitch, heading) @ sun_enu))
        assert incidence_factor(el, az, roll, pitch, heading) == pytest.approx(expected, abs=1e-12)


def test_tilted_panel_power_uses_the_direct_normal_beam():
    phi, day, t = rad(35.0), 172, 9.0
    el, az = sun_elevation_rad(phi, day, t), sun_azimuth_rad(phi, day, t)
    beam = direct_normal_irradiance_wpm2(el, day_of_year_at(day, t), RATIO_20KM)
    level = beam * incidence_factor(el, az, 0.0, 0.0, 1.0)
    assert level == pytest.approx(irradiance_level_wpm2(phi, day, t, RATIO_20KM), rel=1e-12)
    assert direct_normal_irradiance_wpm2(-0.01, day, RATIO_20KM) == 0.0


# --- one implementation: compiled and interpreted agree ---------------------------------------


@pytest.mark.parametrize(
    "name, args",
    [
        ("day_of_year_at", (364, 47.5)),
        ("declination_rad", (172.3,)),
        ("earth_sun_distance_factor", (3.5,)),
        ("hour_angle_rad", (31.25,)),
        ("sun_elevation_rad", (rad(35.0), 172, 9.5)),
        ("sun_azimuth_rad", (rad(-20.0), 300, 15.25)),
        ("relative_air_mass_kasten_young", (rad(3.0),)),
        ("transmittance", (rad(12.0), RATIO_20KM)),
        ("transmittance", (rad(-1.5), RATIO_20KM, rad(4.5))),
        ("limb_air_mass", (rad(-2.0), rad(4.5))),
        ("direct_normal_irradiance_wpm2", (rad(12.0), 172.4, RATIO_20KM, 1361.0)),
        ("irradiance_level_wpm2", (rad(35.0), 172, 10.0, RATIO_20KM, 1361.0)),
        ("incidence_factor", (rad(30.0), rad(100.0), rad(15.0), rad(3.0), rad(60.0))),
        ("day_length_h", (rad(35.0), 172)),
        ("daily_irradiation_wh_per_m2", (rad(35.0), 172, RATIO_20KM, 1361.0, 288)),
    ],
)
def test_compiled_and_python_calls_agree(name, args):
    function = getattr(solar, name)
    assert function(*args) == pytest.approx(function.py_func(*args), rel=1e-12, abs=1e-15)


# ---------------------------------------------------------------------------- tilting panels


def test_tilting_panels_in_level_flight_tilt_back_by_the_angle_of_attack():
    from dataclasses import replace

    import aether_fdm as ae

    sc = ae.load_scenario("zephyr-class")
    assert sc.sun.tilting
    schedule = ae.upwind_schedule(sc)  # level: flight path 0 throughout, so the pitch attitude is alpha
    tilted = ae.simulate_schedule(sc, schedule, closed_loop=False)
    level = ae.simulate_schedule(replace(sc, sun=sc.sun._replace(tilting=False)), schedule, closed_loop=False)
    a = sc.airframe
    alpha = (tilted.cl - a.cl0) / a.lift_slope_per_rad  # the linear lift curve, by hand
    assert np.all((alpha > math.radians(3)) & (alpha < math.radians(8)))  # CL about 1: a few degrees nose up
    for k in range(0, tilted.n_steps, 37):
        beam, sn, se, su = solar.sun_beam(sc.sun, tilted.time_h[k])
        psi = tilted.heading_rad[k]
        # the normal tilted back by alpha: cos i = cos(alpha) sin(el) - sin(alpha) cos(el) cos(az - psi)
        cos_i = math.cos(alpha[k]) * su - math.sin(alpha[k]) * (math.cos(psi) * sn + math.sin(psi) * se)
        assert tilted.solar_w[k] == pytest.approx(beam * max(0.0, cos_i), rel=1e-9, abs=1e-9)
    day = tilted.solar_w > 0
    assert 0.97 < tilted.solar_w[day].sum() / level.solar_w[day].sum() < 1.03  # a few degrees change the day little


@pytest.mark.slow
def test_a_nose_up_panel_gains_facing_the_low_sun_and_loses_facing_away():
    import aether_fdm as ae
    from aether_fdm.physics.solar import sun_azimuth_rad
    from aether_fdm.planning.schedule import Schedule

    sc = ae.load_scenario("zephyr-class")
    t = 7.0  # morning: the sun is low in the east
    az = sun_azimuth_rad(sc.sun.latitude_rad, sc.sun.day_of_year, t)
    powers = {}
    for name, heading in (("away", az), ("toward", az + math.pi)):  # nose up tilts the panel toward the tail
        s = Schedule(1.0, np.array([28.0]), np.array([heading % (2 * math.pi)]), np.array([math.radians(4.0)]),
                     start_time_h=t)  # fmt: skip
        traj = ae.simulate_schedule(sc, s, closed_loop=False, hours=0.1, start=ae.FlightState(t, 0, 0, 20000, 5000))
        powers[name] = traj.solar_w[0]
    level = solar.solar_power_w(sc.sun, t)
    assert powers["toward"] > level > powers["away"] > 0  # the tail toward the sun tips the panel to it


def test_the_6dof_harvest_uses_the_aircrafts_attitude():
    import aether_fdm as ae
    from aether_fdm.physics.solar import sun_beam, sun_elevation_rad
    from aether_fdm.sixdof.flight import fly_schedule

    sc = ae.load_scenario("zephyr-class", {"mission.start_time": {"value": 9.0, "unit": "h"}})  # the sun is up
    traj = fly_schedule(sc, ae.upwind_schedule(sc), hours=0.2).trajectory
    assert np.ptp(traj.roll_rad) > 0 or np.ptp(traj.pitch_attitude_rad) > 0
    for k in (60, 300, 600):
        t = traj.time_h[k]
        el = sun_elevation_rad(sc.sun.latitude_rad, sc.sun.day_of_year, t)
        az = sun_azimuth_rad(sc.sun.latitude_rad, sc.sun.day_of_year, t)
        beam = sun_beam(sc.sun, t)[0]
        roll, pitch, heading = traj.roll_rad[k], traj.pitch_attitude_rad[k], traj.heading_rad[k]
        assert traj.solar_w[k] == pytest.approx(
            beam * incidence_factor(el, az, roll, pitch, heading), rel=1e-9, abs=1e-9
        )


# ------------------------------------------------------------------------ BYU's panel model


def byu_by_hand(g):
    """Martin et al.'s fit (BYU-PRISM hale-trajectory, aircraft_template.panel_efficiency), written again."""
    return 0.12 * (1 - 0.0021888986107182 * (216.66 - 298.15 + (20.0310337470507 - 20) * g / 0.519455027587048)
                   + 0.413220518404272 * math.log10(g + 0.01))  # fmt: skip


def test_byus_panel_efficiency_is_their_fit_of_the_irradiance():
    for g in (1.0, 10.0, 100.0, 500.0, 1000.0, 1300.0):
        assert solar.byu_efficiency(g) == pytest.approx(byu_by_hand(g), rel=1e-12)
    assert solar.byu_efficiency(1300.0) == pytest.approx(0.275, abs=0.001)  # the top of their tables' 0.12-0.274
    assert solar.byu_efficiency(100.0) == pytest.approx(0.239, abs=0.001)
    values = [solar.byu_efficiency(g) for g in np.geomspace(1.0, 1400.0, 40)]
    assert np.all(np.diff(values) > 0) and 0.12 < values[0] < values[-1] < 0.28  # more light, better cells


def test_the_byu_panel_gives_area_times_irradiance_times_its_efficiency_in_both_models():
    import aether_fdm as ae

    sc = ae.load_scenario("byu-aquila", {"solar.panel_model": "byu"})  # drops the file's 25 %
    sun = sc.sun
    assert sun.panel_model == solar.BYU_EFFICIENCY and sun.panel_efficiency == 1.0
    t = 12.0
    g_level = irradiance_level_wpm2(sun.latitude_rad, sun.day_of_year, t, sun.pressure_ratio, sun.irradiance_wpm2)
    assert solar.solar_power_w(sun, t) == pytest.approx(60.0 * g_level * byu_by_hand(g_level), rel=1e-12)
    el, az = (
        sun_elevation_rad(sun.latitude_rad, sun.day_of_year, t),
        sun_azimuth_rad(sun.latitude_rad, sun.day_of_year, t),
    )
    beam, *_ = solar.sun_beam(sun, t)
    g_tilted = beam / 60.0 * incidence_factor(el, az, rad(4.0), rad(6.0), rad(30.0))
    assert solar.solar_power_tilted_w(sun, t, rad(4.0), rad(6.0), rad(30.0)) == pytest.approx(
        60.0 * g_tilted * byu_by_hand(g_tilted), rel=1e-12
    )
    constant = ae.load_scenario("byu-aquila")
    assert constant.sun.panel_model == solar.CONSTANT_EFFICIENCY and constant.sun.panel_efficiency == 0.25
    # the kinematic kernel: every step's harvest is the panel law of its incidence (an orbit flight)
    schedule = ae.upwind_schedule(sc)
    traj = ae.simulate_schedule(sc, schedule, closed_loop=False, hours=1.0, start=ae.FlightState(t, 0, 0, 18288, 5000))
    const = ae.simulate_schedule(constant, schedule, closed_loop=False, hours=1.0,
                                 start=ae.FlightState(t, 0, 0, 18288, 5000))  # fmt: skip
    rated = const.solar_w / 0.25  # A G at the same attitude: the flights are the same until the battery differs
    g = rated[:50] / 60.0
    assert traj.solar_w[:50] == pytest.approx(rated[:50] * np.array([byu_by_hand(x) for x in g]), rel=1e-9)


def test_the_byu_panel_model_is_refused_beside_a_rated_efficiency(tmp_path):
    import aether_fdm as ae
    from aether_fdm.errors import InputError

    path = tmp_path / "both.toml"
    path.write_text(
        'base = "byu-aquila"\n[solar]\npanel_model = "byu"\npanel_efficiency = { value = 25, unit = "%" }\n'
    )
    with pytest.raises(InputError, match=r"both.toml: solar.panel_efficiency: not used by the byu panel model"):
        ae.load_scenario(str(path))
    path.write_text('base = "byu-aquila"\n[solar]\npanel_model = "byu"\n')  # the base's 25 % is dropped
    assert ae.load_scenario(str(path)).sun.panel_model == solar.BYU_EFFICIENCY
    with pytest.raises(InputError, match=r'solar.panel_model: unknown model "sunpower"'):
        ae.load_scenario("byu-aquila", {"solar.panel_model": "sunpower"})

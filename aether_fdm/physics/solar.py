"""Solar power in: the seed document's half-sine day, or the real sun's geometry.

Half-sine: P_in(t) = eta_s A I_sc sin(pi (t - t_rise) / (t_set - t_rise)) for
t_rise <= t <= t_set (local solar time of day, hours), else 0. The seed uses t_rise = 6 h,
t_set = 18 h. Geometric: P_in(t) = eta_s A I_level(latitude, day, t, p / p0), level panels.

Sun geometry (the functions below the half-sine model): declination and the Earth-Sun
distance factor (r0 / r)^2 from Spencer's (1971) Fourier series, elevation and compass
azimuth from the spherical-astronomy relation sin(el) = sin(phi) sin(delta) +
cos(phi) cos(delta) cos(h), and a clear-sky direct beam S0 (r0 / r)^2 T(el, p) with the
Kasten & Young (1989) air mass and a broadband optical depth taken from the ESRA beam model
(Rigollier et al. 2000: Kasten's pyrheliometric formula, Linke turbidity 2, Rayleigh optical
thickness of Kasten 1996 at air mass 1) scaled by p / p0; S0 = 1361 W/m^2 (Kopp & Lean 2011).
Time is local apparent solar time, so solar noon is 12:00 by definition and no equation of
time or longitude enters. Limits: a 365-day year with Spencer's fixed calendar (leap days
and the drift of the equinox dates are ignored: against the Astronomical Almanac's
low-precision Sun for 2021-2028 the declination is off by up to 0.35 deg near the equinoxes,
under 0.04 deg within 3 days of the solstices, and (r0 / r)^2 by about 0.001); geometric elevation
above the local horizontal (no refraction); the sun is seen down to the dip of the horizon at
the panels' altitude, acos(R / (R + h)) (4.5 deg at 20 km), through the limb of the air below
the aircraft (``transmittance``: the grazing column of an isothermal stratosphere, dark within
about 2 deg of the dip), so only panels tilted toward the sun see it below the horizontal;
direct beam only (no diffuse, no albedo); pressure scaling of the whole optical depth puts only
p / p0 of the ozone above the aircraft, while most of the ozone column lies above 20 km, so at 20 km the beam is
overestimated by up to about 2 % (ozone absorbs roughly 2-3 % of the beam at zenith).
"""

import math
from typing import NamedTuple

from numba import njit

from .angles import wrap_2pi
from .atmosphere import G0_MPS2, R_AIR_JPKGK, temperature_pressure_scalar
from .geodesy import MEAN_EARTH_RADIUS_M

HALF_SINE, GEOMETRIC = 0, 1  # Sun.model codes
CONSTANT_EFFICIENCY, BYU_EFFICIENCY = 0, 1  # Sun.panel_model codes: eta_s fixed, or BYU's eta(G)

# BYU's fit of their panel's efficiency to the irradiance on it at 20 km (BYU-PRISM
# hale-trajectory, Aircraft/aircraft_template.py ``panel_efficiency``; Martin et al. 2019):
# eta(G) = 0.12 (1 - beta (T_11 - T_ref + (T_noct - 20) G / G_noct) + gamma log10(G + 0.01)),
# G [W/m^2] on the panel; 0.14 at 1 W/m^2, 0.24 at 100, 0.275 at 1300.
BYU_ETA = 0.12
BYU_BETA = 0.0021888986107182  # temperature coefficient [1/K]
BYU_T_REF_K = 298.15
BYU_GAMMA = 0.413220518404272  # irradiance coefficient [-]
BYU_T_NOCT_K = 20.0310337470507  # their fit's nominal operating cell temperature term [K]
BYU_G_NOCT_WPM2 = 0.519455027587048  # [W/m^2]
BYU_T_AMBIENT_K = 216.66  # ISA temperature above 11 km [K]


class Sun(NamedTuple):
    """Panel and sun parameters of either model (immutable; passable to compiled kernels)."""

    model: int  # HALF_SINE (the seed document's day) or GEOMETRIC (sun position)
    panel_area_m2: float  # illuminated panel area A [m^2]
    panel_efficiency: float  # eta_s, solar -> electrical, including MPPT [-]
    irradiance_wpm2: float  # half-sine: I_sc at solar noon; geometric: solar constant S0 [W/m^2]
    sunrise_h: float = 6.0  # half-sine: local solar time of sunrise [h]
    sunset_h: float = 18.0  # half-sine: local solar time of sunset [h]
    latitude_rad: float = 0.0  # geometric: latitude of the station [rad]
    day_of_year: float = 172.0  # geometric: day of year at t = 0 (1 = 1 January) [d]
    pressure_ratio: float = 0.0  # geometric: p / p0 at the planning altitude, for the transmittance [-]
    tilting: bool = False  # geometric: the panels tilt with the aircraft (False: level panels)
    horizon_dip_rad: float = 0.0  # geometric: the sun is seen down to -dip (``horizon_dip_rad``) [rad]
    panel_model: int = CONSTANT_EFFICIENCY  # BYU_EFFICIENCY: eta(G) of BYU's panel (panel_efficiency is then 1)


def half_sine_sun(panel_area_m2, panel_efficiency, irradiance_wpm2, sunrise_h=6.0, sunset_h=18.0, byu_panel=False):
    """The seed document's day: P = eta A I_sc sin(pi (t - t_rise) / (t_set - t_rise))
    (``byu_panel``: eta = ``byu_efficiency`` of the irradiance, ``panel_efficiency`` unused)."""
    eta, model = (1.0, BYU_EFFICIENCY) if byu_panel else (panel_efficiency, CONSTANT_EFFICIENCY)
    return Sun(HALF_SINE, panel_area_m2, eta, irradiance_wpm2, sunrise_h, sunset_h, panel_model=model)


def geometric_sun(
    panel_area_m2,
    panel_efficiency,
    latitude_rad,
    day_of_year,
    pressure_ratio,
    solar_constant_wpm2=None,
    tilting=False,
    altitude_m=0.0,
    byu_panel=False,
):
    """Panels under the real sun at a latitude and date (see the geometry below): level, or
    ``tilting`` with the aircraft's attitude (``solar_power_tilted_w``), seen from
    ``altitude_m`` [m] (the horizon's dip; 0: the sun sets at the horizontal); ``byu_panel``:
    the efficiency is ``byu_efficiency`` of the irradiance on the panel (``panel_efficiency`` unused)."""
    s0 = SOLAR_CONSTANT_WPM2 if solar_constant_wpm2 is None else solar_constant_wpm2
    eta, model = (1.0, BYU_EFFICIENCY) if byu_panel else (panel_efficiency, CONSTANT_EFFICIENCY)
    return Sun(
        GEOMETRIC, panel_area_m2, eta, s0, 0.0, 0.0, latitude_rad, day_of_year, pressure_ratio, tilting,
        horizon_dip_rad(altitude_m), model,
    )  # fmt: skip


@njit(cache=True, inline="always")
def byu_efficiency(irradiance_wpm2):
    """BYU's panel efficiency [-] at ``irradiance_wpm2`` [W/m^2] on the panel (the fit above;
    their cells at the 216.66 K of the stratosphere, warmed by the sun they absorb)."""
    g = max(0.0, irradiance_wpm2)
    temperature_term = BYU_T_AMBIENT_K - BYU_T_REF_K + (BYU_T_NOCT_K - 20.0) * g / BYU_G_NOCT_WPM2
    return BYU_ETA * (1.0 - BYU_BETA * temperature_term + BYU_GAMMA * math.log10(g + 0.01))


@njit(cache=True, inline="always")
def panel_power_w(sun, rated_w):
    """The panels' electrical power [W] from ``rated_w`` = panel_efficiency A G, the power at
    the rated efficiency: itself for a constant efficiency; for BYU's panel (rated at 1, so
    ``rated_w`` is A G) A G eta(G), with G = ``rated_w`` / A the irradiance on the panel."""
    if sun.panel_model != BYU_EFFICIENCY or rated_w <= 0.0 or sun.panel_area_m2 <= 0.0:
        return rated_w
    return rated_w * byu_efficiency(rated_w / sun.panel_area_m2)


@njit(cache=True)
def peak_power_w(sun):
    """Half-sine model: P_max = eta_s A I_sc [W] (eta_s of I_sc for BYU's panel)."""
    return panel_power_w(sun, sun.panel_efficiency * sun.panel_area_m2 * sun.irradiance_wpm2)


@njit(cache=True)
def solar_power_w(sun, time_h):
    """Electrical power from the panels [W] at ``time_h`` hours after local midnight of day 0
    (of ``sun.day_of_year`` for the geometric model; level panels)."""
    if sun.model == GEOMETRIC:
        irradiance = irradiance_level_wpm2(
            sun.latitude_rad, sun.day_of_year, time_h, sun.pressure_ratio, sun.irradiance_wpm2
        )
        return panel_power_w(sun, sun.panel_efficiency * sun.panel_area_m2 * irradiance)
    tod = time_h % 24.0
    if tod < sun.sunrise_h or tod > sun.sunset_h:
        return 0.0
    rated = sun.panel_efficiency * sun.panel_area_m2 * sun.irradiance_wpm2
    return panel_power_w(sun, rated * math.sin(math.pi * (tod - sun.sunrise_h) / (sun.sunset_h - sun.sunrise_h)))


@njit(cache=True)
def sun_beam(sun, time_h):
    """(eta A DNI [W], sun unit vector north, east, up) at ``time_h``: the power a panel
    facing the sun would give at the rated efficiency (``panel_power_w`` of beam x incidence
    is the panels' output), and where the sun is (zeros at night and for the half-sine day,
    which has no sun direction)."""
    if sun.model != GEOMETRIC:
        return 0.0, 0.0, 0.0, 0.0
    el = sun_elevation_rad(sun.latitude_rad, sun.day_of_year, time_h)
    if el <= -sun.horizon_dip_rad:
        return 0.0, 0.0, 0.0, 0.0
    az = sun_azimuth_rad(sun.latitude_rad, sun.day_of_year, time_h)
    d = day_of_year_at(sun.day_of_year, time_h)
    dni = direct_normal_irradiance_wpm2(el, d, sun.pressure_ratio, sun.irradiance_wpm2, sun.horizon_dip_rad)
    ce = math.cos(el)
    return sun.panel_efficiency * sun.panel_area_m2 * dni, ce * math.cos(az), ce * math.sin(az), math.sin(el)


@njit(cache=True)
def solar_power_tilted_w(sun, time_h, roll_rad, pitch_rad, heading_rad):
    """Electrical power from the panels [W] when they tilt with the aircraft (roll, pitch
    attitude, compass heading [rad]): eta A DNI x ``incidence_factor``. Level panels, and
    the half-sine day, are ``solar_power_w``."""
    if sun.model != GEOMETRIC or not sun.tilting:
        return solar_power_w(sun, time_h)
    beam, _, _, _ = sun_beam(sun, time_h)
    if beam == 0.0:
        return 0.0
    el = sun_elevation_rad(sun.latitude_rad, sun.day_of_year, time_h)
    az = sun_azimuth_rad(sun.latitude_rad, sun.day_of_year, time_h)
    return panel_power_w(sun, beam * incidence_factor(el, az, roll_rad, pitch_rad, heading_rad))


def daily_energy_wh(sun):
    """Harvest of the first day [Wh] on level panels: (2 / pi) P_max (t_set - t_rise) for the
    half-sine day, eta A times the daily irradiation for the geometric model (for BYU's panel,
    the midpoint sum of ``solar_power_w`` over the day in 1-minute steps)."""
    if sun.panel_model == BYU_EFFICIENCY:
        return sum(solar_power_w(sun, (k + 0.5) / 60.0) for k in range(1440)) / 60.0
    if sun.model == GEOMETRIC:
        return (
            sun.panel_efficiency
            * sun.panel_area_m2
            * daily_irradiation_wh_per_m2(sun.latitude_rad, sun.day_of_year, sun.pressure_ratio, sun.irradiance_wpm2)
        )
    return 2.0 / math.pi * peak_power_w(sun) * (sun.sunset_h - sun.sunrise_h)


# ---------------------------------------------------------------------------------------------
# Sun geometry and clear-sky direct beam. Time: local apparent solar time [h] from local
# midnight of ``day_of_year`` (1 = 1 January); solar noon is 12:00 by definition, so no
# equation of time is needed. A time >= 24 h is a later day; the year has 365 days and wraps.

SOLAR_CONSTANT_WPM2 = 1361.0  # total solar irradiance at 1 AU, Kopp & Lean (2011) [W/m^2]
# Pressure scale height of the isothermal ISA stratosphere (11-20 km, 216.65 K): R T / g0 [m].
STRATOSPHERE_SCALE_HEIGHT_M = R_AIR_JPKGK * temperature_pressure_scalar(20000.0)[0] / G0_MPS2
DAYS_PER_YEAR = 365.0  # Spencer's (1971) year [d]
HOUR_ANGLE_RAD_PER_H = math.pi / 12.0  # the Earth turns 15 deg per hour of solar time [rad/h]

# Kasten & Young (1989), Appl. Opt. 28, 4735: AM = 1 / (sin(el) + a (el_deg + b)^-c).
_KY89_A = 0.50572
_KY89_B_DEG = 6.07995
_KY89_C = 1.6364

# Broadband optical depth at sea level for air mass 1, from the ESRA beam model (Rigollier,
# Bauer & Wald 2000, Solar Energy 68, 33): B_n = S0 E0 exp(-0.8662 T_L m delta_R(m)), with
# the Rayleigh optical thickness of a clean dry atmosphere delta_R(m) of Kasten (1996),
# frozen at m = 1 (0.1210), and a Linke turbidity T_L = 2 (very clear, dry sky: Rayleigh,
# ozone and a little water vapour and aerosol). tau0 = 0.8662 * 2 * 0.1210 = 0.2096,
# i.e. T = 0.811 at sea level and 0.9886 at 20 km (p / p0 = 0.0546) with the sun at zenith.
LINKE_TURBIDITY = 2.0  # T_L (air mass 2) of a very clear sky [-]
RAYLEIGH_OPTICAL_THICKNESS_AM1 = 1.0 / (6.6296 + 1.7513 - 0.1202 + 0.0065 - 0.00013)  # Kasten 1996 [-]
BROADBAND_OPTICAL_DEPTH = 0.8662 * LINKE_TURBIDITY * RAYLEIGH_OPTICAL_THICKNESS_AM1  # tau0 [-]


@njit(cache=True)
def day_of_year_at(day_of_year, solar_time_h):
    """Fractional day of year [d] at ``solar_time_h`` [h] after local midnight of ``day_of_year``.

    d = day_of_year + t / 24: an integer is the midnight that starts that day (1.0 = 00:00 on
    1 January, Spencer's Gamma = 0); the result wraps into [1, 366) after 365 days.
    """
    d = day_of_year + solar_time_h / 24.0
    return 1.0 + (d - 1.0) % DAYS_PER_YEAR


@njit(cache=True)
def _fractional_year_rad(day_of_year):
    """Spencer's day angle Gamma = 2 pi (d - 1) / 365 [rad]."""
    return 2.0 * math.pi * (day_of_year - 1.0) / DAYS_PER_YEAR


def equation_of_time_min(day_of_year):
    """Apparent minus mean solar time [min] on (fractional) ``day_of_year``: Spencer's (1971)
    series, E = 229.18 (0.000075 + 0.001868 cos G - 0.032077 sin G - 0.014615 cos 2G
    - 0.040849 sin 2G), within about 0.5 min of the almanac (-14 min in February, +16 in
    November)."""
    g = _fractional_year_rad(day_of_year)
    return 229.18 * (
        0.000075
        + 0.001868 * math.cos(g)
        - 0.032077 * math.sin(g)
        - 0.014615 * math.cos(2 * g)
        - 0.040849 * math.sin(2 * g)
    )


def solar_clock_from_utc(utc, longitude_deg):
    """(day_of_year, solar_time_h) of a UTC instant at ``longitude_deg`` [deg, east +]:
    local apparent solar time = UTC + longitude / 15 h + equation of time, and the local
    (solar) date's day of year (1 = 1 January). ``utc``: a timezone-aware datetime."""
    import datetime as _dt

    utc = utc.astimezone(_dt.UTC)
    mean = utc + _dt.timedelta(hours=longitude_deg / 15.0)
    day0 = mean.timetuple().tm_yday + (mean.hour + mean.minute / 60.0) / 24.0
    apparent = mean + _dt.timedelta(minutes=equation_of_time_min(day0))
    hours = apparent.hour + apparent.minute / 60.0 + (apparent.second + apparent.microsecond * 1e-6) / 3600.0
    return float(apparent.timetuple().tm_yday), hours


@njit(cache=True)
def declination_rad(day_of_year):
    """Solar declination delta [rad], Spencer (1971): 0.0006 rad max error in his fit year.

    Against the Astronomical Almanac for 2021-2028 the error reaches 0.006 rad (0.35 deg)
    near the equinoxes, because their calendar dates drift and Spencer's year does not.

    ``day_of_year`` [d] may be fractional (``day_of_year_at``: an integer is the midnight
    starting that day), so the declination moves smoothly over a multi-day flight.
    """
    g = _fractional_year_rad(day_of_year)
    return (
        0.006918
        - 0.399912 * math.cos(g)
        + 0.070257 * math.sin(g)
        - 0.006758 * math.cos(2.0 * g)
        + 0.000907 * math.sin(2.0 * g)
        - 0.002697 * math.cos(3.0 * g)
        + 0.001480 * math.sin(3.0 * g)
    )


@njit(cache=True)
def earth_sun_distance_factor(day_of_year):
    """Eccentricity correction E0 = (r0 / r)^2 [-], Spencer (1971); ``day_of_year`` [d] as above."""
    g = _fractional_year_rad(day_of_year)
    return (
        1.000110
        + 0.034221 * math.cos(g)
        + 0.001280 * math.sin(g)
        + 0.000719 * math.cos(2.0 * g)
        + 0.000077 * math.sin(2.0 * g)
    )


@njit(cache=True)
def hour_angle_rad(solar_time_h):
    """Hour angle h = 15 deg/h (t - 12 h) [rad] of local apparent solar time [h], in [-pi, pi)."""
    return HOUR_ANGLE_RAD_PER_H * (solar_time_h % 24.0 - 12.0)


@njit(cache=True)
def sun_elevation_rad(latitude_rad, day_of_year, solar_time_h):
    """Geometric sun elevation above the local horizontal [rad] (no refraction).

    sin(el) = sin(phi) sin(delta) + cos(phi) cos(delta) cos(h), with latitude phi [rad],
    the declination at the fractional day of ``day_of_year`` [d] and ``solar_time_h`` [h]
    (local apparent solar time, noon = 12 h, no equation of time).
    """
    delta = declination_rad(day_of_year_at(day_of_year, solar_time_h))
    h = hour_angle_rad(solar_time_h)
    s = math.sin(latitude_rad) * math.sin(delta) + math.cos(latitude_rad) * math.cos(delta) * math.cos(h)
    return math.asin(min(1.0, max(-1.0, s)))


@njit(cache=True)
def sun_azimuth_rad(latitude_rad, day_of_year, solar_time_h):
    """Sun compass azimuth [rad], clockwise from north, in [0, 2 pi); arguments as ``sun_elevation_rad``.

    From the sun's direction in the local frame: east = -cos(delta) sin(h),
    north = cos(phi) sin(delta) - sin(phi) cos(delta) cos(h). Undefined (0) at the zenith.
    """
    delta = declination_rad(day_of_year_at(day_of_year, solar_time_h))
    h = hour_angle_rad(solar_time_h)
    east = -math.cos(delta) * math.sin(h)
    north = math.cos(latitude_rad) * math.sin(delta) - math.sin(latitude_rad) * math.cos(delta) * math.cos(h)
    return wrap_2pi(math.atan2(east, north))


@njit(cache=True)
def relative_air_mass_kasten_young(elevation_rad):
    """Relative optical air mass [-] at sea level, Kasten & Young (1989); inf below the horizon.

    AM = 1 / (sin(el) + 0.50572 (el_deg + 6.07995)^-1.6364), elevation [rad]; the formula is
    for the refracted elevation, the difference is negligible above a few degrees.
    """
    if elevation_rad <= 0.0:
        return math.inf
    el_deg = math.degrees(elevation_rad)
    return 1.0 / (math.sin(elevation_rad) + _KY89_A * (el_deg + _KY89_B_DEG) ** -_KY89_C)


def horizon_dip_rad(altitude_m):
    """Dip of the horizon [rad] seen from ``altitude_m`` [m] above a spherical Earth of mean
    radius R: acos(R / (R + h)), the elevation of the ray tangent to the surface (0 at or
    below sea level; 4.54 deg at 20 km). No refraction."""
    if altitude_m <= 0.0:
        return 0.0
    return math.acos(MEAN_EARTH_RADIUS_M / (MEAN_EARTH_RADIUS_M + altitude_m))


@njit(cache=True)
def limb_air_mass(elevation_rad, dip_rad):
    """Relative air mass [-] of a ray below the horizontal (-dip < el <= 0), in units of the
    vertical column above the observer: the ray from the sun grazes the limb down to the
    tangent radius r_t = r_0 cos(el) (r_0 = R / cos(dip)) and climbs back to the aircraft.

    Column along it = 2 N_h(r_t) - N(r_0, |el|): twice the horizontal column from the tangent
    point, less the part beyond the aircraft, the column it would see at +|el|. In an
    exponential atmosphere of scale height H (the isothermal stratosphere) the horizontal
    column relative to the vertical one scales as (rho_t / rho_0) sqrt(r_t / r_0) =
    exp((r_0 - r_t) / H) sqrt(r_t / r_0) (Chapman's grazing limit), taken relative to the
    Kasten & Young air mass at the horizontal so that AM is continuous at el = 0:
    AM = 2 AM_KY(0) exp((r_0 - r_t) / H) sqrt(r_t / r_0) - AM_KY(|el|). Elevation and
    ``dip_rad`` [rad]; H = ``STRATOSPHERE_SCALE_HEIGHT_M``.
    """
    r0 = MEAN_EARTH_RADIUS_M / math.cos(dip_rad)
    rt = r0 * math.cos(elevation_rad)
    am0 = 1.0 / (_KY89_A * _KY89_B_DEG**-_KY89_C)
    up = relative_air_mass_kasten_young(-elevation_rad) if elevation_rad < 0.0 else am0
    return 2.0 * am0 * math.exp((r0 - rt) / STRATOSPHERE_SCALE_HEIGHT_M) * math.sqrt(rt / r0) - up


@njit(cache=True)
def transmittance(elevation_rad, pressure_ratio, dip_rad=0.0):
    """Clear-sky broadband direct-beam transmittance of the air above the aircraft [-].

    T = exp(-tau0 (p / p0) AM(el)), with tau0 = ``BROADBAND_OPTICAL_DEPTH`` (ESRA, Linke
    turbidity 2), the Kasten & Young (1989) air mass above the horizontal and
    ``limb_air_mass`` below it, sun elevation [rad] and the static pressure ratio p / p0 [-]
    (p0 = 101325 Pa); 0 with the sun at or below -``dip_rad``, the horizon's dip [rad]
    (``horizon_dip_rad``; 0, the default, sets the sun at the horizontal).
    """
    if elevation_rad <= -dip_rad or (elevation_rad <= 0.0 and dip_rad <= 0.0):
        return 0.0
    if elevation_rad > 0.0:
        air_mass = relative_air_mass_kasten_young(elevation_rad)
    else:
        air_mass = limb_air_mass(elevation_rad, dip_rad)
    return math.exp(-BROADBAND_OPTICAL_DEPTH * pressure_ratio * air_mass)


@njit(cache=True)
def direct_normal_irradiance_wpm2(
    elevation_rad, day_of_year, pressure_ratio, solar_constant_wpm2=SOLAR_CONSTANT_WPM2, dip_rad=0.0
):
    """Direct beam on a surface facing the sun [W/m^2]: S0 (r0 / r)^2 T(el, p / p0); 0 with
    the sun at or below -``dip_rad`` (0: at or below the horizontal).

    Sun elevation [rad], fractional ``day_of_year`` [d] (``day_of_year_at``), pressure ratio
    p / p0 [-], solar constant S0 [W/m^2], the horizon's dip [rad]. Diffuse sky light and
    ground albedo are ignored. Multiply by ``incidence_factor`` for a tilted panel.
    """
    tau = transmittance(elevation_rad, pressure_ratio, dip_rad)
    if tau == 0.0:
        return 0.0
    return solar_constant_wpm2 * earth_sun_distance_factor(day_of_year) * tau


@njit(cache=True)
def irradiance_level_wpm2(
    latitude_rad, day_of_year, solar_time_h, pressure_ratio, solar_constant_wpm2=SOLAR_CONSTANT_WPM2
):
    """Direct irradiance on a level panel [W/m^2]: S0 (r0 / r)^2 T sin(el) for el > 0, else 0.

    Latitude [rad], ``day_of_year`` [d], local apparent solar time [h] (noon = 12 h, no
    equation of time), pressure ratio p / p0 at the panel [-] (0 = top of the atmosphere),
    solar constant S0 [W/m^2]. Direct beam only: diffuse sky light and albedo are ignored.
    """
    el = sun_elevation_rad(latitude_rad, day_of_year, solar_time_h)
    d = day_of_year_at(day_of_year, solar_time_h)
    return direct_normal_irradiance_wpm2(el, d, pressure_ratio, solar_constant_wpm2) * max(0.0, math.sin(el))


@njit(cache=True)
def incidence(sun_n, sun_e, sun_u, heading_n, heading_e, cos_pitch, sin_pitch, cos_roll, sin_roll):
    """cos of the angle between the sun and the wing-panel normal, unclipped [-], from the
    sun's unit vector (north, east, up), the unit heading (north, east) and the cos and sin
    of the pitch attitude theta (nose up +) and the roll phi (right wing down +).

    The panel normal is the aircraft's up axis through the wing, tilted back by the pitch
    and toward the right wing by the roll: with the heading h and its right r = (-h_e, h_n),
    cos(i) = cos(phi) (cos(theta) s_up - sin(theta) h.s) + sin(phi) r.s;
    for roll = pitch = 0 this is the sun's elevation sine.
    """
    along = heading_n * sun_n + heading_e * sun_e
    right = -heading_e * sun_n + heading_n * sun_e
    return cos_roll * (cos_pitch * sun_u - sin_pitch * along) + sin_roll * right


@njit(cache=True)
def incidence_factor(sun_elevation_rad, sun_azimuth_rad, roll_rad, pitch_rad, heading_rad):
    """``incidence`` clipped at 0, from Euler angles [rad]: sun elevation and compass azimuth,
    roll, pitch attitude and compass heading. With a = az - psi this is
    cos(phi) cos(theta) sin(el) - cos(phi) sin(theta) cos(el) cos(a) + sin(phi) cos(el) sin(a)."""
    ce = math.cos(sun_elevation_rad)
    cos_i = incidence(
        ce * math.cos(sun_azimuth_rad), ce * math.sin(sun_azimuth_rad), math.sin(sun_elevation_rad),
        math.cos(heading_rad), math.sin(heading_rad), math.cos(pitch_rad), math.sin(pitch_rad),
        math.cos(roll_rad), math.sin(roll_rad),
    )  # fmt: skip
    return max(0.0, cos_i)


@njit(cache=True)
def day_length_h(latitude_rad, day_of_year):
    """Hours with the sun's centre above the horizontal [h] (no refraction) on day ``day_of_year``.

    cos(H0) = -tan(phi) tan(delta), day length = 2 H0 / (15 deg/h), with the declination at
    solar noon of that day; 24 h in polar day, 0 h in polar night. Latitude [rad].
    """
    x = -math.tan(latitude_rad) * math.tan(declination_rad(day_of_year_at(day_of_year, 12.0)))
    if x <= -1.0:
        return 24.0
    if x >= 1.0:
        return 0.0
    return 2.0 * math.acos(x) / HOUR_ANGLE_RAD_PER_H


@njit(cache=True)
def daily_irradiation_wh_per_m2(
    latitude_rad, day_of_year, pressure_ratio, solar_constant_wpm2=SOLAR_CONSTANT_WPM2, steps=1440
):
    """Direct irradiation on a level panel over day ``day_of_year`` [Wh/m^2].

    Midpoint sum of ``irradiance_level_wpm2`` over 0-24 h of solar time in ``steps`` steps;
    latitude [rad], pressure ratio p / p0 [-], solar constant [W/m^2].
    """
    dt_h = 24.0 / steps
    total = 0.0
    for k in range(steps):
        total += irradiance_level_wpm2(latitude_rad, day_of_year, (k + 0.5) * dt_h, pressure_ratio, solar_constant_wpm2)
    return total * dt_h

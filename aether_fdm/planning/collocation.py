"""Direct collocation of a day: the yardstick the swarm's plan is measured against.

A second writing of the kinematic model's physics, smooth enough for a gradient-based
solver (CasADi's automatic differentiation, IPOPT's interior point), on a free trajectory:
no patterns, no segments, every minute its own airspeed, bank and flight path.

States at the nodes t_k = t_0 + k dt (dt the mission's time step): position north x and
east y, altitude z [m], air heading psi [rad], stored energy E [Wh] and, for a pack with a
thermal model, its temperature T [K]. Controls: true airspeed V, bank phi, air-relative
flight-path angle gamma, the bus's net power into the pack p (charging if positive) and
the power curtailed c [W]. The dynamics (trapezoidal collocation between the nodes):

    x' = V cos(gamma) cos(psi) + W_n,  y' = V cos(gamma) sin(psi) + W_e,  z' = V sin(gamma) + w_up
    psi' = g tan(phi) / V
    E' = OCV I  (the cells' chemical power; OCV I + R I^2 = eta_c p charging, p / eta_d discharging)
    C T' = I^2 R(T) + P_heater(T) - G (T - T_air(z))
    P_solar - P_out - P_heater - c = p,  c >= 0

with the kernel's laws written again: the US76 atmosphere (11-32 km), the lift CL = n m g
cos(gamma) / (q S), the aircraft's drag table CD(CL, ln Re) (bilinear, continued linearly in
CL, held in Re) or the parabolic polar, its propeller's eta(K) table (or the fixed or
actuator-disk efficiency), the avionics, the panels at the pitch attitude gamma + alpha(CL)
and the bank (the sun's beam and direction precomputed by ``physics.solar`` at the nodes),
BYU's eta(G) when chosen, the pack's OCV(SoC) and R(T), its capacity factor, heater and heat
balance. One net current, as the kernel's bus (a split into charge and discharge at once
would be a relaxation with a flat direction wherever the pack is full); curtailment is a
free slack, the pack's room the bound E <= E_max(T).

Constraints: the altitude band, within ``reach`` of the station (by default the heading
blend's start, so that the flown schedule's guidance does not bend it, or the guess's
farthest point if that is farther), the stall floor
V >= margin V_s,EAS sqrt(rho_0 / rho) and CL <= CL_max, the airspeed bound, the bank limit,
the pitch bounds on gamma and no braking (shaft power >= 0: a descent is at most the
power-off glide). Objective: the energy plans' own, (100 - E_end) + (100 - SoC_min) in
percentage points of the capacity, E_end the battery plus the height above the floor, with
E_end >= E_0 for a periodic day and the floor SoC as a penalty (the scenario's lambda_soc).

The result is a local optimum, not a bound: IPOPT starts from given trajectories (the
swarm's plan, the operator's rules) and ends at the nearest stationary point it finds.
It is written as a format-2 schedule of one-minute heading segments (air heading, airspeed,
the next node's altitude as the target), which both models fly through the guidance layer;
the kinematic model flies a heading segment without banking, so the turns' induced drag the
optimum paid is not charged there (the 6-DoF banks to turn). ``tests/test_collocation.py``
holds these laws equal to the kernel's on the same states and controls.
"""

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..physics.aerodynamics import G_MPS2, _table_value, drag_coefficient, flight_power_turn
from ..physics.atmosphere import (
    _BASE_H_M,
    _BASE_P_PA,
    _BASE_T_K,
    _LAPSE_KPM,
    EARTH_RADIUS_M,
    R_AIR_JPKGK,
    RHO0_KGPM3,
    SUTHERLAND_BETA,
    SUTHERLAND_S_K,
    air_state_scalar,
)
from ..physics.solar import BYU_EFFICIENCY, GEOMETRIC, solar_power_w, sun_beam
from ..physics.thermal import R_GAS_JPMOLK, fade_factor
from ..winds.fields import LINEAR_SHEAR
from . import trajectory as tr
from .guidance import stall_floor_at_density
from .schedule import PatternSchedule, command_row

BUS_SMOOTHING_W = 2.0  # the pack's charge / discharge efficiency corner rounded over this [W]
ATMOSPHERE_BLEND_M = 100.0  # the US76's corner at 20 km rounded over this [m]
INCIDENCE_SMOOTHING = 0.003  # the panels' max(0, cos i) rounded over this (an error of 0.2 % of the beam at 0)
HEATER_SMOOTHING = 0.05  # the thermostat's ramp rounded over this fraction of its band [-]
POLAR_DEGREES = (6, 2)  # the drag table's polynomial: degree in CL, in ln Re
PROP_DEGREE = 8  # the propeller's eta(ln K)
PROP_K_MAX = 0.3  # the propeller's fit up to this thrust coefficient (a climb at 5 deg from 18 km: about 0.1)
OCV_DEGREE = 12  # the pack's OCV(SoC)
MAX_ITERATIONS = 3000  # IPOPT's iteration limit
# IPOPT stops at an acceptable point when the objective has stopped moving (the day's optimum is
# flat: a full battery's afternoon does not care what is flown), within max_wall_time
IPOPT_OPTIONS = {"acceptable_tol": 1e-3, "acceptable_obj_change_tol": 1e-5, "acceptable_iter": 10,
                 "acceptable_constr_viol_tol": 1e-4}  # fmt: skip
CHECK_EVERY = 10  # iterations between looks at the iterate (keep the best feasible one)
FEASIBLE_VIOLATION = 1e-4  # an iterate this close to every (scaled) constraint counts as feasible
MAX_WALL_S = 600.0  # IPOPT's wall-time limit [s]: it returns its last iterate then
TOLERANCE = 1e-6  # IPOPT's (scaled) optimality tolerance


def _casadi():
    try:
        import casadi
    except ImportError:
        raise InputError(
            "--method collocation needs CasADi: pip install 'aether_fdm[collocation]' (casadi, with IPOPT inside)"
        ) from None
    return casadi


# ---------------------------------------------------------------------------- the laws, again
# Each takes CasADi expressions (or floats) and mirrors one compiled law of physics/ or planning/.


def atmosphere(ca, z):
    """(density [kg/m^3], viscosity [Pa s], temperature [K]) of the US76 from 11 to 32 km
    geopotential (``atmosphere.temperature_pressure_scalar``'s layers 1 and 2), the layers'
    corner at 20 km rounded over ATMOSPHERE_BLEND_M (each layer's formula continued beyond
    it, blended: the two agree there in T, p and dp/dh, so the density is within 7e-5 of the
    US76's; the band's flights cross 20 km twice a day, and a corner in the density's slope
    there is one the solver's Newton steps cannot see)."""
    h = EARTH_RADIUS_M * z / (EARTH_RADIUS_M + z)
    t1, p1 = _BASE_T_K[1], _BASE_P_PA[1]
    t2, p2, lapse = _BASE_T_K[2], _BASE_P_PA[2], _LAPSE_KPM[2]
    t_low, p_low = t1, p1 * ca.exp(-G_MPS2 * (h - _BASE_H_M[1]) / (R_AIR_JPKGK * t1))
    t_high = t2 + lapse * (h - _BASE_H_M[2])
    p_high = p2 * (t_high / t2) ** (-G_MPS2 / (R_AIR_JPKGK * lapse))
    above = 0.5 * (1.0 + ca.tanh((h - _BASE_H_M[2]) / ATMOSPHERE_BLEND_M))
    t = t_low + above * (t_high - t_low)
    p = p_low + above * (p_high - p_low)
    return p / (R_AIR_JPKGK * t), SUTHERLAND_BETA * t**1.5 / (t + SUTHERLAND_S_K), t


def _fit(columns, values, degrees):
    """Least-squares coefficients of a polynomial in the scaled ``columns`` (each in [-1, 1])."""
    powers = [p for p in np.ndindex(*(d + 1 for d in degrees))]
    design = np.stack([np.prod([c**k for c, k in zip(columns, p)], axis=0) for p in powers], axis=1)
    coef = np.linalg.lstsq(design, values, rcond=None)[0]
    return powers, coef


def _poly(powers, coef, columns):
    """The fitted polynomial at ``columns`` (arrays or CasADi expressions)."""
    total = 0.0
    for p, c in zip(powers, coef):
        term = float(c)
        for x, k in zip(columns, p):
            if k:
                term = term * x**k
        total = total + term
    return total


def _poly_slope(powers, coef, columns):
    """d/d(column 0) of the fitted polynomial at ``columns``."""
    return _poly([(p[0] - 1, *p[1:]) for p in powers if p[0] > 0], [c * p[0] for p, c in zip(powers, coef) if p[0] > 0],
                 columns)  # fmt: skip


class Range(NamedTuple):
    low: float
    high: float

    def scaled(self, value):
        return (value - 0.5 * (self.low + self.high)) / (0.5 * (self.high - self.low))


class Laws:
    """The airframe's, the panels' and the pack's laws as CasADi expressions of one point.

    The aircraft's tables (its drag CD(CL, ln Re), its propeller's eta(ln K), the pack's
    OCV(SoC)) are written as polynomials fitted to the kernel's own interpolation over the
    range the band and the airspeeds allow (``fit_error`` says how close), so that the whole
    problem is smooth and expands to CasADi's scalar graph."""

    def __init__(self, scenario):
        a, b = scenario.airframe, scenario.battery
        self.a, self.b, self.sun = a, b, scenario.sun
        self.fit_error = {}
        self.polar = self.prop = self.ocv = None
        if a.polar.shape[0] >= 2:
            cl, ln_re = _flight_ranges(scenario)
            cc, ll = np.meshgrid(np.linspace(*cl, 120), np.linspace(*ln_re, 30), indexing="ij")
            cd = np.array(
                [drag_coefficient(a, c, a.reynolds_ref * math.exp(w)) for c, w in zip(cc.ravel(), ll.ravel())]
            )
            cols = (cl.scaled(cc.ravel()), ln_re.scaled(ll.ravel()))
            degrees = POLAR_DEGREES if a.polar.shape[1] >= 2 else (POLAR_DEGREES[0], 0)
            self.polar = (cl, ln_re, *_fit(cols, cd, degrees))
            self.fit_error["cd"] = float(np.max(np.abs(_poly(*self.polar[2:], cols) / cd - 1.0)))
        if a.prop_table.shape[1] > 1:
            k_lo = float(a.prop_table[0, 0])
            ln_k = Range(math.log(k_lo), math.log(PROP_K_MAX))
            grid = np.linspace(*ln_k, 200)
            eta = np.array([_table_value(a.prop_table, math.exp(w)) for w in grid])
            self.prop = (ln_k, *_fit((ln_k.scaled(grid),), eta, (PROP_DEGREE,)))
            self.fit_error["eta_p"] = float(np.max(np.abs(_poly(*self.prop[1:], (ln_k.scaled(grid),)) / eta - 1.0)))
        if b.cells_series > 0:
            soc = np.linspace(0.0, 1.0, b.ocv_v.size)
            self.ocv = _fit((2.0 * soc - 1.0,), b.ocv_v, (OCV_DEGREE,))
            self.fit_error["ocv"] = float(np.max(np.abs(_poly(*self.ocv, (2.0 * soc - 1.0,)) / b.ocv_v - 1.0)))

    def drag_coefficient(self, ca, cl, rho, v, mu):
        a = self.a
        if self.polar is None:
            return a.drag_scale * (a.cd0 + cl * cl / (math.pi * a.oswald_efficiency * a.aspect_ratio))
        r_cl, r_re, powers, coef = self.polar
        ln_re = ca.fmin(ca.fmax(ca.log(rho * v * a.chord_m / mu / a.reynolds_ref), r_re.low), r_re.high)
        # beyond the fit's CL range, its edge's tangent (as the kernel continues its table)
        edge = ca.fmin(ca.fmax(cl, r_cl.low), r_cl.high)
        cols = (r_cl.scaled(edge), r_re.scaled(ln_re))
        slope = _poly_slope(powers, coef, cols) / (0.5 * (r_cl.high - r_cl.low))
        return a.drag_scale * (_poly(powers, coef, cols) + slope * (cl - edge))

    def propulsive_efficiency(self, ca, rho, v, shaft_w):
        a = self.a
        if self.prop is not None:
            k = shaft_w / v / (rho * v * v * a.prop_disk_m2)
            r, powers, coef = self.prop
            # held at the table's first K smoothly (a glide's zero shaft power sits on that corner)
            k_low = math.exp(r.low)
            ln_k = ca.log(ca.fmin(ca.sqrt(k * k + k_low * k_low), math.exp(r.high)))
            return a.prop_efficiency * _poly(powers, coef, (r.scaled(ln_k),))
        if a.prop_disk_area_m2 <= 0.0:
            return a.prop_efficiency
        q = 0.5 * rho * v * v
        return a.prop_efficiency * 2.0 / (1.0 + ca.sqrt(1.0 + shaft_w / v / (a.prop_disk_area_m2 * q)))

    def flight(self, ca, z, v, gamma, phi):
        """(rho, T_air, CL, shaft [W], electrical propulsion [W], aoa [rad]) of a coordinated
        turn at bank ``phi`` on flight path ``gamma`` (``aerodynamics.flight_power_turn``)."""
        a = self.a
        rho, mu, t_air = atmosphere(ca, z)
        q = 0.5 * rho * v * v
        cl = a.mass_kg * G_MPS2 * ca.cos(gamma) / ca.cos(phi) / (q * a.wing_area_m2)
        cd = self.drag_coefficient(ca, cl, rho, v, mu)
        shaft = q * a.wing_area_m2 * cd * v + a.mass_kg * G_MPS2 * v * ca.sin(gamma)
        prop = shaft / self.propulsive_efficiency(ca, rho, v, shaft)
        aoa = (cl - a.cl0) / a.lift_slope_per_rad
        return rho, t_air, cl, shaft, prop, aoa

    def panels(self, ca, beam_w, sun_n, sun_e, sun_u, psi, pitch, phi):
        """The panels' electrical power [W] (``solar.incidence`` and ``panel_power_w``)."""
        sun = self.sun
        h_n, h_e = ca.cos(psi), ca.sin(psi)
        along = h_n * sun_n + h_e * sun_e
        right = -h_e * sun_n + h_n * sun_e
        cos_i = ca.cos(phi) * (ca.cos(pitch) * sun_u - ca.sin(pitch) * along) + ca.sin(phi) * right
        rated = beam_w * softplus(ca, cos_i, INCIDENCE_SMOOTHING)  # max(0, cos i), its corner rounded
        if sun.panel_model != BYU_EFFICIENCY:
            return rated
        return rated * byu_efficiency(ca, rated / sun.panel_area_m2)

    def pack(self, ca, energy_wh, temperature_k, pack_w):
        """(chemical power into the cells [W], Joule heat [W], heater [W], usable capacity [Wh])
        of the bus's net power into the pack ``pack_w`` (charging if positive; ``battery.battery_step``,
        ``pack_step``)."""
        b = self.b
        thermal = b.heat_capacity_jpk > 0.0
        r_factor = ca.exp(b.activation_energy_jpmol / R_GAS_JPMOLK * (1.0 / temperature_k - 1.0 / b.reference_k))
        r = b.resistance_ohm * (r_factor if thermal else 1.0)
        # at the terminals: eta_c p charging, p / eta_d discharging, the corner rounded over BUS_SMOOTHING_W
        terminal = (b.charge_efficiency * softplus(ca, pack_w, BUS_SMOOTHING_W)
                    - softplus(ca, -pack_w, BUS_SMOOTHING_W) / b.discharge_efficiency)  # fmt: skip
        if b.cells_series > 0 and b.resistance_ohm > 0.0:
            soc = ca.fmin(ca.fmax(energy_wh / b.capacity_wh, 0.0), 1.0)
            ocv = _poly(*self.ocv, (2.0 * soc - 1.0,))
            current = (-ocv + ca.sqrt(ca.fmax(ocv * ocv + 4.0 * r * terminal, 0.0))) / (2.0 * r)
            chemical, joule = ocv * current, current**2 * r
        else:
            chemical, joule = terminal, 0.0 * terminal
        if not thermal:
            return chemical, joule, 0.0 * chemical, b.capacity_wh
        on = (b.heater_setpoint_k + b.heater_band_k - temperature_k) / b.heater_band_k
        heater = b.heater_max_w * smooth_clip(ca, on)
        cap_factor = ca.fmin(1.0, 1.0 - b.capacity_slope_per_k * (b.reference_k - temperature_k))
        return chemical, joule, heater, b.capacity_wh * fade_factor(b, b.initial_cycles) * cap_factor


def softplus(ca, u, width):
    """max(0, u) with its corner rounded over ``width``: width ln(1 + exp(u / width)), overflow-free."""
    return width * (ca.fmax(u / width, 0.0) + ca.log1p(ca.exp(-ca.fabs(u / width))))


def smooth_clip(ca, u):
    """min(1, max(0, u)) with its corners rounded over HEATER_SMOOTHING."""
    return softplus(ca, u, HEATER_SMOOTHING) - softplus(ca, u - 1.0, HEATER_SMOOTHING)


def _flight_ranges(scenario):
    """(CL, ln(Re / Re_ref)) ranges of flight in the band between the stall floor and the
    airspeed bound (level and in the turns the bank limit allows), widened by 10 %."""
    a, g, st = scenario.airframe, scenario.guidance, scenario.station
    cls, res = [], []
    for z in (st.altitude_min_m, st.altitude_max_m):
        rho, mu, _ = air_state_scalar(z)
        for v in (max(stall_floor_at_density(g, rho), scenario.bounds.airspeed_min_mps), g.airspeed_max_mps):
            cls.append(flight_power_turn(a, rho, v, 1.0, 0.0, 1.0, mu)[0])
            res.append(math.log(rho * v * a.chord_m / mu / a.reynolds_ref))
    cl_hi = max(max(cls) * 1.1, a.cl_max)
    pad = 0.1 * (max(res) - min(res)) + 1e-3
    return Range(0.9 * min(cls), cl_hi), Range(min(res) - pad, max(res) + pad)


def byu_efficiency(ca, irradiance_wpm2):
    """``solar.byu_efficiency`` in CasADi (the same constants)."""
    from ..physics import solar

    g = ca.fmax(0.0, irradiance_wpm2)
    temperature_term = (
        solar.BYU_T_AMBIENT_K - solar.BYU_T_REF_K + (solar.BYU_T_NOCT_K - 20.0) * g / solar.BYU_G_NOCT_WPM2
    )
    return solar.BYU_ETA * (1.0 - solar.BYU_BETA * temperature_term + solar.BYU_GAMMA * ca.log10(g + 0.01))


def wind(ca, scenario, x, y, z, t_h):
    """(north, east, up) wind [m/s] of the scenario's forecast, for the analytic field."""
    ws = scenario.weather.forecast.as_set()
    check_supported(scenario)
    p = ws.params[0] if ws.params.ndim > 1 else ws.params
    speed = p[0] + p[1] * ca.sin(2.0 * math.pi * (t_h - p[2]) / p[3]) + p[4] * (z - p[5])
    vertical = ws.verticals[0]
    up = vertical[0, 0] + 0.0 * z
    for k in range(1, vertical.shape[0]):
        w = vertical[k]
        up = up + w[0] * ca.cos(w[1] * t_h + w[2] * x + w[3] * y + w[4] * z + w[5])
    return speed * p[6], speed * p[7], up


# ---------------------------------------------------------------------------- the problem

SWAP_TURN_RAD = 1.5  # a guess turning faster than this a node step takes the orbit rule's circle
TURN_RATE_RAD_S = 1.0 / 60.0  # the air heading turns at most 1 rad a minute (a one-minute heading segment flies it)

REGULARISATION_PP = 1e-4  # per kWh curtailed [pp]
# the controls' changes from node to node, each in these (scaled) units, cost REGULARISATION_PP
# squared: the trapezoid's alternating controls (+a, -a, ...) move no state, and the trajectory is
# unique where energy does not care (a full battery's afternoon)
# the air heading's distance from the guess's costs this per rad^2 at each node: where the heading
# does not matter (the night, a high sun, a station held with room) its turns are otherwise free, and
# a minute's bank moves the rest of the day's track (the solver's steps ran along those flat
# directions for thousands of iterations); 1 rad at every one-minute node of a day costs 0.014 pp
HEADING_ANCHOR_PP = 1e-5
SMOOTHING_STEPS = {"airspeed": 1.0, "bank": 0.01, "gamma": 0.01, "pack_w": 0.05, "curtailed_w": 0.05}
STATES = ("x", "y", "z", "psi", "energy_wh", "temperature_k")
CONTROLS = ("airspeed", "bank", "gamma", "pack_w", "curtailed_w")
SCALES = {"x": 1e3, "y": 1e3, "z": 1e3, "psi": 1.0, "energy_wh": 1e3, "temperature_k": 100.0, "airspeed": 1.0,
          "bank": 1.0, "gamma": 1.0, "pack_w": 1e3, "curtailed_w": 1e3}  # fmt: skip


def point_function(ca, scenario):
    """The model at one point, a CasADi Function of (the states, the controls, time [h], the
    sun's beam [W] and direction, the level panels' power [W]) giving (the states' rates per
    second, the bus's residual [W], the stall floor [m/s], CL, shaft power [W], the pack's room
    [Wh], the panels' power [W], the power out [W] with the heater)."""
    laws = Laws(scenario)
    a, b, sun = scenario.airframe, scenario.battery, scenario.sun
    g = scenario.guidance
    sym = {name: ca.SX.sym(name) for name in STATES + CONTROLS + ("t_h", "beam", "sun_n", "sun_e", "sun_u", "level")}
    x, y, z, psi, e_wh, temp = (sym[k] for k in STATES)
    v, phi, gam, p_pack, cu = (sym[k] for k in CONTROLS)
    w_n, w_e, w_up = wind(ca, scenario, x, y, z, sym["t_h"])
    rho, t_air, cl, shaft, prop, aoa = laws.flight(ca, z, v, gam, phi)
    if sun.model == GEOMETRIC and sun.tilting:
        solar = laws.panels(ca, sym["beam"], sym["sun_n"], sym["sun_e"], sym["sun_u"], psi, gam + aoa, phi)
    else:
        solar = sym["level"]
    chem, joule, heater, capacity = laws.pack(ca, e_wh, temp, p_pack)
    out = prop + a.avionics_power_w + heater
    rates = [v * ca.cos(gam) * ca.cos(psi) + w_n, v * ca.cos(gam) * ca.sin(psi) + w_e, v * ca.sin(gam) + w_up,
             G_MPS2 * ca.tan(phi) / v, chem / 3600.0]  # fmt: skip
    if b.heat_capacity_jpk > 0.0:
        rates.append((joule + heater - b.conductance_wpk * (temp - t_air)) / b.heat_capacity_jpk)
    else:
        rates.append(0.0 * temp)
    floor = g.stall_margin * g.stall_speed_eas_mps * ca.sqrt(RHO0_KGPM3 / rho) if g.stall_margin > 0 else 0.0 * v
    inputs = [sym[k] for k in STATES + CONTROLS + ("t_h", "beam", "sun_n", "sun_e", "sun_u", "level")]
    outputs = [ca.vertcat(*rates), solar - out - cu - p_pack, floor, cl, shaft, capacity, solar, out]
    return ca.Function("point", inputs, outputs)


@dataclass
class CollocationResult:
    """A collocated day: its nodes, its own prediction, IPOPT's verdict."""

    times_h: np.ndarray  # (N + 1,) node times [h]
    states: dict  # name -> (N + 1,) x, y, z, psi, energy_wh, temperature_k
    controls: dict  # name -> (N + 1,) airspeed, bank, gamma, pack_w, curtailed_w
    min_soc: float  # the collocation's own lowest SoC [-]
    final_total_pp: float  # battery plus height above the floor at the end [pp of capacity]
    objective: float
    success: bool
    status: str
    iterations: int
    wall_s: float
    start_name: str  # which trajectory it started from
    feasible: bool = True  # converged, or stopped with a feasible iterate kept (FEASIBLE_VIOLATION)
    band_m: tuple = (-math.inf, math.inf)  # the altitude band [m]: the targets inside it (IPOPT's bounds are to 1e-8)

    def schedule(self, start_time_h):
        """One-minute heading segments (air heading at mid-interval, the interval's mean
        airspeed, the next node's altitude as the target): a format-2 schedule."""
        s, c = self.states, self.controls
        dt_h = float(self.times_h[1] - self.times_h[0])
        psi = s["psi"]
        mid = np.arctan2(np.sin(psi[:-1]) + np.sin(psi[1:]), np.cos(psi[:-1]) + np.cos(psi[1:]))
        v = 0.5 * (c["airspeed"][:-1] + c["airspeed"][1:])
        z = np.clip(s["z"], *self.band_m)
        rows = np.array([command_row("heading", v[k], z[k + 1], heading_rad=mid[k]) for k in range(len(v))])
        return PatternSchedule(dt_h, rows, start_time_h)


def node_times(scenario, hours=None):
    """(node times [h], node step [s]) of the mission's horizon: a node at each of its time steps."""
    m = scenario.mission
    horizon_h = m.duration_h if hours is None else float(hours)
    n = max(1, int(round(horizon_h * 3600.0 / m.time_step_s)))
    return m.start_time_h + np.linspace(0.0, horizon_h, n + 1), horizon_h * 3600.0 / n


def guess_from_trajectory(traj, n_nodes):
    """Initial states and controls from a recorded kinematic flight (its rows are the nodes):
    its positions, altitudes, energies, airspeeds and flight paths,
    the air heading of each interval from its ground track less the wind (so that the guess's
    headings and banks agree with its positions) and the bus's net power from its powers."""
    d = traj.data
    if d.shape[0] != n_nodes:
        raise ValueError(f"the guess has {d.shape[0]} rows, the problem {n_nodes} nodes")
    col = lambda name: np.asarray(d[:, tr.CHANNELS.index(name)], dtype=float)  # noqa: E731
    dt_s = (col("time_h")[1] - col("time_h")[0]) * 3600.0
    air_n = np.diff(col("x_m")) / dt_s - 0.5 * (col("wind_north_mps")[1:] + col("wind_north_mps")[:-1])
    air_e = np.diff(col("y_m")) / dt_s - 0.5 * (col("wind_east_mps")[1:] + col("wind_east_mps")[:-1])
    mid = np.unwrap(np.arctan2(air_e, air_n))
    psi = np.concatenate([[mid[0]], 0.5 * (mid[1:] + mid[:-1]), [mid[-1]]])
    v = col("airspeed_mps")
    turn = np.gradient(psi, dt_s)
    bank = np.arctan(v * turn / G_MPS2)
    surplus = col("solar_w") - col("out_w") - col("curtailed_w")
    return {
        "x": col("x_m"), "y": col("y_m"), "z": col("altitude_m"), "psi": psi,
        "energy_wh": col("energy_wh"), "temperature_k": col("pack_temperature_k"), "airspeed": v,
        "bank": bank, "gamma": col("pitch_rad"), "pack_w": surplus, "curtailed_w": col("curtailed_w"),
    }  # fmt: skip


def capacity_at(scenario, start):
    """The pack's usable capacity [Wh] at the start's temperature (``battery.usable_capacity_wh``)."""
    from ..physics.battery import usable_capacity_wh

    b = scenario.battery
    t = b.initial_temperature_k if math.isnan(start.pack_temperature_k) else start.pack_temperature_k
    return usable_capacity_wh(b, t, start.pack_cycles)


def sun_at(scenario, times_h):
    """(beam [W], sun north, east, up, level panels [W]) at the nodes, (5, N + 1)."""
    sun = scenario.sun
    beam = np.array([sun_beam(sun, t) for t in times_h]).T
    level = np.array([solar_power_w(sun, t) for t in times_h])
    return np.vstack([beam, level[None]])


def collocate(scenario, guess, start, hours=None, reach_m=None, start_name="guess", verbose=False,
              max_wall_s=MAX_WALL_S):  # fmt: skip
    """Solve the day from ``start`` (a ``trajectory.FlightState``), starting IPOPT at ``guess``
    (``guess_from_trajectory``). Returns a ``CollocationResult``."""
    ca = _casadi()
    t0 = time.perf_counter()
    times, dt = node_times(scenario, hours)
    n = len(times)
    a, b, st, g = scenario.airframe, scenario.battery, scenario.station, scenario.guidance
    thermal = b.heat_capacity_jpk > 0.0
    # by default the heading blend's start, or as far as the guess flies (an orbit rule wider than it)
    reach = max(g.alpha_start_m, float(np.max(np.hypot(guess["x"], guess["y"])))) if reach_m is None else float(reach_m)
    point = point_function(ca, scenario).map(n, "serial")

    opti = ca.Opti()
    var = {name: opti.variable(1, n) for name in STATES + CONTROLS if name != "temperature_k" or thermal}
    phys = {name: SCALES[name] * v for name, v in var.items()}
    if not thermal:  # a pack at a constant temperature
        phys["temperature_k"] = b.initial_temperature_k + 0.0 * var["x"]
    sun_nodes = sun_at(scenario, times)
    sun = ca.DM(sun_nodes)
    rates, residual, floor, cl, shaft, capacity, _, _ = point(
        *(phys[k] for k in STATES + CONTROLS), ca.DM(times).T, sun[0, :], sun[1, :], sun[2, :], sun[3, :], sun[4, :]
    )
    dynamic = STATES if thermal else STATES[:-1]
    for i, name in enumerate(dynamic):
        rate = rates[i, :] / SCALES[name]
        opti.subject_to(var[name][1:] - var[name][:-1] == 0.5 * dt * (rate[:-1] + rate[1:]))
    # the start
    for name, value in (("x", start.x_m), ("y", start.y_m), ("z", start.altitude_m), ("energy_wh", start.energy_wh)):
        opti.subject_to(var[name][0] == value / SCALES[name])
    if thermal:
        t_start = b.initial_temperature_k if math.isnan(start.pack_temperature_k) else start.pack_temperature_k
        opti.subject_to(var["temperature_k"][0] == t_start / 100.0)
    # the bus balances; the pack's room
    opti.subject_to(residual / 1e3 == 0.0)
    # the bus's powers within the panels' peak and the guess's (a bound, not a limit the optimum meets) [kW]
    bus_kw = 1.5 * max(float(np.max(sun_nodes[0])), float(np.max(np.abs(guess["pack_w"])))) / 1e3 + 1.0
    opti.subject_to(opti.bounded(-bus_kw, var["pack_w"], bus_kw))
    opti.subject_to(opti.bounded(0.0, var["curtailed_w"], bus_kw))
    opti.subject_to(var["energy_wh"] >= 0.0)
    # the cold stops charging and takes nothing away (``pack_step``): a pack above its cold
    # capacity keeps that energy until it first drains below it (when the guess does)
    above = max(0.0, start.energy_wh - float(capacity_at(scenario, start)))
    carried = np.zeros(n)
    if above > 0.0:
        drained = np.nonzero(np.asarray(guess["energy_wh"]) < start.energy_wh - above)[0]
        carried[: (drained[0] if drained.size else n)] = above
    opti.subject_to(var["energy_wh"][1:] <= (capacity[1:] + ca.DM(carried[1:]).T) / 1e3)
    # the flight envelope
    opti.subject_to(opti.bounded(st.altitude_min_m / 1e3, var["z"], st.altitude_max_m / 1e3))
    opti.subject_to(var["x"] ** 2 + var["y"] ** 2 <= (reach / 1e3) ** 2)
    v = var["airspeed"]
    opti.subject_to(v >= floor)
    opti.subject_to(opti.bounded(scenario.bounds.airspeed_min_mps, v, g.airspeed_max_mps))
    opti.subject_to(cl <= a.cl_max)
    bank = scenario.fdm.bank_limit_rad
    opti.subject_to(opti.bounded(-bank, var["bank"], bank))
    turn = TURN_RATE_RAD_S * dt
    opti.subject_to(opti.bounded(-turn, var["psi"][1:] - var["psi"][:-1], turn))
    opti.subject_to(opti.bounded(g.pitch_min_rad, var["gamma"], g.pitch_max_rad))
    opti.subject_to(shaft / 1e3 >= 0.0)
    # the heading's turns of 2 pi change nothing: the first within half a turn of the guess's
    psi_0 = float(np.asarray(guess["psi"])[0])
    opti.subject_to(opti.bounded(psi_0 - math.pi, var["psi"][0], psi_0 + math.pi))

    # the objective: energy plans' J_energy, the floor's penalty
    e_wh, z = phys["energy_wh"], phys["z"]
    low, short = opti.variable(), opti.variable()
    opti.subject_to(low <= e_wh / b.capacity_wh)
    opti.subject_to(short >= 0.0)
    opti.subject_to(short >= 100.0 * (b.min_soc - low))
    total = lambda e, h: 100.0 * (e + a.mass_kg * G_MPS2 * (h - st.altitude_min_m) / 3600.0) / b.capacity_wh  # noqa: E731
    end_pp = total(e_wh[-1], z[-1])
    if scenario.cost.periodic:
        opti.subject_to(end_pp >= total(start.energy_wh, start.altitude_m))
    through = ca.sum2(var["curtailed_w"]) * dt / 3600.0  # [kWh]
    objective = (100.0 - end_pp) + (100.0 - 100.0 * low) + scenario.cost.lambda_soc * short**2
    smooth = sum(ca.sumsqr((var[k][1:] - var[k][:-1]) / step) for k, step in SMOOTHING_STEPS.items())
    anchor = HEADING_ANCHOR_PP * ca.sumsqr(var["psi"] - np.asarray(guess["psi"])[None, :])
    opti.minimize(objective + REGULARISATION_PP * (through + smooth) + anchor)

    for name in STATES + CONTROLS:
        if name in var:
            opti.set_initial(var[name], np.asarray(guess[name]) / SCALES[name])
    # the guess inside the bounds the problem sets its controls (a pattern's tight ends bank harder)
    clipped = {"bank": (-bank, bank), "gamma": (g.pitch_min_rad, g.pitch_max_rad),
               "airspeed": (scenario.bounds.airspeed_min_mps, g.airspeed_max_mps)}  # fmt: skip
    for name, (lo, hi) in clipped.items():
        opti.set_initial(var[name], np.clip(np.asarray(guess[name]), lo, hi) / SCALES[name])
    opti.set_initial(low, float(np.min(guess["energy_wh"])) / b.capacity_wh)
    opti.set_initial(short, 0.0)
    opti.solver(
        "ipopt",
        {"print_time": False, "expand": True},
        {
            "print_level": 5 if verbose else 0,
            "max_iter": MAX_ITERATIONS,
            "tol": TOLERANCE,
            "sb": "yes",
            "max_wall_time": float(max_wall_s),
            **IPOPT_OPTIONS,
        },
    )
    # the best iterate within FEASIBLE_VIOLATION of every constraint, every CHECK_EVERY iterations:
    # an interior point can wander off late, and a limit of time stops it wherever it is
    flat = ca.vertcat(*(ca.vec(v) for v in var.values()), low, short)
    best = {"objective": math.inf, "x": None}
    look = ca.Function("look", [flat], [opti.g, objective]).expand()
    g_lo, g_hi = (np.ravel(np.asarray(ca.evalf(bound), dtype=float)) for bound in (opti.lbg, opti.ubg))

    def keep_best(iteration):
        if iteration % CHECK_EVERY:
            return
        x = np.asarray(opti.debug.value(flat), dtype=float)
        g_val, f = look(x)
        g_val = np.ravel(np.asarray(g_val, dtype=float))
        violation = float(np.max(np.maximum(g_lo - g_val, g_val - g_hi), initial=0.0))
        if violation <= FEASIBLE_VIOLATION and float(f) < best["objective"]:
            best.update(objective=float(f), x=x)

    opti.callback(keep_best)
    try:
        sol = opti.solve()
        value, success = sol.value, True
    except RuntimeError:
        value, success = opti.debug.value, False
    stats = opti.stats()
    status = str(stats.get("return_status", ""))
    success = success or status == "Solved_To_Acceptable_Level"
    if not success and best["x"] is not None:  # the best feasible iterate seen
        kept = best["x"]
        value = lambda expr: ca.evalf(ca.substitute(expr, flat, ca.DM(kept)))  # noqa: E731
        status += " (best feasible iterate kept)"
    val = lambda expr: np.ravel(np.asarray(value(expr), dtype=float))  # noqa: E731
    states = {k: val(phys[k]) for k in STATES}
    controls = {k: val(phys[k]) for k in CONTROLS}
    return CollocationResult(
        times, states, controls, float(np.min(states["energy_wh"])) / b.capacity_wh, float(val(end_pp)[0]),
        float(val(objective)[0]), success, status, int(stats.get("iter_count", 0)),
        time.perf_counter() - t0, start_name, success or best["x"] is not None,
        (st.altitude_min_m, st.altitude_max_m),
    )  # fmt: skip


LATERAL = ("x", "y", "psi", "bank")


def collocation_guesses(scenario, schedules, start=None, hours=None):
    """(name, guess) of each of ``schedules`` ((name, schedule) pairs) flown by the kernel. A
    flight that turns faster than the nodes resolve (a racetrack's tight ends: more than
    SWAP_TURN_RAD a step) keeps its airspeeds, heights, flight paths and energies, and takes
    its positions, headings and banks from the orbit rule's steady circle."""
    from .kinematics import simulate_schedule
    from .rules import rule_schedule

    times, _ = node_times(scenario, hours)
    horizon_h = times[-1] - times[0]

    def flown(schedule):
        return guess_from_trajectory(simulate_schedule(scenario, schedule, hours=horizon_h, start=start), len(times))

    circle = None
    out = []
    for name, schedule in schedules:
        guess = flown(schedule)
        if np.max(np.abs(np.diff(guess["psi"]))) > SWAP_TURN_RAD:
            circle = flown(rule_schedule(scenario, "orbit")) if circle is None else circle
            guess.update({k: circle[k] for k in LATERAL})
        out.append((name, guess))
    return out


@dataclass
class Refinement:
    """The collocation from each start, each flown by the kernel as its schedule."""

    results: list  # CollocationResult per start
    flown: list  # the kernel's metrics of each result's schedule (None where IPOPT failed)
    best: int | None  # index of the best flown converged result (by the energy plans' cost), or None

    def schedule(self, start_time_h):
        return None if self.best is None else self.results[self.best].schedule(start_time_h)

    def better_than(self, scenario, metrics):
        """Whether the best flown result beats ``metrics`` (the swarm's) by the energy plans' measure."""
        return energy_measure(scenario, self.flown[self.best]) < energy_measure(scenario, metrics)

    def report(self, plan_metrics):
        """metrics.json's ``collocation``: each start, and the swarm's gap to the best."""
        starts = []
        for r, m in zip(self.results, self.flown):
            starts.append({
                "start": r.start_name, "converged": r.success, "feasible": r.feasible, "status": r.status,
                "iterations": r.iterations, "wall_s": r.wall_s, "min_soc_pct": 100.0 * r.min_soc,
                "final_total_energy_pp": r.final_total_pp,
                **({"flown_min_soc_pct": m["min_soc_pct"], "flown_final_total_energy_kwh":
                    m["final_total_energy_kwh"]} if m else {}),
            })  # fmt: skip
        out = {"local_optimum": True, "starts": starts, "feasible": self.best is not None}
        if self.best is not None:
            m = self.flown[self.best]
            out["best_start"] = self.results[self.best].start_name
            out["swarm_gap_min_soc_pp"] = m["min_soc_pct"] - plan_metrics["min_soc_pct"]
            out["swarm_gap_final_total_energy_kwh"] = (
                m["final_total_energy_kwh"] - plan_metrics["final_total_energy_kwh"]
            )
        return out


def energy_measure(scenario, metrics):
    """(100 - E_end) + (100 - SoC_min) [pp of capacity] of a flight's metrics: the energy plans'
    J_energy (``cost.energy_cost_terms``) without its penalties."""
    capacity_kwh = scenario.battery.capacity_wh / 1e3
    return (100.0 - 100.0 * metrics["final_total_energy_kwh"] / capacity_kwh) + (100.0 - metrics["min_soc_pct"])


def check_supported(scenario, members=1):
    """Refuse what the collocation does not write: a robust plan's members, a tabulated wind."""
    label = scenario.source or scenario.name
    if members > 1:
        raise InputError(f"--members {members}: --method collocation plans on one forecast (drop --members)")
    ws = scenario.weather.forecast.as_set()
    if ws.size != 1 or ws.kind != LINEAR_SHEAR:
        raise InputError(
            f"{label}: wind.kind: --method collocation flies the linear-shear field only (the grids' "
            "interpolation is not written for CasADi)"
        )
    _casadi()


def refine(scenario, schedules, measure, start=None, verbose=False, max_wall_s=MAX_WALL_S):
    """Collocate the scenario's horizon from each of ``schedules`` ((name, schedule) pairs:
    the swarm's plan, the rules), fly each converged result's schedule in the kernel, measure
    it (``measure``: a trajectory's metrics, ``evaluation.metrics.compute_metrics``) and pick
    the best by the energy plans' own measure ((100 - E_end) + (100 - SoC_min))."""
    from .kinematics import initial_state, simulate_schedule

    start = initial_state(scenario) if start is None else start
    results, flown = [], []
    for name, guess in collocation_guesses(scenario, schedules, start):
        r = collocate(scenario, guess, start, start_name=name, verbose=verbose, max_wall_s=max_wall_s)
        results.append(r)
        m = None
        if r.feasible:
            m = measure(simulate_schedule(scenario, r.schedule(start.time_h), start=start))
        flown.append(m)
    done = [i for i, m in enumerate(flown) if m is not None]
    best = min(done, key=lambda i: energy_measure(scenario, flown[i])) if done else None
    return Refinement(results, flown, best)


__all__ = ["CollocationResult", "Laws", "Refinement", "atmosphere", "collocate", "collocation_guesses",
           "guess_from_trajectory", "node_times", "point_function", "refine"]  # fmt: skip

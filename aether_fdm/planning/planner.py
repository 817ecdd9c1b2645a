"""The planner: PSO over 3 N schedule variables, seeded with physics, polished locally.

Decision vector, per segment k: [V_k [m/s], psi_k [rad], theta_k [rad]] (3 N values),
bounded by the scenario; heading is circular. The search:
1. initial swarm: ``guided_fraction`` of the particles near the *upwind schedule* (each
   segment heads into the segment's mean wind at the initial altitude at airspeed equal
   to the wind speed, level), one of them exactly on it, the rest uniform in the box;
2. the PSO of ``pso.minimize`` (the document's update rule, w = 0.5, c1 = c2 = 1.5);
3. a batched compass search on the best particle (``refine_rounds`` rounds).
Costs come from ``cost.cost_terms`` over the swarm simulated by ``kinematics.fly_swarm``.

Energy plans (``optimizer.plan = "energy"``): per segment k [V_k [m/s], z_k [m], r_k [-],
g_k [-], c_k [rad], s_k [m]]: the airspeed, the target altitude anywhere in the band, the
pattern, the height's mode, the sun climb and the pattern's size. r_k at most
1 + RACETRACK_RATIO_MIN flies an orbit about the station; above, a racetrack whose legs lie
along the sun's azimuth, flying r_k V_k on the half of its way toward the sun. g_k > 0.5
flies the gravity rule instead of the target. c_k is the flight-path angle climbed on the
half of the pattern heading away from the sun and given back on the half toward it (up to
SUN_CLIMB_MAX_RAD within the pitch bound; ``guidance.leg_climb``). s_k is the pattern's
reach from the station (``energy_pattern``): the orbit's radius, or the racetrack's end
radius (the tightest the floor's airspeed turns within 1 / TURN_RADIUS_MARGIN of the bank
limit, at least a third of the orbit radius) plus half its legs, from the circle the fastest
airspeed turns up to PATTERN_REACH_FRACTION of the station radius. The cost is ``cost.energy_cost_terms``: the
total energy at the end and the lowest SoC. Seeds: the operator's rules exactly (``orbit``,
``gravity``, at the scenario's orbit radius), so that no plan is worse than them on the
forecast it is made on, and particles around them.

Dawn and dusk (``optimizer.dawn_dusk_minutes`` > 0, energy plans): the sun climbs from the
horizon to 10 deg in under an hour, so within ``dawn_dusk_window`` hours of geometric sunrise
and sunset (the sun's centre at the horizontal; the dip of the horizon at the aircraft's
height is minutes of it) the planned segments are ``dawn_dusk_minutes`` long, elsewhere the
mission's (``segment_layout``). Each planned segment has its 6 variables; the kernel flies
them on the uniform grid of the two lengths' greatest common divisor, each segment's row
repeated, and the plan is written with each segment's ``hours``.

Robust planning: the swarm flies every particle in each of M forecast members at once
(P x M trajectories in one kernel call) and a particle's cost is a risk measure over its M
member costs: ``mean``, ``cvar:a`` (the mean of the worst 1 - a of the members, fractional
members weighted, Rockafellar & Uryasev 2002) or ``worst``. One member is the nominal
planner, on the central forecast.
"""

import math
import time
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..physics.angles import wrap_2pi
from ..physics.solar import GEOMETRIC, day_length_h
from ..winds.fields import WindSet
from . import guidance as gd
from . import kinematics as kin
from .cost import cost_terms, energy_cost_terms, total_energy_pp
from .guidance import stall_floor_mps
from .pso import PSOOptions, compass_search, minimize
from .rules import rule_schedule
from .schedule import PERIODIC_DAY_H, PatternSchedule, Schedule
from .trajectory import S_ALTITUDE_FINAL

MAX_PLAN_SEGMENTS = 1000  # the most segments one optimisation plans (a longer mission flies a day's plan or replans)
REFINE_STEP = 0.05  # initial compass-search step, fraction of each variable's range
RATIO_MAX = 2.5  # energy plans: the largest toward-sun airspeed ratio searched (capped by the airspeed bound) [-]
RACETRACK_RATIO_MIN = 0.01  # energy plans: a segment whose ratio is at most 1.01 flies the operator's orbit
TURN_RADIUS_MARGIN = 1.2  # energy plans: the racetrack's ends turn at most 1 / 1.2 of the bank limit at the floor
SUN_CLIMB_MAX_RAD = math.radians(8.0)  # energy plans: the steepest sun climb searched (BYU's optimum: pitch <= 11 deg)
PATTERN_REACH_FRACTION = 0.8  # energy plans: the largest pattern reaches 80 % of the station radius (room to drift)


def search_box(scenario, n_segments):
    """(lower, upper, circular) of the 3 N decision vector. Stall-aware, no airspeed below
    the stall floor at the bottom of the altitude band is searched (guidance raises the
    airspeed further wherever the aircraft is higher)."""
    b = scenario.bounds
    v_min = max(b.airspeed_min_mps, stall_floor_mps(scenario.guidance, scenario.station.altitude_min_m))
    if v_min >= b.airspeed_max_mps:
        raise InputError(
            f"{scenario.source}: bounds.airspeed_max: {b.airspeed_max_mps:g} m/s is below the stall floor "
            f"{v_min:.1f} m/s at {scenario.station.altitude_min_m:g} m"
        )
    lower = np.tile([v_min, 0.0, b.pitch_min_rad], n_segments)
    upper = np.tile([b.airspeed_max_mps, 2 * math.pi, b.pitch_max_rad], n_segments)
    circular = np.tile([False, True, False], n_segments)
    return lower, upper, circular


def energy_pattern(scenario, reach_m):
    """(end radius [m], straight length [m]) of an energy plan's racetrack of ``reach_m`` [m]
    from the station (arrays broadcast): its ends turn at the floor's lowest airspeed within
    1 / TURN_RADIUS_MARGIN of the bank limit, and no tighter than a third of the orbit radius
    (faster, the path law turns them within the bank limit); its legs take the rest. At the
    orbit radius, the racetrack of the plans before the reach was a variable."""
    st = scenario.station
    tightest = TURN_RADIUS_MARGIN * gd.tightest_radius_m(scenario.guidance, search_box(scenario, 1)[0][0])
    radius = np.minimum(reach_m, max(st.orbit_radius_m / 3.0, tightest))
    return radius, 2.0 * (reach_m - radius)


def reach_bounds(scenario):
    """(smallest, largest) pattern reach of an energy plan [m]: from the circle the fastest
    airspeed turns within 1 / TURN_RADIUS_MARGIN of the bank limit to PATTERN_REACH_FRACTION
    of the station radius, and always the scenario's orbit radius (the rules' circle)."""
    st = scenario.station
    tightest = TURN_RADIUS_MARGIN * gd.tightest_radius_m(scenario.guidance, scenario.bounds.airspeed_max_mps)
    lo = min(st.orbit_radius_m, tightest)
    return lo, max(st.orbit_radius_m, lo, PATTERN_REACH_FRACTION * st.radius_m)


ENERGY_VARS = 6  # an energy plan's variables per segment: V, z, r, g, c, s


def energy_box(scenario, n_segments):
    """(lower, upper, circular) of an energy plan's 6 N decision vector [V_k, z_k, r_k, g_k, c_k, s_k]."""
    b, st = scenario.bounds, scenario.station
    v_min = search_box(scenario, 1)[0][0]
    climb_max = max(0.0, min(SUN_CLIMB_MAX_RAD, b.pitch_max_rad))
    reach_lo, reach_hi = reach_bounds(scenario)
    lower = np.tile([v_min, st.altitude_min_m, 1.0, 0.0, 0.0, reach_lo], n_segments)
    upper = np.tile([b.airspeed_max_mps, st.altitude_max_m, RATIO_MAX, 1.0, climb_max, reach_hi], n_segments)
    return lower, upper, np.zeros(ENERGY_VARS * n_segments, bool)


def energy_rows(scenario, positions):
    """(P, K, N_COMMAND) command rows of energy-plan decision vectors (P, 6 K)."""
    x = np.asarray(positions, dtype=float).reshape(len(positions), -1, ENERGY_VARS)
    track = x[..., 2] > 1.0 + RACETRACK_RATIO_MIN  # else an orbit
    toward = np.minimum(scenario.bounds.airspeed_max_mps, x[..., 0] * x[..., 2])
    reach = x[..., 5]
    radius, length = energy_pattern(scenario, reach)
    rows = np.zeros(x.shape[:2] + (gd.N_COMMAND,))
    rows[..., gd.K_KIND] = np.where(track, gd.RACETRACK, gd.ORBIT)
    rows[..., gd.K_AIRSPEED] = x[..., 0]
    rows[..., gd.K_ALTITUDE] = np.where(x[..., 3] > 0.5, gd.GRAVITY, x[..., 1])
    rows[..., gd.K_RADIUS] = np.where(track, radius, reach)
    rows[..., gd.K_HALF_LENGTH] = np.where(track, 0.5 * length, 0.0)
    rows[..., gd.K_TURN] = 1.0
    rows[..., gd.K_SUN_AXIS] = np.where(track, 1.0, 0.0)
    rows[..., gd.K_AIRSPEED_TOWARD] = np.where(track, toward, 0.0)
    rows[..., gd.K_SUN_CLIMB] = np.maximum(x[..., 4], 0.0)
    return rows


def energy_vector(rows, altitude_m):
    """The decision vector (6 K,) of format-2 rows (K, N_COMMAND); a gravity segment keeps
    ``altitude_m`` as its (unused) target."""
    rows = np.asarray(rows, dtype=float)
    v = rows[:, gd.K_AIRSPEED]
    gravity = np.isnan(rows[:, gd.K_ALTITUDE])
    z = np.where(gravity, altitude_m, rows[:, gd.K_ALTITUDE])
    track = rows[:, gd.K_KIND] == gd.RACETRACK
    ratio = np.where(track, np.maximum(rows[:, gd.K_AIRSPEED_TOWARD] / v, 1.0 + 2 * RACETRACK_RATIO_MIN), 1.0)
    reach = rows[:, gd.K_RADIUS] + rows[:, gd.K_HALF_LENGTH]
    return np.column_stack([v, z, ratio, gravity.astype(float), rows[:, gd.K_SUN_CLIMB], reach]).ravel()


def rule_vectors(scenario, n_segments, start=None):
    """Energy-plan decision vectors (2, 6 K) of the operator's rules ``orbit`` and ``gravity``
    (their airspeed; the floor as target, or the gravity rule)."""
    z0 = scenario.station.initial_altitude_m if start is None else start.altitude_m
    return np.array([np.tile(energy_vector(rule_schedule(scenario, name).rows, z0), n_segments)
                     for name in ("orbit", "gravity")])  # fmt: skip


class SegmentLayout(NamedTuple):
    """The planned segments of a horizon: each ``cells`` grid cells of ``grid_h`` long."""

    grid_h: float  # the grid's cell [h]
    cells: np.ndarray  # (S,) grid cells of each planned segment, in order

    @property
    def starts_h(self):
        """(S,) when each planned segment starts, after the first's start [h]."""
        return np.concatenate([[0], np.cumsum(self.cells[:-1])]) * self.grid_h

    def within(self, segment_h):
        """(S,) the index of the ``segment_h`` segment (the mission's) each planned segment starts in."""
        return np.floor(self.starts_h / segment_h + 1e-9).astype(int)


def sun_windows(scenario, start_h, end_h):
    """[(from [h], to [h]), ...]: ``dawn_dusk_window`` hours either side of every sunrise and
    sunset of the model's clock touching [start_h, end_h): geometric, when the sun's centre
    crosses the horizontal (``solar.day_length_h`` of each day; none in polar day or night),
    or the half-sine day's sunrise and sunset."""
    sun, w = scenario.sun, scenario.optimizer.dawn_dusk_window_h
    out = []
    for day in range(math.floor((start_h - w) / 24.0) - 1, math.ceil((end_h + w) / 24.0) + 1):
        if sun.model == GEOMETRIC:
            length_h = day_length_h(sun.latitude_rad, sun.day_of_year + day)
            if not 0.0 < length_h < 24.0:
                continue
            rise_h, set_h = 12.0 - 0.5 * length_h, 12.0 + 0.5 * length_h
        else:
            rise_h, set_h = sun.sunrise_h, sun.sunset_h
        for t in (24.0 * day + rise_h, 24.0 * day + set_h):
            if t + w > start_h and t - w < end_h:
                out.append((t - w, t + w))
    return out


def segment_layout(scenario, start_h, n_segments, segment_h=None):
    """The ``SegmentLayout`` of ``n_segments`` of the mission's segments (``segment_h``) from
    ``start_h`` on the model's clock: each split into pieces of ``dawn_dusk_minutes`` (the last
    one shorter) that are kept where they touch a ``sun_windows`` window and joined again
    elsewhere; one cell per segment when ``dawn_dusk_minutes`` is 0."""
    seg_h = scenario.segment_h if segment_h is None else float(segment_h)
    fine_min = scenario.optimizer.dawn_dusk_minutes
    if fine_min == 0:
        return SegmentLayout(seg_h, np.ones(n_segments, int))
    seg_min = seg_h * 60.0
    if abs(seg_min - round(seg_min)) > 1e-6 or round(seg_min) < 1:
        raise InputError(
            f"{scenario.source or scenario.name}: optimizer.dawn_dusk_minutes: needs the mission's segments to be "
            f"whole minutes (mission.duration / mission.segments = {seg_min:g} min)"
        )
    seg_min = int(round(seg_min))
    if fine_min >= seg_min:
        raise InputError(
            f"{scenario.source or scenario.name}: optimizer.dawn_dusk_minutes: {fine_min} min is not shorter than the "
            f"mission's {seg_min} min segments"
        )
    grid_min = math.gcd(seg_min, fine_min)
    per_segment, per_piece = seg_min // grid_min, fine_min // grid_min
    grid_h = grid_min / 60.0
    windows = sun_windows(scenario, start_h, start_h + n_segments * seg_h)
    cells = []
    for j in range(n_segments):
        coarse = 0  # cells of the current run outside every window
        for first in range(0, per_segment, per_piece):
            n = min(per_piece, per_segment - first)
            t0 = start_h + j * seg_h + first * grid_h
            if any(t0 < b and t0 + n * grid_h > a for a, b in windows):
                if coarse:
                    cells.append(coarse)
                cells.append(n)
                coarse = 0
            else:
                coarse += n
        if coarse:
            cells.append(coarse)
    return SegmentLayout(grid_h, np.array(cells, int))


def upwind_schedule(scenario, n_segments=None, samples_per_segment=16, start=None, wind=None, segment_h=None):
    """Head into each segment's mean wind at the start's altitude, airspeed = its speed.

    By default from the mission's start over its horizon in the scenario's forecast;
    ``start`` (a FlightState), ``wind`` (a field) and ``segment_h`` plan from elsewhere."""
    n = scenario.mission.n_segments if n_segments is None else n_segments
    seg_h = scenario.mission.duration_h / n if segment_h is None else segment_h
    t0 = scenario.mission.start_time_h if start is None else start.time_h
    altitude_m = scenario.station.initial_altitude_m if start is None else start.altitude_m
    wind = scenario.weather.forecast if wind is None else wind
    t = t0 + (np.arange(n)[:, None] + (np.arange(samples_per_segment) + 0.5) / samples_per_segment) * seg_h
    x0, y0 = (0.0, 0.0) if start is None else (start.x_m, start.y_m)
    north, east = wind.velocity_mps(x0, y0, altitude_m, t)
    wn, we = north.mean(axis=1), east.mean(axis=1)
    b = scenario.bounds
    v_min = max(b.airspeed_min_mps, stall_floor_mps(scenario.guidance, altitude_m))
    airspeed = np.clip(np.hypot(wn, we), v_min, b.airspeed_max_mps)
    heading = wrap_2pi(np.arctan2(-we, -wn))
    return Schedule(seg_h, airspeed, heading, np.zeros(n))


class Terminal(NamedTuple):
    """The terminal cost of a plan that ends before its mission does (receding horizon):
    lambda (max(0, SoC_target - SoC_end)^2 + d_end^2), SoC in percentage points, d in km."""

    target_soc: float  # the SoC the rest of the mission needs at the horizon's end [fraction]
    weight: float  # lambda [per pp^2 and per km^2]


class Risk(NamedTuple):
    """A risk measure over the members of an ensemble."""

    kind: str  # "mean", "cvar" or "worst"
    alpha: float = 0.0  # cvar: the confidence level a in (0, 1)

    @property
    def text(self):
        return f"cvar:{self.alpha:g}" if self.kind == "cvar" else self.kind


def parse_risk(text, label="--risk"):
    """A Risk from ``mean``, ``worst`` or ``cvar:A`` with 0 < A < 1; InputError otherwise."""
    if isinstance(text, Risk):
        return text
    t = str(text).strip().lower()
    if t in ("mean", "worst"):
        return Risk(t)
    if t.startswith("cvar:"):
        try:
            alpha = float(t[5:])
        except ValueError:
            alpha = math.nan
        if 0.0 < alpha < 1.0:
            return Risk("cvar", alpha)
    raise InputError(f"{label}: {text!r}: expected mean, worst or cvar:A with 0 < A < 1 (e.g. cvar:0.9)")


def risk_measure(costs, risk):
    """(P,) risk over the member axis of ``costs`` (P, M). CVaR_a weighs the worst members
    by 1 / ((1 - a) M) each until the tail's mass of 1 is used (the last one fractionally)."""
    c = np.asarray(costs, dtype=float)
    if c.shape[1] == 1 or risk.kind == "mean":
        return c.mean(axis=1)
    if risk.kind == "worst":
        return c.max(axis=1)
    m = c.shape[1]
    worst_first = -np.sort(-c, axis=1)
    share = 1.0 / ((1.0 - risk.alpha) * m)  # tail mass of one member
    mass = np.clip(1.0 - share * np.arange(m), 0.0, share)  # what each ranked member still gets
    return worst_first @ mass


def swarm_cost(
    scenario, segment_h, closed_loop=None, wind=None, risk=None, start=None, hours=None, terminal=None, offset_h=0.0,
    cells=None,
):  # fmt: skip
    """The objective ``cost(positions (P, 3 N)) -> (P,)``: each schedule flown from ``start``
    in ``wind`` (a field, or a WindSet whose member costs ``risk`` combines), with the
    ``terminal`` cost in place of the scenario's periodic one when given, starting
    ``offset_h`` into the schedules; with ``cells`` (energy plans), segment k of the
    positions spans cells[k] segments of ``segment_h``."""
    b, st = scenario.battery, scenario.station
    risk = Risk("mean") if risk is None else risk
    weights, target = scenario.cost, b.initial_soc
    if terminal is not None:
        weights, target = weights._replace(periodic=True, lambda_periodic=terminal.weight), terminal.target_soc
    energy = scenario.optimizer.plan == "energy"
    if energy:
        s0 = kin.initial_state(scenario) if start is None else start
        start_pp = total_energy_pp(_state_summary(s0, b.capacity_wh), b.capacity_wh, scenario.airframe.mass_kg,
                                   st.altitude_min_m)  # fmt: skip

    def cost(positions):
        if energy:
            controls = energy_rows(scenario, positions)
            if cells is not None:
                controls = np.repeat(controls, cells, axis=1)
        else:
            controls = np.asarray(positions, dtype=float).reshape(len(positions), -1, 3)
        summary, _ = kin.fly_swarm(
            scenario, controls, segment_h, closed_loop, wind=wind, start=start, hours=hours, offset_h=offset_h
        )
        if energy:
            total = energy_cost_terms(
                summary, scenario, start_pp, None if terminal is None else 100.0 * terminal.target_soc,
                None if terminal is None else terminal.weight,
            )["total"]  # fmt: skip
        else:
            total = cost_terms(summary, weights, b.min_soc, st.radius_m, target)["total"]
        return total if total.ndim == 1 else risk_measure(total, risk)

    return cost


def _state_summary(state, capacity_wh):
    """A summary row holding what ``total_energy_pp`` reads of a FlightState."""
    from .trajectory import S_SOC_FINAL, SUMMARY

    row = np.zeros(len(SUMMARY))
    row[S_SOC_FINAL], row[S_ALTITUDE_FINAL] = state.energy_wh / capacity_wh, state.altitude_m
    return row


def planning_winds(scenario, members=1):
    """The wind the planner sees: the central forecast for one member, else the ensemble."""
    return scenario.weather.forecast if members <= 1 else scenario.weather.ensemble(members)


@dataclass(frozen=True)
class PlanResult:
    """Outcome of ``optimize_schedule``: the best schedule (a ``Schedule``, or a
    ``PatternSchedule`` for energy plans) and how the search got there.

    ``history`` has one best cost per PSO iteration (index 0 = initial swarm) followed by
    one per refinement round; ``phase`` says which ("pso" / "refine"); ``nfev_history`` is
    the cumulative number of schedules evaluated.
    """

    schedule: Schedule
    x: np.ndarray
    fun: float
    pso_fun: float
    nit: int
    nfev: int
    success: bool
    message: str
    history: np.ndarray
    mean_history: np.ndarray
    phase: tuple
    nfev_history: np.ndarray
    seed: int
    wall_s: float
    scenario: object
    members: int = 1  # forecast members the plan was optimised against
    risk: str = "mean"  # the risk measure over them


def initial_swarm(scenario, n_segments, rng, upwind=None, warm_start=None, n_particles=None):
    """Starting positions of the guided particles (the rest are drawn uniformly by the PSO):
    around the upwind schedule (``upwind``, default the mission's), one exactly on it; with a
    ``warm_start`` (K, 3) plan, that plan exactly and half the guided particles around it.
    ``n_particles``: the swarm's size (default the scenario's)."""
    s = scenario.optimizer
    s = s if n_particles is None else s._replace(n_particles=int(n_particles))
    lower, upper, _ = search_box(scenario, n_segments)
    n_guided = int(round(s.guided_fraction * s.n_particles))
    if n_guided == 0 and warm_start is None:
        return None
    base = (upwind_schedule(scenario, n_segments) if upwind is None else upwind).controls().ravel()
    guided = base + rng.normal(0.0, s.guided_spread, size=(max(n_guided, 1), base.size)) * (upper - lower)
    guided[0] = base
    if warm_start is None:
        return guided
    warm = np.asarray(warm_start, dtype=float).ravel()
    n_warm = max(1, len(guided) // 2)
    around = warm + rng.normal(0.0, s.guided_spread, size=(n_warm, warm.size)) * (upper - lower)
    around[0] = warm
    return np.concatenate([around, guided[: max(1, len(guided) - n_warm)]])


def energy_swarm(scenario, n_segments, rng, start=None, warm_start=None, n_particles=None):
    """Starting positions of an energy plan's guided particles: the operator's rules (orbit,
    gravity) exactly and ``guided_fraction`` of the swarm around them (and around a
    ``warm_start`` decision vector or rows when given, which also starts exactly).
    ``n_particles``: the swarm's size (default the scenario's)."""
    s = scenario.optimizer
    s = s if n_particles is None else s._replace(n_particles=int(n_particles))
    lower, upper, _ = energy_box(scenario, n_segments)
    bases = list(rule_vectors(scenario, n_segments, start))
    if warm_start is not None:
        warm = np.asarray(warm_start, dtype=float)
        z0 = scenario.station.initial_altitude_m if start is None else start.altitude_m
        warm = warm.ravel() if warm.ndim == 1 else energy_vector(warm, z0)
        if warm.size != lower.size:
            raise ValueError(f"warm_start: {warm.size} variables, the plan has {lower.size} ({n_segments} segments)")
        bases.insert(0, warm)
    n_guided = max(len(bases), int(round(s.guided_fraction * s.n_particles)))
    picks = np.arange(n_guided) % len(bases)
    guided = np.array([bases[i] for i in picks])
    guided[len(bases) :] += rng.normal(0.0, s.guided_spread, size=(n_guided - len(bases), lower.size)) * (upper - lower)
    return guided


def plan_stages(scenario):
    """How many searches ``optimize_schedule`` makes of the scenario's budget from no warm start: 2
    for an energy plan with dawn and dusk segments (the mission's own segments first), else 1."""
    s = scenario.optimizer
    return 2 if s.plan == "energy" and s.dawn_dusk_minutes else 1


def optimize_schedule(
    scenario,
    seed=0,
    callback=None,
    members=1,
    risk="mean",
    wind=None,
    start=None,
    horizon_h=None,
    warm_start=None,
    terminal=None,
    iterations=None,
    refine_rounds=None,
    central=None,
    offset_h=0.0,
    particles=None,
):
    """Optimise a schedule for ``scenario``; ``seed`` makes the run reproducible bit for bit.

    ``members`` > 1 optimises against that many forecast members at once under ``risk``
    (``mean``, ``cvar:0.9``, ``worst``); ``wind`` plans on a given field or WindSet
    instead. Planning from any state: ``start`` (a FlightState; default the mission's
    start), over ``horizon_h`` (default the mission's; segments keep their length), warm
    started from ``warm_start`` (K, 3; energy plans: rows or a decision vector, one row per
    planned segment of ``segment_layout``), with a ``Terminal`` cost, seeded upwind in ``central``
    (default: ``wind``, or the scenario's forecast for a set), the plan's segment 0 having
    started ``offset_h`` before ``start`` (segments aligned with the mission's); ``particles``,
    ``iterations`` and ``refine_rounds`` override the scenario's search budget. ``callback(iteration,
    best_cost)`` is called after each PSO iteration and refinement round (iterations
    counted on from the PSO's).
    """
    t_wall = time.perf_counter()
    rng = np.random.default_rng(seed)
    s = scenario.optimizer
    s = s if particles is None else s._replace(n_particles=int(particles))
    n_it = s.n_iterations if iterations is None else int(iterations)
    n_refine = s.refine_rounds if refine_rounds is None else int(refine_rounds)
    risk = parse_risk(risk)
    wind = planning_winds(scenario, members) if wind is None else wind
    seg_h = scenario.segment_h
    if horizon_h is None:
        n_seg, hours = scenario.mission.n_segments, None
    else:
        n_seg, hours = max(1, math.ceil((offset_h + horizon_h) / seg_h - 1e-9)), float(horizon_h)
    energy = s.plan == "energy"
    layout, cells, fly_h, n_var = None, None, seg_h, n_seg  # the planned segments, as the kernel flies them
    first = None  # the first stage of a dawn and dusk plan: the mission's own segments
    if energy and s.dawn_dusk_minutes:
        t0 = (scenario.mission.start_time_h if start is None else start.time_h) - offset_h
        layout = segment_layout(scenario, t0, n_seg, seg_h)
        cells, fly_h, n_var = layout.cells, layout.grid_h, len(layout.cells)
        if hours is None and scenario.cost.periodic and abs(n_seg * seg_h - PERIODIC_DAY_H) > 1e-9:
            raise InputError(
                f"{scenario.source or scenario.name}: optimizer.dawn_dusk_minutes: a periodic plan with dawn and dusk "
                f"segments spans {PERIODIC_DAY_H:g} h (the mission is {n_seg * seg_h:g} h)"
            )
        if warm_start is None:
            # without a plan to start from, the mission's own segments are planned first and the
            # finer search starts from that plan (every 1-h plan is one of its plans): cold, twice
            # the variables (zephyr-class: 300 against 144) got the same budget and the search did
            # not always find what the 1-h one did
            coarse = replace(scenario, optimizer=s._replace(dawn_dusk_minutes=0))
            first = optimize_schedule(coarse, seed, callback, members, risk, wind, start, horizon_h, None, terminal,
                                      n_it, n_refine, central, offset_h, particles)  # fmt: skip
            warm_start = first.schedule.rows[layout.within(seg_h)]
            if callback is not None:  # the second search's iterations counted on from the first's
                report = callback
                callback = lambda i, best: report(first.nit + i, best)  # noqa: E731
    lower, upper, circular = energy_box(scenario, n_var) if energy else search_box(scenario, n_seg)
    cost = swarm_cost(
        scenario, fly_h, wind=wind, risk=risk, start=start, hours=hours, terminal=terminal, offset_h=offset_h,
        cells=cells,
    )  # fmt: skip
    if central is None:
        central = scenario.weather.forecast if isinstance(wind, WindSet) else wind
    if energy:
        init = energy_swarm(scenario, n_var, rng, start, warm_start, s.n_particles)
    else:
        upwind = None
        if start is not None or horizon_h is not None:
            plan_start = None if start is None else start._replace(time_h=start.time_h - offset_h)
            upwind = upwind_schedule(scenario, n_seg, start=plan_start, wind=central, segment_h=seg_h)
        init = initial_swarm(scenario, n_seg, rng, upwind=upwind, warm_start=warm_start, n_particles=s.n_particles)
    pso = minimize(
        cost,
        lower,
        upper,
        PSOOptions(s.n_particles, n_it, s.inertia, s.cognitive, s.social, s.velocity_clamp),
        rng,
        circular=circular,
        init=init,
        callback=callback,
    )

    refine_callback = None if callback is None else (lambda r, best: callback(n_it + r, best))
    x, f, nfev_refine, refine_history = compass_search(
        cost, pso.x, pso.fun, lower, upper, REFINE_STEP, n_refine, circular=circular, callback=refine_callback
    )
    pso_nfev = s.n_particles * (np.arange(n_it + 1) + 1)
    refine_nfev = pso.nfev + 6 * n_var * (np.arange(n_refine) + 1)
    if layout is not None:
        schedule = PatternSchedule.from_segments(energy_rows(scenario, x[None])[0], cells, fly_h)
    elif energy:
        schedule = PatternSchedule(seg_h, energy_rows(scenario, x[None])[0])
    else:
        schedule = Schedule.from_controls(x.reshape(-1, 3), seg_h)
    before_nit, before_nfev = (0, 0) if first is None else (first.nit, first.nfev)  # the first stage's
    return PlanResult(
        schedule=schedule,
        x=x,
        fun=f,
        pso_fun=pso.fun,
        nit=before_nit + n_it + n_refine,
        nfev=before_nfev + pso.nfev + nfev_refine,
        success=pso.success and bool(np.isfinite(f)),
        message=pso.message,
        history=np.concatenate([pso.history, refine_history]),
        mean_history=np.concatenate([pso.mean_history, np.full(len(refine_history), np.nan)]),
        phase=("pso",) * len(pso.history) + ("refine",) * len(refine_history),
        nfev_history=before_nfev + np.concatenate([pso_nfev, refine_nfev]),
        seed=int(seed),
        wall_s=time.perf_counter() - t_wall,
        scenario=scenario,
        members=getattr(wind, "size", 1),
        risk=risk.text,
    )

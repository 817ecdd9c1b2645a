"""The planner: PSO over 3 N schedule variables, seeded with physics, polished locally.

Decision vector, per segment k: [V_k [m/s], psi_k [rad], theta_k [rad]] (3 N values),
bounded by the scenario; heading is circular. The search:
1. initial swarm: ``guided_fraction`` of the particles near the *upwind schedule* (each
   segment heads into the segment's mean wind at the initial altitude at airspeed equal
   to the wind speed, level), one of them exactly on it, the rest uniform in the box;
2. the PSO of ``pso.minimize`` (the document's update rule, w = 0.5, c1 = c2 = 1.5);
3. a batched compass search on the best particle (``refine_rounds`` rounds).
Costs come from ``cost.cost_terms`` over the swarm simulated by ``kinematics.fly_swarm``.

Robust planning: the swarm flies every particle in each of M forecast members at once
(P x M trajectories in one kernel call) and a particle's cost is a risk measure over its M
member costs: ``mean``, ``cvar:a`` (the mean of the worst 1 - a of the members, fractional
members weighted, Rockafellar & Uryasev 2002) or ``worst``. One member is the nominal
planner, on the central forecast.
"""

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import kinematics as kin
from .cost import cost_terms
from .errors import InputError
from .guidance import stall_floor_mps
from .pso import PSOOptions, compass_search, minimize
from .schedule import Schedule

REFINE_STEP = 0.05  # initial compass-search step, fraction of each variable's range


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


def upwind_schedule(scenario, n_segments=None, samples_per_segment=16):
    """Head into each segment's mean wind at the initial altitude, airspeed = its speed."""
    n = scenario.mission.n_segments if n_segments is None else n_segments
    seg_h = scenario.mission.duration_h / n
    t = (
        scenario.mission.start_time_h
        + (np.arange(n)[:, None] + (np.arange(samples_per_segment) + 0.5) / samples_per_segment) * seg_h
    )
    north, east = scenario.weather.forecast.velocity_mps(0.0, 0.0, scenario.station.initial_altitude_m, t)
    wn, we = north.mean(axis=1), east.mean(axis=1)
    b = scenario.bounds
    v_min = max(b.airspeed_min_mps, stall_floor_mps(scenario.guidance, scenario.station.initial_altitude_m))
    airspeed = np.clip(np.hypot(wn, we), v_min, b.airspeed_max_mps)
    heading = np.arctan2(-we, -wn) % (2 * math.pi)
    return Schedule(seg_h, airspeed, heading, np.zeros(n))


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


def swarm_cost(scenario, segment_h, closed_loop=None, wind=None, risk=None, start=None, hours=None):
    """The objective ``cost(positions (P, 3 N)) -> (P,)``: each schedule flown from ``start``
    in ``wind`` (a field, or a WindSet whose member costs ``risk`` combines)."""
    b, st = scenario.battery, scenario.station
    risk = Risk("mean") if risk is None else risk

    def cost(positions):
        controls = np.asarray(positions, dtype=float).reshape(len(positions), -1, 3)
        summary, _ = kin.fly_swarm(scenario, controls, segment_h, closed_loop, wind=wind, start=start, hours=hours)
        total = cost_terms(summary, scenario.cost, b.min_soc, st.radius_m, b.initial_soc)["total"]
        return total if total.ndim == 1 else risk_measure(total, risk)

    return cost


def planning_winds(scenario, members=1):
    """The wind the planner sees: the central forecast for one member, else the ensemble."""
    return scenario.weather.forecast if members <= 1 else scenario.weather.ensemble(members)


@dataclass(frozen=True)
class PlanResult:
    """Outcome of ``optimize_schedule``: the best schedule and how the search got there.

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


def initial_swarm(scenario, n_segments, rng):
    """Starting positions of the guided particles (the rest are drawn uniformly by the PSO)."""
    s = scenario.optimizer
    lower, upper, _ = search_box(scenario, n_segments)
    n_guided = int(round(s.guided_fraction * s.n_particles))
    if n_guided == 0:
        return None
    base = upwind_schedule(scenario, n_segments).controls().ravel()
    guided = base + rng.normal(0.0, s.guided_spread, size=(n_guided, base.size)) * (upper - lower)
    guided[0] = base
    return guided


def optimize_schedule(scenario, seed=0, callback=None, members=1, risk="mean", wind=None):
    """Optimise a schedule for ``scenario``; ``seed`` makes the run reproducible bit for bit.

    ``members`` > 1 optimises against that many forecast members at once under ``risk``
    (``mean``, ``cvar:0.9``, ``worst``); ``wind`` plans on a given field or WindSet
    instead. ``callback(iteration, best_cost)`` is called after each PSO iteration and
    refinement round (iterations counted on from the PSO's).
    """
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    s = scenario.optimizer
    risk = parse_risk(risk)
    wind = planning_winds(scenario, members) if wind is None else wind
    n_seg = scenario.mission.n_segments
    seg_h = scenario.segment_h
    lower, upper, circular = search_box(scenario, n_seg)
    cost = swarm_cost(scenario, seg_h, wind=wind, risk=risk)
    init = initial_swarm(scenario, n_seg, rng)
    pso = minimize(
        cost,
        lower,
        upper,
        PSOOptions(s.n_particles, s.n_iterations, s.inertia, s.cognitive, s.social, s.velocity_clamp),
        rng,
        circular=circular,
        init=init,
        callback=callback,
    )

    refine_callback = None if callback is None else (lambda r, best: callback(s.n_iterations + r, best))
    x, f, nfev_refine, refine_history = compass_search(
        cost, pso.x, pso.fun, lower, upper, REFINE_STEP, s.refine_rounds, circular=circular, callback=refine_callback
    )
    pso_nfev = s.n_particles * (np.arange(s.n_iterations + 1) + 1)
    refine_nfev = pso.nfev + 6 * n_seg * (np.arange(s.refine_rounds) + 1)
    return PlanResult(
        schedule=Schedule.from_controls(x.reshape(-1, 3), seg_h),
        x=x,
        fun=f,
        pso_fun=pso.fun,
        nit=s.n_iterations + s.refine_rounds,
        nfev=pso.nfev + nfev_refine,
        success=pso.success and bool(np.isfinite(f)),
        message=pso.message,
        history=np.concatenate([pso.history, refine_history]),
        mean_history=np.concatenate([pso.mean_history, np.full(len(refine_history), np.nan)]),
        phase=("pso",) * len(pso.history) + ("refine",) * len(refine_history),
        nfev_history=np.concatenate([pso_nfev, refine_nfev]),
        seed=int(seed),
        wall_s=time.perf_counter() - start,
        scenario=scenario,
        members=getattr(wind, "size", 1),
        risk=risk.text,
    )

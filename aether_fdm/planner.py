"""The planner: PSO over 3 N schedule variables, seeded with physics, polished locally.

Decision vector, per segment k: [V_k [m/s], psi_k [rad], theta_k [rad]] (3 N values),
bounded by the scenario; heading is circular. The search:
1. initial swarm: ``guided_fraction`` of the particles near the *upwind schedule* (each
   segment heads into the segment's mean wind at the initial altitude at airspeed equal
   to the wind speed, level), one of them exactly on it, the rest uniform in the box;
2. the PSO of ``pso.minimize`` (the document's update rule, w = 0.5, c1 = c2 = 1.5);
3. a batched compass search on the best particle (``refine_rounds`` rounds).
Costs come from ``cost.cost_terms`` over the swarm simulated by ``kinematics.fly_swarm``.
"""

import math
import time
from dataclasses import dataclass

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
    north, east = scenario.wind.velocity_mps(0.0, 0.0, scenario.station.initial_altitude_m, t)
    wn, we = north.mean(axis=1), east.mean(axis=1)
    b = scenario.bounds
    v_min = max(b.airspeed_min_mps, stall_floor_mps(scenario.guidance, scenario.station.initial_altitude_m))
    airspeed = np.clip(np.hypot(wn, we), v_min, b.airspeed_max_mps)
    heading = np.arctan2(-we, -wn) % (2 * math.pi)
    return Schedule(seg_h, airspeed, heading, np.zeros(n))


def swarm_cost(scenario, segment_h, closed_loop=None):
    """The objective ``cost(positions (P, 3 N)) -> (P,)`` for this scenario."""

    def cost(positions):
        controls = np.asarray(positions, dtype=float).reshape(len(positions), -1, 3)
        summary, _ = kin.fly_swarm(scenario, controls, segment_h, closed_loop)
        b, st = scenario.battery, scenario.station
        return cost_terms(summary, scenario.cost, b.min_soc, st.radius_m, b.initial_soc)["total"]

    return cost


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


def optimize_schedule(scenario, seed=0, callback=None):
    """Optimise a schedule for ``scenario``; ``seed`` makes the run reproducible bit for bit.

    ``callback(iteration, best_cost)`` is called after each PSO iteration and refinement
    round (iterations counted on from the PSO's).
    """
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    s = scenario.optimizer
    n_seg = scenario.mission.n_segments
    seg_h = scenario.segment_h
    lower, upper, circular = search_box(scenario, n_seg)
    cost = swarm_cost(scenario, seg_h)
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
    )

"""Aether: station-keeping planning for solar high-altitude pseudo-satellites (HAPS).

Notebook use, one or two calls a step::

    import aether_fdm as ae
    scenario = ae.load_scenario("seed")
    plan = ae.optimize_schedule(scenario, seed=1)          # PSO + refinement -> PlanResult
    traj = ae.simulate_schedule(scenario, plan.schedule)   # kinematic flight -> Trajectory
    metrics = ae.compute_metrics(scenario, traj)   # dict of metrics, units in the keys
    ae.save_schedule("best.json", plan.schedule)
    fig = ae.plot_energy(scenario, traj)

Weather the planner did not see, and replanning::

    sc = ae.load_scenario("zephyr-class").with_wind("generative", wind_seed=3)
    sc.weather.forecast, sc.weather.truth(0), sc.weather.ensemble(16)   # fields, a WindSet
    robust = ae.optimize_schedule(sc, members=16, risk="cvar:0.9")
    ae.evaluate_on_truths(sc, robust.schedule, count=20).summary()       # median / p10 / worst
    flown = ae.fly_replanned(sc, ae.Replanner(sc, robust.schedule, every_h=1.0, horizon_h=24.0),
                             wind=sc.weather.truth(0))

Frame: x north, y east, z up; heading is the compass heading (clockwise from north);
time in hours from local midnight. Angles inside are radians, degrees only in files.
"""

__version__ = "0.1.0"

import numba as _numba

from ._cache import numba_cache_dir as _numba_cache_dir

# Compiled kernels are cached per release and per source (a cache left by other sources could
# name classes that no longer exist, or hold a kernel built with an old physics function). A
# cache folder the user chose, NUMBA_CACHE_DIR, is kept.
if not _numba.config.CACHE_DIR:
    _numba.config.CACHE_DIR = _numba_cache_dir(__version__)

from .errors import InputError
from .evaluation.metrics import compute_metrics
from .evaluation.truths import evaluate_on_members, evaluate_on_truths
from .io.figures import figures, plot_convergence, plot_distributions, plot_energy, plot_trajectory
from .io.files import save_schedule
from .io.scenario import Scenario, load_scenario, load_wind, shipped_scenarios
from .planning.control import Replanner, fly_replanned
from .planning.kinematics import fly_swarm, simulate_schedule
from .planning.planner import PlanResult, optimize_schedule, upwind_schedule
from .planning.schedule import Schedule, load_schedule
from .planning.trajectory import CHANNELS, FlightState, Trajectory
from .winds import Weather

__all__ = [
    "CHANNELS",
    "Replanner",
    "Weather",
    "evaluate_on_members",
    "evaluate_on_truths",
    "fly_replanned",
    "load_wind",
    "FlightState",
    "InputError",
    "PlanResult",
    "Scenario",
    "Schedule",
    "Trajectory",
    "compute_metrics",
    "figures",
    "fly_swarm",
    "load_scenario",
    "load_schedule",
    "optimize_schedule",
    "plot_convergence",
    "plot_distributions",
    "plot_energy",
    "plot_trajectory",
    "save_schedule",
    "shipped_scenarios",
    "simulate_schedule",
    "upwind_schedule",
]

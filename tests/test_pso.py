"""PSO operators and the planner."""

import math

import numpy as np
import pytest

from aether_fdm.evaluation.metrics import compute_metrics
from aether_fdm.planning import kinematics as kin
from aether_fdm.planning.planner import optimize_schedule, search_box, swarm_cost
from aether_fdm.planning.pso import PSOOptions, compass_search, compute_position, difference, minimize

CENTRE = np.linspace(-2.0, 2.0, 36)


def sphere(x):
    return np.sum((x - CENTRE) ** 2, axis=1)


def test_pso_finds_the_minimum_of_a_36d_sphere():
    # Clerc-Kennedy constriction parameters (w = 0.7298, c1 = c2 = 1.49618)
    opts = PSOOptions(40, 400, inertia=0.7298, cognitive=1.49618, social=1.49618)
    res = minimize(sphere, np.full(36, -5.0), np.full(36, 5.0), opts, np.random.default_rng(0))
    assert res.fun < 1e-4 and np.allclose(res.x, CENTRE, atol=1e-2)
    assert np.all(np.diff(res.history) <= 0) and res.nfev == 40 * 401


def test_documents_pso_parameters_converge_prematurely_on_the_sphere():
    # w = 0.5, c1 = c2 = 1.5 shrink the swarm faster than it explores 36 dimensions; the
    # planner makes up for it with physics-informed particles and a compass search
    res = minimize(sphere, np.full(36, -5.0), np.full(36, 5.0), PSOOptions(40, 400), np.random.default_rng(0))
    assert res.history[0] > 50 * res.fun and 0.1 < res.fun < 10


def test_circular_dimension_wraps_and_takes_the_short_way():
    lower, upper, circ = np.array([0.0, 0.0]), np.array([2 * math.pi, 1.0]), np.array([True, False])
    d = difference(np.array([0.1, 0.5]), np.array([2 * math.pi - 0.1, 0.2]), lower, upper, circ)
    assert d == pytest.approx([0.2, 0.3])
    x, v = compute_position(np.array([[6.2, 0.9]]), np.array([[0.2, 0.3]]), lower, upper, circ)
    assert x[0] == pytest.approx([6.4 - 2 * math.pi, 1.0]) and v[0] == pytest.approx([0.2, 0.0])


def test_pso_optimises_a_circular_minimum_across_the_wrap():
    # minimum at heading 0 rad: a clipping optimiser stalls at the box edge, a wrapping one does not
    cost = lambda x: 1.0 - np.cos(x[:, 0]) + (x[:, 1] - 0.3) ** 2  # noqa: E731
    res = minimize(
        cost, [0.0, 0.0], [2 * math.pi, 1.0], PSOOptions(20, 100), np.random.default_rng(2), circular=[True, False]
    )
    assert min(res.x[0], 2 * math.pi - res.x[0]) < 1e-3 and res.fun < 1e-6


def test_compass_search_polishes_a_quadratic():
    f = lambda x: np.sum((x - 0.123) ** 2, axis=1)  # noqa: E731
    x, fx, nfev, hist = compass_search(
        f, np.zeros(6), float(f(np.zeros((1, 6)))[0]), np.full(6, -1.0), np.full(6, 1.0), 0.1, 60
    )
    assert fx < 1e-8 and nfev == 60 * 12 and np.all(np.diff(hist) <= 0)


@pytest.mark.slow
def test_planner_improves_a_poor_schedule_and_meets_every_constraint(seed):
    sc = seed.with_options(particles=24, iterations=40)
    lower, upper, _ = search_box(sc, 12)
    cost = swarm_cost(sc, sc.segment_h)
    poor = np.tile([30.0, 0.0, 0.0], 12)  # flies north with the wind
    poor_cost = cost(poor[None])[0]
    plan = optimize_schedule(sc, seed=3)
    assert plan.fun < 1e-3 * poor_cost and plan.fun <= plan.pso_fun
    m = compute_metrics(sc, kin.simulate_schedule(sc, plan.schedule))
    assert m["battery_ok"] and m["altitude_ok"] and m["station_ok"]
    assert m["avg_distance_km"] < 2.0 and m["cost"] == pytest.approx(plan.fun)


@pytest.mark.slow
def test_same_seed_same_plan_different_seed_different_plan(seed):
    sc = seed.with_options(particles=32, iterations=60)
    a, b, c = optimize_schedule(sc, seed=7), optimize_schedule(sc, seed=7), optimize_schedule(sc, seed=8)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.history, b.history)
    assert not np.array_equal(a.x, c.x)


@pytest.mark.slow
def test_stall_penalty_keeps_the_plan_above_stall(seed):
    from dataclasses import replace

    sc = replace(seed, cost=seed.cost._replace(stall_penalty=True)).with_options(particles=24, iterations=60)
    free = compute_metrics(
        seed,
        kin.simulate_schedule(seed, optimize_schedule(seed.with_options(particles=24, iterations=60), seed=1).schedule),
    )
    held = compute_metrics(sc, kin.simulate_schedule(sc, optimize_schedule(sc, seed=1).schedule))
    assert free["stall_time_pct"] > 30
    assert held["stall_time_pct"] < 0.2 * free["stall_time_pct"] and held["max_cl"] < 1.1 * seed.airframe.cl_max

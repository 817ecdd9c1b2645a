"""Particle swarm optimisation (global-best topology), as pure vectorised operators.

v <- w v + c1 r1 (p_i - x) + c2 r2 (g - x),   x <- x + v
with r1, r2 ~ U[0, 1] per dimension, velocities clamped to a fraction of each variable's
range, bounded variables clipped at their limits (that velocity component zeroed) and
circular variables (heading) wrapped, their differences taken the short way round.
The objective contract is ``cost(positions (P, D)) -> (P,)``: the whole swarm at once.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


class PSOOptions(NamedTuple):
    n_particles: int
    n_iterations: int
    inertia: float = 0.5  # w
    cognitive: float = 1.5  # c1
    social: float = 1.5  # c2
    velocity_clamp: float = 0.2  # |v_d| <= velocity_clamp (upper_d - lower_d)


@dataclass(frozen=True)
class PSOResult:
    """Outcome of ``minimize``; ``history`` is the best cost after initialisation and each iteration."""

    x: np.ndarray
    fun: float
    nit: int
    nfev: int
    success: bool
    message: str
    history: np.ndarray
    mean_history: np.ndarray


def difference(a, b, lower, upper, circular):
    """a - b per dimension; for circular dimensions the signed short-way difference."""
    d = a - b
    span = np.where(circular, upper - lower, 1.0)  # a fixed dimension (no span) is never circular
    return np.where(circular, (d + 0.5 * span) % span - 0.5 * span, d)


def compute_velocity(x, v, personal_best, global_best, lower, upper, circular, options, rng):
    """The PSO velocity update with clamping; returns the new velocities (P, D)."""
    r1 = rng.random(x.shape)
    r2 = rng.random(x.shape)
    v_new = (
        options.inertia * v
        + options.cognitive * r1 * difference(personal_best, x, lower, upper, circular)
        + options.social * r2 * difference(global_best[None, :], x, lower, upper, circular)
    )
    v_max = options.velocity_clamp * (upper - lower)
    return np.clip(v_new, -v_max, v_max)


def compute_position(x, v, lower, upper, circular):
    """x + v, wrapped on circular dimensions and clipped (velocity zeroed) elsewhere."""
    moved = x + v
    wrapped = lower + (moved - lower) % np.where(circular, upper - lower, 1.0)
    clipped = np.clip(moved, lower, upper)
    hit = ~circular & (clipped != moved)
    return np.where(circular, wrapped, clipped), np.where(hit, 0.0, v)


def project(x, lower, upper, circular):
    """Bring positions into the search box (wrap circular, clip the rest)."""
    return compute_position(x, np.zeros_like(x), lower, upper, circular)[0]


def minimize(cost, lower, upper, options, rng, circular=None, init=None, callback=None):
    """Minimise ``cost`` over the box [lower, upper] with a global-best PSO.

    ``init`` (M, D), M <= P, gives the first M starting positions; the rest are uniform in
    the box. ``callback(iteration, best_cost)`` is called after every iteration.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    circular = np.zeros(lower.shape, bool) if circular is None else np.asarray(circular, bool)
    n, dim = options.n_particles, lower.size
    x = lower + rng.random((n, dim)) * (upper - lower)
    if init is not None:
        init = np.atleast_2d(np.asarray(init, dtype=float))[:n]
        x[: len(init)] = project(init, lower, upper, circular)
    v_max = options.velocity_clamp * (upper - lower)
    v = rng.uniform(-v_max, v_max, size=(n, dim))
    f = np.asarray(cost(x), dtype=float)
    personal_best, personal_f = x.copy(), f.copy()
    g = int(np.argmin(personal_f))
    history, mean_history = [personal_f[g]], [float(np.mean(f))]
    for it in range(options.n_iterations):
        v = compute_velocity(x, v, personal_best, personal_best[g], lower, upper, circular, options, rng)
        x, v = compute_position(x, v, lower, upper, circular)
        f = np.asarray(cost(x), dtype=float)
        better = f < personal_f
        personal_best[better], personal_f[better] = x[better], f[better]
        g = int(np.argmin(personal_f))
        history.append(personal_f[g])
        mean_history.append(float(np.mean(f)))
        if callback is not None:
            callback(it + 1, personal_f[g])
    return PSOResult(
        x=personal_best[g].copy(),
        fun=float(personal_f[g]),
        nit=options.n_iterations,
        nfev=n * (options.n_iterations + 1),
        success=bool(np.isfinite(personal_f[g])),
        message="iteration budget used" if np.isfinite(personal_f[g]) else "no finite cost found",
        history=np.array(history),
        mean_history=np.array(mean_history),
    )


def compass_search(cost, x0, f0, lower, upper, step_fraction, rounds, circular=None, shrink=0.5, callback=None):
    """Batched compass (pattern) search from x0: per round, evaluate x +- step e_d for every
    dimension in one call, move to the best improvement, else shrink the steps. A step that
    the bounds project back onto x is not evaluated (its cost is f: never an improvement).

    ``step_fraction`` is the initial step as a fraction of each range; ``callback(round,
    best_cost)`` is called after every round. Returns
    (x, f, nfev, history of the best cost per round).
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    circular = np.zeros(lower.shape, bool) if circular is None else np.asarray(circular, bool)
    x, f = np.array(x0, dtype=float), float(f0)
    step = step_fraction * (upper - lower)
    dim = x.size
    eye = np.eye(dim)
    history, nfev = [], 0
    for _ in range(rounds):
        candidates = project(np.concatenate([x + eye * step, x - eye * step]), lower, upper, circular)
        candidates = candidates[np.any(candidates != x, axis=1)]
        fc = np.asarray(cost(candidates), dtype=float) if len(candidates) else np.array([math.inf])
        nfev += len(candidates)
        j = int(np.argmin(fc))
        if fc[j] < f:
            x, f = candidates[j], float(fc[j])
        else:
            step = step * shrink
        history.append(f)
        if callback is not None:
            callback(len(history), f)
    return x, f, nfev, np.array(history)

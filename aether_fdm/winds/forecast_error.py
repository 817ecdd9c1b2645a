"""Forecast error: truth = forecast + a smooth random error field that grows with lead time.

The ``lead-time`` model. The error e(t, z, x, y) of a forecast issued at t_i is

    e = sigma(max(0, t - t_i)) u(t, z, x, y),
    sigma(tau)^2 = sigma_0^2 + (sigma_inf^2 - sigma_0^2) (1 - exp(-tau / T)),

with u a Gaussian random field of zero mean whose (north, east) components are independent,
each with variance 1/2 (so that sigma is the RMS of the error *vector*: E|e|^2 = sigma^2),
and separable squared-exponential correlation exp(-d^2 / (2 L^2)) in time, altitude and
horizontal distance (isotropic). T follows from the error at a reference lead,
sigma(tau_ref) = sigma_ref. Calibrated to the notes: about 1 m/s at issue time and 3.5 m/s
at 12 h (Loon's forecast error; the Balloon Learning Environment's SimplexWindNoise gives
about 1 m/s); it saturates at sigma_inf, the spread of the weather itself. Correlation
scales: 6 h, 1 km and 300 km (the BLE wind GP's length scales are 9.6 h, 326 Pa (~0.4 km
at 50 hPa) and 357 km).

The field is drawn exactly (the square root of each axis' correlation matrix applied to
white noise) on a coarse lattice at no more than half the correlation scale of each axis,
interpolated multilinearly onto the wind grid and rescaled there by the variance that the
interpolation between correlated nodes loses (at most 6 %, mid-cell), so the variance is
exact at every node of the grid.
"""

import functools
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .fields import axis_cells

NONE, LEAD_TIME = "none", "lead-time"
ERROR_MODELS = (NONE, LEAD_TIME)


class LeadTimeError(NamedTuple):
    """Parameters of the ``lead-time`` forecast-error model (SI units)."""

    sigma_issue_mps: float  # RMS vector error at issue time [m/s]
    sigma_reference_mps: float  # RMS vector error at the reference lead [m/s]
    reference_lead_s: float  # the reference lead [s]
    sigma_saturation_mps: float  # RMS vector error at long lead [m/s]
    correlation_time_s: float  # correlation scale in time [s]
    correlation_height_m: float  # correlation scale in altitude [m]
    correlation_length_m: float  # horizontal correlation scale [m]
    vertical_rms_mps: float = 0.25  # the truths' gravity-wave vertical wind, rms (fields.gravity_waves) [m/s]

    @property
    def growth_time_s(self):
        """T of the growth law, from sigma at the reference lead."""
        s0, sr, si = self.sigma_issue_mps**2, self.sigma_reference_mps**2, self.sigma_saturation_mps**2
        return -self.reference_lead_s / math.log(1.0 - (sr - s0) / (si - s0))

    def sigma_mps(self, lead_s):
        """RMS vector error [m/s] at a lead time [s] (negative leads count as issue time)."""
        tau = np.maximum(0.0, np.asarray(lead_s, dtype=float))
        s0, si = self.sigma_issue_mps**2, self.sigma_saturation_mps**2
        return np.sqrt(s0 + (si - s0) * (1.0 - np.exp(-tau / self.growth_time_s)))

    def check(self):
        """The first parameter out of range as (key, why), or None."""
        checks = [
            ("sigma_issue", 0 <= self.sigma_issue_mps <= 20, "must be in [0, 20] m/s"),
            ("sigma_reference", self.sigma_issue_mps < self.sigma_reference_mps < self.sigma_saturation_mps,
             "needs sigma_issue < sigma_reference < sigma_saturation"),
            ("sigma_saturation", self.sigma_saturation_mps <= 40, "must be <= 40 m/s"),
            ("reference_lead", 600 <= self.reference_lead_s <= 30 * 86400, "must be in [10 min, 30 d]"),
            ("correlation_time", 600 <= self.correlation_time_s <= 30 * 86400, "must be in [10 min, 30 d]"),
            ("correlation_height", 50 <= self.correlation_height_m <= 20000, "must be in [50 m, 20 km]"),
            ("correlation_length", 1e3 <= self.correlation_length_m <= 5e6, "must be in [1, 5000] km"),
        ]  # fmt: skip
        for key, ok, why in checks:
            if not ok:
                return key, why
        return None


DEFAULT_LEAD_TIME = LeadTimeError(1.0, 3.5, 12 * 3600.0, 6.0, 6 * 3600.0, 1000.0, 300e3)


@functools.lru_cache(maxsize=64)
def _sqrt_correlation(n, spacing, scale):
    """Symmetric square root of the squared-exponential correlation matrix of ``n`` evenly
    spaced nodes (it depends on their spacing only: a replanning hour's lattice is the last
    one's, moved on, so it is computed once)."""
    d = (np.arange(n)[:, None] - np.arange(n)[None, :]) * spacing
    c = np.exp(-0.5 * (d / scale) ** 2)
    w, v = np.linalg.eigh(c)
    out = (v * np.sqrt(np.clip(w, 0.0, None))) @ v.T
    out.flags.writeable = False
    return out


def _lattice(nodes, scale):
    """Coarse nodes at no more than half the correlation scale, covering ``nodes``."""
    lo, hi = float(nodes[0]), float(nodes[-1])
    n = max(2, int(math.ceil((hi - lo) / (0.5 * scale))) + 1)
    return np.linspace(lo, hi, n) if hi > lo else np.array([lo, lo + 0.5 * scale])


class UnitDraw(NamedTuple):
    """A draw of u on its coarse lattice: what ``unit_values`` interpolates onto a grid."""

    nodes: tuple  # the grid's node coordinates (time [h], altitude, north, east [m])
    coarse: tuple  # the lattice's nodes per axis
    scales: tuple  # the correlation scales per axis (time in h)
    field: np.ndarray  # the correlated draw on the lattice, float32


def unit_draw(grid_axes, model, rng):
    """Draw u (zero mean, component variance 1/2, the model's correlation) on the coarse
    lattice over the nodes of ``grid_axes``; ``unit_values`` puts it on the grid."""
    nodes = grid_axes.nodes()  # time [h], altitude, north, east [m]
    scales = (
        model.correlation_time_s / 3600.0,
        model.correlation_height_m,
        model.correlation_length_m,
        model.correlation_length_m,
    )
    coarse = [_lattice(n, s) for n, s in zip(nodes, scales)]
    field = rng.standard_normal((*(len(c) for c in coarse), 2)) * math.sqrt(0.5)
    for axis, (c, s) in enumerate(zip(coarse, scales)):
        root = _sqrt_correlation(len(c), float(c[1] - c[0]), float(s))
        field = np.moveaxis(np.tensordot(root, field, axes=([1], [axis])), 0, axis)
    return UnitDraw(nodes, tuple(coarse), scales, field.astype(np.float32))


def axis_weights(nodes, coarse, scale):
    """Linear interpolation from the lattice ``coarse`` onto ``nodes`` along one axis (held
    at the ends, as ``fields.grid_velocity``): (lower lattice index, its weight, the next
    one's weight) per node, both weights divided by the standard deviation that
    interpolation between correlated lattice nodes leaves there, so u has unit variance at
    every node."""
    c = np.asarray(coarse, dtype=float)
    step = c[1] - c[0]
    low, _, frac = axis_cells(nodes, c[0], step, len(c))
    rho = math.exp(-0.5 * (step / scale) ** 2)
    std = np.sqrt((1.0 - frac) ** 2 + frac**2 + 2.0 * frac * (1.0 - frac) * rho)
    return low, (1.0 - frac) / std, frac / std


def unit_values(draw, times=slice(None), time_scale=None):
    """u of ``draw`` at the grid's nodes of the time nodes ``times`` (a slice): (nt', nz, nx,
    ny, 2) float64, times ``time_scale`` (nt',) per time node when given. Multilinear from the
    lattice and rescaled by the variance that interpolation between correlated nodes loses,
    node by node, so any slice of the grid gets exactly the values the whole grid has there.
    Both are separable: u is the lattice's draw interpolated along one axis at a time
    (``axis_weights``), each node a blend of two, elementwise (no lookup per node, no
    matrix product: BLAS's threads would fight a busy machine's other work)."""
    u, (low, w_low, w_high) = _space_values(draw), _time_weights(draw, times, time_scale)
    out = np.empty((len(low), *u.shape[1:]))
    _blend_time(out.reshape(len(low), -1), np.zeros((len(low), 1)), u.reshape(len(u), -1), low, w_low, w_high, 1.0)
    return out


def _space_values(draw, lattice_times=slice(None)):
    """u on the lattice's time nodes ``lattice_times``, interpolated onto the grid in altitude,
    north and east."""
    u = draw.field[lattice_times].astype(np.float64)
    for axis in (3, 2, 1):
        low, w_low, w_high = axis_weights(draw.nodes[axis], draw.coarse[axis], draw.scales[axis])
        shape = [1] * u.ndim
        shape[axis] = len(low)
        u = np.take(u, low, axis) * w_low.reshape(shape) + np.take(u, low + 1, axis) * w_high.reshape(shape)
    return u


def _time_weights(draw, times, time_scale):
    low, w_low, w_high = axis_weights(draw.nodes[0][times], draw.coarse[0], draw.scales[0])
    if time_scale is not None:
        scale = np.asarray(time_scale, dtype=float)
        w_low, w_high = w_low * scale, w_high * scale
    return low, w_low, w_high


@njit(cache=True)
def _blend_time(out, base, u, low, w_low, w_high, sign):
    """out[t] = base[t] + sign (w_low[t] u[low[t]] + w_high[t] u[low[t] + 1]), row by row
    (``base`` of one column is broadcast): the last axis of the interpolation and the sum
    with the field it perturbs, in one pass (``out`` may be float32: the sum is rounded once)."""
    broadcast = base.shape[1] == 1
    for t in range(out.shape[0]):
        a, wa, wb = low[t], w_low[t], w_high[t]
        for r in range(out.shape[1]):
            b = base[t, 0] if broadcast else base[t, r]
            out[t, r] = b + sign * (wa * u[a, r] + wb * u[a + 1, r])


def unit_field(grid_axes, model, rng):
    """A draw of u at the nodes of ``grid_axes``: (nt, nz, nx, ny, 2) float64."""
    return unit_values(unit_draw(grid_axes, model, rng))


def error_values(grid_axes, model, issued_h, rng):
    """A draw of the error e [m/s] of a forecast issued at ``issued_h`` (model time [h]) at
    the nodes of ``grid_axes``: (nt, nz, nx, ny, 2)."""
    u = unit_field(grid_axes, model, rng)
    lead_s = (grid_axes.nodes()[0] - issued_h) * 3600.0
    return u * model.sigma_mps(lead_s)[:, None, None, None, None]


def add_error(out, base, sign, grid_axes, model, issued_h, rng, block_nodes):
    """Fill ``out`` (the grid's shape, float32) with ``base(times)`` + ``sign`` x a draw of the
    error of a forecast issued at ``issued_h`` (the values of ``error_values``' draw), a block
    of at most ``block_nodes`` time nodes at a time, so a long grid's error never exists
    whole in float64."""
    draw = unit_draw(grid_axes, model, rng)
    n = grid_axes.shape[0]
    flat = out.reshape(n, -1)
    for a in range(0, n, block_nodes):
        times = slice(a, min(n, a + block_nodes))
        lead_s = (draw.nodes[0][times] - issued_h) * 3600.0
        low, w_low, w_high = _time_weights(draw, times, model.sigma_mps(lead_s))
        first = int(low.min())
        u = _space_values(draw, slice(first, int(low.max()) + 2))  # the lattice's time nodes this block needs
        rows = base(times)
        _blend_time(flat[times], rows.reshape(len(low), -1), u.reshape(len(u), -1), low - first, w_low, w_high,
                    float(sign))  # fmt: skip
    return out

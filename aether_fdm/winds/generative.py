"""Generative winds: realistic weather situations from the Balloon Learning Environment's VAE.

A ``wind_seed`` picks a weather situation: latent vectors drawn from N(0, 1) and decoded by
``vae.Decoder`` into 48 h of wind on a 1000 x 1000 km grid around the station at ten
pressure levels, 50-140 hPa (about 20.6-14 km). The decoder (weights from the
``balloon-learning-environment`` 1.0.1 wheel, Apache-2.0, fetched by
``python -m aether_fdm.winds fetch``) is the model's; what it does outside its box is ours:

- altitude: the pressure levels are placed at their US Standard Atmosphere altitude and the
  wind is linear in altitude between them, tabulated every 250 m. Above the top level
  (50 hPa) the situation's own vertical shear between its two top levels continues, damped
  over 2 km: w(z) = w_top + s_top L (1 - exp(-(z - z_top) / L)), L = 2 km, continuous in value
  and slope at the top and bounded (it never exceeds w_top + 2 km x s_top). This is the
  "persistence of shear" a meteorologist uses above the last level of a sounding, not a
  clipped (constant) wind and not an unbounded linear extrapolation. Below the bottom
  level (140 hPa) the wind holds.
- time: a sample covers 48 h; a longer mission chains independent samples of the same
  ``wind_seed`` (the next weather situation), each starting 42 h after the previous one and
  cross-faded linearly into it over their 6 h overlap, so the wind stays continuous (no
  mirrored time axis: time never runs backwards).
- horizontal: the model's 50 km grid over +-500 km; beyond it the edge holds.
The model has no latitude, season or local time: a situation is a generic 48 h of lower-
stratospheric weather of the Loon regime (equator to mid-latitudes), not a site's.
"""

import math

import numpy as np

from ..physics.atmosphere import pressure_pa
from . import vae
from .fields import GridAxes, GridWind

ALTITUDE_STEP_M = 250.0  # tabulation of the vertical [m]
SHEAR_DAMPING_M = 2000.0  # L of the shear continuation above the top level [m]
SAMPLE_STRIDE_H = 42.0  # a chained sample starts this long after the previous one [h]
STREAM = 0x5EED  # keeps generative seeds apart from every other use of a seed


def level_altitudes_m():
    """US Standard Atmosphere altitude [m] of each of the model's pressure levels."""
    z = np.arange(0.0, 40000.0, 1.0)
    p = pressure_pa(z)
    return np.interp(vae.PRESSURE_PA, p[::-1], z[::-1])


def latents(wind_seed, n_samples):
    """The latent vectors (n_samples, 64) of a weather situation and its successors."""
    return np.array([vae.sample_latent(np.random.default_rng([STREAM, int(wind_seed), k])) for k in range(n_samples)])


def _vertical(values, level_z, z_nodes):
    """Tabulate (..., L) values given at ascending ``level_z`` onto ``z_nodes``: linear
    between levels, held below, the damped shear continuation above the top (``np.interp``'s
    arithmetic, every column at once)."""
    flat = values.reshape(-1, values.shape[-1])
    j = np.clip(np.searchsorted(level_z, z_nodes, side="right") - 1, 0, len(level_z) - 2)
    below_all, above = z_nodes < level_z[0], z_nodes > level_z[-1]
    lo, hi = flat[:, j], flat[:, j + 1]
    res = (hi - lo) / (level_z[j + 1] - level_z[j]) * (z_nodes - level_z[j]) + lo
    res[:, z_nodes == level_z[-1]] = flat[:, -1:]
    res[:, below_all] = flat[:, :1]
    top, below = level_z[-1], level_z[-2]
    slope = (flat[:, -1] - flat[:, -2]) / (top - below)
    rise = 1.0 - np.exp(-(z_nodes[above] - top) / SHEAR_DAMPING_M)
    res[:, above] = flat[:, -1:] + (slope * SHEAR_DAMPING_M)[:, None] * rise[None, :]
    return res.reshape(*values.shape[:-1], len(z_nodes))


def generative_wind(wind_seed, start_h, duration_h, altitude_min_m, altitude_max_m, cache=None):
    """The weather situation ``wind_seed`` as a ``GridWind`` covering model time
    [start_h, start_h + duration_h] and altitudes [altitude_min_m, altitude_max_m] (the
    grid reaches a kilometre beyond both, on 250 m nodes)."""
    decoder = vae.load_decoder(cache)
    n_samples = max(1, int(math.ceil((duration_h + 1.0 - vae.TIME_H[-1]) / SAMPLE_STRIDE_H)) + 1)
    north, east = decoder.decode_ne(latents(wind_seed, n_samples))  # (S, 9, 10, 21, 21) each
    step_h = float(vae.TIME_H[1] - vae.TIME_H[0])
    per_sample = int(round(SAMPLE_STRIDE_H / step_h))  # nodes a sample contributes before the next starts
    overlap = len(vae.TIME_H) - per_sample
    n_t = per_sample * (n_samples - 1) + len(vae.TIME_H)
    fields = np.zeros((2, n_t, *north.shape[2:]))
    weight = np.zeros(n_t)
    fade = np.ones(len(vae.TIME_H))
    fade[:overlap] = np.linspace(0.0, 1.0, overlap + 2)[1:-1] if overlap else 1.0
    fade_out = fade[::-1]
    for k in range(n_samples):
        w = np.ones(len(vae.TIME_H))
        if k > 0:
            w = w * fade
        if k < n_samples - 1:
            w = w * fade_out
        sl = slice(k * per_sample, k * per_sample + len(vae.TIME_H))
        fields[0, sl] += w[:, None, None, None] * north[k]
        fields[1, sl] += w[:, None, None, None] * east[k]
        weight[sl] += w
    fields /= weight[None, :, None, None, None]
    level_z = level_altitudes_m()[::-1]  # ascending altitude: the top (lowest pressure) last
    z_lo = ALTITUDE_STEP_M * math.floor((altitude_min_m - 1000.0) / ALTITUDE_STEP_M)
    z_hi = ALTITUDE_STEP_M * math.ceil((altitude_max_m + 1000.0) / ALTITUDE_STEP_M)
    z_nodes = np.arange(z_lo, z_hi + 0.5 * ALTITUDE_STEP_M, ALTITUDE_STEP_M)
    by_level = np.moveaxis(fields[:, :, ::-1], 2, -1)  # (2, T, N, E, L ascending altitude)
    tab = _vertical(by_level, level_z, z_nodes)  # (2, T, N, E, Z)
    values = np.moveaxis(tab, [0, 4], [4, 1])  # (T, Z, N, E, 2)
    n_axis = (float(vae.NORTH_M[0]), float(vae.NORTH_M[1] - vae.NORTH_M[0]), len(vae.NORTH_M))
    e_axis = (float(vae.EAST_M[0]), float(vae.EAST_M[1] - vae.EAST_M[0]), len(vae.EAST_M))
    axes = GridAxes((float(start_h), step_h, n_t), (float(z_lo), ALTITUDE_STEP_M, len(z_nodes)), n_axis, e_axis)
    return GridWind(axes, values, f"generative (wind_seed {wind_seed})")

"""Weather: what the planner knows (forecasts) and what the aircraft flies in (truths).

As in the Balloon Learning Environment, one object holds both sides: the central
``forecast`` (the wind field of the scenario's ``[wind]`` section, issued at the mission
start) and, through the ``[forecast]`` error model, the ``truth`` the aircraft flies in,
truth = forecast + error. Without an error model the truth *is* the forecast.

- ``truth(seed)``: one draw of the error model around the central forecast, and the
  gravity waves of its vertical wind (``fields.gravity_waves``; the forecast has none);
  ``seed`` (the command line's ``--truth-seed``) picks it.
- ``ensemble(M)``: M independent draws of the same error model around the central
  forecast, a statistically consistent ensemble (the truth is one more independent draw);
  ``ensemble(1)`` is the central forecast itself, so one member is the nominal planner.
- ``forecast_issued(t_i, seed)`` / ``ensemble(M, t_i, seed)``: the forecast a later cycle
  issues at t_i for truth ``seed``: truth minus an error that starts small again at t_i and
  grows with lead time from t_i; and draws around it.

Every draw comes from its own ``numpy.random.SeedSequence`` stream, keyed by its role
(truth, member, later forecast), the weather situation and its index: members and truths
never share a stream, and a seed reproduces its field bit for bit.

Perturbed fields live on one uniform grid (``axes``) that holds the central forecast's own
nodes (so a member equals the forecast plus its error exactly at every node): the central
forecast's grid where it has one, refined to hourly nodes in time, else 250 m in altitude
over the altitude band +-1 km and 50 km over +-400 km around the station.
"""

import math
from dataclasses import astuple, dataclass, field, replace

import numpy as np

from .fields import GRID, GridAxes, GridWind, WindSet, gravity_waves, regrid
from .forecast_error import add_error

TRUTH, MEMBER, REISSUE, REISSUE_MEMBER, TRUTH_WAVES = 1, 2, 3, 4, 5  # roles of a draw's random stream
ENTROPY = 0x0A37E7  # the project's root entropy for forecast errors
TIME_STEP_H = 1.0
ALTITUDE_STEP_M = 250.0
HORIZONTAL_STEP_M = 50e3
HALF_WIDTH_M = 400e3
MARGIN_H = 1.0  # the grid reaches this far beyond the flight window [h]
BLOCK_NODES = 48  # time nodes built at a time: two days of hourly nodes
ISSUED_KEPT = 4  # issued forecasts kept for reuse


def planning_axes(base, start_h, end_h, altitude_min_m, altitude_max_m):
    """The grid that perturbed fields live on (see the module doc)."""
    t_lo, t_hi = start_h - MARGIN_H, end_h + MARGIN_H
    if base.kind == GRID:
        a = base.axes
        # time: the base's nodes refined to at most TIME_STEP_H, over the window
        dt = a[1] / max(1, math.ceil(a[1] / TIME_STEP_H - 1e-9)) if a[2] > 1 else TIME_STEP_H
        t0 = a[0] + dt * math.floor((t_lo - a[0]) / dt + 1e-9)
        nt = int(math.ceil((t_hi - t0) / dt - 1e-9)) + 1
        time_axis = (t0, dt, nt)
    else:
        time_axis = (t_lo, TIME_STEP_H, int(math.ceil((t_hi - t_lo) / TIME_STEP_H - 1e-9)) + 1)
    z_lo = ALTITUDE_STEP_M * math.floor((altitude_min_m - 1000.0) / ALTITUDE_STEP_M)
    z_hi = ALTITUDE_STEP_M * math.ceil((altitude_max_m + 1000.0) / ALTITUDE_STEP_M)
    if base.kind == GRID and base.axes[5] > 1:
        z_axis = tuple(base.axes[3:6])
    else:
        z_axis = (z_lo, ALTITUDE_STEP_M, int(round((z_hi - z_lo) / ALTITUDE_STEP_M)) + 1)
    n_h = int(round(2 * HALF_WIDTH_M / HORIZONTAL_STEP_M)) + 1
    lattice = (-HALF_WIDTH_M, HORIZONTAL_STEP_M, n_h)
    x_axis = tuple(base.axes[6:9]) if base.kind == GRID and base.axes[8] > 1 else lattice
    y_axis = tuple(base.axes[9:12]) if base.kind == GRID and base.axes[11] > 1 else lattice
    return GridAxes(time_axis, z_axis, x_axis, y_axis)


@dataclass(frozen=True, eq=False)
class Weather:
    """The forecast and the truths of one scenario (see the module doc)."""

    forecast: object  # WindField: the central forecast, issued at the mission start
    error_model: object  # LeadTimeError, or None for a truth that equals the forecast
    issued_h: float  # issue time of the central forecast (the mission start) [h]
    axes: GridAxes  # the grid of perturbed fields
    wind_seed: int = 0  # the weather situation (it keys the error draws too)
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def has_error(self):
        return self.error_model is not None

    def _rng(self, key):
        return np.random.default_rng(np.random.SeedSequence(ENTROPY, spawn_key=key))

    def _base(self, axes, times=slice(None)):
        """The central forecast at the nodes of ``axes``' time nodes ``times`` (float64, the
        float32 values of its table, as ``GridWind.sample`` of the whole grid has them)."""
        if isinstance(self.forecast, GridWind):  # a table: interpolated an axis at a time
            return regrid(self.forecast, axes, times).astype(np.float32).astype(np.float64)
        nodes = axes.nodes()
        t, z, x, y = np.meshgrid(nodes[0][times], *nodes[1:], indexing="ij")
        north, east = self.forecast.velocity_mps(x, y, z, t)
        return np.stack([north, east], axis=-1).astype(np.float32).astype(np.float64)

    def _compose(self, axes, key, issued_h, base, sign, name):
        """A field on ``axes``: ``base(times)`` plus ``sign`` x an error drawn with ``key``
        from issue time ``issued_h``, built a block of time nodes at a time (a long mission's
        grid never exists whole in float64; the values are those of one whole draw)."""
        out = np.empty((*axes.shape, 2), dtype=np.float32)
        add_error(out, base, sign, axes, self.error_model, issued_h, self._rng(key), BLOCK_NODES)
        return GridWind(axes, out, name)

    def window(self, start_h, end_h):
        """The grid's axes cut to the time nodes covering [start_h, end_h] (and MARGIN_H
        beyond), with the slice of the whole grid they are."""
        t0, dt, nt = self.axes.time_h
        a = max(0, min(nt - 1, int(math.floor((start_h - MARGIN_H - t0) / dt + 1e-9))))
        b = max(a + 1, min(nt, int(math.ceil((end_h + MARGIN_H - t0) / dt - 1e-9)) + 1))
        return GridAxes((t0 + a * dt, dt, b - a), *astuple(self.axes)[1:]), slice(a, b)

    def truth(self, seed=0):
        """The wind the aircraft flies in, for truth ``seed`` (the forecast without an error model)."""
        if not self.has_error:
            return self.forecast
        key = ("truth", seed)
        if key not in self._cache:
            draw = (TRUTH, self.wind_seed, int(seed))
            base = lambda times: self._base(self.axes, times)  # noqa: E731
            field = self._compose(self.axes, draw, self.issued_h, base, 1.0, f"truth {seed}")
            # the truth's vertical wind: gravity waves the forecast does not have (its mean is none)
            waves = gravity_waves(
                self._rng((TRUTH_WAVES, self.wind_seed, int(seed))), self.error_model.vertical_rms_mps
            )
            self._cache[key] = replace(field, vertical=waves)
        return self._cache[key]

    def truth_error(self, seed):
        """truth - forecast at the grid's nodes [m/s] (zeros without an error model)."""
        return self.truth(seed).grid.astype(np.float64) - self._base(self.axes)

    def forecast_issued(self, issued_h=None, truth_seed=0, horizon_h=None):
        """The central forecast issued at ``issued_h`` for truth ``truth_seed``: the
        mission's forecast at (or before) the mission start, later the truth minus a new
        error drawn from issue time ``issued_h``. With ``horizon_h`` it covers only the
        window from issue time to the horizon (the grid's nodes there): what a replanning
        step needs, whatever the mission's length. The last few are kept."""
        if not self.has_error or issued_h is None or issued_h <= self.issued_h:
            return self.forecast
        key = ("issued", float(issued_h), int(truth_seed), horizon_h)
        if key not in self._cache:
            axes, cut = self._issue_axes(issued_h, horizon_h)
            truth = self.truth(truth_seed).grid
            field = self._compose(
                axes, (REISSUE, self.wind_seed, int(truth_seed), _time_key(issued_h)), issued_h,
                lambda times: truth[cut][times], -1.0,
                f"forecast issued {issued_h:g} h (truth {truth_seed})",
            )  # fmt: skip
            self._remember(key, field)
        return self._cache[key]

    def _issue_axes(self, issued_h, horizon_h):
        if horizon_h is None:
            return self.axes, slice(None)
        return self.window(issued_h, issued_h + horizon_h)

    def _remember(self, key, field):
        """Keep ``field`` among the last ISSUED_KEPT issued forecasts (a long replanned flight
        issues thousands)."""
        issued = [k for k in self._cache if k[0] == "issued"]
        for old in issued[: max(0, len(issued) - ISSUED_KEPT + 1)]:
            del self._cache[old]
        self._cache[key] = field

    def ensemble(self, members, issued_h=None, truth_seed=0, horizon_h=None):
        """A ``WindSet`` of ``members`` forecasts: the central forecast for one member (or
        without an error model), else independent draws of the error model around it (over
        the window of ``horizon_h`` from a later issue time, as ``forecast_issued``)."""
        central = self.forecast_issued(issued_h, truth_seed, horizon_h)
        if members <= 1 or not self.has_error:
            return central.as_set()
        later = issued_h is not None and issued_h > self.issued_h
        start = issued_h if later else self.issued_h
        axes = central.grid_axes if later else self.axes
        grids = np.empty((members, *axes.shape, 2), dtype=np.float32)
        for m in range(members):
            key = (
                (REISSUE_MEMBER, self.wind_seed, int(truth_seed), _time_key(issued_h), m)
                if later
                else (MEMBER, self.wind_seed, m)
            )
            if later:
                base = lambda times, grid=central.grid: grid[times]  # noqa: E731
            else:
                base = lambda times: self._base(self.axes, times)  # noqa: E731
            grids[m] = self._compose(axes, key, start, base, 1.0, "member").grid
        return WindSet(GRID, np.zeros(1), axes.packed(), grids)


def _time_key(time_h):
    """An issue time as a whole number of seconds, for a random stream's key."""
    return int(round(time_h * 3600.0))

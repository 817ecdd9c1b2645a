"""Wind fields and their compiled evaluation.

A wind field gives the velocity of the air mass (the direction it blows *toward*) as
(north, east) components [m/s] at a position x north / y east [m], geometric altitude [m]
and time [h on the model's clock: hours after local solar midnight of day 0]. Every field
has a compiled evaluation, ``wind_velocity(kind, params, axes, grid, x, y, z, t)``, that the
swarm simulator calls per trajectory and step and the 6-DoF wrapper at its guidance rate,
and a vectorised ``velocity_mps`` for whole swarms or time series. There are two kinds:

- ``LINEAR_SHEAR``: the seed document's analytic field, from ``params``;
- ``GRID``: a table on a uniform 4-D grid (time, altitude, north, east), interpolated
  multilinearly, held constant beyond its ends. Every tabulated source (an operator's
  profile, ERA5, the generative model, any field with a forecast error added) becomes one
  such table, so the kernel reads one array per field and calls back into Python never.

``axes`` packs the grid's axes as [t0_h, dt_h, nt, z0_m, dz_m, nz, x0_m, dx_m, nx, y0_m,
dy_m, ny] and ``grid`` holds (nt, nz, nx, ny, 2) float32 values, (north, east) last. An
ensemble of fields on one grid is a ``WindSet``: the same kind, params and axes, and the
grids stacked on a leading member axis (M, nt, nz, nx, ny, 2).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

LINEAR_SHEAR, GRID = 0, 1  # kind codes
KIND_NAMES = {LINEAR_SHEAR: "linear-shear", GRID: "grid"}
NO_AXES = np.zeros(12)
NO_GRID = np.zeros((1, 1, 1, 1, 2), dtype=np.float32)


@njit(cache=True)
def _cell(value, origin, step, n):
    """(lower index, upper index, fraction) of ``value`` on a uniform axis; held at the ends."""
    if n < 2:
        return 0, 0, 0.0
    u = (value - origin) / step
    if u <= 0.0:
        return 0, 1, 0.0
    if u >= n - 1:
        return n - 2, n - 1, 1.0
    i = int(u)
    return i, i + 1, u - i


@njit(cache=True)
def grid_velocity(axes, grid, x_m, y_m, altitude_m, time_h):
    """(north, east) [m/s] of a uniform 4-D table, multilinear in time, altitude, north, east."""
    t0, t1, ft = _cell(time_h, axes[0], axes[1], int(axes[2]))
    z0, z1, fz = _cell(altitude_m, axes[3], axes[4], int(axes[5]))
    x0, x1, fx = _cell(x_m, axes[6], axes[7], int(axes[8]))
    y0, y1, fy = _cell(y_m, axes[9], axes[10], int(axes[11]))
    north = east = 0.0
    for a in range(2):
        it, wt = (t0, 1.0 - ft) if a == 0 else (t1, ft)
        for b in range(2):
            iz, wz = (z0, 1.0 - fz) if b == 0 else (z1, fz)
            for c in range(2):
                ix, wx = (x0, 1.0 - fx) if c == 0 else (x1, fx)
                w = wt * wz * wx
                row = grid[it, iz, ix]
                north += w * ((1.0 - fy) * row[y0, 0] + fy * row[y1, 0])
                east += w * ((1.0 - fy) * row[y0, 1] + fy * row[y1, 1])
    return north, east


@njit(cache=True)
def wind_velocity(kind, params, axes, grid, x_m, y_m, altitude_m, time_h):
    """(north, east) wind [m/s] of the field ``kind`` with packed ``params``, ``axes``, ``grid``."""
    if kind == LINEAR_SHEAR:
        # W(z, t) = W_base + W_amp sin(2 pi (t - t_phase) / T) + k_shear (z - z_ref)
        speed = (
            params[0]
            + params[1] * math.sin(2.0 * math.pi * (time_h - params[2]) / params[3])
            + params[4] * (altitude_m - params[5])
        )
        return speed * params[6], speed * params[7]
    if kind == GRID:
        return grid_velocity(axes, grid, x_m, y_m, altitude_m, time_h)
    return math.nan, math.nan


@njit(cache=True)
def _velocity_array(kind, params, axes, grid, x_m, y_m, altitude_m, time_h):
    north = np.empty(x_m.size)
    east = np.empty(x_m.size)
    for i in range(x_m.size):
        north[i], east[i] = wind_velocity(kind, params, axes, grid, x_m[i], y_m[i], altitude_m[i], time_h[i])
    return north, east


GRAVITY_WAVES = 6  # waves in a truth's vertical wind
GRAVITY_WAVE_PERIOD_MIN = (10.0, 60.0)  # [min]
GRAVITY_WAVE_LENGTH_KM = (20.0, 200.0)  # horizontal wavelengths [km]
GRAVITY_WAVE_VERTICAL_KM = (2.0, 6.0)  # vertical wavelengths [km]
# The vertical wind: a steady upward speed (row 0, column 0) and waves (rows 1..):
# (amplitude [m/s], frequency [rad/h], wavenumbers north, east, up [rad/m], phase [rad]).
NO_VERTICAL = np.zeros((1, 6))
VERTICAL_MAX_MPS = 2.0  # the largest steady vertical wind a scenario may set [m/s]


@njit(cache=True)
def vertical_wind(vertical, x_m, y_m, altitude_m, time_h):
    """Upward wind [m/s] of a packed vertical field: its steady part plus its waves,
    w = w0 + sum_k a_k cos(omega_k t + k_n x + k_e y + k_z z + phi_k)."""
    w = vertical[0, 0]
    for k in range(1, vertical.shape[0]):
        a = vertical[k]
        w += a[0] * math.cos(a[1] * time_h + a[2] * x_m + a[3] * y_m + a[4] * altitude_m + a[5])
    return w


def steady_vertical(upward_mps):
    """The packed vertical field of a steady upward wind [m/s] (negative: a downdraft)."""
    out = NO_VERTICAL.copy()
    out[0, 0] = float(upward_mps)
    return out


def gravity_waves(rng, rms_mps, count=GRAVITY_WAVES):
    """``count`` gravity waves of the lower stratosphere whose vertical winds add up to an rms
    of ``rms_mps``: periods log-uniform in GRAVITY_WAVE_PERIOD_MIN, horizontal wavelengths in
    GRAVITY_WAVE_LENGTH_KM toward a random azimuth, vertical wavelengths in
    GRAVITY_WAVE_VERTICAL_KM, random phases (the packed form of ``vertical_wind``).

    The range of periods and the rms are of the order measured from superpressure balloons
    in the lower stratosphere (Vincent & Hertzog 2014, Atmos. Meas. Tech. 7, 1043-1055;
    Podglajen et al. 2016, Geophys. Res. Lett. 43, 3543-3553: vertical-wind rms of 0.1-0.3 m/s,
    intrinsic periods from 10 min to hours); the spectrum's shape here is this project's choice."""
    out = np.zeros((count + 1, 6))
    if count == 0 or rms_mps == 0.0:
        return out[:1]
    lo, hi = GRAVITY_WAVE_PERIOD_MIN
    period_h = np.exp(rng.uniform(np.log(lo), np.log(hi), count)) / 60.0
    length_m = 1e3 * rng.uniform(*GRAVITY_WAVE_LENGTH_KM, count)
    vertical_m = 1e3 * rng.uniform(*GRAVITY_WAVE_VERTICAL_KM, count)
    azimuth = rng.uniform(0.0, 2.0 * math.pi, count)
    out[1:, 0] = rms_mps * math.sqrt(2.0 / count)  # the rms of a sum of cosines of one amplitude
    out[1:, 1] = 2.0 * math.pi / period_h
    out[1:, 2] = 2.0 * math.pi / length_m * np.cos(azimuth)
    out[1:, 3] = 2.0 * math.pi / length_m * np.sin(azimuth)
    out[1:, 4] = 2.0 * math.pi / vertical_m * rng.choice([-1.0, 1.0], count)
    out[1:, 5] = rng.uniform(0.0, 2.0 * math.pi, count)
    return out


class WindField:
    """Base of all wind fields: subclasses set ``kind``, ``params``, ``axes`` and ``grid``, and
    may set ``vertical`` (the packed vertical wind, ``vertical_wind``; none by default)."""

    kind: int
    params: np.ndarray
    axes: np.ndarray
    grid: np.ndarray
    vertical: np.ndarray = NO_VERTICAL

    def vertical_mps(self, x_m, y_m, altitude_m, time_h):
        """Upward wind [m/s]; the arguments broadcast against each other."""
        x, y, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x_m, y_m, altitude_m, time_h)))
        w = np.array([vertical_wind(self.vertical, *v) for v in zip(x.ravel(), y.ravel(), z.ravel(), t.ravel())])
        return float(w[0]) if x.ndim == 0 else w.reshape(x.shape)

    def velocity_mps(self, x_m, y_m, altitude_m, time_h):
        """(north, east) wind [m/s]; the arguments broadcast against each other."""
        x, y, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x_m, y_m, altitude_m, time_h)))
        north, east = _velocity_array(
            self.kind, self.params, self.axes, self.grid, x.ravel(), y.ravel(), z.ravel(), t.ravel()
        )
        if x.ndim == 0:
            return float(north[0]), float(east[0])
        return north.reshape(x.shape), east.reshape(x.shape)

    def as_set(self):
        """This field as an ensemble of one."""
        return WindSet(self.kind, self.params, self.axes, self.grid[None], self.vertical[None])


@dataclass(frozen=True)
class LinearShearWind(WindField):
    """The seed document's wind: uniform in x/y, diurnal in time, linear in altitude.

    W(z, t) = base + amplitude sin(2 pi (t - phase) / period) + shear (z - reference)
    blowing toward ``direction_rad`` (compass, 0 = toward north as in the seed).
    """

    base_mps: float
    amplitude_mps: float
    phase_h: float
    period_h: float
    shear_per_s: float  # dW/dz [(m/s) / m]
    reference_altitude_m: float
    direction_rad: float = 0.0
    vertical_mps_steady: float = 0.0  # a steady upward wind [m/s] (a downdraft < 0)
    kind: int = field(default=LINEAR_SHEAR, init=False)
    params: np.ndarray = field(init=False, repr=False, compare=False)
    axes: np.ndarray = field(default_factory=lambda: NO_AXES, init=False, repr=False, compare=False)
    grid: np.ndarray = field(default_factory=lambda: NO_GRID, init=False, repr=False, compare=False)
    vertical: np.ndarray = field(default_factory=lambda: NO_VERTICAL, init=False, repr=False, compare=False)

    def __post_init__(self):
        packed = [
            self.base_mps,
            self.amplitude_mps,
            self.phase_h,
            self.period_h,
            self.shear_per_s,
            self.reference_altitude_m,
            math.cos(self.direction_rad),
            math.sin(self.direction_rad),
        ]
        object.__setattr__(self, "params", np.array(packed, dtype=float))
        object.__setattr__(self, "vertical", steady_vertical(self.vertical_mps_steady))


@dataclass(frozen=True)
class GridAxes:
    """A uniform 4-D grid: origin, step and count per axis (time [h], altitude, north, east [m])."""

    time_h: tuple  # (origin, step, count)
    altitude_m: tuple
    north_m: tuple
    east_m: tuple

    def packed(self):
        return np.array([*self.time_h, *self.altitude_m, *self.north_m, *self.east_m], dtype=float)

    @property
    def shape(self):
        return tuple(int(a[2]) for a in (self.time_h, self.altitude_m, self.north_m, self.east_m))

    def nodes(self):
        """The node coordinates of each axis (time, altitude, north, east)."""
        return tuple(o + s * np.arange(int(n)) for o, s, n in (self.time_h, self.altitude_m, self.north_m, self.east_m))

    @staticmethod
    def spanning(time_h, altitude_m, north_m, east_m):
        """Axes with the given (start, stop, step) each; a step that does not divide the span
        is shortened so that both ends are nodes."""
        out = []
        for start, stop, step in (time_h, altitude_m, north_m, east_m):
            n = max(1, int(math.ceil((stop - start) / step - 1e-9))) + 1 if stop > start else 1
            out.append((float(start), float((stop - start) / (n - 1)) if n > 1 else float(step), n))
        return GridAxes(*out)


@dataclass(frozen=True, eq=False)
class GridWind(WindField):
    """A wind table on a uniform grid: ``values`` (nt, nz, nx, ny, 2) of (north, east) [m/s]."""

    grid_axes: GridAxes
    values: np.ndarray
    name: str = "grid"
    vertical: np.ndarray = field(default_factory=lambda: NO_VERTICAL, repr=False)  # see ``vertical_wind``
    kind: int = field(default=GRID, init=False)
    params: np.ndarray = field(default_factory=lambda: np.zeros(1), init=False, repr=False)
    axes: np.ndarray = field(init=False, repr=False)
    grid: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        values = np.ascontiguousarray(self.values, dtype=np.float32)
        if values.shape != (*self.grid_axes.shape, 2):
            raise ValueError(f"values have shape {values.shape}, the axes need {(*self.grid_axes.shape, 2)}")
        object.__setattr__(self, "grid", values)
        object.__setattr__(self, "axes", self.grid_axes.packed())

    @staticmethod
    def sample(source, grid_axes, name=None):
        """``source`` (any field with ``velocity_mps``) tabulated at the nodes of ``grid_axes``."""
        t, z, x, y = np.meshgrid(*grid_axes.nodes(), indexing="ij")
        north, east = source.velocity_mps(x, y, z, t)
        return GridWind(grid_axes, np.stack([north, east], axis=-1), name or getattr(source, "name", "grid"))


def axis_cells(values, origin, step, n):
    """``_cell`` of every value: (lower indices, upper indices, fractions); held at the ends."""
    n = int(n)
    if n < 2:
        zero = np.zeros(len(values), dtype=int)
        return zero, zero, np.zeros(len(values))
    u = (np.asarray(values, dtype=float) - origin) / step
    low = np.clip(np.floor(u), 0, n - 2).astype(int)
    return low, low + 1, np.clip(u - low, 0.0, 1.0)


def regrid(wind, grid_axes, times=slice(None)):
    """(north, east) of the table ``wind`` (a GridWind) at the nodes of ``grid_axes`` (its time
    nodes ``times``): (nt', nz, nx, ny, 2) float64. The multilinear lookup of
    ``grid_velocity``, held at the ends, applied one axis at a time (east first, as its
    innermost blend), not node by node; where the nodes are the table's own the values are
    its own, to the bit."""
    nodes = grid_axes.nodes()
    nodes = (nodes[0][times], *nodes[1:])
    src = (wind.grid_axes.time_h, wind.grid_axes.altitude_m, wind.grid_axes.north_m, wind.grid_axes.east_m)
    cells = [axis_cells(n, *a) for n, a in zip(nodes, src)]
    first = int(min(cells[0][0].min(), cells[0][1].min()))
    out = wind.grid[first : int(max(cells[0][0].max(), cells[0][1].max())) + 1].astype(np.float64)  # times needed
    cells[0] = (cells[0][0] - first, cells[0][1] - first, cells[0][2])
    for axis in (3, 2, 1, 0):
        own = src[axis][0] + src[axis][1] * np.arange(int(src[axis][2]))
        if axis > 0 and len(nodes[axis]) == len(own) and np.array_equal(nodes[axis], own):
            continue  # the table's own nodes: its own values
        low, high, frac = cells[axis]
        shape = [1] * out.ndim
        shape[axis] = len(low)
        frac = frac.reshape(shape)
        out = (1.0 - frac) * np.take(out, low, axis) + frac * np.take(out, high, axis)
    return out


@dataclass(frozen=True, eq=False)
class WindSet:
    """M wind fields of one kind on one grid, for the swarm kernel (trajectories P x M)."""

    kind: int
    params: np.ndarray
    axes: np.ndarray
    grids: np.ndarray  # (M, nt, nz, nx, ny, 2) float32
    verticals: np.ndarray = None  # (M, K + 1, 6) the members' vertical winds (none by default)

    def __post_init__(self):
        if self.verticals is None:
            object.__setattr__(self, "verticals", np.zeros((self.grids.shape[0], *NO_VERTICAL.shape)))

    @property
    def size(self):
        return self.grids.shape[0]

    @staticmethod
    def stack(fields):
        """One set of ``fields`` that share their kind, parameters and axes."""
        first = fields[0]
        for f in fields[1:]:
            if (
                f.kind != first.kind
                or not np.array_equal(f.params, first.params)
                or not np.array_equal(f.axes, first.axes)
            ):
                raise ValueError("fields of a set must share their kind, parameters and grid axes")
        waves = max(f.vertical.shape[0] for f in fields)
        verticals = np.zeros((len(fields), waves, NO_VERTICAL.shape[1]))
        for i, f in enumerate(fields):  # zero rows are waves of no amplitude
            verticals[i, : f.vertical.shape[0]] = f.vertical
        grids = np.ascontiguousarray(np.stack([f.grid for f in fields]))
        return WindSet(first.kind, first.params, first.axes, grids, verticals)

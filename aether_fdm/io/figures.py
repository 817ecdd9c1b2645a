"""Figures of a planned and flown mission: convergence and schedule, energy, trajectory, statistics.

Pure plotting at the edge of the package: every function takes results (Scenario,
PlanResult or Schedule, Trajectory, metrics dict) and returns a ``matplotlib.figure.Figure``
built without pyplot, so it works headless and in threads; ``save_figure(fig, path)`` writes
it. On screen: hours from local midnight, km for distances and altitudes, degrees for angles,
kW and kWh, SoC in %. The frame is x north, y east: maps put east on the horizontal axis and
north on the vertical one.

Drawing is most of a figure's cost, so the figures are built to be drawn once: each is laid
out at build time on a grid placed in inches (margins sized for the widest tick labels these
panels carry), not by a layout engine that measures every label again on each draw; titles
sit at a fixed height, not one found by measuring the tick labels; and ``save_figure``
draws with Agg once and stores the opaque image as RGB PNG with fast compression.
"""

import functools
import gc
import math
import os
import sys

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, MultipleLocator
from PIL import Image, PngImagePlugin

from ..evaluation.metrics import compute_metrics
from ..evaluation.truths import distribution
from ..physics.angles import compass_deg

DPI = 110  # the resolution the figures are laid out for and saved at
PNG_COMPRESS_LEVEL = 1  # zlib level: files as small as savefig's (RGBA, level 6) in about 60 % of the time
PAD_IN = 3 / 72  # the suptitle's distance from the top edge [in]
MAX_3D_POINTS = 1500  # a 3-D line is drawn slowly; decimate to this many vertices
INSET_FRACTION = 0.2  # a map whose tracks span less than this fraction of the circle's diameter gets an inset
OK_COLOR, FAIL_COLOR = "#2e8b57", "#c62828"
LIMIT_COLOR = "#d62728"
SOLAR_COLOR, OUT_COLOR, NET_COLOR, CURTAILED_COLOR = "#e0a800", "#d62728", "#2ca02c", "#7f7f7f"
PATH_COLOR, START_COLOR, END_COLOR = "#1f77b4", "#2ca02c", "#ff7f0e"


# ---------------------------------------------------------------------------- helpers


def _gc_paused(fn):
    """Run ``fn`` with Python's cyclic garbage collector paused.

    A figure allocates some 10^5 short-lived artists, paths and transforms; the collections
    they trigger each scan every tracked object of the process (numba's and matplotlib's
    included) and took about 15 % of the drawing time. What the figure leaves behind is
    collected by the first collection after it.
    """

    @functools.wraps(fn)
    def paused(*args, **kwargs):
        if not gc.isenabled():  # nested call, or the caller paused it
            return fn(*args, **kwargs)
        gc.disable()
        try:
            return fn(*args, **kwargs)
        finally:
            gc.enable()

    return paused


@_gc_paused
def save_figure(fig, path):
    """Write ``fig`` as a PNG at its own resolution (``DPI``), drawn once by Agg.

    The figures are opaque, so the image is stored as RGB (an alpha channel of 255s only
    costs time to compress); the file carries the dpi and matplotlib's Software tag as
    ``Figure.savefig`` writes them.
    """
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    buffer = np.asarray(canvas.buffer_rgba())  # (height, width, 4), top row first
    rgba = Image.frombuffer("RGBA", buffer.shape[1::-1], buffer, "raw", "RGBA", 0, 1)
    info = PngImagePlugin.PngInfo()
    info.add_text("Software", f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/")
    rgba.convert("RGB").save(
        path, format="png", dpi=(fig.dpi, fig.dpi), compress_level=PNG_COMPRESS_LEVEL, pnginfo=info
    )


def save_figures(figs, path_of, meanwhile=None):
    """Write the figures {name: figure, or a function that builds it} to ``path_of(name)``,
    on two cores where the machine has them: a forked child builds and draws every other
    figure while this process runs ``meanwhile()`` (the command's other outputs) and builds
    and draws the rest (Agg draws in Python and holds the GIL, so threads would not help).
    The child exits without running any cleanup of this process; if it fails, this process
    draws its figures too. Same files as ``save_figure`` one by one."""

    def save(name):
        fig = figs[name]
        save_figure(fig() if callable(fig) else fig, path_of(name))

    names = list(figs)
    if len(names) < 2 or not _can_fork():
        if meanwhile is not None:
            meanwhile()
        for name in names:
            save(name)
        return
    theirs, ours = names[0::2], names[1::2]
    pid = os.fork()
    if pid == 0:  # the child: draw its share, then leave at once
        status = 1
        try:
            for name in theirs:
                save(name)
            status = 0
        finally:
            os._exit(status)
    try:
        if meanwhile is not None:
            meanwhile()
        for name in ours:
            save(name)
    finally:
        _, status = os.waitpid(pid, 0)
    if status != 0:
        for name in theirs:
            save(name)


def _can_fork():
    """Whether figures may be drawn in a forked child: POSIX with fork, not macOS (whose
    system libraries are not fork-safe), more than one core, not turned off by
    AETHER_SERIAL_FIGURES=1."""
    return (
        hasattr(os, "fork")
        and sys.platform != "darwin"
        and (os.cpu_count() or 1) > 1
        and os.environ.get("AETHER_SERIAL_FIGURES") != "1"
    )


def _gridspec(fig, nrows, ncols, left, right, top, bottom, wgap=0.0, hgap=0.0, **ratios):
    """A GridSpec placed in inches: margins from the figure's edges and gaps between cells [in].

    Margins hold tick labels, axis labels and titles; gaps hold them for the inner cells.
    """
    width_in, height_in = fig.get_size_inches()
    cell_w = (width_in - left - right - (ncols - 1) * wgap) / ncols  # GridSpec's gaps are in mean cells
    cell_h = (height_in - top - bottom - (nrows - 1) * hgap) / nrows
    return fig.add_gridspec(
        nrows,
        ncols,
        left=left / width_in,
        right=1 - right / width_in,
        top=1 - top / height_in,
        bottom=bottom / height_in,
        wspace=wgap / cell_w,
        hspace=hgap / cell_h,
        **ratios,
    )


def _set_title(ax, text, **kw):
    """Axes title at the usual height above the frame; given explicitly, matplotlib does not
    measure the y tick labels of every titled panel on each draw to place it."""
    ax.set_title(text, y=1.0, **kw)
    ax.title.set_y(1.0)  # Axes3D.set_title lowers its title to 0.92 (placed automatically, it went back to 1)


def _grid(ax, y_ticks=5):
    """Light grid and at most ``y_ticks`` y ticks (tick labels are most of the drawing time)."""
    ax.grid(alpha=0.3)
    ax.yaxis.set_major_locator(MaxNLocator(y_ticks))


def _time_axis(ax, time_h, label=True):
    """Hours on the x axis over the flown span, a tick every 3 h (coarser for long flights)."""
    t0, t1 = float(time_h[0]), float(time_h[-1])
    step = next((s for s in (0.25, 0.5, 1, 2, 3, 6, 12, 24, 48, 96) if (t1 - t0) / s <= 8), 168)
    ax.set_xlim(t0, t1)
    ax.xaxis.set_major_locator(MultipleLocator(step))
    if label:
        ax.set_xlabel("Time [h from local midnight]")


def _fit_to_data(ax, values, limits, axis="y"):
    """Scale one axis to the data and to the limits near it, and mark every limit.

    ``limits`` are (value, label) pairs. A limit within one data span of the data is a dashed
    line, labelled where it is drawn; a farther one (the 50 km radius of a 2 km loiter) is
    named by an arrow at the edge of the axes, so the data stays readable.
    """
    lo, hi = float(np.min(values)), float(np.max(values))
    near = [v for v, _ in limits if lo - (hi - lo) <= v <= hi + (hi - lo)]
    v_min, v_max = min([lo, *near]), max([hi, *near])
    pad = 0.05 * (v_max - v_min) or 0.05 * abs(v_max) or 1.0
    (ax.set_xlim if axis == "x" else ax.set_ylim)(v_min - pad, v_max + pad)
    style = dict(color=LIMIT_COLOR, fontsize=8.5, textcoords="offset points")
    for v, text in limits:
        if v in near and axis == "x":
            ax.axvline(v, color=LIMIT_COLOR, ls="--", lw=1.3)
            right_half = v > (v_min + v_max) / 2
            ax.annotate(
                text,
                (v, 1),
                xycoords=("data", "axes fraction"),
                xytext=(-3 if right_half else 3, -3),
                ha="right" if right_half else "left",
                va="top",
                **style,
            )
        elif v in near:
            ax.axhline(v, color=LIMIT_COLOR, ls="--", lw=1.3)
            ax.annotate(
                text, (1, v), xycoords=("axes fraction", "data"), xytext=(-3, 2), ha="right", va="bottom", **style
            )
        elif axis == "x":  # off-scale: an arrow at the side where the limit lies
            ax.annotate(
                f"{text} \u2192" if v > hi else f"\u2190 {text}",
                (1 if v > hi else 0, 1),
                xycoords="axes fraction",
                xytext=(-4 if v > hi else 4, -4),
                ha="right" if v > hi else "left",
                va="top",
                **style,
            )
        else:
            ax.annotate(
                f"{text} \u2191" if v > hi else f"{text} \u2193",
                (1, 1 if v > hi else 0),
                xycoords="axes fraction",
                xytext=(-4, -4 if v > hi else 4),
                ha="right",
                va="top" if v > hi else "bottom",
                **style,
            )


def _decimate(n_rows, max_points):
    """Row indices, at most about ``max_points`` of them, always keeping the first and last."""
    step = max(1, math.ceil(n_rows / max_points))
    return np.unique(np.r_[np.arange(0, n_rows, step), n_rows - 1])


def _cumulative_kwh(power_w, traj):
    """Energy [kWh] integrated up to each row (left Riemann sums, as the simulator integrates)."""
    steps = np.asarray(power_w[: traj.n_steps]) * traj.dt_s / 3.6e6
    return np.concatenate([[0.0], np.cumsum(steps)])


def _title(fig, scenario, what, traj=None):
    """Figure title: scenario, content and, for a flight, its length and guidance mode."""
    loop = "closed loop" if traj is not None and traj.closed_loop else "open loop"
    extra = f" ({traj.n_steps * traj.dt_s / 3600:g} h, {loop})" if traj is not None else ""
    fig.suptitle(f"{scenario.name}: {what}{extra}", y=1 - PAD_IN / fig.get_figheight(), fontsize=13, weight="bold")


# ---------------------------------------------------------------------------- figure 1


def _convergence_panel(ax, plan):
    """Best cost per iteration on a log axis: PSO, then refinement; the swarm mean faintly."""
    it = np.arange(len(plan.history))
    pso = np.array(plan.phase) == "pso"
    last_pso = int(np.flatnonzero(pso)[-1])
    ax.plot(it[pso], plan.mean_history[pso], color=PATH_COLOR, alpha=0.3, lw=1, label="PSO swarm mean")
    ax.plot(it[pso], plan.history[pso], color=PATH_COLOR, lw=2, label="PSO best")
    if not pso.all():  # refinement continues from the PSO's best
        ax.plot(it[last_pso:], plan.history[last_pso:], color="#9467bd", lw=2, label="compass refinement")
        ax.axvline(last_pso, color="0.5", ls=":", lw=1)
    ax.set_yscale("log")
    ax.set_xlim(0, max(1, it[-1]))
    ax.set_xlabel("Iteration (PSO, then refinement rounds)")
    ax.set_ylabel("Cost J [-] (log scale)")
    _set_title(ax, f"Convergence: J = {plan.fun:.4g} after {plan.nfev} evaluations ({plan.wall_s:.1f} s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)


def _pattern_panels(axes, scenario, schedule, what, edges):
    """A format-2 schedule: airspeed (and toward the sun), target altitude (the gravity
    rule's segments shaded) and the pattern's radius per segment."""
    from ..planning.guidance import K_AIRSPEED_TOWARD, K_HALF_LENGTH, K_RADIUS

    b, st = scenario.bounds, scenario.station
    rows = schedule.rows
    toward = np.where(rows[:, K_AIRSPEED_TOWARD] > 0, rows[:, K_AIRSPEED_TOWARD], np.nan)
    reach_km = (rows[:, K_RADIUS] + rows[:, K_HALF_LENGTH]) / 1000.0
    gravity = np.isnan(schedule.altitude_m)
    panels = [
        (schedule.airspeed_mps, "Airspeed [m/s]", [b.airspeed_min_mps, b.airspeed_max_mps]),
        (schedule.altitude_m / 1000.0, "Target altitude [km]", [st.altitude_min_m / 1e3, st.altitude_max_m / 1e3]),
        (reach_km, "Pattern reach [km]", []),
    ]
    for ax, (values, label, bounds) in zip(axes, panels):
        for v in bounds:
            ax.axhline(v, color=LIMIT_COLOR, ls="--", lw=1.2)
        ax.stairs(values, edges, color=PATH_COLOR, lw=2.2, baseline=None, zorder=3)
        ax.set_ylabel(label)
        _grid(ax)
        _time_axis(ax, edges, label=ax is axes[-1])
    if np.any(np.isfinite(toward)):
        axes[0].stairs(toward, edges, color="#ff7f0e", lw=1.6, baseline=None, zorder=3, label="toward the sun")
        axes[0].legend(loc="upper right", fontsize=9)
    for k in np.flatnonzero(gravity):
        axes[1].axvspan(edges[k], edges[k + 1], color="#2ca02c", alpha=0.15, lw=0)
    if gravity.any():
        axes[1].text(0.01, 0.9, "shaded: the gravity rule", transform=axes[1].transAxes, fontsize=9)
    axes[1].set_ylim(st.altitude_min_m / 1000.0 - 0.3, st.altitude_max_m / 1000.0 + 0.3)
    axes[2].set_ylim(0, max(1.0, 1.2 * float(np.nanmax(reach_km))))
    hours = schedule.segment_hours  # as the file writes them (segments with hours: several grid cells each)
    span = f"{hours[0]:g} h" if np.all(hours == hours[0]) else f"{hours.min():g}-{hours.max():g} h"
    _set_title(axes[0], f"{what}: {len(hours)} segments of {span} (dashed: bounds)")


def _schedule_panels(axes, scenario, schedule, what):
    """Airspeed, heading and pitch per segment as steps over the time of day, with bounds
    (a format-2 schedule: ``_pattern_panels``)."""
    b = scenario.bounds
    edges = scenario.mission.start_time_h + np.arange(schedule.n_segments + 1) * schedule.segment_h
    if hasattr(schedule, "rows"):
        return _pattern_panels(axes, scenario, schedule, what, edges)
    panels = [
        (schedule.airspeed_mps, "Airspeed [m/s]", [b.airspeed_min_mps, b.airspeed_max_mps]),
        (compass_deg(schedule.heading_rad), "Heading [deg]", []),
        (np.degrees(schedule.pitch_rad), "Pitch [deg]", [math.degrees(b.pitch_min_rad), math.degrees(b.pitch_max_rad)]),
    ]
    for ax, (values, label, bounds) in zip(axes, panels):
        for v in bounds:
            ax.axhline(v, color=LIMIT_COLOR, ls="--", lw=1.2)
        ax.stairs(values, edges, color=PATH_COLOR, lw=2.2, baseline=None, zorder=3)  # above a bound it sits on
        ax.set_ylabel(label)
        _grid(ax)
        _time_axis(ax, edges, label=ax is axes[-1])
    _set_title(axes[0], f"{what}: {schedule.n_segments} segments of {schedule.segment_h:g} h (dashed: bounds)")
    axes[1].set_ylim(-15, 375)  # north (0 or 360 deg) clear of the frame
    axes[1].yaxis.set_major_locator(MultipleLocator(90))
    pad = 0.1 * (b.pitch_max_rad - b.pitch_min_rad) or math.radians(1)
    axes[2].set_ylim(math.degrees(b.pitch_min_rad - pad), math.degrees(b.pitch_max_rad + pad))


def _indicator_panel(ax, scenario, metrics):
    """Pass/fail of the three mission constraints and the key metrics, as a text block.

    Placed in points from the panel's left edge and centred vertically, so it reads the same
    in any panel size; the pass/fail labels carry the gid ``indicator-<metric key>``.
    """
    m, st = metrics, scenario.station
    r_km = st.radius_m / 1000.0
    checks = [
        ("Battery", "battery_ok", f"min SoC {m['min_soc_pct']:.1f} % vs floor {100 * scenario.battery.min_soc:g} %"),
        (
            "Altitude",
            "altitude_ok",
            f"{m['altitude_violation_s'] / 60:.0f} min outside "
            f"{st.altitude_min_m / 1000:g}-{st.altitude_max_m / 1000:g} km",
        ),
        ("Station-keeping", "station_ok", f"max {m['max_distance_km']:.1f} km vs radius {r_km:g} km"),
    ]
    station = [
        ("Avg distance", f"{m['avg_distance_km']:.2f} km"),
        ("Max distance", f"{m['max_distance_km']:.2f} km"),
        (f"Time within {r_km:g} km (TWR{r_km:g})", f"{m['time_in_station_pct']:.1f} %"),
        ("Altitude range", f"{m['altitude_min_m'] / 1000:.2f}-{m['altitude_max_m'] / 1000:.2f} km"),
        (f"Stall time (CL > {scenario.airframe.cl_max:g})", f"{m['stall_time_pct']:.1f} %"),
    ]
    energy = [
        ("Min SoC", f"{m['min_soc_pct']:.1f} % at {m['min_soc_time_h']:.1f} h"),
        ("Final SoC", f"{m['final_soc_pct']:.1f} %"),
        ("Energy ledger error", f"{m['energy_ledger_error_pct']:.1e} %"),
        ("Cost J", f"{m['cost']:.4g}"),
    ]
    top = (96 + 14.5 * len(station)) / 2  # half the block's height [pt]

    def put(x_pt, y_pt, text, **kw):  # y_pt: points below the block's top
        ax.annotate(
            text,
            (0, 0.5),
            xytext=(x_pt, top - y_pt),
            xycoords="axes fraction",
            textcoords="offset points",
            va="top",
            **kw,
        )

    ax.axis("off")
    put(0, 0, "Mission success indicators", fontsize=12, weight="bold")
    for i, (name, key, detail) in enumerate(checks):
        ok = bool(m[key])
        y = 26 + 22 * i
        put(0, y, name, fontsize=11.5, weight="bold")
        put(
            150,
            y,
            "OK" if ok else "FAIL",
            gid=f"indicator-{key}",
            fontsize=11,
            weight="bold",
            color="white",
            ha="center",
            bbox=dict(boxstyle="round,pad=0.25", facecolor=OK_COLOR if ok else FAIL_COLOR, edgecolor="none"),
        )
        put(185, y + 1, detail, fontsize=9.5)
    for x, rows in ((0, station), (255, energy)):
        width = max(len(name) for name, _ in rows) + 2
        text = "\n".join(f"{name:<{width}}{value}" for name, value in rows)
        put(x, 96, text, family="monospace", fontsize=9.5, linespacing=1.5)


@_gc_paused
def plot_convergence(scenario, metrics, plan=None, schedule=None):
    """Figure 1: convergence of the search, the optimised schedule and the mission indicators.

    With ``plan`` (a PlanResult) its schedule is shown and its convergence plotted; without
    one, pass ``schedule`` and the figure shows the schedule and indicators only.
    ``metrics`` is ``compute_metrics`` of the flown schedule.
    """
    if plan is None and schedule is None:
        raise ValueError("plot_convergence needs a plan or a schedule")
    schedule = plan.schedule if plan is not None else schedule
    fig = Figure(figsize=(14, 8.5 if plan is not None else 6.5), dpi=DPI)
    # two columns laid out independently: the schedule on the right, the rest on the left
    right = _gridspec(fig, 3, 1, left=8.04, right=0.13, top=0.52, bottom=0.47, hgap=0.33)
    axes = [fig.add_subplot(right[0])]
    axes += [fig.add_subplot(right[i], sharex=axes[0]) for i in (1, 2)]
    _schedule_panels(axes, scenario, schedule, "Optimised schedule" if plan is not None else "Schedule")
    if plan is not None:
        left = _gridspec(fig, 2, 1, left=0.64, right=7.87, top=0.52, bottom=0.06, hgap=0.55, height_ratios=(2.1, 1))
        _convergence_panel(fig.add_subplot(left[0]), plan)
        _indicator_panel(fig.add_subplot(left[1]), scenario, metrics)
        _title(fig, scenario, f"optimisation and control schedule, seed {plan.seed}")
    else:
        left = _gridspec(fig, 1, 1, left=0.04, right=6.68, top=0.31, bottom=0.04)
        _indicator_panel(fig.add_subplot(left[0]), scenario, metrics)
        _title(fig, scenario, "control schedule and mission indicators")
    return fig


# ---------------------------------------------------------------------------- figure 2


@_gc_paused
def plot_energy(scenario, traj, metrics=None):
    """Figure 2: powers [kW], cumulative energies [kWh] and SoC [%] over the flight.

    Net power is solar minus power out (before curtailment); the SoC is shaded green where
    it is positive (charging, or full) and red where negative (discharging).
    """
    if metrics is None:
        metrics = compute_metrics(scenario, traj)
    t, n = traj.time_h, traj.n_steps
    net_kw = (traj.solar_w - traj.out_w) / 1000.0
    fig = Figure(figsize=(11, 9), dpi=DPI)
    grid = _gridspec(fig, 3, 1, left=0.66, right=0.2, top=0.52, bottom=0.47, hgap=0.35)
    power, energy, soc = grid.subplots(sharex=True)

    power.plot(t, traj.solar_w / 1000, color=SOLAR_COLOR, lw=2, label="solar in")
    power.plot(t, traj.out_w / 1000, color=OUT_COLOR, lw=1.5, label="power out (propulsion + avionics)")
    power.plot(t, net_kw, color=NET_COLOR, lw=1.5, label="net (solar - out)")
    power.axhline(0, color="k", lw=0.8)
    power.set_ylabel("Power [kW]")
    _set_title(
        power,
        f"Power balance: peak solar {traj.solar_w.max() / 1000:.1f} kW, "
        f"mean power out {np.mean(traj.out_w[:n]) / 1000:.2f} kW",
    )
    power.legend(loc="upper left", fontsize=9)

    flows = [
        ("solar in", traj.solar_w, SOLAR_COLOR),
        ("consumed", traj.out_w, OUT_COLOR),
        ("curtailed (battery full)", traj.curtailed_w, CURTAILED_COLOR),
    ]
    for name, p_w, color in flows:
        e = _cumulative_kwh(p_w, traj)
        energy.plot(t, e, color=color, lw=2, label=f"{name}: {e[-1]:.1f} kWh")
    energy.set_ylabel("Cumulative energy [kWh]")
    _set_title(
        energy,
        f"Cumulative energy: stored {metrics['stored_energy_change_kwh']:+.1f} kWh, "
        f"ledger error {metrics['energy_ledger_error_pct']:.1e} %",
    )
    energy.legend(loc="upper left", fontsize=9)

    soc_pct = 100.0 * traj.soc
    floor_pct = 100.0 * scenario.battery.min_soc
    # Row k's power acts over [t_k, t_k+1): a run of rows i..j is shaded from t_i to t_j+1.
    for sign, color, name in ((1, NET_COLOR, "charging (net > 0)"), (-1, OUT_COLOR, "discharging (net < 0)")):
        on = sign * net_kw[:n] > 0
        soc.fill_between(
            t, 0, 100, where=np.r_[on, False] | np.r_[False, on], step="post", color=color, alpha=0.15, lw=0, label=name
        )
    soc.plot(t, soc_pct, color="k", lw=1.8, label="state of charge")
    soc.axhline(floor_pct, color=LIMIT_COLOR, ls="--", lw=1.3, label=f"SoC floor {floor_pct:g} %")
    i_min = int(np.argmin(soc_pct))
    soc.plot(t[i_min], soc_pct[i_min], "v", color=LIMIT_COLOR, ms=8)
    soc.set_ylim(0, 105)
    soc.set_ylabel("State of charge [%]")
    _set_title(
        soc,
        f"Battery ({scenario.battery.capacity_wh / 1000:g} kWh): min SoC {metrics['min_soc_pct']:.1f} % "
        f"at {metrics['min_soc_time_h']:.1f} h, final {metrics['final_soc_pct']:.1f} %",
    )
    soc.legend(loc="lower right", fontsize=8.5, ncol=2)
    for ax in (power, energy, soc):
        _grid(ax)
        _time_axis(ax, t, label=ax is soc)
    _title(fig, scenario, "energy", traj)
    return fig


# ---------------------------------------------------------------------------- figure 3


def _track_inset(ax, tracks, radius_km, bounds=(0.57, 0.04, 0.41, 0.41)):
    """When the tracks span less than INSET_FRACTION of the station circle's diameter (the
    seed plan's 2 km in a 100 km circle is a dot), draw them again at their own scale in an
    inset of ``ax`` (axes fraction ``bounds``), with the zoomed box marked on the map.

    ``tracks``: (east_km, north_km, plot keyword arguments) for each line."""
    east = np.concatenate([t[0] for t in tracks])
    north = np.concatenate([t[1] for t in tracks])
    span = max(np.ptp(east), np.ptp(north))
    if not np.isfinite(span) or span >= INSET_FRACTION * 2.0 * radius_km:
        return None
    half = 0.6 * max(span, 1e-3)  # the tracks with a margin, one scale on both axes
    mid_e, mid_n = (east.min() + east.max()) / 2, (north.min() + north.max()) / 2
    ins = ax.inset_axes(bounds)
    for e, n, kw in tracks:
        ins.plot(e, n, **{k: v for k, v in kw.items() if k != "label"})
    if abs(mid_e) < half and abs(mid_n) < half:
        ins.plot(0, 0, "+", color="k", ms=8)
    ins.set_xlim(mid_e - half, mid_e + half)
    ins.set_ylim(mid_n - half, mid_n + half)
    ins.set_aspect("equal", adjustable="box")
    ins.tick_params(labelsize=7)
    for axis in (ins.xaxis, ins.yaxis):
        axis.set_major_locator(MaxNLocator(4))
    ins.set_title(f"the track, {2 * half:.3g} km across", fontsize=8)
    _grid(ins)
    ax.indicate_inset_zoom(ins, edgecolor="0.35")
    return ins


def _station_circle(ax, radius_km):
    a = np.linspace(0.0, 2 * math.pi, 361)
    ax.plot(
        radius_km * np.sin(a),
        radius_km * np.cos(a),
        color=LIMIT_COLOR,
        ls="--",
        lw=1.5,
        label=f"station radius {radius_km:g} km",
    )


@_gc_paused
def plot_trajectory(scenario, traj, metrics=None):
    """Figure 3: 3-D path, top-down view in the station circle, altitude and distance vs time.

    The 3-D view is scaled to the path (decimated for speed); the top-down view always holds
    the station circle, however far the path drifts.
    """
    if metrics is None:
        metrics = compute_metrics(scenario, traj)
    st = scenario.station
    t = traj.time_h
    east, north, alt = traj.y_m / 1000, traj.x_m / 1000, traj.altitude_m / 1000
    fig = Figure(figsize=(13, 10), dpi=DPI)
    grid = _gridspec(fig, 2, 2, left=0.83, right=0.2, top=0.52, bottom=0.47, wgap=0.82, hgap=1.01)

    ax3 = fig.add_subplot(grid[0, 0], projection="3d")
    half = max(np.ptp(east), np.ptp(north), 1e-3) / 2  # one horizontal scale: the path's true shape
    for set_lim, v in ((ax3.set_xlim, east), (ax3.set_ylim, north)):
        mid = (v.min() + v.max()) / 2
        set_lim(mid - half, mid + half)
    k = _decimate(len(t), MAX_3D_POINTS)
    ax3.plot(east[k], north[k], alt[k], color=PATH_COLOR, lw=1.2)
    ax3.scatter([east[0]], [north[0]], [alt[0]], color=START_COLOR, s=50, depthshade=False)
    ax3.scatter([east[-1]], [north[-1]], [alt[-1]], color=END_COLOR, s=50, marker="s", depthshade=False)
    ax3.set_xlabel("East [km]")
    ax3.set_ylabel("North [km]")
    ax3.set_zlabel("Altitude [km]")
    _set_title(ax3, "3-D path (scaled to the path)")
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        axis.set_major_locator(MaxNLocator(4))

    top = fig.add_subplot(grid[0, 1])
    _station_circle(top, st.radius_m / 1000)
    top.plot(east, north, color=PATH_COLOR, lw=1.2, label="path")
    top.plot(east[0], north[0], "o", color=START_COLOR, ms=9, label="start")
    top.plot(east[-1], north[-1], "s", color=END_COLOR, ms=8, label="end")
    top.plot(0, 0, "+", color="k", ms=10)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("East [km]")
    top.set_ylabel("North [km]")
    _track_inset(top, [(east, north, {"color": PATH_COLOR, "lw": 1.0}),
                       (east[:1], north[:1], {"marker": "o", "color": START_COLOR, "ms": 6, "ls": ""}),
                       (east[-1:], north[-1:], {"marker": "s", "color": END_COLOR, "ms": 5, "ls": ""})],
                 st.radius_m / 1000)  # fmt: skip
    _set_title(top, f"Top-down view: max {metrics['max_distance_km']:.1f} km from the station")
    _grid(top)
    top.xaxis.set_major_locator(MaxNLocator(6))
    top.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=4, fontsize=9)

    alt_ax = fig.add_subplot(grid[1, 0])
    alt_ax.axhspan(st.altitude_min_m / 1000, st.altitude_max_m / 1000, color=NET_COLOR, alpha=0.1, lw=0)
    alt_ax.plot(t, alt, color=PATH_COLOR, lw=1.5)
    alt_ax.axhline(st.target_altitude_m / 1000, color="0.4", ls=":", lw=1)
    _fit_to_data(
        alt_ax,
        alt,
        [
            (st.altitude_min_m / 1000, f"min {st.altitude_min_m / 1000:g} km"),
            (st.altitude_max_m / 1000, f"max {st.altitude_max_m / 1000:g} km"),
        ],
    )
    alt_ax.set_ylabel("Altitude [km]")
    _grid(alt_ax)
    _set_title(alt_ax, f"Altitude (band shaded, target {st.target_altitude_m / 1000:g} km dotted)")
    _time_axis(alt_ax, t)

    dist_ax = fig.add_subplot(grid[1, 1], sharex=alt_ax)
    dist_ax.plot(t, traj.distance_m / 1000, color=PATH_COLOR, lw=1.5)
    _fit_to_data(
        dist_ax, np.r_[0.0, traj.distance_m / 1000], [(st.radius_m / 1000, f"radius {st.radius_m / 1000:g} km")]
    )
    dist_ax.set_ylabel("Distance from station [km]")
    _grid(dist_ax)
    _set_title(
        dist_ax,
        f"Station-keeping error: mean {metrics['avg_distance_km']:.2f} km, "
        f"{metrics['time_in_station_pct']:.0f} % in station",
    )
    _time_axis(dist_ax, t)
    _title(fig, scenario, "trajectory", traj)
    return fig


# ---------------------------------------------------------------------------- figure 4


def _bin_edges(values, bins):
    """``bins`` even bins over ``values``; a range narrower than floating point can split
    (a steady orbit's constant airspeed: numpy refuses it) is widened to +-0.5 about its middle."""
    lo, hi = float(np.min(values)), float(np.max(values))
    if hi - lo <= 1e-9 * max(1.0, abs(hi)):
        mid = 0.5 * (lo + hi)
        return np.linspace(mid - 0.5, mid + 0.5, bins + 1)
    return np.histogram_bin_edges(values, bins=bins)


def _histogram(ax, values, traj, xlabel, limits, color=PATH_COLOR, label=None, bins=40):
    """Time spent [h] per bin of ``values``, one weight dt per integrated step.

    ``limits`` as for ``_fit_to_data``, or None to leave the x axis alone.
    """
    edges = _bin_edges(values, bins) if np.ndim(bins) == 0 else bins
    # "stepfilled": one polygon per histogram, much cheaper to draw than a patch per bar
    ax.hist(
        values,
        bins=edges,
        weights=np.full(len(values), traj.dt_s / 3600),
        histtype="stepfilled",
        color=color,
        alpha=0.6,
        label=label,
    )
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Time [h]")
    _grid(ax)
    ax.xaxis.set_major_locator(MaxNLocator(6))
    if limits is not None:
        _fit_to_data(ax, edges, list(limits), axis="x")


@_gc_paused
def plot_distributions(scenario, traj, metrics=None):
    """Figure 4: time spent per bin of distance, altitude, SoC, speeds and vertical speed.

    Histograms use the integrated steps 0..T-1 (as the metrics do), weighted by the step,
    so bar heights are hours.
    """
    if metrics is None:
        metrics = compute_metrics(scenario, traj)
    n, st, b = traj.n_steps, scenario.station, scenario.bounds
    steps = slice(0, n)
    fig = Figure(figsize=(14, 8), dpi=DPI)
    grid = _gridspec(fig, 2, 6, left=0.66, right=0.22, top=0.52, bottom=0.47, wgap=0.75, hgap=0.72)
    dist, alt, soc = (fig.add_subplot(grid[0, 2 * i : 2 * i + 2]) for i in range(3))
    speed, climb = (fig.add_subplot(grid[1, 3 * i : 3 * i + 3]) for i in range(2))

    r_km = st.radius_m / 1000
    _histogram(dist, traj.distance_m[steps] / 1000, traj, "Distance from station [km]", [(r_km, f"radius {r_km:g} km")])
    _set_title(dist, f"Distance: mean {metrics['avg_distance_km']:.2f} km, max {metrics['max_distance_km']:.2f} km")

    z_lo, z_hi = st.altitude_min_m / 1000, st.altitude_max_m / 1000
    band = [(z_lo, f"min {z_lo:g} km"), (z_hi, f"max {z_hi:g} km")]
    _histogram(alt, traj.altitude_m[steps] / 1000, traj, "Altitude [km]", band)
    _set_title(alt, f"Altitude: {metrics['altitude_violation_s'] / 60:.0f} min outside the band")

    floor = 100 * scenario.battery.min_soc
    _histogram(
        soc, 100 * traj.soc[steps], traj, "State of charge [%]", [(floor, f"floor {floor:g} %")], color=NET_COLOR
    )
    _set_title(soc, f"SoC: min {metrics['min_soc_pct']:.1f} %, final {metrics['final_soc_pct']:.1f} %")

    # Ground speed = airspeed + wind: both on one axis, against the airspeed bounds.
    ground = np.hypot(traj.ground_north_mps, traj.ground_east_mps)[steps]
    edges = _bin_edges(np.r_[traj.airspeed_mps[steps], ground], 60)
    _histogram(speed, traj.airspeed_mps[steps], traj, "Speed [m/s]", None, label="airspeed", bins=edges)
    bounds = [
        (b.airspeed_min_mps, f"min airspeed {b.airspeed_min_mps:g} m/s"),
        (b.airspeed_max_mps, f"max {b.airspeed_max_mps:g} m/s"),
    ]
    _histogram(speed, ground, traj, "Speed [m/s]", bounds, color=END_COLOR, label="ground speed", bins=edges)
    speed.legend(loc="center right", fontsize=9)
    _set_title(
        speed,
        f"Speeds: mean airspeed {metrics['mean_airspeed_mps']:.1f} m/s, "
        f"mean ground speed {metrics['mean_ground_speed_mps']:.1f} m/s",
    )

    vz_max = b.airspeed_max_mps * math.sin(b.pitch_max_rad)  # steepest climb and descent the bounds allow
    vz_min = b.airspeed_max_mps * math.sin(b.pitch_min_rad)
    _histogram(
        climb,
        traj.climb_mps[steps],
        traj,
        "Vertical speed [m/s]",
        [(vz_min, f"{vz_min:.1f} m/s"), (vz_max, f"{vz_max:.1f} m/s")],
        color="#8c564b",
    )
    _set_title(climb, "Vertical speed (limits: max airspeed x sin(pitch bounds))")
    _title(fig, scenario, "distributions", traj)
    return fig


# ---------------------------------------------------------------------------- all four


@_gc_paused
def figure_makers(scenario, traj, metrics, plan=None, schedule=None):
    """The document's figures by file name, each a function that builds it (``save_figures``
    builds each where it is drawn).

    Figure 1 plots the convergence only when ``plan`` is given; without one it shows
    ``schedule`` and the indicators, and is left out when there is no schedule either.
    """
    makers = {}
    if plan is not None or schedule is not None:
        makers["fig1_convergence.png"] = lambda: plot_convergence(scenario, metrics, plan=plan, schedule=schedule)
    makers["fig2_energy.png"] = lambda: plot_energy(scenario, traj, metrics)
    makers["fig3_trajectory.png"] = lambda: plot_trajectory(scenario, traj, metrics)
    makers["fig4_distributions.png"] = lambda: plot_distributions(scenario, traj, metrics)
    return makers


def figures(scenario, traj, metrics, plan=None, schedule=None):
    """The document's figures by file name, to be written with ``save_figure(fig, out / name)``
    (``figure_makers``, built)."""
    return {name: make() for name, make in figure_makers(scenario, traj, metrics, plan, schedule).items()}


# ---------------------------------------------------------------------------- 6-DoF vs kinematic

_PERIOD_COLORS = {
    "stall protection": "#9467bd",
    "bank limit": "#17becf",
    "power limit": "#e377c2",
    "empty battery": "#7f7f7f",
}


@_gc_paused
def plot_comparison(scenario, report, series):
    """6-DoF flight against the kinematic replay of the same schedule (``compare.compare_flights``):
    distance, altitude, airspeed and SoC for both, the separation of the two tracks, and the
    periods where the aircraft could not follow the command."""
    fig = Figure(figsize=(13, 11), dpi=DPI)
    grid = _gridspec(fig, 3, 2, left=0.82, right=0.2, top=0.49, bottom=0.47, wgap=2.01, hgap=0.33)
    axes = grid.subplots(sharex=True).ravel()
    t = series["time_h"]
    panels = [
        ("distance_km", "Distance from station [km]", 1.0),
        ("altitude_m", "Altitude [km]", 1e-3),
        ("airspeed_mps", "True airspeed [m/s]", 1.0),
        ("soc_pct", "State of charge [%]", 1.0),
    ]
    for ax, (key, label, scale) in zip(axes, panels):
        ax.plot(t, series[f"kinematic_{key}"] * scale, color=PATH_COLOR, lw=1.6, label="kinematic")
        ax.plot(t, series[f"fdm_{key}"] * scale, color=END_COLOR, lw=1.2, label="6-DoF (JSBSim)")
        d = report["differences"][key]
        unit = label[label.index("[") + 1 : -1]
        _set_title(
            ax, f"RMS difference {d['rms'] * scale:.3g} {unit}, max {d['max_abs'] * scale:.3g} {unit}", fontsize=10
        )
        ax.set_ylabel(label)
        ax.ticklabel_format(axis="y", useOffset=False)
        _grid(ax)
    axes[0].legend(loc="upper left", fontsize=9)
    sep = axes[4]
    sep.plot(t, series["separation_km"], color="#8c564b")
    s = report["differences"]["separation_km"]
    _set_title(sep, f"Separation of the tracks: RMS {s['rms']:.2f} km, max {s['max_abs']:.2f} km", fontsize=10)
    sep.set_ylabel("Horizontal separation [km]")
    _grid(sep)
    per = axes[5]
    reasons = list(_PERIOD_COLORS)
    for p in report["could_not_follow"]:
        row = reasons.index(p["reason"])
        per.broken_barh(
            [(p["start_h"], max(p["end_h"] - p["start_h"], 1e-3))], (row - 0.4, 0.8), color=_PERIOD_COLORS[p["reason"]]
        )
    per.set_yticks(range(len(reasons)), [f"{r} ({report['could_not_follow_pct'][r]:.0f} %)" for r in reasons])
    per.set_ylim(-0.6, len(reasons) - 0.4)
    _set_title(per, "Could not follow the command (share of the flight)", fontsize=10)
    per.grid(alpha=0.3, axis="x")
    for ax in axes[4:]:
        _time_axis(ax, t)
    lost = " - aircraft LOST" if report["lost"] else ""
    fig.suptitle(
        f"{scenario.name}: 6-DoF flight vs kinematic replay ({report['horizon_h']:g} h){lost}",
        y=1 - PAD_IN / fig.get_figheight(),
        fontsize=13,
        weight="bold",
        color=FAIL_COLOR if report["lost"] else "black",
    )
    return fig


# ---------------------------------------------------------------------------- figure 6: truths

TRUTH_COLOR = "#7f9fbf"


def _ecdf_panel(ax, values, planned, xlabel, bad, unit):
    """Empirical CDF of ``values`` across truths, with the plan's own (forecast) value and
    the median and 10th percentile on the bad side marked."""
    v = np.sort(np.asarray(values, dtype=float))
    frac = np.arange(1, len(v) + 1) / len(v)
    ax.step(v, frac, where="post", color=PATH_COLOR, lw=2, label="held-out truths")
    ax.axvline(planned, color=END_COLOR, lw=1.5, ls="--", label=f"on the forecast {planned:.2f} {unit}")
    p10 = distribution(v, bad)["p10"]
    ax.axvline(p10, color=LIMIT_COLOR, lw=1, ls=":", label=f"{'p10' if bad == 'low' else 'p90'} {p10:.2f} {unit}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Share of truths")
    ax.set_ylim(0, 1.02)
    _grid(ax)
    ax.legend(loc="lower right" if bad == "low" else "upper left", fontsize=8)


@_gc_paused
def plot_truths(scenario, evaluation, planned):
    """Figure 6: the plan flown in every held-out truth: each truth's track on the map with
    the station circle (the forecast's track over them), and the distributions of TWR50,
    average distance and minimum SoC across the truths against the plan's forecast values.

    ``evaluation``: an ``evaluation.Evaluation``; ``planned``: the Trajectory on the forecast.
    """
    from ..evaluation.metrics import compute_metrics as metrics_of

    st = scenario.station
    fig = Figure(figsize=(14, 9), dpi=DPI)
    grid = _gridspec(fig, 3, 2, left=0.83, right=0.2, top=0.55, bottom=0.6, wgap=0.9, hgap=0.75, width_ratios=[1.25, 1])
    top = fig.add_subplot(grid[:, 0])
    _station_circle(top, st.radius_m / 1000)
    tracks = []
    for i, traj in enumerate(evaluation.trajectories):
        k = _decimate(traj.n_steps + 1, 600)
        tracks.append((traj.y_m[k] / 1000, traj.x_m[k] / 1000, {"color": TRUTH_COLOR, "lw": 0.8, "alpha": 0.7,
                       "label": "in each truth" if i == 0 else None}))  # fmt: skip
    k = _decimate(planned.n_steps + 1, 600)
    tracks.append((planned.y_m[k] / 1000, planned.x_m[k] / 1000, {"color": END_COLOR, "lw": 2.0,
                   "label": "on the forecast (planned)"}))  # fmt: skip
    for e, n, kw in tracks:
        top.plot(e, n, **kw)
    top.plot(0, 0, "+", color="k", ms=10)
    _track_inset(top, tracks, st.radius_m / 1000)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("East [km]")
    top.set_ylabel("North [km]")
    _grid(top)
    top.legend(loc="upper right", fontsize=9)
    summary = evaluation.summary()
    _set_title(
        top,
        f"{summary['count']} truths: TWR50 median {summary['time_in_station_pct']['median']:.1f} %, "
        f"survived {summary['survived_pct']:.0f} %",
    )
    planned_m = metrics_of(scenario, planned)
    panels = (
        ("time_in_station_pct", "Time within the station radius, TWR50 [%]", "low", "%"),
        ("avg_distance_km", "Average distance from the station [km]", "high", "km"),
        ("min_soc_pct", "Minimum state of charge [%]", "low", "%"),
    )
    for row, (key, label, bad, unit) in enumerate(panels):
        ax = fig.add_subplot(grid[row, 1])
        _ecdf_panel(ax, [m[key] for m in evaluation.metrics], planned_m[key], label, bad, unit)
    _title(fig, scenario, "the plan in the truths it did not see", planned)
    return fig


# ---------------------------------------------------------------------------- figure 7: replanning


@_gc_paused
def plot_replans(scenario, flown, records):
    """Figure 7: a replanned flight: the flown track on the map with the planned track of
    each replan (coloured by issue time), and distance and SoC against time, planned (each
    plan from the state it started from) against flown.

    ``flown``: the flight's Trajectory; ``records``: its ``control.PlanRecord`` list."""
    import matplotlib as mpl

    st = scenario.station
    fig = Figure(figsize=(14, 8.5), dpi=DPI)
    grid = _gridspec(fig, 2, 2, left=0.83, right=0.2, top=0.55, bottom=0.6, wgap=0.9, hgap=0.75, width_ratios=[1, 1.2])
    cmap = mpl.colormaps["viridis"]
    t0, t1 = float(flown.time_h[0]), float(flown.time_h[-1])
    colour = lambda t_h: cmap((t_h - t0) / max(t1 - t0, 1e-9))  # noqa: E731
    plans = [r for r in records if r.planned is not None]

    top = fig.add_subplot(grid[:, 0])
    _station_circle(top, st.radius_m / 1000)
    tracks = []
    for r in plans:
        p = r.planned
        k = _decimate(p.n_steps + 1, 300)
        tracks.append((p.y_m[k] / 1000, p.x_m[k] / 1000, {"color": colour(r.issued_h), "lw": 0.8, "alpha": 0.8}))
    k = _decimate(flown.n_steps + 1, 1500)
    tracks.append((flown.y_m[k] / 1000, flown.x_m[k] / 1000, {"color": "k", "lw": 1.8, "label": "flown"}))
    for e, n, kw in tracks:
        top.plot(e, n, **kw)
    _track_inset(top, tracks, st.radius_m / 1000)
    for r in records[1:]:
        top.plot(r.state.y_m / 1000, r.state.x_m / 1000, "o" if r.success else "x", color=colour(r.issued_h), ms=4)
    top.plot(0, 0, "+", color="k", ms=10)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("East [km]")
    top.set_ylabel("North [km]")
    _grid(top)
    top.legend(loc="upper right", fontsize=9)
    failed = sum(not r.success for r in records[1:])
    _set_title(top, f"{len(records) - 1} replans ({failed} failed), planned tracks coloured by issue time")

    for row, (channel, scale, label) in enumerate((("distance_m", 1e-3, "Distance from station [km]"),
                                                   ("soc", 100.0, "State of charge [%]"))):  # fmt: skip
        ax = fig.add_subplot(grid[row, 1])
        for r in plans:
            ax.plot(r.planned.time_h, getattr(r.planned, channel) * scale, color=colour(r.issued_h), lw=0.8, alpha=0.8)
        ax.plot(flown.time_h, getattr(flown, channel) * scale, color="k", lw=1.6, label="flown")
        if channel == "distance_m":
            ax.axhline(
                st.radius_m / 1000, color=LIMIT_COLOR, ls="--", lw=1.2, label=f"radius {st.radius_m / 1000:g} km"
            )
        else:
            ax.axhline(100 * scenario.battery.min_soc, color=LIMIT_COLOR, ls="--", lw=1.2, label="SoC floor")
        ax.set_ylabel(label)
        _grid(ax)
        _time_axis(ax, flown.time_h)
        ax.legend(loc="upper left", fontsize=8)
        _set_title(ax, f"{label.split(' [')[0]}: each plan (colour) and the flight (black)")
    _title(fig, scenario, "replanned flight", flown)
    return fig


# ---------------------------------------------------------------------------- days aloft


def plot_days(scenario, days, failure=None):
    """A mission day by day (``endurance.day_rows``): the lowest SoC and its margin over the
    floor, the total energy at each day's end, TWR50; the failure, if any, marked."""
    fig = Figure(figsize=(10.0, 6.4), dpi=DPI)
    gs = _gridspec(fig, 3, 1, left=1.1, right=0.3, top=0.6, bottom=0.6, hgap=0.35)
    axes = [fig.add_subplot(gs[i, 0]) for i in range(3)]
    d = np.array([r["day"] for r in days])
    floor = 100.0 * scenario.battery.min_soc
    low = np.array([r["min_soc_pct"] for r in days])
    colors = np.where(low >= floor, PATH_COLOR, LIMIT_COLOR)
    axes[0].bar(d, low - floor, bottom=floor, color=colors, width=0.8)
    axes[0].axhline(floor, color=LIMIT_COLOR, ls="--", lw=1.2)
    axes[0].set_ylabel("Lowest SoC [%]")
    axes[0].set_ylim(0, max(100.0, 1.1 * float(low.max())) if low.max() > 60 else 1.15 * max(float(low.max()), floor))
    _set_title(axes[0], f"{scenario.name}: {len(days)} days; bars from the {floor:g} % floor (the margin)")
    energy = [r["end_total_energy_kwh"] for r in days]
    axes[1].plot(d, energy, "o-", color=PATH_COLOR, ms=3)
    axes[1].set_ylim(0, 1.15 * max(max(energy), 1e-3))
    axes[1].set_ylabel("Total energy at\nthe day's end [kWh]")
    axes[2].plot(d, [r["time_in_station_pct"] for r in days], "o-", color=PATH_COLOR, ms=3)
    axes[2].set_ylabel("TWR50 [%]")
    axes[2].set_ylim(-5, 105)
    axes[2].set_xlabel("Day of the mission")
    for ax in axes:
        _grid(ax)
        ax.set_xlim(0.3, max(1, len(days)) + 0.7)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        if failure is not None:
            ax.axvline(1 + (failure["time_h"] - days[0]["start_h"]) / 24.0, color=LIMIT_COLOR, lw=1.5)
    if failure is not None:
        axes[0].text(0.99, 0.92, f"{failure['kind']} failure: {failure['detail']}", transform=axes[0].transAxes,
                     ha="right", fontsize=9, color=LIMIT_COLOR)  # fmt: skip
    return fig


def truth_figures(scenario, truths, planned):
    """{"fig6_truths.png": figure} when there are truths that differ from the forecast."""
    if not truths or not scenario.weather.has_error:
        return {}
    return {"fig6_truths.png": plot_truths(scenario, truths, planned)}

"""The campaign report, drawn from the results table alone.

``write_report(rows, meta, folder)`` writes, atomically as one Aether run folder:
- ``summary.csv`` and the summary in ``report.md``: per controller and model (and scenario
  when there are several), the cases, the failed ones, TWR50's median, 10th percentile and
  worst, the minimum SoC's median and worst, the minimum-SoC margin's median and worst, the
  feasible and surviving shares (a failed case counts as neither; the distributions are
  over the cases that flew);
- ``twr50_cdf.png``: the distribution (empirical CDF) of TWR50 and of the margin per
  controller and model;
- ``feasibility_map.png`` when the cases span two latitudes and two days or more: latitude
  x day of year coloured by the margin (the median over the cell's cases), with the
  feasibility boundary drawn between the cells where at least half the cases are feasible
  and the others;
- ``sensitivity.png`` when scenario parameters are swept: a tornado of the margin over each
  parameter, from the reference case (every other swept parameter at the scenario's own
  value, or at its most frequent value in a product design), ranked by the span;
- ``days_aloft_map.png`` and the days-aloft tables for missions of days (``endurance``), and
  ``fleet_year.png`` with the fleet a station needs when the spec has a [fleet] table;
- ``report.md``: these tables, the feasibility table, the sensitivity ranking, the cases
  (when there are few) and the failed cases with their errors.
"""

import csv
import io
import math
from collections import Counter

import numpy as np

from ..evaluation.truths import distribution
from .common import (
    _edges,
    _figure,
    _flew,
    _place,
    _suptitle,
    _table,
    day_label,
    group_label,
    groups,
    latitude_day_cells,
)
from .endurance import fleet_lines, markdown_lines

REPORT = "report"
CASE_TABLE_MAX = 60  # report.md lists every case up to this many
GROUP_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#17becf")
LOW_COLOR, HIGH_COLOR = "#4c72b0", "#dd8452"
FIGURES = ("twr50_cdf.png", "feasibility_map.png", "sensitivity.png", "days_aloft_map.png", "fleet_year.png")
LABEL_BOX = dict(boxstyle="square,pad=0.1", facecolor="white", edgecolor="none", alpha=0.8)
CLIP_RATIO = 4.0  # the map's colours go down to -4 x its largest margin


def summary(rows):
    """One dict per group (see the module doc); distributions by ``evaluation.distribution``."""
    out = []
    for key, rs in groups(rows).items():
        flew = [r for r in rs if _flew(r)]
        entry = {"group": key, "cases": len(rs), "failed": sum(bool(r.get("error")) for r in rs), "flew": len(flew)}
        if flew:
            entry["twr50"] = distribution([r["time_in_station_pct"] for r in flew], "low")
            entry["min_soc"] = distribution([r["min_soc_pct"] for r in flew], "low")
            entry["margin"] = distribution([r["margin_pp"] for r in flew], "low")
            entry["avg_distance"] = distribution([r["avg_distance_km"] for r in flew], "high")
        entry["feasible_pct"] = 100.0 * sum(bool(r.get("feasible")) for r in rs) / len(rs)
        entry["survived_pct"] = 100.0 * sum(bool(r.get("survived")) for r in rs) / len(rs)
        walls = [r["wall_s"] for r in rs if r.get("wall_s") is not None]
        entry["wall_s_median"] = float(np.median(walls)) if walls else math.nan
        entry["wall_s_mean"] = float(np.mean(walls)) if walls else math.nan
        out.append(entry)
    return out


SUMMARY_FIELDS = (
    "cases", "failed", "twr50_median_pct", "twr50_p10_pct", "twr50_worst_pct", "min_soc_median_pct",
    "min_soc_worst_pct", "margin_median_pp", "margin_worst_pp", "avg_distance_median_km", "feasible_pct",
    "survived_pct", "wall_s_median", "wall_s_mean",
)  # fmt: skip


def _flat(entry):
    nan = {"median": math.nan, "p10": math.nan, "worst": math.nan}
    t, s, m = (entry.get(k, nan) for k in ("twr50", "min_soc", "margin"))
    return {
        "cases": entry["cases"],
        "failed": entry["failed"],
        "twr50_median_pct": t["median"],
        "twr50_p10_pct": t["p10"],
        "twr50_worst_pct": t["worst"],
        "min_soc_median_pct": s["median"],
        "min_soc_worst_pct": s["worst"],
        "margin_median_pp": m["median"],
        "margin_worst_pp": m["worst"],
        "avg_distance_median_km": entry.get("avg_distance", nan)["median"],
        "feasible_pct": entry["feasible_pct"],
        "survived_pct": entry["survived_pct"],
        "wall_s_median": entry["wall_s_median"],
        "wall_s_mean": entry["wall_s_mean"],
    }


def summary_csv(entries):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = (
        ("scenario", "controller", "model") if entries and len(entries[0]["group"]) == 3 else ("controller", "model")
    )
    w.writerow([*names, *SUMMARY_FIELDS])
    for e in entries:
        flat = _flat(e)
        w.writerow([*e["group"], *(_csv_value(flat[k]) for k in SUMMARY_FIELDS)])
    return buf.getvalue()


def _csv_value(v):
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return v


def _num(v, fmt):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def summary_lines(entries, markdown=False):
    """The summary table as text lines (markdown table with ``markdown``)."""
    head = ["controller / model", "cases", "failed", "TWR50 median / p10 / worst [%]", "min SoC median / worst [%]",
            "margin median / worst [pp]", "feasible", "survived", "wall median [s]"]  # fmt: skip
    body = []
    for e in entries:
        f = _flat(e)
        body.append(
            [
                group_label(e["group"]),
                str(e["cases"]),
                str(e["failed"]),
                f"{_num(f['twr50_median_pct'], '.1f')} / {_num(f['twr50_p10_pct'], '.1f')} / "
                f"{_num(f['twr50_worst_pct'], '.1f')}",
                f"{_num(f['min_soc_median_pct'], '.1f')} / {_num(f['min_soc_worst_pct'], '.1f')}",
                f"{_num(f['margin_median_pp'], '+.2f')} / {_num(f['margin_worst_pp'], '+.2f')}",
                f"{f['feasible_pct']:.0f} %",
                f"{f['survived_pct']:.0f} %",
                _num(f["wall_s_median"], ".1f"),
            ]
        )
    return _table(head, body, markdown)


# ---------------------------------------------------------------------------- feasibility map


def feasibility_grids(rows):
    """{group: (latitudes, days, margin (L, D) median per cell, feasible share (L, D))} for
    the groups whose flown cases span >= 2 latitudes and >= 2 days (NaN where no case flew)."""
    out = {}
    for key, (lats, days, cells) in latitude_day_cells(rows).items():
        margin = np.full((len(lats), len(days)), np.nan)
        share = np.full((len(lats), len(days)), np.nan)
        for (i, j), cell in cells.items():
            flew = [r["margin_pp"] for r in cell if _flew(r)]
            margin[i, j] = np.median(flew) if flew else np.nan
            share[i, j] = np.mean([bool(r.get("feasible")) for r in cell])
        out[key] = (np.array(lats), np.array(days), margin, share)
    return out


def boundary_segments(share):
    """Cell edges between a feasible cell (share >= 0.5) and an infeasible one, as
    ((i0, j0), (i1, j1)) corners in cell-edge indices: the feasibility boundary."""
    ok = share >= 0.5
    known = ~np.isnan(share)
    segs = []
    n_i, n_j = share.shape
    for i in range(n_i):
        for j in range(n_j):
            if j + 1 < n_j and known[i, j] and known[i, j + 1] and ok[i, j] != ok[i, j + 1]:
                segs.append(((i, j + 1), (i + 1, j + 1)))
            if i + 1 < n_i and known[i, j] and known[i + 1, j] and ok[i, j] != ok[i + 1, j]:
                segs.append(((i + 1, j), (i + 1, j + 1)))
    return segs


def plot_feasibility(name, grids):
    """The feasibility map(s): one panel per group in ``feasibility_grids``."""
    from matplotlib.colors import TwoSlopeNorm

    from ..io.figures import FAIL_COLOR

    n = len(grids)
    panel_w, panel_h = 10.0, 5.2
    fig = _figure(panel_w + 2.3, n * (panel_h + 0.9) + 0.5)
    finite = np.concatenate([g[2][np.isfinite(g[2])] for g in grids.values()] or [np.zeros(1)])
    finite = finite if finite.size else np.zeros(1)
    # each side of 0 on its own scale: the positive side by its largest margin, the negative
    # side down to CLIP_RATIO times that (cells further below saturate; their numbers tell)
    top = max(float(finite.max()), 0.5)
    bottom = min(max(float(finite.min()), -CLIP_RATIO * max(top, 1.0)), -0.5)
    norm = TwoSlopeNorm(vmin=bottom, vcenter=0.0, vmax=top)
    for k, (key, (lats, days, margin, share)) in enumerate(grids.items()):
        ax = _place(fig, 0.9, 0.75 + (n - 1 - k) * (panel_h + 0.9), panel_w, panel_h)
        x, y = _edges(days), _edges(lats)
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(margin), cmap="RdBu", norm=norm, shading="flat")
        for i in range(len(lats)):
            for j in range(len(days)):
                if np.isfinite(margin[i, j]):
                    dark = margin[i, j] > 0.6 * top or margin[i, j] < 0.6 * bottom
                    ax.text(days[j], lats[i], f"{margin[i, j]:+.1f}", ha="center", va="center", fontsize=8,
                            color="white" if dark else "black")  # fmt: skip
                elif np.isnan(margin[i, j]) and not np.isnan(share[i, j]):
                    ax.text(days[j], lats[i], "failed", ha="center", va="center", fontsize=7, color=FAIL_COLOR)
        for (i0, j0), (i1, j1) in boundary_segments(share):
            ax.plot([x[j0], x[j1]], [y[i0], y[i1]], color="k", lw=2.6, solid_capstyle="round")
        ax.set_xticks(days)
        ax.set_xticklabels([day_label(d) for d in days], fontsize=8.5)
        ax.set_yticks(lats)
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(y[0], y[-1])
        ax.set_xlabel("Day of year")
        ax.set_ylabel("Station latitude [deg]")
        feasible = int(np.nansum(share >= 0.5))
        cells = int(np.sum(~np.isnan(share)))
        ax.set_title(f"{group_label(key)}: feasible in {feasible} of {cells} cells (numbers: margin [pp]; "
                     "black line: the feasibility boundary)", fontsize=11)  # fmt: skip
        cax = _place(fig, panel_w + 1.15, 0.75 + (n - 1 - k) * (panel_h + 0.9), 0.25, panel_h)
        bar = fig.colorbar(mesh, cax=cax, extend="min" if float(finite.min()) < bottom else "neither")
        bar.set_label("Minimum-SoC margin [pp] (< 0: infeasible)")
    _suptitle(fig, f"{name}: feasibility map")
    return fig


# ---------------------------------------------------------------------------- sensitivity


def _sort_key(v):
    return (0, v, "") if isinstance(v, (int, float)) and not isinstance(v, bool) else (1, 0, str(v))


def _reference(rows, name):
    """The reference value of a swept parameter: None (the scenario's own) when the table has
    it, else its most frequent value (ties: the middle one)."""
    values = [r.get(name) for r in rows]
    if any(v is None for v in values):
        return None
    counts = Counter(values)
    top = max(counts.values())
    tied = sorted((v for v, c in counts.items() if c == top), key=_sort_key)
    return tied[len(tied) // 2]


def sensitivity(rows, parameters):
    """{group: [entry, ...] ranked by span}: per swept parameter the margin (median over the
    other axes) at each of its values with every other swept parameter at its reference."""
    out = {}
    for key, rs in groups(rows).items():
        flew = [r for r in rs if _flew(r)]
        swept = [p for p in parameters if len({r.get(p) for r in flew}) > 1]
        if not swept:
            continue
        ref = {p: _reference(flew, p) for p in swept}

        def at_ref(r, skip, ref=ref, swept=swept):
            return all(r.get(q) == ref[q] for q in swept if q != skip)

        base = [r["margin_pp"] for r in flew if at_ref(r, None)]
        base_margin = float(np.median(base)) if base else math.nan
        entries = []
        for p in swept:
            by_value = {}
            for r in flew:
                if at_ref(r, p):
                    by_value.setdefault(r.get(p), []).append(r["margin_pp"])
            points = sorted(((v, float(np.median(m))) for v, m in by_value.items() if v is not None),
                            key=lambda vm: _sort_key(vm[0]))  # fmt: skip
            if not points:
                continue
            margins = [m for _, m in points] + ([base_margin] if math.isfinite(base_margin) else [])
            entries.append(
                {
                    "parameter": p,
                    "reference": ref[p],
                    "points": points,
                    "low": points[0],
                    "high": points[-1],
                    "span": max(margins) - min(margins),
                }
            )
        entries.sort(key=lambda e: -e["span"])
        out[key] = (base_margin, entries)
    return out


def _value_text(v, unit):
    text = f"{v:g}" if isinstance(v, float) else str(v)
    return f"{text} {unit}" if unit else text


def plot_sensitivity(name, sens, units):
    """Tornado chart(s) of the margin over the swept parameters, one panel per group: from the
    reference margin a bar to the margin at the parameter's lowest value and one to its
    highest (the shorter drawn thinner over the longer), dots at the values between."""
    from ..io.figures import LIMIT_COLOR

    n = len(sens)
    heights = [0.5 * len(entries) + 1.25 for _, entries in sens.values()]  # each panel [in]
    gap, top = 0.45, 0.5
    fig = _figure(11.5, sum(heights) + gap * (n - 1) + top)
    y0 = 0.0
    for k, (key, (base, entries)) in enumerate(reversed(list(sens.items()))):
        h = heights[n - 1 - k]
        ax = _place(fig, 3.1, y0 + 0.6, 7.9, h - 0.95)
        y0 += h + gap
        ys = np.arange(len(entries))[::-1]
        extent = [0.0]
        for y, e in zip(ys, entries):
            ref_m = base if math.isfinite(base) else e["points"][0][1]
            ends = sorted([(e["low"], LOW_COLOR, "lowest value"), (e["high"], HIGH_COLOR, "highest value")],
                          key=lambda end: -abs(end[0][1] - ref_m))  # fmt: skip
            unit = units.get(e["parameter"], "")
            for i, ((v, m), color, label) in enumerate(ends):
                ax.barh(y, m - ref_m, left=ref_m, height=0.62 if i == 0 else 0.34, color=color,
                        label=label if y == ys[0] else None, zorder=2 + i)  # fmt: skip
                right = m >= ref_m
                ax.annotate(
                    _value_text(v, unit),
                    (m, y),
                    xytext=(4 if right else -4, 0),
                    textcoords="offset points",
                    ha="left" if right else "right",
                    va="center",
                    fontsize=8.5,
                    zorder=5,
                    bbox=LABEL_BOX,
                )
            for _, m in e["points"][1:-1]:  # the values between the extremes
                ax.plot(m, y, "o", color="k", ms=3.5, zorder=4)
            extent += [m for _, m in e["points"]] + [ref_m]
        ax.set_yticks(ys)
        ax.set_yticklabels([e["parameter"] for e in entries], fontsize=9.5)
        lo, hi = min(extent), max(extent)
        pad = 0.2 * (hi - lo or 1.0)
        ax.set_xlim(lo - pad, hi + pad)
        ax.set_ylim(-0.7, len(entries) - 0.3)
        if math.isfinite(base):
            ax.axvline(base, color="k", lw=1, label=f"reference {base:+.2f} pp", zorder=1)
        ax.axvline(0.0, color=LIMIT_COLOR, lw=1.3, ls="--", label="feasibility (margin 0)", zorder=1)
        ax.set_xlabel("Minimum-SoC margin [pp]")
        ax.grid(alpha=0.3, axis="x")
        ax.legend(loc="lower right", fontsize=8.5, framealpha=0.9)
        ax.set_title(f"{group_label(key)}: the margin at each parameter's extremes, ranked by span", fontsize=11)
    _suptitle(fig, f"{name}: sensitivity of the minimum-SoC margin")
    return fig


# ---------------------------------------------------------------------------- TWR50 distribution


def plot_distributions(name, rows):
    """Empirical CDFs of TWR50 and of the minimum-SoC margin, one line per group."""
    from ..io.figures import LIMIT_COLOR

    fig = _figure(13.0, 5.4)
    axes = [_place(fig, 0.8, 0.75, 5.6, 4.1), _place(fig, 7.1, 0.75, 5.6, 4.1)]
    columns = ("time_in_station_pct", "margin_pp")
    flown = [r for r in rows if _flew(r)]
    limits = []
    for col in columns:
        lo, hi = min(r[col] for r in flown), max(r[col] for r in flown)
        pad = 0.05 * (hi - lo) or 1.0
        limits.append((lo - pad, hi + pad) if col == "margin_pp" else (max(0.0, lo - pad), 100.0 + 0.5))
    for (key, rs), color in zip(groups(rows).items(), GROUP_COLORS * 4):
        flew = [r for r in rs if _flew(r)]
        if not flew:
            continue
        for ax, col, (lo, hi) in zip(axes, columns, limits):
            v = np.sort([r[col] for r in flew])
            frac = np.arange(1, len(v) + 1) / len(rs)  # failed cases never reach the top
            med = float(np.median(v))
            ax.step(np.r_[lo, v, hi], np.r_[0.0, frac, frac[-1]], where="post", color=color, lw=2,
                    label=f"{group_label(key)} (median {med:.1f}, {len(flew)} of {len(rs)})")  # fmt: skip
    for ax, lim in zip(axes, limits):
        ax.set_xlim(*lim)
    axes[0].set_xlabel("Time within the station radius, TWR50 [%]")
    axes[1].set_xlabel("Minimum-SoC margin [pp]")
    axes[1].axvline(0.0, color=LIMIT_COLOR, lw=1.3, ls="--")
    for ax, title in zip(axes, ("TWR50", "Minimum-SoC margin (< 0: infeasible)")):
        ax.set_ylabel("Share of cases")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
        ax.set_title(f"{title}: distribution over the cases", fontsize=11)
    _suptitle(fig, f"{name}: distributions per controller and model")
    return fig


# ---------------------------------------------------------------------------- report.md


def _varying(rows, names):
    return [n for n in names if len({r.get(n) for r in rows}) > 1]


def _dawn_text(row):
    """min SoC - floor, in pp and (with the battery's capacity) kWh."""
    pp = row["min_soc_pct"] - row["floor_soc_pct"] if row.get("floor_soc_pct") is not None else None
    if pp is None:
        return "-"
    kwh = f" ({pp / 100 * row['capacity_kwh']:+.2f} kWh)" if row.get("capacity_kwh") is not None else ""
    return f"{pp:+.1f} pp{kwh}"


def _case_lines(rows, parameters, units):
    axes = _varying(rows, ["scenario", "latitude_deg", "day_of_year", "seed", "wind_seed", "truth_seed",
                           "controller", "model", *parameters])  # fmt: skip
    head = ["case", *[f"{a} [{units[a]}]" if units.get(a) else a for a in axes], "daylight", "harvest",
            "consumed", "min SoC", "dawn margin", "margin", "end SoC", "TWR50", "avg distance", "verdict"]  # fmt: skip
    body = []
    for r in rows:
        cells = [r["case_id"][:8]]
        for a in axes:
            v = r.get(a)
            cells.append(
                "-" if v is None else (f"{v:g} ({day_label(v)})" if a == "day_of_year" else
                                       f"{v:g}" if isinstance(v, float) else str(v))
            )  # fmt: skip
        if _flew(r):
            cells += [
                f"{r['daylight_h']:.2f} h",
                f"{r['harvest_kwh']:.1f} kWh",
                f"{r['consumed_energy_kwh']:.1f} kWh",
                f"{r['min_soc_pct']:.1f} %",
                _dawn_text(r),
                f"{r['margin_pp']:+.2f} pp",
                f"{r['final_soc_pct']:.1f} %",
                f"{r['time_in_station_pct']:.1f} %",
                f"{r['avg_distance_km']:.1f} km",
                r["verdict"] if not r.get("error") else f"{r['verdict']} ({r['error']})",
            ]
        else:
            cells += ["-"] * 9 + [f"failed: {r.get('error', '')}"]
        body.append(cells)
    return _table(head, body, True)


def _median_difference(rows, column, kinematic):
    return float(np.median([r[column] - r[kinematic] for r in rows]))


def _fdm_lines(rows):
    """Per 6-DoF group: lost, survives 6-DoF, and the median differences 6-DoF - kinematic."""
    body = []
    for key, rs in groups(rows).items():
        flew = [r for r in rs if _flew(r) and r.get("kin_min_soc_pct") is not None]
        if key[-1] != "6dof" or not flew:
            continue
        rel = float(np.median([100 * (r["avg_distance_km"] / r["kin_avg_distance_km"] - 1) for r in flew]))
        flights = [r["fdm_s"] for r in flew if r.get("fdm_s") is not None]
        body.append(
            [
                group_label(key),
                str(len(rs)),
                str(sum(bool(r.get("lost")) for r in rs)),
                f"{sum(bool(r.get('flyable')) for r in flew)} of {len(flew)}",
                f"{_median_difference(flew, 'time_in_station_pct', 'kin_time_in_station_pct'):+.2f} pp",
                f"{_median_difference(flew, 'min_soc_pct', 'kin_min_soc_pct'):+.2f} pp",
                f"{rel:+.1f} %",
                _num(float(np.median(flights)) if flights else math.nan, ".0f"),
            ]
        )
    head = [
        "controller / model",
        "cases",
        "lost",
        "survives 6-DoF",
        "TWR50 6-DoF - kin (median)",
        "min SoC 6-DoF - kin (median)",
        "avg distance 6-DoF / kin - 1 (median)",
        "6-DoF flight [s] (median)",
    ]
    return _table(head, body, True) if body else []


def report_markdown(name, description, rows, meta, entries, grids, sens):
    parameters, units = meta.get("parameters", []), meta.get("units", {})
    failed = [r for r in rows if r.get("error")]
    codes = sorted({r.get("code") for r in rows if r.get("code")})
    lines = [f"# Campaign {name}", ""]
    if description:
        lines += [description, ""]
    lines += [
        f"{len(rows)} cases, {len(rows) - len(failed)} without error, {len(failed)} failed; "
        f"code {', '.join(codes) or '-'}" + (" (rows from different sources)" if len(codes) > 1 else "") + ".",
        "",
        "## Summary per controller and model",
        "",
        "TWR50 and minimum SoC over the cases that flew; feasible and survived over all cases (a failed case is "
        "neither). Minimum-SoC margin: min SoC - floor when the day repeats (ends within 0.5 pp of its start's SoC), "
        "else minus the shortfall (or min SoC - floor when lower still).",
        "",
        *summary_lines(entries, markdown=True),
        "",
    ]
    for key, (lats, days, margin, share) in grids.items():
        lines += [f"## Feasibility map: {group_label(key)}", "",
                  "Minimum-SoC margin [pp], median over the cell's cases; **bold**: feasible.", ""]  # fmt: skip
        head = ["latitude"] + [day_label(d) for d in days]
        body = []
        for i in reversed(range(len(lats))):
            cells = [f"{lats[i]:g}"]
            for j in range(len(days)):
                m = margin[i, j]
                text = "failed" if np.isnan(m) and not np.isnan(share[i, j]) else _num(m, "+.1f")
                cells.append(f"**{text}**" if share[i, j] >= 0.5 else text)
            body.append(cells)
        lines += _table(head, body, True) + [""]
    for key, (base, ranked) in sens.items():
        lines += [f"## Sensitivity: {group_label(key)}", "",
                  f"Reference margin {_num(base, '+.2f')} pp (every other swept parameter at its reference value; "
                  "median over the other axes).", ""]  # fmt: skip
        head = ["rank", "parameter", "reference", "values: margin [pp]", "span [pp]"]
        body = []
        for i, e in enumerate(ranked, 1):
            unit = units.get(e["parameter"], "")
            ref = "scenario's" if e["reference"] is None else _value_text(e["reference"], unit)
            pts = ", ".join(f"{_value_text(v, unit)}: {m:+.2f}" for v, m in e["points"])
            body.append([str(i), e["parameter"], ref, pts, f"{e['span']:.2f}"])
        lines += _table(head, body, True) + [""]
    lines += markdown_lines(rows)
    lines += fleet_lines(rows, meta.get("fleet"))
    fdm = _fdm_lines(rows)
    if fdm:
        lines += ["## 6-DoF against its kinematic replay", "",
                  "Each 6-DoF case's controller also flown in the kinematic model in the same truth (validate's "
                  "comparison); survives 6-DoF: flown to the end with TWR50 and minimum SoC within 2 pp and the "
                  "average distance within 10 %.", "", *fdm, ""]  # fmt: skip
    if len(rows) <= CASE_TABLE_MAX:
        lines += ["## Cases", "", *_case_lines(rows, parameters, units), ""]
    if failed:
        lines += ["## Failed cases", "", "| case | controller / model | error |", "|---|---|---|"]
        for r in failed[:200]:
            lines.append(f"| {r['case_id']} | {r['controller']} / {r['model']} | {r['error']} |")
        if len(failed) > 200:
            lines.append(f"| ... | | {len(failed) - 200} more |")
        lines.append("")
    return "\n".join(lines)


def write_report(rows, meta, folder):
    """Write the report of ``rows`` (with the table's ``meta``) into ``folder``, replacing
    the report there; returns (folder, the summary entries)."""
    from ..io.figures import save_figure
    from ..io.files import OutputDir, check_output_dir

    name = meta.get("name", "campaign")
    parameters, units = meta.get("parameters", []), meta.get("units", {})
    entries = summary(rows) if rows else []
    grids = feasibility_grids(rows)
    sens = sensitivity(rows, parameters)
    figures = {}
    if any(_flew(r) for r in rows):
        figures["twr50_cdf.png"] = plot_distributions(name, rows)
    if grids:
        figures["feasibility_map.png"] = plot_feasibility(name, grids)
    if sens:
        figures["sensitivity.png"] = plot_sensitivity(name, sens, units)
    from . import endurance

    days = endurance.endurance_rows(rows)
    maps = endurance.grids(days) if days else {}
    if maps:
        figures[endurance.MAP] = endurance.plot_map(name, maps, endurance.mission_days(days))
    fleet = endurance.plot_fleet(name, endurance.fleet_cells(rows, meta.get("fleet")))
    if fleet is not None:
        figures[endurance.FLEET] = fleet
    files = {
        "report.md": report_markdown(name, meta.get("description", ""), rows, meta, entries, grids, sens),
        "summary.csv": summary_csv(entries),
    }
    expected = check_output_dir(folder, list(files) + list(figures), force=True)
    with OutputDir(folder, expected) as out:
        for fname, text in files.items():
            out.write(fname, text)
        for fname, fig in figures.items():
            save_figure(fig, out.file(fname))
        return out.commit(), entries

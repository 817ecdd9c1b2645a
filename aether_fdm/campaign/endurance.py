"""The campaign report of missions of days (``settings.days``): days aloft to the first failure.

From the results table alone:
- per controller and model: days aloft (median / 10th percentile / worst), how many cases
  reached 30 and 90 days (or the cap) and lasted the whole mission, what ended the others
  (``endurance.FAILURES``), and the worst day's lowest SoC, on which day;
- ``days_aloft_map.png`` when the cases span two latitudes and two launch days or more: the
  median days aloft per (latitude, launch day) cell, with the 30- and 90-day contours and the
  most common failure of the cell;
- for 6-DoF cases, the day-by-day agreement with their kinematic replay: the lowest SoC's
  6-DoF minus kinematic gap on days 1, 7, 30 and 64 (or the last day flown).
"""

import json
from collections import Counter

import numpy as np

from ..evaluation.truths import distribution
from .common import _edges, _figure, _place, _suptitle, _table, day_label, group_label, groups, latitude_day_cells

MAP = "days_aloft_map.png"
FLEET = "fleet_year.png"
CONTOURS_D = (30.0, 90.0)
GAP_DAYS = (1, 7, 30, 64)
SHORT = {"battery": "batt", "altitude": "alt", "station": "stn", "stall": "stall", "lost": "lost"}


def endurance_rows(rows):
    """The rows of missions of days that flew (an error row has no endurance)."""
    return [r for r in rows if r.get("endurance_days") is not None]


def mission_days(rows):
    """The missions' length [d] (the cap), from the longest flight that lasted, else the longest."""
    lasted = [r["endurance_days"] for r in rows if not r.get("failure_kind")]
    return max(lasted or [r["endurance_days"] for r in rows])


def summary(rows):
    """Per group: days aloft and what ended the flights (see the module doc)."""
    out = []
    for key, rs in groups(rows).items():
        d = [r["endurance_days"] for r in rs]
        dist = distribution(d, "low")
        kinds = Counter(r["failure_kind"] for r in rs if r.get("failure_kind"))
        low = min(rs, key=lambda r: r["worst_day_min_soc_pct"])
        out.append({
            "group": group_label(key),
            "cases": len(rs),
            "days_median": dist["median"], "days_p10": dist["p10"], "days_worst": dist["worst"],
            "reached_30": sum(x >= 30.0 - 1e-6 for x in d),
            "reached_90": sum(x >= 90.0 - 1e-6 for x in d),
            "lasted": sum(not r.get("failure_kind") for r in rs),
            "failures": dict(kinds.most_common()),
            "worst_day_min_soc_pct": low["worst_day_min_soc_pct"],
            "worst_day": low["worst_day"],
            "worst_case": low["case_id"],
        })  # fmt: skip
    return out


def grids(rows):
    """{group: (latitudes, launch days, median days aloft (L, D), most common failure per
    cell ("" when most lasted), worst days aloft (L, D))} for the groups spanning >= 2
    latitudes and >= 2 days."""
    out = {}
    for key, (lats, days, cells) in latitude_day_cells(rows).items():
        med = np.full((len(lats), len(days)), np.nan)
        worst = np.full((len(lats), len(days)), np.nan)
        ended = np.full((len(lats), len(days)), "", dtype=object)
        for (i, j), cell in cells.items():
            med[i, j] = np.median([r["endurance_days"] for r in cell])
            worst[i, j] = min(r["endurance_days"] for r in cell)
            kinds = Counter(r.get("failure_kind") or "" for r in cell).most_common()
            ended[i, j] = kinds[0][0]
        out[key] = (np.array(lats), np.array(days), med, ended, worst)
    return out


def plot_map(name, maps, cap):
    """The envelope: median days aloft per (latitude, launch day), one panel per group."""
    n = len(maps)
    panel_w, panel_h = 10.0, 4.6
    fig = _figure(panel_w + 2.3, n * (panel_h + 0.9) + 0.5)
    for k, (key, (lats, days, med, ended, _)) in enumerate(maps.items()):
        ax = _place(fig, 0.9, 0.75 + (n - 1 - k) * (panel_h + 0.9), panel_w, panel_h)
        x, y = _edges(days), _edges(lats)
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(med), cmap="viridis", vmin=0.0, vmax=cap, shading="flat")
        if np.isfinite(med).all():
            levels = [c for c in CONTOURS_D if 0 < c <= cap]
            if levels:
                cs = ax.contour(days, lats, med, levels=levels, colors="w", linewidths=2.0)
                ax.clabel(cs, fmt=lambda v: f"{v:g} d", fontsize=8)
        for i in range(len(lats)):
            for j in range(len(days)):
                if np.isfinite(med[i, j]):
                    text = f"{med[i, j]:.0f}" + (f"\n{SHORT.get(ended[i, j], ended[i, j])}" if ended[i, j] else "")
                    ax.text(days[j], lats[i], text, ha="center", va="center", fontsize=7.5,
                            color="black" if med[i, j] > 0.6 * cap else "white")  # fmt: skip
        ax.set_xticks(days)
        ax.set_xticklabels([day_label(d) for d in days], fontsize=8.5)
        ax.set_yticks(lats)
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(y[0], y[-1])
        ax.set_xlabel("Launch day")
        ax.set_ylabel("Station latitude [deg]")
        reach = {c: int(np.sum(med >= c - 1e-6)) for c in CONTOURS_D if c <= cap}
        said = ", ".join(f"{v} cells reach {c:g} d" for c, v in reach.items())
        ax.set_title(f"{group_label(key)}: {said} (numbers: median days aloft, and what ended most flights)",
                     fontsize=10)  # fmt: skip
        cax = _place(fig, panel_w + 1.15, 0.75 + (n - 1 - k) * (panel_h + 0.9), 0.25, panel_h)
        fig.colorbar(mesh, cax=cax).set_label(f"Median days aloft (cap {cap:g} d)")
    _suptitle(fig, f"{name}: days aloft to the first failure")
    return fig


def day_gaps(rows):
    """Per 6-DoF case with per-day rows: {day: 6-DoF minus kinematic lowest SoC [pp]} on
    GAP_DAYS (and the last day both flew)."""
    out = []
    for r in rows:
        if r.get("model") != "6dof" or not r.get("kin_day_min_soc_pct") or not r.get("day_min_soc_pct"):
            continue
        fdm, kin = json.loads(r["day_min_soc_pct"]), json.loads(r["kin_day_min_soc_pct"])
        n = min(len(fdm), len(kin))
        days = sorted({d for d in GAP_DAYS if d <= n} | {n})
        out.append((r, {d: fdm[d - 1] - kin[d - 1] for d in days}))
    return out


def markdown_lines(rows):
    rows = endurance_rows(rows)
    if not rows:
        return []
    cap = mission_days(rows)
    lines = ["## Days aloft", "",
             f"Missions of up to {cap:g} days, each to its first failure (docs/endurance.md): battery below its floor, "
             "below the band for over 30 min, beyond the station radius for over 1 h, stall, or lost.", ""]  # fmt: skip
    head = ["controller / model", "cases", "days median / p10 / worst", "reach 30 d", "reach 90 d", "lasted",
            "ended by", "worst day: lowest SoC"]  # fmt: skip
    body = []
    for e in summary(rows):
        ended = ", ".join(f"{k} {v}" for k, v in e["failures"].items()) or "-"
        body.append([
            e["group"], str(e["cases"]), f"{e['days_median']:.1f} / {e['days_p10']:.1f} / {e['days_worst']:.1f}",
            str(e["reached_30"]), str(e["reached_90"]), str(e["lasted"]), ended,
            f"{e['worst_day_min_soc_pct']:.1f} % on day {e['worst_day']} ({e['worst_case']})",
        ])  # fmt: skip
    lines += _table(head, body, True) + [""]
    for key, (lats, days, med, ended, worst) in grids(rows).items():
        lines += [f"### Days aloft map: {group_label(key)}", "",
                  "Median / worst days aloft over the cell's cases, and what ended most of them.", ""]  # fmt: skip
        head = ["latitude"] + [day_label(d) for d in days]
        body = [[f"{lats[i]:g}"] + [f"{med[i, j]:.1f} / {worst[i, j]:.1f}" + (f" {ended[i, j]}" if ended[i, j] else "")
                                    if np.isfinite(med[i, j]) else "-" for j in range(len(days))]
                for i in reversed(range(len(lats)))]  # fmt: skip
        lines += _table(head, body, True) + [""]
    gaps = day_gaps(rows)
    if gaps:
        lines += ["### 6-DoF against its kinematic replay, day by day", "",
                  "Lowest SoC of the day, 6-DoF minus kinematic [pp]: does the gap grow?", ""]  # fmt: skip
        body = [[r["case_id"], f"{r['endurance_days']:.1f}", "; ".join(f"day {d}: {g:+.2f}" for d, g in gap.items())]
                for r, gap in gaps]  # fmt: skip
        lines += _table(["case", "days aloft", "gap"], body, True) + [""]
    return lines


def fleet_cells(rows, fleet):
    """The fleet a station needs (``fleet``: the spec's [fleet] table, or None) per group and
    latitude, from the days aloft of its launch days (campaign.fleet): [(group key, latitude,
    days-aloft table, fleet_report or the InputError's text)]; [] without a [fleet] table."""
    from ..errors import InputError
    from .fleet import days_aloft_table, fleet_params, fleet_report

    rows = endurance_rows(rows)
    if fleet is None or not rows:
        return []
    p = fleet_params(fleet, "fleet")
    out = []
    for key, rs in groups(rows).items():
        for lat in sorted({r.get("latitude_deg") for r in rs}, key=lambda v: (v is None, v)):
            cell = [r for r in rs if r.get("latitude_deg") == lat and r.get("day_of_year") is not None]
            if not cell:
                continue
            table = days_aloft_table(cell, p.statistic)
            try:
                rep = fleet_report(table, p)
            except InputError as exc:
                rep = str(exc).removeprefix("fleet: ")
            out.append((key, lat, table, rep))
    return out


def fleet_lines(rows, fleet):
    """report.md's fleet a station needs all year, per group and latitude (``fleet_cells``)."""
    from .fleet import YEAR_D, fleet_params

    cells = fleet_cells(rows, fleet)
    if not cells:
        return []
    p = fleet_params(fleet, "fleet")
    lines = ["## The fleet a station needs all year", "",
             f"Aircraft launched in turn (docs/endurance.md#the-fleet-a-station-needs): {p.transit_days:g} d to the "
             f"station, the {p.statistic} days aloft of its launch day there less {p.return_days:g} d to fly home, "
             f"{p.turnaround_days:g} d of turnaround, the next one on station {p.handoff_days:g} d before the last "
             f"leaves; the steady second year judged, fleets of 1 to {p.max_aircraft} ({FLEET}: each station's "
             "year, aircraft on station by day).", ""]  # fmt: skip
    body, calendars = [], []
    for key, lat, table, rep in cells:
        where = "the scenario's" if lat is None else f"{lat:g}"
        shown_days = ", ".join(f"{day_label(d)} {a:.0f}" for d, a in zip(*table))
        if isinstance(rep, str):
            body.append([group_label(key), where, shown_days, "-", rep])
            continue
        need = " / ".join("-" if rep["fewest"][s] is None else str(rep["fewest"][s]) for s in (0.95, 0.99, 1.0))
        cover = ", ".join(f"{n}: {100 * c:.1f} %" for n, c in rep["coverage"].items())
        body.append([group_label(key), where, shown_days, need, cover])
        gaps = "; ".join(f"{day_label(a + 1)} to {day_label(b + 1)} ({b - a:.1f} d)" for a, b in rep["gaps"][:12])
        launches = ", ".join(f"{day_label(d % YEAR_D + 1)} (#{k + 1})" for k, d in rep["calendar"])
        calendars += [f"- **{group_label(key)}, {where}**: {rep['fleet']} aircraft, {100 * rep['share']:.1f} % of "
                      f"the year; launches {launches}" + (f"; gaps {gaps}" if gaps else ""), ""]  # fmt: skip
    head = ["group", "latitude", "days aloft by launch day", "aircraft for 95 / 99 / 100 %", "share of the year"]
    return lines + _table(head, body, True) + [""] + ["### Launch calendars", ""] + calendars


def plot_fleet(name, cells):
    """The steady year of each station's best fleet (the smallest reaching the highest share):
    aircraft on station by day, the gaps shaded; one panel per group and latitude. None when
    no station has a fleet."""
    from .fleet import YEAR_D, on_station

    cells = [c for c in cells if not isinstance(c[3], str)]
    if not cells:
        return None
    n = len(cells)
    panel_w, panel_h = 10.0, 1.9
    fig = _figure(panel_w + 1.4, n * (panel_h + 0.75) + 0.55)
    t = np.arange(0.0, YEAR_D, 0.05)
    month_starts = [1, 32, 60, 91, 121, 152, 182, 213, 244, 274, 305, 335]
    for k, (key, lat, _, rep) in enumerate(cells):
        ax = _place(fig, 0.9, 0.6 + (n - 1 - k) * (panel_h + 0.75), panel_w, panel_h)
        count = on_station(rep["sorties"], t)
        ax.fill_between(t, count, step="post", color="tab:blue", alpha=0.6, lw=0)
        for a, b in rep["gaps"]:
            ax.axvspan(a, b, color="tab:red", alpha=0.35, lw=0)
        top = max(2, int(count.max()))
        ax.set_xlim(0.0, YEAR_D)
        ax.set_ylim(0.0, top + 0.5)
        ax.set_yticks(range(0, top + 1))
        ax.set_xticks([d - 1 for d in month_starts])
        ax.set_xticklabels([day_label(d) for d in month_starts], fontsize=8)
        ax.set_ylabel("On station")
        where = "" if lat is None else f", {lat:g} N"
        gap_d = sum(b - a for a, b in rep["gaps"])
        ax.set_title(f"{group_label(key)}{where}: {rep['fleet']} aircraft, {100 * rep['share']:.1f} % of the year "
                     f"covered; {len(rep['gaps'])} gaps, {gap_d:.0f} d in all (red)", fontsize=9.5)  # fmt: skip
    _suptitle(fig, f"{name}: the fleet's steady year, aircraft on station by day")
    return fig

"""The fleet a station needs all year: aircraft launched in turn, each flying its days aloft.

The document's "24/7/365 persistent coverage through intelligent scheduling" as arithmetic on
a campaign's days aloft. An aircraft launched on day L reaches the station ``transit_days``
later, on day A; it can stay there its days aloft for a mission that starts on station on A
(``days_aloft(A)``: the campaign's missions of days by launch day, interpolated over the year),
less the ``return_days`` it needs to fly home before that first failure; it lands, is turned
around in ``turnaround_days`` and can be launched again. The launch planner is greedy: the
next aircraft (the one free soonest) is launched so that it arrives ``handoff_days`` before
the one on station must leave; when none is free in time, the station waits for it (a gap).
The first year starts with every aircraft at home; the second, steady year is the one judged
(its share of time with an aircraft on station, its gaps and its launch calendar).
"""

import math
from typing import NamedTuple

import numpy as np

from ..errors import InputError

YEAR_D = 365.0
MAX_LAUNCHES = 100_000  # a guard: a fleet whose aircraft stay minutes would launch forever


class FleetParams(NamedTuple):
    """How a station is served [days]; ``max_aircraft`` bounds the search."""

    transit_days: float = 1.0  # launch site to station
    return_days: float = 1.0  # station to landing, flown inside the days aloft
    turnaround_days: float = 7.0  # landed to ready for the next launch
    handoff_days: float = 0.5  # the next aircraft on station this long before the last one leaves
    max_aircraft: int = 12
    statistic: str = "worst"  # the days aloft of a launch day: "worst", "p10" or "median" over its cases


KEYS = {  # [fleet] key -> (lowest, highest, what)
    "transit_days": (0.0, 30.0, "days from launch to station"),
    "return_days": (0.0, 30.0, "days from station to landing"),
    "turnaround_days": (0.0, 365.0, "days from landing to the next launch"),
    "handoff_days": (0.0, 30.0, "days both aircraft are on station at a handoff"),
    "max_aircraft": (1, 100, "the largest fleet tried"),
}
STATISTICS = ("worst", "p10", "median")


def fleet_params(table, label):
    """FleetParams from a spec's [fleet] table; InputError naming the key."""
    if not isinstance(table, dict):
        raise InputError(f"{label}: fleet: expected a table of {', '.join(KEYS)}, statistic")
    out = {}
    for key, value in table.items():
        if key == "statistic":
            if value not in STATISTICS:
                raise InputError(f"{label}: fleet.statistic: expected one of {', '.join(STATISTICS)}")
            out[key] = value
            continue
        if key not in KEYS:
            raise InputError(f"{label}: fleet.{key}: unknown key (known: {', '.join(KEYS)}, statistic)")
        lo, hi, what = KEYS[key]
        whole = key == "max_aircraft"
        if isinstance(value, bool) or not isinstance(value, int if whole else (int, float)):
            raise InputError(f"{label}: fleet.{key}: expected {'a whole number' if whole else 'a number'} ({what})")
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(f"{label}: fleet.{key}: {value} is outside [{lo}, {hi}] ({what})")
        out[key] = value
    return FleetParams(**out)


def days_aloft_table(rows, statistic="worst"):
    """(launch days of the year, days aloft) of one group's missions at one latitude: for each
    launch day, ``statistic`` of its cases' days aloft (the worst truth by default)."""
    by_day = {}
    for r in rows:
        by_day.setdefault(float(r["day_of_year"]), []).append(float(r["endurance_days"]))
    days = np.array(sorted(by_day))
    pick = {"worst": np.min, "median": np.median, "p10": lambda v: np.percentile(v, 10)}[statistic]
    return days, np.array([float(pick(by_day[d])) for d in days])


def days_aloft_at(table, day):
    """Days aloft of a mission that starts on station on ``day`` (any day; the year repeats):
    linear between the launch days of ``table``, across the new year too."""
    days, aloft = table
    if len(days) == 1:
        return float(aloft[0])
    return float(np.interp(day % YEAR_D, days, aloft, period=YEAR_D))


class Sortie(NamedTuple):
    aircraft: int
    launch_d: float  # days from the start of the first year
    arrive_d: float
    leave_d: float


def fly_fleet(n_aircraft, days_aloft, params):
    """The sorties of ``n_aircraft`` over two years (``days_aloft(day)`` as ``days_aloft_at``).
    A day on which an aircraft reaching the station could not stay longer than the handoff
    gets no launch: the station waits, a day at a time, for one on which it can (a gap);
    InputError when no day of the year allows one."""
    if all(days_aloft(d) - params.return_days <= params.handoff_days for d in np.arange(0.0, YEAR_D, 1.0)):
        raise InputError(
            f"fleet: no day of the year gives a stay on station longer than fleet.handoff_days "
            f"{params.handoff_days:g} (the longest days aloft {max(days_aloft(d) for d in range(365)):.2f} d less "
            f"fleet.return_days {params.return_days:g}): no fleet can hold this station"
        )
    free = [-math.inf] * n_aircraft  # when each can be launched next
    needed = 0.0  # when the next aircraft must be on station
    sorties = []
    while needed < 2 * YEAR_D:
        k = int(np.argmin(free))
        arrive_wanted = needed - (params.handoff_days if sorties else 0.0)
        launch = max(arrive_wanted - params.transit_days, free[k])
        arrive = launch + params.transit_days
        stay = days_aloft(arrive) - params.return_days
        if stay <= params.handoff_days:  # not worth a launch that day: wait for a better one
            needed = max(needed, arrive) + 1.0
            continue
        leave = arrive + stay
        free[k] = leave + params.return_days + params.turnaround_days
        sorties.append(Sortie(k, launch, arrive, leave))
        needed = max(needed, leave)
        if len(sorties) > MAX_LAUNCHES:
            raise InputError("fleet: more than 100,000 launches in two years: check fleet's days")
    return sorties


def coverage(sorties, start_d=YEAR_D, end_d=2 * YEAR_D):
    """(share of [start, end) with an aircraft on station, the gaps [(from, to)] in days of that year)."""
    spans = sorted((max(s.arrive_d, start_d), min(s.leave_d, end_d)) for s in sorties)
    covered, gaps, reach = 0.0, [], start_d
    for a, b in spans:
        if b <= a:
            continue
        if a > reach:
            gaps.append((reach - start_d, a - start_d))
        covered += max(0.0, b - max(a, reach))
        reach = max(reach, b)
    if reach < end_d:
        gaps.append((reach - start_d, end_d - start_d))
    return covered / (end_d - start_d), gaps


def fleet_report(table, params, shares=(0.95, 0.99, 1.0)):
    """{"coverage": {n: share of the steady year}, "fewest": {share: n or None}, "calendar":
    [(aircraft, launch day of the year)] of the smallest fleet reaching the highest share it
    reaches, its "gaps"} for a days-aloft ``table``."""
    days_aloft = lambda d: days_aloft_at(table, d)  # noqa: E731
    cover, best = {}, None
    for n in range(1, params.max_aircraft + 1):
        sorties = fly_fleet(n, days_aloft, params)
        share, gaps = coverage(sorties)
        cover[n] = share
        if best is None or share > best[1] + 1e-9:
            best = (n, share, sorties, gaps)
        if share >= 1.0 - 1e-9:
            break
    fewest = {s: next((n for n, c in cover.items() if c >= s - 1e-9), None) for s in shares}
    n, share, sorties, gaps = best
    calendar = [(s.aircraft, s.launch_d - YEAR_D) for s in sorties if YEAR_D <= s.launch_d < 2 * YEAR_D]
    return {"coverage": cover, "fewest": fewest, "fleet": n, "share": share, "calendar": calendar, "gaps": gaps,
            "sorties": sorties}  # fmt: skip


def on_station(sorties, times_d):
    """How many aircraft are on station at each of ``times_d`` (days of the steady year)."""
    t = YEAR_D + np.asarray(times_d, dtype=float)
    count = np.zeros(t.shape, dtype=int)
    for s in sorties:
        count += (s.arrive_d <= t) & (t < s.leave_d)
    return count

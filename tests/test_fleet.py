"""The fleet a station needs: coverage against hand-computed calendars, the days-aloft table,
the spec's [fleet] table and its bad input."""

import re

import numpy as np
import pytest

from aether_fdm.campaign.endurance import fleet_cells, fleet_lines, plot_fleet
from aether_fdm.campaign.fleet import (
    FleetParams,
    coverage,
    days_aloft_at,
    days_aloft_table,
    fleet_params,
    fleet_report,
    fly_fleet,
    on_station,
)
from aether_fdm.campaign.spec import spec_from_dict
from aether_fdm.errors import InputError

# 10 days aloft, 1 d out, 1 d home (inside the 10), 3 d of turnaround, 0.5 d handoff: each
# sortie stays 9 d on station and its aircraft is ready again 14 d after its launch
HAND = FleetParams(transit_days=1.0, return_days=1.0, turnaround_days=3.0, handoff_days=0.5, max_aircraft=5)
TEN = lambda day: 10.0  # noqa: E731


def test_one_aircraft_covers_nine_days_in_fourteen():
    sorties = fly_fleet(1, TEN, HAND)
    assert [(s.launch_d, s.arrive_d, s.leave_d) for s in sorties[:3]] == [(-1, 0, 9), (13, 14, 23), (27, 28, 37)]
    share, gaps = coverage(sorties)
    # the second year [365, 730): sortie k on station [14 k, 14 k + 9]: k = 26 gives 373 - 365 = 8 d,
    # k = 27..51 give 25 x 9 d, k = 52 gives 730 - 728 = 2 d: 235 d of 365
    assert share == pytest.approx(235 / 365)
    assert gaps[0] == pytest.approx((8.0, 13.0)) and len(gaps) == 26


def test_two_aircraft_hand_over_and_hold_the_station_all_year():
    sorties = fly_fleet(2, TEN, HAND)
    first = [(s.aircraft, s.launch_d, s.arrive_d, s.leave_d) for s in sorties[:4]]
    # the second arrives half a day before the first leaves; the first, ready on day 13, goes
    # again on day 16 to arrive at 17, half a day before the second leaves at 17.5
    assert first == [(0, -1, 0, 9), (1, 7.5, 8.5, 17.5), (0, 16, 17, 26), (1, 24.5, 25.5, 34.5)]
    assert coverage(sorties) == (pytest.approx(1.0), [])
    report = fleet_report(([172.0], [10.0]), HAND)
    assert report["fewest"] == {0.95: 2, 0.99: 2, 1.0: 2} and report["coverage"][1] == pytest.approx(235 / 365)
    assert report["fleet"] == 2 and report["share"] == pytest.approx(1.0)
    assert all(0 <= day < 365 for _, day in report["calendar"]) and len(report["calendar"]) == 42  # day 8 + 8.5 k


def test_the_year_on_station_counts_the_handoffs_and_the_figure_draws_it():
    # one aircraft: on station [14 k, 14 k + 9) of the steady year's days 8..., a gap from 8 to 13
    one = fly_fleet(1, TEN, HAND)
    assert on_station(one, [7.9, 8.1, 12.9, 13.1, 21.9, 22.1]).tolist() == [1, 0, 0, 1, 1, 0]
    # two: both on station for the half-day handoff (the second arrives 8.5 d after the first)
    two = fly_fleet(2, TEN, HAND)
    t = np.arange(0.0, 365.0, 0.05)
    count = on_station(two, t)
    assert count.min() == 1 and count.max() == 2
    assert np.mean(count == 2) == pytest.approx(42 * 0.5 / 365, abs=0.01)  # 42 handoffs of half a day
    rows = [{"controller": c, "model": "kinematic", "scenario": "zephyr-class", "latitude_deg": 32.7,
             "day_of_year": d, "endurance_days": 10.0, "failure_kind": "battery"}
            for c in ("replanning", "gravity") for d in (15, 196)]  # fmt: skip
    cells = fleet_cells(rows, HAND._asdict())
    assert [(k, lat, rep["fleet"]) for k, lat, _, rep in cells] == [(("replanning", "kinematic"), 32.7, 2),
                                                                    (("gravity", "kinematic"), 32.7, 2)]  # fmt: skip
    fig = plot_fleet("hand", cells)
    assert len(fig.axes) == 2 and "2 aircraft, 100.0 % of the year" in fig.axes[0].get_title()
    assert plot_fleet("none", []) is None


def test_days_aloft_come_from_the_launch_days_cases_and_wrap_the_year():
    rows = [{"day_of_year": d, "endurance_days": e} for d, e in [(15, 3), (15, 5), (196, 40), (196, 60), (196, 50)]]
    assert days_aloft_table(rows, "worst")[1].tolist() == [3.0, 40.0]
    assert days_aloft_table(rows, "median")[1].tolist() == [4.0, 50.0]
    table = days_aloft_table(rows, "worst")
    assert days_aloft_at(table, 15.0) == 3.0 and days_aloft_at(table, 196.0) == 40.0
    assert days_aloft_at(table, 105.5) == pytest.approx(21.5)  # half way from 15 Jan to 15 Jul
    assert days_aloft_at(table, 15.0 + 365.0) == 3.0  # the year repeats
    # 1 January lies 170 of the 184 days from 15 July (40) to 15 January (3), across the new year
    assert days_aloft_at(table, 1.0) == pytest.approx(40.0 - 37.0 * 170.0 / 184.0)


def test_a_season_no_fleet_can_hold_is_a_gap_and_a_station_never_held_is_said():
    """Days aloft 1.2 from November to February (a stay of 0.2 d, shorter than the handoff):
    no launch then, the station waits; 40 days from April to September: held by 2 aircraft."""
    table = ([15.0, 46.0, 105.0, 196.0, 258.0, 319.0, 349.0], [1.2, 1.2, 40.0, 40.0, 40.0, 1.2, 1.2])
    params = FleetParams(return_days=1.0, handoff_days=0.5, turnaround_days=7.0, max_aircraft=4)
    report = fleet_report(table, params)
    assert report["fewest"] == {0.95: None, 0.99: None, 1.0: None}
    short = [d for d in range(365) if days_aloft_at(table, d) - 1.0 <= 0.5]
    assert 0.4 < report["share"] < 1.0 - len(short) / 365 + 0.02 and report["gaps"]
    for _, day in report["calendar"]:  # no launch arrives on a day it could not stay
        assert days_aloft_at(table, day + 1.0) - 1.0 > 0.5
    with pytest.raises(InputError, match="no day of the year .* no fleet can hold this station"):
        fly_fleet(3, lambda day: 1.2, params)
    rows = [{"controller": "gravity", "model": "kinematic", "scenario": "zephyr-class", "latitude_deg": 32.7,
             "day_of_year": d, "endurance_days": 1.2, "failure_kind": "battery"} for d in (15, 196)]  # fmt: skip
    text = "\n".join(fleet_lines(rows, {"handoff_days": 0.5}))
    assert "The fleet a station needs all year" in text and "no fleet can hold this station" in text


@pytest.mark.parametrize(
    "table, message",
    [
        ({"max_aircraft": 0}, "fleet.max_aircraft: 0 is outside [1, 100]"),
        ({"turnaround_days": -1}, "fleet.turnaround_days: -1 is outside [0.0, 365.0]"),
        ({"handoff_days": "half"}, "fleet.handoff_days: expected a number"),
        ({"statistic": "mean"}, "fleet.statistic: expected one of worst, p10, median"),
        ({"crew": 3}, "fleet.crew: unknown key"),
    ],
)
def test_a_bad_fleet_table_is_one_line_naming_the_key(table, message):
    with pytest.raises(InputError, match=re.escape(f"yuma.toml: {message}")):
        fleet_params(table, "yuma.toml")
    doc = {"name": "f", "axes": {"scenario": "zephyr-class"}, "settings": {"days": 30}, "fleet": table}
    with pytest.raises(InputError, match=re.escape(f"yuma.toml: {message}")):
        spec_from_dict(doc, "yuma.toml")


def test_a_fleet_needs_missions_of_days():
    with pytest.raises(InputError, match="fleet: needs missions of days"):
        spec_from_dict({"name": "f", "axes": {"scenario": "zephyr-class"}, "fleet": {}}, "yuma.toml")
    spec = spec_from_dict({"name": "f", "axes": {"scenario": "zephyr-class"}, "settings": {"days": 30},
                           "fleet": {"turnaround_days": 5}}, "yuma.toml")  # fmt: skip
    assert spec.fleet == {"turnaround_days": 5}

"""Campaigns: specs and their product, a real 2-worker Dask cluster against the same cases run
directly, resuming, failures as rows, Ctrl-C, bad specs (exit 2, one line), the report."""

import json
import math
import operator
import os
import signal
import subprocess
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("distributed", reason="campaigns need the campaign extra (dask, distributed, pyarrow)")
pytest.importorskip("pyarrow", reason="campaigns need the campaign extra (dask, distributed, pyarrow)")

from aether_fdm.campaign import __main__ as campaign_cli
from aether_fdm.campaign import cases as cs
from aether_fdm.campaign.report import boundary_segments, feasibility_grids, sensitivity, summary
from aether_fdm.campaign.results import CampaignFolder, read_results, table_bytes, table_schema
from aether_fdm.campaign.runner import dask_client, run_campaign, run_cases
from aether_fdm.campaign.spec import SUITES, load_spec, shipped_specs
from aether_fdm.errors import InputError
from aether_fdm.io.cli import run
from aether_fdm.io.files import write_atomic
from aether_fdm.io.scenario import load_scenario

# short kinematic cases: 2 h missions, small swarms, one replanning step
FAST = """
optimizer.particles = 6
optimizer.iterations = 3
optimizer.refine_rounds = 2
optimizer.replan_particles = 6
optimizer.replan_iterations = 2
optimizer.replan_refine_rounds = 1
"""
FAST_SETTINGS = """
[settings]
hours = 2
error_model = "lead-time"
robust_members = 3
"""
# the columns that depend only on the case (not on where or when it ran)
OUTCOME_KEYS = (*cs.METRIC_COLUMNS, "margin_pp", "feasible", "verdict", "survived", "plan_cost", "replans",
                "latitude_deg", "day_of_year", "daylight_h", "harvest_kwh", "error")  # fmt: skip


def spec_file(tmp_path, axes, settings=FAST_SETTINGS, name="t", head="", scenario='"zephyr-class"', fast=FAST):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\n{head}\n[axes]\nscenario = {scenario}\n{axes}\n{fast}\n{settings}')
    return path


def cli(args, capsys):
    status = run(campaign_cli.main, [str(a) for a in args])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def client():
    with dask_client(workers=2) as c:
        yield c


# ---------------------------------------------------------------------------- specs


def test_a_campaign_is_the_product_of_its_axes(tmp_path):
    axes = 'latitude_deg = [20, 40]\nday_of_year = [80, 172, 266]\ncontroller = ["nominal", "replanning"]\n'
    axes += "aircraft.cd0 = [0.015, 0.02]\n"
    spec = load_spec(spec_file(tmp_path, axes))
    cases = spec.cases()
    assert len(cases) == spec.count() == 2 * 3 * 2 * 2
    assert len({c["case_id"] for c in cases}) == len(cases)
    assert [c["axes"]["controller"] for c in cases[:2]] == ["nominal", "replanning"]  # innermost: side by side
    assert {c["parameters"]["aircraft.cd0"] for c in cases} == {0.015, 0.02}
    # the same spec gives the same ids; another setting gives other ids (a case is its axes and settings)
    assert [c["case_id"] for c in load_spec(spec_file(tmp_path, axes)).cases()] == [c["case_id"] for c in cases]
    other = load_spec(spec_file(tmp_path, axes, FAST_SETTINGS.replace("hours = 2", "hours = 3")))
    assert not {c["case_id"] for c in other.cases()} & {c["case_id"] for c in cases}


def test_toml_dotted_keys_quoted_keys_units_and_ranges(tmp_path):
    axes = (
        'wind_seed = { range = [3, 9, 2] }\n"aircraft.avionics_power" = { values = [100, 200], unit = "W" }\n'
        'battery.usable_fraction = [{ value = 80, unit = "%" }, { value = 90, unit = "%" }]\n'
    )
    spec = load_spec(spec_file(tmp_path, axes), check=False)
    assert spec.axis("wind_seed").values == (3, 5, 7)
    assert spec.units["aircraft.avionics_power"] == "W" and spec.units["battery.usable_fraction"] == "%"
    assert spec.units["optimizer.particles"] == ""
    case = spec.cases()[0]
    sc = cs.build_scenario(case)
    assert sc.airframe.avionics_power_w == 100.0 and sc.battery.usable_fraction == pytest.approx(0.8)
    assert sc.wind.kind == "generative" and sc.wind.wind_seed == 3 and sc.optimizer.n_particles == 6


def test_one_at_a_time_varies_each_swept_parameter_alone(tmp_path):
    axes = "aircraft.cd0 = [0.012, 0.02]\naircraft.oswald_efficiency = [0.85, 0.9, 1.0]\nseed = [0, 1]\n"
    spec = load_spec(spec_file(tmp_path, axes, head='design = "one-at-a-time"'))
    cases = spec.cases()
    assert len(cases) == (1 + 2 + 3) * 2
    sets = [(c["parameters"]["aircraft.cd0"], c["parameters"]["aircraft.oswald_efficiency"]) for c in cases]
    assert sets[:2] == [(None, None)] * 2  # the baseline: the scenario's own values
    assert all(cd0 is None or e is None for cd0, e in sets)
    assert all(c["parameters"]["optimizer.particles"] == 6 for c in cases)  # one value: fixed in every case
    base = cs.build_scenario(cases[0])
    assert base.airframe.cd0 == load_scenario("zephyr-class").airframe.cd0


def test_suites_are_fixed_weather_cases():
    for name, n in SUITES.items():
        spec = load_spec(name, check=False)
        assert spec.axis("wind_seed").values == tuple(range(n)) and spec.axis("truth_seed").values == (0,)
        assert spec.count() == 3 * n  # every controller on every weather case
    assert (
        load_spec("small", check=False).cases()[0]["case_id"] == load_spec("small", check=False).cases()[0]["case_id"]
    )
    assert {"season", "feasibility-map", "sensitivity", "tiny-6dof"} <= set(shipped_specs())
    for name in ("season", "feasibility-map", "sensitivity"):
        assert load_spec(name).count() > 0  # every scenario they need builds
    assert load_spec("feasibility-map").count() == 6 * 12 * 3  # the plan and the two rules
    # missions of days: the envelope (7 latitudes x 12 launch months x 3 weathers x 2
    # controllers, 90 days) and Zephyr's 2022 mission (20 weathers x 2 controllers, 64 days)
    envelope, zephyr = load_spec("envelope"), load_spec("zephyr-2022")
    assert envelope.count() == 7 * 12 * 3 * 2 and envelope.settings["days"] == 90
    assert zephyr.count() == 20 * 2 and zephyr.settings["days"] == 64
    assert zephyr.axis("day_of_year").values == (166,) and zephyr.axis("latitude_deg").values == (32.7,)
    assert load_spec("zephyr-2022-6dof").cases()[0]["axes"]["model"] == "6dof"
    fleet = load_spec("fleet-yuma")  # 2 stations x 12 launch months x 3 weathers x plan and rule, and its fleet
    assert fleet.count() == 2 * 12 * 3 * 2 and fleet.settings["days"] == 90 and fleet.fleet["statistic"] == "worst"
    waves = load_spec("zephyr-2022-waves")  # the vertical wind's amplitude: 20 weathers x 4 rms
    assert waves.count() == 20 * 4 and waves.axis("forecast.vertical_rms").values == (0.0, 0.25, 0.5, 1.0)


BAD = [
    ("bogus = [1]", "axes.bogus: unknown axis"),
    ("aircraft.cdx = [0.02]", "axes.aircraft.cdx: unknown axis (known: scenario"),
    ('latitude_deg = ["north"]', 'axes.latitude_deg: "north": expected a latitude'),
    ("latitude_deg = [95]", "axes.latitude_deg: 95: expected a latitude in (-90, 90) deg"),
    ('controller = ["fast"]', 'axes.controller: "fast": expected one of nominal, robust, replanning'),
    ("wind_seed = [-1]", "axes.wind_seed: -1: expected a whole number"),
    ('aircraft.cd0 = ["abc"]', "axes.aircraft.cd0 = 'abc': zephyr-class.toml (shipped): aircraft.cd0: expected"),
    ("aircraft.cd0 = [-0.01]", "aircraft.cd0: -0.01 is outside [0.0001, 0.5]"),
    ("battery.usable_fraction = [85]", "axes.battery.usable_fraction = 85: zephyr-class.toml (shipped): battery"),
    ('battery.usable_fraction = [{ value = 0.8, unit = "1" }, { value = 90, unit = "%" }]', "in one unit"),
    ("day_of_year = []", "axes.day_of_year: no values: the campaign would have no cases"),
    ("wind_seed = { range = [5, 5] }", "axes.wind_seed: no values"),
    ("wind_seed = { range = [0, 1.5] }", "axes.wind_seed: range: expected [start, stop]"),
    ("solar.day_of_year = [80]", "axes.solar.day_of_year: set by the day_of_year axis"),
    ("seed = [1, 1]", "axes.seed: a value is given twice"),
    # a hostile probe: 10**18 values were built into a list before the limit was checked (MemoryError)
    ("seed = { range = [0, 1000000000000000000] }", "axes.seed: range: 1000000000000000000 values, more than 100000"),
]


@pytest.mark.parametrize("axes, message", BAD)
def test_a_bad_spec_is_one_line_and_exit_2(tmp_path, capsys, axes, message):
    path = spec_file(tmp_path, axes)
    status, out, err = cli([path, "--out", tmp_path / "out"], capsys)
    assert status == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        ('name = "x"\n[settings]\nhourz = 2\n', "settings.hourz: unknown setting"),
        ('name = "x"\n[settings]\nhours = "2h"\n', 'settings.hours: "2h": expected a number'),
        ('name = "x"\n[settings]\nrobust_risk = "cvar:2"\n', "settings.robust_risk"),
        ('name = "x"\nsuite = "huge"\n', 'suite: unknown suite "huge"'),
        ('name = "x"\nsuite = "tiny"\n[axes]\nwind_seed = 1\n', "axes.wind_seed: the suite gives it"),
        ("[axes]\nseed = 1\n", "name: give the campaign a name"),
        ('name = "x"\nlimit = 3\n', "limit: unknown key"),
        ('name = "x"\n[axes\n', "invalid TOML"),
        ('name = "x"\n[axes]\nscenario = "seed"\nlatitude_deg = 10\n', "need the geometric sun"),
        ('name = "x"\n[axes]\ncontroller = "replanning"\n[settings]\nhours = 1\n', "the replanning controller"),
    ],
)
def test_bad_spec_files(tmp_path, capsys, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    status, _, err = cli([path, "--out", tmp_path / "out"], capsys)
    assert status == 2 and err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    status, _, err = cli([tmp_path / "missing.toml"], capsys)
    assert status == 2 and "no such campaign spec file" in err


def test_dry_run_lists_the_cases_and_writes_nothing(tmp_path, capsys):
    path = spec_file(tmp_path, "latitude_deg = [10, 20, 30]")
    status, out, _ = cli([path, "--dry-run", "--out", tmp_path / "out"], capsys)
    assert status == 0 and "3 cases" in out and not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_listing_read_by_a_reader_that_stops_early_ends_quietly():
    # `--dry-run | head` with the reader already gone: every write to stdout fails (EPIPE)
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "aether_fdm.campaign", "--suite", "big", "--dry-run"],
            stdout=write_end,
            stderr=subprocess.PIPE,
            timeout=60,
        )
    finally:
        os.close(write_end)
    err = proc.stderr.decode()
    assert proc.returncode == 141 and "Traceback" not in err, err


# ---------------------------------------------------------------------------- verdicts


def _metrics(min_soc, final_soc, **kw):
    # zephyr-class starts and (here) ends at the band's floor: its total energy is its battery's
    cap_kwh = load_scenario("zephyr-class").battery.capacity_wh / 1000.0
    m = dict(min_soc_pct=min_soc, final_soc_pct=final_soc, battery_ok=min_soc >= 10, station_ok=True,
             altitude_ok=True, stall_time_pct=0.0, unserved_energy_kwh=0.0,
             initial_total_energy_kwh=0.6 * cap_kwh, final_total_energy_kwh=final_soc / 100.0 * cap_kwh)  # fmt: skip
    m.update(kw)
    return m


def test_the_margin_is_the_dawn_margin_of_a_day_that_repeats():
    sc = load_scenario("zephyr-class")  # periodic, 60 % at the start, 10 % floor
    j = cs.judge(sc, _metrics(12.0, 60.0))
    assert j["margin_pp"] == pytest.approx(2.0) and j["feasible"] and j["verdict"] == "feasible"
    assert cs.judge(sc, _metrics(12.0, 59.6))["margin_pp"] == pytest.approx(2.0)  # within 0.5 pp: it repeats
    short = cs.judge(sc, _metrics(12.0, 58.0))  # 1.5 pp short of repeating
    assert short["margin_pp"] == pytest.approx(-1.5) and short["verdict"] == "ends lower" and not short["feasible"]
    low = cs.judge(sc, _metrics(9.0, 61.0))
    assert low["margin_pp"] == pytest.approx(-1.0) and low["verdict"] == "SoC below floor"
    both = cs.judge(sc, _metrics(7.0, 57.0, station_ok=False))
    assert both["margin_pp"] == pytest.approx(-3.0) and both["verdict"] == "SoC below floor, ends lower, off station"
    assert cs.judge(sc.with_options(periodic=False), _metrics(12.0, 40.0))["margin_pp"] == pytest.approx(2.0)
    empty = cs.judge(sc, _metrics(0.0, 60.0, unserved_energy_kwh=0.3))
    assert not empty["survived"] and not empty["feasible"]


def test_a_lost_aircraft_is_a_row_with_its_error():
    events = (SimpleNamespace(ends_flight=False, detail="stall"), SimpleNamespace(ends_flight=True, detail="bank 75"))
    flight = SimpleNamespace(lost=True, flown_h=6.0, wall_s=3.0, events=events)
    kin = {"time_in_station_pct": 100.0, "avg_distance_km": 20.0, "min_soc_pct": 30.0}
    validation = SimpleNamespace(flight=flight, metrics={"time_in_station_pct": 100.0}, kinematic_metrics=kin,
                                 report={"verdict": {"flyable": False}})  # fmt: skip
    metrics, extra = cs._fdm_outcome(validation, planned_h=24.0)
    assert metrics["time_in_station_pct"] == pytest.approx(25.0)  # the 18 h after the loss count as outside
    assert extra["lost"] and extra["error"] == "aircraft lost at 6.00 h: bank 75" and not extra["flyable"]
    j = cs.judge(load_scenario("zephyr-class"), _metrics(40.0, 60.0), lost=True)
    assert not j["survived"] and j["verdict"] == "lost"


@pytest.mark.slow
def test_the_cases_of_one_situation_share_its_plan(tmp_path, monkeypatch):
    spec = load_spec(spec_file(tmp_path, QUICK))
    by = {(c["axes"]["latitude_deg"], c["axes"]["controller"], c["axes"]["truth_seed"]): c for c in spec.cases()}
    key = lambda *k: cs.plan_key(by[k])
    assert key(20, "nominal", 0) == key(20, "nominal", 1) == key(20, "replanning", 1)  # truth and controller
    assert len({key(20, "nominal", 0), key(20, "robust", 0), key(40, "nominal", 0)}) == 3
    made, real_plan = [], cs.plan
    monkeypatch.setattr(cs, "_PLANS", {})
    monkeypatch.setattr(cs, "plan", lambda *a: made.append(a[1]) or real_plan(*a))
    rows = [cs.run_case(by[k]) for k in [(20, "nominal", 0), (20, "replanning", 1), (20, "nominal", 1)]]
    assert made == ["nominal"] and len(cs._PLANS) == 1  # planned once for the three
    monkeypatch.setattr(cs, "_PLANS", {})
    fresh = cs.run_case(by[(20, "replanning", 1)])  # the plan made again gives the same row
    assert {k: fresh.get(k) for k in OUTCOME_KEYS} == {k: rows[1].get(k) for k in OUTCOME_KEYS}
    assert (
        rows[0]["plan_cost"] == rows[2]["plan_cost"] and rows[0]["avg_distance_km"] != rows[2]["avg_distance_km"]
    )  # other truths


# ---------------------------------------------------------------------------- on a real cluster

QUICK = 'latitude_deg = [20, 40]\ncontroller = ["nominal", "robust", "replanning"]\ntruth_seed = [0, 1]\n'


@pytest.mark.slow
def test_a_2_worker_cluster_gives_the_rows_of_the_cases_run_directly(client, tmp_path):
    info = client.run(lambda: os.environ.get("NUMBA_NUM_THREADS"))
    assert len(info) == 2 and set(info.values()) == {"1"}  # one numba thread per worker process
    spec = load_spec(spec_file(tmp_path, QUICK))
    result = run_campaign(spec, tmp_path / "out", client=client)
    assert (result.total, result.ran, result.failed, result.skipped) == (12, 12, 0, 0)
    rows, meta = read_results(tmp_path / "out" / "results.parquet")
    assert [r["case_id"] for r in rows] == [c["case_id"] for c in spec.cases()]  # in the spec's order
    assert meta["name"] == "t" and meta["digest"] == spec.digest
    assert len({r["worker"] for r in rows}) == 2  # both workers ran cases
    for case, row in zip(spec.cases(), rows):
        direct = cs.run_case(case)
        assert {k: row[k] for k in OUTCOME_KEYS} == {k: direct.get(k) for k in OUTCOME_KEYS}
        assert row["wall_s"] > 0 and row["submitted_unix"] <= row["started_unix"] <= row["received_unix"]
    assert {r["replans"] for r in rows if r["controller"] == "replanning"} == {1}
    assert len({r["min_soc_pct"] for r in rows}) > 1  # the truths, controllers and latitudes differ


@pytest.mark.slow
def test_a_rerun_skips_finished_cases_and_runs_the_missing_ones(client, tmp_path):
    spec = load_spec(spec_file(tmp_path, QUICK))
    out = tmp_path / "out"
    run_campaign(spec, out, client=client)
    rows, _ = read_results(out / "results.parquet")
    kept = rows[::3]  # as if the campaign had been interrupted
    write_atomic(out / "results.parquet", table_bytes(kept, table_schema(spec)))
    again = run_campaign(spec, out, client=client)
    assert (again.skipped, again.ran) == (len(kept), len(rows) - len(kept))
    after, _ = read_results(out / "results.parquet")
    assert [r["case_id"] for r in after] == [r["case_id"] for r in rows]
    by_id = {r["case_id"]: r for r in after}
    assert all(by_id[r["case_id"]] == r for r in kept)  # the finished rows are untouched
    assert run_campaign(spec, out, client=client).ran == 0  # nothing left
    # another spec into the same folder is refused; so is a folder another run is writing into
    other = load_spec(spec_file(tmp_path, QUICK.replace("[20, 40]", "[20, 30]"), name="u"))
    with pytest.raises(InputError, match="holds the campaign 't' of another spec"):
        run_campaign(other, out, client=client)
    with CampaignFolder(out, spec), pytest.raises(InputError, match="another campaign process is running"):
        run_campaign(spec, out, client=client)


@pytest.mark.slow
def test_a_case_that_raises_is_a_row_with_its_error(client, tmp_path):
    mine = tmp_path / "mine.toml"
    mine.write_text('base = "zephyr-class"\nname = "mine"\n')
    spec = load_spec(spec_file(tmp_path, "latitude_deg = [20, 40]", scenario=f'["zephyr-class", "{mine}"]'))
    mine.unlink()  # gone after the check: every case on it fails where it runs
    result = run_campaign(spec, tmp_path / "out", client=client)
    rows, _ = read_results(tmp_path / "out" / "results.parquet")
    assert (result.ran, result.failed) == (4, 2)
    failed = [r for r in rows if r["error"]]
    assert all(r["scenario"] == str(mine) and "no such scenario file" in r["error"] for r in failed)
    assert all(not r["survived"] and r["time_in_station_pct"] is None for r in failed)
    assert all(r["error"] == "" and r["time_in_station_pct"] is not None for r in rows if r not in failed)
    mine.write_text('base = "zephyr-class"\nname = "mine"\n')
    assert run_campaign(spec, tmp_path / "out", client=client).ran == 0  # failed cases are finished cases
    retried = run_campaign(spec, tmp_path / "out", client=client, retry_failed=True)
    assert (retried.ran, retried.failed) == (2, 0)
    assert not any(r["error"] for r in read_results(tmp_path / "out" / "results.parquet")[0])


@pytest.mark.slow
def test_at_most_a_window_of_tasks_is_with_the_cluster(client, tmp_path):
    # a case is submitted only after a batch was received: the spans [submitted, received]
    # of the cases never overlap more than the window, however fast the machine is
    spec = load_spec(spec_file(tmp_path, "latitude_deg = { range = [0, 60, 2] }"))
    got = []
    run_cases(client, spec.cases(), got.extend, task=lambda case: {"case_id": case["case_id"]}, window=3)
    assert sorted(r["case_id"] for r in got) == sorted(c["case_id"] for c in spec.cases())
    spans = [(r["submitted_unix"], r["received_unix"]) for r in got]
    assert all(a <= b for a, b in spans)
    assert max(sum(a <= t < b for a, b in spans) for t, _ in spans) <= 3


@pytest.mark.slow
def test_a_task_that_raises_on_the_worker_is_a_row(client, tmp_path):
    spec = load_spec(spec_file(tmp_path, "latitude_deg = [20, 40]"))
    got = []
    run_cases(client, spec.cases(), got.extend, task=operator.itemgetter("no such key"))
    assert len(got) == 2 and all(r["error"] == "KeyError: 'no such key'" and not r["survived"] for r in got)
    assert {r["case_id"] for r in got} == {c["case_id"] for c in spec.cases()}


@pytest.mark.slow
@pytest.mark.parametrize("days", [None, 3], ids=["2h", "3days"])
def test_ctrl_c_keeps_every_finished_row_and_the_rerun_resumes(tmp_path, days):
    # a worker preload (tests/campaign_gate.py) lets exactly two cases run until the test
    # releases the rest: the signal comes while 28 cases wait, however fast the machine is;
    # with days, each case is a 2 h plan flown for 3 days to its first failure
    settings = "[settings]\nhours = 2\n" + (f"days = {days}\n" if days else "")
    path = spec_file(tmp_path, "latitude_deg = { range = [0, 60, 2] }", settings=settings)
    out, gate = tmp_path / "out", tmp_path / "gate"
    gate.mkdir()
    preload = os.path.join(os.path.dirname(__file__), "campaign_gate.py")
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__PRELOAD": json.dumps([preload]),
           "AETHER_GATE_DIR": str(gate), "AETHER_GATE_OPEN": "2"}  # fmt: skip
    cmd = [sys.executable, "-m", "aether_fdm.campaign", str(path), "--out", str(out), "--workers", "2", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=env)  # fmt: skip
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "results.parquet").exists() and len(read_results(out / "results.parquet")[0]) >= 2:
            break
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()[1]
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=600)  # a hang guard: closing the cluster takes seconds
    rows, _ = read_results(out / "results.parquet")
    assert proc.returncode == 130, err
    assert err.splitlines()[-1] == (
        f"interrupted: {len(rows)} finished cases kept in {out / 'results.parquet'}; run the same command again to "
        "resume"
    )
    assert "Traceback" not in err  # the workers ignore the interrupt; the runner closes them
    assert len(rows) == 2 and all(r["error"] == "" and r["wall_s"] > 0 for r in rows)
    (gate / "release").touch()
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr
    after, _ = read_results(out / "results.parquet")
    assert len(after) == 30 and all(r in after for r in rows)
    assert len({r["case_id"] for r in after}) == 30  # none lost, none repeated
    if days:
        assert all(r["error"] == "" and 0 < r["endurance_days"] <= days + 1e-9 for r in after)
        assert all(len(json.loads(r["day_min_soc_pct"])) == math.ceil(r["endurance_days"] - 1e-9) for r in after)
    assert (out / "spec.toml").read_text() == path.read_text()
    assert (out / "report" / "report.md").exists()


# ---------------------------------------------------------------------------- the report


def _row(case_id, **kw):
    row = {"case_id": case_id, "scenario": "zephyr-class", "controller": "nominal", "model": "kinematic",
           "seed": 0, "truth_seed": 0, "error": "", "time_in_station_pct": 100.0, "avg_distance_km": 20.0,
           "min_soc_pct": 12.0, "final_soc_pct": 60.0, "survived": True, "wall_s": 10.0, "verdict": "feasible",
           "daylight_h": 12.0, "harvest_kwh": 40.0, "consumed_energy_kwh": 22.0}  # fmt: skip
    row.update(kw)
    if "feasible" not in row:
        row["feasible"] = row["margin_pp"] >= 0
    return row


def test_feasibility_map_cells_and_boundary():
    lats, days = (0.0, 20.0, 40.0), (80.0, 172.0, 355.0)
    rows = []
    for i, lat in enumerate(lats):
        for j, day in enumerate(days):
            margin = 1.5 - i * (1.0 + abs(j - 1))  # best in June and near the equator
            rows += [_row(f"{i}{j}{k}", latitude_deg=lat, day_of_year=day, margin_pp=margin + 0.1 * k) for k in (0, 1)]
    rows.append(_row("x", latitude_deg=40.0, day_of_year=355.0, error="boom", margin_pp=None,
                     time_in_station_pct=None, feasible=False, survived=False))  # fmt: skip
    ((key, (la, da, margin, share)),) = feasibility_grids(rows).items()
    assert key == ("nominal", "kinematic") and list(la) == list(lats) and list(da) == list(days)
    assert margin[0, 0] == pytest.approx(1.55) and margin[2, 0] == pytest.approx(-2.45)  # median of the cell
    assert share[2, 2] == pytest.approx(0.0) and share[1, 1] == pytest.approx(1.0)
    ok = share >= 0.5
    assert ok.tolist() == [[True, True, True], [False, True, False], [False, False, False]]
    segs = set(boundary_segments(share))
    # between (1,0)|(1,1) and (1,1)|(1,2); below row 1 at column 1; above row 1 at columns 0 and 2
    assert segs == {((1, 1), (2, 1)), ((1, 2), (2, 2)), ((2, 1), (2, 2)), ((1, 0), (1, 1)), ((1, 2), (1, 3))}


def test_sensitivity_ranks_the_parameters_by_their_span():
    rows = [_row("b", margin_pp=1.0, **{"aircraft.cd0": None, "battery.usable_fraction": None})]
    for v, m in ((0.012, 1.6), (0.018, 0.4), (0.020, -0.2)):
        rows.append(_row(f"c{v}", margin_pp=m, **{"aircraft.cd0": v, "battery.usable_fraction": None}))
    for v, m in ((80.0, 0.2), (95.0, 1.3)):
        rows.append(_row(f"u{v}", margin_pp=m, **{"aircraft.cd0": None, "battery.usable_fraction": v}))
    ((key, (base, ranked)),) = sensitivity(rows, ["aircraft.cd0", "battery.usable_fraction"]).items()
    assert base == pytest.approx(1.0)
    assert [e["parameter"] for e in ranked] == ["aircraft.cd0", "battery.usable_fraction"]
    assert ranked[0]["span"] == pytest.approx(1.8) and ranked[1]["span"] == pytest.approx(1.1)
    assert ranked[0]["low"] == (0.012, 1.6) and ranked[0]["high"] == (0.020, -0.2) and ranked[0]["reference"] is None
    # a product design: the reference is each parameter's most frequent value (ties: the middle one)
    prod = [_row(f"p{a}{b}", margin_pp=a * 10 - b, **{"x.a": a, "x.b": b}) for a in (0.1, 0.2, 0.3) for b in (1, 2)]
    ((_, (base, ranked)),) = sensitivity(prod, ["x.a", "x.b"]).items()
    assert base == pytest.approx(2.0 - 2) and [e["parameter"] for e in ranked] == ["x.a", "x.b"]


def test_the_report_redraws_from_a_results_file(tmp_path, capsys):
    axes = "latitude_deg = [10, 30]\nday_of_year = [80, 172]\naircraft.cd0 = [0.015, 0.02]\n"
    spec = load_spec(spec_file(tmp_path, axes), check=False)
    rows = []
    for c in spec.cases():
        a, cd0 = c["axes"], c["parameters"]["aircraft.cd0"]
        margin = 3.0 - a["latitude_deg"] / 10 - 100 * (cd0 - 0.015) - (a["day_of_year"] == 80)
        rows.append(_row(c["case_id"], **{**a, **c["parameters"]}, margin_pp=margin, min_soc_pct=10 + margin,
                         time_in_station_pct=100 - abs(margin)))  # fmt: skip
    rows[-1].update(error="RuntimeError: boom", margin_pp=None, time_in_station_pct=None, feasible=False,
                    survived=False)  # fmt: skip
    path = tmp_path / "results.parquet"
    write_atomic(path, table_bytes(rows, table_schema(spec)))
    status, out, _ = cli(["--report", path], capsys)
    assert status == 0 and f"wrote {tmp_path / 'report'}/" in out
    files = sorted(os.listdir(tmp_path / "report"))
    assert files == [".aether-run.json", "feasibility_map.png", "report.md", "sensitivity.png", "summary.csv",
                     "twr50_cdf.png"]  # fmt: skip
    lines = (tmp_path / "report" / "summary.csv").read_text().splitlines()
    head, values = lines[0].split(","), dict(zip(lines[0].split(","), lines[1].split(",")))
    assert head[:4] == ["controller", "model", "cases", "failed"] and values["cases"] == "8" and values["failed"] == "1"
    flew = [r for r in rows if r["margin_pp"] is not None]
    assert float(values["twr50_median_pct"]) == pytest.approx(np.median([r["time_in_station_pct"] for r in flew]))
    assert float(values["twr50_p10_pct"]) == pytest.approx(np.percentile([r["time_in_station_pct"] for r in flew], 10))
    assert float(values["margin_worst_pp"]) == pytest.approx(min(r["margin_pp"] for r in flew))
    assert float(values["survived_pct"]) == pytest.approx(100 * 7 / 8)
    md = (tmp_path / "report" / "report.md").read_text()
    assert "## Feasibility map" in md and "## Sensitivity" in md and "RuntimeError: boom" in md
    # again into another folder, from the table alone
    status, _, _ = cli(["--report", path, "--out", tmp_path / "again"], capsys)
    assert status == 0 and (tmp_path / "again" / "report.md").read_text() == md
    assert summary(rows)[0]["failed"] == 1


def test_the_report_flies_a_fleet_on_any_table_of_days_aloft(tmp_path, capsys):
    # a table of missions of days without a [fleet] table (as the envelope's): --fleet SPEC
    # applies SPEC's; 10 days aloft every launch day, the hand calendar of tests/test_fleet.py
    axes = "latitude_deg = [32.7]\nday_of_year = [15, 196]\n"
    spec = load_spec(spec_file(tmp_path, axes, settings="[settings]\ndays = 10\n"), check=False)
    rows = [_row(c["case_id"], **c["axes"], margin_pp=1.0, endurance_days=10.0, failure_kind="battery",
                 worst_day=10, worst_day_min_soc_pct=9.9) for c in spec.cases()]  # fmt: skip
    path = tmp_path / "results.parquet"
    write_atomic(path, table_bytes(rows, table_schema(spec)))
    status, _, _ = cli(["--report", path], capsys)
    assert status == 0 and "fleet" not in (tmp_path / "report" / "report.md").read_text()
    hand = "[fleet]\ntransit_days = 1.0\nreturn_days = 1.0\nturnaround_days = 3.0\n"
    hand += "handoff_days = 0.5\nmax_aircraft = 5\n"
    fleet = spec_file(tmp_path, "", settings=f"[settings]\ndays = 10\n{hand}", name="hand")
    status, _, _ = cli(["--report", path, "--fleet", fleet], capsys)
    md = (tmp_path / "report" / "report.md").read_text()
    assert status == 0 and "## The fleet a station needs all year" in md
    assert "| 2 / 2 / 2 |" in md and "1: 64.4 %" in md  # 235 of 365 days with one aircraft, all with two
    assert (tmp_path / "report" / "fleet_year.png").exists()
    # a spec without [fleet], --fleet without --report, a table with no missions of days
    for args, message in (
        (["--report", path, "--fleet", spec_file(tmp_path, axes, name="plain")], "no [fleet] table"),
        (["t.toml", "--fleet", fleet], "--fleet: only with --report"),
        (["--report", _table_without_days(tmp_path), "--fleet", fleet], "no missions of days"),
    ):
        status, _, err = cli(args, capsys)
        assert status == 2 and message in err and err.count("\n") == 1, err


def _table_without_days(tmp_path):
    spec = load_spec(spec_file(tmp_path, "latitude_deg = [10]\n", name="nodays"), check=False)
    path = tmp_path / "nodays.parquet"
    write_atomic(path, table_bytes([_row(c["case_id"], **c["axes"], margin_pp=1.0) for c in spec.cases()],
                                   table_schema(spec)))  # fmt: skip
    return path


def test_a_file_that_is_not_a_results_table_is_refused(tmp_path, capsys):
    (tmp_path / "x.parquet").write_text("not parquet")
    status, _, err = cli(["--report", tmp_path / "x.parquet"], capsys)
    assert status == 2 and "not a Parquet file" in err and err.count("\n") == 1
    status, _, err = cli(["--report", tmp_path / "none.parquet"], capsys)
    assert status == 2 and "no such results table" in err


def test_shipped_season_spec_reproduces_the_old_sweep():
    spec = load_spec("season")
    days = [c["axes"]["day_of_year"] for c in spec.cases()]
    assert days == [80.0, 172.0, 266.0, 355.0]
    sc = cs.build_scenario(spec.cases()[1])
    assert sc.cost.periodic and sc.bounds.stall_aware and sc.sun.day_of_year == 172 and sc.station.latitude_deg == 32.7
    assert json.loads(json.dumps(spec.canonical())) == spec.canonical()  # the table's metadata holds it


def test_the_report_compares_6dof_cases_with_their_kinematic_replay():
    from aether_fdm.campaign.report import report_markdown

    rows = [
        _row(f"f{i}", model="6dof", margin_pp=1.0, min_soc_pct=12.0 + i, kin_min_soc_pct=11.0, avg_distance_km=22.0,
             kin_avg_distance_km=20.0, kin_time_in_station_pct=100.0, flyable=i != 2, lost=False, fdm_s=40.0 + i)
        for i in range(3)
    ]  # fmt: skip
    md = report_markdown("x", "", rows, {}, summary(rows), {}, {})
    assert "| nominal / 6dof | 3 | 0 | 2 of 3 | +0.00 pp | +2.00 pp | +10.0 % | 41 |" in md

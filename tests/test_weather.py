"""Wind fields of every kind, the forecast-error model, truths and ensembles, robust planning.

Hand values on grids, the error model's statistics over many draws, the seeds' streams,
profiles from files, the generative field's continuation above its top and past its 48 h,
the scenario's [wind] and [forecast] sections, and the commands under forecast error.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import aether_fdm as ae
from aether_fdm.errors import InputError
from aether_fdm.evaluation.truths import distribution, evaluate_on_truths
from aether_fdm.planning.planner import optimize_schedule, parse_risk, risk_measure
from aether_fdm.winds import GridAxes, GridWind, LinearShearWind, WindSet, build_weather, vae
from aether_fdm.winds import generative as gen
from aether_fdm.winds.fields import GRID, wind_velocity
from aether_fdm.winds.forecast_error import DEFAULT_LEAD_TIME, error_values, unit_draw, unit_values
from aether_fdm.winds.profile import read_profile
from aether_fdm.winds.weather import MEMBER, TRUTH

# ---------------------------------------------------------------------------- the gridded kind


def small_grid():
    """A 2 x 2 x 2 x 2 grid whose (north, east) = (f, -2 f) with f multilinear in t, z, x, y."""
    axes = GridAxes((0.0, 6.0, 2), (18000.0, 1000.0, 2), (-50e3, 100e3, 2), (-20e3, 40e3, 2))
    t, z, x, y = np.meshgrid(*axes.nodes(), indexing="ij")
    f = 1.0 + 0.5 * t + 0.004 * (z - 18000.0) + 3e-5 * x - 7e-5 * y + 1e-4 * t * (z - 18000.0) / 1000.0
    return GridWind(axes, np.stack([f, -2.0 * f], axis=-1)), axes


def test_grid_interpolation_is_exact_at_nodes_and_multilinear_at_midpoints():
    wind, axes = small_grid()
    for it, t in enumerate(axes.nodes()[0]):
        for iz, z in enumerate(axes.nodes()[1]):
            for ix, x in enumerate(axes.nodes()[2]):
                for iy, y in enumerate(axes.nodes()[3]):
                    n, e = wind.velocity_mps(x, y, z, t)
                    assert n == pytest.approx(float(wind.grid[it, iz, ix, iy, 0]), abs=1e-6)
                    assert e == pytest.approx(float(wind.grid[it, iz, ix, iy, 1]), abs=1e-6)
    # midpoint of the cell: the mean of the 16 corners; by hand f(3 h, 18.5 km, 0 m, 0 m)
    n, e = wind.velocity_mps(0.0, 0.0, 18500.0, 3.0)
    by_hand = 1.0 + 0.5 * 3 + 0.004 * 500 + 3e-5 * 0 - 7e-5 * 0 + 1e-4 * 3 * 0.5
    assert n == pytest.approx(by_hand, abs=1e-5) and e == pytest.approx(-2 * by_hand, abs=1e-5)
    assert n == pytest.approx(float(wind.grid[..., 0].mean()), abs=1e-5)


def test_grid_holds_its_edge_values_beyond_its_ends():
    wind, axes = small_grid()
    inside = wind.velocity_mps(50e3, 20e3, 19000.0, 6.0)
    assert wind.velocity_mps(500e3, 20e3, 25000.0, 40.0) == pytest.approx(inside, abs=1e-6)
    assert wind.velocity_mps(-9e5, -9e5, 0.0, -5.0) == pytest.approx(wind.velocity_mps(-50e3, -20e3, 18000.0, 0.0))


def test_compiled_scalar_call_equals_the_swarm_call():
    wind, _ = small_grid()
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-60e3, 60e3, (2, 50))
    z, t = rng.uniform(17500, 19500, 50), rng.uniform(-1, 7, 50)
    north, east = wind.velocity_mps(x, y, z, t)
    for i in range(50):
        n, e = wind_velocity(wind.kind, wind.params, wind.axes, wind.grid, x[i], y[i], z[i], t[i])
        assert (n, e) == (north[i], east[i])


def test_a_linear_shear_sampled_on_a_grid_is_linear_in_altitude():
    shear = LinearShearWind(20.0, 5.0, 6.0, 24.0, 0.005, 20000.0)
    axes = GridAxes.spanning((0, 24, 1), (17000, 23000, 250), (0, 0, 1), (0, 0, 1))
    grid = GridWind.sample(shear, axes)
    # altitude: exact (the field is linear in z); time: hourly nodes of a 24 h sine
    z = np.linspace(17000, 23000, 37)
    assert grid.velocity_mps(0, 0, z, 6.0)[0] == pytest.approx(shear.velocity_mps(0, 0, z, 6.0)[0], abs=1e-4)
    t = np.linspace(0, 24, 97)
    err = np.abs(grid.velocity_mps(0, 0, 20000.0, t)[0] - shear.velocity_mps(0, 0, 20000.0, t)[0])
    assert err.max() < 5.0 * (1 - math.cos(math.pi / 24)) + 1e-4  # chord error of a sine sampled hourly


@pytest.mark.slow
def test_a_wind_set_flies_each_member_as_a_single_field(seed):
    sc = seed.with_wind(error_model="lead-time")
    members = sc.weather.ensemble(3)
    schedule = ae.upwind_schedule(sc)
    summary, _ = ae.fly_swarm(sc, schedule.controls()[None], schedule.segment_h, wind=members)
    for m in range(3):
        one = GridWind(sc.weather.axes, members.grids[m])
        alone, _ = ae.fly_swarm(sc, schedule.controls()[None], schedule.segment_h, wind=one)
        np.testing.assert_array_equal(summary[0, m], alone[0])


# ---------------------------------------------------------------------------- forecast error


def test_error_std_at_issue_time_and_at_12_h_lead_matches_the_model():
    model = DEFAULT_LEAD_TIME
    axes = GridAxes.spanning((0, 13, 1), (19000, 21000, 250), (-100e3, 100e3, 50e3), (-100e3, 100e3, 50e3))
    draws = np.array([error_values(axes, model, 0.0, np.random.default_rng(k))[[0, 12], 4, 2, 2] for k in range(600)])
    rms = np.sqrt((draws**2).sum(axis=-1).mean(axis=0))  # RMS of the error vector
    assert rms[0] == pytest.approx(model.sigma_issue_mps, rel=0.1)  # about 1 m/s
    assert rms[1] == pytest.approx(model.sigma_reference_mps, rel=0.1)  # about 3.5 m/s
    assert model.sigma_mps(0.0) == pytest.approx(1.0) and model.sigma_mps(12 * 3600.0) == pytest.approx(3.5)
    # zero mean, components of equal variance, and correlated over an hour but not over days
    assert abs(draws.mean()) < 0.1
    assert draws[:, 1, 0].std() == pytest.approx(draws[:, 1, 1].std(), rel=0.15)


def test_the_separable_interpolation_equals_the_lattice_looked_up_node_by_node():
    # unit_values interpolates axis by axis; the same draw looked up at every node with the
    # wind grid's own multilinear lookup, rescaled by the variance lost at each node, must agree
    axes = GridAxes.spanning((3.5, 30.5, 1), (17000, 23000, 250), (-400e3, 400e3, 50e3), (-400e3, 400e3, 50e3))
    draw = unit_draw(axes, DEFAULT_LEAD_TIME, np.random.default_rng(7))
    lattice = [(c[0], c[1] - c[0], len(c)) for c in draw.coarse]
    packed = GridAxes(*lattice).packed()
    times = slice(5, 17)  # a slice of the grid gets the whole grid's values there
    got = unit_values(draw, times)
    nodes = (draw.nodes[0][times], *draw.nodes[1:])
    for _ in range(200):
        k = [np.random.default_rng(_).integers(len(n)) for n in nodes]
        t, z, x, y = (n[i] for n, i in zip(nodes, k))
        north, east = wind_velocity(GRID, np.zeros(1), packed, draw.field, x, y, z, t)
        var = 1.0
        for value, (c0, dc, n), scale in zip((t, z, x, y), lattice, draw.scales):
            f = min(max((value - c0) / dc, 0.0), n - 1)
            f -= min(math.floor(f), n - 2)
            rho = math.exp(-0.5 * (dc / scale) ** 2)
            var *= (1 - f) ** 2 + f**2 + 2 * f * (1 - f) * rho
        np.testing.assert_allclose(got[tuple(k)], np.array([north, east]) / math.sqrt(var), rtol=1e-12, atol=1e-12)
    scaled = unit_values(draw, times, np.arange(12.0))  # a factor per time node
    np.testing.assert_allclose(scaled, got * np.arange(12.0)[:, None, None, None, None], rtol=1e-12, atol=1e-15)


def test_error_is_smooth_in_time_and_space():
    axes = GridAxes.spanning((0, 48, 1), (18000, 22000, 250), (-400e3, 400e3, 50e3), (-400e3, 400e3, 50e3))
    e = error_values(axes, DEFAULT_LEAD_TIME, 0.0, np.random.default_rng(3))
    step_t = np.abs(np.diff(e[24:, 8, 8, 8, 0]))  # hourly steps at long lead (sigma ~ 4.5 m/s)
    assert step_t.max() < 1.5  # a 6 h correlation time: an hour moves it little
    step_x = np.abs(np.diff(e[24, 8, :, 8, 0]))  # 50 km steps, 300 km correlation
    assert step_x.max() < 2.0


def test_truths_and_members_come_from_separate_streams_and_repeat(seed):
    w = seed.with_wind(error_model="lead-time").weather
    t0, t1 = w.truth(0), w.truth(1)
    assert not np.array_equal(t0.grid, t1.grid)
    again = seed.with_wind(error_model="lead-time").weather.truth(0)
    np.testing.assert_array_equal(t0.grid, again.grid)  # a seed reproduces its truth
    members = w.ensemble(4)
    for m in range(4):
        for k in range(4):
            assert not np.array_equal(members.grids[m], w.truth(k).grid)
    assert TRUTH != MEMBER  # the roles key the streams: truth k and member k never share one


def test_without_an_error_model_the_truth_is_the_forecast(seed):
    w = seed.weather
    assert not w.has_error and w.truth(5) is w.forecast
    assert w.ensemble(16).size == 1  # the members collapse onto the forecast


def test_a_later_forecast_starts_close_to_the_truth_again(seed):
    w = seed.with_wind(error_model="lead-time").weather
    truth = w.truth(2)
    later = w.forecast_issued(12.0, truth_seed=2)
    t = np.array([12.0, 12.0, 12.0])
    x, y, z = np.array([0.0, 30e3, -20e3]), np.array([0.0, 10e3, 5e3]), np.full(3, 20000.0)
    d_later = np.hypot(*(np.subtract(later.velocity_mps(x, y, z, t), truth.velocity_mps(x, y, z, t))))
    d_first = np.hypot(*(np.subtract(w.forecast.velocity_mps(x, y, z, t), truth.velocity_mps(x, y, z, t))))
    assert d_later.mean() < d_first.mean()
    assert w.forecast_issued(0.0, 2) is w.forecast


# ---------------------------------------------------------------------------- profile files


def test_profile_csv_and_toml_give_the_same_field(tmp_path):
    csv_file = tmp_path / "sonde.csv"
    csv_file.write_text(
        "# radiosonde, wind toward north/east\n"
        "time_h,altitude_km,wind_north_mps,wind_east_mps\n"
        "0,18,1.0,-4.0\n0,20,2.0,-6.0\n0,22,3.0,-9.0\n"
        "12,18,0.0,-3.0\n12,20,1.0,-5.0\n12,22,2.0,-8.0\n"
    )
    toml_file = tmp_path / "bulletin.toml"
    toml_file.write_text(
        "time_h = [0.0, 12.0]\naltitude_km = [18.0, 20.0, 22.0]\n"
        "wind_north_mps = [[1.0, 2.0, 3.0], [0.0, 1.0, 2.0]]\n"
        "wind_east_mps = [[-4.0, -6.0, -9.0], [-3.0, -5.0, -8.0]]\n"
    )
    a, b = read_profile(csv_file), read_profile(toml_file)
    np.testing.assert_array_equal(a.grid, b.grid)
    assert a.velocity_mps(0, 0, 21000.0, 6.0) == pytest.approx((2.0, -7.0))  # midpoint in t and z
    assert a.velocity_mps(1e5, -3e5, 20000.0, 12.0) == pytest.approx((1.0, -5.0))  # uniform horizontally


def test_uneven_profile_rows_are_exact_on_the_rows(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("altitude_m,wind_north_kn,wind_east_mps\n18000,10,1\n19000,20,2\n21500,30,3\n")
    p = read_profile(f)
    kn = 1852 / 3600
    for z, n, e in ((18000, 10 * kn, 1), (19000, 20 * kn, 2), (21500, 30 * kn, 3)):
        assert p.velocity_mps(0, 0, z, 5.0) == pytest.approx((n, e), abs=1e-5)
    assert p.velocity_mps(0, 0, 20250, 0)[1] == pytest.approx(2.5, abs=1e-5)


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("a.csv", "altitude_km,wind_north_mps\n18,1\n", "wind east"),
        ("a.csv", "altitude_km,wind_north_mps,wind_east_mps\n18,1,2\n", "at least two altitudes"),
        ("a.csv", "altitude_km,wind_north_mps,wind_east_mps\n18,1,x\n20,1,2\n", "row 2: wind_east_mps"),
        ("a.csv", "time_h,altitude_km,wind_north_mps,wind_east_mps\n0,18,1,2\n0,20,1,2\n6,18,1,2\n", "incomplete"),
        ("a.csv", "altitude_km,wind_north_mps,wind_east_mps,foo\n18,1,2,3\n20,1,2,3\n", "foo: unknown column"),
        ("a.csv", "altitude_km,wind_north_mps,wind_east_mps\n18,1,2\n20,1,900\n", "exceeds"),
        ("a.toml", "altitude_km = [18, 20]\nwind_north_mps = [1]\nwind_east_mps = [1, 2]\n", "wind_north_mps"),
        ("a.toml", "altitude_km = [20, 18]\nwind_north_mps = [1, 2]\nwind_east_mps = [1, 2]\n", "ascending"),
        ("a.toml", "altitude_km = [18, 20\n", "invalid TOML"),
        ("a.toml", "altitude_km = " + "[" * 100000 + "]" * 100000 + "\n", "nested too deeply"),
        ("a.toml", "altitude_km = [" + "9" * 5000 + ", 2]\n", "invalid TOML"),
        ("a.txt", "hello", ".csv or .toml"),
    ],
)
def test_bad_profiles_are_one_line_errors_naming_the_file(tmp_path, name, text, message):
    f = tmp_path / name
    f.write_text(text)
    with pytest.raises(InputError, match=message) as err:
        read_profile(f)
    assert str(f) in str(err.value) and "\n" not in str(err.value)


# ---------------------------------------------------------------------------- generative


def test_generative_field_is_the_decoder_at_its_levels_and_continues_the_top_shear():
    wind = gen.generative_wind(3, 0.0, 24.0, 18000.0, 22000.0)
    north, east = vae.load_decoder().decode_ne(gen.latents(3, 1))
    z_levels = gen.level_altitudes_m()  # the order of PRESSURE_PA: index 0 is the top (50 hPa)
    for k in (0, 1, 2):  # the three top levels lie in the tabulated 17-23 km
        z = z_levels[k]
        got = wind.velocity_mps(0.0, 0.0, z, 6.0)
        # linear between the 250 m nodes around the level: within the curvature of a few m/s per km
        assert got[0] == pytest.approx(north[0, 1, k, 10, 10], abs=0.2)
        assert got[1] == pytest.approx(east[0, 1, k, 10, 10], abs=0.2)
    z_top, z_next = z_levels[0], z_levels[1]
    slope = (east[0, 1, 0, 10, 10] - east[0, 1, 1, 10, 10]) / (z_top - z_next)
    for dz in (500.0, 1400.0):
        expect = east[0, 1, 0, 10, 10] + slope * gen.SHEAR_DAMPING_M * (1 - math.exp(-dz / gen.SHEAR_DAMPING_M))
        assert wind.velocity_mps(0.0, 0.0, z_top + dz, 6.0)[1] == pytest.approx(expect, abs=0.3)


def test_the_vertical_tabulation_is_np_interp_column_by_column_to_the_bit():
    # every column at once must be numpy's own interpolation of each column, and the shear
    # continuation above the top written out, to the last bit (a truth's winds depend on it)
    level_z = gen.level_altitudes_m()[::-1]
    values = np.random.default_rng(2).normal(0.0, 10.0, size=(2, 3, 4, 10))
    z = np.concatenate([np.arange(12000.0, 26000.1, 250.0), level_z[[0, 4, 9]]])
    got = gen._vertical(values, level_z, z)
    for idx in np.ndindex(values.shape[:-1]):
        column = values[idx]
        expect = np.interp(z, level_z, column)
        slope = (column[-1] - column[-2]) / (level_z[-1] - level_z[-2])
        up = z > level_z[-1]
        expect[up] = column[-1] + slope * gen.SHEAR_DAMPING_M * (1.0 - np.exp(-(z[up] - level_z[-1]) / 2000.0))
        np.testing.assert_array_equal(got[idx], expect)


def test_generative_field_past_48_h_is_the_next_situation_without_jumps():
    wind = gen.generative_wind(5, 0.0, 72.0, 18000.0, 22000.0)
    t = np.arange(0.0, 90.0, 0.25)
    east = wind.velocity_mps(0.0, 0.0, 20000.0, t)[1]
    assert np.max(np.abs(np.diff(east))) < 1.5  # continuous: no step at the 42-48 h join
    _, e0 = vae.load_decoder().decode_ne(gen.latents(5, 2))
    # from 54 h on it is the second sample (its 12 h node), not the first one mirrored
    z_level = gen.level_altitudes_m()[1]
    assert wind.velocity_mps(0.0, 0.0, z_level, 54.0)[1] == pytest.approx(e0[1, 2, 1, 10, 10], abs=0.3)


def test_a_wind_seed_reproduces_its_situation_and_another_differs():
    a = gen.generative_wind(1, 0.0, 24.0, 18000.0, 22000.0)
    b = gen.generative_wind(1, 0.0, 24.0, 18000.0, 22000.0)
    c = gen.generative_wind(2, 0.0, 24.0, 18000.0, 22000.0)
    np.testing.assert_array_equal(a.grid, b.grid)
    assert np.abs(a.grid - c.grid).max() > 1.0


# ---------------------------------------------------------------------------- scenarios


def write_scenario(tmp_path, body, name="s.toml"):
    f = tmp_path / name
    f.write_text('base = "zephyr-class"\nname = "test"\n' + body)
    return f


def test_scenario_wind_kinds_and_the_default_error_model(tmp_path):
    prof = tmp_path / "winds" / "p.csv"
    prof.parent.mkdir()
    prof.write_text("altitude_km,wind_north_mps,wind_east_mps\n17,0,-5\n23,0,-9\n")
    sc = ae.load_scenario(write_scenario(tmp_path, '[wind]\nkind = "profile"\npath = "winds/p.csv"\n'))
    assert sc.wind.kind == "profile" and sc.forecast_error_model == "lead-time"  # on by default
    assert sc.weather.forecast.velocity_mps(0, 0, 20000.0, 3.0) == pytest.approx((0.0, -7.0))
    gen_sc = ae.load_scenario(write_scenario(tmp_path, '[wind]\nkind = "generative"\nwind_seed = 4\n', "g.toml"))
    assert gen_sc.wind.wind_seed == 4 and gen_sc.weather.has_error
    off = ae.load_scenario(
        write_scenario(
            tmp_path, '[wind]\nkind = "generative"\nwind_seed = 4\n[forecast]\nerror_model = "none"\n', "n.toml"
        )
    )
    assert not off.weather.has_error
    assert not ae.load_scenario("zephyr-class").weather.has_error  # linear-shear: off by default


@pytest.mark.parametrize(
    "body, message",
    [
        ('[wind]\nkind = "jetstream"\n', 'unknown kind "jetstream" (known: "linear-shear", "profile", "era5"'),
        ('[wind]\nkind = "generative"\n', "wind.wind_seed: missing"),
        ('[wind]\nkind = "profile"\npath = "nowhere.csv"\n', "wind.path: no such wind file"),
        ('[wind]\nkind = "generative"\nwind_seed = 1\npath = "x.csv"\n', "wind.path: not used by the generative"),
        ('[wind]\nmodel = "linear-shear"\n', "renamed to wind.kind"),
        ('[forecast]\nerror_model = "perfect"\n', 'unknown model "perfect"'),
        ("[forecast]\nsigma_issue = 1.0\n", "forecast.sigma_issue: missing unit"),
        ('[forecast]\nsigma_reference = { value = 0.5, unit = "m/s" }\n', "sigma_issue < sigma_reference"),
        ('[forecast]\ncorrelation_length = { value = 0.1, unit = "km" }\n', "correlation_length: must be in"),
        ('[mission]\nstart_utc = "yesterday"\n', "mission.start_utc: expected an ISO 8601"),
        ('[mission]\nstart_utc = "2024-06-20T07:38:00"\n', "give the time zone"),
    ],
)
def test_bad_wind_and_forecast_sections_name_the_key(tmp_path, body, message):
    f = write_scenario(tmp_path, body)
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")) as err:
        ae.load_scenario(f)
    assert str(f) in str(err.value)


def test_start_utc_sets_the_solar_clock_and_the_date(tmp_path):
    # 07:38 UTC at 114.4 W is 00:00 local mean time; the equation of time (-1.5 min on 20 June) takes it to 23:59
    sc = ae.load_scenario(write_scenario(tmp_path, '[mission]\nstart_utc = "2024-06-20T07:38:00Z"\n'))
    assert sc.mission.start_utc == "2024-06-20T07:38:00Z"
    assert sc.mission.start_time_h == pytest.approx(24 - 1.5 / 60, abs=0.02)
    assert sc.sun.day_of_year == 171.0  # still 19 June in local solar time (2024 is a leap year)


def test_load_wind_and_with_wind_from_a_notebook(tmp_path):
    sc = ae.load_scenario("zephyr-class")
    field = ae.load_wind("generative", sc, wind_seed=2)
    assert field.grid.shape[1:] == (25, 21, 21, 2)
    assert sc.with_wind("generative", 2).weather.forecast.grid.tobytes() == field.grid.tobytes()
    with pytest.raises(InputError, match="neither a wind kind"):
        sc.with_wind("nonsense")


# ---------------------------------------------------------------------------- robust planning


def test_risk_measures():
    c = np.array([[1.0, 2.0, 3.0, 10.0]])
    assert risk_measure(c, parse_risk("mean"))[0] == 4.0
    assert risk_measure(c, parse_risk("worst"))[0] == 10.0
    assert risk_measure(c, parse_risk("cvar:0.75"))[0] == pytest.approx(10.0)  # the worst quarter: one member
    assert risk_measure(c, parse_risk("cvar:0.5"))[0] == pytest.approx(6.5)  # the worst half
    assert risk_measure(c, parse_risk("cvar:0.6"))[0] == pytest.approx((10 + 3 * 0.6) / 1.6)  # fractional
    for bad in ("cvar:1", "cvar:0", "cvar:x", "median"):
        with pytest.raises(InputError, match="--risk"):
            parse_risk(bad)


@pytest.mark.slow
def test_robust_planner_with_one_member_is_the_nominal_planner(seed):
    sc = seed.with_options(particles=8, iterations=5).with_wind(error_model="lead-time")
    nominal = optimize_schedule(sc, seed=1)
    robust = optimize_schedule(sc, seed=1, members=1, risk="cvar:0.9")
    np.testing.assert_array_equal(nominal.x, robust.x)
    assert nominal.fun == robust.fun


def test_robust_cost_is_the_risk_over_member_costs(seed):
    sc = seed.with_wind(error_model="lead-time")
    members = sc.weather.ensemble(4)
    schedule = ae.upwind_schedule(sc)
    from aether_fdm.planning.planner import swarm_cost

    x = schedule.controls().ravel()[None]
    per_member = [swarm_cost(sc, schedule.segment_h, wind=GridWind(sc.weather.axes, g))(x)[0] for g in members.grids]
    worst = swarm_cost(sc, schedule.segment_h, wind=members, risk=parse_risk("worst"))(
        schedule.controls().ravel()[None]
    )
    assert worst[0] == pytest.approx(max(per_member))


def test_distribution_is_on_the_bad_side():
    d = distribution(np.arange(11.0), "low")
    assert d == {"median": 5.0, "p10": 1.0, "worst": 0.0}
    d = distribution(np.arange(11.0), "high")
    assert d == {"median": 5.0, "p10": 9.0, "worst": 10.0}


def test_truth_evaluation_of_the_seed_under_forecast_error(seed):
    sc = seed.with_wind(error_model="lead-time")
    ev = evaluate_on_truths(sc, ae.upwind_schedule(sc), 5)
    s = ev.summary()
    assert s["count"] == 5 and s["seeds"] == [0, 1, 2, 3, 4]
    flights = [m["avg_distance_km"] for m in ev.metrics]
    assert len(set(flights)) == 5  # every truth differs
    assert s["avg_distance_km"]["worst"] == max(flights)


# ---------------------------------------------------------------------------- the commands


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, cwd=cwd)


@pytest.mark.slow
def test_optimize_robust_then_simulate_in_a_truth_end_to_end(tmp_path):
    out = tmp_path / "plan"
    r = run_cli(
        "aether_fdm.optimize", "--scenario", "zephyr-class", "--wind", "generative", "--wind-seed", "2",
        "--members", "3", "--particles", "8", "--iterations", "3", "--eval-truths", "4", "--out", str(out), "--quiet",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    best = json.loads((out / "best.json").read_text())
    assert best["planning"]["wind"] == {"kind": "generative", "error_model": "lead-time", "wind_seed": 2}
    assert best["planning"]["members"] == 3 and best["planning"]["risk"] == "cvar:0.9"
    m = json.loads((out / "metrics.json").read_text())
    assert m["truths"]["count"] == 4 and m["truths"]["seeds"] == [0, 1, 2, 3]
    assert set(m["truths"]["time_in_station_pct"]) == {"median", "p10", "worst"}
    assert m["members"]["count"] == 3 and "survived_pct" in m["truths"]
    assert (out / "fig6_truths.png").stat().st_size > 10_000
    sim = tmp_path / "sim"
    r = run_cli("aether_fdm.simulate", "--schedule", str(out / "best.json"), "--truth-seed", "3", "--eval-truths", "4",
                "--out", str(sim), "--no-figures", "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = json.loads((sim / "metrics.json").read_text())
    assert s["weather"]["wind"]["wind_seed"] == 2 and s["weather"]["truth_seed"] == 3  # the planned wind, replayed
    assert s["avg_distance_km"] != s["forecast"]["avg_distance_km"]  # the truth is not the forecast
    assert s["forecast"]["avg_distance_km"] == pytest.approx(m["avg_distance_km"])  # the plan on its forecast


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, message",
    [
        (["--wind", "nowhere.nc"], "--wind: nowhere.nc: no such wind file"),
        (["--wind", "plan.docx"], "neither a wind kind"),
        (["--wind", "profile"], "needs a file"),
        (["--wind-seed", "3"], "--wind-seed: the linear-shear wind has no weather situations"),
        (["--risk", "cvar:2"], "--risk"),
    ],
)
def test_bad_wind_options_are_one_line_errors_and_write_nothing(tmp_path, args, message):
    out = tmp_path / "out"
    r = run_cli("aether_fdm.optimize", *args, "--out", str(out), "--no-figures", cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not out.exists()


@pytest.mark.slow
def test_a_wind_file_that_is_not_netcdf_is_refused_by_the_command(tmp_path):
    fake = tmp_path / "w.nc"
    fake.write_text("time,u,v\n0,1,2\n")
    r = run_cli("aether_fdm.optimize", "--wind", str(fake), "--out", str(tmp_path / "o"), "--no-figures")
    assert r.returncode == 2 and str(fake) in r.stderr and r.stderr.count("\n") == 1, r.stderr


@pytest.mark.slow
def test_missing_vae_weights_name_the_fetch_command(tmp_path):
    env = {"AETHER_FDM_CACHE_DIR": str(tmp_path / "empty"), "PATH": "/usr/bin:/bin"}
    r = subprocess.run(
        [sys.executable, "-m", "aether_fdm.optimize", "--wind", "generative", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        env={**env, "HOME": str(tmp_path)},
    )
    assert r.returncode == 2 and "python -m aether_fdm.winds fetch" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_build_weather_grid_covers_the_mission(seed):
    sc = seed.with_wind(error_model="lead-time")
    w = build_weather(sc.wind, sc.wind_request(), sc.forecast_error)
    t0, dt, nt = w.axes.time_h
    assert t0 <= sc.mission.start_time_h - 1 and t0 + dt * (nt - 1) >= sc.mission.start_time_h + 25
    assert isinstance(w.ensemble(2), WindSet) and w.ensemble(2).size == 2

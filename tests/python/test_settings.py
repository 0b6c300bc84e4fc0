"""One schema per config: the Python dataclasses are made from the C++ setting tables, their
defaults are what C++ holds, and every MD-RRT* parameter is an OMPL parameter that refuses a
bad value by name."""

import dataclasses
import math

import pytest

import rfppo
from rfppo import _core
from rfppo.envs import EnvConfig
from rfppo.flight import SAFETY_FILTER_SETTINGS
from rfppo.planner import PLANNER_PARAMS


def test_python_env_config_defaults_are_the_cpp_defaults_field_by_field():
    python = EnvConfig().to_native()
    cpp = _core.NativeEnvConfig({}).settings()  # a default-constructed C++ EnvConfig, read back
    assert list(python) == list(cpp)  # the same names, in the table's order
    for name, value in cpp.items():
        assert python[name] == (value if isinstance(value, str) else pytest.approx(value, rel=1e-15, abs=0)), name
    # and a config set from Python reads back the same through C++
    custom = dataclasses.replace(EnvConfig(), w_h=0.25, good_climb_deg=12.5, profile_ahead_m=(100.0, 300.0),
                                 threat_groups=3, safety_margin_m=50.0, dropout=0.0)
    back = _core.NativeEnvConfig(custom.to_native()).settings()
    assert back["w_h"] == 0.25 and math.isclose(back["good_climb_deg"], 12.5) and back["profile_ahead_m"] == [100.0, 300.0]
    assert back["threat_groups"] == 3 and back["safety_margin_m"] == 50.0 and back["dropout"] == 0.0


def test_safety_filter_and_planner_names_come_from_the_cpp_tables():
    assert SAFETY_FILTER_SETTINGS == {s["name"] for s in _core.safety_filter_settings()}
    assert {f"safety_{n}" for n in SAFETY_FILTER_SETTINGS} <= {f.name for f in dataclasses.fields(EnvConfig)}
    assert PLANNER_PARAMS == tuple(s["name"] for s in _core.md_rrt_star_settings())
    assert all(name in rfppo.MdRrtStar.__doc__ for name in PLANNER_PARAMS)
    assert all(f.name in EnvConfig.__doc__ for f in dataclasses.fields(EnvConfig))


def test_env_settings_out_of_range_or_of_the_wrong_type_are_refused_by_name():
    for key, value, word in (("dropout", 2.0, "env config 'dropout' must lie in \\[0, 1\\], got 2"),
                             ("threat_slots", 65, "'threat_slots' must lie in \\[0, 64\\]"),
                             ("w_h", "big", "'w_h' has the wrong type"), ("key_points", 1, "'key_points' must be true or false"),
                             ("threat_slots", 2.5, "'threat_slots' must be an integer"),
                             ("safety_horizon_steps", 0, "'safety_horizon_steps' must lie in \\[1, 1000\\]"),
                             ("profile_ahead_m", [1.0] * 65, "'profile_ahead_m' holds 65 entries"),
                             ("shield_weight", -1.0, "'shield_weight' must lie in"),
                             ("foresight_observation", 1, "'foresight_observation' must be true or false"),
                             ("edge_observation", "yes", "'edge_observation' must be true or false"),
                             ("edge_margin_m", -5.0, "'edge_margin_m' must lie in"),
                             ("nonsense", 1, "unknown env config 'nonsense'")):
        with pytest.raises(ValueError, match=word):
            _core.NativeEnvConfig({key: value})
    assert _core.NativeEnvConfig({"max_steps": 300.0}).settings()["max_steps"] == 300  # integral floats (YAML 3e2)


def test_every_md_rrt_star_parameter_is_an_ompl_parameter_that_refuses_a_bad_value_by_name(pyrenees):
    planner = rfppo.MdRrtStar(pyrenees)
    assert sorted(planner._native.ompl_params()) == sorted(PLANNER_PARAMS)
    table = {s["name"]: s for s in _core.md_rrt_star_settings()}
    for name, s in table.items():
        before = planner.get_param(name)
        bad = {"float": s["max"] * 10 + 1, "int": int(s["max"]) + 1, "bool": 2}[s["kind"]]
        with pytest.raises(ValueError, match=f"planner parameter '{name}'"):
            planner.set_param(name, bad)
        assert planner.get_param(name) == before, name  # refused: unchanged
    planner.set_param("goal_bias", 0.25)
    planner.set_param("informed", False)
    planner.set_param("steer_steps", 12)
    assert float(planner.get_param("goal_bias")) == 0.25 and planner.get_param("steer_steps") == "12"
    assert planner._native.settings()["informed"] is False
    with pytest.raises(ValueError, match="unknown planner parameter 'nope'"):
        planner.set_param("nope", 1)
    with pytest.raises(ValueError, match="unknown planner parameter 'nope'"):
        rfppo.MdRrtStar(pyrenees, nope=1)


_UNIT_SUFFIX = {"m": "_m", "s": "_s", "m/s": "_m_s", "deg": "_deg"}


@pytest.mark.parametrize("table, cls", [(_core.aircraft_settings, rfppo.Aircraft), (_core.field_settings, rfppo.FieldConfig)])
def test_aircraft_and_field_take_their_tables_names_each_with_its_unit_and_the_earlier_names(table, cls):
    settings = table()
    default = cls()
    for s in settings:
        if s["unit"] in _UNIT_SUFFIX:
            assert s["name"].endswith(_UNIT_SUFFIX[s["unit"]]) or f"{_UNIT_SUFFIX[s['unit']]}_" in s["name"], s["name"]
        value = getattr(default, s["name"])
        assert value == s["default"], s["name"]
        if s["kind"] == "float":
            other = 1.5 * s["default"] if s["default"] else 0.5
            changed = cls(**{s["name"]: other})  # set by its name, read back by its name
            assert getattr(changed, s["name"]) == pytest.approx(other, rel=1e-12)
            if s["earlier_name"]:  # the earlier name (without the unit) sets and reads the same setting
                assert getattr(cls(**{s["earlier_name"]: other}), s["name"]) == getattr(changed, s["name"])
                assert getattr(changed, s["earlier_name"]) == getattr(changed, s["name"])
                with pytest.raises(ValueError, match="given twice"):
                    cls(**{s["name"]: other, s["earlier_name"]: other})
    assert any(s["earlier_name"] for s in settings)


def test_scenario_settings_by_their_names_the_earlier_names_and_the_file_keeps_its_keys(pyrenees):
    names = {s["name"] for s in _core.scenario_settings()}
    assert {"dt_s", "sensor_range_m", "goal_radius_m", "band_low_m", "band_high_m", "dropout", "max_steps",
            "site_corridor", "terrain_corridor", "corridor_lookahead_m", "corridor_clearance_m", "corridor_length_factor",
            "corridor_threat_rule", "wind_east_m_s", "wind_north_m_s", "gust_sigma_m_s", "gust_length_m",
            "nav_horizontal_sigma_m", "nav_vertical_sigma_m", "nav_correlation_s", "terrain_margin_m", "track_coast_steps"} == names
    s = rfppo.Scenario.paper(3, pyrenees)
    new = rfppo.Scenario(pyrenees, s.start, s.goal, dt_s=2.0, sensor_range_m=5000.0, goal_radius_m=900.0,
                         band_m=(300.0, 700.0))
    old = rfppo.Scenario(pyrenees, s.start, s.goal, dt=2.0, sensor_range=5000.0, goal_radius=900.0, band=(300.0, 700.0))
    assert old.to_json() == new.to_json()
    assert (new.dt_s, new.sensor_range_m, new.goal_radius_m, tuple(new.band_m)) == (2.0, 5000.0, 900.0, (300.0, 700.0))
    assert (new.dt, new.sensor_range, new.goal_radius) == (new.dt_s, new.sensor_range_m, new.goal_radius_m)
    assert (new.native.band_low_m, new.native.band_high_m) == (300.0, 700.0)
    with pytest.raises(ValueError, match="given twice"):
        rfppo.Scenario(pyrenees, s.start, s.goal, dt_s=2.0, dt=3.0)
    with pytest.raises(TypeError, match="unexpected keyword argument 'dtt'"):
        rfppo.Scenario(pyrenees, s.start, s.goal, dtt=2.0)
    data = new.to_dict()  # the file format (rfppo-scenario/1) keeps its keys
    assert {"dt", "sensor_range", "goal_radius", "band"} <= set(data) and "influence_radius" in data["field"]
    assert "cruise_speed" in data["aircraft"] and "min_clearance" in data["aircraft"]
    assert rfppo.Scenario.from_dict(data, pyrenees).to_json() == new.to_json()

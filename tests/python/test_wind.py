"""Wind (docs/model.md 4.4): a scenario's wind and gusts round-trip through JSON and are refused
when impossible; the flown system keeps flying in 15 m/s of wind from every side; rfppo-plan and
rfppo-eval take it; JSBSim flies the same wind with its own turbulence."""

import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import rfppo
from rfppo.terrain import default_map_path

PLAN = shutil.which("rfppo-plan", path=os.path.dirname(sys.executable)) or shutil.which("rfppo-plan")


@pytest.fixture(scope="module")
def scenario(pyrenees):
    return rfppo.Scenario.paper(1_000_000, pyrenees)


def test_wind_round_trips_through_json_and_still_air_is_the_default(scenario, pyrenees):
    assert scenario.wind == {"east_m_s": 0.0, "north_m_s": 0.0, "gust_sigma_m_s": 0.0, "gust_length_m": 533.4}
    windy = scenario.with_wind(3.0, -4.0, "moderate")
    back = rfppo.Scenario.from_json(windy.to_json(), pyrenees)
    assert back.wind == windy.wind == {"east_m_s": 3.0, "north_m_s": -4.0, "gust_sigma_m_s": 3.0, "gust_length_m": 533.4}
    # from the west (270 deg) blows toward the east
    west = scenario.with_wind_from(15.0, 270.0)
    assert west.wind["east_m_s"] == pytest.approx(15.0) and west.wind["north_m_s"] == pytest.approx(0.0, abs=1e-9)
    # a direction per scenario drawn from its seed: the same each time, not the same for all
    assert scenario.with_wind_from(15.0).wind == scenario.with_wind_from(15.0).wind
    other = rfppo.Scenario.paper(1_000_001, pyrenees).with_wind_from(15.0)
    assert other.wind != scenario.with_wind_from(15.0).wind
    assert math.hypot(other.wind["east_m_s"], other.wind["north_m_s"]) == pytest.approx(15.0)


@pytest.mark.parametrize("args, word", [
    ((float("nan"), 0.0), "wind east"), ((150.0, 0.0), "wind east"), ((80.0, 80.0), "faster than 100"),
    ((0.0, 0.0, -1.0), "gust RMS"), ((0.0, 0.0, "violent"), "unknown gust severity 'violent'"),
    ((95.0, 0.0, 10.0), "0.8 x the cruise speed"),
])
def test_an_impossible_wind_is_a_clear_value_error(scenario, args, word):
    with pytest.raises(ValueError, match=word):
        scenario.with_wind(*args)


def test_still_air_flies_exactly_as_without_wind(scenario):
    policy = rfppo.PolicyController.load()
    a = rfppo.simulate(scenario, policy)
    b = rfppo.simulate(scenario.with_wind(0.0, 0.0), policy)
    np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.parametrize("from_deg", [0.0, 90.0, 180.0, 270.0])
def test_the_flown_system_keeps_flying_in_15_m_s_of_wind_from_every_side(scenario, from_deg):
    windy = scenario.with_wind_from(15.0, from_deg, "moderate")
    flight = rfppo.simulate(windy, rfppo.PolicyController.load())
    m = flight.metrics()
    assert flight.status == "reached_goal" and m["min_clearance_m"] >= 100.0, (from_deg, flight.status, m["min_clearance_m"])
    # it drifted: not the still-air flight
    still = rfppo.simulate(scenario, rfppo.PolicyController.load())
    assert len(flight.positions) != len(still.positions) or not np.allclose(flight.positions, still.positions)


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed on PATH")
def test_rfppo_plan_flies_in_the_wind_and_refuses_a_bad_one(tmp_path):
    base = [PLAN, default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--planner", "ifds"]
    out = subprocess.run(base + ["--wind", "15,270", "--gusts", "light"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["wind"]["east_m_s"] == pytest.approx(15.0) and summary["wind"]["gust_sigma_m_s"] == 1.5
    for bad, word in ((["--wind", "150,0"], "--wind SPEED must lie in [0, 100]"), (["--wind", "15"], "--wind expects 2"),
                      (["--gusts", "violent"], "unknown gust severity 'violent'")):
        out = subprocess.run(base + bad + ["--out", tmp_path / "r"], capture_output=True, text=True, timeout=60)
        assert out.returncode > 0 and word in out.stderr and out.stderr.count("\n") == 1, out.stderr
        assert not list(tmp_path.iterdir())


def test_rfppo_eval_flies_every_scenario_in_the_wind(tmp_path):
    from rfppo.evaluation.cli import main

    assert main(["--scenarios", "2", "--planners", "ifds", "--wind", "12,45", "--out", str(tmp_path / "e"),
                 "--no-html", "--quiet"]) == 0
    assert "wind 12 m/s from 45 deg" in (tmp_path / "e" / "report.md").read_text()
    assert main(["--scenarios", "2", "--planners", "ifds", "--wind", "x", "--out", str(tmp_path / "f"), "--quiet"]) != 0
    assert main(["--scenarios", "2", "--planners", "ifds", "--turbulence", "light", "--out", str(tmp_path / "g"),
                 "--quiet"]) != 0


def test_jsbsim_flies_a_transport_route_in_wind_and_turbulence(pyrenees):
    pytest.importorskip("jsbsim")
    from rfppo import jsbsim_judge

    scenario = rfppo.Scenario.generate(1_000_000, pyrenees, "medium-transport").with_wind_from(15.0, 300.0)
    flight = rfppo.simulate(scenario, rfppo.PolicyController.load(aircraft="medium-transport"))
    wind = (scenario.wind["east_m_s"], scenario.wind["north_m_s"])
    verdict = jsbsim_judge.fly_route(np.asarray(flight.positions), scenario.aircraft, pyrenees, wind_en_m_s=wind,
                                     turbulence="moderate", seed=1)
    assert verdict["reached_end"] and verdict["stall_s"] == 0.0, verdict
    assert verdict["min_height_above_terrain_m"] > 0.0
    calm = jsbsim_judge.fly_route(np.asarray(flight.positions), scenario.aircraft, pyrenees, wind_en_m_s=wind, seed=1)
    assert calm["cross_track_p95_m"] != verdict["cross_track_p95_m"]  # the turbulence did something
    with pytest.raises(ValueError, match="unknown turbulence severity"):
        jsbsim_judge.fly_route(np.asarray(flight.positions), scenario.aircraft, pyrenees, turbulence="violent")

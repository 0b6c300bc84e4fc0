"""The standalone rfppo-plan executable: outputs and clear errors."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import rfppo
from rfppo.terrain import default_map_path

# next to the interpreter (the venv bin, on PATH or not), else on PATH
PLAN = shutil.which("rfppo-plan", path=os.path.dirname(sys.executable)) or shutil.which("rfppo-plan")
pytestmark = pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed on PATH")


def run(*args, timeout=120):
    return subprocess.run([PLAN, *map(str, args)], capture_output=True, text=True, timeout=timeout)


def test_plans_and_writes_csv_and_geojson(tmp_path, pyrenees):
    threats = tmp_path / "threats.json"
    threats.write_text(json.dumps([{"center_lonlat": [1.16, 42.5, 1500], "semi_axes": [3000, 3000, 3000],
                                    "r_obs": 1500, "motion": {"kind": "sine", "direction": [1, 0],
                                                              "amplitude": 1000, "period": 200, "speed": 5}}]))
    out = run(default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl",
              "--threats", threats, "--time-limit", "0.5", "--seed", "4", "--out", tmp_path / "route")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    for key in ("found", "path_length_km", "max_climb_deg", "min_clearance_m", "planning_time_s", "nodes"):
        assert key in summary
    assert summary["found"] and summary["max_climb_deg"] <= 25.0 + 1e-9 and summary["min_clearance_m"] >= 100.0 - 1e-6
    rows = np.loadtxt(tmp_path / "route.csv", delimiter=",", skiprows=1)
    assert rows.shape[1] == 10 and abs(rows[0, 4] - 1.17) < 1e-6 and abs(rows[0, 5] - 42.05) < 1e-6
    geo = json.loads((tmp_path / "route.geojson").read_text())
    coords = np.array(geo["features"][0]["geometry"]["coordinates"])
    assert geo["features"][0]["geometry"]["type"] == "LineString" and coords.shape == (rows.shape[0], 3)
    # the CSV's metric positions are the map's: heights above ground re-computed agree
    x, y = pyrenees.to_xy(rows[:, 4], rows[:, 5])
    np.testing.assert_allclose(rows[:, 9], rows[:, 3] - pyrenees.height(x, y), atol=1.0)


@pytest.mark.parametrize("args, word", [
    ([], "DEM"),
    (["{map}"], "--start and --goal"),
    (["{map}", "--start", "1.1,42.1", "--goal", "1.1,42.9,500"], "3 finite"),
    (["{map}", "--start", "1.1,42.1,nan", "--goal", "1.1,42.9,500"], "finite"),
    (["{map}", "--start", "5,42.1,500", "--goal", "1.1,42.9,500"], "outside"),
    (["{map}", "--start", "1.1,42.1,500", "--goal", "1.1,42.9,500", "--time-limit", "0"], "time-limit"),
    (["{map}", "--start", "1.1,42.1,500", "--goal", "1.1,42.9,500", "--bogus"], "unknown option"),
    (["missing.tif", "--start", "1.1,42.1,500", "--goal", "1.1,42.9,500"], "missing.tif"),
    (["{map}", "--start", "1.1,42.1,10", "--goal", "1.1,42.9,500"], "under the ground"),
    (["{map}", "--start", "1.1,42.1,500", "--goal", "1.1,42.9,500", "--agl", "--threats", "nothere.json"], "nothere.json"),
    (["{map}", "--start", "1.1,42.1,500", "--goal", "1.1,42.9,500", "--agl", "--exposure-weight", "-1"],
     "--exposure-weight"),
])
def test_bad_arguments_exit_non_zero_with_a_message(args, word):
    out = run(*[a.format(map=default_map_path()) for a in args])
    assert out.returncode != 0 and out.returncode > 0  # an exit code, not a signal
    assert word in out.stderr, out.stderr


def test_bad_threat_files(tmp_path):
    for text, word in (("{not json", "not valid JSON"), ('[{"center": [0, 0]}]', "3 numbers"),
                       ('[{"center": [0, 0, 0], "semi_axes": [1, -1, 1]}]', "semi-axis"),
                       ('[{"center": [0, 0, 0], "semi_axes": [1, 1, 1], "motion": {"kind": "warp"}}]', "motion kind")):
        f = tmp_path / "t.json"
        f.write_text(text)
        out = run(default_map_path(), "--start", "1.1,42.1,500", "--goal", "1.1,42.9,500", "--agl", "--threats", f)
        assert out.returncode == 1 and word in out.stderr, (text, out.stderr)


def test_help():
    out = run("--help")
    assert out.returncode == 0 and "--start" in out.stdout and "--threats" in out.stdout


def test_a_large_transport_route_keeps_its_limits(tmp_path, pyrenees):
    out = run(default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--aircraft",
              "large-transport", "--time-limit", "3", "--seed", "2", "--out", tmp_path / "route")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    aircraft = rfppo.Aircraft.preset("large-transport")
    assert summary["found"] and summary["aircraft"] == "large-transport"
    assert summary["max_climb_deg"] <= aircraft.climb_limit_deg(0.0) + 1e-6 < 25.0
    assert summary["min_clearance_m"] >= aircraft.min_clearance_m - 1e-6
    bad = run(default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--aircraft", "b52")
    assert bad.returncode == 2 and "unknown aircraft preset 'b52'" in bad.stderr


def test_the_747_policy_flies_in_rfppo_plan_and_a_mismatch_is_refused(tmp_path):
    out = run(default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--planner",
              "rfppo", "--aircraft", "large-transport", "--out", tmp_path / "r")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["aircraft"] == "large-transport"
    paper_policy = os.path.join(os.path.dirname(rfppo.__file__), "data", "policy.safetensors")
    bad = run(default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--planner",
              "rfppo", "--aircraft", "large-transport", "--policy", paper_policy)
    assert bad.returncode != 0 and "trained for the aircraft preset 'paper', not --aircraft large-transport" in bad.stderr


def test_ifds_flies_either_ground_field_and_reports_exposure():
    args = (default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--planner", "ifds")
    paper, ahead = run(*args), run(*args, "--ground-field", "look-ahead")
    assert paper.returncode == 0 and ahead.returncode == 0, paper.stderr + ahead.stderr
    m_paper, m_ahead = json.loads(paper.stdout)["metrics"], json.loads(ahead.stdout)["metrics"]
    assert m_paper["path_length_km"] != m_ahead["path_length_km"]  # another ground field, another flight
    for key in ("agl_median_m", "agl_p90_m", "exposure_frac", "max_dive_deg", "climb_p99_deg"):
        assert key in m_ahead
    bad = run(*args, "--ground-field", "ahead")
    assert bad.returncode == 2 and "unknown ground field 'ahead'" in bad.stderr


def test_the_summary_carries_every_metric_of_a_flight(pyrenees):
    """rfppo-plan's metrics and Flight.metrics() are one table (rfppo/flight_metric_table.hpp):
    the summary had lost max_turn_rate_deg_s and max_climb_rate_deg_s."""
    out = run(default_map_path(), "--metric", "--agl", "--start", "7375,833,500", "--goal", "-4919,100075,500",
              "--planner", "ifds")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    scenario = rfppo.Scenario.paper(1, pyrenees)
    flight = rfppo.simulate(scenario, rfppo.IFDSController())
    assert set(summary["metrics"]) == set(flight.metrics())  # (JSON objects: keys sorted)
    assert [m["key"] for m in rfppo._core.flight_metric_table()] == list(flight.metrics())

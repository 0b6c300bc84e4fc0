"""rfppo-plan flies the learned policy in C++ (the same flights as rfppo.simulate), and writes
missions real parsers load: pymavlink for ArduPilot's .waypoints, QGroundControl's .plan fields,
fastkml for KML; the thinned legs clear the terrain and keep the climb limit; bad input is one
clear line, a non-zero exit and no file."""

import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import rfppo
from rfppo.policy import shipped_policy_path
from rfppo.scenario import threat_to_dict
from rfppo.terrain import default_map_path

PLAN = shutil.which("rfppo-plan", path=os.path.dirname(sys.executable)) or shutil.which("rfppo-plan")
pytestmark = pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed on PATH")


def run(*args, timeout=120):
    return subprocess.run([PLAN, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "RFPPO_POLICY": shipped_policy_path()})


def fly_in_cpp(tmp_path, scenario, *extra):
    threats = tmp_path / f"threats_{scenario.seed}.json"
    threats.write_text(json.dumps([threat_to_dict(t) for t in scenario.threats]))
    fmt = lambda v: ",".join(repr(float(x)) for x in v)  # noqa: E731 - exact metric coordinates
    out = run(default_map_path(), "--metric", "--start", fmt(scenario.start), "--goal", fmt(scenario.goal),
              "--threats", threats, "--seed", scenario.seed, "--planner", "rfppo", "--out", tmp_path / f"r{scenario.seed}",
              "--format", "csv", *extra)
    assert out.returncode in (0, 3), out.stderr
    rows = np.loadtxt(tmp_path / f"r{scenario.seed}.csv", delimiter=",", skiprows=1)
    return json.loads(out.stdout), rows


def test_the_cpp_closed_loop_flies_as_rfppo_simulate_on_10_test_seeds(tmp_path, pyrenees):
    controller = rfppo.PolicyController.load()
    largest = 0.0
    for seed in range(1_000_000, 1_000_010):
        scenario = rfppo.Scenario.paper(seed, pyrenees)
        flight = rfppo.simulate(scenario, controller)
        summary, rows = fly_in_cpp(tmp_path, scenario)
        assert rows.shape[0] == len(flight.positions), seed
        largest = max(largest, float(np.abs(rows[:, 1:4] - flight.positions).max()))
        assert summary["status"] == flight.status and summary["safety_filter"] is True
        assert summary["metrics"]["path_length_km"] == pytest.approx(flight.metrics()["path_length_km"], rel=1e-12)
    assert largest <= 1e-6, largest  # the CSV holds 15 digits: positions agree to far below a micrometre


def test_the_bare_policy_and_ifds_fly_from_the_command_line(tmp_path, pyrenees):
    scenario = rfppo.Scenario.paper(1_000_004, pyrenees)
    bare, rows = fly_in_cpp(tmp_path, scenario, "--no-safety-filter")
    flight = rfppo.simulate(scenario, rfppo.PolicyController.load(safety_filter=False))
    assert bare["safety_filter"] is False and np.abs(rows[:, 1:4] - flight.positions).max() <= 1e-6
    ifds = run(default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--planner", "ifds")
    assert ifds.returncode == 0, ifds.stderr
    assert json.loads(ifds.stdout)["metrics"]["reached_goal"]


def test_missions_load_in_real_parsers_and_their_legs_clear_the_terrain(tmp_path, pyrenees):
    prefix = tmp_path / "mission"
    out = run(default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--planner", "rfppo",
              "--out", prefix, "--format", "csv,kml,qgc,ardupilot", "--tolerance", "40")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    mission = summary["mission"]
    assert mission["max_cross_track_m"] <= 40.0 and mission["max_vertical_m"] <= 30.0
    assert mission["clearance_failures"] == 0 and mission["climb_failures"] == 0
    assert mission["turn_infeasible_waypoints"] == 0  # every fly-by turn fits its legs at R_min
    rows = np.loadtxt(f"{prefix}.csv", delimiter=",", skiprows=1)
    assert 2 < mission["waypoints"] < rows.shape[0] / 3  # thinned, not copied

    from pymavlink import mavwp  # ArduPilot's own mission loader

    loader = mavwp.MAVWPLoader()
    assert loader.load(f"{prefix}.waypoints") == mission["waypoints"]
    wps = [loader.wp(k) for k in range(loader.count())]
    assert all(w.frame == 0 and w.command == 16 for w in wps)  # MAV_FRAME_GLOBAL (MSL), NAV_WAYPOINT
    assert abs(wps[0].x - 42.05) < 1e-6 and abs(wps[0].y - 1.17) < 1e-6
    end, goal = pyrenees.to_xy(wps[-1].y, wps[-1].x), pyrenees.to_xy(1.15, 42.95)
    assert math.dist(end, goal) <= 1500.0  # the flight ends within the goal radius

    plan = json.loads((tmp_path / "mission.plan").read_text())
    assert plan["fileType"] == "Plan" and plan["version"] == 1
    assert set(plan) >= {"fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"}
    m = plan["mission"]
    assert m["version"] == 2 and len(m["plannedHomePosition"]) == 3 and len(m["items"]) == mission["waypoints"] - 1
    for k, item in enumerate(m["items"]):
        assert item["type"] == "SimpleItem" and item["command"] == 16 and item["frame"] == 0
        assert item["doJumpId"] == k + 1 and len(item["params"]) == 7 and item["Altitude"] == item["params"][6]
        assert item["AltitudeMode"] == 2  # absolute (AMSL)

    from fastkml import kml

    doc = kml.KML.parse(str(tmp_path / "mission.kml"))
    placemarks = list(doc.features[0].features)
    route = placemarks[0].geometry
    assert len(route.coords) == rows.shape[0] and len(placemarks) == 1 + mission["waypoints"]

    # every leg of the mission, re-checked here: exact clearance and climb limit on the real tile
    lat_lon_alt = np.array([(w.x, w.y, w.z) for w in wps])
    x, y = pyrenees.to_xy(lat_lon_alt[:, 1], lat_lon_alt[:, 0])
    points = np.column_stack([x, y, lat_lon_alt[:, 2]])
    clearance = pyrenees.clearance(points[:-1], points[1:])
    assert clearance.min() >= 100.0 - 0.5  # (waypoints written to 1 cm / 1e-8 deg)
    climb = np.degrees(np.arctan2(np.diff(points[:, 2]), np.linalg.norm(np.diff(points[:, :2], axis=0), axis=1)))
    assert np.abs(climb).max() <= 25.0 + 1e-3


@pytest.mark.parametrize("case", ["format", "version", "obs_size", "motion", "not_policy"])
def test_bad_input_is_one_line_a_non_zero_exit_and_nothing_written(tmp_path, case):
    from safetensors import safe_open
    from safetensors.numpy import load_file, save

    policy = shipped_policy_path()
    threats = tmp_path / "threats.json"
    threats.write_text("[]")
    if case in ("version", "obs_size"):
        with safe_open(policy, framework="numpy") as fh:
            metadata = dict(fh.metadata())
        tensors = load_file(policy)
        if case == "version":
            metadata["format"] = "rfppo-policy/2"
        else:
            doc = json.loads(metadata["policy"])
            # one threat slot (8 values) fewer than the weights were trained for (57)
            doc["env_config"]["threat_slots"] = 3
            doc["observation_size"] -= 8
            metadata["policy"] = json.dumps(doc)
        policy = tmp_path / "bad.policy.safetensors"
        policy.write_bytes(save(tensors, metadata=metadata))
    elif case == "not_policy":
        policy = tmp_path / "plain.safetensors"
        policy.write_bytes(save({"w": np.ones(2, np.float32)}))
    if case == "motion":
        threats.write_text(json.dumps([{"center_lonlat": [1.16, 42.5, 1500], "semi_axes": [3000, 3000, 3000],
                                        "motion": {"kind": "zigzag"}}]))
    args = [default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl", "--planner", "rfppo",
            "--policy", policy, "--threats", threats, "--out", tmp_path / "out",
            "--format", "csv,qgc,nonsense" if case == "format" else "csv,qgc"]
    out = run(*args)
    assert out.returncode != 0 and out.returncode > 0
    assert out.stderr.count("\n") == 1 and out.stderr.startswith("rfppo-plan: error:"), out.stderr
    word = {"format": "unknown format 'nonsense'", "version": "rfppo-policy/2", "obs_size": "57",
            "motion": "unknown motion kind 'zigzag'", "not_policy": "not an rfppo policy file"}[case]
    assert word in out.stderr, out.stderr
    assert not list(tmp_path.glob("out*")), "a file was written"
    assert out.stdout == ""


def test_the_python_api_reads_the_same_policy_file_and_refuses_a_foreign_one(tmp_path):
    policy = rfppo._core.PolicyFile.load(shipped_policy_path())
    assert policy.observation_size == 57 and policy.aircraft == "paper" and policy.rfppo_version
    controller = rfppo.PolicyController.load(shipped_policy_path())
    assert controller.env_config.w_h == pytest.approx(policy.env_config["w_h"])
    with pytest.raises(FileNotFoundError):
        rfppo._core.PolicyFile.load(str(tmp_path / "missing.policy.safetensors"))
    (tmp_path / "junk.safetensors").write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00{}      ")
    with pytest.raises(ValueError, match="junk.safetensors"):
        rfppo._core.PolicyFile.load(str(tmp_path / "junk.safetensors"))
    assert math.isfinite(controller.action(np.zeros(57, np.float32))[0])


def test_the_shipped_policy_is_found_beside_the_installed_program(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "RFPPO_POLICY"}
    out = subprocess.run([PLAN, default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl",
                          "--planner", "rfppo", "--max-steps", "20"], capture_output=True, text=True, timeout=120, env=env)
    if "none found beside rfppo-plan" in out.stderr:
        pytest.skip("rfppo-plan is not installed beside the package (a source-tree build)")
    assert out.returncode in (0, 3), out.stderr
    assert json.loads(out.stdout)["policy"].endswith(os.path.join("rfppo", "data", "policy.safetensors"))

"""Hostile files handed to rfppo-plan and the C++ readers (issue 35): each is refused with one
line, quickly and within a memory bound, and a failing run never replaces the last good outputs.
Every test here failed (crash, lost file, unbounded read, misleading message) before the fix."""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
import time

import numpy as np
import pytest

import rfppo
from rfppo.terrain import default_map_path

PLAN = shutil.which("rfppo-plan", path=os.path.dirname(sys.executable)) or shutil.which("rfppo-plan")
pytestmark = pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed on PATH")
SHIPPED_POLICY = os.path.join(os.path.dirname(rfppo.__file__), "data", "policy.safetensors")
# a route on the bundled map, metric and above ground (a shipped scenario's start and goal)
ROUTE = ["--metric", "--agl", "--start", "7375,833,500", "--goal", "-4919,100075,500"]
LIMIT_S, LIMIT_MB = 5.0, 300.0  # the bound for every refusal


def plan(*args, timeout=60):
    """rfppo-plan's (exit status, stdout, stderr) on the bundled map."""
    proc = subprocess.run([PLAN, default_map_path(), *map(str, args)], capture_output=True, text=True, timeout=timeout)
    return proc.returncode, proc.stdout, proc.stderr


# Measured from a fresh interpreter that only forks and execs the planner: a child's ru_maxrss
# includes the RSS of the process it was forked from (Linux keeps the pre-exec high-water mark), so
# measuring straight from pytest would count pytest's own memory.
_MEASURE = """
import json, os, sys, time
start = time.monotonic()
err_read, err_write = os.pipe()
pid = os.fork()
if pid == 0:
    os.close(err_read)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(err_write, 2)
    os.execv(sys.argv[1], sys.argv[1:])
os.close(err_write)
with os.fdopen(err_read) as fh:
    err = fh.read()
_, status, usage = os.wait4(pid, 0)
print(json.dumps([os.waitstatus_to_exitcode(status), time.monotonic() - start, usage.ru_maxrss / 1024, err]))
"""


def run_measured(*args):
    """rfppo-plan's (exit status, seconds, peak memory in MB of the planner process, stderr)."""
    out = subprocess.run([sys.executable, "-c", _MEASURE, PLAN, default_map_path(), *map(str, args)],
                         capture_output=True, text=True, timeout=60, env={"PATH": os.environ.get("PATH", "")})
    code, seconds, peak, err = json.loads(out.stdout)
    return code, seconds, peak, err


@pytest.fixture(scope="module")
def dem_load_s():
    """What loading the bundled map costs rfppo-plan on this machine now (a start off the map is
    refused right after it): refusals that need the map are timed beyond it."""
    _, seconds, _, err = run_measured("--metric", "--start", "1e7,0,0", "--goal", "0,0,0")
    assert "outside the terrain" in err, err
    return seconds


def one_line_error(err: str, *words: str) -> None:
    lines = [line for line in err.strip().splitlines() if line]
    assert len(lines) == 1 and lines[0].startswith("rfppo-plan: error: "), err
    for word in words:
        assert word in lines[0], err


# ---------------------------------------------------------------------- policy files


def _policy_parts(path=SHIPPED_POLICY):
    raw = open(path, "rb").read()
    (n,) = struct.unpack("<Q", raw[:8])
    return json.loads(raw[8:8 + n]), raw[8 + n:]


def _policy_bytes(header, data):
    text = json.dumps(header).encode()
    return struct.pack("<Q", len(text)) + text + data


def test_overlapping_tensor_ranges_are_refused_by_rfppo_plan_and_python(tmp_path):
    header, data = _policy_parts()
    header["actor/layer_1/weight"]["data_offsets"] = header["actor/layer_2/weight"]["data_offsets"]
    header["actor/layer_1/weight"]["shape"] = header["actor/layer_2/weight"]["shape"]
    bad = tmp_path / "overlap.policy.safetensors"
    bad.write_bytes(_policy_bytes(header, data))
    code, out, err = plan(*ROUTE, "--planner", "rfppo", "--policy", bad)
    assert code == 1 and out == ""  # it flew with exit 0 and "found": true before
    one_line_error(err, "overlap.policy.safetensors", "overlapping")
    with pytest.raises(ValueError):
        rfppo.PolicyController.load(bad)


def test_finite_but_huge_weights_are_refused_before_flying(tmp_path):
    header, data = _policy_parts()
    begin, end = header["actor/layer_0/weight"]["data_offsets"]
    data = data[:begin] + np.full((end - begin) // 4, 3e38, np.float32).tobytes() + data[end:]
    bad = tmp_path / "huge.policy.safetensors"
    bad.write_bytes(_policy_bytes(header, data))
    code, out, err = plan(*ROUTE, "--planner", "rfppo", "--policy", bad)
    assert code == 1 and out == ""  # died mid-flight with "action component 0 is not finite" before
    one_line_error(err, "huge.policy.safetensors", "weights are too large")
    with pytest.raises(ValueError, match="weights are too large"):
        rfppo.PolicyController.load(bad)


@pytest.mark.parametrize("flag", ["--policy", "--threats"])
def test_dev_zero_is_refused_at_once(flag):
    args = [*ROUTE, "--planner", "rfppo", flag, "/dev/zero"]
    code, seconds, peak, err = run_measured(*args)
    assert code == 1 and seconds < LIMIT_S and peak < LIMIT_MB, (code, seconds, peak)  # 9 GB in 42 s before
    one_line_error(err, "/dev/zero", "not a regular file")


# ---------------------------------------------------------------------- threat files


@pytest.mark.parametrize("text", [
    '{"threats":' + "[" * 300_000 + "]" * 300_000 + "}",
    '{"threats":' * 60_000 + "[]" + "}" * 60_000,
])
def test_deeply_nested_threat_files_are_refused_not_a_segfault(tmp_path, text):
    bad = tmp_path / "deep.json"
    bad.write_text(text)
    code, seconds, peak, err = run_measured(*ROUTE, "--threats", bad)
    assert code == 1 and seconds < LIMIT_S and peak < LIMIT_MB, (code, seconds, peak)  # exit 139 before
    one_line_error(err, "deep.json", "nests deeper than 64 levels")


def test_the_widest_threat_file_within_the_size_bound_stays_within_the_memory_bound(tmp_path):
    wide = tmp_path / "wide.json"  # the most JSON values 8 MB can hold: empty lists
    wide.write_text('{"threats":[' + ",".join(["[]"] * ((8 * 2**20 - 16) // 3)) + "]}")
    code, seconds, peak, err = run_measured(*ROUTE, "--threats", wide)
    assert code == 1 and seconds < LIMIT_S and peak < LIMIT_MB, (code, seconds, peak)  # refused before the map
    one_line_error(err, "more than 10000 threats")
    wide.write_text(wide.read_text() + " " * 64)  # one byte over the bound: refused before it is read
    code, seconds, peak, err = run_measured(*ROUTE, "--threats", wide)
    one_line_error(err, "wide.json", "more than the 8.0 MB")


# ---------------------------------------------------------------------- goals and outcomes


@pytest.mark.parametrize("planner", ["rfppo", "ifds", "md-rrt"])
def test_a_goal_at_1e9_m_is_refused_by_every_planner_at_once(planner, dem_load_s):
    args = ["--metric", "--agl", "--start", "7375,833,500", "--goal", "-4919,100075,1e9", "--planner", planner]
    code, seconds, peak, err = run_measured(*args)
    # 228 s and 2.3 GB before; the ceiling needs the map, so the time is counted beyond loading it
    assert code == 1 and seconds - dem_load_s < LIMIT_S and peak < LIMIT_MB, (code, seconds, dem_load_s, peak)
    one_line_error(err, "goal", "ceiling")


LEAVES_THE_MAP = ["--metric", "--agl", "--start", "40000,0,600", "--goal", "40000,60000,600", "--planner", "ifds"]


def _edge_threat(tmp_path):
    path = tmp_path / "edge.json"  # a threat west of the route pushes IFDS off the map's east edge
    path.write_text(json.dumps([{"center": [39000, 30000, 2000], "semi_axes": [3000, 3000, 3000],
                                 "r_obs": 500, "r_threat": 500}]))
    return path


def test_leaving_the_map_is_an_outcome_with_a_summary(tmp_path):
    code, out, err = plan(*LEAVES_THE_MAP, "--threats", _edge_threat(tmp_path), "--out", tmp_path / "route",
                                "--format", "csv,qgc,kml")
    assert code == 3, err  # "segment end (...) lies outside the terrain", exit 1, before
    summary = json.loads(out)
    assert summary["status"] == "left_map" and summary["found"] is False and summary["incomplete"] is True
    rows = np.loadtxt(summary["csv"], delimiter=",", skiprows=1)
    assert rows.shape[0] == summary["points"] and summary["points_off_map"] == 1
    assert np.abs(rows[:, 1]).max() <= 40768.12 + 1e-6  # the route is written up to the map's edge


def test_a_run_that_does_not_arrive_never_replaces_the_good_mission(tmp_path):
    prefix = tmp_path / "keep" / "route"
    prefix.parent.mkdir()
    good = {".csv": "a good route\n", ".plan": '{"good": true}\n'}
    for ext, text in good.items():
        prefix.with_name("route" + ext).write_text(text)
    code, out, err = plan(*LEAVES_THE_MAP, "--threats", _edge_threat(tmp_path), "--out", prefix,
                                "--format", "csv,qgc,geojson")
    assert code == 3, err
    summary = json.loads(out)
    assert summary["incomplete"] is True and summary["csv"].endswith("route.incomplete.csv")
    for ext, text in good.items():
        assert prefix.with_name("route" + ext).read_text() == text
    geo = json.loads(prefix.with_name("route.incomplete.geojson").read_text())
    assert geo["features"][0]["properties"]["status"] == "left_map"
    assert geo["features"][0]["properties"]["incomplete"] is True


def test_a_failing_write_leaves_every_earlier_output_untouched(tmp_path):
    prefix = tmp_path / "keep" / "route"
    prefix.parent.mkdir()
    (tmp_path / "keep" / "route.csv").write_text("the last good csv\n")
    (tmp_path / "keep" / "route.geojson").mkdir()  # the case: one target is a directory
    code, out, err = plan(*ROUTE, "--planner", "ifds", "--out", prefix, "--format", "csv,qgc,geojson")
    assert code == 1 and out == ""
    one_line_error(err, "route.geojson", "is a directory")
    assert (tmp_path / "keep" / "route.csv").read_text() == "the last good csv\n"  # overwritten before
    assert sorted(p.name for p in (tmp_path / "keep").iterdir()) == ["route.csv", "route.geojson"]


# ---------------------------------------------------------------------- DEM headers


WGS84 = ('GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],'
         'UNIT["degree",0.0174532925199433]]')


def _ascii_tile(path, lon0, lat0, n=60):
    heights = 500 + 100 * np.random.default_rng(0).random((n, n))
    header = f"ncols {n}\nnrows {n}\nxllcorner {lon0}\nyllcorner {lat0}\ncellsize {1 / n}\n"
    path.write_text(header + "\n".join(" ".join(f"{v:.1f}" for v in row) for row in heights) + "\n")
    path.with_suffix(".prj").write_text(WGS84)
    return str(path)


@pytest.mark.parametrize("lat0", [89.0, -90.0])
def test_a_tile_at_a_pole_is_refused_with_the_reason(tmp_path, lat0):
    # N89E000 was "smaller than one grid cell of 8.19 m"; S90 loaded a 13759 x 2 grid, 0.0 km wide
    with pytest.raises(ValueError, match="beyond the \\+-85 degrees.*polar stereographic"):
        rfppo.Terrain.load([_ascii_tile(tmp_path / "pole.asc", 0.0, lat0)])


def test_tiles_across_the_antimeridian_are_refused_with_the_reason(tmp_path):
    east, west = _ascii_tile(tmp_path / "e179.asc", 179.0, 45.0), _ascii_tile(tmp_path / "w180.asc", -180.0, 45.0)
    with pytest.raises(ValueError, match="antimeridian"):  # "raise max_cells" / "smaller than one grid cell" before
        rfppo.Terrain.load([east, west])
    assert rfppo.Terrain.load([east]).resolution > 0  # each side alone loads


# ---------------------------------------------------------------------- config keys


def test_an_unknown_field_or_aircraft_key_is_named_not_a_signature_dump(pyrenees):
    scenario = rfppo.Scenario.paper(1, pyrenees).to_dict()
    scenario["field"]["influence_radus"] = 1.0  # a typo
    with pytest.raises(ValueError, match="unknown FieldConfig setting 'influence_radus' \\(one of influence_radius"):
        rfppo.Scenario.from_dict(scenario, pyrenees)
    with pytest.raises(ValueError, match="unknown Aircraft setting 'wings'"):
        rfppo.Aircraft(cruise_speed=200.0, wings=2)
    with pytest.raises(ValueError, match="FieldConfig settings of the wrong type: influence_radius='far'"):
        rfppo.FieldConfig(influence_radius="far")
    with pytest.raises(ValueError, match="FieldConfig settings of the wrong type: influence_radius_m='far'"):
        rfppo.FieldConfig(influence_radius_m="far")
    assert rfppo.FieldConfig(influence_radius_m=5000.0).influence_radius_m == 5000.0


# ---------------------------------------------------------------------- Python outputs


def test_python_outputs_are_replaced_whole_or_not_at_all(tmp_path):
    from rfppo.output_files import atomic_path, write_text_atomically

    target = tmp_path / "overview.png"
    target.write_text("the last good figure")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half a fig")
            raise RuntimeError("the writer died")
    assert target.read_text() == "the last good figure" and sorted(p.name for p in tmp_path.iterdir()) == [target.name]
    write_text_atomically(target, "new")
    assert target.read_text() == "new" and len(list(tmp_path.iterdir())) == 1
    (tmp_path / "folder.json").mkdir()
    with pytest.raises(ValueError, match="is a directory"):
        write_text_atomically(tmp_path / "folder.json", "{}")


def test_rfppo_fly_reads_its_scenario_file_within_bounds(tmp_path, capsys):
    from rfppo import cli

    bomb = tmp_path / "bomb.json"
    bomb.write_text("[" * 100_000)
    assert cli.fly_main(["--scenario-file", str(bomb)]) != 0
    assert cli.fly_main(["--scenario-file", "/dev/zero"]) != 0  # read without end before
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and "bomb.json" in lines[0] and "/dev/zero" in lines[1], lines


@pytest.mark.parametrize("value", [2**70, -(2**70), 2**63, float(2**70)])
def test_an_integer_setting_out_of_int64_is_out_of_range_not_the_wrong_type(value):
    from rfppo.envs import TFTAVectorEnv

    # "has the wrong type (int; expected int)" and, through a policy file, -9.22e18 before
    with pytest.raises(ValueError, match=r"'threat_slots' must lie in \[0, 64\], got "):
        TFTAVectorEnv(1, threat_slots=value)

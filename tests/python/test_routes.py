"""Multi-leg missions (rfppo-plan --route / --via, rfppo.plan_route): a three-leg route drawn by
hand in KML (tests/data/three_leg_mission.kml) flown by every planner, joined without a jump,
every turn point passed within the goal radius, the mission files read by real parsers and their
legs re-checked on the tile; the same route from a .plan and from --via flies the same flight;
terrain-frame missions; bad routes are one clear line, a non-zero exit and no file."""

import json
import math
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import rfppo
from rfppo.policy import shipped_policy_path
from rfppo.terrain import default_map_path

PLAN = shutil.which("rfppo-plan", path=os.path.dirname(sys.executable)) or shutil.which("rfppo-plan")
pytestmark = pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed on PATH")
GOAL_RADIUS_M = 1500.0
KML_NS = {"k": "http://www.opengis.net/kml/2.2"}


def run(*args, timeout=180):
    return subprocess.run([PLAN, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "RFPPO_POLICY": shipped_policy_path()})


@pytest.fixture(scope="module")
def missions(tmp_path_factory, data_dir):
    """The hand-drawn route flown by each planner: {planner: (summary, csv rows, prefix)}."""
    out_dir = tmp_path_factory.mktemp("routes")
    flown = {}
    for planner in ("rfppo", "ifds", "md-rrt"):
        prefix = out_dir / planner
        out = run(default_map_path(), "--route", data_dir / "three_leg_mission.kml", "--planner", planner,
                  "--out", prefix, "--format", "csv,kml,qgc,ardupilot")
        assert out.returncode == 0, out.stderr
        flown[planner] = (json.loads(out.stdout), np.loadtxt(f"{prefix}.csv", delimiter=",", skiprows=1), prefix)
    return flown


@pytest.mark.parametrize("planner", ["rfppo", "ifds", "md-rrt"])
def test_a_hand_drawn_three_leg_route_is_flown_joined_and_passes_every_turn_point(missions, planner, pyrenees):
    summary, rows, _ = missions[planner]
    assert summary["found"] and summary["status"] == "reached_goal"
    assert [t["name"] for t in summary["turn_points"]] == ["Take-off", "Entry", "DZ", "Exit"]
    # clampToGround points fly the middle of the band above the ground
    assert all(abs(t["height_above_ground_m"] - 500.0) < 1e-6 for t in summary["turn_points"])
    legs = summary["legs"]
    assert [(leg["from"], leg["to"]) for leg in legs] == [(0, 1), (1, 2), (2, 3)] and all(leg["found"] for leg in legs)
    # one flight: the legs' points joined, each leg's start the last one's end (the point once)
    assert rows.shape[0] == sum(leg["points"] for leg in legs) - (len(legs) - 1) == summary["points"]
    for a, b in zip(legs, legs[1:]):
        assert a["end"] == b["start"]
    # without a jump: every step one step of flight (V dt), the heading within the turn-rate limit
    t, xyz, track = rows[:, 0], rows[:, 1:4], np.radians(rows[:, 7])
    speed = rfppo.Aircraft.preset("paper").cruise_speed_m_s
    assert np.allclose(np.diff(t), 1.0)
    assert np.linalg.norm(np.diff(xyz, axis=0), axis=1).max() <= speed * 1.0 + 1e-6
    turn = np.abs((np.diff(track) + np.pi) % (2 * np.pi) - np.pi)
    assert np.degrees(turn).max() <= rfppo.Aircraft.preset("paper").max_turn_rate_deg_s + 1e-6
    # every turn point passed within the goal radius (the flown segments' closest approach)
    for k, tp in enumerate(summary["turn_points"][1:], start=1):
        target = np.array([tp["x_m"], tp["y_m"], tp["alt_m"]])
        a, b = xyz[:-1], xyz[1:]
        s = np.clip(np.einsum("ij,ij->i", target - a, b - a) / np.maximum(np.einsum("ij,ij->i", b - a, b - a), 1e-12), 0, 1)
        closest = np.linalg.norm(a + s[:, None] * (b - a) - target, axis=1).min()
        assert closest <= GOAL_RADIUS_M + 1e-6, (k, closest)
    # the route clears the terrain of the tile (exact, every step)
    assert pyrenees.clearance(xyz[:-1], xyz[1:]).min() > 0.0
    m = summary["metrics"]
    assert m["reached_goal"] and not m["terrain_collision"] and m["steps"] == rows.shape[0] - 1


@pytest.mark.parametrize("planner", ["rfppo", "md-rrt"])
def test_the_route_missions_load_in_real_parsers_and_their_legs_clear_the_tile(missions, planner, pyrenees):
    summary, rows, prefix = missions[planner]
    mission = summary["mission"]
    assert mission["altitude_frame"] == "absolute" and mission["clearance_failures"] == 0

    from pymavlink import mavwp  # ArduPilot's own mission loader

    loader = mavwp.MAVWPLoader()
    assert loader.load(f"{prefix}.waypoints") == mission["waypoints"]
    wps = [loader.wp(k) for k in range(loader.count())]
    assert all(w.frame == 0 and w.command == 16 for w in wps)
    plan = json.loads(open(f"{prefix}.plan").read())
    assert plan["fileType"] == "Plan" and len(plan["mission"]["items"]) == mission["waypoints"] - 1
    kml = ET.parse(f"{prefix}.kml").getroot()
    line = kml.find(".//k:LineString/k:coordinates", KML_NS).text.split()
    assert len(line) == rows.shape[0]
    # every mission leg re-checked on the tile: exact clearance, the climb limit
    lla = np.array([(w.x, w.y, w.z) for w in wps])
    x, y = pyrenees.to_xy(lla[:, 1], lla[:, 0])
    points = np.column_stack([x, y, lla[:, 2]])
    assert pyrenees.clearance(points[:-1], points[1:]).min() >= 100.0 - 0.5
    climb = np.degrees(np.arctan2(np.diff(points[:, 2]), np.linalg.norm(np.diff(points[:, :2], axis=0), axis=1)))
    assert np.abs(climb).max() <= 25.0 + 1e-3
    # and against the raw DEM: the GeoTIFF's own 3" posts (not rfppo's projected grid), every 20 m
    assert _raw_dem_clearance(pyrenees, points) >= 100.0 - 10.0
    # each turn point is within the goal radius of the mission's track
    for tp in summary["turn_points"][1:]:
        assert np.hypot(x - tp["x_m"], y - tp["y_m"]).min() <= GOAL_RADIUS_M + 200.0


def _raw_dem_clearance(terrain, points: np.ndarray, step_m: float = 20.0) -> float:
    """The least height of the legs between `points` (local frame) above the bundled GeoTIFF's raw
    posts (read with Pillow; bilinear between post centres; voids skipped)."""
    from PIL import Image

    with Image.open(default_map_path()) as image:
        posts = np.asarray(image).astype(np.float64)
        scale, tie = image.tag_v2[33550], image.tag_v2[33922]  # ModelPixelScale, ModelTiepoint (PixelIsArea)
    lon0, lat0 = tie[3] + 0.5 * scale[0], tie[4] - 0.5 * scale[1]  # the first post's centre
    lowest = np.inf
    for a, b in zip(points[:-1], points[1:]):
        n = max(2, int(np.linalg.norm(b[:2] - a[:2]) / step_m) + 1)
        p = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        lon, lat = terrain.to_lonlat(p[:, 0], p[:, 1])
        c, r = (np.asarray(lon) - lon0) / scale[0], (lat0 - np.asarray(lat)) / scale[1]
        c0, r0 = np.floor(c).astype(int), np.floor(r).astype(int)
        fc, fr = c - c0, r - r0
        corners = np.stack([posts[r0, c0], posts[r0, c0 + 1], posts[r0 + 1, c0], posts[r0 + 1, c0 + 1]])
        ground = ((1 - fc) * (1 - fr) * corners[0] + fc * (1 - fr) * corners[1] + (1 - fc) * fr * corners[2]
                  + fc * fr * corners[3])
        valid = (corners > -1000.0).all(axis=0)
        if valid.any():  # a short leg wholly over a void of the raw tile has nothing to check there
            lowest = min(lowest, float((p[valid, 2] - ground[valid]).min()))
    return lowest


def _qgc_plan(turn_points) -> dict:
    """A QGroundControl plan of the turn points: home the first, absolute (frame 0) items."""
    items = [{"type": "SimpleItem", "command": 16, "frame": 0, "doJumpId": k, "autoContinue": True,
              "AltitudeMode": 2, "Altitude": tp["alt_m"], "params": [0, 0, 0, None, tp["lat"], tp["lon"], tp["alt_m"]]}
             for k, tp in enumerate(turn_points[1:], start=1)]
    # a DO_CHANGE_SPEED between the turn points: not a position, skipped
    items.insert(1, {"type": "SimpleItem", "command": 178, "frame": 2, "doJumpId": 99, "autoContinue": True,
                     "params": [1, 120, -1, 0, 0, 0, 0]})
    home = turn_points[0]
    return {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "mission": {"version": 2, "firmwareType": 3, "vehicleType": 1, "cruiseSpeed": 250, "hoverSpeed": 5,
                        "plannedHomePosition": [home["lat"], home["lon"], home["alt_m"]], "items": items},
            "geoFence": {"circles": [], "polygons": [], "version": 2}, "rallyPoints": {"points": [], "version": 2}}


@pytest.mark.parametrize("planner", ["rfppo", "ifds"])
def test_the_same_route_from_a_plan_and_from_via_flies_the_same_flight(tmp_path, missions, planner):
    turn_points = missions[planner][0]["turn_points"]
    (tmp_path / "route.plan").write_text(json.dumps(_qgc_plan(turn_points)))
    fmt = lambda tp: ",".join(repr(float(v)) for v in (tp["lon"], tp["lat"], tp["alt_m"]))  # noqa: E731
    via = [a for tp in turn_points[1:-1] for a in ("--via", fmt(tp))]
    runs = {"plan": ("--route", tmp_path / "route.plan"),
            "via": ("--start", fmt(turn_points[0]), *via, "--goal", fmt(turn_points[-1]))}
    csv = {}
    for name, args in runs.items():
        out = run(default_map_path(), *args, "--planner", planner, "--out", tmp_path / name, "--format", "csv")
        assert out.returncode == 0, out.stderr
        csv[name] = (tmp_path / f"{name}.csv").read_text()
    assert csv["plan"] == csv["via"]
    # and the KML's flight: its altitudes differ (absolute here, clampToGround there) by < 1 mm
    kml_rows = missions[planner][1]
    plan_rows = np.loadtxt(tmp_path / "plan.csv", delimiter=",", skiprows=1)
    assert plan_rows.shape == kml_rows.shape and np.abs(plan_rows[:, 1:4] - kml_rows[:, 1:4]).max() < 1e-3


def test_a_terrain_frame_mission_gives_every_item_its_planned_height_above_the_dem(tmp_path, data_dir, pyrenees):
    prefix = tmp_path / "terrain"
    out = run(default_map_path(), "--route", data_dir / "three_leg_mission.kml", "--planner", "ifds",
              "--altitude-frame", "terrain", "--out", prefix, "--format", "csv,qgc,ardupilot,kml")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    mission = summary["mission"]
    assert mission["altitude_frame"] == "terrain" and "frame 10" in mission["altitudes"]
    # densified on the profile a terrain-following vehicle flies: within the tolerance, flyable
    assert mission["max_vertical_m"] <= 30.0 and mission["climb_failures"] == 0 and mission["clearance_failures"] == 0
    rows = np.loadtxt(f"{prefix}.csv", delimiter=",", skiprows=1)

    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    assert loader.load(f"{prefix}.waypoints") == mission["waypoints"]
    wps = [loader.wp(k) for k in range(loader.count())]
    assert wps[0].frame == 0 and all(w.frame == 10 and w.command == 16 for w in wps[1:])
    x, y = pyrenees.to_xy(np.array([w.y for w in wps[1:]]), np.array([w.x for w in wps[1:]]))
    # each item is a flown point: its altitude is that point's planned height above the DEM (1 m)
    for xi, yi, w in zip(x, y, wps[1:]):
        k = np.argmin(np.hypot(rows[:, 1] - xi, rows[:, 2] - yi))
        assert np.hypot(rows[k, 1] - xi, rows[k, 2] - yi) < 1.0
        assert abs(w.z - rows[k, 9]) <= 1.0
        assert abs(w.z - (rows[k, 3] - pyrenees.height(xi, yi))) <= 1.0
    items = json.loads((tmp_path / "terrain.plan").read_text())["mission"]["items"]
    assert all(i["frame"] == 10 and i["AltitudeMode"] == 4 for i in items)  # QGC TerrainFrame
    assert [round(i["Altitude"], 2) for i in items] == [round(w.z, 2) for w in wps[1:]]
    kml = ET.parse(f"{prefix}.kml").getroot()
    modes = [p.find("k:Point/k:altitudeMode", KML_NS).text for p in kml.iterfind(".//k:Placemark", KML_NS)
             if p.find("k:Point", KML_NS) is not None]
    assert modes and set(modes) == {"relativeToGround"}


def test_plan_route_carries_the_state_from_leg_to_leg(pyrenees, data_dir):
    points, names = rfppo.read_route(data_dir / "three_leg_mission.kml", pyrenees)
    assert names == ["Take-off", "Entry", "DZ", "Exit"] and points.shape == (4, 3)
    route = rfppo.plan_route(points, "ifds", terrain=pyrenees, names=names)
    assert route.complete and route.reason == "" and len(route.legs) == 3
    for a, b in zip(route.legs, route.legs[1:]):
        fa, fb = a.flight, b.flight
        assert np.array_equal(fa.positions[-1], fb.positions[0])
        assert fa.times[-1] == fb.times[0] == b.start_time_s  # moving threats go on where they were
        assert fa.track_angles[-1] == fb.track_angles[0] and fa.climb_angles[-1] == fb.climb_angles[0]
    joined = route.flight
    assert len(joined.positions) == sum(len(leg.flight.positions) for leg in route.legs) - 2
    assert joined.metrics()["flight_time_s"] == pytest.approx(joined.times[-1] - joined.times[0])
    with pytest.raises(ValueError, match="turn point 2 lies within the goal radius"):
        rfppo.plan_route(np.vstack([points[:2], points[1:2] + [200.0, 0.0, 0.0], points[2:]]), "ifds", terrain=pyrenees)


def _static_threat_at(tp) -> list:
    return [{"center_lonlat": [tp[0], tp[1], 2000.0], "semi_axes": [3000, 3000, 3000], "motion": {"kind": "static"}}]


ROUTE_CASES = {
    "missing": (None, "file not found"),
    "unreadable": (("bad.kml", "<kml><Document><Placemark>"), "cannot be read as KML"),
    "one_point": (("one.csv", "lon,lat\n1.17,42.05\n"), "holds 1 turn point(s); a route needs at least 2"),
    "off_map": (("off.csv", "1.17,42.05\n5.0,42.5\n1.15,42.95\n"), "line 2 (5, 42.5) lies outside the terrain"),
    "static_threat": (("dz.csv", "lon,lat,agl_m,name\n1.17,42.05,500,TO\n1.048,42.652,500,DZ\n1.15,42.95,500,EX\n"),
                      "turn point 1 (DZ) lies inside static threat 0"),
    "complex_item": (("survey.plan", json.dumps({"fileType": "Plan", "mission": {
        "plannedHomePosition": [42.05, 1.17, 1500], "items": [{"type": "ComplexItem", "complexItemType": "survey"}]}})),
                     "mission item 0 is a ComplexItem (survey)"),
    "bad_frame": (("frame.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t42.05\t1.17\t1500\t1\n"
                                      "1\t0\t7\t16\t0\t0\t0\t0\t42.95\t1.15\t500\t1\n"), "MAVLink frame 7"),
}


@pytest.mark.parametrize("case", sorted(ROUTE_CASES))
def test_a_bad_route_is_one_clear_line_a_non_zero_exit_and_nothing_written(tmp_path, case):
    content, word = ROUTE_CASES[case]
    path = tmp_path / ("absent.kml" if content is None else content[0])
    if content is not None:
        path.write_text(content[1])
    args = [default_map_path(), "--route", path, "--planner", "ifds", "--out", tmp_path / "out",
            "--format", "csv,qgc,kml"]
    if case == "static_threat":
        threats = tmp_path / "threats.json"
        threats.write_text(json.dumps(_static_threat_at((1.048, 42.652))))
        args += ["--threats", threats]
    out = run(*args)
    assert out.returncode > 0, out.stdout
    assert out.stderr.count("\n") == 1 and out.stderr.startswith("rfppo-plan: error:"), out.stderr
    assert word.lower() in out.stderr.lower(), out.stderr
    assert not list(tmp_path.glob("out*")) and out.stdout == ""


@pytest.mark.parametrize("args, word", [
    (("--route", "x.kml", "--start", "1.17,42.05,500"), "--route gives every turn point"),
    (("--start", "1.17,42.05,500", "--via", "1.3", "--goal", "1.15,42.95,500"), "--via expects 2 finite"),
    (("--start", "1.17,42.05,500", "--via", "9.3,42.3", "--goal", "1.15,42.95,500"), "via 1 lies outside the terrain"),
    (("--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--altitude-frame", "agl"), "--altitude-frame is absolute or terrain"),
])
def test_bad_route_arguments_exit_non_zero_with_a_message(args, word):
    out = run(default_map_path(), *args)
    assert out.returncode > 0 and word in out.stderr, out.stderr
    assert out.stderr.count("\n") == 1


def _links(text: str) -> dict:
    start = text.index("var links = ") + len("var links = ")
    return json.loads(text[start:text.index(";\n", start)])


def test_format_html_writes_the_3d_view_and_profile_of_the_planned_route(tmp_path, data_dir, pyrenees):
    from rfppo import view3d

    prefix = tmp_path / "route"
    out = run(default_map_path(), "--route", data_dir / "three_leg_mission.kml", "--planner", "ifds",
              "--out", prefix, "--format", "csv,html")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    page = tmp_path / "route.html"
    assert summary["html"] == str(page)
    text = page.read_text(encoding="utf-8")
    assert view3d.SCENE_DIV_ID in text and view3d.PROFILE_DIV_ID in text
    for name in ("Take-off", "Entry", "DZ", "Exit"):
        assert name in text
    # the page draws the flown route, point for point (the hover table of both plots)
    rows = np.loadtxt(f"{prefix}.csv", delimiter=",", skiprows=1)
    links = _links(text)["flights"][0]
    assert len(links["x"]) == rows.shape[0]
    np.testing.assert_allclose(np.array(links["x"]) * 1e3, rows[:, 1], atol=1.0)
    np.testing.assert_allclose(links["z"], rows[:, 3], atol=0.1)
    # at most twice the 3-D view alone (plotly inlined once)
    route = rfppo.plan_route(rfppo.read_route(data_dir / "three_leg_mission.kml", pyrenees)[0], "ifds", terrain=pyrenees)
    scene, _, _ = view3d.scene_figure(route.flight.scenario, {"ifds": route.flight})
    alone = tmp_path / "scene-only.html"
    scene.write_html(alone, include_plotlyjs=True, full_html=True)
    assert page.stat().st_size <= 2 * alone.stat().st_size


@pytest.mark.skipif(shutil.which("chromium") is None, reason="headless Chromium not installed (apt-get install chromium)")
def test_chromium_renders_the_route_page(tmp_path, data_dir):
    import importlib.util
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[2]
    out = run(default_map_path(), "--route", data_dir / "three_leg_mission.kml", "--planner", "rfppo",
              "--out", tmp_path / "route", "--format", "html")
    assert out.returncode == 0, out.stderr
    spec = importlib.util.spec_from_file_location("screenshot_flight", root / "tools" / "screenshot_flight.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    png = tmp_path / "route.png"
    tool.screenshot(tmp_path / "route.html", png, "1400,1400")
    spreads = tool.band_spreads(png)
    assert min(spreads.values()) > tool.BLANK_SPREAD, spreads


def test_format_html_without_a_python_beside_it_is_refused_before_any_work(tmp_path):
    out = subprocess.run([PLAN, default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl",
                          "--planner", "ifds", "--out", tmp_path / "r", "--format", "csv,html"], capture_output=True,
                         text=True, timeout=60, env={**os.environ, "RFPPO_PYTHON": str(tmp_path / "no-python")})
    assert out.returncode == 1 and out.stderr.count("\n") == 1, out.stderr
    assert "RFPPO_PYTHON" in out.stderr and not list(tmp_path.glob("r*"))


def test_a_turn_point_not_reached_is_named_with_why_and_the_outputs_marked_incomplete(tmp_path, data_dir):
    out = run(default_map_path(), "--route", data_dir / "three_leg_mission.kml", "--planner", "ifds", "--max-steps", "30",
              "--out", tmp_path / "r", "--format", "csv,qgc")
    assert out.returncode == 3
    summary = json.loads(out.stdout)
    assert not summary["found"] and summary["unreached"]["turn_point"] == 1 and summary["unreached"]["name"] == "Entry"
    assert "turn point 1 (Entry) not reached on leg 0-1: step limit after 30 s" in out.stderr
    assert len(summary["legs"]) == 1 and not summary["legs"][0]["found"]
    assert (tmp_path / "r.incomplete.csv").exists() and not (tmp_path / "r.csv").exists()


def test_a_kml_or_geojson_line_string_gives_its_vertices_as_turn_points(tmp_path, pyrenees):
    coords = [(1.17, 42.05, 1500.0), (1.302, 42.348, 2300.0), (1.15, 42.95, 1700.0)]
    (tmp_path / "line.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "ingress"}, "geometry": {"type": "LineString", "coordinates": coords}}]}))
    text = " ".join(f"{lon},{lat},{alt}" for lon, lat, alt in coords)
    (tmp_path / "line.kml").write_text(
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document><Placemark>'
        f"<name>ingress</name><LineString><altitudeMode>absolute</altitudeMode><coordinates>{text}</coordinates>"
        "</LineString></Placemark></Document></kml>")
    for name in ("line.geojson", "line.kml"):
        points, names = rfppo.read_route(tmp_path / name, pyrenees)
        x, y = pyrenees.to_xy(np.array([c[0] for c in coords]), np.array([c[1] for c in coords]))
        np.testing.assert_allclose(points[:, :2], np.column_stack([x, y]), atol=1e-6)
        np.testing.assert_allclose(points[:, 2], [c[2] for c in coords])  # absolute altitudes
        assert names == ["ingress 0", "ingress 1", "ingress 2"]
    # a GeoJSON's heights as heights above the ground (--agl)
    above, _ = rfppo.read_route(tmp_path / "line.geojson", pyrenees, heights_above_ground=True)
    np.testing.assert_allclose(above[:, 2] - pyrenees.height(above[:, 0], above[:, 1]), [c[2] for c in coords], atol=1e-6)
    (tmp_path / "both.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "LineString", "coordinates": coords}},
        {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": coords[0]}}]}))
    with pytest.raises(ValueError, match="a LineString and 1 points"):
        rfppo.read_route(tmp_path / "both.geojson", pyrenees)

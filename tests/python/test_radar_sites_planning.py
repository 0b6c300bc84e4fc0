"""Radar sites in the generators, the env (observation and reward), MD-RRT* and rfppo-plan --radars."""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import rfppo
from rfppo import evaluation
from rfppo.envs import TFTAVectorEnv, observation_layout

PLAN = shutil.which("rfppo-plan", path=os.path.dirname(sys.executable)) or shutil.which("rfppo-plan")


def test_the_generator_draws_sites_near_the_route_and_leaves_the_threats_alone():
    plain = rfppo.Scenario.paper(1_000_003)
    with_sites = rfppo.Scenario.paper(1_000_003, radar_sites=6, radar_site_known_probability=0.5)
    assert json.dumps(plain.to_dict()["threats"]) == json.dumps(with_sites.to_dict()["threats"])
    sites = with_sites.radar_sites
    assert len(sites) == 6 and sites == rfppo.Scenario.paper(1_000_003, radar_sites=6,
                                                              radar_site_known_probability=0.5).radar_sites
    a, b = with_sites.start[:2], with_sites.goal[:2]
    for site in sites:
        p = np.asarray(site.position) - a
        along = p @ (b - a) / np.sum((b - a) ** 2)
        d = b - a
        lateral = abs(d[0] * p[1] - d[1] * p[0]) / np.linalg.norm(d)
        assert -0.1 <= along <= 1.1 and lateral <= 20_000.0
        assert (site.range_m, site.mast_m) == (40_000.0, 15.0)
    known = [s.known for seed in range(40) for s in rfppo.Scenario.paper(seed, radar_sites=6,
                                                                          radar_site_known_probability=0.5).radar_sites]
    assert 0.35 < np.mean(known) < 0.65
    # Candidates are fixed per map: across many seeds, few distinct places (the coverage cache stays small).
    places = {tuple(np.round(s.position, 3)) for seed in range(60) for s in rfppo.Scenario.paper(seed, radar_sites=6).radar_sites}
    assert len(places) < 200
    # The transports' classes draw them too, on the class's own threats.
    c130 = rfppo.Scenario.generate(1_000_003, aircraft="medium-transport")
    c130_sites = rfppo.Scenario.generate(1_000_003, aircraft="medium-transport", radar_sites=6)
    assert c130.radar_sites == [] and len(c130_sites.radar_sites) == 6
    assert json.dumps(c130.to_dict()["threats"]) == json.dumps(c130_sites.to_dict()["threats"])


def test_the_env_observes_known_sites_and_charges_their_coverage():
    config = dict(radar_range_min_m=0.0, radar_range_max_m=0.0, radar_sites=6, site_observation=True)
    layout = {b["name"]: b for b in observation_layout(rfppo.EnvConfig.from_kwargs(**config))}
    block = layout["radar_sites"]
    charged, free = TFTAVectorEnv(4, site_exposure_weight=1.0, **config), TFTAVectorEnv(4, **config)
    assert block["size"] == 17 and block["start"] + block["size"] == charged.single_observation_space.shape[0]
    charged.reset(seed=3)
    free.reset(seed=3)
    margins, differences = [], []
    for _ in range(150):  # the same flights (zero actions, same seeds): only the reward differs
        obs, r1, *_ = charged.step(np.zeros((4, 4), np.float32))
        _, r0, *_ = free.step(np.zeros((4, 4), np.float32))
        margins.append(obs[:, block["start"]])
        differences.append(r1 - r0)
    margins, differences = np.concatenate(margins), np.concatenate(differences)
    assert np.all(np.abs(margins) <= 2.0) and margins.min() < 0.0  # seen somewhere: 6 sites, 40 km
    assert np.all(differences <= 1e-9) and differences.min() < -0.5  # charged where deep in the coverage
    # The charge follows the observed margin: -1 from 50 m inside, 0 from 50 m below (margin = -depth / 500 m).
    assert np.all(differences[margins > 0.1 + 1e-6] > -1e-6) and np.all(differences[margins < -0.1 - 1e-6] < -1 + 1e-5)
    assert "r_site_exposure" in rfppo.envs.REWARD_TERMS


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed")
def test_rfppo_plan_radars_md_rrt_plans_around_the_known_sites(tmp_path, pyrenees):
    scenario = rfppo.Scenario.paper(1_000_000, radar_sites=6)
    rows = ["lon,lat,mast_m,range_m"]
    for site in scenario.radar_sites:
        lon, lat = pyrenees.to_lonlat(*site.position)
        rows.append(f"{lon},{lat},{site.mast_m},{site.range_m}")
    sites = tmp_path / "sites.csv"
    sites.write_text("\n".join(rows) + "\n")
    (slon, slat), (glon, glat) = pyrenees.to_lonlat(*scenario.start[:2]), pyrenees.to_lonlat(*scenario.goal[:2])
    out = subprocess.run([PLAN, rfppo.terrain.default_map_path(), "--start", f"{slon},{slat},500", "--goal",
                          f"{glon},{glat},500", "--agl", "--planner", "md-rrt", "--time-limit", "2", "--seed", "3",
                          "--radars", sites, "--compare-without-radars", "--out", tmp_path / "route", "--format",
                          "kml,geojson"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    radars = json.loads(out.stdout)["radars"]
    assert radars["sites"] == radars["known_sites"] == 6
    assert radars["exposure_known_frac"] < radars["without_sites"]["exposure_known_frac"]
    # the mission files say it too
    kml = (tmp_path / "route.kml").read_text()
    assert f"known sites: {100 * radars['exposure_known_frac']:.3g} %" in kml
    geo = json.loads((tmp_path / "route.geojson").read_text())
    assert geo["features"][0]["properties"]["radars"]["exposure_known_frac"] == radars["exposure_known_frac"]


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed")
@pytest.mark.parametrize("text, message", [
    ("lon,lat,mast_m,range_m\n10.0,60.0,15,40000\n", "lies outside the terrain"),
    ("1.5,42.0,15,nan\n", "range_m must be in"),
    ("1.5,42.0,15,-5\n", "range_m must be in"),
    ('{"type": "Feature"}', "must be a Point"),
])
def test_rfppo_plan_refuses_a_bad_radars_file_in_one_line_and_writes_nothing(tmp_path, text, message):
    sites = tmp_path / "sites.csv"
    sites.write_text(text)
    out = subprocess.run([PLAN, rfppo.terrain.default_map_path(), "--start", "1.17,42.05,500", "--goal",
                          "1.15,42.95,500", "--agl", "--radars", sites, "--out", tmp_path / "route"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode > 0 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sites.csv"]


def test_the_corridor_through_the_known_sites_lowers_the_exposure_and_round_trips():
    scenarios = [rfppo.Scenario.paper(seed, radar_sites=6) for seed in range(900_100, 900_106)]
    corridor = scenarios[0].known_site_corridor()
    assert corridor.shape[1] == 3 and np.allclose(corridor[0, :2], scenarios[0].start[:2])
    assert np.allclose(corridor[-1, :2], scenarios[0].goal[:2])
    unknown = rfppo.Scenario.paper(900_100, radar_sites=6, radar_site_known_probability=0.0)
    assert unknown.known_site_corridor().shape == (0, 3)  # only known sites are planned around
    flown = scenarios[0].with_site_corridor()
    assert flown.site_corridor and rfppo.Scenario.from_json(flown.to_json()).site_corridor
    ifds = rfppo.IFDSController()
    plain = [rfppo.simulate(s, ifds).metrics()["exposure_known_frac"] for s in scenarios]
    guided = [rfppo.simulate(s.with_site_corridor(), ifds).metrics()["exposure_known_frac"] for s in scenarios]
    assert np.mean(guided) < np.mean(plain) - 0.01, (plain, guided)  # IFDS keeps the goal near threats: a small gain


def test_the_shipped_sites_policy_observes_the_sites_and_flies_the_corridor():
    from rfppo.policy import shipped_sites_policy_path

    policy = rfppo._core.PolicyFile.load(shipped_sites_policy_path())
    env = policy.env_config
    assert env["site_observation"] and env["site_corridor"] and policy.aircraft == "paper"
    assert policy.observation_size == rfppo._core.PolicyFile.load(rfppo.policy.shipped_policy_path()).observation_size + 17
    controller = evaluation.make_controllers(["rfppo-sites"])["rfppo-sites"]
    scenario = rfppo.Scenario.paper(900_100, radar_sites=6)
    flight = rfppo.simulate(scenario, controller)
    plain = rfppo.simulate(scenario.with_site_corridor(), evaluation.make_controllers(["rfppo"])["rfppo"])
    assert flight.metrics()["reached_goal"]
    assert not np.array_equal(flight.positions[:50], plain.positions[:50])  # its own inputs: not the shipped policy


def _plan_on_an_unseen_tile_with_its_sites(tmp_path, *planner):
    """rfppo-plan with six known sites and --compare-without-radars on a tile training never saw
    (SRTM N43E007, the Maritime Alps): the JSON summary."""
    tile = rfppo.suites.DATA_DIR / "srtm3_n43e007_maritime_alps.tif"
    terrain = rfppo.Terrain.load(str(tile))
    scenario = rfppo.Scenario.paper(1_000_000, terrain, radar_sites=6)
    rows = ["lon,lat,mast_m,range_m"] + [",".join(map(str, (*terrain.to_lonlat(*s.position), s.mast_m, s.range_m)))
                                         for s in scenario.radar_sites]
    sites = tmp_path / "sites.csv"
    sites.write_text("\n".join(rows) + "\n")
    (slon, slat), (glon, glat) = terrain.to_lonlat(*scenario.start[:2]), terrain.to_lonlat(*scenario.goal[:2])
    out = subprocess.run([PLAN, tile, "--start", f"{slon},{slat},500", "--goal", f"{glon},{glat},500", "--agl",
                          *planner, "--radars", sites, "--compare-without-radars"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed")
def test_rfppo_plan_radars_with_the_policy_flies_the_sites_policy_and_sees_less(tmp_path):
    summary = _plan_on_an_unseen_tile_with_its_sites(tmp_path, "--planner", "rfppo")
    assert summary["policy"].endswith("policy-sites.safetensors") and summary["radars"]["policy_observes_sites"]
    assert summary["radars"]["exposure_known_frac"] < summary["radars"]["without_sites"]["exposure_known_frac"]


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed")
def test_rfppo_plan_radars_with_md_rrt_sees_less_on_an_unseen_tile(tmp_path):
    # measured 0.917 / 0.944 / 0.946 against 0.967 / 0.955 / 0.967 without the sites (seeds 1, 2, 3; 2 s each)
    summary = _plan_on_an_unseen_tile_with_its_sites(tmp_path, "--planner", "md-rrt", "--time-limit", "2", "--seed", "1")
    radars = summary["radars"]
    assert radars["known_sites"] == 6 and radars["without_sites"]["exposure_known_frac"] > 0.5
    assert radars["exposure_known_frac"] < radars["without_sites"]["exposure_known_frac"]


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed")
def test_rfppo_plan_refuses_too_many_sites_and_a_comparison_without_sites(tmp_path):
    sites = tmp_path / "sites.csv"
    sites.write_text("".join(f"1.5,{42.0 + 0.001 * k},15,40000\n" for k in range(101)))
    common = [PLAN, rfppo.terrain.default_map_path(), "--start", "1.17,42.05,500", "--goal", "1.15,42.95,500", "--agl"]
    out = subprocess.run(common + ["--radars", sites, "--out", tmp_path / "r"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "more than 100 radar sites" in out.stderr and not (tmp_path / "r.csv").exists()
    out = subprocess.run(common + ["--compare-without-radars"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--compare-without-radars goes with --radars" in out.stderr


def test_bad_generator_settings_and_a_bad_corridor_flag_are_refused_by_name():
    with pytest.raises(ValueError, match="radar_sitez"):
        rfppo.Scenario.generate(1, aircraft="medium-transport", radar_sitez=3)
    with pytest.raises(ValueError, match="radar_sites"):
        rfppo.Scenario.paper(1, radar_sites=-1)
    data = rfppo.Scenario.paper(1).to_dict()
    with pytest.raises(ValueError, match="site_corridor must be true or false"):
        rfppo.Scenario.from_dict({**data, "site_corridor": "yes"})
    scenario = rfppo.Scenario.paper(1)
    with pytest.raises(ValueError, match="more than the limit of 100"):
        scenario.with_radar_sites([rfppo.RadarSite(scenario.start[:2])] * 101)


@pytest.mark.skipif(PLAN is None, reason="rfppo-plan is not installed")
def test_rfppo_plan_with_only_unknown_sites_flies_as_without_them(tmp_path, pyrenees):
    # A mission that knows none of its sites flies the default policy (the sites policy is for known ones):
    # the same flight, point for point, as without --radars; the summary still reports the exposure.
    scenario = rfppo.Scenario.paper(1_000_000, radar_sites=6)
    rows = [f"{','.join(map(str, pyrenees.to_lonlat(*s.position)))},{s.mast_m},{s.range_m},0" for s in scenario.radar_sites]
    sites = tmp_path / "unknown.csv"
    sites.write_text("lon,lat,mast_m,range_m,known\n" + "\n".join(rows) + "\n")
    (slon, slat), (glon, glat) = pyrenees.to_lonlat(*scenario.start[:2]), pyrenees.to_lonlat(*scenario.goal[:2])
    common = [PLAN, rfppo.terrain.default_map_path(), "--start", f"{slon},{slat},500", "--goal", f"{glon},{glat},500",
              "--agl", "--planner", "rfppo", "--format", "csv"]
    with_sites = subprocess.run(common + ["--radars", sites, "--out", tmp_path / "a"], capture_output=True, text=True,
                                timeout=120)
    without = subprocess.run(common + ["--out", tmp_path / "b"], capture_output=True, text=True, timeout=120)
    assert with_sites.returncode == 0 and without.returncode == 0, with_sites.stderr + without.stderr
    summary = json.loads(with_sites.stdout)
    assert summary["policy"].endswith("/policy.safetensors") and summary["radars"]["known_sites"] == 0
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_the_corridor_settings_round_trip_refuse_bad_values_and_a_larger_budget_is_never_more_exposed():
    scenario = rfppo.Scenario.paper(900_101, radar_sites=6)
    changed = scenario.with_settings(corridor_lookahead_m=2000.0, corridor_length_factor=1.05, corridor_threat_rule=0)
    back = rfppo.Scenario.from_json(changed.to_json())
    assert back.to_dict()["corridor"] == {"corridor_lookahead_m": 2000.0, "corridor_clearance_m": 500.0,
                                          "corridor_length_factor": 1.05, "corridor_threat_rule": 0}
    for bad, name in [({"corridor_lookahead_m": -1.0}, "look-ahead"), ({"corridor_length_factor": float("nan")},
                      "length factor"), ({"corridor_threat_rule": 2}, "corridor_threat_rule"), ({"corridr": 1.0}, "corridr")]:
        with pytest.raises(ValueError, match=name):
            scenario.with_settings(**bad)
    # The corridor within each budget: no longer than it, and a larger budget never sees more of it.
    terrain, line = scenario.terrain, np.linalg.norm(scenario.goal[:2] - scenario.start[:2])
    seen = []
    for factor in (1.02, 1.10, 1.15):
        c = scenario.with_settings(corridor_length_factor=factor).known_site_corridor()
        assert np.sum(np.linalg.norm(np.diff(c[:, :2], axis=0), axis=1)) <= factor * line + 1.0
        points = np.column_stack([c[:, :2], terrain.height(c[:, 0], c[:, 1]) + 500.0])
        seen.append(int(np.count_nonzero(scenario.radar_sites_seeing(points, known_only=True))))
    assert seen[0] >= seen[1] >= seen[2] and seen[0] > seen[2], seen


@pytest.mark.parametrize("corridor, message", [
    ("wide", "corridor must be a mapping"),
    ({"corridor_lookahead_m": 1500.0, "budget": 2.0}, "corridor must be a mapping"),
    ({"corridor_length_factor": 9.0}, "length factor"),
    ({"corridor_lookahead_m": "far"}, "corridor_lookahead_m"),
])
def test_a_scenario_file_with_a_bad_corridor_is_refused_naming_it(corridor, message):
    data = rfppo.Scenario.paper(900_101, radar_sites=6).to_dict()
    data["corridor"] = corridor
    with pytest.raises(ValueError, match=message):
        rfppo.Scenario.from_dict(json.loads(json.dumps(data)))

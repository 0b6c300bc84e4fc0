"""Terrain masking (radars, exposure), the look-ahead ground field, the new metrics, the
terrain-following benchmark's bound, and what the policy may see."""

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

import rfppo
from rfppo import FieldConfig, IFDSController, Scenario, Threat, simulate
from rfppo.envs import TFTAEnv, TFTAVectorEnv

ROOT = Path(__file__).resolve().parents[2]
UNSEEN = rfppo.suites.DATA_DIR / "srtm3_n43e007_maritime_alps.tif"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_tf", ROOT / "tools" / "bench" / "bench_terrain_following.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


WEAK = np.array([0.0, -1.0, -1.0, 0.0], np.float32)  # with action_rho = sigma = 0.1: the field's weakest repulsion


def _oncoming(pyrenees):
    """A paper route without its threats and one threat 9 km ahead flying down it at 30 m/s,
    always perceived: (the paper scenario, the one-threat scenario)."""
    s = Scenario.paper(1_000_000, pyrenees, threat_groups=0)
    direction = (s.goal - s.start) / np.linalg.norm(s.goal - s.start)
    oncoming = Threat((s.start + 9_000.0 * direction).tolist(), [2000.0] * 3, r_obs=2000.0, r_threat=500.0,
                      motion=rfppo.Motion.straight((-30.0 * direction[:2]).tolist() + [0.0]))
    return s, Scenario(pyrenees, s.start, s.goal, [oncoming], sensor_range_m=10_000.0, dropout=0.0)


def _fly_weak(pyrenees, scenario, steps, **settings):
    """The env on `scenario` flying WEAK (rho = sigma = 0.1 at a = 0) for up to `steps` steps:
    (the env, the reset observation, [(observation, reward, info)] per step)."""
    env = TFTAEnv(pyrenees, scenarios=[scenario], key_points=False, action_rho=0.1, action_sigma=0.1, **settings)
    first, _ = env.reset(seed=0)
    rows = []
    for _ in range(steps):
        obs, reward, term, trunc, info = env.step(WEAK)
        rows.append((obs, reward, info))
        if term or trunc:
            break
    return env, first, rows


@pytest.fixture(scope="module")
def ridge():
    """0 m ground with a 1000 m ridge along x = 0 (|x| < 1 km), 40 km square, 100 m cells."""
    x = np.arange(-20000.0, 20000.0 + 1.0, 100.0)
    heights = np.where(np.abs(x)[None, :] < 1000.0, 1000.0, 0.0) * np.ones((x.size, 1))
    return rfppo.Terrain.from_array(heights, resolution=100.0, origin=(-20000.0, -20000.0))


def test_a_ridge_masks_a_ground_radar_and_the_exposure_metrics_come_from_the_record(ridge):
    radar = Threat([-12000.0, 15000.0, 15.0], [100.0] * 3, r_obs=50.0, r_threat=0.0, radar_range=20000.0)
    scenario = Scenario(ridge, [-15000.0, 0.0, 500.0], [15000.0, 0.0, 500.0], [radar], sensor_range_m=0.0)
    flight = simulate(scenario, IFDSController())
    seen = np.asarray(flight.detections)
    pos = np.asarray(flight.positions)
    assert seen.shape == (len(pos),)
    assert seen[1:].sum() > 10  # seen on the radar's side of the ridge
    assert not np.any(seen[(pos[:, 0] > 2000.0) & (pos[:, 2] < 1500.0)])  # masked behind it, low
    m = flight.metrics()
    assert m["exposure_frac"] == pytest.approx(np.mean(seen[1:] > 0))
    assert m["exposure_s"] == pytest.approx(np.sum(seen[1:] > 0) * scenario.dt_s)


def test_radar_coverage_is_what_the_flight_records_and_refuses_bad_points(ridge, pyrenees):
    radar = Threat([-12000.0, 15000.0, 15.0], [100.0] * 3, r_obs=50.0, r_threat=0.0, radar_range=20000.0)
    scenario = Scenario(ridge, [-15000.0, 0.0, 500.0], [15000.0, 0.0, 500.0], [radar], sensor_range_m=0.0)
    # open ground on the radar's side, masked low behind the ridge, seen high above it, out of range
    np.testing.assert_array_equal(scenario.radars_seeing([[-8000.0, 0.0, 500.0], [8000.0, 0.0, 500.0],
                                                          [2000.0, 10000.0, 9000.0], [-12000.0, -15000.0, 500.0]]),
                                  [1, 0, 1, 0])
    paper = Scenario.paper(1_000_004, pyrenees)
    flight = simulate(paper, IFDSController())
    pos, times = np.asarray(flight.positions), np.asarray(flight.times)
    for i in range(0, len(pos), 97):
        assert paper.radars_seeing(pos[i], times[i])[0] == flight.detections[i]
    with pytest.raises(ValueError, match="shape"):
        paper.radars_seeing(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="not finite"):
        paper.radars_seeing([[0.0, 0.0, np.nan]])


def test_the_least_exposed_track_hides_where_the_grid_allows():
    bench = _bench()
    inf = np.inf
    # 5 stations x 5 offsets; the centre column is seen except at the ends, the left one hidden
    seen = np.array([[1, 0, 0, 1, 1],
                     [1, 0, 1, 1, 1],
                     [1, 0, 1, 1, 1],
                     [1, 0, 1, 1, 1],
                     [1, 1, 0, 1, inf]], dtype=float)
    exposed, track = bench.least_exposed_track(seen, 2, 1)
    assert exposed == 0.0
    np.testing.assert_array_equal(track, [2, 1, 1, 1, 2])
    assert bench.least_exposed_track(seen, 2, 0)[0] == 3.0  # no turning: the straight column
    assert bench.least_exposed_track(np.full((3, 3), inf), 1, 1)[0] == inf


def test_height_and_angle_metrics_are_recomputed_from_the_record(pyrenees):
    flight = simulate(Scenario.paper(1_000_003, pyrenees), IFDSController())
    m = flight.metrics()
    agl = np.asarray(flight.heights_above_ground)[1:]
    assert m["agl_median_m"] == pytest.approx(np.median(agl))
    assert m["agl_p90_m"] == pytest.approx(np.quantile(agl, 0.9))
    seg = np.diff(np.asarray(flight.positions), axis=0)
    angle = np.degrees(np.arctan2(seg[:, 2], np.linalg.norm(seg[:, :2], axis=1)))
    assert m["max_dive_deg"] == pytest.approx(-angle.min())
    assert m["climb_p99_deg"] == pytest.approx(np.quantile(angle[angle >= 0], 0.99))
    assert m["dive_p99_deg"] == pytest.approx(np.quantile(-angle[angle < 0], 0.99))
    assert 0.0 < m["exposure_frac"] <= 1.0  # the paper-style threats carry radars


def test_radars_change_no_flight_and_paper_scenarios_keep_their_threats(pyrenees):
    with_radars = Scenario.paper(1_000_001, pyrenees)
    without = Scenario.paper(1_000_001, pyrenees, radar_range_min_m=0.0, radar_range_max_m=0.0)
    assert [t.center.tolist() for t in with_radars.threats] == [t.center.tolist() for t in without.threats]
    assert all(15_000.0 <= t.radar_range <= 30_000.0 and t.radar_height == 15.0 for t in with_radars.threats)
    a, b = simulate(with_radars, IFDSController()), simulate(without, IFDSController())
    np.testing.assert_array_equal(a.positions, b.positions)
    assert b.metrics()["exposure_frac"] == 0.0 < a.metrics()["exposure_frac"]


def test_the_observation_never_carries_what_the_aircraft_has_not_perceived(pyrenees):
    """Radars (the simulator's truth) and threats beyond the sensor range leave the observation
    unchanged; the reward may use them."""
    def rollout(**generator):
        env = TFTAEnv(pyrenees, key_points=False, scenario_seed_low=1_000_000, scenario_seed_high=1_000_001,
                      exposure_weight=1.0, **generator)
        obs, _ = env.reset(seed=0)
        observations, exposures = [obs], []
        for _ in range(300):
            obs, _, term, trunc, info = env.step(np.zeros(4, np.float32))
            observations.append(obs)
            exposures.append(info["r_exposure"])
            if term or trunc:
                break
        return np.asarray(observations), np.asarray(exposures)

    seen, exposed = rollout()
    blind, unexposed = rollout(radar_range_min_m=0.0, radar_range_max_m=0.0)
    np.testing.assert_array_equal(seen, blind)
    assert exposed.min() == -1.0 and unexposed.min() == 0.0
    # a threat far beyond the sensor range fills no slot
    far = Threat([0.0, 60_000.0, 1000.0], [3000.0] * 3, radar_range=100_000.0)
    s = Scenario.paper(1_000_000, pyrenees)
    lonely = Scenario(pyrenees, s.start, s.goal, [far], sensor_range_m=10_000.0)
    obs, _ = TFTAEnv(pyrenees, scenarios=[lonely], key_points=False).reset(seed=0)
    assert not np.any(obs[18:50])


def test_foresight_and_in_band_terms_are_what_the_filter_and_the_band_say(pyrenees):
    """r_margin is the safety filter's judgement of the proposed action (negative flying weakly
    at an oncoming threat, zero far from it), it enters the reward with its weight and changes no
    flight; the in-band bonus is in r_shaping exactly on the steps inside the band."""
    _, scenario = _oncoming(pyrenees)

    def rollout(**weights):
        env, _, rows = _fly_weak(pyrenees, scenario, 80, **weights)
        # the observation's height above the ground
        return np.asarray([(reward, info["r_margin"], info["r_shaping"], obs[7] * env.config.height_scale_m)
                           for obs, reward, info in rows], np.float64)

    plain, foresight = rollout(), rollout(margin_weight=3.0, in_band_weight=0.25)
    np.testing.assert_array_equal(plain[:, 3], foresight[:, 3])  # the same flight
    assert np.all(plain[:, 1] == 0.0)  # not computed without its weight
    assert foresight[:, 1].min() < -0.1 and np.all(foresight[:, 1] >= -1.0) and np.all(foresight[:, 1] <= 0.0)
    bonus = foresight[:, 2] - plain[:, 2]
    inside = (foresight[:, 3] > 455.0) & (foresight[:, 3] < 545.0)
    outside = (foresight[:, 3] < 445.0) | (foresight[:, 3] > 555.0)
    assert inside.any() and outside.any()
    np.testing.assert_allclose(bonus[inside], 0.25, atol=1e-5)
    np.testing.assert_allclose(bonus[outside], 0.0, atol=1e-5)
    np.testing.assert_allclose(foresight[:, 0] - plain[:, 0], 3.0 * foresight[:, 1] + bonus, atol=1e-3)


def test_the_foresight_observation_is_the_filters_look_ahead_of_what_was_perceived(pyrenees):
    """foresight_observation adds three features: the filter's look-ahead margin (km) of keeping
    the previous action — the r_margin the next step charges for that same action — and of
    breaking left / right; an unperceived threat leaves them at the observation's limit, and
    the rest of the observation is unchanged."""
    s, scenario = _oncoming(pyrenees)

    def rollout(scenario, **settings):
        _, first, rows = _fly_weak(pyrenees, scenario, 60, margin_weight=1.0, **settings)
        return np.asarray([first] + [obs for obs, _, _ in rows]), np.asarray([info["r_margin"] for _, _, info in rows])

    plain, _ = rollout(scenario)
    seen, r_margin = rollout(scenario, foresight_observation=True)
    assert seen.shape[1] == plain.shape[1] + 3
    np.testing.assert_array_equal(seen[:, :-3], plain)
    keep = seen[1:-1, -3]  # after step j: keeping WEAK, which step j + 1 proposes again
    np.testing.assert_allclose(np.clip(keep, -1.0, 0.0), r_margin[1:], atol=1e-6)
    assert keep.min() < 0.0 and np.isfinite(seen[:, -3:]).all()
    far = Threat([0.0, 60_000.0, 1000.0], [3000.0] * 3)
    lonely, _ = rollout(Scenario(pyrenees, s.start, s.goal, [far], sensor_range_m=10_000.0), foresight_observation=True)
    assert np.all(lonely[:, -3:] == 10.0)


def test_the_edge_observation_is_how_far_the_map_reaches_along_and_across_the_track(pyrenees):
    """edge_observation adds three features: the distance (in 10 km, clipped at 10) from the
    aircraft to the map's edge straight ahead, to the left and to the right of its track; the rest
    of the observation is unchanged."""
    _, scenario = _oncoming(pyrenees)
    xmin, xmax, ymin, ymax = pyrenees.bounds

    def to_edge(x, y, dx, dy):
        ts = [(b - v) / d for v, d, lo, hi in ((x, dx, xmin, xmax), (y, dy, ymin, ymax)) if d != 0
              for b in ((hi,) if d > 0 else (lo,))]
        return min(min(ts) / 10_000.0, 10.0)

    def rollout(**settings):
        env, first, rows = _fly_weak(pyrenees, scenario, 20, **settings)  # (ends before the threat)
        return env, np.asarray([obs for obs, _, _ in rows])

    _, plain = rollout()
    env, seen = rollout(edge_observation=True)
    assert seen.shape[1] == plain.shape[1] + 3
    np.testing.assert_array_equal(seen[:, :-3], plain)
    position, track, *_ = env.native.state(0)  # after the last step: the last observation's state
    c, s = math.cos(track), math.sin(track)
    expected = [to_edge(position[0], position[1], c, s), to_edge(position[0], position[1], -s, c),
                to_edge(position[0], position[1], s, -c)]
    np.testing.assert_allclose(seen[-1, -3:], expected, rtol=1e-5)
    assert 0.0 < seen[-1, -2] < 10.0 and 0.0 < seen[-1, -1] < 10.0  # the map's sides are within 100 km


def test_the_shield_term_is_minus_one_exactly_where_the_filter_stepped_in(pyrenees):
    """r_shield (shielded training): -1 on the steps the safety filter replaced the proposal, 0
    elsewhere and always 0 without the filter; it enters the reward with its weight and changes no
    flight."""
    _, scenario = _oncoming(pyrenees)

    def rollout(**settings):
        _, _, rows = _fly_weak(pyrenees, scenario, 120, **settings)
        return np.asarray([(reward, info["r_shield"], obs[7]) for obs, reward, info in rows], np.float64)

    bare = rollout(shield_weight=2.0)
    shielded, weighted = rollout(safety_filter=True), rollout(safety_filter=True, shield_weight=2.0)
    assert np.all(bare[:, 1] == 0.0)
    assert set(np.unique(shielded[:, 1])) == {-1.0, 0.0}
    np.testing.assert_array_equal(shielded[:, 2], weighted[:, 2])  # the same flight
    np.testing.assert_allclose(weighted[:, 0] - shielded[:, 0], 2.0 * weighted[:, 1], atol=1e-4)


def test_an_ended_episode_reports_how_many_of_its_steps_the_filter_replaced(pyrenees):
    """The vector env's info["filtered_steps"] at an episode's end (what hard-scenario replay
    counts, docs/model.md 6.7) is the number of its steps with r_shield = -1; 0 without the filter."""
    _, scenario = _oncoming(pyrenees)

    def fly(**settings):
        env = TFTAVectorEnv(1, pyrenees, scenarios=[scenario], key_points=False, action_rho=0.1, action_sigma=0.1,
                            max_steps=90, **settings)
        env.reset(seed=0)
        shielded = 0
        while True:
            _, _, term, trunc, info = env.step(np.asarray([WEAK], np.float32))
            shielded += int(info["r_shield"][0] != 0.0)
            if term[0] or trunc[0]:
                return shielded, int(info["filtered_steps"][0]), int(info["scenario_seed"][0])

    counted, reported, index = fly(safety_filter=True)
    assert counted > 0 and reported == counted and index == 0  # a scenario list: its index
    assert fly()[:2] == (0, 0)


def test_a_policy_flies_the_field_it_was_trained_in(pyrenees):
    """The shipped policy was trained with the env's look-ahead constants (750 m, 2), IFDS's
    FieldConfig defaults are 500 m and 1: simulate flies each in its own, and the policy's flight
    equals one flown on a scenario that already carries the trained field."""
    controller = rfppo.PolicyController.load(safety_filter=False)
    paper = FieldConfig()
    assert (paper.ground_field, paper.lookahead_slope_baseline_m, paper.lookahead_ground_gain) == ("paper", 500.0, 1.0)
    trained = controller.trained_field(paper)
    assert (trained.ground_field, trained.lookahead_slope_baseline_m, trained.lookahead_ground_gain,
            trained.lookahead_climb_share) == ("look-ahead", 750.0, 2.0, 0.6)
    steeper = rfppo.EnvConfig(lookahead_climb_share=0.9).to_native()  # an env's climb share reaches its field
    assert rfppo._core.NativeEnvConfig(steeper).trained_field(paper).lookahead_climb_share == 0.9
    scenario = Scenario.paper(1_000_003, pyrenees)
    a = simulate(scenario, controller, max_steps=150)
    b = simulate(scenario.with_field(trained), controller, max_steps=150)
    np.testing.assert_array_equal(a.positions, b.positions)
    # the same policy in IFDS's default look-ahead constants flies elsewhere
    other = FieldConfig(ground_field="look-ahead")
    c = simulate(scenario.with_field(other), IFDSController(ground_field="look-ahead"), max_steps=150)
    d = simulate(scenario.with_field(trained), IFDSController(ground_field="look-ahead"), max_steps=150)
    assert np.abs(np.asarray(c.positions) - np.asarray(d.positions)).max() > 1.0


def test_the_look_ahead_ground_field_follows_the_terrain_better_than_eq3(pyrenees):
    seeds = range(1_000_000, 1_000_006)
    band = {}
    for field in ("paper", "look-ahead"):
        flights = [simulate(Scenario.paper(s, pyrenees, threat_groups=0), IFDSController(ground_field=field))
                   for s in seeds]
        assert all(f.status == "reached_goal" for f in flights)
        band[field] = np.mean([f.metrics()["clearance_in_band_frac"] for f in flights])
    assert band["look-ahead"] >= 0.4 and band["look-ahead"] > 1.5 * band["paper"], band


def test_ground_field_settings_round_trip_and_bad_names(pyrenees):
    s = Scenario.paper(1_000_002, pyrenees, field="look-ahead")
    assert s.field.ground_field == "look-ahead"
    back = Scenario.from_json(s.to_json(), pyrenees)
    assert back.field.ground_field == "look-ahead"
    assert [t.radar_range for t in back.threats] == [t.radar_range for t in s.threats]
    assert [t.radar_height for t in back.threats] == [t.radar_height for t in s.threats]
    assert s.with_ground_field("paper").field.lookahead_m == s.field.lookahead_m
    with pytest.raises(ValueError, match="unknown ground field 'ahead'"):
        FieldConfig(ground_field="ahead")
    with pytest.raises(ValueError, match="unknown ground field"):
        IFDSController(ground_field="ahead")
    with pytest.raises(ValueError, match="lookahead_step_m"):
        FieldConfig(lookahead_step_m=0.0)
    with pytest.raises(ValueError, match="lookahead_ground_gain must lie in .*got -1"):
        FieldConfig(lookahead_ground_gain=-1.0)
    with pytest.raises(ValueError, match="lookahead_slope_baseline_m must lie in"):
        FieldConfig(lookahead_slope_baseline_m=0.0)
    # the look-ahead constants survive the scenario's JSON
    tuned = s.with_field(FieldConfig(ground_field="look-ahead", lookahead_slope_baseline_m=1000.0,
                                     lookahead_ground_gain=3.0))
    back = Scenario.from_json(tuned.to_json(), pyrenees).field
    assert (back.lookahead_slope_baseline_m, back.lookahead_ground_gain) == (1000.0, 3.0)
    with pytest.raises(ValueError, match="radar_range_max_m"):
        Scenario.paper(1, pyrenees, radar_range_min_m=30_000.0, radar_range_max_m=15_000.0)
    with pytest.raises(ValueError, match="threat_volume"):
        Scenario.paper(1, pyrenees, threat_volume="cube")
    with pytest.raises(ValueError, match="radar_range"):
        Threat([0.0, 0.0, 0.0], [1.0] * 3, radar_range=-1.0)
    with pytest.raises(ValueError, match="radar_height"):
        Threat([0.0, 0.0, 0.0], [1.0] * 3, radar_height=-5.0)
    column = Scenario.paper(1, pyrenees, threat_volume="column")
    assert all(t.semi_axes[2] == 8000.0 and t.exponents[2] == 2.0 for t in column.threats)


def test_the_lowest_profile_bound():
    distance = np.arange(0.0, 20_001.0, 100.0)
    ground = np.where((distance > 8000) & (distance < 10_000), 1000.0, 0.0)  # a 1 km plateau, 2 km long
    aircraft = rfppo.Aircraft(max_climb_deg=10.0, max_dive_deg=20.0)
    z = np.asarray(rfppo._core.lowest_profile(ground, distance, 500.0, aircraft))
    assert np.all(z >= ground + 500.0 - 1e-9)
    slopes = np.diff(z) / np.diff(distance)
    assert slopes.max() <= np.tan(np.radians(10.0)) + 1e-9 and slopes.min() >= -np.tan(np.radians(20.0)) - 1e-9
    assert z[0] == pytest.approx(500.0) and z[20] == pytest.approx(500.0) and z[-1] == pytest.approx(500.0)
    assert z[90] == pytest.approx(1500.0)  # on the plateau
    # the climb starts 1000 / tan(10 deg) = 5.67 km before it: above the band 4 km before
    assert z[40] == pytest.approx(1500.0 - 4100.0 * np.tan(np.radians(10.0)))
    # the benchmark's bound: the fraction of the track the profile holds in the band
    bench = _bench()
    flat = rfppo.Terrain.from_array(np.zeros((50, 50)), 500.0)
    line = np.stack([np.linspace(1000.0, 20_000.0, 200), np.full(200, 5000.0)], axis=1)
    assert bench.band_bound(flat, line, aircraft, (450.0, 550.0)) == 1.0


@pytest.mark.slow
def test_the_terrain_following_benchmark_runs_on_the_unseen_raster():
    bench = _bench()
    terrain = rfppo.Terrain.load([str(UNSEEN)])
    r = bench.run_terrain(terrain, range(1_000_000, 1_000_002), None, ("rfppo-unfiltered", "ifds"))
    assert 0.0 < r["straight_line_bound_in_band_frac"] <= 1.0
    assert set(r["must_show"]) >= {"bare_goal_ge_95pct", "bare_exposure_le_half_ifds",
                                   "ifds_lookahead_no_threats_in_band_ge_40pct"}
    json.dumps(r)


def test_the_teacher_action_is_the_field_the_filter_flew(pyrenees):
    """Filter distillation's target: where the filter replaced the proposal by a field, the
    teacher action maps to that field (flying it without the filter flies the same track); where
    the proposal stood, it is the proposal with mask 0; a heading manoeuvre has mask 0 too."""
    _, scenario = _oncoming(pyrenees)
    weak = np.array([0.0, -1.0, -1.0, 0.0], np.float32)  # the default map's weakest repulsion

    def fly(actions=None, **settings):
        env = TFTAEnv(pyrenees, scenarios=[scenario], key_points=False, **settings)
        env.reset(seed=0)
        rows = []
        for t in range(120):
            obs, _, term, trunc, info = env.step(weak if actions is None else actions[t])
            rows.append((obs, info))
            if term or trunc or (actions is not None and t + 1 == len(actions)):
                break
        return env, rows

    env, shielded = fly(safety_filter=True)
    mask = np.array([info["teacher_mask"] for _, info in shielded])
    shield = np.array([info["r_shield"] for _, info in shielded])
    teacher = np.array([info["teacher_action"] for _, info in shielded])
    assert mask.sum() >= 3 and np.all(shield[mask == 1] == -1.0)
    np.testing.assert_array_equal(teacher[(mask == 0) & (shield == 0)], np.broadcast_to(weak, teacher[(mask == 0) & (shield == 0)].shape))
    for a in teacher[mask == 1]:  # the filter's fields: repulsion and tangential strengths at least IFDS's
        beta, rho, sigma, _ = env.native.map_action(a.tolist())
        assert rho >= 0.6 - 1e-5 and sigma >= 0.8 - 1e-5 and beta == pytest.approx(1.0)  # the proposed beta
    heading = np.flatnonzero((mask == 0) & (shield == -1.0))
    end = heading[0] if heading.size else len(shielded)  # a constant heading has no action: replay up to it
    _, replay = fly(actions=np.where(mask[:end, None] == 1, teacher[:end], weak), safety_filter=False)
    np.testing.assert_allclose([obs[:10] for obs, _ in replay], [obs[:10] for obs, _ in shielded[:end]], atol=2e-4)
    assert np.all([info["teacher_mask"] == 0 for _, info in replay])  # no filter, nothing taught


def test_the_map_edge_deflection_is_a_field_setting_the_env_passes_to_its_scenarios(pyrenees):
    """FieldConfig(edge_margin_m) round-trips through field_to_dict, a negative one is refused by
    name, and an env's edge_margin_m is the field its policy flies (trained_field)."""
    from rfppo.scenario import field_to_dict

    field = FieldConfig(ground_field="look-ahead", edge_margin_m=6000.0)
    assert FieldConfig(**field_to_dict(field)).edge_margin_m == 6000.0 and FieldConfig().edge_margin_m == 0.0
    with pytest.raises(ValueError, match="edge_margin_m"):
        FieldConfig(edge_margin_m=-1.0)
    _, info = TFTAEnv(pyrenees, key_points=False, edge_margin_m=6000.0).reset(seed=0)
    assert info["scenario"].field.edge_margin_m == 6000.0
    native = rfppo._core.NativeEnvConfig(rfppo.envs.EnvConfig(edge_margin_m=6000.0).to_native())
    assert native.trained_field(FieldConfig()).edge_margin_m == 6000.0

"""Threats, the fluid field, the kinematic correction and whole flights, through the Python API."""

import json
import math

import numpy as np
import pytest

import rfppo
from rfppo import _core

import field_reference as ref


@pytest.fixture(scope="module")
def flat():
    return rfppo.Terrain.from_array(np.full((201, 201), 200.0), resolution=1000.0, origin=(-100e3, -100e3))


def random_threats(rng, n, t):
    motions = [rfppo.Motion.static(), rfppo.Motion.straight([20, -5, 0]),
               rfppo.Motion.circular([0, 0], 3000, 0.01), rfppo.Motion.sine([1, 0.5], 2000, 200, 10),
               rfppo.Motion.tangent([0.2, 1], 1500, 150, 8)]
    out = []
    for k in range(n):
        c = rng.uniform([-8000, -8000, 500], [8000, 8000, 3000])
        axes = rng.uniform(800, 3000, 3)
        exps = rng.choice([1.0, 1.5, 2.0], 3)
        out.append(rfppo.Threat(c, axes, exps, motion=motions[k % len(motions)]))
    return out


def test_numpy_reference_agrees_with_cpp_to_1e9(flat):
    rng = np.random.default_rng(0)
    cfg = rfppo.FieldConfig()
    worst = 0.0
    for trial in range(300):
        t = float(rng.uniform(0, 300))
        threats = random_threats(rng, int(rng.integers(0, 6)), t)
        p = rng.uniform([-12000, -12000, 250], [12000, 12000, 4000])
        goal = np.array([60000.0, 30000.0, 800.0])
        beta, rho, sigma = rng.uniform(0.1, 4, 3)
        theta = float(rng.uniform(-math.pi, math.pi))
        got = np.asarray(_core.field_velocity(p, goal, threats, t, flat.native, beta, rho, sigma, theta, 150.0, cfg))
        spec = [(np.asarray(th.center_at(t)), np.asarray(th.velocity_at(t)), np.asarray(th.semi_axes),
                 np.asarray(th.exponents)) for th in threats]
        want = ref.field_velocity(p, goal, spec, t, flat.height(p[0], p[1]), flat.normal(p[0], p[1]),
                                  beta, rho, sigma, theta, 150.0)
        err = np.max(np.abs(got - want)) / max(1.0, np.max(np.abs(want)))
        worst = max(worst, err)
    assert worst < 1e-9


def test_far_from_threats_the_flow_is_nominal(flat):
    cfg = rfppo.FieldConfig()
    far = [rfppo.Threat([0, 25000, 1000], [2000] * 3)]
    p, goal = np.array([0.0, 0.0, 700.0]), np.array([50000.0, 0.0, 700.0])
    v = np.asarray(_core.field_velocity(p, goal, far, 0.0, flat.native, 1.0, 0.6, 0.8, 1.1, 150.0, cfg))
    nominal = (goal - p) / np.linalg.norm(goal - p) * 150.0  # at the equilibrium clearance of beta = 1
    np.testing.assert_allclose(v, nominal, atol=1e-9)


def test_threat_surface_and_motion():
    th = rfppo.Threat([0, 0, 1000], [2000, 1000, 500], motion=rfppo.Motion.circular([0, -3000], 3000, 0.05))
    assert th.threat_function([2000, 0, 1000]) == pytest.approx(1.0)
    assert th.threat_function([0, 0, 1500]) == pytest.approx(1.0)
    assert th.r_obs == 2000.0 and th.r_threat == 2000.0  # defaults: largest semi-axis
    c = np.array([th.center_at(t) for t in np.linspace(0, 200, 50)])
    np.testing.assert_allclose(np.hypot(c[:, 0], c[:, 1] + 3000), 3000.0)
    assert th.motion.kind == "circular"


def test_kinematic_limits_hold_through_python():
    ac = rfppo.Aircraft()
    rng = np.random.default_rng(1)
    lo, hi = -math.radians(ac.max_dive_deg), math.radians(ac.max_climb_deg)
    for _ in range(500):
        p = rng.uniform(-1000, 1000, 3)
        track, climb = rng.uniform(-math.pi, math.pi), rng.uniform(lo, hi)
        r = _core.kinematic_correction(p, track, climb, p + rng.uniform(-500, 500, 3), 1.0, ac)
        assert abs(math.remainder(r["track"] - track, 2 * math.pi)) <= math.radians(ac.max_turn_rate_deg_s) + 1e-12
        assert lo - 1e-12 <= r["climb"] <= hi + 1e-12
        down, up = ac.max_climb_rate_deg_s(math.degrees(climb))
        assert math.radians(down) - 1e-12 <= r["climb"] - climb <= math.radians(up) + 1e-12
    # R_min = v^2 / (g tan(phi))
    assert ac.min_turn_radius == pytest.approx(ac.cruise_speed_m_s**2 / (9.80665 * math.tan(math.radians(ac.max_bank_deg))))


def test_ifds_baseline_on_20_paper_seeds(pyrenees):
    ac = rfppo.Aircraft()
    reached = 0
    for seed in range(20):
        scenario = rfppo.Scenario.paper(seed, pyrenees)
        flight = rfppo.simulate(scenario, rfppo.IFDSController(rho=0.6, sigma=0.8, theta=1.1))
        m = flight.metrics()
        assert not m["terrain_collision"], seed
        assert m["min_clearance_m"] > 0.0
        assert m["max_climb_deg"] <= ac.max_climb_deg + 1e-9
        assert m["max_turn_rate_deg_s"] <= ac.max_turn_rate_deg_s + 1e-9
        assert np.all(np.degrees(flight.climb_angles) <= ac.max_climb_deg + 1e-9)
        assert np.all(np.degrees(flight.climb_angles) >= -ac.max_dive_deg - 1e-9)
        _, up = ac.max_climb_rate_deg_s(-ac.max_dive_deg)  # the largest climb-angle rate anywhere
        assert m["max_climb_rate_deg_s"] <= up + 1e-9
        reached += m["reached_goal"]
    assert reached >= 16  # at least 80 %


def test_flight_record_and_metrics(pyrenees):
    scenario = rfppo.Scenario.paper(4, pyrenees)
    flight = rfppo.simulate(scenario, rfppo.IFDSController())
    n = len(flight.times)
    steps = flight.metrics()["steps"]
    assert flight.positions.shape == (n, 3) and n == steps + 1
    assert flight.actions.shape == (steps, 4) and flight.decision_times.shape == (steps,)
    assert flight.threat_distances.shape == (n, len(scenario.threats))
    np.testing.assert_allclose(flight.actions[0], [1.0, 0.6, 0.8, 1.1])
    np.testing.assert_allclose(np.diff(flight.times), scenario.dt_s)
    hag = flight.positions[:, 2] - pyrenees.height(flight.positions[:, 0], flight.positions[:, 1])
    np.testing.assert_allclose(flight.heights_above_ground, hag, atol=1e-6)
    m = flight.metrics()
    for key in ("reached_goal", "terrain_collision", "threat_collision", "path_length_km", "max_climb_deg",
                "smoothness", "min_threat_distance_m", "clearance_in_band_frac", "steps",
                "decision_ms_median", "decision_ms_p99"):
        assert key in m
    seg = np.diff(flight.positions, axis=0)
    assert m["path_length_km"] == pytest.approx(np.linalg.norm(seg, axis=1).sum() / 1e3)
    cosang = np.sum(seg[1:] * seg[:-1], axis=1) / np.linalg.norm(seg[1:], axis=1) / np.linalg.norm(seg[:-1], axis=1)
    assert m["smoothness"] == pytest.approx(np.mean(np.arccos(np.clip(cosang, -1, 1)) ** 2), rel=1e-6, abs=1e-12)
    low, high = scenario.band_m
    in_band = (flight.heights_above_ground[1:] > low) & (flight.heights_above_ground[1:] < high)
    assert m["clearance_in_band_frac"] == pytest.approx(in_band.mean())
    assert m["min_threat_distance_m"] == pytest.approx(flight.threat_distances.min())
    json.dumps(m)  # plain JSON types


def test_python_controller_flies_the_same_path_as_the_cpp_loop(pyrenees):
    class Fixed:
        def act(self, state):
            assert state.position.shape == (3,)
            return (1.0, 0.6, 0.8, 1.1)

    scenario = rfppo.Scenario.paper(2, pyrenees)
    a = rfppo.simulate(scenario, rfppo.IFDSController())
    b = rfppo.simulate(scenario, Fixed())
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.status == b.status


def test_same_seed_same_flight_and_json_round_trip(pyrenees):
    s1 = rfppo.Scenario.paper(5, pyrenees)
    s2 = rfppo.Scenario.paper(5, pyrenees)
    assert s1.to_json() == s2.to_json()
    assert rfppo.Scenario.paper(6, pyrenees).to_json() != s1.to_json()
    back = rfppo.Scenario.from_json(s1.to_json(), pyrenees)
    assert back.to_json() == s1.to_json()
    f1 = rfppo.simulate(s1, rfppo.IFDSController())
    f2 = rfppo.simulate(back, rfppo.IFDSController())
    np.testing.assert_array_equal(f1.positions, f2.positions)
    d = json.loads(s1.to_json())
    assert d["start_lonlat"][1] == pytest.approx(pyrenees.to_lonlat(*s1.start[:2])[1])
    assert {t["motion"]["kind"] for t in d["threats"]} == {"sine", "circular", "tangent", "straight"}
    assert abs(s1.distance_km - 100.0) < 1.0


def test_paper_scenario_crosses_the_mountains(pyrenees):
    s = rfppo.Scenario.paper(0, pyrenees)
    x = np.linspace(s.start[0], s.goal[0], 200)
    y = np.linspace(s.start[1], s.goal[1], 200)
    assert pyrenees.height(x, y).max() > 2000.0  # the straight line meets high terrain
    assert len(s.threats) >= 10 and s.sensor_range_m == 10000.0 and s.dropout == 0.05


# ---------------------------------------------------------------------- bad input


@pytest.mark.parametrize("kwargs, word", [
    (dict(center=[0, 0, np.nan], semi_axes=[1, 1, 1]), "finite"),
    (dict(center=[0, 0, 0], semi_axes=[1, 0, 1]), "semi-axis b"),
    (dict(center=[0, 0, 0], semi_axes=[1, 1, -2]), "semi-axis c"),
    (dict(center=[0, 0, 0], semi_axes=[1, 1, 1], r_obs=0.0), "r_obs"),
    (dict(center=[0, 0, 0], semi_axes=[1, 1, 1], exponents=[1, 1, 0.2]), "exponent f"),
    (dict(center=[0, 0], semi_axes=[1, 1, 1]), "3 components"),
])
def test_bad_threats(kwargs, word):
    with pytest.raises(ValueError, match=word):
        rfppo.Threat(**kwargs)


@pytest.mark.parametrize("make, word", [
    (lambda: rfppo.Motion.sine([1, 0], 100, 10, -1.0), "speed"),
    (lambda: rfppo.Motion.sine([0, 0], 100, 10, 1.0), "direction"),
    (lambda: rfppo.Motion.circular([0, 0], 0.0, 0.1), "radius"),
    (lambda: rfppo.Motion.straight([np.inf, 0, 0]), "finite"),
    (lambda: rfppo.Motion.tangent([1, 0], 100, 10, 5, max_angle=2.0), "max_angle"),
    (lambda: rfppo.Aircraft(cruise_speed_m_s=0.0), "cruise speed"),
    (lambda: rfppo.Aircraft(max_climb_deg=float("nan")), "climb"),
    (lambda: rfppo.IFDSController(rho=-0.6), "rho"),
    (lambda: rfppo.IFDSController(theta=float("inf")), "theta"),
])
def test_bad_parameters(make, word):
    with pytest.raises(ValueError, match=word):
        make()


def test_bad_scenarios(pyrenees):
    s = rfppo.Scenario.paper(0, pyrenees)
    ground = pyrenees.height(s.start[0], s.start[1])
    with pytest.raises(ValueError, match="under the ground"):
        rfppo.Scenario(pyrenees, [s.start[0], s.start[1], ground - 10], s.goal)
    with pytest.raises(ValueError, match="off the map"):
        rfppo.Scenario(pyrenees, s.start, [1e7, 0, 1000])
    with pytest.raises(ValueError, match="finite"):
        rfppo.Scenario(pyrenees, [np.nan, 0, 1000], s.goal)
    with pytest.raises(ValueError, match="dt"):
        rfppo.Scenario(pyrenees, s.start, s.goal, dt_s=-1.0)
    with pytest.raises(ValueError, match="dropout"):
        rfppo.Scenario(pyrenees, s.start, s.goal, dropout=1.5)
    with pytest.raises(ValueError, match="missing the key 'goal'"):
        rfppo.Scenario.from_json('{"start": [0, 0, 1000]}', pyrenees)
    with pytest.raises(ValueError, match="JSON"):
        rfppo.Scenario.from_json("{not json", pyrenees)
    with pytest.raises(ValueError, match="threat 3 has an unknown motion kind 'zigzag'"):
        rfppo.scenario.threat_from_dict({"center": [0, 0, 0], "semi_axes": [1, 1, 1], "motion": {"kind": "zigzag"}}, 3)
    with pytest.raises(ValueError, match="threat 0 is missing the key 'semi_axes'"):
        rfppo.scenario.threat_from_dict({"center": [0, 0, 0]})
    with pytest.raises(ValueError, match="threat 0 sine motion is missing the key 'period'"):
        rfppo.scenario.threat_from_dict({"center": [0, 0, 0], "semi_axes": [1, 1, 1],
                                         "motion": {"kind": "sine", "direction": [1, 0], "amplitude": 5, "speed": 2}})


def test_nan_actions_from_a_controller_raise(pyrenees):
    class Broken:
        def act(self, state):
            return (np.nan, 0.6, 0.8, 1.1)

    with pytest.raises(ValueError, match="beta"):
        rfppo.simulate(rfppo.Scenario.paper(1, pyrenees), Broken())

    class Short:
        def act(self, state):
            return (1.0, 0.6)

    with pytest.raises(ValueError, match="beta, rho, sigma, theta"):
        rfppo.simulate(rfppo.Scenario.paper(1, pyrenees), Short())


def test_fly_cli(tmp_path):
    import subprocess
    import sys

    png, scen = tmp_path / "f.png", tmp_path / "s.json"
    out = subprocess.run([sys.executable, "-c", "import sys, rfppo.cli; sys.exit(rfppo.cli.fly_main())",
                          "--seed", "3", "--png", str(png), "--save-scenario", str(scen)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["metrics"]["steps"] > 100 and png.read_bytes()[:4] == b"\x89PNG"
    again = subprocess.run([sys.executable, "-c", "import sys, rfppo.cli; sys.exit(rfppo.cli.fly_main())",
                            "--scenario-file", str(scen)], capture_output=True, text=True, timeout=300)
    assert json.loads(again.stdout)["metrics"] == report["metrics"] | {
        "decision_ms_median": json.loads(again.stdout)["metrics"]["decision_ms_median"],
        "decision_ms_p99": json.loads(again.stdout)["metrics"]["decision_ms_p99"]}
    bad = subprocess.run([sys.executable, "-c", "import sys, rfppo.cli; sys.exit(rfppo.cli.fly_main())",
                          "--rho", "-1"], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "rho" in bad.stderr and bad.stderr.count("\n") == 1


# ---------------------------------------------------------------- the safety filter


def test_safety_filter_settings_are_checked_before_flying(pyrenees):
    scenario = rfppo.Scenario.paper(28, pyrenees)
    with pytest.raises(TypeError, match="safety_filter"):
        rfppo.simulate(scenario, rfppo.IFDSController(), safety_filter="on")
    with pytest.raises(ValueError, match="'horizon'"):
        rfppo.simulate(scenario, rfppo.IFDSController(), safety_filter={"horizon": 30})
    with pytest.raises(ValueError, match="horizon_steps"):
        rfppo.simulate(scenario, rfppo.IFDSController(), safety_filter={"horizon_steps": 0})
    with pytest.raises(ValueError, match="margin_m"):
        rfppo.IFDSController(safety_filter={"margin": 1.0})
    with pytest.raises(ValueError, match="global RRT"):
        rfppo.simulate(scenario, rfppo.GlobalRRTController(time_limit=0.1), safety_filter=True)
    # the native simulator refuses bad settings by name too
    for bad, word in (("on", "dict"), ({"horizon_steps": -1}, "horizon_steps"),
                      ({"margin_m": float("nan")}, "margin_m"), ({"bogus": 1}, "bogus")):
        with pytest.raises(ValueError, match=word):
            _core.FlightSimulator(scenario.native, bad)


def test_safety_filter_keeps_ifds_out_of_a_threat_it_hits(pyrenees):
    # Paper seed 28 on the bundled map: IFDS hits a threat; behind the filter it does not.
    scenario = rfppo.Scenario.paper(28, pyrenees)
    bare = rfppo.simulate(scenario, rfppo.IFDSController())
    filtered = rfppo.simulate(scenario, rfppo.IFDSController(safety_filter=True))
    assert bare.status == "threat_collision" and bare.metrics()["safety_filter_steps"] == 0
    assert filtered.status == "reached_goal"
    assert filtered.metrics()["safety_filter_steps"] > 0
    # the controller's own setting is overridden by simulate's argument
    again = rfppo.simulate(scenario, rfppo.IFDSController(safety_filter=True), safety_filter=False)
    assert again.status == "threat_collision"
    dist = filtered.threat_distances.min(axis=0)
    r_obs = np.array([t.r_obs for t in scenario.threats])
    assert (dist > r_obs).all()

"""Aircraft presets and the performance model: the paper's kinematics untouched, the transports'
limits physical (and agreeing with JSBSim's models of the same aircraft), static threats never
entered under any preset."""

import math

import numpy as np
import pytest

from rfppo import Aircraft, IFDSController, Scenario, Threat, simulate

TRANSPORTS = ("large-transport", "medium-transport")


def test_presets_are_named_and_unknown_ones_are_refused():
    assert Aircraft.presets() == ["paper", "large-transport", "medium-transport"]
    assert Aircraft.preset("paper").name == "paper" and Aircraft().name == "paper"
    assert Aircraft(cruise_speed_m_s=120.0).name == "custom"
    with pytest.raises(ValueError, match="unknown aircraft preset 'b52'.*large-transport"):
        Aircraft.preset("b52")
    with pytest.raises(ValueError, match="no performance model"):
        Aircraft().sustained_climb_rate(1000.0)


def test_the_paper_preset_keeps_the_kinematic_limits_at_every_altitude():
    a = Aircraft.preset("paper")
    assert not a.has_performance_model
    for h in (0.0, 3000.0, 8000.0):
        assert a.climb_limit_deg(h) == 25.0 and a.dive_limit_deg(h) == 25.0
        assert a.max_climb_rate_deg_s(0.0, h) == a.max_climb_rate_deg_s(0.0)


@pytest.mark.parametrize("name", TRANSPORTS)
def test_transport_climb_falls_with_altitude_and_stays_below_the_paper_limit(name):
    a = Aircraft.preset(name)
    climbs = [a.climb_limit_deg(h) for h in (0.0, 1000.0, 3000.0, 6000.0)]
    assert all(x > y for x, y in zip(climbs, climbs[1:])), climbs
    assert 3.0 < climbs[-1] and climbs[0] < 20.0
    # the planned climb keeps a margin below the full-thrust one
    full = math.degrees(math.asin(a.sustained_climb_rate(1000.0) / a.cruise_speed_m_s))
    assert a.climb_limit_deg(1000.0) < full
    # a turn costs climb (induced drag of 1 / cos(bank))
    assert a.climb_limit_deg(1000.0, 1.2) < a.climb_limit_deg(1000.0)
    assert 2.0 < a.dive_limit_deg(1000.0) < 15.0
    assert a.mass_kg > 10_000


@pytest.mark.parametrize("name", Aircraft.presets())
def test_a_static_threat_across_the_route_is_never_entered(name):
    base = Scenario.paper(1000003)
    for radius, fraction in ((3000.0, 0.3), (4000.0, 0.5), (5000.0, 0.7)):
        centre = base.start + fraction * (base.goal - base.start)
        centre[2] = max(centre[2], base.terrain.height(centre[0], centre[1]) + 500.0)
        scenario = Scenario(base.terrain, base.start, base.goal, [Threat(centre.tolist(), [radius] * 3)], name)
        flight = simulate(scenario, IFDSController())
        gap = np.linalg.norm(np.asarray(flight.positions) - centre, axis=1).min() - radius
        assert gap > 0.0, (name, radius, fraction, gap)
        assert flight.status == "reached_goal", (name, radius, fraction, flight.status)


def test_generated_scenarios_fly_the_env_configs_aircraft():
    from rfppo.envs import EnvConfig

    assert EnvConfig().aircraft == "paper"
    from rfppo import _core

    with pytest.raises(ValueError, match="aircraft.*one of paper, large-transport, medium-transport, got 'glider'"):
        _core.NativeEnvConfig({"aircraft": "glider"})
    scenario = Scenario.paper(5, aircraft="large-transport")
    assert scenario.aircraft.name == "large-transport"
    back = Scenario.from_json(scenario.to_json(), scenario.terrain)
    assert back.aircraft.name == "large-transport" and back.aircraft.cruise_speed_m_s == scenario.aircraft.cruise_speed_m_s


def test_the_shipped_policies_are_picked_by_aircraft():
    from rfppo import PolicyController

    assert PolicyController.load().aircraft == "paper"
    large = PolicyController.load(aircraft="large-transport")
    assert large.aircraft == "large-transport" and large.source.endswith("policy-large-transport.safetensors")
    assert large.env_config.aircraft == "large-transport"
    medium = PolicyController.load(aircraft="medium-transport")
    assert medium.aircraft == "medium-transport" and medium.source.endswith("policy-medium-transport.safetensors")
    assert medium.policy.env_config["threat_set"] == "air-defence"  # trained among its class's sites
    with pytest.raises(ValueError, match="unknown aircraft preset 'b52'"):
        PolicyController.load(aircraft="b52")
    flight = simulate(Scenario.paper(1000001, aircraft="large-transport"), large)
    assert flight.status == "reached_goal"
    climbs = np.degrees(np.asarray(flight.climb_angles))
    limit = Aircraft.preset("large-transport")
    heights = np.asarray(flight.positions)[:, 2]
    assert np.all(climbs <= np.array([limit.climb_limit_deg(h) for h in heights]) + 1.0)  # the step's start altitude


# ---------------------------------------------------------------------------- against JSBSim
jsbsim = pytest.importorskip("jsbsim", reason="JSBSim is not installed (pip install 'rfppo[jsbsim]')")
from rfppo import jsbsim_judge  # noqa: E402

SPEEDS = {"large-transport": (150.0, 200.0), "medium-transport": (100.0, 120.0)}


@pytest.mark.parametrize("name", TRANSPORTS)
def test_sustained_climb_and_turn_radius_agree_with_jsbsim_within_15_percent(name):
    a = Aircraft.preset(name)
    model = jsbsim_judge.JSBSIM_MODELS[name]
    for speed in SPEEDS[name]:
        for altitude in (500.0, 3000.0):
            flown = jsbsim_judge.measure_sustained_climb(model, speed, altitude).climb_rate_m_s
            ours = a.sustained_climb_rate(altitude, speed)
            assert abs(ours - flown) <= 0.15 * flown, (name, speed, altitude, ours, flown)
            radius_flown = jsbsim_judge.measure_turn_radius(model, speed, altitude, math.radians(a.max_bank_deg))
            radius_ours = a.turn_radius(speed, a.max_bank_deg)
            assert abs(radius_ours - radius_flown) <= 0.15 * radius_flown, (name, speed, altitude, radius_ours,
                                                                            radius_flown)


def test_the_judge_flies_a_planned_large_transport_route_and_catches_an_unflyable_one():
    scenario = Scenario.paper(1000002, aircraft="large-transport")
    flight = simulate(scenario, IFDSController())
    verdict = jsbsim_judge.fly_route(np.asarray(flight.positions), scenario.aircraft, scenario.terrain)
    assert verdict["flyable"], verdict
    # the paper's 25 deg climbs and 45 deg banks at 150 m/s are beyond the 747
    paper = simulate(Scenario.paper(1000002), IFDSController())
    verdict = jsbsim_judge.fly_route(np.asarray(paper.positions), scenario.aircraft, scenario.terrain)
    assert not verdict["flyable"], verdict
    with pytest.raises(ValueError, match="no JSBSim model for aircraft 'paper'"):
        jsbsim_judge.fly_route(np.asarray(paper.positions), Aircraft(), scenario.terrain)


def test_the_paper_presets_ifds_flights_on_seeds_0_to_19_are_unchanged():
    """tests/data/paper_ifds_seeds_0_19.json was written by main at b80f101, before the performance
    model, the presets and the obstacle guard (every metric but the decision times)."""
    import json
    from pathlib import Path

    stored = json.loads((Path(__file__).parents[1] / "data" / "paper_ifds_seeds_0_19.json").read_text())
    for seed in range(20):
        flight = simulate(Scenario.paper(seed), IFDSController())
        metrics = {k: v for k, v in flight.metrics().items() if not k.startswith("decision")}
        metrics["status"] = flight.status
        # metrics added since (height above ground, exposure, climb percentiles) are not compared
        assert {k: metrics[k] for k in stored[str(seed)]} == stored[str(seed)], seed


def test_bad_routes_and_turns_are_refused_by_name():
    a = Aircraft.preset("large-transport")
    with pytest.raises(ValueError, match="a route is N >= 2 finite points"):
        jsbsim_judge.fly_route([[0.0, 0.0, 500.0]], a)
    with pytest.raises(ValueError, match="a route is N >= 2 finite points"):
        jsbsim_judge.fly_route([[0.0, 0.0, 500.0], [150.0, 0.0, float("nan")]], a)
    with pytest.raises(ValueError, match="turn_radius needs speed > 0 and 0 < bank < 90"):
        a.turn_radius(150.0, 95.0)
    with pytest.raises(ValueError, match="cannot trim"):
        jsbsim_judge.start_trimmed("C130", 500.0, 200.0)  # beyond the C-130's thrust

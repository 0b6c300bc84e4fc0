"""MD-RRT* through the Python API, on the bundled map."""

import math

import numpy as np
import pytest

import rfppo
from rfppo.envs import TFTAVectorEnv


def check_flyable(plan, terrain, aircraft, min_clearance):
    p = plan.positions
    dt = np.diff(plan.times)
    np.testing.assert_allclose(dt, dt[0])
    turn = np.abs(np.remainder(np.diff(plan.headings) + math.pi, 2 * math.pi) - math.pi)
    assert turn.max() <= math.radians(aircraft.max_turn_rate_deg_s) * dt[0] + 1e-9
    assert np.degrees(np.abs(plan.climbs)).max() <= max(aircraft.max_climb_deg, aircraft.max_dive_deg) + 1e-9
    seg = np.diff(p, axis=0)
    assert np.linalg.norm(seg, axis=1).max() <= aircraft.cruise_speed_m_s * dt[0] + 1e-6
    clearance = terrain.clearance(p[:-1], p[1:])  # re-sampled from the terrain
    assert clearance.min() >= min_clearance - 1e-6


def test_plans_a_flyable_100_km_route(pyrenees):
    s = rfppo.Scenario.paper(0, pyrenees)
    planner = rfppo.MdRrtStar(pyrenees, s.aircraft, seed=3)
    plan = planner.plan(s.start, s.goal, time_limit=2.0, stop_at_first=True)
    assert plan.found and plan.stats["first_solution_time_s"] < 1.0
    assert np.linalg.norm(plan.positions[-1] - s.goal) <= 1500.0
    check_flyable(plan, pyrenees, s.aircraft, 100.0)
    assert 95.0 < plan.length_km < 300.0
    again = rfppo.MdRrtStar(pyrenees, s.aircraft, seed=3).plan(s.start, s.goal, time_limit=2.0, stop_at_first=True)
    np.testing.assert_array_equal(again.positions, plan.positions)  # same seed, same path


def test_reachability_and_key_points_in_the_env(pyrenees):
    s = rfppo.Scenario.paper(1, pyrenees)
    planner = rfppo.MdRrtStar(pyrenees, s.aircraft)
    heading = math.atan2(*(s.goal - s.start)[1::-1])
    # bounded by iterations, not by the clock: a loaded machine cut the 0.2 s default short
    ok, fail = planner.reachable((s.start, heading, 0.0), s.goal, s.threats, time_limit=30.0)
    assert ok and fail == 0.0
    env = TFTAVectorEnv(4, pyrenees)
    env.use_md_rrt_key_points(max_iterations=2000, time_limit=0.2)
    env.reset(seed=0)
    for _ in range(120):
        env.step(np.zeros((4, 4), np.float32))
    assert env.native.key_point_checks >= 4  # every env passed the 90 km key point


def test_bad_planner_input(pyrenees):
    s = rfppo.Scenario.paper(0, pyrenees)
    planner = rfppo.MdRrtStar(pyrenees)
    with pytest.raises(ValueError, match="start"):
        planner.plan([np.nan, 0, 0], s.goal)
    with pytest.raises(ValueError, match="under the ground"):
        planner.plan([s.start[0], s.start[1], 0.0], s.goal, time_limit=0.1)
    with pytest.raises(ValueError, match="off the map"):
        planner.plan(s.start, [1e7, 0, 1000], time_limit=0.1)
    with pytest.raises(ValueError, match="time_limit"):
        planner.plan(s.start, s.goal, time_limit=0.0)
    with pytest.raises(ValueError, match="unknown planner parameter"):
        rfppo.MdRrtStar(pyrenees, steps=3)
    with pytest.raises(ValueError, match="planner parameter 'goal_bias' must lie in"):
        rfppo.MdRrtStar(pyrenees, goal_bias=2.0)
    with pytest.raises(ValueError, match="position"):
        planner.reachable(s.start, s.goal)  # a bare position is not a (position, heading, climb) state
    with pytest.raises(ValueError, match="state"):
        planner.reachable(5.0, s.goal)


def test_global_rrt_baseline_flies_its_plan(pyrenees):
    s = rfppo.Scenario.paper(5, pyrenees)
    controller = rfppo.GlobalRRTController(time_limit=0.5, seed=2)
    flight = rfppo.simulate(s, controller)
    m = flight.metrics()
    assert controller.last_plan is not None and controller.last_plan.found
    assert not m["terrain_collision"] and m["max_climb_deg"] <= 25.0 + 1e-9
    assert np.isnan(flight.actions).all()  # no field parameters were used
    # planning happened once, before the first step: that step's decision time includes it
    assert flight.decision_times[0] >= controller.last_plan.stats["planning_time_s"]
    assert np.median(flight.decision_times[1:]) < 1e-3
    # the flight follows the plan: every flown point is near the planned path (or the goal leg)
    plan_xy = controller.last_plan.positions[:, :2]
    gaps = [np.min(np.linalg.norm(plan_xy - p[:2], axis=1)) for p in flight.positions[::25]]
    assert np.median(gaps) < 300.0
    with pytest.raises(ValueError, match="time_limit"):
        rfppo.GlobalRRTController(time_limit=0.0)


def test_the_planner_keeps_its_time_limit_where_identical_states_used_to_pile_up(pyrenees):
    # Scenario.paper(3) with seed 4 and a length-only cost: extensions kept landing on the same
    # states, OMPL's GNAT then split those piles recursively, and one iteration took 15 s of a
    # 0.5 s budget. A node is never added onto another now, and the limit holds.
    s = rfppo.Scenario.paper(3, pyrenees)
    plan = rfppo.MdRrtStar(pyrenees, seed=4, tf_weight=0.0, steer_steps=20, altitude_span_m=1500.0).plan(
        s.start, s.goal, time_limit=0.5)
    assert plan.found
    assert plan.stats["planning_time_s"] < 2.5  # the limit, with room for a slow machine and the smoothing

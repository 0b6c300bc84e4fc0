"""Multi-leg routes (docs/usage.md, "Missions"): turn points flown leg by leg with one planner —
MD-RRT*, the RFPPO policy or IFDS — each leg from the state the last one ended in (position,
track, climb, bank, time), joined into one flight. The C++ ``planRoute`` (rfppo/route_plan.hpp)
does the work; this module shapes its answer. ``rfppo-plan --route`` / ``--via`` is the same.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rfppo import _core
from rfppo.flight import Flight
from rfppo.scenario import Scenario, as_aircraft
from rfppo.terrain import Terrain

PLANNERS = ("md-rrt", "rfppo", "ifds")


@dataclass
class Leg:
    """One leg, turn point ``start_index`` to ``end_index``."""

    start_index: int
    end_index: int
    found: bool
    status: str
    reason: str  # why the turn point was not reached ("" when it was)
    flight: Flight
    start_time_s: float
    planning_time_s: float = 0.0  # md-rrt
    iterations: int = 0
    replans: int = 0  # times flown again (another seed) because the next leg could not go on from its end


@dataclass
class RoutePlan:
    """A planned route: the joined flight, its legs (up to the first not reached), the turn points."""

    complete: bool
    reason: str
    flight: Flight
    legs: list[Leg]
    turn_points: np.ndarray  # (N, 3) local frame
    names: list[str] = field(default_factory=list)

    def metrics(self) -> dict[str, Any]:
        """The joined flight's metrics (Flight.metrics)."""
        return self.flight.metrics()


def read_route(path: str | os.PathLike, terrain: Terrain | None = None, *, heights_above_ground: bool = False,
               default_height_m: float = 500.0) -> tuple[np.ndarray, list[str]]:
    """The turn points of a route file — QGC .plan, .waypoints, KML, GeoJSON or CSV
    (rfppo/route_file.hpp) — as ((N, 3) positions in the terrain's frame, names)."""
    terrain = terrain or Terrain.default()
    pairs = _core.read_route_file(os.fspath(path), terrain.native, bool(heights_above_ground), float(default_height_m))
    return np.array([p for _, p in pairs], dtype=np.float64).reshape(-1, 3), [n for n, _ in pairs]


def _policy_pilot(policy: Any, aircraft: str, known_sites: bool):
    from rfppo.policy import PolicyController, shipped_sites_policy_path

    if isinstance(policy, PolicyController):
        return policy
    if policy is None and aircraft == "paper" and known_sites:
        policy = shipped_sites_policy_path()
    return PolicyController.load(policy, aircraft=aircraft if policy is None else None)


def plan_route(turn_points: Sequence[Sequence[float]], planner: str = "md-rrt", *, terrain: Terrain | None = None,
               aircraft: Any = "paper", threats: Sequence = (), radar_sites: Sequence = (), policy: Any = None,
               names: Sequence[str] | None = None, safety_filter: bool = True, time_limit: float = 2.0,
               seed: int = 1, band_m: tuple[float, float] = (450.0, 550.0), max_steps_per_leg: int = 0,
               exposure_weight: float | None = None, sensor_range_m: float | None = None,
               dropout: float | None = None, **md_rrt_params: Any) -> RoutePlan:
    """Plans the route through ``turn_points`` ((N, 3), metres in the terrain's frame, z the
    altitude) with ``planner`` (md-rrt, rfppo or ifds). ``policy`` (rfppo): a PolicyController or
    a policy file; default the shipped one for the aircraft (with known radar sites and the
    paper preset, the one trained on them). ``time_limit``: MD-RRT*'s per leg; other
    ``md_rrt_params`` are MdRrtStar settings. A turn point off the map, under the ground, inside a
    static threat or within the goal radius of the one before raises ValueError naming it; a leg
    that fails ends the route (``complete`` False, ``reason`` says which turn point and why)."""
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner {planner!r} (one of {', '.join(PLANNERS)})")
    terrain = terrain or Terrain.default()
    points = np.asarray(turn_points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"turn_points must be (N, 3) positions in metres, got shape {points.shape}")
    names = [""] * len(points) if names is None else [str(n) for n in names]
    craft = as_aircraft(aircraft)
    pilot = None
    if planner == "rfppo":
        controller = _policy_pilot(policy, craft.name, any(s.known for s in radar_sites))
        pilot = controller.pilot
    config = {"planner": planner, "safety_filter": bool(safety_filter), "time_limit_s": float(time_limit),
              "seed": int(seed), "band_low_m": float(band_m[0]), "band_high_m": float(band_m[1]),
              "max_steps_per_leg": int(max_steps_per_leg), "exposure_weight": exposure_weight,
              "sensor_range_m": sensor_range_m, "dropout_probability": dropout, "md_rrt": dict(md_rrt_params)}
    out = _core.plan_route(terrain.native, craft, list(points), names, list(threats), list(radar_sites), config, pilot)
    route_scenario = route_scenario_of(terrain, points, threats, radar_sites, craft, band_m)
    legs = []
    for leg in out["legs"]:
        scenario = _scenario(terrain, leg["start"], leg["goal"], threats, radar_sites, craft, band_m)
        legs.append(Leg(int(leg["from"]), int(leg["to"]), bool(leg["found"]), leg["status"], leg["reason"],
                        Flight(scenario, leg["arrays"], leg["metrics"]), float(leg["start_time_s"]),
                        float(leg["planning_time_s"]), int(leg["iterations"]), int(leg["replans"])))
    return RoutePlan(bool(out["complete"]), out["reason"], Flight(route_scenario, out["arrays"], out["metrics"]), legs,
                     points, names)


def route_scenario_of(terrain, points: np.ndarray, threats, radar_sites, aircraft, band_m) -> Scenario:
    """The scenario a whole route's flight is read against: from the first turn point to the last
    (a circuit, which ends where it began: to the turn point farthest from the start)."""
    points = np.asarray(points, dtype=np.float64)
    goal = points[-1] if np.linalg.norm(points[-1] - points[0]) > 2 * 1500.0 else \
        points[int(np.argmax(np.linalg.norm(points - points[0], axis=1)))]
    return _scenario(terrain, points[0], goal, threats, radar_sites, aircraft, band_m)


def _scenario(terrain, start, goal, threats, radar_sites, aircraft, band_m) -> Scenario:
    """The scenario a flight's record is read against (its start, goal, threats, sites, band)."""
    s = Scenario(terrain, start, goal, list(threats), aircraft, band_m=band_m)
    return s.with_radar_sites(list(radar_sites)) if radar_sites else s

"""MD-RRT* (paper II.D, Alg 1) and the key-point reachability check (Alg 2).

The planner is C++ on OMPL (``rfppo._core.MdRrtStar``, an ``ompl::base::Planner``): tree edges
are flown with the environment's aircraft model, so every returned path is flyable.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rfppo import _core, settings
from rfppo._core import Aircraft, Threat
from rfppo.terrain import Terrain

PLANNER_SETTINGS = _core.md_rrt_star_settings()  # the C++ table (mdRrtStarSettings), each an OMPL parameter
PLANNER_PARAMS = settings.names(PLANNER_SETTINGS)


@dataclass
class Plan:
    """A planned path (every dt step) and the planner's statistics."""

    found: bool
    positions: np.ndarray  # (N, 3) m
    headings: np.ndarray  # (N,) track angles, rad
    climbs: np.ndarray  # (N,) rad
    times: np.ndarray  # (N,) s
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def length_km(self) -> float:
        return float(np.linalg.norm(np.diff(self.positions, axis=0), axis=1).sum() / 1e3)


def _vec3(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).ravel()
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers (x, y, z in metres), got {v!r}")
    return a


class MdRrtStar:
    """MD-RRT* over a terrain for an aircraft; ``params`` are any of its settings (listed below,
    from the C++ table), each also an OMPL parameter of the planner (``set_param``)."""

    def __init__(self, terrain: Terrain, aircraft: Aircraft | None = None, **params: Any):
        if not isinstance(terrain, Terrain):
            raise TypeError(f"terrain must be an rfppo.Terrain, got {type(terrain).__name__}")
        self.terrain = terrain
        self.aircraft = aircraft or Aircraft()
        # an edge keeps the aircraft's own minimum clearance unless told otherwise (rfppo-plan does the same)
        self.params = {"min_clearance_m": self.aircraft.min_clearance_m, **params}
        self._native = _core.MdRrtStar(terrain.native, self.aircraft, self.params)
        self._config = _core.MdRrtStarConfig(self.params)

    def set_param(self, name: str, value: Any) -> None:
        """Sets one parameter through OMPL's ParamSet; a bad name or value raises ValueError naming it."""
        self._native.set_param(name, value)
        self.params[name] = value
        self._config = _core.MdRrtStarConfig(self.params)

    def get_param(self, name: str) -> str:
        """A parameter's value as OMPL's ParamSet gives it (a string)."""
        return self._native.get_param(name)

    def plan(self, start: Sequence[float], goal: Sequence[float], threats: Sequence[Threat] = (), *,
             time_limit: float = 1.0, max_iterations: int = 0, stop_at_first: bool = False,
             heading: float | None = None, climb: float = 0.0, start_time: float = 0.0,
             radar_sites: Sequence = ()) -> Plan:
        """Plans from ``start`` (heading toward the goal unless given, rad) to within the goal
        radius of ``goal``, for ``time_limit`` seconds and/or ``max_iterations``. Returns the best
        path, or the path to the closest state reached when none was found. ``radar_sites``
        (rfppo.RadarSite): the known ones are charged like a threat's radar (``exposure_weight``)."""
        s, g = _vec3(start, "start"), _vec3(goal, "goal")
        if heading is None:
            heading = math.atan2(g[1] - s[1], g[0] - s[0])
        if int(max_iterations) < 0:
            raise ValueError(f"max_iterations must be >= 0, got {max_iterations}")
        out = self._native.plan(s, float(heading), float(climb), float(start_time), g, list(threats),
                                float(time_limit), int(max_iterations), bool(stop_at_first), list(radar_sites))
        stats = {k: out[k] for k in ("cost", "iterations", "nodes", "pruned_nodes", "planning_time_s", "first_solution_time_s",
                                     "first_solution_iterations", "closest_distance_m", "status")}
        return Plan(bool(out["found"]), out["positions"], out["tracks"], out["climbs"], out["times"], stats)

    def reachable(self, state, goal: Sequence[float], threats: Sequence[Threat] = (), *, time: float = 0.0,
                  max_iterations: int = 5000, time_limit: float = 0.2) -> tuple[bool, float]:
        """Alg 2: from ``state`` = (position, heading, climb) can the goal be reached? Returns
        (reachable, fail_step): when not, the predicted number of steps that cannot be flown.
        Deterministic for the planner's seed unless ``time_limit`` cuts the search short."""
        try:
            position, heading, climb = state
        except (TypeError, ValueError):
            raise ValueError("state must be (position, heading, climb)") from None
        p, g = _vec3(position, "position"), _vec3(goal, "goal")
        ok, fail, _, _ = _core.check_reachability(self.terrain.native, self.aircraft, self.params, p, float(heading),
                                                  float(climb), float(time), g, list(threats), int(max_iterations),
                                                  float(time_limit))
        return bool(ok), float(fail)


MdRrtStar.__doc__ += "\n\nParameters:\n\n" + "\n".join(f"- {settings.describe(p)}" for p in PLANNER_SETTINGS)

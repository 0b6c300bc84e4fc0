"""Flying a scenario: controllers, ``simulate`` and the ``Flight`` record with its metrics."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from rfppo import _core, settings
from rfppo.scenario import Scenario

PAPER_IFDS = tuple(_core.PAPER_IFDS)  # (beta, rho, sigma, theta) of the paper's IFDS baseline (section III)


@dataclass(frozen=True)
class ControllerInput:
    """What a controller sees each step (SI units, radians)."""

    time: float
    position: np.ndarray  # (3,)
    track: float
    climb: float
    goal: np.ndarray  # (3,)
    perceived_threats: tuple[int, ...]  # indices into scenario.threats seen this step
    scenario: Scenario
    simulator: Any = None  # the native FlightSimulator (for rfppo._core.observation)


class Controller(Protocol):
    def act(self, state: ControllerInput) -> tuple[float, float, float, float]:
        """The field parameters (beta, rho, sigma, theta) for this step."""


# the ground fields the C++ env table allows (one list: parseGroundField's)
GROUND_FIELDS = tuple(next(s["choices"] for s in _core.env_config_settings() if s["name"] == "ground_field"))


class IFDSController:
    """The paper's fixed-parameter IFDS baseline: the same (beta, rho, sigma, theta) every step.
    ``simulate`` runs it entirely in C++ (one call for the whole flight). ``ground_field``:
    ``"paper"`` (Eq 3) or ``"look-ahead"`` (docs/model.md 3.2) overrides the scenario's."""

    def __init__(self, rho: float = PAPER_IFDS[1], sigma: float = PAPER_IFDS[2], theta: float = PAPER_IFDS[3],
                 beta: float = PAPER_IFDS[0], safety_filter: bool | dict = False, ground_field: str | None = None):
        values = (float(beta), float(rho), float(sigma), float(theta))
        if ground_field is not None and ground_field not in GROUND_FIELDS:
            raise ValueError(f"unknown ground field {ground_field!r} (one of {', '.join(GROUND_FIELDS)})")
        self.ground_field = ground_field  # None: the scenario's (simulate reads it)
        if not all(math.isfinite(v) for v in values) or min(values[:3]) <= 0:
            raise ValueError(f"IFDS needs finite beta, rho, sigma > 0 and a finite theta, got "
                             f"beta={beta}, rho={rho}, sigma={sigma}, theta={theta}")
        _safety_filter_settings(safety_filter)
        self.action = values
        self.safety_filter = safety_filter  # read by simulate (the paper's baseline: off)

    def act(self, state: ControllerInput) -> tuple[float, float, float, float]:
        return self.action

    def __repr__(self) -> str:
        b, r, s, t = self.action
        extra = f", safety_filter={self.safety_filter!r}" if self.safety_filter else ""
        extra += f", ground_field={self.ground_field!r}" if self.ground_field else ""
        return f"IFDSController(rho={r}, sigma={s}, theta={t}, beta={b}{extra})"


class GlobalRRTController:
    """The paper's global RRT* baseline: MD-RRT* plans once at take-off, over the threats where
    they are at that moment (blind to their motion), and the aircraft flies that path (pure
    pursuit, `lookahead` steps ahead, through the same kinematic correction). The planning time
    is the first step's decision time. Without a complete plan it flies the partial path to the
    state closest to the goal, then heads for the goal.

    `tf_weight` stays at 0.5, the band-deviation weight this baseline was built with: MD-RRT*'s
    default of 0.02 (chosen for the shortest paths, docs/model.md 7) draws the once-planned path
    along the straight line, where the moving threats it cannot see coming cut it (measured on the
    first 20 test seeds: 4 of 20 to the goal at 0.02, 18 of 20 at 0.5, median path 129 km)."""

    def __init__(self, time_limit: float = 2.0, lookahead: int = 3, threat_margin_m: float = 1000.0,
                 tf_weight: float = 0.5, **planner_params: Any):
        if not (math.isfinite(time_limit) and time_limit > 0):
            raise ValueError(f"time_limit must be > 0 seconds, got {time_limit}")
        if int(lookahead) < 1:
            raise ValueError(f"lookahead must be >= 1 step, got {lookahead}")
        self.time_limit = float(time_limit)
        self.lookahead = int(lookahead)
        self.planner_params = {"threat_margin_m": float(threat_margin_m), "tf_weight": float(tf_weight),
                               **planner_params}
        self.last_plan = None

    def plan(self, scenario: Scenario):
        from rfppo.planner import MdRrtStar

        params = {"dt": scenario.dt_s, "goal_radius_m": scenario.goal_radius_m, "band_low_m": scenario.band_m[0],
                  "band_high_m": scenario.band_m[1], "predict_threats": False,
                  # the clearance the flight keeps: the aircraft's minimum plus the margin for the DEM's error
                  "min_clearance_m": scenario.aircraft.min_clearance_m + scenario.native.terrain_margin_m,
                  **self.planner_params}
        planner = MdRrtStar(scenario.terrain, scenario.aircraft, **params)
        self.last_plan = planner.plan(scenario.start, scenario.goal, scenario.threats, time_limit=self.time_limit)
        return self.last_plan

    def act(self, state: ControllerInput):
        raise TypeError("GlobalRRTController flies a planned path; use rfppo.simulate, which plans once and flies it")

    def __repr__(self) -> str:
        return f"GlobalRRTController(time_limit={self.time_limit}, lookahead={self.lookahead})"


class Flight:
    """The record of one flight: point k is the state after k steps (k = 0 is the start)."""

    def __init__(self, scenario: Scenario, arrays: dict[str, Any], metrics: dict[str, Any]):
        self.scenario = scenario
        self.positions: np.ndarray = arrays["positions"]
        self.times: np.ndarray = arrays["times"]
        self.heights_above_ground: np.ndarray = arrays["heights_above_ground"]
        self.climb_angles: np.ndarray = arrays["climb_angles"]
        self.track_angles: np.ndarray = arrays["track_angles"]
        self.actions: np.ndarray = arrays["actions"]  # (steps, 4): beta, rho, sigma, theta
        self.threat_distances: np.ndarray = arrays["threat_distances"]  # (points, threats), to centres
        self.decision_times: np.ndarray = arrays["decision_times"]  # seconds per step
        self.step_clearances: np.ndarray = arrays["step_clearances"]  # min clearance of each step
        self.detections: np.ndarray = arrays["detections"]  # per point: radars that see the aircraft
        self.known_detections: np.ndarray = arrays["known_detections"]  # per point: known radar sites that see it
        self.status: str = arrays["status"]
        self.hit_threat: int = arrays["hit_threat"]
        self.limited_steps = {k: arrays[f"{k}_steps"] for k in ("turn_limited", "climb_limited", "ground_safety", "obstacle_guard")}
        self._metrics = metrics

    def metrics(self) -> dict[str, Any]:
        """Table I metrics and more: reached_goal, terrain_collision, threat_collision,
        path_length_km, max_climb_deg, smoothness (rad^2), min_threat_distance_m,
        clearance_in_band_frac, agl_median_m, agl_p90_m, exposure_frac, exposure_s, exposure_known_frac,
        max_dive_deg,
        climb_p99_deg, dive_p99_deg, steps, decision_ms_median, decision_ms_p99, ..."""
        return dict(self._metrics)

    def __repr__(self) -> str:
        m = self._metrics
        return f"Flight({self.status}, {m['steps']} steps, {m['path_length_km']:.1f} km)"


SAFETY_FILTER_SETTINGS = frozenset(settings.names(_core.safety_filter_settings()))  # the C++ table


def _safety_filter_settings(value: Any) -> dict | None:
    if value is None or value is False:
        return None
    if value is True:
        return {}
    if isinstance(value, dict):
        unknown = sorted(set(value) - SAFETY_FILTER_SETTINGS)
        if unknown:
            raise ValueError(f"unknown safety filter setting(s) {', '.join(map(repr, unknown))}; "
                             f"known: {', '.join(sorted(SAFETY_FILTER_SETTINGS))}")
        return dict(value)
    raise TypeError(f"safety_filter must be None, a bool or a dict of settings, got {value!r}")


def simulate(scenario: Scenario, controller: Controller, max_steps: int | None = None,
             safety_filter: bool | dict | None = None) -> Flight:
    """Flies ``scenario`` with ``controller`` until the goal, a collision, leaving the map or the
    step limit (``max_steps``, default the scenario's). An :class:`IFDSController` runs the whole
    loop in C++; other controllers are asked for an action every step (their time counts in the
    decision times).

    ``safety_filter``: the look-ahead safety filter (docs/model.md, section 5) between the
    controller and the aircraft — True for the defaults, a dict of settings (``horizon_steps``,
    ``margin_m``), False for none; None (default) takes the controller's own ``safety_filter``
    attribute (a :class:`PolicyController` has it on), else none. The flight's metrics count the
    steps it changed (``safety_filter_steps``). Not for the global RRT* baseline, which flies its
    plan."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario must be an rfppo.Scenario, got {type(scenario).__name__}")
    limit = scenario.step_limit if max_steps is None else int(max_steps)
    if limit < 0:
        raise ValueError(f"max_steps must be >= 0, got {max_steps}")
    settings = _safety_filter_settings(getattr(controller, "safety_filter", None) if safety_filter is None
                                       else safety_filter)
    if settings is not None and isinstance(controller, GlobalRRTController):
        raise ValueError("the safety filter acts on field actions; the global RRT* baseline flies a path")
    # A policy flies the field it was trained in; a controller that names a ground field flies it.
    trained_field = getattr(controller, "trained_field", None)
    ground_field = getattr(controller, "ground_field", None)
    if trained_field is not None:
        scenario = scenario.with_field(trained_field(scenario.field))
    elif ground_field is not None and ground_field != scenario.field.ground_field:
        scenario = scenario.with_ground_field(ground_field)
    pilot = getattr(controller, "native_pilot", None)  # a PolicyController: the C++ pilot its act() asks
    if isinstance(pilot, _core.PolicyPilot) and limit > 0:
        # the whole closed loop in C++: the same pilot as PolicyController.act, step for step
        arrays, metrics = _core.fly_policy(scenario.native, pilot, settings, limit)
        return Flight(scenario, arrays, metrics)
    sim = _core.FlightSimulator(scenario.native, settings)
    if isinstance(controller, IFDSController):
        sim.run(*controller.action, limit)
    elif isinstance(controller, GlobalRRTController):
        t0 = time.perf_counter()
        plan = controller.plan(scenario)
        sim.run_path(plan.positions, controller.lookahead, limit, time.perf_counter() - t0)
    else:
        reset = getattr(controller, "reset", None)
        if callable(reset):
            reset(scenario)
        goal = scenario.goal
        for _ in range(limit):
            if sim.done:
                break
            state = ControllerInput(sim.time, np.asarray(sim.position), sim.track, sim.climb, goal,
                                    tuple(sim.perceived_threats), scenario, sim)
            t0 = time.perf_counter()
            action = controller.act(state)
            spent = time.perf_counter() - t0
            a = np.asarray(action, dtype=np.float64).ravel()
            if a.shape != (4,):
                raise ValueError(f"controller must return (beta, rho, sigma, theta), got {action!r}")
            sim.step(a[0], a[1], a[2], a[3], spent)
    return Flight(scenario, sim.arrays(), sim.metrics())

"""rfppo: terrain-following / terrain-avoidance route planning for fixed-wing aircraft.

The physics lives in the compiled core ``rfppo._core`` (C++); this package orchestrates it.
"""

from rfppo._core import __version__, get_num_threads, set_num_threads
from rfppo._core import Aircraft, FieldConfig, Motion, Threat
from rfppo.flight import ControllerInput, Flight, GlobalRRTController, IFDSController, simulate
from rfppo.planner import MdRrtStar, Plan
from rfppo.policy import PolicyController
from rfppo.radar_sites import RadarSite, read_radar_sites
from rfppo.route import RoutePlan, plan_route, read_route
from rfppo.scenario import Scenario
from rfppo.envs import EnvConfig
from rfppo.terrain import Terrain
from rfppo import envs as _envs
from rfppo import suites  # named scenario suites (rfppo-eval --suite)
from rfppo.acmi import read_acmi, write_acmi  # Tacview ACMI 2.2 recordings of flights

_envs.register()

__all__ = [
    "Aircraft",
    "ControllerInput",
    "EnvConfig",
    "FieldConfig",
    "Flight",
    "GlobalRRTController",
    "IFDSController",
    "MdRrtStar",
    "Motion",
    "Plan",
    "PolicyController",
    "RadarSite",
    "RoutePlan",
    "Scenario",
    "Terrain",
    "Threat",
    "__version__",
    "get_num_threads",
    "read_acmi",
    "plan_route",
    "read_radar_sites",
    "read_route",
    "set_num_threads",
    "simulate",
    "suites",
    "write_acmi",
]

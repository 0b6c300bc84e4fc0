"""rfppo: terrain-following / terrain-avoidance route planning for fixed-wing aircraft.

The physics lives in the compiled core ``rfppo._core`` (C++); this package orchestrates it.
"""

from rfppo._core import __version__, get_num_threads, set_num_threads
from rfppo._core import Aircraft, FieldConfig, Motion, Threat
from rfppo.flight import ControllerInput, Flight, IFDSController, simulate
from rfppo.scenario import Scenario
from rfppo.terrain import Terrain

__all__ = [
    "Aircraft",
    "ControllerInput",
    "FieldConfig",
    "Flight",
    "IFDSController",
    "Motion",
    "Scenario",
    "Terrain",
    "Threat",
    "__version__",
    "get_num_threads",
    "set_num_threads",
    "simulate",
]

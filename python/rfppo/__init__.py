"""rfppo: terrain-following / terrain-avoidance route planning for fixed-wing aircraft.

The physics lives in the compiled core ``rfppo._core`` (C++); this package orchestrates it.
"""

from rfppo._core import __version__, get_num_threads, set_num_threads
from rfppo.terrain import Terrain

__all__ = ["Terrain", "__version__", "get_num_threads", "set_num_threads"]

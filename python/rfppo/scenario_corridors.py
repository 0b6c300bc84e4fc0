"""The corridors a scenario can fly, planned at take-off (docs/model.md 2.4, 2.5): a mixin of
``rfppo.Scenario``."""
from __future__ import annotations

from typing import Any

import numpy as np


class ScenarioCorridors:
    """Scenario methods of the site corridor and the valley corridor (they are exclusive)."""

    _native: Any
    terrain: Any
    site_corridor = property(lambda self: self._native.site_corridor, doc="Flies the known sites' corridor.")
    terrain_corridor = property(lambda self: self._native.terrain_corridor, doc="Flies the valley corridor.")

    def with_site_corridor(self, on: bool = True) -> Any:
        """The same scenario flying (or not) the corridor through the known radar sites' coverage,
        planned at take-off (docs/model.md 2.4; :meth:`known_site_corridor` shows it)."""
        return self._wrap(self._native.with_site_corridor(bool(on)), self.terrain)

    def with_terrain_corridor(self, on: bool = True) -> Any:
        """The same scenario flying (or not) the valley corridor, planned at take-off: the track
        whose lowest flyable profile keeps nearest the band (docs/model.md 2.5;
        :meth:`lowest_terrain_corridor` shows it). Exclusive with the site corridor."""
        return self._wrap(self._native.with_terrain_corridor(bool(on)), self.terrain)

    def lowest_terrain_corridor(self) -> np.ndarray:
        """The corridor (points, 3) a flight with ``terrain_corridor`` plans at take-off."""
        return np.asarray(self._native.lowest_terrain_corridor(), dtype=np.float64).reshape(-1, 3)

    def known_site_corridor(self) -> np.ndarray:
        """The corridor (points, 3) a flight with ``site_corridor`` plans at take-off; empty without known sites."""
        return np.asarray(self._native.known_site_corridor(), dtype=np.float64).reshape(-1, 3)


"""The real world's conditions of a scenario (docs/model.md 1.4, 4.4, 5.2): the wind and gusts it is
flown in, a planning DEM that is not the ground, navigation error; Scenario's methods for them
(the FlightConditions mix-in) and their JSON. The physics is the C++ core's (wind.hpp,
terrain_error.hpp, flight.hpp)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rfppo import _core
from rfppo.terrain import Terrain


class FlightConditions:
    """Scenario's wind, DEM-error and navigation-error methods (a mix-in: it has no state of its own)."""

    __slots__ = ()

    def with_dem_error(self, error: str, margin_m: float | None = None) -> Scenario:
        """The same scenario planned on a DEM that is not the ground, judged on its own DEM (the
        truth; docs/model.md 1.4). ``error``: ``"coarse:F"`` (the DEM F times coarser, ridge tops
        cut), ``"noise:SIGMA,L[,SEED]"`` (plus a correlated random error of RMS SIGMA m and
        correlation length L m; SEED default the scenario's). ``margin_m``: extra clearance the
        ground-safety rule and the safety filter keep (default DEM_ERROR_MARGINS: from the error's
        size). ValueError naming a bad recipe."""
        kind, _, values = str(error).partition(":")
        try:
            numbers = [float(v) for v in values.split(",")] if values else []
        except ValueError:
            raise ValueError(f"DEM error {error!r}: expected coarse:F or noise:SIGMA,L[,SEED]") from None
        truth = self._native.truth_terrain or self.terrain.native
        if kind == "coarse" and len(numbers) == 1:
            planning = truth.coarser(numbers[0])
        elif kind == "noise" and len(numbers) in (2, 3):
            seed = int(numbers[2]) if len(numbers) == 3 else int(self.seed)
            planning = truth.perturbed(numbers[0], numbers[1], seed)
            error = f"noise:{numbers[0]:g},{numbers[1]:g},{seed}"
        else:
            raise ValueError(f"DEM error {error!r}: expected coarse:F or noise:SIGMA,L[,SEED]")
        margin = dem_error_margin(kind, numbers, truth.resolution, planning) if margin_m is None else float(margin_m)
        native = self._native.with_planning_terrain(planning, margin, str(error))
        return self._wrap(native, Terrain(planning, {"dem_error": str(error)}))

    def with_terrain_margin(self, margin_m: float) -> Scenario:
        """The same scenario keeping ``margin_m`` more clearance in the ground-safety rule and the
        safety filter (for a DEM's or an altimeter's error; docs/model.md 1.4)."""
        return self._wrap(self._native.with_terrain_margin(float(margin_m)), self.terrain)

    def with_nav_error(self, horizontal_sigma_m: float = 5.0, vertical_sigma_m: float = 15.0,
                       correlation_s: float = 120.0) -> Scenario:
        """The same scenario with navigation error (docs/model.md 5.2): the aircraft believes it is
        where it is plus a Gauss-Markov error of these RMS (default GNSS 5 m per horizontal axis,
        baro 15 m in altitude) and correlation time; it decides on the belief, the flight is judged
        on the truth. 0, 0: none."""
        return self._wrap(self._native.with_nav_error(float(horizontal_sigma_m), float(vertical_sigma_m),
                                                      float(correlation_s)), self.terrain)

    @property
    def nav_error(self) -> dict[str, float]:
        """{horizontal_sigma_m, vertical_sigma_m, correlation_s} (zeros: none)."""
        n = self._native
        return {"horizontal_sigma_m": n.nav_horizontal_sigma_m, "vertical_sigma_m": n.nav_vertical_sigma_m,
                "correlation_s": n.nav_correlation_s}

    def with_planning_terrain(self, planning: Terrain, margin_m: float = 0.0) -> Scenario:
        """The same scenario planned on another DEM of the same place (a second source: GEBCO for
        SRTM, an older survey), judged on its own; ``margin_m`` more clearance kept for the
        difference. Not kept in to_json (a file holds no DEM): reload it and call this again."""
        if not isinstance(planning, Terrain):
            raise TypeError(f"planning must be an rfppo.Terrain, got {type(planning).__name__}")
        native = self._native.with_planning_terrain(planning.native, float(margin_m), "")
        return self._wrap(native, planning)

    @property
    def truth_terrain(self) -> Terrain:
        """The ground the flights are judged on: the terrain itself unless with_dem_error made another to plan on."""
        native = self._native.truth_terrain
        return self.terrain if native is None else Terrain(native)

    def with_wind(self, east_mps: float = 0.0, north_mps: float = 0.0, gusts: str | float | None = None,
                  gust_length_m: float = 533.4) -> Scenario:
        """The same scenario in a steady wind (m/s blowing toward the east and the north, the map's
        local frame) with gusts: a severity (none, light, moderate, severe) or their RMS in m/s
        (docs/model.md 4.4). The aircraft flies through the air mass: its limits are air-relative
        and it drifts with the wind; ``with_wind()`` is still air again."""
        if gusts is None:
            sigma = 0.0
        elif isinstance(gusts, str):
            sigma = _core.gust_sigma_of_severity(gusts)
        else:
            sigma = float(gusts)
        return self._wrap(self._native.with_wind(float(east_mps), float(north_mps), sigma, float(gust_length_m)),
                          self.terrain)

    def with_wind_from(self, speed_mps: float, from_deg: float | None = None, gusts: str | float | None = None) -> Scenario:
        """The same scenario in a wind of ``speed_mps`` blowing from ``from_deg`` (degrees clockwise
        from the map's north, as a METAR gives it); None: a direction drawn from the scenario's
        seed (the same every time for a scenario, independent across scenarios)."""
        if not (math.isfinite(float(speed_mps)) and 0.0 <= float(speed_mps) <= 100.0):
            raise ValueError(f"wind speed must lie in [0, 100] m/s, got {speed_mps!r}")
        if from_deg is None:
            from_deg = float(np.random.default_rng([int(self.seed), 0x57494E44]).uniform(0.0, 360.0))
        if not math.isfinite(float(from_deg)):
            raise ValueError(f"wind direction must be finite degrees, got {from_deg!r}")
        a = math.radians(float(from_deg))
        return self.with_wind(-float(speed_mps) * math.sin(a), -float(speed_mps) * math.cos(a), gusts)

    @property
    def wind(self) -> dict[str, float]:
        """The wind: {east_m_s, north_m_s, gust_sigma_m_s, gust_length_m} (zeros: still air)."""
        n = self._native
        return {"east_m_s": n.wind_east_m_s, "north_m_s": n.wind_north_m_s, "gust_sigma_m_s": n.gust_sigma_m_s,
                "gust_length_m": n.gust_length_m}


def steepest_slope(terrain) -> float:
    """The steepest slope (rad) between neighbouring posts of ``terrain`` (an rfppo._core.Terrain)."""
    heights = np.asarray(terrain.heights, dtype=np.float64)
    if min(heights.shape) < 2:
        return 0.0
    grad_y, grad_x = np.gradient(heights, terrain.resolution)
    return float(np.arctan(np.max(np.hypot(grad_x, grad_y))))


def dem_error_margin(kind: str, numbers: list[float], resolution_m: float, planning=None) -> float:
    """The clearance margin kept for a DEM error by default (docs/model.md 1.4): a random error of
    RMS sigma, 3 sigma; a DEM F times coarser than the truth, what its box mean cuts from a ridge
    of the steepest slope the planning DEM itself shows (``planning``; 25 deg without one) across
    half a coarse cell, (F - 1) x resolution / 2 x tan(slope)."""
    if kind == "noise":
        return 3.0 * float(numbers[0])
    slope = steepest_slope(planning) if planning is not None else math.radians(25.0)
    return max(0.0, float(numbers[0]) - 1.0) * resolution_m * 0.5 * math.tan(slope)


def conditions_to_dict(scenario) -> dict[str, Any]:
    """The scenario file's keys for its conditions: wind, nav_error, and dem_error when it has one."""
    native = scenario.native
    out: dict[str, Any] = {"wind": scenario.wind, "nav_error": scenario.nav_error}
    if native.terrain_error:
        out["dem_error"] = {"recipe": native.terrain_error, "margin_m": native.terrain_margin_m}
    elif native.terrain_margin_m:
        out["terrain_margin_m"] = native.terrain_margin_m
    return out


def conditions_from_dict(scenario, data: dict[str, Any]):
    """``scenario`` with the conditions a scenario file gives (conditions_to_dict's keys)."""
    wind = data.get("wind")
    if wind is not None:
        if not isinstance(wind, dict) or set(wind) - {"east_m_s", "north_m_s", "gust_sigma_m_s", "gust_length_m"}:
            raise ValueError(f"scenario wind must be an object of east_m_s, north_m_s, gust_sigma_m_s, "
                             f"gust_length_m, got {wind!r}")
        scenario = scenario.with_wind(float(wind.get("east_m_s", 0.0)), float(wind.get("north_m_s", 0.0)),
                                      float(wind.get("gust_sigma_m_s", 0.0)), float(wind.get("gust_length_m", 533.4)))
    nav = data.get("nav_error")
    if nav is not None:
        if not isinstance(nav, dict) or set(nav) - {"horizontal_sigma_m", "vertical_sigma_m", "correlation_s"}:
            raise ValueError(f"scenario nav_error must be an object of horizontal_sigma_m, vertical_sigma_m, "
                             f"correlation_s, got {nav!r}")
        scenario = scenario.with_nav_error(float(nav.get("horizontal_sigma_m", 0.0)),
                                           float(nav.get("vertical_sigma_m", 0.0)),
                                           float(nav.get("correlation_s", 120.0)))
    dem_error = data.get("dem_error")
    if dem_error is not None:
        if not isinstance(dem_error, dict) or set(dem_error) - {"recipe", "margin_m"}:
            raise ValueError(f"scenario dem_error must be an object of recipe, margin_m, got {dem_error!r}")
        scenario = scenario.with_dem_error(str(dem_error["recipe"]), float(dem_error.get("margin_m", 0.0)))
    elif "terrain_margin_m" in data:
        scenario = scenario.with_terrain_margin(float(data["terrain_margin_m"]))
    return scenario

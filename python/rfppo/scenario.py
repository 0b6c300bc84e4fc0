"""Scenarios: terrain, start, goal, threats, aircraft, field and perception settings.

The state lives in ``rfppo._core.Scenario`` (validated in C++); this module adds the Python
conveniences: the paper's generator on the default map and a JSON round trip.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from rfppo import _core
from rfppo._core import Aircraft, FieldConfig, Threat
from rfppo.radar_sites import RadarSite, site_from_dict, site_to_dict
from rfppo.safe_io import MAX_JSON_DEPTH, check_depth
from rfppo.terrain import Terrain
from rfppo.flight_conditions import FlightConditions, conditions_from_dict, conditions_to_dict
from rfppo.scenario_corridors import ScenarioCorridors

SCENARIO_FORMAT = "rfppo-scenario/1"


def _vec(v: Any, n: int, name: str) -> list[float]:
    arr = np.asarray(v, dtype=np.float64).ravel()
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} components, got {np.asarray(v).shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr.tolist()


def as_aircraft(aircraft: Aircraft | str | None) -> Aircraft:
    """An Aircraft from a preset name (``Aircraft.presets()``), an Aircraft, or None (paper)."""
    if aircraft is None:
        return Aircraft()
    if isinstance(aircraft, Aircraft):
        return aircraft
    if isinstance(aircraft, str):
        return Aircraft.preset(aircraft)
    raise TypeError(f"aircraft must be a preset name or an rfppo.Aircraft, got {type(aircraft).__name__}")


def as_field(field: FieldConfig | str | None) -> FieldConfig:
    """A FieldConfig from a ground-field name (``"paper"``, ``"look-ahead"``), a FieldConfig, or
    None (the paper's)."""
    if field is None:
        return FieldConfig()
    if isinstance(field, FieldConfig):
        return field
    if isinstance(field, str):
        return FieldConfig(ground_field=field)
    raise TypeError(f"field must be a ground-field name or an rfppo.FieldConfig, got {type(field).__name__}")


# The corridor through the known radar sites (docs/model.md 2.4): kept in the scenario file.
CORRIDOR_SETTINGS = ("corridor_lookahead_m", "corridor_clearance_m", "corridor_length_factor", "corridor_threat_rule")
_FIELD_SETTINGS = tuple(setting["name"] for setting in _core.field_settings())  # from C++ (fluidFieldSettings)
# The scenario file (rfppo-scenario/1) keeps the names the settings had before they carried their unit.
_FIELD_FILE_NAMES = {setting["name"]: setting["earlier_name"] or setting["name"] for setting in _core.field_settings()}


def field_to_dict(field: FieldConfig) -> dict[str, Any]:
    """Every setting of a FieldConfig by its name (``FieldConfig(**d)`` rebuilds it)."""
    return {name: getattr(field, name) for name in _FIELD_SETTINGS}


_EARLIER_NAMES = {"dt": "dt_s", "sensor_range": "sensor_range_m", "goal_radius": "goal_radius_m", "band": "band_m"}
_DEFAULTS = {"dt_s": 1.0, "sensor_range_m": 10_000.0, "goal_radius_m": 1_500.0, "band_m": (450.0, 550.0)}


def _with_earlier_names(named: dict[str, Any], earlier: dict[str, Any]) -> dict[str, Any]:
    """`named` with the settings given by their earlier names (without the unit) taken over."""
    for old, value in earlier.items():
        if old not in _EARLIER_NAMES:
            raise TypeError(f"Scenario() got an unexpected keyword argument {old!r}")
        new = _EARLIER_NAMES[old]
        if named[new] != _DEFAULTS[new]:
            raise ValueError(f"scenario setting {new!r} is given twice (once as {old!r})")
        named[new] = value
    return named


class Scenario(FlightConditions, ScenarioCorridors):
    """One flight task. Positions are metres in the terrain's local frame (x east, y north,
    z altitude as in the DEM); see :meth:`Terrain.to_xy` for lon/lat."""

    __slots__ = ("_native", "terrain")

    def __init__(
        self,
        terrain: Terrain,
        start: Sequence[float],
        goal: Sequence[float],
        threats: Sequence[Threat] = (),
        aircraft: Aircraft | str | None = None,
        dt_s: float = 1.0,
        *,
        field: FieldConfig | None = None,
        sensor_range_m: float = 10_000.0,
        dropout: float = 0.05,
        goal_radius_m: float = 1_500.0,
        band_m: tuple[float, float] = (450.0, 550.0),
        max_steps: int = 0,
        seed: int = 0,
        site_corridor: bool = False,
        terrain_corridor: bool = False,
        **earlier_names: Any,
    ):
        """Settings as ``_core.scenario_settings()`` names them (units in the names); the earlier
        names dt, sensor_range, goal_radius and band are still accepted."""
        if not isinstance(terrain, Terrain):
            raise TypeError(f"terrain must be an rfppo.Terrain, got {type(terrain).__name__}")
        named = _with_earlier_names(dict(dt_s=dt_s, sensor_range_m=sensor_range_m, goal_radius_m=goal_radius_m,
                                         band_m=band_m), earlier_names)
        threats = list(threats)
        for k, th in enumerate(threats):
            if not isinstance(th, Threat):
                raise TypeError(f"threat {k} must be an rfppo.Threat, got {type(th).__name__}")
        if int(max_steps) < 0:
            raise ValueError(f"max_steps must be >= 0 (0 = automatic), got {max_steps}")
        if int(seed) < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        band = tuple(float(b) for b in named["band_m"])
        if len(band) != 2:
            raise ValueError(f"band must be (low, high) in metres, got {band!r}")
        self.terrain = terrain
        settings = {"dt_s": float(named["dt_s"]), "sensor_range_m": float(named["sensor_range_m"]),
                    "dropout": float(dropout), "goal_radius_m": float(named["goal_radius_m"]),
                    "band_low_m": band[0], "band_high_m": band[1], "max_steps": int(max_steps),
                    "site_corridor": bool(site_corridor), "terrain_corridor": bool(terrain_corridor)}
        self._native = _core.Scenario(terrain.native, _vec(start, 3, "start"), _vec(goal, 3, "goal"), threats,
                                      as_aircraft(aircraft), field or FieldConfig(), settings, int(seed))

    @classmethod
    def _wrap(cls, native: _core.Scenario, terrain: Terrain) -> Scenario:
        obj = cls.__new__(cls)
        obj._native = native
        obj.terrain = terrain
        return obj

    @classmethod
    def paper(cls, seed: int, terrain: Terrain | None = None, aircraft: Aircraft | str | None = None,
              field: FieldConfig | str | None = None, **generator: Any) -> Scenario:
        """The paper's experiment: start and goal about 100 km apart across the map's most
        mountainous stretch, 10 groups of moving threats (sine, circular, tangent, straight),
        threats seen within 10 km with a 5 % chance per step of losing each. Deterministic.
        ``generator``: any of route_length_m, threat_groups, min_threats_per_group,
        max_threats_per_group, start_clearance_m (``_core.paper_scenario_settings()``).
        ``aircraft``: a preset name (``Aircraft.presets()``) or an Aircraft (default: paper).
        ``field``: a FieldConfig or a ground-field name, ``"paper"`` (Eq 3, the default) or
        ``"look-ahead"`` (docs/model.md 3.2). Generator settings include the radars' range
        (``radar_range_min_m``, ``radar_range_max_m``) and ``threat_volume`` (sphere, column)."""
        if int(seed) < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        terrain = terrain or Terrain.default()
        native = _core.paper_scenario(terrain.native, int(seed), dict(generator))
        if aircraft is not None:
            native = native.with_aircraft(as_aircraft(aircraft))
        if field is not None:
            native = native.with_field(as_field(field))
        return cls._wrap(native, terrain)

    @classmethod
    def generate(cls, seed: int, terrain: Terrain | None = None, aircraft: Aircraft | str = "paper",
                 **generator: Any) -> Scenario:
        """The aircraft class's scenario of ``seed``: for ``"paper"`` exactly :meth:`paper`; for a
        transport preset (``large-transport``, ``medium-transport``, or an Aircraft made from one)
        the paper's route with the class's threat set — air-defence sites, static or patrolling,
        spaced for the aircraft's turn radius, perceived within 25 km (docs/model.md 2.2) — flown
        by that aircraft. Deterministic. ``generator``: generator settings to change from the class's
        (``_core.paper_scenario_settings()``), e.g. ``radar_sites=6`` for radar sites as mission data
        (docs/model.md 2.3)."""
        if int(seed) < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        terrain = terrain or Terrain.default()
        return cls._wrap(_core.class_scenario(terrain.native, int(seed), as_aircraft(aircraft), dict(generator)), terrain)

    @staticmethod
    def class_settings(aircraft: Aircraft | str) -> dict[str, Any]:
        """The generator settings :meth:`generate` draws the class's scenarios with (the env takes
        the same ones to train on them)."""
        return dict(_core.class_scenario_settings(as_aircraft(aircraft)))

    def with_ground_field(self, name: str) -> Scenario:
        """The same scenario and field constants with another ground field (paper, look-ahead)."""
        return self.with_field(FieldConfig(**{**field_to_dict(self.field), "ground_field": name}))

    def with_field(self, field: FieldConfig | str) -> Scenario:
        """The same scenario with another field (a FieldConfig or a ground-field name)."""
        return self._wrap(self._native.with_field(as_field(field)), self.terrain)

    def with_radar_sites(self, sites: Sequence[RadarSite]) -> Scenario:
        """The same scenario with these radar sites (rfppo.RadarSite; replacing its own), each
        checked to lie on the map (ValueError naming the site otherwise)."""
        sites = list(sites)
        for k, site in enumerate(sites):
            if not isinstance(site, RadarSite):
                raise TypeError(f"radar site {k} must be an rfppo.RadarSite, got {type(site).__name__}")
        return self._wrap(self._native.with_radar_sites(sites), self.terrain)

    def with_settings(self, **settings: Any) -> Scenario:
        """The same scenario with these ``_core.scenario_settings()`` changed (ValueError naming a bad one)."""
        return self._wrap(self._native.with_settings(settings), self.terrain)

    def with_aircraft(self, aircraft: Aircraft | str) -> Scenario:
        """The same scenario flown by another aircraft (a preset name or an Aircraft)."""
        return self._wrap(self._native.with_aircraft(as_aircraft(aircraft)), self.terrain)

    # ------------------------------------------------------------------ facts
    native = property(lambda self: self._native, doc="The C++ scenario.")
    start = property(lambda self: np.asarray(self._native.start))
    goal = property(lambda self: np.asarray(self._native.goal))
    threats = property(lambda self: list(self._native.threats))
    radar_sites = property(lambda self: list(self._native.radar_sites), doc="The mission's radar sites.")
    aircraft = property(lambda self: self._native.aircraft)
    field = property(lambda self: self._native.field)
    dt_s = property(lambda self: self._native.dt_s)
    sensor_range_m = property(lambda self: self._native.sensor_range_m)
    dropout = property(lambda self: self._native.dropout)
    goal_radius_m = property(lambda self: self._native.goal_radius_m)
    band_m = property(lambda self: self._native.band_m)
    dt, sensor_range, goal_radius, band = dt_s, sensor_range_m, goal_radius_m, band_m  # the earlier names
    max_steps = property(lambda self: self._native.max_steps)
    step_limit = property(lambda self: self._native.step_limit, doc="Steps before truncation.")
    seed = property(lambda self: self._native.seed)

    @property
    def distance_km(self) -> float:
        return float(np.linalg.norm(self.goal - self.start) / 1e3)

    def radars_seeing(self, points: Any, t: float = 0.0) -> np.ndarray:
        """How many of the threats' radars see each point at time t (s): points (N, 3) in the
        terrain frame (m), the line of sight masked by the terrain (docs/model.md 2.1); what a
        flight's ``detections`` record per step."""
        pts = np.asarray(points, dtype=np.float64)
        return _core.radar_coverage(self.terrain.native, list(self.threats), float(t), pts.reshape(-1, 3) if pts.ndim == 1 else pts)

    def radar_sites_seeing(self, points: Any, known_only: bool = False) -> np.ndarray:
        """How many of the radar sites (only the known ones with ``known_only``) see each point
        (N, 3) in the terrain frame: the coverage rasters' answer, what a flight's detections add."""
        pts = np.asarray(points, dtype=np.float64)
        pts = pts.reshape(-1, 3) if pts.ndim == 1 else pts
        count = np.zeros(len(pts), dtype=np.int32)
        for site in self.radar_sites:  # a loop over the few sites; each query is one C++ batch call
            if site.known or not known_only:
                count += _core.site_coverage(self.terrain.native, site).sees(pts)
        return count

    def __repr__(self) -> str:
        return (f"Scenario({self.distance_km:.1f} km, {len(self.threats)} threats, dt={self.dt_s} s, "
                f"seed={self.seed})")

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        a = self.aircraft
        return {
            "format": SCENARIO_FORMAT,
            "terrain": {"sources": [s.split("/")[-1] for s in self.terrain.sources],
                        "resolution_m": self.terrain.resolution},
            "start": self.start.tolist(), "goal": self.goal.tolist(),
            "start_lonlat": _lonlat(self.terrain, self.start), "goal_lonlat": _lonlat(self.terrain, self.goal),
            "dt": self.dt_s, "sensor_range": self.sensor_range_m, "dropout": self.dropout,
            "goal_radius": self.goal_radius_m, "band": list(self.band_m), "max_steps": self.max_steps,
            "track_coast_steps": self._native.track_coast_steps,
            "seed": self.seed, "site_corridor": self.site_corridor, "terrain_corridor": self.terrain_corridor,
            "corridor": {name: getattr(self._native, name) for name in CORRIDOR_SETTINGS},
            "aircraft": {"preset": a.name, "cruise_speed": a.cruise_speed_m_s, "max_bank_deg": a.max_bank_deg,
                         "max_climb_deg": a.max_climb_deg, "max_dive_deg": a.max_dive_deg,
                         "max_load_factor": a.max_load_factor, "min_load_factor": a.min_load_factor,
                         "min_clearance": a.min_clearance_m, "safety_horizon": a.safety_horizon_s},
            "field": {_FIELD_FILE_NAMES[name]: value for name, value in field_to_dict(self.field).items()},
            "threats": [threat_to_dict(t) for t in self.threats],
            "radar_sites": [site_to_dict(site, self.terrain) for site in self.radar_sites],
            **conditions_to_dict(self),
        }

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], terrain: Terrain | None = None) -> Scenario:
        """Rebuilds a scenario from :meth:`to_dict` output; the terrain is given (default: the
        bundled map), since a JSON file does not hold a DEM."""
        if not isinstance(data, dict):
            raise ValueError(f"a scenario must be a JSON object, got {type(data).__name__}")
        check_depth(data, "the scenario")  # deep junk: a ValueError here, not a RecursionError below
        fmt = data.get("format", SCENARIO_FORMAT)
        if fmt != SCENARIO_FORMAT:
            raise ValueError(f"unknown scenario format {fmt!r} (expected {SCENARIO_FORMAT!r})")
        terrain = terrain or Terrain.default()
        try:
            aircraft_fields = dict(data.get("aircraft", {}))
            preset = aircraft_fields.pop("preset", "custom")
            aircraft = Aircraft.preset(preset) if preset != "custom" else Aircraft(**aircraft_fields)
            field = FieldConfig(**data.get("field", {}))
            threats = [threat_from_dict(t, k, terrain) for k, t in enumerate(_list(data.get("threats", []), "threats"))]
            sites = [site_from_dict(d, k, terrain) for k, d in enumerate(_list(data.get("radar_sites", []), "radar_sites"))]
            scenario = cls(terrain, data["start"], data["goal"], threats, aircraft,
                       float(data.get("dt", 1.0)), field=field,
                       sensor_range_m=float(data.get("sensor_range", 10_000.0)),
                       dropout=float(data.get("dropout", 0.05)),
                       goal_radius_m=float(data.get("goal_radius", 1_500.0)),
                       band_m=tuple(data.get("band", (450.0, 550.0))),
                       max_steps=int(data.get("max_steps", 0)), seed=int(data.get("seed", 0)),
                       site_corridor=_flag(data.get("site_corridor", False), "site_corridor"),
                       terrain_corridor=_flag(data.get("terrain_corridor", False), "terrain_corridor"))
            scenario = scenario.with_radar_sites(sites) if sites else scenario
            scenario = scenario.with_settings(track_coast_steps=data.get("track_coast_steps", 0))  # checked there
            scenario = _with_corridor_settings(scenario, data.get("corridor", {}))
            scenario = conditions_from_dict(scenario, data)
            return scenario
        except KeyError as err:
            raise ValueError(f"scenario is missing the key {err.args[0]!r}") from None
        except (TypeError, OverflowError) as err:
            raise ValueError(f"scenario has a bad value: {err}") from None

    @classmethod
    def from_json(cls, text: str, terrain: Terrain | None = None) -> Scenario:
        try:
            data = json.loads(text)
        except RecursionError:
            raise ValueError(f"scenario JSON nests arrays or objects deeper than the {MAX_JSON_DEPTH} levels rfppo "
                             "reads") from None
        except ValueError as err:  # JSONDecodeError, an integer of too many digits
            raise ValueError(f"scenario is not valid JSON: {err}") from None
        return cls.from_dict(data, terrain)


def _with_corridor_settings(scenario: Scenario, corridor: Any) -> Scenario:
    """The scenario file's corridor settings (CORRIDOR_SETTINGS) applied, checked."""
    if not isinstance(corridor, dict) or set(corridor) - set(CORRIDOR_SETTINGS):
        raise ValueError(f"the scenario's corridor must be a mapping of {', '.join(CORRIDOR_SETTINGS)}, got {corridor!r}")
    return scenario.with_settings(**corridor) if corridor else scenario


def _flag(v: Any, name: str) -> bool:
    if not isinstance(v, bool):
        raise ValueError(f"{name} must be true or false, got {v!r}")
    return v


def _list(v: Any, name: str) -> list:
    if not isinstance(v, list):
        raise ValueError(f"{name} must be a list, got {type(v).__name__}")
    return v


def _lonlat(terrain: Terrain, p: np.ndarray) -> list[float] | None:
    try:
        lon, lat = terrain.to_lonlat(p[0], p[1])
    except ValueError:
        return None  # synthetic terrain without a geographic frame
    return [lon, lat]


def threat_to_dict(t: Threat) -> dict[str, Any]:
    """The threat's JSON object (rfppo/threat_json.hpp: the format rfppo-plan reads too)."""
    return json.loads(_core.threat_to_json(t))


def threat_from_dict(d: dict[str, Any], index: int = 0, terrain: Terrain | None = None) -> Threat:
    """A threat from its JSON object (``center`` or, with a geographic terrain, ``center_lonlat``)."""
    check_depth(d, f"threat {index}")
    try:
        text = json.dumps(d, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise ValueError(f"threat {index} cannot be written as JSON: {err}") from None
    return _core.threat_from_json(text, None if terrain is None else terrain.native, index)

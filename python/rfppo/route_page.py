"""The page ``rfppo-plan --format html`` writes for a planned route: the 3-D view and the linked
terrain profile of rfppo.view3d, with the route's turn points. rfppo-plan (C++, no Python in its
planning) writes what the page needs as JSON — the DEM files it loaded, the turn points, threats
and radar sites, the flight's record — and runs ``python -m rfppo.route_page SPEC OUT`` beside it;
the figures are drawn here, by the same code as rfppo-eval's flight.html."""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np

from rfppo import _core
from rfppo.flight import Flight
from rfppo.output_files import write_text_atomically
from rfppo.radar_sites import site_from_dict
from rfppo.route import route_scenario_of
from rfppo.scenario import as_aircraft
from rfppo.terrain import Terrain

ARRAY_SHAPES = {"positions": (-1, 3), "actions": (-1, 4)}


def _arrays(record: dict[str, Any], threats: int) -> dict[str, Any]:
    arrays = dict(record)
    for key, value in record.items():
        if isinstance(value, list):
            a = np.asarray(value, dtype=np.float64)
            arrays[key] = a.reshape(ARRAY_SHAPES[key]) if key in ARRAY_SHAPES else a
    arrays["threat_distances"] = arrays["threat_distances"].reshape(len(arrays["positions"]), threats)
    return arrays


def page_from_spec(spec: dict[str, Any]) -> str:
    """The page's HTML for rfppo-plan's JSON of a route (see the module's docstring)."""
    from rfppo.view3d import flight_html_text

    terrain = Terrain.load(spec["dems"], resolution=spec.get("resolution_m") or None)
    threats = [_core.threat_from_json(json.dumps(t), terrain.native) for t in spec["threats"]]
    sites = [site_from_dict(s, k, terrain) for k, s in enumerate(spec["radar_sites"])]
    turn_points = [(tp["name"], np.array(tp["position"], dtype=np.float64)) for tp in spec["turn_points"]]
    points = np.array([p for _, p in turn_points])
    scenario = route_scenario_of(terrain, points, threats, sites, as_aircraft(spec["aircraft"]), tuple(spec["band_m"]))
    flight = Flight(scenario, _arrays(spec["flight"], len(threats)), spec["metrics"])
    return flight_html_text(scenario, {spec["planner"]: flight}, turn_points)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m rfppo.route_page SPEC.json OUT.html", file=sys.stderr)
        return 2
    try:
        with open(args[0], encoding="utf-8") as fh:
            spec = json.load(fh)
        write_text_atomically(args[1], page_from_spec(spec))
    except (OSError, ValueError, KeyError) as e:
        print(f"rfppo.route_page: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""An interactive view of flights (plotly, one self-contained HTML file that works offline): the
3-D view — the terrain surface around the flights, each flight's path, the threats' kill zones
where they are at the start and their tracks during the flights — and under it a linked terrain
profile along the flown distance — each flight's altitude, the terrain under it, its clearance
band, and the stretches where a radar sees it or it is inside a threat's warning zone. Hovering
a point of a flight in either plot marks the same point in the other."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from rfppo.figure_helpers import map_box
from rfppo.planner_registry import COLOURS, LABELS

SCENE_DIV_ID, PROFILE_DIV_ID = "rfppo-scene", "rfppo-profile"
SCENE_HEIGHT_PX, PROFILE_HEIGHT_PX = 760, 480
RADAR_COLOUR, WARNING_COLOUR, TERRAIN_COLOUR = "rgba(255,127,14,0.45)", "rgba(255,0,255,0.35)", "#8c6d46"
SITE_COLOUR = "#e6550d"  # radar sites and where a known one sees a flight (docs/model.md 2.3)
KM = 1e-3


def _terrain_window(scenario, flights: dict[str, Any], margin_m: float = 8_000.0, max_nodes: int = 160):
    terrain = scenario.terrain
    box = map_box(terrain, np.vstack([f.positions[:, :2] for f in flights.values()] +
                                     [scenario.start[None, :2], scenario.goal[None, :2]]), margin_m)
    lo, hi = np.array([box[0], box[2]]), np.array([box[1], box[3]])
    step = max(terrain.resolution, float(max(hi - lo)) / max_nodes)
    # clipped: at the map's edge the last node would otherwise lie a rounding error off the map
    xs = np.minimum(np.arange(lo[0], hi[0] + 1e-6, step), hi[0])
    ys = np.minimum(np.arange(lo[1], hi[1] + 1e-6, step), hi[1])
    gx, gy = np.meshgrid(xs, ys)
    return xs, ys, np.asarray(terrain.height(gx, gy), dtype=np.float64)


def _ellipsoid(center, axes, n: int = 16):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2))
    x = center[0] + axes[0] * np.cos(u) * np.sin(v)
    y = center[1] + axes[1] * np.sin(u) * np.sin(v)
    z = center[2] + axes[2] * np.cos(v)
    return x, y, z


def _flight_name(name: str, flight) -> str:
    return f"{LABELS.get(name, name)} ({flight.status.replace('_', ' ')})"


def _rgba(colour: str, alpha: float) -> str:
    """'#rrggbb' (or a name plotly knows, returned as it is) with `alpha`."""
    if colour.startswith("#") and len(colour) == 7:
        r, g, b = (int(colour[i:i + 2], 16) for i in (1, 3, 5))
        return f"rgba({r},{g},{b},{alpha})"
    return colour


def scene_figure(scenario, flights: dict[str, Any], turn_points: list[tuple[str, Any]] | None = None):
    """The 3-D view: (figure, {planner: its path's trace index}, the hover marker's trace index).
    ``turn_points``: a route's [(name, position)], marked and named (start and goal are then theirs)."""
    import plotly.graph_objects as go

    xs, ys, h = _terrain_window(scenario, flights)
    data = [go.Surface(x=xs * KM, y=ys * KM, z=h, colorscale="earth", showscale=True, name="terrain",
                       colorbar={"title": "terrain (m)", "len": 0.6}, opacity=1.0, hoverinfo="skip")]
    t_end = max(float(f.times[-1]) for f in flights.values())
    times = np.linspace(0.0, t_end, 200)
    for k, th in enumerate(scenario.threats):
        track = np.array([th.center_at(t) for t in times])
        data.append(go.Scatter3d(x=track[:, 0] * KM, y=track[:, 1] * KM, z=track[:, 2], mode="lines",
                                 line={"color": "black", "width": 3, "dash": "dot"}, name=f"threat {k} track",
                                 showlegend=k == 0, legendgroup="threats"))
        x, y, z = _ellipsoid(np.asarray(th.center_at(0.0)), [th.r_obs] * 3)
        data.append(go.Surface(x=x * KM, y=y * KM, z=z, opacity=0.35, showscale=False, name=f"threat {k} kill zone",
                               colorscale=[[0, "crimson"], [1, "crimson"]], hoverinfo="name", legendgroup="threats"))
    data.extend(_radar_site_traces(scenario, flights))
    paths = {}
    for name, f in flights.items():
        p = f.positions
        paths[name] = len(data)
        data.append(go.Scatter3d(x=p[:, 0] * KM, y=p[:, 1] * KM, z=p[:, 2], mode="lines",
                                 line={"color": COLOURS.get(name, "black"), "width": 5}, name=_flight_name(name, f)))
    if turn_points:
        p = np.array([tp for _, tp in turn_points], dtype=np.float64)
        labels = [name or f"turn point {k}" for k, (name, _) in enumerate(turn_points)]
        data.append(go.Scatter3d(x=p[:, 0] * KM, y=p[:, 1] * KM, z=p[:, 2], mode="markers+text", text=labels,
                                 marker={"size": 6, "color": "gold", "symbol": "diamond"}, name="turn points"))
    else:
        for label, pt, symbol in (("start", scenario.start, "circle"), ("goal", scenario.goal, "diamond")):
            data.append(go.Scatter3d(x=[pt[0] * KM], y=[pt[1] * KM], z=[pt[2]], mode="markers+text", text=[label],
                                     marker={"size": 6, "color": "gold", "symbol": symbol}, name=label))
    marker = len(data)
    data.append(go.Scatter3d(x=[None], y=[None], z=[None], mode="markers", showlegend=False, hoverinfo="skip",
                             name="hovered point", marker={"size": 7, "color": "black", "symbol": "circle-open"}))
    span = max(xs[-1] - xs[0], ys[-1] - ys[0]) * KM
    fig = go.Figure(data=data)
    fig.update_layout(
        title="rfppo flights (x, y in km; altitude in m)", height=SCENE_HEIGHT_PX,
        scene={"xaxis_title": "x east (km)", "yaxis_title": "y north (km)", "zaxis_title": "altitude (m)",
               "aspectmode": "manual",
               "aspectratio": {"x": (xs[-1] - xs[0]) * KM / span, "y": (ys[-1] - ys[0]) * KM / span, "z": 0.25}},
        margin={"l": 0, "r": 0, "t": 40, "b": 0}, legend={"x": 0.01, "y": 0.99})
    return fig, paths, marker


def _radar_site_traces(scenario, flights: dict[str, Any]) -> list:
    """The radar sites (antennas: filled if known before take-off, open if not) and, per flight, the
    stretches where a known site sees it (thick, translucent: docs/model.md 2.3)."""
    import plotly.graph_objects as go

    sites = scenario.radar_sites
    if not sites:
        return []
    antennas = np.array([site.antenna(scenario.terrain.native) for site in sites])
    known = np.array([site.known for site in sites])
    traces = []
    for mask, label, symbol in ((known, "radar site (known)", "diamond"), (~known, "radar site (unknown)", "diamond-open")):
        if mask.any():
            ranges = [f"{site.range_m / 1e3:.0f} km" for site, m in zip(sites, mask) if m]
            traces.append(go.Scatter3d(x=antennas[mask, 0] * KM, y=antennas[mask, 1] * KM, z=antennas[mask, 2],
                                       mode="markers", marker={"size": 6, "color": SITE_COLOUR, "symbol": symbol},
                                       name=label, text=ranges, hovertemplate=f"{label}, range %{{text}}<extra></extra>",
                                       legendgroup="radar sites"))
    for name, f in flights.items():
        p = np.asarray(f.positions, dtype=np.float64)
        seen = np.asarray(f.known_detections) > 0
        if seen.any():
            traces.append(go.Scatter3d(x=np.where(seen, p[:, 0] * KM, np.nan), y=np.where(seen, p[:, 1] * KM, np.nan),
                                       z=np.where(seen, p[:, 2], np.nan), mode="lines", connectgaps=False,
                                       line={"color": _rgba(SITE_COLOUR, 0.45), "width": 14}, hoverinfo="skip",
                                       name=f"{LABELS.get(name, name)}: seen by a known site", legendgroup="radar sites"))
    return traces


def profile_series(scenario, flight) -> dict[str, np.ndarray]:
    """A flight's profile, per point: flown distance (km), altitude, terrain under the track, the
    clearance band's low and high altitudes (m), and whether a radar sees the aircraft
    (``detections`` > 0) or it is inside a threat's warning zone (closer to the centre than
    R_obs + R_threaten, docs/model.md Eq 12)."""
    positions = np.asarray(flight.positions, dtype=np.float64)
    step_m = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    terrain_m = np.asarray(scenario.terrain.height(positions[:, 0], positions[:, 1]), dtype=np.float64)
    warning_radius_m = np.array([th.r_obs + th.r_threat for th in scenario.threats], dtype=np.float64)
    distances = np.asarray(flight.threat_distances, dtype=np.float64).reshape(len(positions), -1)
    low, high = scenario.band_m
    return {"distance_km": np.concatenate([[0.0], np.cumsum(step_m)]) * KM, "altitude_m": positions[:, 2],
            "terrain_m": terrain_m, "band_low_m": terrain_m + low, "band_high_m": terrain_m + high,
            "seen_by_radar": np.asarray(flight.detections) > 0,
            "in_warning_zone": (distances < warning_radius_m[None, :distances.shape[1]]).any(axis=1)}


def _profile_traces(name: str, flight, series: dict[str, np.ndarray]) -> tuple[list, dict[str, int]]:
    """One flight's profile traces and the offsets (within them) of those with one point per point."""
    import plotly.graph_objects as go

    d, alt = series["distance_km"], series["altitude_m"]
    label, colour = LABELS.get(name, name), COLOURS.get(name, "black")
    group = {"legendgroup": name}
    traces = [
        go.Scatter(x=d, y=series["band_low_m"], mode="lines", line={"width": 0}, hoverinfo="skip", showlegend=False,
                   name=f"{label}: band low", **group),
        go.Scatter(x=d, y=series["band_high_m"], mode="lines", line={"width": 0}, fill="tonexty",
                   fillcolor=_rgba(colour, 0.18), hoverinfo="skip", name=f"{label}: clearance band", **group),
        go.Scatter(x=d, y=series["terrain_m"], mode="lines", line={"color": TERRAIN_COLOUR, "width": 1.5},
                   fill="tozeroy", fillcolor="rgba(140,109,70,0.18)", name=f"{label}: terrain under the track",
                   hovertemplate="terrain %{y:.0f} m<extra></extra>", **group),
    ]
    for key, colour_of_stretch, what in (("seen_by_radar", RADAR_COLOUR, "seen by a radar"),
                                         ("in_warning_zone", WARNING_COLOUR, "in a warning zone")):
        traces.append(go.Scatter(x=d, y=np.where(series[key], alt, np.nan), mode="lines", connectgaps=False,
                                 line={"color": colour_of_stretch, "width": 10}, name=f"{label}: {what}",
                                 hovertemplate=f"{label} {what}<br>%{{x:.2f}} km<extra></extra>", **group))
    # the altitude last: drawn over the stretches
    traces.append(go.Scatter(x=d, y=alt, mode="lines", line={"color": colour, "width": 2},
                             name=_flight_name(name, flight), customdata=alt - series["terrain_m"], **group,
                             hovertemplate=f"{label}<br>%{{x:.2f}} km flown<br>altitude %{{y:.0f}} m<br>"
                                           "above ground %{customdata:.0f} m<extra></extra>"))
    return traces, {"altitude": 5, "seen_by_radar": 3, "in_warning_zone": 4}


def profile_figure(scenario, flights: dict[str, Any], turn_points: list[tuple[str, Any]] | None = None):
    """The terrain profile: (figure, {planner: [indices of its traces with one point per flight
    point]}, the hover marker's trace index). With a route's ``turn_points``, a dotted line where
    the first flight passes each (its closest point)."""
    import plotly.graph_objects as go

    data, linked = [], {}
    for name, flight in flights.items():
        traces, offsets = _profile_traces(name, flight, profile_series(scenario, flight))
        linked[name] = [len(data) + offsets[k] for k in ("altitude", "seen_by_radar", "in_warning_zone")]
        data += traces
    marker = len(data)
    data.append(go.Scatter(x=[None], y=[None], mode="markers", showlegend=False, hoverinfo="skip",
                           name="hovered point", marker={"size": 11, "color": "black", "symbol": "circle-open",
                                                         "line": {"width": 2}}))
    fig = go.Figure(data=data)
    if turn_points:
        first = next(iter(flights.values()))
        distance = profile_series(scenario, first)["distance_km"]
        p = np.asarray(first.positions, dtype=np.float64)
        for k, (name, tp) in enumerate(turn_points):
            at = float(distance[int(np.argmin(np.linalg.norm(p - np.asarray(tp, dtype=np.float64), axis=1)))])
            fig.add_vline(x=at, line={"color": "goldenrod", "width": 1, "dash": "dot"},
                          annotation_text=name or f"turn point {k}", annotation_position="top")
    low, high = scenario.band_m
    fig.update_layout(
        title=f"terrain profile (band {low:g}-{high:g} m above the terrain; hover links the 3-D view)",
        height=PROFILE_HEIGHT_PX, hovermode="closest", margin={"l": 60, "r": 20, "t": 40, "b": 50},
        xaxis={"title": "distance flown (km)"}, yaxis={"title": "altitude (m)"},
        legend={"orientation": "h", "y": -0.18, "font": {"size": 10}})
    return fig, linked, marker


def _rounded(values, decimals: int) -> list:
    return [None if not np.isfinite(v) else round(float(v), decimals) for v in np.asarray(values, dtype=np.float64)]


def _link_table(scenario, flights, scene_paths, scene_marker, profile_traces, profile_marker) -> dict:
    """What the page's hover hook needs: each flight's trace indices and its points in both plots."""
    table = {"sceneMarker": scene_marker, "profileMarker": profile_marker, "flights": []}
    for name, flight in flights.items():
        series = profile_series(scenario, flight)
        p = flight.positions
        table["flights"].append({
            "scene": scene_paths[name], "profile": profile_traces[name],
            "x": _rounded(p[:, 0] * KM, 3), "y": _rounded(p[:, 1] * KM, 3), "z": _rounded(p[:, 2], 1),
            "distance": _rounded(series["distance_km"], 3)})
    return table


HOVER_HOOK = """(function () {
  var links = %(links)s;
  function setup() {
    var scene = document.getElementById('%(scene)s'), profile = document.getElementById('%(profile)s');
    if (!window.Plotly || !scene || !profile || !scene.on || !profile.on) { return; }
    var busy = false;
    function link(test) { return links.flights.filter(test)[0]; }
    scene.on('plotly_hover', function (ev) {
      var p = ev.points[0], f = link(function (l) { return l.scene === p.curveNumber; });
      if (busy || !f) { return; }
      var j = p.pointNumber;
      Plotly.restyle(profile, {x: [[f.distance[j]]], y: [[f.z[j]]]}, [links.profileMarker]);
      busy = true;
      try { Plotly.Fx.hover(profile, [{curveNumber: f.profile[0], pointNumber: j}]); } finally { busy = false; }
    });
    profile.on('plotly_hover', function (ev) {
      var p = ev.points[0], f = link(function (l) { return l.profile.indexOf(p.curveNumber) >= 0; });
      if (busy || !f) { return; }
      var j = p.pointNumber;
      Plotly.restyle(scene, {x: [[f.x[j]]], y: [[f.y[j]]], z: [[f.z[j]]]}, [links.sceneMarker]);
      Plotly.restyle(profile, {x: [[f.distance[j]]], y: [[f.z[j]]]}, [links.profileMarker]);
    });
  }
  if (document.readyState === 'complete') { setup(); } else { window.addEventListener('load', setup); }
})();"""


def flight_html_text(scenario, flights: dict[str, Any], turn_points: list[tuple[str, Any]] | None = None) -> str:
    """The page: the 3-D view, the profile under it, plotly inlined once, the hover hook (a
    route's ``turn_points`` [(name, position)] marked in both)."""
    if not isinstance(flights, dict) or not flights:
        raise ValueError(f"flight_html needs a dict {{planner name: Flight}} with at least one flight, got {flights!r}")
    scene, scene_paths, scene_marker = scene_figure(scenario, flights, turn_points)
    profile, profile_traces, profile_marker = profile_figure(scenario, flights, turn_points)
    links = _link_table(scenario, flights, scene_paths, scene_marker, profile_traces, profile_marker)
    scene_div = scene.to_html(full_html=False, include_plotlyjs=True, div_id=SCENE_DIV_ID)  # inline: offline
    profile_div = profile.to_html(full_html=False, include_plotlyjs=False, div_id=PROFILE_DIV_ID)
    hook = HOVER_HOOK % {"links": json.dumps(links, separators=(",", ":")), "scene": SCENE_DIV_ID,
                         "profile": PROFILE_DIV_ID}
    return ("<!DOCTYPE html>\n<html>\n<head><meta charset=\"utf-8\" /><title>rfppo flights</title>"
            "<style>body { margin: 0; }</style></head>\n"
            f"<body>\n{scene_div}\n{profile_div}\n<script>{hook}</script>\n</body>\n</html>\n")


def flight_html(path: str | os.PathLike, scenario, flights: dict[str, Any],
                turn_points: list[tuple[str, Any]] | None = None) -> str:
    """Writes the page (flight_html_text) to `path` atomically; returns the path."""
    from rfppo.output_files import atomic_path

    text = flight_html_text(scenario, flights, turn_points)
    path = os.fspath(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path

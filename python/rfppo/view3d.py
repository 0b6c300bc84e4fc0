"""An interactive 3-D view of flights (plotly, one self-contained HTML file that works offline):
the terrain surface around the flights, each flight's path, the threats' kill zones where
they are at the start and their tracks during the flights."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from rfppo.figure_helpers import map_box
from rfppo.planner_registry import COLOURS, LABELS


def _terrain_window(scenario, flights: dict[str, Any], margin_m: float = 8_000.0, max_nodes: int = 160):
    terrain = scenario.terrain
    box = map_box(terrain, np.vstack([f.positions[:, :2] for f in flights.values()] +
                                     [scenario.start[None, :2], scenario.goal[None, :2]]), margin_m)
    lo, hi = np.array([box[0], box[2]]), np.array([box[1], box[3]])
    step = max(terrain.resolution, float(max(hi - lo)) / max_nodes)
    xs = np.arange(lo[0], hi[0] + 1e-6, step)
    ys = np.arange(lo[1], hi[1] + 1e-6, step)
    gx, gy = np.meshgrid(xs, ys)
    return xs, ys, np.asarray(terrain.height(gx, gy), dtype=np.float64)


def _ellipsoid(center, axes, n: int = 16):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2))
    x = center[0] + axes[0] * np.cos(u) * np.sin(v)
    y = center[1] + axes[1] * np.sin(u) * np.sin(v)
    z = center[2] + axes[2] * np.cos(v)
    return x, y, z


def flight_html(path: str | os.PathLike, scenario, flights: dict[str, Any]) -> str:
    import plotly.graph_objects as go

    xs, ys, h = _terrain_window(scenario, flights)
    km = 1e-3
    data = [go.Surface(x=xs * km, y=ys * km, z=h, colorscale="earth", showscale=True, name="terrain",
                       colorbar={"title": "terrain (m)", "len": 0.6}, opacity=1.0, hoverinfo="skip")]
    t_end = max(float(f.times[-1]) for f in flights.values())
    times = np.linspace(0.0, t_end, 200)
    for k, th in enumerate(scenario.threats):
        track = np.array([th.center_at(t) for t in times])
        data.append(go.Scatter3d(x=track[:, 0] * km, y=track[:, 1] * km, z=track[:, 2], mode="lines",
                                 line={"color": "black", "width": 3, "dash": "dot"}, name=f"threat {k} track",
                                 showlegend=k == 0, legendgroup="threats"))
        x, y, z = _ellipsoid(np.asarray(th.center_at(0.0)), [th.r_obs] * 3)
        data.append(go.Surface(x=x * km, y=y * km, z=z, opacity=0.35, showscale=False, name=f"threat {k} kill zone",
                               colorscale=[[0, "crimson"], [1, "crimson"]], hoverinfo="name", legendgroup="threats"))
    for name, f in flights.items():
        p = f.positions
        data.append(go.Scatter3d(x=p[:, 0] * km, y=p[:, 1] * km, z=p[:, 2], mode="lines",
                                 line={"color": COLOURS.get(name, "black"), "width": 5},
                                 name=f"{LABELS.get(name, name)} ({f.status.replace('_', ' ')})"))
    for label, pt, symbol in (("start", scenario.start, "circle"), ("goal", scenario.goal, "diamond")):
        data.append(go.Scatter3d(x=[pt[0] * km], y=[pt[1] * km], z=[pt[2]], mode="markers+text", text=[label],
                                 marker={"size": 6, "color": "gold", "symbol": symbol}, name=label))
    span = max(xs[-1] - xs[0], ys[-1] - ys[0]) * km
    fig = go.Figure(data=data)
    fig.update_layout(
        title="rfppo flights (x, y in km; altitude in m)",
        scene={"xaxis_title": "x east (km)", "yaxis_title": "y north (km)", "zaxis_title": "altitude (m)",
               "aspectmode": "manual",
               "aspectratio": {"x": (xs[-1] - xs[0]) * km / span, "y": (ys[-1] - ys[0]) * km / span, "z": 0.25}},
        margin={"l": 0, "r": 0, "t": 40, "b": 0}, legend={"x": 0.01, "y": 0.99})
    from rfppo.output_files import atomic_path

    path = os.fspath(path)
    with atomic_path(path) as tmp:
        fig.write_html(tmp, include_plotlyjs=True, full_html=True)  # the library inline: works offline
    return path

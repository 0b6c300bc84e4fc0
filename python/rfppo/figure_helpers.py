"""What every figure needs (rfppo.paper_figures, rfppo-terrain's map, the 3-D view's window):
matplotlib imported lazily (Agg backend, no screen needed), the shaded relief, the map window
around a flight, atomic saving; and hillshade_png, the terrain map of rfppo-terrain."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from rfppo.terrain import Terrain


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def shaded_relief(ax, terrain: Terrain, max_pixels: int = 1600, box=None):
    """Draws the terrain as shaded relief on ``ax`` (axes in km); returns the colour mapping.
    ``box`` = (xmin, xmax, ymin, ymax) in metres restricts the drawing to a window."""
    from matplotlib.colors import LightSource

    plt = pyplot()
    if box is not None:
        terrain = terrain.crop(box)
    h = np.asarray(terrain.heights, dtype=np.float64)
    step = max(1, int(np.ceil(max(h.shape) / max_pixels)))
    h = h[::step, ::step]
    res = terrain.resolution * step
    cmap = plt.get_cmap("gist_earth")
    rgb = LightSource(azdeg=315, altdeg=45).shade(h[::-1], cmap=cmap, blend_mode="soft", vert_exag=2.0,
                                                  dx=res, dy=res, vmin=float(h.min()), vmax=float(h.max()))
    xmin, xmax, ymin, ymax = (v / 1e3 for v in terrain.bounds)
    ax.imshow(rgb, extent=(xmin, xmax, ymin, ymax), origin="upper", interpolation="bilinear")
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    return plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(float(h.min()), float(h.max())))


def map_box(terrain: Terrain, points_xy: np.ndarray, margin_m: float = 8000.0) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) around the points plus a margin, clipped to the map."""
    lo, hi = points_xy.min(axis=0) - margin_m, points_xy.max(axis=0) + margin_m
    xmin, xmax, ymin, ymax = terrain.bounds
    return (max(lo[0], xmin), min(hi[0], xmax), max(lo[1], ymin), min(hi[1], ymax))


def save_figure(fig, path) -> str:
    plt = pyplot()
    path = os.fspath(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.tight_layout()
    from rfppo.output_files import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def hillshade_png(terrain: Terrain, path: str | os.PathLike, title: str | None = None,
                  max_pixels: int = 1600) -> str:
    """Writes a shaded-relief map of the terrain (heights coloured, lit from the north-west)
    with metric axes in km. Large grids are subsampled to about ``max_pixels`` per side."""
    plt = pyplot()
    xmin, xmax, ymin, ymax = terrain.bounds
    aspect = (ymax - ymin) / max(xmax - xmin, 1e-9)
    fig, ax = plt.subplots(figsize=(7.0, min(14.0, 6.0 * aspect + 1.0)), dpi=120)
    sm = shaded_relief(ax, terrain, max_pixels)
    fig.colorbar(sm, ax=ax, label="terrain height (m)", shrink=0.8)
    ax.set_title(title or repr(terrain), fontsize=9)
    return save_figure(fig, path)

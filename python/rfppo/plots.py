"""Figures. matplotlib is imported lazily (Agg backend, no screen needed)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from rfppo.terrain import Terrain


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def hillshade_png(terrain: Terrain, path: str | os.PathLike, title: str | None = None,
                  max_pixels: int = 1600) -> str:
    """Writes a shaded-relief map of the terrain (heights coloured, lit from the north-west)
    with metric axes in km. Large grids are subsampled to about ``max_pixels`` per side."""
    from matplotlib.colors import LightSource

    plt = _pyplot()
    h = np.asarray(terrain.heights, dtype=np.float64)
    step = max(1, int(np.ceil(max(h.shape) / max_pixels)))
    h = h[::step, ::step]
    res = terrain.resolution * step
    ls = LightSource(azdeg=315, altdeg=45)
    cmap = plt.get_cmap("gist_earth")
    rgb = ls.shade(h[::-1], cmap=cmap, blend_mode="soft", vert_exag=2.0, dx=res, dy=res,
                   vmin=float(h.min()), vmax=float(h.max()))
    xmin, xmax, ymin, ymax = (v / 1e3 for v in terrain.bounds)
    aspect = (ymax - ymin) / max(xmax - xmin, 1e-9)
    fig, ax = plt.subplots(figsize=(7.0, min(14.0, 6.0 * aspect + 1.0)), dpi=120)
    ax.imshow(rgb, extent=(xmin, xmax, ymin, ymax), origin="upper", interpolation="bilinear")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(float(h.min()), float(h.max())))
    fig.colorbar(sm, ax=ax, label="terrain height (m)", shrink=0.8)
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_title(title or repr(terrain), fontsize=9)
    fig.tight_layout()
    path = os.fspath(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path

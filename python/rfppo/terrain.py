"""Real terrain in one local metric frame (x east, y north, metres; z as in the DEM).

A thin typed wrapper over ``rfppo._core.Terrain``: argument checking, numpy broadcasting and
shapes live here; every computation is one call into C++ (multi-threaded, GIL released).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from importlib import resources
from typing import Any

import numpy as np

from rfppo import _core

DEFAULT_MAP = "pyrenees_srtm3.tif"
"""File name of the bundled default map in ``rfppo/data`` (SRTM3 N42E001 + N41E001)."""

PathLike = str | os.PathLike


def _as_paths(paths: PathLike | Sequence[PathLike]) -> list[str]:
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    try:
        out = [os.fspath(p) for p in paths]
    except TypeError as err:
        raise TypeError(f"paths must be a path or a sequence of paths, got {paths!r}") from err
    if not out:
        raise ValueError("Terrain.load needs at least one DEM path")
    return out


def _pair(a: Any, b: Any, names: str) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Broadcasts two coordinate arrays; returns them flat (float64, contiguous) and the shape."""
    try:
        xa, xb = np.broadcast_arrays(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    except ValueError as err:
        raise ValueError(f"{names} cannot be broadcast together: {err}") from None
    return np.ascontiguousarray(xa).ravel(), np.ascontiguousarray(xb).ravel(), xa.shape


def _points(p: Any, name: str) -> tuple[np.ndarray, tuple[int, ...]]:
    arr = np.asarray(p, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3) (x, y, z in metres), got {arr.shape}")
    return np.ascontiguousarray(arr.reshape(-1, 3)), arr.shape[:-1]


def _shaped(values: np.ndarray, shape: tuple[int, ...], tail: tuple[int, ...] = ()):
    out = values.reshape(shape + tail)
    if shape == () and tail == ():
        return float(out)
    return out


class Terrain:
    """A height grid in a local metric frame, loaded from any GDAL-readable DEM.

    Grid nodes sit at ``(x0 + j*resolution, y0 + i*resolution)``; ``heights[i, j]`` is row
    ``i`` counted from the south edge. Heights between nodes are bilinear.
    """

    __slots__ = ("_native", "_load_info")

    def __init__(self, native: _core.Terrain, load_info: dict | None = None):
        if not isinstance(native, _core.Terrain):
            raise TypeError("use Terrain.load(), Terrain.default() or Terrain.from_array()")
        self._native = native
        self._load_info = dict(load_info or {})

    # ------------------------------------------------------------------ construction
    @classmethod
    def load(
        cls,
        paths: PathLike | Sequence[PathLike],
        crop: Sequence[float] | None = None,
        resolution: float | None = None,
        *,
        max_void_fraction: float = 0.5,
        max_cells: float = 4e8,
    ) -> Terrain:
        """Loads one DEM file or several tiles (mosaicked) into a local metric frame.

        Args:
            paths: SRTM ``.hgt``, GeoTIFF, netCDF or any raster GDAL reads; several tiles are
                mosaicked (they must share one coordinate system).
            crop: keep only ``(lon_min, lon_max, lat_min, lat_max)`` in degrees; the box must
                lie inside the raster.
            resolution: grid spacing in metres; default the raster's native spacing.
            max_void_fraction: refuse rasters with a larger share of voids (nodata, SRTM
                -32768, NaN). Smaller voids are filled by interpolation.
            max_cells: refuse grids with more nodes (protects memory).

        Geographic rasters are projected (GDAL/PROJ) into a transverse Mercator frame centred
        on the map; projected rasters in metres keep their own CRS.

        Raises:
            FileNotFoundError: a path does not exist.
            ValueError: unreadable or truncated file, no georeferencing, mostly void, crop off
                the raster, bad arguments.
        """
        path_list = _as_paths(paths)
        crop_list = None
        if crop is not None:
            crop_list = [float(v) for v in crop]
            if len(crop_list) != 4:
                raise ValueError(
                    f"crop must be (lon_min, lon_max, lat_min, lat_max) in degrees, got {crop!r}"
                )
        res = 0.0
        if resolution is not None:
            res = float(resolution)
            if not np.isfinite(res) or res <= 0:
                raise ValueError(f"resolution must be a positive number of metres, got {resolution!r}")
        native, info = _core.Terrain.load(
            path_list, crop_list, res, float(max_void_fraction), float(max_cells)
        )
        return cls(native, info)

    @classmethod
    def default(cls, resolution: float | None = None) -> Terrain:
        """The bundled default map: SRTM3 Pyrenees + Catalonia (41-43 N, 1-2 E), about
        83 km x 222 km at its native 3 arc-second spacing. Cached: terrains are immutable."""
        return _default_terrain(None if resolution is None else float(resolution))

    @classmethod
    def from_array(
        cls, heights: Any, resolution: float, origin: tuple[float, float] = (0.0, 0.0)
    ) -> Terrain:
        """A synthetic terrain (no geographic frame): ``heights[i, j]`` at
        ``(origin[0] + j*resolution, origin[1] + i*resolution)``, row 0 south."""
        arr64 = np.asarray(heights, dtype=np.float64)
        too_big = np.isfinite(arr64) & (np.abs(arr64) > np.finfo(np.float32).max)
        if too_big.any():
            raise ValueError(f"heights must fit float32 (|h| <= 3.4e38 m), got {arr64[too_big].flat[0]:g}")
        arr = arr64.astype(np.float32)
        native = _core.Terrain(arr, float(origin[0]), float(origin[1]), float(resolution))
        return cls(native, {"sources": ["<array>"]})

    # ------------------------------------------------------------------ grid facts
    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) in metres: the extent of the grid nodes."""
        return self._native.bounds

    @property
    def resolution(self) -> float:
        """Grid spacing in metres."""
        return self._native.resolution

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the height grid."""
        return self._native.shape

    @property
    def origin(self) -> tuple[float, float]:
        """(x, y) of node (0, 0), the south-west corner, in metres."""
        return self._native.origin

    @property
    def heights(self) -> np.ndarray:
        """Read-only float32 view of the grid (no copy), row 0 south."""
        return self._native.heights

    @property
    def crs_wkt(self) -> str:
        """WKT of the local metric frame's CRS."""
        return self._native.crs_wkt

    @property
    def native(self) -> _core.Terrain:
        """The C++ object, shared (not copied) by everything built on this terrain."""
        return self._native

    @property
    def sources(self) -> list[str]:
        return list(self._load_info.get("sources", []))

    @property
    def void_cells_filled(self) -> int:
        return int(self._load_info.get("void_cells", 0))

    # ------------------------------------------------------------------ queries
    def height(self, x: Any, y: Any):
        """Bilinear terrain height (m) at x, y (m); arrays broadcast, scalars give a float."""
        fx, fy, shape = _pair(x, y, "x and y")
        return _shaped(self._native.height(fx, fy), shape)

    def gradient(self, x: Any, y: Any) -> np.ndarray:
        """(dh/dx, dh/dy) of the bilinear surface, shape (..., 2)."""
        fx, fy, shape = _pair(x, y, "x and y")
        return self._native.gradient(fx, fy).reshape(shape + (2,))

    def normal(self, x: Any, y: Any) -> np.ndarray:
        """Upward unit surface normal, shape (..., 3)."""
        fx, fy, shape = _pair(x, y, "x and y")
        return self._native.normal(fx, fy).reshape(shape + (3,))

    def height_above_ground(self, points: Any):
        """z - height(x, y) for points of shape (..., 3)."""
        flat, shape = _points(points, "points")
        return _shaped(self._native.height_above_ground(flat), shape)

    def clearance(self, p0: Any, p1: Any, return_fraction: bool = False):
        """Minimum height above ground along straight segments p0 -> p1, shape (..., 3) each.

        Exact for the bilinear surface (each grid cell crossed is solved in closed form), so
        no peak between samples is missed. With ``return_fraction`` also returns where along
        each segment (0 = p0, 1 = p1) the minimum lies.
        """
        a, shape = _points(p0, "p0")
        b, shape_b = _points(p1, "p1")
        if shape != shape_b:
            raise ValueError(f"p0 and p1 differ in shape: {shape} vs {shape_b}")
        low, frac = self._native.clearance(a, b)
        if return_fraction:
            return _shaped(low, shape), _shaped(frac, shape)
        return _shaped(low, shape)

    def to_xy(self, lon: Any, lat: Any):
        """(lon, lat) in degrees -> (x, y) in metres of this map's frame."""
        flon, flat, shape = _pair(lon, lat, "lon and lat")
        x, y = self._native.to_xy(flon, flat)
        return _shaped(x, shape), _shaped(y, shape)

    def to_lonlat(self, x: Any, y: Any):
        """(x, y) in metres -> (lon, lat) in degrees."""
        fx, fy, shape = _pair(x, y, "x and y")
        lon, lat = self._native.to_lonlat(fx, fy)
        return _shaped(lon, shape), _shaped(lat, shape)

    def contains(self, x: Any, y: Any) -> np.ndarray | bool:
        """True where (x, y) lies on the map (inside bounds)."""
        xmin, xmax, ymin, ymax = self.bounds
        xa, ya = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        inside = (xa >= xmin) & (xa <= xmax) & (ya >= ymin) & (ya <= ymax)
        return bool(inside) if inside.ndim == 0 else inside

    # ------------------------------------------------------------------ derived terrains
    def crop(
        self,
        bounds: Sequence[float] | None = None,
        *,
        lonlat: Sequence[float] | None = None,
    ) -> Terrain:
        """A sub-terrain: ``bounds=(xmin, xmax, ymin, ymax)`` in metres, or
        ``lonlat=(lon_min, lon_max, lat_min, lat_max)`` in degrees (the largest metric box
        inside it). The frame is kept, so coordinates stay comparable."""
        if (bounds is None) == (lonlat is None):
            raise ValueError("give exactly one of bounds=(xmin, xmax, ymin, ymax) or lonlat=(...)")
        if lonlat is not None:
            vals = [float(v) for v in lonlat]
            if len(vals) != 4:
                raise ValueError(f"lonlat must be (lon_min, lon_max, lat_min, lat_max), got {lonlat!r}")
            return Terrain(self._native.cropped_lonlat(*vals), self._load_info)
        box = tuple(float(v) for v in bounds)
        if len(box) != 4:
            raise ValueError(f"bounds must be (xmin, xmax, ymin, ymax), got {bounds!r}")
        return Terrain(self._native.cropped(*box), self._load_info)

    def resample(self, resolution: float) -> Terrain:
        """A coarser grid over the same bounds (box-filter average)."""
        return Terrain(self._native.resampled(float(resolution)), self._load_info)

    def save(self, path: PathLike) -> None:
        """Writes the metric grid as a compressed float32 GeoTIFF (atomically); loading it
        back gives the same grid and frame."""
        self._native.save(os.fspath(path))

    # ------------------------------------------------------------------ reporting
    def summary(self) -> dict[str, Any]:
        """Facts about the map: size, resolution, extent in lon/lat, height statistics and
        the highest point (rfppo-terrain prints them)."""
        return _summary(self)

    def __repr__(self) -> str:
        rows, cols = self.shape
        xmin, xmax, ymin, ymax = self.bounds
        return (
            f"Terrain({rows} x {cols} nodes at {self.resolution:.1f} m, "
            f"{(xmax - xmin) / 1e3:.1f} km x {(ymax - ymin) / 1e3:.1f} km)"
        )


def _summary(terrain: Terrain) -> dict[str, Any]:
    xmin, xmax, ymin, ymax = terrain.bounds
    rows, cols = terrain.shape
    h = terrain.heights
    top = int(np.argmax(h))
    top_y = ymin + (top // cols) * terrain.resolution
    top_x = xmin + (top % cols) * terrain.resolution
    out: dict[str, Any] = {
        "sources": [os.path.basename(s) for s in terrain.sources],
        "shape": [rows, cols],
        "resolution_m": round(terrain.resolution, 3),
        "size_km": [round((xmax - xmin) / 1e3, 3), round((ymax - ymin) / 1e3, 3)],
        "bounds_m": [round(v, 2) for v in terrain.bounds],
        "height_m": {
            "min": round(float(terrain.native.min_height), 1),
            "max": round(float(terrain.native.max_height), 1),
            "mean": round(float(terrain.native.mean_height), 1),
        },
        "void_cells_filled": terrain.void_cells_filled,
        "highest_point": {"x_m": round(top_x, 1), "y_m": round(top_y, 1),
                          "height_m": round(float(h.flat[top]), 1)},
    }
    if terrain.native.has_frame:
        lon, lat = terrain.to_lonlat(np.array([xmin, xmax, xmin, xmax]), np.array([ymin, ymin, ymax, ymax]))
        out["lonlat_extent_deg"] = {
            "lon": [round(float(lon.min()), 5), round(float(lon.max()), 5)],
            "lat": [round(float(lat.min()), 5), round(float(lat.max()), 5)],
        }
        tlon, tlat = terrain.to_lonlat(top_x, top_y)
        out["highest_point"].update(lon_deg=round(tlon, 5), lat_deg=round(tlat, 5))
    return out


def default_map_path() -> str:
    """Path of the bundled default map file."""
    return str(resources.files("rfppo") / "data" / DEFAULT_MAP)


@functools.lru_cache(maxsize=4)
def _default_terrain(resolution: float | None) -> Terrain:
    return Terrain.load(default_map_path(), resolution=resolution)

"""Batched terrain height queries from Python: rfppo vs scipy's RegularGridInterpolator.

Both interpolate bilinearly on the same grid (the bundled default map) at the same random
points, in the same run. Prints one JSON object. Usage:

    python tools/bench/bench_terrain.py [--points N] [--repeats K]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np
import scipy
from scipy.interpolate import RegularGridInterpolator

import rfppo


def best_rate(fn, n: int, repeats: int) -> float:
    fn()  # warm-up
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=2_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    terrain = rfppo.Terrain.default()
    xmin, xmax, ymin, ymax = terrain.bounds
    rows, cols = terrain.shape
    rng = np.random.default_rng(0)
    x = rng.uniform(xmin, xmax, args.points)
    y = rng.uniform(ymin, ymax, args.points)

    xs = xmin + np.arange(cols) * terrain.resolution
    ys = ymin + np.arange(rows) * terrain.resolution
    scipy_interp = RegularGridInterpolator((ys, xs), np.asarray(terrain.heights, dtype=np.float64),
                                           method="linear", bounds_error=False)
    yx = np.stack([y, x], axis=1)

    # Same answers first (a benchmark of wrong results is worthless).
    sample = slice(0, 100_000)
    diff = np.abs(terrain.height(x[sample], y[sample]) - scipy_interp(yx[sample]))
    max_abs_diff = float(diff.max())
    assert max_abs_diff < 1e-3, max_abs_diff

    scipy_rate = best_rate(lambda: scipy_interp(yx), args.points, max(1, args.repeats // 2))
    threads = rfppo.get_num_threads()
    rfppo_rate = best_rate(lambda: terrain.height(x, y), args.points, args.repeats)
    rfppo.set_num_threads(1)
    rfppo_rate_1 = best_rate(lambda: terrain.height(x, y), args.points, args.repeats)
    rfppo.set_num_threads(0)

    print(json.dumps({
        "benchmark": "terrain_height_batch",
        "grid": [rows, cols],
        "resolution_m": terrain.resolution,
        "points": args.points,
        "max_abs_diff_m": max_abs_diff,
        "rfppo_queries_per_s": rfppo_rate,
        "rfppo_threads": threads,
        "rfppo_1thread_queries_per_s": rfppo_rate_1,
        "scipy_queries_per_s": scipy_rate,
        "ratio_vs_scipy": rfppo_rate / scipy_rate,
        "ratio_vs_scipy_1thread": rfppo_rate_1 / scipy_rate,
        "targets": {"min_queries_per_s": 20e6, "min_ratio_vs_scipy": 10.0},
        "meets_targets": bool(rfppo_rate >= 20e6 and rfppo_rate / scipy_rate >= 10.0),
        "machine": {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                    "python": platform.python_version(), "numpy": np.__version__,
                    "scipy": scipy.__version__, "rfppo": rfppo.__version__},
    }, indent=2))


if __name__ == "__main__":
    main()

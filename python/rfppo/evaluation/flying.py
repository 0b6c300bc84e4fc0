"""Flying every scenario with every planner (``rfppo.simulate``: the same physics, the same
metrics for all), one row per flight, and the metrics' statistics over the flights."""

from __future__ import annotations

import math
import sys
from typing import Any, Sequence

import numpy as np

from rfppo import _core

# The metrics summarised over flights: the flight metric table's (rfppo/flight_metric_table.hpp).
METRIC_KEYS = tuple(m["key"] for m in _core.flight_metric_table() if m["aggregated"])


def progress_bar(total: int, desc: str, unit: str, shown: bool):
    """A tqdm bar on stderr, or None."""
    if not shown:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr)


def fly_all(scenarios: Sequence, controllers: dict, progress: bool = True) -> dict[str, list]:
    """{planner: [Flight per scenario]}; a progress bar over scenarios on stderr."""
    import rfppo

    flights: dict[str, list] = {name: [] for name in controllers}
    bar = progress_bar(len(scenarios), "scenarios", "scn", progress)
    for scenario in scenarios:
        for name, controller in controllers.items():
            flights[name].append(rfppo.simulate(scenario, controller))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return flights


def flight_rows(scenarios: Sequence, flights: dict[str, list]) -> dict[str, list[dict[str, Any]]]:
    """{planner: one row per flight}: index, seed, status and Flight.metrics() (what the Ray
    engine's workers return for the same flights)."""
    return {name: [{"index": k, "seed": s.seed, "status": f.status, **f.metrics()}
                   for k, (s, f) in enumerate(zip(scenarios, fl))] for name, fl in flights.items()}


def stats(values: list[float]) -> dict[str, float | None]:
    """Mean, median and std of the finite values (None each without any)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)
    if v.size == 0:
        return {"mean": None, "median": None, "std": None}
    return {"mean": float(v.mean()), "median": float(np.median(v)), "std": float(v.std())}


def aggregate(metrics: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean / median / std of every numeric metric over all flights (failed ones included), and
    the outcome counts."""
    out: dict[str, Any] = {k: stats([m.get(k) for m in metrics]) for k in METRIC_KEYS}
    n = max(len(metrics), 1)
    out["success_rate"] = sum(bool(m["reached_goal"]) for m in metrics) / n
    out["terrain_collisions"] = int(sum(bool(m["terrain_collision"]) for m in metrics))
    out["threat_collisions"] = int(sum(bool(m["threat_collision"]) for m in metrics))
    out["left_map"] = int(sum(bool(m.get("left_map")) for m in metrics))
    out["scenarios"] = len(metrics)
    return out

"""The scenarios rfppo-eval can fly besides Scenario.paper's seeds and the named suites: the
paper's Table I experiment as a set, and scenario files (Scenario.to_dict's JSON)."""

from __future__ import annotations

import os

import numpy as np

from rfppo import safe_io

SCENARIO_SETS = ("paper-table",)
PAPER_TABLE_SEED = 2_000_000  # start/goal pairs of the paper-table set: Scenario.paper seeds from here


def _mountain_entry(terrain, start: np.ndarray, goal: np.ndarray, samples: int = 400) -> float:
    """Distance (m) along the straight start->goal line where it enters the mountains: the first
    point whose ground is above the midpoint between the lowest and the highest ground on the line."""
    s = np.linspace(0.0, 1.0, samples)
    pts = start[None, :2] + s[:, None] * (goal[:2] - start[:2])[None, :]
    ground = np.asarray(terrain.height(pts[:, 0], pts[:, 1]), dtype=np.float64)
    level = 0.5 * (ground.min() + ground.max())
    k = int(np.argmax(ground >= level))
    return float(s[k] * np.linalg.norm(goal[:2] - start[:2]))


def paper_table_scenarios(terrain=None, count: int = 10, ahead_m: float = 5_000.0) -> list:
    """The paper's Table I experiment as a scenario set: ``count`` start/goal pairs across the
    mountains (those of ``Scenario.paper`` from seed 2 000 000, outside the training and test
    seeds), each with one sine-moving threat placed ``ahead_m`` beyond the point where the
    straight route enters the mountains, oscillating across the route while it drifts toward the
    aircraft. Deterministic."""
    import rfppo

    terrain = terrain or rfppo.Terrain.default()
    out = []
    for k in range(count):
        base = rfppo.Scenario.paper(PAPER_TABLE_SEED + k, terrain)
        start, goal = base.start, base.goal
        route = goal[:2] - start[:2]
        length = float(np.linalg.norm(route))
        direction = route / length
        along = min(_mountain_entry(terrain, start, goal) + ahead_m, length - 15_000.0)
        xy = start[:2] + direction * along
        ground = float(terrain.height(xy[0], xy[1]))
        r_obs = 2_000.0
        motion = rfppo.Motion.sine((-direction).tolist(), 2_500.0, 240.0, 8.0)
        threat = rfppo.Threat([xy[0], xy[1], ground + 500.0], [2 * r_obs] * 3, r_obs=r_obs, r_threat=r_obs,
                              motion=motion)
        out.append(rfppo.Scenario(terrain, start, goal, [threat], seed=PAPER_TABLE_SEED + k))
    return out


def load_scenario_file(path: str | os.PathLike, terrain) -> list:
    """A JSON list of scenarios (Scenario.to_dict each), or one scenario object."""
    import rfppo

    data, _ = safe_io.load_json(path, allow_nan=True)  # bounded; the scenarios check their numbers
    items = data if isinstance(data, list) else [data]
    if not items:
        raise ValueError(f"'{path}' holds no scenarios")
    scenarios = []
    for k, item in enumerate(items):
        if not isinstance(item, dict):
            raise ValueError(f"'{path}': scenario {k} is a {type(item).__name__}, not an object")
        try:
            scenarios.append(rfppo.Scenario.from_dict(item, terrain))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"'{path}': scenario {k}: {err}") from None
    return scenarios

"""``rfppo-eval --fly``: every flight's route flown by JSBSim (rfppo.jsbsim_judge.fly_route) and
the verdicts' statistics per planner."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from rfppo.evaluation.flying import progress_bar, stats

JUDGE_KEYS = ("cross_track_p95_m", "cross_track_max_m", "altitude_error_p95_m", "altitude_error_max_m",
              "min_height_above_terrain_m", "max_alpha_deg")


def judge_all(scenarios: Sequence, flights: dict[str, list], progress: bool = True,
              turbulence: str | None = None) -> dict[str, list]:
    """{planner: [JSBSim verdict per flight]} (rfppo.jsbsim_judge.fly_route) with the scenarios'
    aircraft model, in each scenario's steady wind and with JSBSim's `turbulence` (a severity);
    flights shorter than two steps get None."""
    from rfppo import jsbsim_judge

    out: dict[str, list] = {name: [] for name in flights}
    bar = progress_bar(len(scenarios) * len(flights), "JSBSim", "flight", progress)
    for name, fl in flights.items():
        for scenario, flight in zip(scenarios, fl):
            positions = np.asarray(flight.positions)
            wind = scenario.wind
            out[name].append(jsbsim_judge.fly_route(positions, scenario.aircraft, scenario.terrain,
                                                    wind_en_m_s=(wind["east_m_s"], wind["north_m_s"]),
                                                    turbulence=turbulence, seed=scenario.seed)
                             if len(positions) >= 2 else None)
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    return out


def judge_aggregate(verdicts: list) -> dict[str, Any]:
    flown = [v for v in verdicts if v is not None]
    out: dict[str, Any] = {k: stats([v[k] for v in flown]) for k in JUDGE_KEYS}
    for k in JUDGE_KEYS:
        values = [v[k] for v in flown if v[k] is not None]
        out[k]["max"] = max(values) if values else None
    out["min_height_above_terrain_m"]["min"] = min((v["min_height_above_terrain_m"] for v in flown
                                                    if v["min_height_above_terrain_m"] is not None), default=None)
    out["flyable_frac"] = sum(v["flyable"] for v in flown) / max(len(flown), 1)
    out["stall_flights"] = sum(v["stall_s"] > 0 for v in flown)
    out["overspeed_flights"] = sum(v["overspeed_s"] > 0 for v in flown)
    out["terrain_contact_flights"] = sum((v["min_height_above_terrain_m"] or 1.0) <= 0 for v in flown)
    out["flights"] = len(flown)
    return out

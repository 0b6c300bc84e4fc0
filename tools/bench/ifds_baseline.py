"""The IFDS baseline (rho = 0.6, sigma = 0.8, theta = 1.1) on N seeds of Scenario.paper on
the default map: Table I metrics and the rest, as JSON (per-scenario and aggregate).

    python tools/bench/ifds_baseline.py [--seeds 20] [--beta 1.0]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import rfppo


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--beta", type=float, default=1.0)
    args = parser.parse_args()
    terrain = rfppo.Terrain.default()
    controller = rfppo.IFDSController(beta=args.beta)  # the paper's rho, sigma, theta
    rows = []
    t0 = time.perf_counter()
    for seed in range(args.seeds):
        flight = rfppo.simulate(rfppo.Scenario.paper(seed, terrain), controller)
        rows.append({"seed": seed, "status": flight.status, **flight.metrics()})
    wall = time.perf_counter() - t0
    keys = ["path_length_km", "max_climb_deg", "smoothness", "clearance_in_band_frac", "min_clearance_m",
            "min_threat_distance_m", "decision_ms_median", "decision_ms_p99", "steps"]
    agg = {k: {"mean": float(np.mean([r[k] for r in rows])), "median": float(np.median([r[k] for r in rows])),
               "std": float(np.std([r[k] for r in rows]))} for k in keys}
    agg["success_rate"] = float(np.mean([r["reached_goal"] for r in rows]))
    agg["terrain_collisions"] = int(sum(r["terrain_collision"] for r in rows))
    agg["threat_collisions"] = int(sum(r["threat_collision"] for r in rows))
    print(json.dumps({"benchmark": "ifds_baseline_paper_scenarios", "controller": repr(controller),
                      "seeds": args.seeds, "wall_time_s": wall, "aggregate": agg, "scenarios": rows}, indent=2))


if __name__ == "__main__":
    main()

"""The shipped policy against the IFDS baseline, flown in the same run through rfppo-eval's code
(the policy behind the look-ahead safety filter, as PolicyController flies it; the bare policy and
IFDS behind the same filter are flown and reported too, not checked):
on the 100 test seeds (issue 6: goal >= 95 %, median path length and smoothness no worse than
IFDS) and on the paper-table set (issue 7: no collision, shorter mean path, lower smoothness,
lower maximum climb angle). Prints one JSON object with the ratios to IFDS.

    python tools/bench/policy_vs_ifds.py [--policy PATH] [--seeds 100]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import rfppo
from rfppo import evaluation


def fly(scenarios, controllers) -> dict:
    flights = evaluation.fly_all(scenarios, controllers, progress=False)
    return {name: evaluation.aggregate([f.metrics() for f in fl]) for name, fl in flights.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default=None, help="checkpoint (default: the shipped policy)")
    parser.add_argument("--seeds", type=int, default=100)
    args = parser.parse_args()
    terrain = rfppo.Terrain.default()
    controllers = evaluation.make_controllers(["rfppo", "rfppo-unfiltered", "ifds", "ifds-filtered"], args.policy)
    t0 = time.perf_counter()
    test = fly([rfppo.Scenario.paper(1_000_000 + k, terrain) for k in range(args.seeds)], controllers)
    table = fly(evaluation.paper_table_scenarios(terrain), controllers)
    r, i = test["rfppo"], test["ifds"]
    tr, ti = table["rfppo"], table["ifds"]
    checks_test = {"success_rate_ge_0.95": r["success_rate"] >= 0.95,
                   "median_path_no_worse": r["path_length_km"]["median"] <= i["path_length_km"]["median"],
                   "median_smoothness_no_worse": r["smoothness"]["median"] <= i["smoothness"]["median"],
                   "no_terrain_or_threat_collision": r["terrain_collisions"] + r["threat_collisions"] == 0}
    checks_table = {"no_collision": tr["terrain_collisions"] + tr["threat_collisions"] == 0,
                    "shorter_mean_path": tr["path_length_km"]["mean"] < ti["path_length_km"]["mean"],
                    "lower_mean_smoothness": tr["smoothness"]["mean"] < ti["smoothness"]["mean"],
                    "lower_mean_max_climb": round(tr["max_climb_deg"]["mean"], 2) < round(ti["max_climb_deg"]["mean"], 2)}
    print(json.dumps({
        "benchmark": "policy_vs_ifds", "policy": controllers["rfppo"].source, "wall_time_s": time.perf_counter() - t0,
        "test_seeds": {"first": 1_000_000, "count": args.seeds, **test,
                       "ratio_median_path": r["path_length_km"]["median"] / i["path_length_km"]["median"],
                       "ratio_median_smoothness": r["smoothness"]["median"] / i["smoothness"]["median"],
                       "checks": checks_test},
        "paper_table": {**table,
                        "ratio_mean_path": tr["path_length_km"]["mean"] / ti["path_length_km"]["mean"],
                        "ratio_mean_smoothness": tr["smoothness"]["mean"] / ti["smoothness"]["mean"],
                        "ratio_mean_max_climb": tr["max_climb_deg"]["mean"] / ti["max_climb_deg"]["mean"],
                        "checks": checks_table},
        "meets_targets": all(checks_test.values()) and all(checks_table.values()),
        "machine": {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                    "rfppo": rfppo.__version__}}, indent=2))


if __name__ == "__main__":
    main()

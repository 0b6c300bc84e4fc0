"""Decision time per step through the Python API: the RFPPO policy controller (observation built
by the env's C++ code, numpy forward of the actor; with its look-ahead safety filter, as shipped,
and without) beside the IFDS controller, both asked every step by ``rfppo.simulate`` (IFDS also
in its all-C++ loop), on the same scenarios. Prints JSON.

    python tools/bench/bench_decision.py [--scenarios 10] [--policy PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform

import numpy as np

import rfppo


class PythonIFDS:
    """The IFDS baseline asked through the per-step Python controller path (not the C++ loop)."""

    def __init__(self):
        self.action = rfppo.IFDSController().action

    def act(self, state):
        return self.action


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=10)
    parser.add_argument("--policy", default=None, help="checkpoint (default: the shipped policy)")
    args = parser.parse_args()
    terrain = rfppo.Terrain.default()
    scenarios = [rfppo.Scenario.paper(1_000_000 + k, terrain) for k in range(args.scenarios)]
    controllers = {"rfppo": rfppo.PolicyController.load(args.policy),
                   "rfppo_unfiltered": rfppo.PolicyController.load(args.policy, safety_filter=False),
                   "ifds_python": PythonIFDS(),
                   "ifds_native_loop": rfppo.IFDSController()}
    out = {}
    for name, c in controllers.items():
        times = np.concatenate([rfppo.simulate(s, c).decision_times for s in scenarios]) * 1e3
        out[name] = {"steps": int(times.size), "median_ms": float(np.median(times)),
                     "p90_ms": float(np.percentile(times, 90)), "p99_ms": float(np.percentile(times, 99)),
                     "max_ms": float(times.max())}
    print(json.dumps({"benchmark": "decision_time_per_step", "scenarios": args.scenarios, "controllers": out,
                      "ratio_rfppo_vs_ifds_python": out["rfppo"]["median_ms"] / out["ifds_python"]["median_ms"],
                      "targets": {"rfppo_median_ms_max": 0.1, "paper_ms": 25.0},
                      "meets_targets": bool(out["rfppo"]["median_ms"] <= 0.1),
                      "machine": {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                                  "rfppo": rfppo.__version__}}, indent=2))


if __name__ == "__main__":
    main()

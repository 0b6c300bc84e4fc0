"""Decision time per step: the RFPPO policy in its C++ closed loop (what rfppo.simulate and
rfppo-plan --planner rfppo run; with its look-ahead safety filter, as shipped, and without), the
same policy asked step by step through the Python controller API, the C++ policy step alone
(observation, normalisation, actor, action map; the issue-18 target: median <= 10 us), and the
IFDS controller (Python API and its all-C++ loop), on the same scenarios. Prints JSON.

    python tools/bench/bench_decision.py [--scenarios 10] [--policy PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform

import numpy as np

import rfppo
import rfppo.policy_file


class PythonIFDS:
    """The IFDS baseline asked through the per-step Python controller path (not the C++ loop)."""

    def __init__(self):
        self.action = rfppo.IFDSController().action

    def act(self, state):
        return self.action


class PythonLoopPolicy(rfppo.PolicyController):
    """The policy asked through the per-step Python controller path (act overridden, so simulate
    does not take the C++ loop): what a Python controller costs."""

    def act(self, state):
        return self.pilot.act(state.simulator)


def policy_step_us(controller, scenarios) -> list[float]:
    """The C++ policy step alone, timed in C++ at 5 points along each flight."""
    out = []
    for s in scenarios:
        sim = rfppo._core.FlightSimulator(s.native, None)
        controller.pilot.reset()
        for k in range(250):
            if sim.done:
                break
            if k % 50 == 0:
                out.append(rfppo._core.time_policy_step(controller.pilot, sim, 11, 500) * 1e6)
            sim.step(*controller.pilot.act(sim), 0.0)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=10)
    parser.add_argument("--policy", default=None, help="checkpoint (default: the shipped policy)")
    args = parser.parse_args()
    terrain = rfppo.Terrain.default()
    scenarios = [rfppo.Scenario.paper(1_000_000 + k, terrain) for k in range(args.scenarios)]
    policy = rfppo.policy_file.load_policy(args.policy or rfppo.policy.shipped_policy_path())
    controllers = {"rfppo": rfppo.PolicyController(policy),
                   "rfppo_unfiltered": rfppo.PolicyController(policy, safety_filter=False),
                   "rfppo_python_api": PythonLoopPolicy(policy),
                   "ifds_python": PythonIFDS(),
                   "ifds_native_loop": rfppo.IFDSController()}
    out = {}
    for name, c in controllers.items():
        times = np.concatenate([rfppo.simulate(s, c).decision_times for s in scenarios]) * 1e3
        out[name] = {"steps": int(times.size), "median_ms": float(np.median(times)),
                     "p90_ms": float(np.percentile(times, 90)), "p99_ms": float(np.percentile(times, 99)),
                     "max_ms": float(times.max())}
    step = policy_step_us(controllers["rfppo_unfiltered"], scenarios)
    out["cpp_policy_step"] = {"samples": len(step), "median_us": float(np.median(step)), "max_us": float(np.max(step))}
    print(json.dumps({"benchmark": "decision_time_per_step", "scenarios": args.scenarios, "controllers": out,
                      "ratio_rfppo_vs_ifds_python": out["rfppo"]["median_ms"] / out["ifds_python"]["median_ms"],
                      "ratio_cpp_policy_step_vs_python_api": out["cpp_policy_step"]["median_us"] / 1e3
                      / out["rfppo_python_api"]["median_ms"],
                      "targets": {"rfppo_median_ms_max": 0.1, "cpp_policy_step_median_us_max": 10.0, "paper_ms": 25.0},
                      "meets_targets": bool(out["rfppo"]["median_ms"] <= 0.1 and out["cpp_policy_step"]["median_us"] <= 10),
                      "machine": {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                                  "rfppo": rfppo.__version__}}, indent=2))


if __name__ == "__main__":
    main()

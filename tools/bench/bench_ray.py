"""The Ray engine against one process: the same scenarios (Scenario.paper test seeds on the
bundled map) flown by the same planners, once by evaluation.fly_all in this process and once by
distributed.fly_rows on a local Ray instance with 1 CPU and with all CPUs, each time cold (the
workers import rfppo and load the terrain and controllers) and warm (the same scenarios again).
Prints one JSON object: wall times, the speed-ups, the overhead Ray adds per scenario,

    overhead = (T_ray(1 CPU, warm) - T_one_process) / T_one_process

and the fixed overhead apart (start-up + the cold run's extra over the warm one), and whether the
flights were the same. Warm times are the best of --repeats runs (this VM's run-to-run noise is
±20 %); the one-process time likewise, after a first run that warms the process up.

    python tools/bench/bench_ray.py [--scenarios 400] [--planners rfppo-unfiltered,ifds]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import rfppo
from rfppo import distributed, evaluation, suites


def ray_run(scenarios, planners, cpus: int, repeats: int) -> dict:
    """Start-up, a cold run (workers import rfppo, load the terrain and the controllers), then the
    same scenarios again on the warm workers, best of `repeats`."""
    t0 = time.perf_counter()
    distributed.connect("local", num_cpus=cpus)
    out = {"startup_s": time.perf_counter() - t0}
    try:
        t0 = time.perf_counter()
        rows, info = distributed.fly_rows(scenarios, planners, progress=False)
        out.update(cold_s=time.perf_counter() - t0, rows=rows, batches=info["batches"])
        warm = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            warm_rows, _ = distributed.fly_rows(scenarios, planners, progress=False)
            warm.append(time.perf_counter() - t0)
        out.update(warm_s=min(warm), warm_rows=warm_rows)
    finally:
        distributed.shutdown()
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=400)
    parser.add_argument("--planners", default="rfppo-unfiltered,ifds")
    parser.add_argument("--repeats", type=int, default=3, help="warm runs of each engine; the best counts")
    args = parser.parse_args()
    planners = args.planners.split(",")
    terrain = rfppo.Terrain.default()
    scenarios = [rfppo.Scenario.paper(1_000_000 + k, terrain) for k in range(args.scenarios)]
    controllers = evaluation.make_controllers(planners)
    times = []
    for _ in range(args.repeats + 1):  # the first run warms this process up (as the cold Ray run does)
        t0 = time.perf_counter()
        local = evaluation.flight_rows(scenarios, evaluation.fly_all(scenarios, controllers, progress=False))
        times.append(time.perf_counter() - t0)
    t_local = min(times[1:])
    cpus = os.cpu_count() or 1
    one, all_cpus = ray_run(scenarios, planners, 1, args.repeats), ray_run(scenarios, planners, cpus, args.repeats)
    same = all(suites.same_flights(local[p], r[k][p]) == [] for p in planners for r in (one, all_cpus)
               for k in ("rows", "warm_rows"))
    overhead = (one["warm_s"] - t_local) / t_local  # per scenario, once the workers are warm
    fixed = one["startup_s"] + one["cold_s"] - one["warm_s"]  # start-up and the workers' first load
    print(json.dumps({
        "benchmark": "ray_engine", "scenarios": args.scenarios, "planners": planners,
        "one_process_s": round(t_local, 2), "one_process_first_run_s": round(times[0], 2),
        "ray_1cpu": {k: round(v, 2) for k, v in one.items() if k.endswith("_s")} | {"batches": one["batches"]},
        f"ray_{cpus}cpu": {k: round(v, 2) for k, v in all_cpus.items() if k.endswith("_s")} | {"batches": all_cpus["batches"]},
        "speedup_warm_vs_one_process": round(t_local / all_cpus["warm_s"], 2),
        "speedup_cold_vs_one_process": round(t_local / all_cpus["cold_s"], 2),
        "overhead_per_scenario_frac": round(overhead, 3), "overhead_target_met": overhead <= 0.10,
        "overhead_per_scenario_ms": round(1e3 * (one["warm_s"] - t_local) / args.scenarios, 2),
        "fixed_overhead_s": round(fixed, 2),
        "same_flights": same,
        "machine": {"cpu": evaluation.machine()["cpu"], "cores": cpus, "python": platform.python_version()},
        "rfppo": rfppo.__version__,
    }, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

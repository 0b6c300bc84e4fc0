"""The Ray engine against one process: the same scenarios (Scenario.paper test seeds on the
bundled map) flown by the same planners, once by evaluation.fly_all in this process and once by
distributed.fly_rows on a local Ray instance with 1 CPU and with all CPUs. Prints one JSON
object: wall times, the speed-up, and the overhead Ray adds per scenario,

    overhead = (T_ray(1 CPU) - T_one_process) / T_one_process

(Ray's start-up reported apart), and whether the flights were the same.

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


def ray_run(scenarios, planners, cpus: int) -> tuple[dict, dict, float, float]:
    t0 = time.perf_counter()
    distributed.connect("local", num_cpus=cpus)
    startup = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        rows, info = distributed.fly_rows(scenarios, planners, progress=False)
        wall = time.perf_counter() - t0
    finally:
        distributed.shutdown()
    return rows, info, wall, startup


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=400)
    parser.add_argument("--planners", default="rfppo-unfiltered,ifds")
    args = parser.parse_args()
    planners = args.planners.split(",")
    terrain = rfppo.Terrain.default()
    scenarios = [rfppo.Scenario.paper(1_000_000 + k, terrain) for k in range(args.scenarios)]
    controllers = evaluation.make_controllers(planners)
    t0 = time.perf_counter()
    local = evaluation.flight_rows(scenarios, evaluation.fly_all(scenarios, controllers, progress=False))
    t_local = time.perf_counter() - t0
    cpus = os.cpu_count() or 1
    rows1, info1, t_ray1, start1 = ray_run(scenarios, planners, 1)
    rowsn, infon, t_rayn, startn = ray_run(scenarios, planners, cpus)
    same = all(suites.same_flights(local[p], rows1[p]) == [] and suites.same_flights(local[p], rowsn[p]) == []
               for p in planners)
    overhead = (t_ray1 - t_local) / t_local
    print(json.dumps({
        "benchmark": "ray_engine", "scenarios": args.scenarios, "planners": planners,
        "one_process_s": round(t_local, 2),
        "ray_1cpu_s": round(t_ray1, 2), "ray_1cpu_startup_s": round(start1, 2), "ray_1cpu_batches": info1["batches"],
        f"ray_{cpus}cpu_s": round(t_rayn, 2), f"ray_{cpus}cpu_startup_s": round(startn, 2),
        f"ray_{cpus}cpu_batches": infon["batches"],
        "speedup_vs_one_process": round(t_local / t_rayn, 2),
        "overhead_per_scenario_frac": round(overhead, 3), "overhead_target_met": overhead <= 0.10,
        "overhead_per_scenario_ms": round(1e3 * (t_ray1 - t_local) / args.scenarios, 2),
        "same_flights": same,
        "machine": {"cpu": evaluation.machine()["cpu"], "cores": cpus, "python": platform.python_version()},
        "rfppo": rfppo.__version__,
    }, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

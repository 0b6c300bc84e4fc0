"""MD-RRT* benchmarks, measured in one run against OMPL's own InformedRRTstar on the same
problems (positions only, straight-line edges, the same exact clearance checks):

- 100 km routes (Scenario.paper start/goal) on the bundled map: time to the first feasible
  path, and the path after equal time (length, terrain-following deviation);
- key-point reachability queries from states along IFDS flights (Alg 2);
- 500 km routes across the Tian Shan (rfppo/data/suites/tianshan_gebco2023_15s.tif, GEBCO 2023 15").

Prints one JSON object.  python tools/bench/bench_planner.py [--seeds 10] [--time 1.0]
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import time

import numpy as np

import rfppo
from rfppo import _core

HERE = pathlib.Path(__file__).resolve().parent


def path_stats(terrain, positions, band=(450.0, 550.0)):
    if len(positions) < 2:
        return {"length_km": None, "tf_deviation_m": None}
    seg = np.diff(positions, axis=0)
    # Resample every 150 m to measure the clearance-band deviation along the path.
    pts = []
    for a, d in zip(positions[:-1], seg):
        n = max(1, int(np.ceil(np.linalg.norm(d[:2]) / 150.0)))
        pts.append(a + d * (np.arange(n)[:, None] / n))
    pts = np.vstack(pts + [positions[-1:]])
    h = pts[:, 2] - terrain.height(pts[:, 0], pts[:, 1])
    dev = np.maximum(band[0] - h, 0) + np.maximum(h - band[1], 0)
    return {"length_km": float(np.linalg.norm(seg, axis=1).sum() / 1e3), "tf_deviation_m": float(dev.mean())}


def median(values):
    v = [x for x in values if x is not None]
    return float(np.median(v)) if v else None


def route_benchmark(terrain, pairs, time_limit, label, params=None):
    ours_first, ompl_first, ours_runs, ompl_runs = [], [], [], []
    for k, (start, goal) in enumerate(pairs):
        planner = rfppo.MdRrtStar(terrain, **{**(params or {}), "seed": k + 1})
        first = planner.plan(start, goal, time_limit=max(time_limit, 5.0), stop_at_first=True)
        ours_first.append(first.stats["first_solution_time_s"])
        full = planner.plan(start, goal, time_limit=time_limit)
        ours_runs.append({"found": full.found, **path_stats(terrain, full.positions)})
        peer = _core.ompl_informed_rrtstar(terrain.native, start, goal, 100.0, 1500.0, 3000.0, time_limit)
        ompl_first.append(peer["first_solution_time_s"])
        ompl_runs.append({"found": peer["found"], **path_stats(terrain, peer["positions"])})
    def agg(runs, key):
        return median([r[key] for r in runs if r["found"]])

    def spread(runs):  # 90th / 10th percentile of the path lengths across seeds
        v = [r["length_km"] for r in runs if r["found"]]
        return float(np.percentile(v, 90) / np.percentile(v, 10)) if v else None
    return {
        "routes": len(pairs),
        "mdrrt_first_solution_ms_median": 1e3 * median(ours_first),
        "ompl_informed_rrtstar_first_solution_ms_median": None if median(ompl_first) is None else 1e3 * median(ompl_first),
        f"after_{time_limit:g}_s": {
            "mdrrt": {"found": sum(r["found"] for r in ours_runs), "length_km_median": agg(ours_runs, "length_km"),
                      "length_p90_over_p10": spread(ours_runs),
                      "tf_deviation_m_median": agg(ours_runs, "tf_deviation_m")},
            "ompl_informed_rrtstar": {"found": sum(r["found"] for r in ompl_runs),
                                      "length_km_median": agg(ompl_runs, "length_km"),
                                      "length_p90_over_p10": spread(ompl_runs),
                                      "tf_deviation_m_median": agg(ompl_runs, "tf_deviation_m")},
        },
        "note": f"{label}: OMPL's paths are straight lines between states, not flyable by the aircraft model; "
                "ours are flown step by step within the turn, climb and climb-rate limits",
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--time", type=float, default=1.0)
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="an MD-RRT* setting for the route benchmarks (repeatable), e.g. tf_weight=0.02")
    args = parser.parse_args()
    pyrenees = rfppo.Terrain.default()
    pairs = [(s.start, s.goal) for s in (rfppo.Scenario.paper(k, pyrenees) for k in range(args.seeds))]
    params = {}
    for item in args.param:
        name, _, value = item.partition("=")
        params[name] = json.loads(value)
    result = {"benchmark": "md_rrt_star", "params": params,
              "route_100km": route_benchmark(pyrenees, pairs, args.time, "100 km", params)}

    # Key-point queries from states along IFDS flights.
    times, answers = [], []
    for k in range(args.seeds):
        s = rfppo.Scenario.paper(k, pyrenees)
        f = rfppo.simulate(s, rfppo.IFDSController())
        planner = rfppo.MdRrtStar(pyrenees, s.aircraft, seed=1)
        for i in range(50, len(f.times), 150):
            t0 = time.perf_counter()
            ok, _ = planner.reachable((f.positions[i], f.track_angles[i], f.climb_angles[i]), s.goal, s.threats,
                                      time=f.times[i], max_iterations=5000, time_limit=0.5)
            times.append(time.perf_counter() - t0)
            answers.append(ok)
    result["key_point_query"] = {"queries": len(times), "ms_median": 1e3 * float(np.median(times)),
                                 "ms_p90": 1e3 * float(np.percentile(times, 90)), "reachable_fraction": float(np.mean(answers))}

    # 500 km across the Tian Shan.
    tianshan = rfppo.Terrain.load(rfppo.suites.DATA_DIR / "tianshan_gebco2023_15s.tif")
    rng = np.random.default_rng(0)
    long_pairs = []
    for _ in range(max(3, args.seeds // 2)):
        lat0, lat1 = rng.uniform(41.3, 42.7, 2)
        a, b = tianshan.to_xy([73.62, 79.80], [lat0, lat1])
        start = np.array([a[0], b[0], 0.0])
        goal = np.array([a[1], b[1], 0.0])
        start[2] = tianshan.height(start[0], start[1]) + 500.0
        goal[2] = tianshan.height(goal[0], goal[1]) + 500.0
        long_pairs.append((start, goal))
    dist = [float(np.linalg.norm((g - s)[:2]) / 1e3) for s, g in long_pairs]
    long = route_benchmark(tianshan, long_pairs, 2.0, "500 km", params)
    long["route_km"] = dist
    result["route_500km_tianshan"] = long
    result["targets"] = {"first_solution_100km_ms": 50, "key_point_ms": 20, "first_solution_500km_ms": 1000}
    result["meets_targets"] = bool(result["route_100km"]["mdrrt_first_solution_ms_median"] <= 50
                                   and result["key_point_query"]["ms_median"] <= 20
                                   and long["mdrrt_first_solution_ms_median"] <= 1000)
    result["machine"] = {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                         "python": platform.python_version(), "rfppo": rfppo.__version__}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()

"""Flyability of rfppo's routes for a real aircraft: every route flown by JSBSim's model of the
preset's aircraft (rfppo/jsbsim_judge.py), within 200 m cross-track, 100 m altitude, no stall,
no overspeed, no contact with the real terrain. Prints one JSON object.

- the shipped policy of the preset on the test seeds (with and without the safety filter),
- IFDS (the paper's parameters) flown by the same aircraft on the same seeds,
- rfppo-plan --aircraft PRESET (MD-RRT*) routes between the same starts and goals,
- for contrast: the paper-preset policy's routes (25 deg climbs, 45 deg banks) given to the same model.

    python tools/bench/bench_flyability.py [--aircraft large-transport] [--flights 20] [--routes 10]
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

import rfppo
from rfppo import jsbsim_judge


def judged(name, routes, aircraft, terrain):
    verdicts = [jsbsim_judge.fly_route(r, aircraft, terrain) for r in routes]
    return {"routes": len(verdicts), "flyable": int(sum(v["flyable"] for v in verdicts)),
            "flyable_frac": float(np.mean([v["flyable"] for v in verdicts])),
            "cross_track_max_m": {"median": float(np.median([v["cross_track_max_m"] for v in verdicts])),
                                  "max": float(max(v["cross_track_max_m"] for v in verdicts))},
            "altitude_error_max_m": {"median": float(np.median([v["altitude_error_max_m"] for v in verdicts])),
                                     "max": float(max(v["altitude_error_max_m"] for v in verdicts))},
            "min_height_above_terrain_m": float(min(v["min_height_above_terrain_m"] for v in verdicts)),
            "stalls": int(sum(v["stall_s"] > 0 for v in verdicts)),
            "overspeeds": int(sum(v["overspeed_s"] > 0 for v in verdicts)), "planner": name}


def plan_routes(terrain, aircraft_name, seeds, time_limit):
    plan = os.path.join(os.path.dirname(sys.executable), "rfppo-plan")
    routes, found = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for k, seed in enumerate(seeds):
            s = rfppo.Scenario.paper(seed, terrain)
            a, b = terrain.to_lonlat(*s.start[:2]), terrain.to_lonlat(*s.goal[:2])
            out = os.path.join(tmp, f"route{k}")
            p = subprocess.run([plan, terrain.sources[0], "--start", f"{a[0]},{a[1]},500", "--goal",
                                f"{b[0]},{b[1]},500", "--agl", "--aircraft", aircraft_name, "--time-limit",
                                str(time_limit), "--seed", str(k + 1), "--out", out, "--format", "csv"],
                               capture_output=True, text=True)
            found += p.returncode == 0
            with open(out + ".csv") as fh:
                rows = list(csv.DictReader(fh))
            routes.append(np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows]))
    return routes, found


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--aircraft", default="large-transport", choices=list(jsbsim_judge.JSBSIM_MODELS))
    parser.add_argument("--flights", type=int, default=20)
    parser.add_argument("--routes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1_000_000)
    parser.add_argument("--plan-time-limit", type=float, default=5.0)
    args = parser.parse_args()
    terrain = rfppo.Terrain.default()
    aircraft = rfppo.Aircraft.preset(args.aircraft)
    seeds = list(range(args.seed, args.seed + args.flights))
    scenarios = [rfppo.Scenario.paper(s, terrain, aircraft=args.aircraft) for s in seeds]
    t0 = time.perf_counter()
    out = {"benchmark": "flyability", "aircraft": args.aircraft, "jsbsim_model": jsbsim_judge.JSBSIM_MODELS[args.aircraft],
           "seeds": [seeds[0], seeds[-1]], "results": {}}
    controllers = {"rfppo": rfppo.PolicyController.load(aircraft=args.aircraft),
                   "rfppo-unfiltered": rfppo.PolicyController.load(aircraft=args.aircraft, safety_filter=False),
                   "ifds": rfppo.IFDSController()}
    for name, controller in controllers.items():
        flights = [rfppo.simulate(s, controller) for s in scenarios]
        result = judged(name, [np.asarray(f.positions) for f in flights], aircraft, terrain)
        result["reached_goal"] = int(sum(f.status == "reached_goal" for f in flights))
        result["collisions"] = int(sum(f.status in ("terrain_collision", "threat_collision") for f in flights))
        out["results"][name] = result
    paper = rfppo.PolicyController.load()
    paper_routes = [np.asarray(rfppo.simulate(rfppo.Scenario.paper(s, terrain), paper).positions) for s in seeds[:5]]
    out["results"]["paper-policy-routes"] = judged("rfppo (paper preset)", paper_routes, aircraft, terrain)
    routes, found = plan_routes(terrain, args.aircraft, seeds[:args.routes], args.plan_time_limit)
    out["results"]["rfppo-plan"] = {**judged("rfppo-plan (MD-RRT*)", routes, aircraft, terrain), "found": found,
                                    "time_limit_s": args.plan_time_limit}
    out["wall_time_s"] = time.perf_counter() - t0
    out["machine"] = {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                      "python": platform.python_version(), "rfppo": rfppo.__version__}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

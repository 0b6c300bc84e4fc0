"""Robustness (issue 34; docs/model.md 1.4, 4.4, 5.2): every planner on the same routes of the
named suites, in still air on the true DEM, then under each perturbation alone and all together
(rfppo.robustness), judged on the true ground. Prints one JSON object and a markdown table: to
the goal, terrain contacts with the true ground, the lowest true clearance, in band (true) and
its ratio to the still-air figure, what each perturbation costs.

    python tools/bench/bench_robustness.py [--suites pyrenees,maritime-alps,atacama-coast]
        [--aircraft paper] [--routes 100] [--planners rfppo,ifds]
        [--perturbations "wind=15;gusts=moderate,wind=15;dem=coarse:3;nav=gnss;wind=15,dem=coarse:3,nav=gnss"]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np

import rfppo
from rfppo import evaluation, robustness

DEFAULT_PERTURBATIONS = "wind=15;wind=15,gusts=moderate;dem=coarse:3;dem=noise:16:2000;nav=gnss;wind=15,dem=coarse:3,nav=gnss"


def suite_name(base: str, aircraft: str) -> str:
    return base if aircraft == "paper" else f"{base}-{aircraft}"


def summarise(flights: list) -> dict:
    m = [f.metrics() for f in flights]
    return {"routes": len(m), "to_goal": float(np.mean([x["reached_goal"] for x in m])),
            "terrain_contacts": int(sum(x["terrain_collision"] for x in m)),
            "threat_hits": int(sum(x["threat_collision"] for x in m)),
            "lowest_clearance_m": float(min(x["min_clearance_m"] for x in m)),
            "in_band": float(np.mean([x["clearance_in_band_frac"] for x in m])),
            "agl_median_m": float(np.median([x["agl_median_m"] for x in m])),
            "exposure": float(np.mean([x["exposure_frac"] for x in m])),
            "filter_steps": float(np.mean([x["safety_filter_steps"] / max(x["steps"], 1) for x in m]))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suites", default="pyrenees,maritime-alps,atacama-coast")
    ap.add_argument("--aircraft", default="paper")
    ap.add_argument("--routes", type=int, default=100)
    ap.add_argument("--planners", default="rfppo,ifds")
    ap.add_argument("--perturbations", default=DEFAULT_PERTURBATIONS, help="';'-separated perturbation specs")
    args = ap.parse_args(argv)
    planners = args.planners.split(",")
    specs = [{}] + [robustness.parse_perturbation(p) for p in args.perturbations.split(";") if p.strip()]
    controllers = evaluation.make_controllers(planners, None, 1.0, None if args.aircraft == "paper" else args.aircraft)
    out = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version()},
           "aircraft": args.aircraft, "routes": args.routes, "rows": []}
    t0 = time.perf_counter()
    for base in args.suites.split(","):
        suite = rfppo.suites.load_suite(suite_name(base, args.aircraft))
        terrain = suite.terrain()
        scenarios = suite.scenarios(terrain)[: args.routes]
        still = {}
        for spec in specs:
            label = robustness.describe(spec)
            runs = [robustness.perturbed(s, spec) for s in scenarios]
            flights = evaluation.fly_all(runs, controllers, progress=False)
            for name in planners:
                row = {"suite": suite.name, "perturbation": label, "planner": name, **summarise(flights[name])}
                if not spec:
                    still[name] = row["in_band"]
                row["in_band_vs_still"] = row["in_band"] / still[name] if still.get(name) else None
                out["rows"].append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    out["seconds"] = time.perf_counter() - t0
    print(json.dumps(out, indent=1))
    print("\n| suite | perturbation | planner | to the goal | terrain contacts | lowest true clearance | in band (true) | vs still air | exposure | filter steps |",
          file=sys.stderr)
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |", file=sys.stderr)
    for r in out["rows"]:
        ratio = "–" if r["in_band_vs_still"] is None else f"{r['in_band_vs_still']:.2f}"
        print(f"| {r['suite']} | {r['perturbation']} | {r['planner']} | {100 * r['to_goal']:.0f} % | {r['terrain_contacts']} "
              f"| {r['lowest_clearance_m']:.0f} m | {100 * r['in_band']:.1f} % | {ratio} | {r['exposure']:.2f} | {100 * r['filter_steps']:.1f} % |",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

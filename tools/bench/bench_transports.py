"""Terrain following for the transports (issue 30): for one aircraft class, its policy behind the
safety filter (the flown system) and bare, and IFDS bare and behind the filter, on the class's
versions of the 100 km suites (the bundled map and the two unseen coastal tiles, the class's
air-defence sites); every planner on the same routes in the same run. Prints one JSON object:

- to the goal, terrain and threat collisions, left the map (the filter's and the bare figures);
- in band, and the achievable bound along each flown track and along the straight line (the
  slope-limited lowest profile under the class's own limits at each altitude, rfppo._core.
  lowest_profile), the ratio of the two; height above ground median / p90, and the same of the lowest
  profile along each flown track keeping the band's floor (the least height along that track of any
  vertical profile that never goes below the band);
- exposure, median path and smoothness against IFDS's;
- the limits as flown: every step's climb and dive angle against the preset's limit at its
  start altitude (as the model applies them), load factor (n = sqrt(n_z^2 + n_y^2): n_z = cos(gamma) + V dgamma/dt / g, n_y = V cos(gamma)
  dchi/dt / g; the preset's n_z limits are Eq 9's, in the pitch plane: n_z is checked against them,
  the total n reported beside), roll rate (bank from the turn rate, tan(bank) = V dchi/dt / g), and the lowest
  clearance against the preset's minimum; the share of steps the filter replaced;
- optionally (--jsbsim N) the first N routes of each planner flown by JSBSim's model of the class
  (rfppo.jsbsim_judge, as rfppo-eval --fly does): the flyable share.

    python tools/bench/bench_transports.py --aircraft medium-transport [--policy FILE] [--routes 100]
        [--suites pyrenees,maritime-alps,atacama-coast] [--planners rfppo,rfppo-unfiltered,ifds,ifds-filtered]
        [--jsbsim N] [--track-coast-steps K]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import rfppo
from rfppo import evaluation, suites

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_terrain_following import band_bound, lowest_profile_agl  # noqa: E402

GRAVITY = 9.80665
PLANNERS = ("rfppo", "rfppo-unfiltered", "ifds", "ifds-filtered")


def flown_limits(flight, aircraft) -> dict:
    """The worst step of the flight against the preset's limits (positive excess = beyond)."""
    p = np.asarray(flight.positions, dtype=np.float64)
    if len(p) < 3:
        return {"climb_excess_deg": 0.0, "dive_excess_deg": 0.0, "max_load_factor": 1.0, "min_load_factor": 1.0,
                "max_roll_rate_deg_s": 0.0}
    d = np.diff(p, axis=0)
    horizontal = np.linalg.norm(d[:, :2], axis=1)
    gamma = np.arctan2(d[:, 2], horizontal)
    chi = np.unwrap(np.asarray(flight.track_angles, dtype=np.float64))[: len(gamma)]  # the state's track (exact)
    dt = float(flight.scenario.dt)
    v = aircraft.cruise_speed
    start = p[:-1, 2]  # the model applies the limits of the step's start altitude (Eq 9, limitsAt)
    climb_limit = np.array([aircraft.climb_limit_deg(z) for z in start])
    dive_limit = np.array([aircraft.dive_limit_deg(z) for z in start])
    chi_rate = np.diff(chi) / dt
    gamma_rate = np.diff(gamma) / dt
    n_z = np.cos(gamma[1:]) + v * gamma_rate / GRAVITY
    n_y = v * np.cos(gamma[1:]) * chi_rate / GRAVITY
    bank = np.arctan(v * chi_rate / GRAVITY)
    roll = np.abs(np.diff(bank)) / dt if len(bank) > 1 else np.zeros(1)
    return {"climb_excess_deg": float(np.max(np.degrees(gamma) - climb_limit)),
            "dive_excess_deg": float(np.max(-np.degrees(gamma) - dive_limit)),
            "max_load_factor": float(np.max(n_z)), "min_load_factor": float(np.min(n_z)),
            "max_total_load_factor": float(np.max(np.hypot(n_z, n_y))),
            "max_roll_rate_deg_s": float(np.degrees(np.max(roll)))}


def planner_summary(terrain, flights: list, ifds: list | None) -> dict:
    metrics = [f.metrics() for f in flights]
    status = [f.status for f in flights]
    bounds = [band_bound(terrain, np.asarray(f.positions)[:, :2], f.scenario.aircraft, f.scenario.band) for f in flights]
    band = float(np.mean([m["clearance_in_band_frac"] for m in metrics]))
    # the height the flown track allows: the lowest profile along it keeping the band's floor
    floor_agl = [lowest_profile_agl(terrain, np.asarray(f.positions)[:, :2], f.scenario.aircraft, f.scenario.band[0])
                 for f in flights]
    floor_agl = [a for a in floor_agl if a.size]
    limits = [flown_limits(f, f.scenario.aircraft) for f in flights]
    paths = np.array([m["path_length_km"] for m in metrics])
    steps = sum(m["steps"] for m in metrics)
    out = {
        "to_goal": status.count("reached_goal") / len(flights),
        "terrain_collisions": status.count("terrain_collision"), "threat_collisions": status.count("threat_collision"),
        "left_map": status.count("left_map"), "step_limit": status.count("step_limit"),
        "in_band": band, "bound_in_band": float(np.mean(bounds)), "in_band_vs_bound": band / max(float(np.mean(bounds)), 1e-9),
        "agl_median_m": float(np.median([m["agl_median_m"] for m in metrics])),
        "agl_p90_m": float(np.median([m["agl_p90_m"] for m in metrics])),
        "bound_agl_median_m": float(np.median([np.median(a) for a in floor_agl])) if floor_agl else None,
        "bound_agl_p90_m": float(np.median([np.percentile(a, 90) for a in floor_agl])) if floor_agl else None,
        "exposure": float(np.mean([m["exposure_frac"] for m in metrics])),
        "path_median_km": float(np.median(paths)), "smoothness": float(np.mean([m["smoothness"] for m in metrics])),
        "filtered_step_share": sum(m["safety_filter_steps"] for m in metrics) / max(steps, 1),
        "lowest_clearance_m": float(min(m["min_clearance_m"] for m in metrics)),
        "worst": {key: float(max(x[key] for x in limits)) for key in limits[0] if key != "min_load_factor"},
    }
    out["worst"]["min_load_factor"] = float(min(x["min_load_factor"] for x in limits))
    if ifds is not None:  # over the routes both reached the goal on
        both = [k for k, (f, g) in enumerate(zip(flights, ifds)) if f.status == g.status == "reached_goal"]
        ifds_paths = np.array([ifds[k].metrics()["path_length_km"] for k in both])
        out["path_median_vs_ifds"] = float(np.median(paths[both] / ifds_paths)) if both else None
        out["routes_both_reached"] = len(both)
    return out


def judge(flights: list, count: int) -> dict:
    from rfppo import jsbsim_judge

    verdicts = [jsbsim_judge.fly_route(np.asarray(f.positions), f.scenario.aircraft, f.scenario.terrain)
                for f in flights[:count]]
    return {"routes": len(verdicts), "flyable": sum(bool(v["flyable"]) for v in verdicts) / max(len(verdicts), 1),
            "cross_track_max_m_worst": float(max(v["cross_track_max_m"] for v in verdicts)),
            "altitude_error_max_m_worst": float(max(v["altitude_error_max_m"] for v in verdicts))}


def must_show(aircraft: str, r: dict) -> dict:
    """Issue 30's criteria on one suite's results."""
    p, bare, ifds = r.get("rfppo"), r.get("rfppo-unfiltered"), r.get("ifds")
    out = {}
    if p:
        out["filter_to_goal_ge_98pct"] = p["to_goal"] >= 0.98
        out["filter_no_collisions"] = p["terrain_collisions"] == 0 and p["threat_collisions"] == 0
        out["in_band_ge_0.6_bound"] = p["in_band_vs_bound"] >= 0.6
        out["agl_median_le_650_p90_le_1000"] = p["agl_median_m"] <= 650.0 and p["agl_p90_m"] <= 1000.0
        preset = rfppo.Aircraft.preset(aircraft)
        w = p["worst"]
        out["limits_kept"] = {  # 0.01 deg / 0.01 g / 0.1 deg/s: the finite differences of the flown points
            "climb": w["climb_excess_deg"] <= 0.01, "dive": w["dive_excess_deg"] <= 0.01,
            "load_factor": preset.min_load_factor - 0.01 <= w["min_load_factor"] and
            w["max_load_factor"] <= preset.max_load_factor + 0.01,
            "roll_rate": w["max_roll_rate_deg_s"] <= preset.max_roll_rate_deg_s + 0.1,
            "min_clearance": p["lowest_clearance_m"] >= preset.min_clearance - 1e-6}
        if ifds:
            out["exposure_le_ifds"] = p["exposure"] <= ifds["exposure"]
            out["path_le_1.10_ifds"] = (p.get("path_median_vs_ifds") or 9.0) <= 1.10
            out["smoothness_le_ifds"] = p["smoothness"] <= ifds["smoothness"]
    if p and "jsbsim" in p:
        out["jsbsim_flyable_ge_95pct"] = p["jsbsim"]["flyable"] >= 0.95
    if "ifds-filtered" in r:
        out["ifds_filtered_no_terrain_collisions"] = r["ifds-filtered"]["terrain_collisions"] == 0
    if bare:
        out["bare_reported"] = True
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--aircraft", required=True, choices=("large-transport", "medium-transport"))
    parser.add_argument("--policy", help="policy file (default: the class's shipped one)")
    parser.add_argument("--routes", type=int, default=100)
    parser.add_argument("--from-route", type=int, default=0, metavar="K",
                        help="skip each suite's first K routes (routes K .. K + ROUTES - 1): to report routes "
                             "that were never looked at while a recipe was chosen")
    parser.add_argument("--suites", default="pyrenees,maritime-alps,atacama-coast")
    parser.add_argument("--planners", default=",".join(PLANNERS))
    parser.add_argument("--apart-from", type=int, default=0, metavar="K",
                        help="also summarise the flights of routes K and later apart (key 'from_route_K'): the "
                             "routes not looked at while a recipe was chosen on the first K")
    parser.add_argument("--jsbsim", type=int, default=0, metavar="N", help="fly the first N routes in JSBSim")
    parser.add_argument("--jsbsim-planners", default="rfppo", help="the planners JSBSim flies (default: the flown "
                        "system, the policy behind its filter)")
    parser.add_argument("--track-coast-steps", type=int, default=0, metavar="K",
                        help="every planner's scenarios with the tracker coasting through K dropouts (docs/model.md 5.3; "
                             "a policy file's own value applies to its flights anyway)")
    parser.add_argument("--validation", type=int, metavar="SEED",
                        help="instead of the suites (test seeds), Scenario.generate on the bundled map from this "
                             "seed (validation seeds 900100-: for choosing a recipe, never the test seeds)")
    args = parser.parse_args()
    planners = [p for p in args.planners.split(",") if p]
    controllers = evaluation.make_controllers(planners, args.policy, aircraft=args.aircraft)
    result = {"benchmark": "transports", "aircraft": args.aircraft, "policy": args.policy or "shipped",
              "track_coast_steps": args.track_coast_steps,
              "routes": args.routes, "from_route": args.from_route, "suites": {},
              "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                          "python": sys.version.split()[0]}, "rfppo": rfppo.__version__}
    sources = ([("validation", None)] if args.validation is not None
               else [(base, suites.load_suite(f"{base}-{args.aircraft}")) for base in args.suites.split(",") if base])
    for base, suite in sources:
        if suite is None:
            terrain = rfppo.Terrain.default()
            scenarios = [rfppo.Scenario.generate(args.validation + k, terrain, args.aircraft) for k in range(args.routes)]
            name = f"validation seeds {args.validation}-{args.validation + args.routes - 1}"
        else:
            terrain = suite.terrain()
            scenarios = suite.scenarios(terrain)[args.from_route: args.from_route + args.routes]
            name = suite.name
        if args.track_coast_steps:
            scenarios = [sc.with_settings(track_coast_steps=args.track_coast_steps) for sc in scenarios]
        t0 = time.perf_counter()
        flights = evaluation.fly_all(scenarios, controllers, progress=False)
        r = {name: planner_summary(terrain, fl, flights.get("ifds")) for name, fl in flights.items()}
        straight = [band_bound(terrain, np.linspace(s.start[:2], s.goal[:2], 700), s.aircraft, s.band)
                    for s in scenarios]
        r["straight_line_bound_in_band"] = float(np.mean(straight))
        if 0 < args.apart_from < len(scenarios):
            k = args.apart_from
            r[f"from_route_{k}"] = {name: planner_summary(terrain, fl[k:], flights["ifds"][k:] if "ifds" in flights else None)
                                    for name, fl in flights.items()}
        if args.jsbsim:
            for planner in [p for p in args.jsbsim_planners.split(",") if p in flights]:
                r[planner]["jsbsim"] = judge(flights[planner], args.jsbsim)
        r["must_show"] = must_show(args.aircraft, r)
        r["wall_time_s"] = round(time.perf_counter() - t0, 1)
        result["suites"][name] = r
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

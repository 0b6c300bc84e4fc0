"""Terrain following and masking: the policy (with and without the safety filter), the paper's
IFDS (Eq 3 as printed) and IFDS over the look-ahead ground field on the same Scenario.paper
seeds, each flight's in-band fraction against the achievable bound along its own track, height
above ground, radar exposure, path length and smoothness; and the must-shows of issue 14 as
booleans. Prints one JSON object.

The bound: the slope-limited lowest profile along a horizontal track — the lowest altitude
profile that keeps at least the band's centre above the ground everywhere, climbing no steeper
than the aircraft's climb limit and descending no steeper than its dive limit at each altitude
(rfppo._core.lowest_profile) — and the fraction of its points inside the band. No planner flying
that track can hold the band longer (it may hold it as long by other tracks).

The exposure bound (an oracle that knows every radar, which the aircraft does not): the least
exposed track at the band's lower edge through a corridor of stations across the start-goal line
(1 km apart, offsets 500 m apart, within the ellipse of paths no longer than 1.05 x the paper
IFDS's flight, turning at most 45 degrees off the line), each station at the time the cruise speed
reaches it; found by dynamic programming over the stations. It says how much exposure the terrain
lets a planner with perfect knowledge avoid.

    python tools/bench/bench_terrain_following.py [--terrain DEM ...] [--seeds 100]
        [--first-seed 1000000] [--policy PATH]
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
from rfppo import evaluation

PLANNERS = ("rfppo-unfiltered", "rfppo", "ifds", "ifds-lookahead")
UNSEEN = rfppo.suites.DATA_DIR / "srtm3_n43e007_maritime_alps.tif"  # never trained or tuned on


def lowest_profile_agl(terrain, xy: np.ndarray, aircraft, keep_m: float) -> np.ndarray:
    """Height above the ground of the slope-limited lowest profile along a horizontal track (its
    points after the first, up to where it leaves the map): the lowest altitude keeping `keep_m`
    above the ground under the aircraft's own climb and dive limits at each altitude
    (rfppo/lowest_profile.hpp)."""
    inside = np.asarray(terrain.contains(xy[:, 0], xy[:, 1]), dtype=bool)
    xy = xy[: int(np.argmin(inside)) if not inside.all() else len(xy)]  # a flight that left the map: up to there
    if len(xy) < 2:
        return np.zeros(0)
    ground = np.asarray(terrain.height(xy[:, 0], xy[:, 1]), dtype=np.float64)
    distance = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    z = np.asarray(rfppo._core.lowest_profile(ground, distance, keep_m, aircraft))
    return (z - ground)[1:]


def band_bound(terrain, xy: np.ndarray, aircraft, band: tuple[float, float]) -> float:
    """Fraction of the track's points (after the first) where the lowest profile keeping the band's
    centre above the ground is in the band."""
    low, high = band
    agl = lowest_profile_agl(terrain, xy, aircraft, 0.5 * (low + high))
    return float(np.mean((agl > low) & (agl < high))) if agl.size else 0.0


def _shifted(cost: np.ndarray, k: int) -> np.ndarray:
    out = np.full_like(cost, np.inf)
    if k > 0:
        out[k:] = cost[:-k]
    elif k < 0:
        out[:k] = cost[-k:]
    else:
        out[:] = cost
    return out


def least_exposed_track(seen: np.ndarray, centre: int, max_shift: int,
                        shift_cost: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """Over a (stations, offsets) grid of 0 (hidden), 1 (seen), inf (not allowed): the track from
    offset `centre` at the first station to `centre` at the last, moving at most `max_shift`
    offsets per station, seen at the fewest stations plus shift_cost[|k|] per move of k offsets
    (default none). Returns (seen stations, offset per station)."""
    shift_cost = np.zeros(max_shift + 1) if shift_cost is None else np.asarray(shift_cost, float)
    stations, offsets = seen.shape
    cost = np.full(offsets, np.inf)
    cost[centre] = seen[0, centre]
    came_from = np.zeros((stations, offsets), dtype=np.int64)
    for i in range(1, stations):
        best, arg = np.full(offsets, np.inf), np.zeros(offsets, dtype=np.int64)
        for k in range(-max_shift, max_shift + 1):
            c = _shifted(cost, k) + shift_cost[abs(k)]
            better = c < best
            best[better], arg[better] = c[better], k
        came_from[i] = np.arange(offsets) - arg
        cost = best + seen[i]
    track = np.empty(stations, dtype=np.int64)
    track[-1] = centre
    for i in range(stations - 1, 0, -1):
        track[i - 1] = came_from[i, track[i]]
    exposed = float(np.sum(seen[np.arange(stations), track])) if np.isfinite(cost[centre]) else float("inf")
    return exposed, track


def exposure_bound(scenario, max_length_m: float, clearance_m: float, station_m: float = 1000.0,
                   offset_m: float = 500.0, seeing=None) -> dict:
    """The oracle's least exposed corridor track (module docstring): its exposed share of the
    stations, its length, and the same share along the straight line. ``seeing(points, t)``: how
    many radars see each point at time t (default: the threats' radars, scenario.radars_seeing)."""
    seeing = seeing or scenario.radars_seeing
    terrain = scenario.terrain
    a, b = np.asarray(scenario.start[:2], float), np.asarray(scenario.goal[:2], float)
    d = float(np.linalg.norm(b - a))
    along = (b - a) / d
    across = np.array([-along[1], along[0]])
    s = np.linspace(0.0, d, int(np.ceil(d / station_m)) + 1)
    semi_major = 0.5 * max(max_length_m, d)
    semi_minor = np.sqrt(semi_major ** 2 - (0.5 * d) ** 2)
    m = int(semi_minor // offset_m)
    o = np.arange(-m, m + 1) * offset_m
    speed = scenario.aircraft.cruise_speed
    seen = np.empty((s.size, o.size))
    for i, si in enumerate(s):
        xy = a + si * along + o[:, None] * across
        # inside the ellipse of short enough paths, and on the map
        width = semi_minor * np.sqrt(max(1.0 - ((si - 0.5 * d) / semi_major) ** 2, 0.0))
        ok = (np.abs(o) <= width + 1e-6) & np.asarray(terrain.contains(xy[:, 0], xy[:, 1]), dtype=bool)
        xy[~ok] = a
        z = np.asarray(terrain.height(xy[:, 0], xy[:, 1])) + clearance_m
        count = seeing(np.column_stack([xy, z]), si / speed)
        seen[i] = np.where(ok, (count > 0).astype(float), np.inf)
    max_shift = int(round(station_m / offset_m))
    extra = np.hypot(station_m, np.arange(max_shift + 1) * offset_m) - station_m  # metres a move adds

    def track_for(weight: float) -> tuple[float, float]:
        exposed, track = least_exposed_track(seen, m, max_shift, weight * extra / 1e3)
        path = a + s[:, None] * along + o[track][:, None] * across
        return exposed, float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))

    # the least exposed track within the length budget: the lightest length weight (per km added)
    # whose track fits, by bisection (the straight line, weight large, always fits)
    best = track_for(0.0)
    if best[1] > max_length_m:
        low, high = 0.0, 64.0
        best = track_for(high)
        for _ in range(12):
            mid = 0.5 * (low + high)
            trial = track_for(mid)
            if trial[1] <= max_length_m:
                high, best = mid, trial
            else:
                low = mid
    return {"exposure_frac": best[0] / s.size, "length_km": best[1] / 1e3,
            "straight_line_exposure_frac": float(np.mean(seen[:, m]))}


def summary(flights: list, bounds: list[float]) -> dict:
    metrics = [f.metrics() for f in flights]
    agg = evaluation.aggregate(metrics)
    heights = np.concatenate([np.asarray(f.heights_above_ground)[1:] for f in flights])
    n = len(flights)
    band = agg["clearance_in_band_frac"]["mean"]
    return {
        "flights": n, "success_rate": agg["success_rate"], "terrain_collisions": agg["terrain_collisions"],
        "threat_collisions": agg["threat_collisions"], "left_map": agg["left_map"],
        "in_band_frac": band, "bound_in_band_frac": float(np.mean(bounds)),
        "in_band_vs_bound": band / max(float(np.mean(bounds)), 1e-9),
        "agl_median_m": float(np.median(heights)), "agl_p90_m": float(np.quantile(heights, 0.9)),
        "agl_median_of_flights_m": agg["agl_median_m"]["median"],
        "exposure_frac": agg["exposure_frac"]["mean"], "exposure_s": agg["exposure_s"]["mean"],
        "path_length_km_median": agg["path_length_km"]["median"], "smoothness_mean": agg["smoothness"]["mean"],
        "max_climb_deg_mean": agg["max_climb_deg"]["mean"], "climb_p99_deg_mean": agg["climb_p99_deg"]["mean"],
        "max_dive_deg_mean": agg["max_dive_deg"]["mean"], "dive_p99_deg_mean": agg["dive_p99_deg"]["mean"],
        "filtered_steps": int(sum(m["safety_filter_steps"] for m in metrics)),
    }


def must_shows(r: dict) -> dict:
    """Issue 14's criteria on one terrain (None where a planner was not flown)."""
    bare, filt, ifds = r.get("rfppo-unfiltered"), r.get("rfppo"), r.get("ifds")
    out = {}
    if bare:
        out["bare_goal_ge_95pct"] = bare["success_rate"] >= 0.95
        out["bare_no_terrain_collision"] = bare["terrain_collisions"] == 0
        out["bare_threat_collisions_le_1pct"] = bare["threat_collisions"] <= 0.01 * bare["flights"]
        out["bare_in_band_ge_50pct"] = bare["in_band_frac"] >= 0.5
        out["bare_agl_median_le_650m"] = bare["agl_median_m"] <= 650.0
        out["bare_agl_p90_le_1200m"] = bare["agl_p90_m"] <= 1200.0
        if ifds:
            out["bare_exposure_le_half_ifds"] = bare["exposure_frac"] <= 0.5 * ifds["exposure_frac"]
            out["bare_path_le_1.05_ifds"] = bare["path_length_km_median"] <= 1.05 * ifds["path_length_km_median"]
            out["bare_smoothness_le_ifds"] = bare["smoothness_mean"] <= ifds["smoothness_mean"]
    if filt:
        out["filtered_no_collision"] = filt["terrain_collisions"] + filt["threat_collisions"] == 0
    if ifds and "exposure_bound" in r:
        # can any planner, even one knowing every radar, halve IFDS's exposure on these seeds?
        out["exposure_half_ifds_possible_for_an_oracle"] = r["exposure_bound"]["exposure_frac"] <= 0.5 * ifds["exposure_frac"]
    if "ifds-lookahead-no-threats" in r:
        out["ifds_lookahead_no_threats_in_band_ge_40pct"] = r["ifds-lookahead-no-threats"]["in_band_frac"] >= 0.4
    return out


def run_terrain(terrain, seeds, policy, planners) -> dict:
    controllers = evaluation.make_controllers(list(planners), policy)
    scenarios = [rfppo.Scenario.paper(s, terrain) for s in seeds]
    t0 = time.perf_counter()
    flights = evaluation.fly_all(scenarios, controllers, progress=False)
    out: dict = {}
    for name, fl in flights.items():
        bounds = [band_bound(terrain, np.asarray(f.positions)[:, :2], f.scenario.aircraft, f.scenario.band) for f in fl]
        out[name] = summary(fl, bounds)
    bare = [rfppo.Scenario.paper(s, terrain, threat_groups=0) for s in seeds]
    no_threats = evaluation.fly_all(bare, {"ifds": rfppo.IFDSController(ground_field="paper"),
                                           "ifds-lookahead": rfppo.IFDSController(ground_field="look-ahead")},
                                    progress=False)
    for name, fl in no_threats.items():
        bounds = [band_bound(terrain, np.asarray(f.positions)[:, :2], f.scenario.aircraft, f.scenario.band) for f in fl]
        out[f"{name}-no-threats"] = summary(fl, bounds)
    straight = [band_bound(terrain, np.linspace(s.start[:2], s.goal[:2], 700), s.aircraft, s.band) for s in scenarios]
    out["straight_line_bound_in_band_frac"] = float(np.mean(straight))
    if "ifds" in flights:
        oracle = [exposure_bound(s, 1050.0 * f.metrics()["path_length_km"], s.band[0])
                  for s, f in zip(scenarios, flights["ifds"])]
        out["exposure_bound"] = {key: float(np.mean([x[key] for x in oracle])) for key in oracle[0]}
    out["must_show"] = must_shows(out)
    out["wall_time_s"] = round(time.perf_counter() - t0, 1)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terrain", nargs="+", action="append", metavar="DEM",
                        help="DEM file(s) of one terrain; repeat for more (default: the bundled map and "
                             "rfppo/data/suites/srtm3_n43e007_maritime_alps.tif, never trained on)")
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--first-seed", type=int, default=1_000_000)
    parser.add_argument("--policy", help="policy file (default: the shipped one)")
    parser.add_argument("--planners", default=",".join(PLANNERS))
    args = parser.parse_args()
    terrains = args.terrain or [None, [str(UNSEEN)]]
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    planners = [p for p in args.planners.split(",") if p]
    result = {"benchmark": "terrain_following", "seeds": [seeds.start, seeds.stop - 1],
              "policy": args.policy or "shipped", "terrains": {},
              "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                          "python": sys.version.split()[0]}, "rfppo": rfppo.__version__}
    for files in terrains:
        terrain = rfppo.Terrain.default() if files is None else rfppo.Terrain.load(files)
        name = "bundled map (Pyrenees)" if files is None else ", ".join(os.path.basename(f) for f in files)
        result["terrains"][name] = run_terrain(terrain, seeds, args.policy, planners)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``rfppo-eval``: fly planners on a set of scenarios and write the paper's comparison (Table I
and more), its figures (Fig 3-6, 8) and an interactive 3-D view.

Planners: ``rfppo`` (a trained policy, by default the shipped one, behind the look-ahead safety
filter as ``PolicyController`` flies it), ``rfppo-unfiltered`` (the same policy without the
filter), ``ifds`` (the fixed parameters rho = 0.6, sigma = 0.8, theta = 1.1 and Eq 3's ground
field, the paper's baseline), ``ifds-filtered`` (IFDS behind the same filter), ``ifds-lookahead``
(the same parameters over the look-ahead ground field) and ``rrt`` (MD-RRT* planned once at
take-off, blind to the threats' motion, then flown). Every flight goes through
``rfppo.simulate``: the same physics, the same metrics.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from rfppo import _core, figures, safe_io, suites
from rfppo.cli import _fail
from rfppo.controllers import PLANNERS, make_controllers  # noqa: F401 (re-exported: the named planners)
from rfppo.flight import PAPER_IFDS

SCENARIO_SETS = ("paper-table",)
_AIRCRAFT_PRESETS = tuple(_core.Aircraft.presets())

# The paper's Table I (its own numbers, its own terrain and scenario; smoothness there is the sum
# of squared segment angles over the number of segments of *its* path discretisation).
PAPER_TABLE_I = {
    "rfppo": {"path_length_km": 108.0, "max_climb_deg": 15.19, "smoothness": 0.1297},
    "ifds": {"path_length_km": 131.0, "max_climb_deg": 25.0, "smoothness": 0.3498},
    "rrt": {"path_length_km": 129.0, "max_climb_deg": 15.58, "smoothness": 0.2917},
}
PLANNER_LABELS = figures.LABELS  # one set of names for the tables and the figures

METRIC_KEYS = ("path_length_km", "max_climb_deg", "smoothness", "min_threat_distance_m", "clearance_in_band_frac",
               "min_clearance_m", "decision_ms_median", "decision_ms_p99", "steps", "flight_time_s",
               "safety_filter_steps", "agl_median_m", "agl_p90_m", "exposure_frac", "exposure_s", "max_dive_deg",
               "climb_p99_deg", "dive_p99_deg")

PAPER_TABLE_SEED = 2_000_000  # start/goal pairs of the paper-table set: Scenario.paper seeds from here


# ---------------------------------------------------------------------- scenarios


def _mountain_entry(terrain, start: np.ndarray, goal: np.ndarray, samples: int = 400) -> float:
    """Distance (m) along the straight start->goal line where it enters the mountains: the first
    point whose ground is above the midpoint between the lowest and the highest ground on the line."""
    s = np.linspace(0.0, 1.0, samples)
    pts = start[None, :2] + s[:, None] * (goal[:2] - start[:2])[None, :]
    ground = np.asarray(terrain.height(pts[:, 0], pts[:, 1]), dtype=np.float64)
    level = 0.5 * (ground.min() + ground.max())
    k = int(np.argmax(ground >= level))
    return float(s[k] * np.linalg.norm(goal[:2] - start[:2]))


def paper_table_scenarios(terrain=None, count: int = 10, ahead_m: float = 5_000.0) -> list:
    """The paper's Table I experiment as a scenario set: ``count`` start/goal pairs across the
    mountains (those of ``Scenario.paper`` from seed 2 000 000, outside the training and test
    seeds), each with one sine-moving threat placed ``ahead_m`` beyond the point where the
    straight route enters the mountains, oscillating across the route while it drifts toward the
    aircraft. Deterministic."""
    import rfppo

    terrain = terrain or rfppo.Terrain.default()
    out = []
    for k in range(count):
        base = rfppo.Scenario.paper(PAPER_TABLE_SEED + k, terrain)
        start, goal = base.start, base.goal
        route = goal[:2] - start[:2]
        length = float(np.linalg.norm(route))
        direction = route / length
        along = min(_mountain_entry(terrain, start, goal) + ahead_m, length - 15_000.0)
        xy = start[:2] + direction * along
        ground = float(terrain.height(xy[0], xy[1]))
        r_obs = 2_000.0
        motion = rfppo.Motion.sine((-direction).tolist(), 2_500.0, 240.0, 8.0)
        threat = rfppo.Threat([xy[0], xy[1], ground + 500.0], [2 * r_obs] * 3, r_obs=r_obs, r_threat=r_obs,
                              motion=motion)
        out.append(rfppo.Scenario(terrain, start, goal, [threat], seed=PAPER_TABLE_SEED + k))
    return out


def load_scenario_file(path: str | os.PathLike, terrain) -> list:
    """A JSON list of scenarios (Scenario.to_dict each), or one scenario object."""
    import rfppo

    data, _ = safe_io.load_json(path, allow_nan=True)  # bounded; the scenarios check their numbers
    items = data if isinstance(data, list) else [data]
    if not items:
        raise ValueError(f"'{path}' holds no scenarios")
    scenarios = []
    for k, item in enumerate(items):
        if not isinstance(item, dict):
            raise ValueError(f"'{path}': scenario {k} is a {type(item).__name__}, not an object")
        try:
            scenarios.append(rfppo.Scenario.from_dict(item, terrain))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"'{path}': scenario {k}: {err}") from None
    return scenarios


# ---------------------------------------------------------------------- flying


def fly_all(scenarios: Sequence, controllers: dict, progress: bool = True) -> dict[str, list]:
    """{planner: [Flight per scenario]}; a progress bar over scenarios on stderr."""
    import rfppo

    flights: dict[str, list] = {name: [] for name in controllers}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(scenarios), desc="scenarios", unit="scn", file=sys.stderr)
    for scenario in scenarios:
        for name, controller in controllers.items():
            flights[name].append(rfppo.simulate(scenario, controller))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return flights


def _stats(values: list[float]) -> dict[str, float | None]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)
    if v.size == 0:
        return {"mean": None, "median": None, "std": None}
    return {"mean": float(v.mean()), "median": float(np.median(v)), "std": float(v.std())}


def aggregate(metrics: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean / median / std of every numeric metric over all flights (failed ones included), and
    the outcome counts."""
    out: dict[str, Any] = {k: _stats([m.get(k) for m in metrics]) for k in METRIC_KEYS}
    n = max(len(metrics), 1)
    out["success_rate"] = sum(bool(m["reached_goal"]) for m in metrics) / n
    out["terrain_collisions"] = int(sum(bool(m["terrain_collision"]) for m in metrics))
    out["threat_collisions"] = int(sum(bool(m["threat_collision"]) for m in metrics))
    out["left_map"] = int(sum(bool(m.get("left_map")) for m in metrics))
    out["scenarios"] = len(metrics)
    return out


# ---------------------------------------------------------------------- the report


def versions() -> dict[str, str]:
    import rfppo
    from rfppo import _core

    out = {"rfppo": rfppo.__version__, "python": platform.python_version(), "numpy": np.__version__}
    for mod in ("torch", "gymnasium", "matplotlib", "plotly"):
        try:
            out[mod] = __import__(mod).__version__
        except ImportError:
            out[mod] = "not installed"
    out.update({k: str(v) for k, v in _core.library_versions().items()})
    return out


def machine() -> dict[str, Any]:
    mem = None
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        pass
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"system": platform.system(), "release": platform.release(), "cpu": cpu, "cpu_count": os.cpu_count(),
            "memory_gib": None if mem is None else round(mem, 1)}


def judge_all(scenarios: Sequence, flights: dict[str, list], progress: bool = True) -> dict[str, list]:
    """{planner: [JSBSim verdict per flight]} (rfppo.jsbsim_judge.fly_route) with the scenarios'
    aircraft model; flights shorter than two steps get None."""
    from rfppo import jsbsim_judge

    out: dict[str, list] = {name: [] for name in flights}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(scenarios) * len(flights), desc="JSBSim", unit="flight", file=sys.stderr)
    for name, fl in flights.items():
        for scenario, flight in zip(scenarios, fl):
            positions = np.asarray(flight.positions)
            out[name].append(jsbsim_judge.fly_route(positions, scenario.aircraft, scenario.terrain)
                             if len(positions) >= 2 else None)
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    return out


JUDGE_KEYS = ("cross_track_p95_m", "cross_track_max_m", "altitude_error_p95_m", "altitude_error_max_m",
              "min_height_above_terrain_m", "max_alpha_deg")


def judge_aggregate(verdicts: list) -> dict[str, Any]:
    flown = [v for v in verdicts if v is not None]
    out: dict[str, Any] = {k: _stats([v[k] for v in flown]) for k in JUDGE_KEYS}
    for k in JUDGE_KEYS:
        values = [v[k] for v in flown if v[k] is not None]
        out[k]["max"] = max(values) if values else None
    out["min_height_above_terrain_m"]["min"] = min((v["min_height_above_terrain_m"] for v in flown
                                                    if v["min_height_above_terrain_m"] is not None), default=None)
    out["flyable_frac"] = sum(v["flyable"] for v in flown) / max(len(flown), 1)
    out["stall_flights"] = sum(v["stall_s"] > 0 for v in flown)
    out["overspeed_flights"] = sum(v["overspeed_s"] > 0 for v in flown)
    out["terrain_contact_flights"] = sum((v["min_height_above_terrain_m"] or 1.0) <= 0 for v in flown)
    out["flights"] = len(flown)
    return out


def flight_rows(scenarios: Sequence, flights: dict[str, list]) -> dict[str, list[dict[str, Any]]]:
    """{planner: one row per flight}: index, seed, status and Flight.metrics() (what the Ray
    engine's workers return for the same flights)."""
    return {name: [{"index": k, "seed": s.seed, "status": f.status, **f.metrics()}
                   for k, (s, f) in enumerate(zip(scenarios, fl))] for name, fl in flights.items()}


def build_report(config: dict[str, Any], rows: dict[str, list[dict[str, Any]]],
                 verdicts: dict[str, list] | None = None) -> dict[str, Any]:
    planners = {}
    for name, planner_rows in rows.items():
        planner_rows = [dict(r) for r in planner_rows]
        if verdicts is not None:
            for r in planner_rows:
                r["jsbsim"] = verdicts[name][r["index"]]
        planners[name] = {"scenarios": planner_rows, "aggregate": aggregate(planner_rows)}
        if verdicts is not None:
            planners[name]["jsbsim"] = judge_aggregate(verdicts[name])
    return {"config": config, "versions": versions(), "machine": machine(), "planners": planners,
            "paper_table_i": PAPER_TABLE_I}


def _fmt(v: float | None, digits: int) -> str:
    return "–" if v is None else f"{v:.{digits}f}"


def _jsbsim_table(planners: dict[str, Any], cfg: dict[str, Any]) -> list[str]:
    """report.md's table of the JSBSim verdicts (rfppo-eval --fly); nothing without them."""
    if not any("jsbsim" in p for p in planners.values()):
        return []
    lines: list[str] = []
    model = next(v["model"] for p in planners.values() for v in (r.get("jsbsim") for r in p["scenarios"]) if v)
    lines += ["", f"## Flown by JSBSim ({model}, {cfg.get('aircraft')})", "",
              "Each flight's route flown by JSBSim's model under rfppo's autopilot (rfppo/jsbsim_judge.py); "
              "flyable: cross-track within 200 m, altitude within 100 m, no stall, no overspeed, no terrain "
              "contact.", "",
              "| planner | flyable | cross-track p95 / max (m, median) | worst cross-track (m) | "
              "altitude error p95 / max (m, median) | worst altitude error (m) | lowest height above terrain (m) | "
              "stalls | overspeeds |", "|---|---|---|---|---|---|---|---|---|"]
    for name, p in planners.items():
        j = p["jsbsim"]
        lines.append(f"| {PLANNER_LABELS[name]} | {100 * j['flyable_frac']:.0f} % of {j['flights']} | "
                     f"{_fmt(j['cross_track_p95_m']['median'], 0)} / {_fmt(j['cross_track_max_m']['median'], 0)} | "
                     f"{_fmt(j['cross_track_max_m']['max'], 0)} | "
                     f"{_fmt(j['altitude_error_p95_m']['median'], 0)} / {_fmt(j['altitude_error_max_m']['median'], 0)} | "
                     f"{_fmt(j['altitude_error_max_m']['max'], 0)} | {_fmt(j['min_height_above_terrain_m']['min'], 0)} | "
                     f"{j['stall_flights']} | {j['overspeed_flights']} |")
    return lines


def report_markdown(report: dict[str, Any]) -> str:
    cfg, planners = report["config"], report["planners"]
    lines = [f"# rfppo evaluation: {cfg['scenario_source']}", ""]
    lines.append(f"{cfg['scenario_count']} scenarios on {cfg['terrain']}; policy `{cfg.get('policy') or '-'}`. "
                 "Means over all flights (failed ones included).")
    if "ray" in cfg:
        r = cfg["ray"]
        lines.append(f"Flown on {cfg['engine']}: {r['batches']} batches of up to {r['batch_size']} scenarios over "
                     f"{r['cpus']} CPUs; {r['retried_batches']} batch(es) retried after a worker died "
                     "(each scenario counted once).")
    lines += ["", "## Table I (ours)", "",
              "| planner | path length (km) | max climb angle (°) | smoothness (rad²/step) |",
              "|---|---|---|---|"]
    for name, p in planners.items():
        a = p["aggregate"]
        lines.append(f"| {PLANNER_LABELS[name]} | {_fmt(a['path_length_km']['mean'], 1)} | "
                     f"{_fmt(a['max_climb_deg']['mean'], 2)} | {_fmt(a['smoothness']['mean'], 5)} |")
    lines += ["", "The paper's own Table I (its terrain, its scenario, its path discretisation — "
              "not comparable number for number; its smoothness is per path segment, ours per 1 s step):", "",
              "| planner (paper) | path length (km) | max climb angle (°) | smoothness |", "|---|---|---|---|"]
    for name in (n for n in planners if n in PAPER_TABLE_I):
        t = PAPER_TABLE_I[name]
        lines.append(f"| {PLANNER_LABELS[name]} (paper) | {t['path_length_km']:.0f} | {t['max_climb_deg']:.2f} | "
                     f"{t['smoothness']:.4f} |")
    lines += ["", "## Outcomes and more", "",
              "| planner | success | terrain coll. | threat coll. | min threat dist. (m, median) | "
              "clearance in band | decision time (ms, median) | decision p99 (ms, median) | filtered steps |",
              "|---|---|---|---|---|---|---|---|---|"]
    for name, p in planners.items():
        a = p["aggregate"]
        lines.append(f"| {PLANNER_LABELS[name]} | {100 * a['success_rate']:.0f} % | {a['terrain_collisions']} | "
                     f"{a['threat_collisions']} | {_fmt(a['min_threat_distance_m']['median'], 0)} | "
                     f"{_fmt(a['clearance_in_band_frac']['mean'], 3)} | {_fmt(a['decision_ms_median']['median'], 4)} | "
                     f"{_fmt(a['decision_ms_p99']['median'], 4)} | "
                     f"{int(round(a['safety_filter_steps']['mean'] * a['scenarios']))} |")
    lines += ["", "## Terrain following and masking", "",
              "In band: fraction of steps in the clearance band; height above ground: medians over flights of "
              "each flight's median and 90th percentile; exposure: fraction of steps some radar sees the aircraft "
              "(range and line of sight, docs/model.md 2.1); climb and descent angles: means over flights of "
              "each flight's maximum and 99th percentile.", "",
              "| planner | in band | AGL median (m) | AGL p90 (m) | exposure | exposure (s) | max climb (°) | "
              "climb p99 (°) | max descent (°) | descent p99 (°) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for name, p in planners.items():
        a = p["aggregate"]
        lines.append(f"| {PLANNER_LABELS[name]} | {_fmt(a['clearance_in_band_frac']['mean'], 3)} | "
                     f"{_fmt(a['agl_median_m']['median'], 0)} | {_fmt(a['agl_p90_m']['median'], 0)} | "
                     f"{_fmt(a['exposure_frac']['mean'], 3)} | {_fmt(a['exposure_s']['mean'], 0)} | "
                     f"{_fmt(a['max_climb_deg']['mean'], 1)} | {_fmt(a['climb_p99_deg']['mean'], 1)} | "
                     f"{_fmt(a['max_dive_deg']['mean'], 1)} | {_fmt(a['dive_p99_deg']['mean'], 1)} |")
    lines += _jsbsim_table(planners, cfg)
    lines += ["", "## RFPPO against IFDS", ""] if "rfppo" in planners and "ifds" in planners else []
    if "rfppo" in planners and "ifds" in planners:
        r, i = planners["rfppo"]["aggregate"], planners["ifds"]["aggregate"]
        def lower(metric, digits):  # compared as printed: equal to the printed digits is not lower
            return round(r[metric]["mean"], digits) < round(i[metric]["mean"], digits)

        checks = [("no collision", r["terrain_collisions"] + r["threat_collisions"] == 0,
                   f"{r['terrain_collisions']} terrain, {r['threat_collisions']} threat"),
                  ("shorter mean path", lower("path_length_km", 2),
                   f"{r['path_length_km']['mean']:.2f} vs {i['path_length_km']['mean']:.2f} km"),
                  ("lower smoothness value", lower("smoothness", 5),
                   f"{r['smoothness']['mean']:.5f} vs {i['smoothness']['mean']:.5f}"),
                  ("lower maximum climb angle", lower("max_climb_deg", 2),
                   f"{r['max_climb_deg']['mean']:.2f}° vs {i['max_climb_deg']['mean']:.2f}°")]
        for what, ok, detail in checks:
            lines.append(f"- {'yes' if ok else '**no**'} — {what}: {detail}")
    lines += ["", f"rfppo {report['versions']['rfppo']}, {report['machine']['cpu']} ({report['machine']['cpu_count']} cores).", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------- the command line


def _parse(argv):
    parser = argparse.ArgumentParser(
        prog="rfppo-eval",
        description="Fly RFPPO, IFDS and the global RRT* on scenarios and write report.json, report.md, "
        "the paper's figures and flight.html into --out.")
    parser.add_argument("--policy", metavar="PATH", help="checkpoint or run folder (default: the shipped policy)")
    parser.add_argument("--terrain", nargs="+", metavar="DEM", help="DEM files (default: the bundled map)")
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--scenarios", type=int, metavar="N", help="Scenario.paper seeds --seed .. --seed+N-1 (default 10)")
    src.add_argument("--scenario-file", metavar="JSON", help="a JSON list of scenarios (Scenario.to_dict)")
    src.add_argument("--scenario-set", choices=SCENARIO_SETS, help="a named set (paper-table: the paper's Table I)")
    src.add_argument("--suite", metavar="NAME", help="a named benchmark suite (" + ", ".join(suites.suite_names()) +
                     ") or a suite file: its own terrain and scenarios; writes OUT/NAME.PLANNER.json per planner "
                     "(docs/suites.md)")
    parser.add_argument("--allow-outside-paths", action="store_true",
                        help="let a --suite file name terrain files by any path (default: plain file names beside "
                             "the suite file or in the package's suites folder)")
    src.add_argument("--compare", nargs="+", metavar="RESULT.json",
                     help="print suite result files side by side and exit (nothing is flown)")
    parser.add_argument("--seed", type=int, default=1_000_000, help="first paper scenario seed (default 1000000, "
                        "the test seeds)")
    parser.add_argument("--planners", default="rfppo,ifds,rrt",
                        help="comma-separated from rfppo, rfppo-unfiltered, ifds, ifds-filtered, ifds-lookahead "
                        "(IFDS with the look-ahead ground field), rrt")
    parser.add_argument("--out", default="runs/eval", metavar="DIR")
    parser.add_argument("--training-log", nargs="+", metavar="[LABEL=]PATH",
                        help="progress.jsonl or run folder(s) for the training-curve figure (Fig 8)")
    parser.add_argument("--figure-scenario", type=int, default=0, metavar="K", help="scenario index drawn in the figures")
    parser.add_argument("--rrt-time-limit", type=float, default=1.0, metavar="S", help="RRT* planning time (s)")
    parser.add_argument("--aircraft", choices=_AIRCRAFT_PRESETS, default=None,
                        help="aircraft preset flown by every scenario (default: the paper's; the policy must be "
                             "trained for it, the shipped one of that preset by default)")
    parser.add_argument("--fly", action="store_true",
                        help="also fly every flight in JSBSim with the preset's aircraft model (rfppo[jsbsim])")
    parser.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                        help="fly the scenarios as Ray tasks: on a local Ray instance, or on the cluster at ADDRESS "
                             "(HOST:PORT, or auto); pip install 'rfppo[ray]' (docs/distributed.md)")
    parser.add_argument("--batch-size", type=int, metavar="N", help="scenarios per Ray task (default: about four "
                        "tasks per CPU, at most 25)")
    parser.add_argument("--no-html", action="store_true", help="skip flight.html")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no table on stdout")
    return parser, parser.parse_args(argv)


def _training_logs(items: Sequence[str] | None) -> dict[str, Path]:
    out: dict[str, Path] = {}
    for item in items or ():
        label, _, path = item.rpartition("=") if "=" in item else ("", "", item)
        p = Path(path)
        if p.is_dir():
            p = p / "progress.jsonl"
        if not p.is_file():
            raise FileNotFoundError(f"no training log at '{p}'")
        out[label or p.parent.name] = p
    return out


def _scenarios(args, terrain, suite=None) -> tuple[list, str]:
    """The scenarios the command line names (`suite`: the loaded --suite), flown by --aircraft when
    given, and their source."""
    import rfppo

    if suite is not None:
        scenarios, source = suite.scenarios(terrain), f"suite {suite.name}"
    elif args.scenario_file:
        scenarios, source = load_scenario_file(args.scenario_file, terrain), f"scenario file {args.scenario_file}"
    elif args.scenario_set:
        scenarios, source = paper_table_scenarios(terrain), "the paper-table set"
    else:
        n = 10 if args.scenarios is None else args.scenarios
        if not 1 <= n <= 100_000:
            raise ValueError(f"--scenarios must lie in [1, 100000], got {n}")
        scenarios = [rfppo.Scenario.paper(args.seed + k, terrain) for k in range(n)]
        source = f"Scenario.paper seeds {args.seed}..{args.seed + n - 1}"
    if args.aircraft:
        scenarios = [s.with_aircraft(args.aircraft) for s in scenarios]
    return scenarios, source


def _compare(prog: str, paths: Sequence[str]) -> int:
    try:
        results = [suites.load_result(p) for p in paths]
    except (OSError, ValueError, KeyError) as err:
        return _fail(prog, err)
    print(suites.compare_table(results))
    first: dict[tuple[str, str], int] = {}
    for k, r in enumerate(results):  # each later result against the first of its suite and planner
        key = (r["suite_sha256"], r["planner"])
        if key not in first:
            first[key] = k
            continue
        diff = suites.same_flights(results[first[key]]["runs"], r["runs"])
        print(f"\n{paths[first[key]]} and {paths[k]}: " + ("the same flights, run by run (timings aside)" if not diff
              else f"{len(diff)} differences, first: {diff[0]}"))
    return 0


def _fly_on_ray(prog: str, args, scenarios: list, planners: list[str], controllers: dict,
                config: dict) -> tuple[dict, dict]:
    """--ray: the rows from Ray tasks; the figures' flights flown here (the same physics, the same
    flights). ConnectionError, ValueError or RuntimeError when Ray cannot do it."""
    from rfppo import distributed

    try:
        joined = distributed.connect(args.ray)
        if not args.quiet:
            print(f"{prog}: flying on {joined}", file=sys.stderr)
        rows, info = distributed.fly_rows(scenarios, planners, args.policy, args.rrt_time_limit, args.aircraft,
                                          args.batch_size, progress=not args.quiet)
    finally:
        if distributed.ray_available():
            distributed.shutdown()
    config.update({"engine": f"ray ({args.ray})", "ray": info, "retried_batches": info["retried_batches"]})
    flights: dict[str, list] = {name: [None] * len(scenarios) for name in planners}
    figure_flights = fly_all([scenarios[args.figure_scenario]], controllers, progress=False)
    for name in planners:
        flights[name][args.figure_scenario] = figure_flights[name][0]
    return rows, flights


def _write_outputs(args, out: Path, config: dict, scenarios: list, rows: dict, flights: dict, verdicts,
                   logs: dict, suite=None) -> str:
    """report.json, the suite result files, report.md, the figures and flight.html, written into a
    staging folder beside `out` (safe_io.make_staging_folder) and moved in at the end, report.json
    last: an error or an interruption leaves no half-written report. Returns the markdown table."""
    tmp = safe_io.make_staging_folder(out)  # marked INCOMPLETE until its contents are moved
    k = args.figure_scenario
    try:
        report = build_report(config, rows, verdicts)
        if suite is not None:
            for name, p in report["planners"].items():
                doc = suites.result_document(suite, name, p["scenarios"], p["aggregate"], config,
                                             report["versions"], report["machine"])
                safe_io.path_inside(tmp, suites.result_file_name(suite, name)).write_text(
                    json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        table = report_markdown(report)
        shown = {name: fl[k] for name, fl in flights.items()}
        written = figures.write_all(tmp, scenarios[k], shown, logs)
        if not args.no_html:
            from rfppo.view3d import flight_html

            flight_html(tmp / "flight.html", scenarios[k], shown)
            written.append("flight.html")
        figure_lines = "\n".join(f"![{Path(w).stem}]({w})" for w in written if w.endswith(".png"))
        (tmp / "report.md").write_text(table + f"\n## Figures (scenario {k})\n\n" + figure_lines + "\n",
                                       encoding="utf-8")
        # report.json last, and moved last: where it stands, everything else of the run is there too
        (tmp / "report.json").write_text(json.dumps(report, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        out.mkdir(parents=True, exist_ok=True)
        (out / "report.json").unlink(missing_ok=True)
        items = [i for i in tmp.iterdir() if i.name != safe_io.INCOMPLETE_MARKER]
        for item in sorted(items, key=lambda i: i.name == "report.json"):
            os.replace(item, out / item.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return table


def _checked_setup(args):
    """Everything the command line names, checked before anything is flown: (planners,
    controllers, terrain, scenarios, source, logs, out, suite). Raises OSError/ValueError/RuntimeError."""
    import rfppo

    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    controllers = make_controllers(planners, args.policy, args.rrt_time_limit, args.aircraft)
    if args.fly:
        from rfppo import jsbsim_judge

        if (args.aircraft or "paper") not in jsbsim_judge.JSBSIM_MODELS:
            raise ValueError(f"--fly needs a transport --aircraft ({', '.join(jsbsim_judge.JSBSIM_MODELS)}): "
                             "JSBSim has no model of the paper's kinematic aircraft")
        jsbsim_judge.jsbsim_root()  # a clear error now when JSBSim is missing
    if not (math.isfinite(args.rrt_time_limit) and args.rrt_time_limit > 0):
        raise ValueError(f"--rrt-time-limit must be > 0 seconds, got {args.rrt_time_limit}")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    logs = _training_logs(args.training_log)
    if args.suite and args.terrain:
        raise ValueError("--suite brings its own terrain: leave out --terrain")
    if args.ray is not None and args.fly:
        raise ValueError("--fly (JSBSim) runs in this process: leave out --ray")
    if args.batch_size is not None and args.batch_size < 1:
        raise ValueError(f"--batch-size must be >= 1, got {args.batch_size}")
    suite = suites.load_suite(args.suite, args.allow_outside_paths) if args.suite else None
    if suite is not None:
        terrain = suite.terrain()
    else:
        terrain = rfppo.Terrain.load(args.terrain) if args.terrain else rfppo.Terrain.default()
    scenarios, source = _scenarios(args, terrain, suite)
    if not 0 <= args.figure_scenario < len(scenarios):
        raise ValueError(f"--figure-scenario must lie in [0, {len(scenarios) - 1}], got {args.figure_scenario}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out '{out}' exists and is not a folder")
    for name in planners if suite is not None else ():
        safe_io.path_inside(out, suites.result_file_name(suite, name))  # inside --out, or refused now
    safe_io.remove_stale_staging(out)  # what runs killed mid-write left beside it
    return planners, controllers, terrain, scenarios, source, logs, out, suite


def main(argv: list[str] | None = None) -> int:
    parser, args = _parse(argv)
    prog = parser.prog
    if args.compare:
        return _compare(prog, args.compare)
    try:
        planners, controllers, terrain, scenarios, source, logs, out, suite = _checked_setup(args)
    except (OSError, ValueError, RuntimeError) as err:
        return _fail(prog, err)
    policy = next((c.source for n, c in controllers.items() if n.startswith("rfppo")), None)
    policy_sha256 = None
    if policy is not None:
        from rfppo.policy_file import resolve_policy_file

        policy_sha256 = hashlib.sha256(resolve_policy_file(policy).read_bytes()).hexdigest()
    config = {"planners": planners, "aircraft": args.aircraft or "paper", "policy": policy,
              "policy_sha256": policy_sha256,
              "terrain": ", ".join(os.path.basename(s) for s in terrain.sources) or "the bundled map",
              "scenario_source": source, "scenario_count": len(scenarios),
              "seeds": [s.seed for s in scenarios], "ifds": dict(zip(("beta", "rho", "sigma", "theta"), PAPER_IFDS)),
              "rrt_time_limit_s": args.rrt_time_limit, "figure_scenario": args.figure_scenario,
              "training_logs": {k: str(v) for k, v in logs.items()}, "engine": "local"}
    t0 = time.perf_counter()
    if args.ray is not None:
        try:
            rows, flights = _fly_on_ray(prog, args, scenarios, planners, controllers, config)
        except (OSError, ValueError, RuntimeError) as err:  # ConnectionError is an OSError
            return _fail(prog, err)
    else:
        flights = fly_all(scenarios, controllers, progress=not args.quiet)
        rows = flight_rows(scenarios, flights)
    config["wall_time_s"] = round(time.perf_counter() - t0, 3)
    config["created_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    verdicts = None
    if args.fly:
        t0 = time.perf_counter()
        verdicts = judge_all(scenarios, flights, progress=not args.quiet)
        config["jsbsim_wall_time_s"] = round(time.perf_counter() - t0, 3)
    table = _write_outputs(args, out, config, scenarios, rows, flights, verdicts, logs, suite)
    if not args.quiet:
        print(table)
        print(f"report: {out / 'report.md'} and {out / 'report.json'}; figures and flight.html in {out}/")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

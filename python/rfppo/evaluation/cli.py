"""``rfppo-eval``: fly the named planners (rfppo.planner_registry) on a set of scenarios and
write the paper's comparison (Table I and more), its figures (Fig 3-6, 8) and an interactive 3-D
view into --out (rfppo.evaluation.outputs)."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path
from typing import Sequence

from rfppo import _core, planner_registry, safe_io, suites
from rfppo.cli import _fail
from rfppo.evaluation.flying import flight_rows, fly_all
from rfppo.evaluation.jsbsim_verdicts import judge_all
from rfppo.evaluation.outputs import write_acmi_files, write_outputs
from rfppo.evaluation.provenance import policy_sha256
from rfppo.evaluation.scenario_sets import SCENARIO_SETS, load_scenario_file, paper_table_scenarios
from rfppo.flight import PAPER_IFDS

_AIRCRAFT_PRESETS = tuple(_core.Aircraft.presets())


def _parse(argv):
    parser = argparse.ArgumentParser(
        prog="rfppo-eval", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Fly RFPPO, IFDS and the global RRT* on scenarios and write report.json, report.md, "
        "the paper's figures and flight.html into --out.",
        epilog="planners (--planners):\n" + "\n".join(f"  {line}" for line in planner_registry.describe().splitlines()))
    parser.add_argument("--policy", metavar="PATH", help="checkpoint or run folder (default: the shipped policy)")
    parser.add_argument("--terrain", nargs="+", metavar="DEM", help="DEM files (default: the bundled map)")
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--scenarios", type=int, metavar="N", help="the seeds --seed .. --seed+N-1 of the aircraft "
                     "class's scenarios (Scenario.generate: the paper's for paper, the air-defence sites for a "
                     "transport --aircraft; default 10)")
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
                        help="comma-separated from " + ", ".join(planner_registry.PLANNERS) + " (below)")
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
    parser.add_argument("--acmi", metavar="DIR", help="also write a Tacview ACMI 2.2 recording per scenario into DIR "
                        "(every planner's flight of it, the threats and radar sites; SUITE-or-scenario-K-seed-S.acmi)")
    parser.add_argument("--wind", metavar="SPEED[,FROM]", help="fly every scenario in a steady wind of SPEED m/s "
                        "from FROM degrees (clockwise from north; without FROM a direction drawn per scenario from its "
                        "seed); docs/model.md 4.4")
    parser.add_argument("--gusts", choices=("none", "light", "moderate", "severe"), help="gusts on the wind")
    parser.add_argument("--perturb", metavar="SPEC", help="the real world's errors on every scenario, e.g. "
                        "wind=15,gusts=moderate,dem=coarse:3,nav=gnss (rfppo.robustness; docs/model.md 1.4, 4.4, 5.2)")
    parser.add_argument("--turbulence", choices=("none", "light", "moderate", "severe"),
                        help="with --fly: JSBSim's own turbulence (Milspec, a Dryden spectrum) of this severity")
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
        # the aircraft class's scenarios: the paper's for paper, a transport's air-defence sites
        # (Scenario.generate; docs/model.md 2.2)
        aircraft = args.aircraft or "paper"
        scenarios = [rfppo.Scenario.generate(args.seed + k, terrain, aircraft) for k in range(n)]
        source = f"Scenario.generate seeds {args.seed}..{args.seed + n - 1} ({aircraft})"
        return scenarios, source
    if args.aircraft:
        scenarios = [s.with_aircraft(args.aircraft) for s in scenarios]
    return scenarios, source


def _with_wind(args, scenarios: list, source: str) -> tuple[list, str]:
    """--wind / --gusts applied to every scenario (ValueError naming a bad value)."""
    if args.wind is None and args.gusts is None:
        return scenarios, source
    speed, from_deg = 0.0, 0.0
    if args.wind is not None:
        parts = args.wind.split(",")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise ValueError(f"--wind expects SPEED or SPEED,FROM in m/s and degrees, got {args.wind!r}") from None
        if len(values) not in (1, 2) or not all(math.isfinite(v) for v in values):
            raise ValueError(f"--wind expects SPEED or SPEED,FROM in m/s and degrees, got {args.wind!r}")
        speed, from_deg = values[0], (values[1] if len(values) == 2 else None)
    windy = [s.with_wind_from(speed, from_deg, args.gusts) for s in scenarios]
    where = "a direction per scenario" if from_deg is None else f"from {from_deg:g} deg"
    return windy, f"{source}, wind {speed:g} m/s {where}" + (f", {args.gusts} gusts" if args.gusts else "")


def _with_perturbation(args, scenarios: list, source: str) -> tuple[list, str]:
    """--perturb applied to every scenario (rfppo.robustness)."""
    if args.perturb is None:
        return scenarios, source
    from rfppo import robustness

    spec = robustness.parse_perturbation(args.perturb)
    if spec and ("wind" in spec or "gusts" in spec) and (args.wind is not None or args.gusts is not None):
        raise ValueError("give the wind once: --wind/--gusts or --perturb wind=...,gusts=...")
    return [robustness.perturbed(s, spec) for s in scenarios], f"{source}, {robustness.describe(spec)}"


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


def _checked_setup(args):
    """Everything the command line names, checked before anything is flown: (planners,
    controllers, terrain, scenarios, source, logs, out, suite). Raises OSError/ValueError/RuntimeError."""
    import rfppo

    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    controllers = planner_registry.make_controllers(planners, args.policy, args.rrt_time_limit, args.aircraft)
    if args.turbulence is not None and not args.fly:
        raise ValueError("--turbulence is JSBSim's (--fly): give --fly too")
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
    if args.acmi is not None and args.ray is not None:
        raise ValueError("--acmi records the flights flown here (--ray keeps only the figures' flights): "
                         "leave out --ray")
    if args.acmi is not None and Path(args.acmi).exists() and not Path(args.acmi).is_dir():
        raise ValueError(f"--acmi '{args.acmi}' exists and is not a folder")
    if args.batch_size is not None and args.batch_size < 1:
        raise ValueError(f"--batch-size must be >= 1, got {args.batch_size}")
    suite = suites.load_suite(args.suite, args.allow_outside_paths) if args.suite else None
    if suite is not None:
        terrain = suite.terrain()
    else:
        terrain = rfppo.Terrain.load(args.terrain) if args.terrain else rfppo.Terrain.default()
    scenarios, source = _with_perturbation(args, *_with_wind(args, *_scenarios(args, terrain, suite)))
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
    policy = next((c.source for n, c in controllers.items() if planner_registry.NAMED[n].flies_policy), None)
    config = {"planners": planners, "aircraft": args.aircraft or "paper", "policy": policy,
              "policy_sha256": policy_sha256(policy),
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
        verdicts = judge_all(scenarios, flights, progress=not args.quiet, turbulence=args.turbulence)
        config["jsbsim_wall_time_s"] = round(time.perf_counter() - t0, 3)
    table = write_outputs(out, config, scenarios[args.figure_scenario], args.figure_scenario, rows, flights, verdicts,
                          logs, suite, html=not args.no_html)
    if args.acmi is not None:
        written = write_acmi_files(Path(args.acmi), scenarios, flights, suite)
        if not args.quiet:
            print(f"Tacview recordings: {len(written)} .acmi files in {args.acmi}/")
    if not args.quiet:
        print(table)
        print(f"report: {out / 'report.md'} and {out / 'report.json'}; figures and flight.html in {out}/")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

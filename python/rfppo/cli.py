"""Command-line entry points. User errors print one line on stderr and exit with status 2."""

from __future__ import annotations

import argparse
import json
import sys


def _fail(prog: str, err: BaseException) -> int:
    print(f"{prog}: error: {err}", file=sys.stderr)
    return 2


def _crop(text: str) -> tuple[float, float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 4:
        raise argparse.ArgumentTypeError(
            f"expected LON_MIN,LON_MAX,LAT_MIN,LAT_MAX in degrees, got {text!r}")
    return vals  # type: ignore[return-value]


def terrain_main(argv: list[str] | None = None) -> int:
    """rfppo-terrain: load DEM files (default: the bundled map), print a JSON summary and
    optionally write a hillshade PNG."""
    parser = argparse.ArgumentParser(
        prog="rfppo-terrain",
        description="Load DEM files as rfppo does (mosaic, void filling, local metric frame), "
        "print a JSON summary and optionally write a shaded-relief PNG.")
    parser.add_argument("dem", nargs="*", help="DEM files (default: the bundled Pyrenees map)")
    parser.add_argument("--crop", type=_crop, metavar="LON_MIN,LON_MAX,LAT_MIN,LAT_MAX")
    parser.add_argument("--resolution", type=float, metavar="M", help="grid spacing in metres")
    parser.add_argument("--png", metavar="PATH", help="write a hillshade PNG here")
    args = parser.parse_args(argv)
    from rfppo.terrain import Terrain

    try:
        if args.dem:
            terrain = Terrain.load(args.dem, crop=args.crop, resolution=args.resolution)
        elif args.crop or args.resolution:
            from rfppo.terrain import default_map_path

            terrain = Terrain.load(default_map_path(), crop=args.crop, resolution=args.resolution)
        else:
            terrain = Terrain.default()
        summary = terrain.summary()
        if args.png:
            from rfppo.figure_helpers import hillshade_png

            summary["hillshade_png"] = hillshade_png(terrain, args.png)
    except (OSError, ValueError) as err:
        return _fail(parser.prog, err)
    print(json.dumps(summary, indent=2))
    return 0


def fly_main(argv: list[str] | None = None) -> int:
    """rfppo-fly: fly the IFDS baseline on a paper scenario (or a scenario file) and print the
    flight's metrics; optionally draw it."""
    parser = argparse.ArgumentParser(
        prog="rfppo-fly",
        description="Fly the fixed-parameter IFDS baseline on Scenario.paper(SEED) over the bundled "
        "map (or a scenario JSON file) and print the flight metrics as JSON.")
    parser.add_argument("--seed", type=int, default=0, help="paper scenario seed (default 0)")
    parser.add_argument("--scenario-file", metavar="JSON", help="a scenario written by Scenario.to_json")
    parser.add_argument("--dem", nargs="+", metavar="DEM", help="terrain files (default: the bundled map)")
    parser.add_argument("--rho", type=float, default=0.6)
    parser.add_argument("--sigma", type=float, default=0.8)
    parser.add_argument("--theta", type=float, default=1.1)
    parser.add_argument("--beta", type=float, default=1.0)
    parser.add_argument("--png", metavar="PATH", help="write an overhead view of the flight here")
    parser.add_argument("--save-scenario", metavar="JSON", help="write the scenario flown as JSON")
    parser.add_argument("--aircraft", metavar="NAME",
                        help="aircraft preset (paper, large-transport, medium-transport; default: the scenario's)")
    parser.add_argument("--jsbsim", action="store_true",
                        help="also fly the route in JSBSim with the preset's model and print its verdict")
    args = parser.parse_args(argv)
    import rfppo

    try:
        if args.seed < 0:
            raise ValueError(f"--seed must be >= 0, got {args.seed}")
        terrain = rfppo.Terrain.load(args.dem) if args.dem else rfppo.Terrain.default()
        if args.scenario_file:
            from rfppo import safe_io

            data, _ = safe_io.load_json(args.scenario_file)  # bounded: the file may come from anywhere
            if not isinstance(data, dict):
                raise ValueError(f"'{args.scenario_file}' holds a {type(data).__name__}, not a scenario object")
            scenario = rfppo.Scenario.from_dict(data, terrain)
        else:
            scenario = rfppo.Scenario.paper(args.seed, terrain)
        if args.aircraft:
            scenario = scenario.with_aircraft(args.aircraft)
        controller = rfppo.IFDSController(rho=args.rho, sigma=args.sigma, theta=args.theta, beta=args.beta)
        flight = rfppo.simulate(scenario, controller)
        out = {"scenario": repr(scenario), "controller": repr(controller), "status": flight.status,
               "aircraft": scenario.aircraft.name, "metrics": flight.metrics()}
        if args.jsbsim:
            from rfppo import jsbsim_judge

            out["jsbsim"] = jsbsim_judge.fly_route(flight.positions, scenario.aircraft, terrain)
        if args.save_scenario:
            from rfppo.output_files import write_text_atomically

            write_text_atomically(args.save_scenario, scenario.to_json())
            out["scenario_file"] = args.save_scenario
        if args.png:
            from rfppo.paper_figures import flight_overview_png

            out["overview_png"] = flight_overview_png(flight, args.png)
    except (OSError, ValueError, RuntimeError) as err:
        return _fail(parser.prog, err)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(fly_main() if sys.argv[0].endswith("fly") else terrain_main())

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
            from rfppo.plots import hillshade_png

            summary["hillshade_png"] = hillshade_png(terrain, args.png)
    except (OSError, ValueError) as err:
        return _fail(parser.prog, err)
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(terrain_main())

"""Behaviour kept across a refactoring: the shipped policy (behind the safety filter, as
PolicyController flies it, and bare) and the IFDS baseline on the test seeds, every flight's
metrics (all but the decision times, which are measurements of the machine) against the numbers
stored in tests/data/behaviour_baseline.json before the change.

    python tools/bench/behaviour_baseline.py            # compare; prints JSON, exit 1 on a change
    python tools/bench/behaviour_baseline.py --write    # store the current behaviour (before a change)
    python tools/bench/behaviour_baseline.py --seeds 20 # the first 20 seeds only (the test's subset)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

BASELINE = Path(__file__).resolve().parents[2] / "tests" / "data" / "behaviour_baseline.json"
PLANNERS = ("rfppo", "rfppo-unfiltered", "ifds")
FIRST_SEED, SEEDS = 1_000_000, 100
MEASURED = ("decision_ms_median", "decision_ms_p99")  # times of this machine, not behaviour


def behaviour(seeds: int) -> dict[str, list[dict]]:
    import rfppo
    from rfppo import evaluation

    terrain = rfppo.Terrain.default()
    scenarios = [rfppo.Scenario.paper(FIRST_SEED + k, terrain) for k in range(seeds)]
    flights = evaluation.fly_all(scenarios, evaluation.make_controllers(list(PLANNERS)), progress=False)
    return {name: [{k: v for k, v in f.metrics().items() if k not in MEASURED} for f in fl]
            for name, fl in flights.items()}


def differences(now: dict[str, list[dict]], stored: dict[str, list[dict]]) -> list[str]:
    out = []
    for name in PLANNERS:
        for k, (a, b) in enumerate(zip(now[name], stored[name])):
            for key in sorted(b):  # metrics added after the baseline was written are not compared
                x, y = a.get(key), b.get(key)
                same = x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))
                if not same:
                    out.append(f"{name} seed {FIRST_SEED + k} {key}: {y!r} -> {x!r}")
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="store the current behaviour as the baseline")
    parser.add_argument("--seeds", type=int, default=SEEDS)
    parser.add_argument("--note", default="", help="with --write: why the baseline was (re)written")
    args = parser.parse_args()
    t0 = time.perf_counter()
    now = behaviour(args.seeds)
    if args.write:
        notes = json.loads(BASELINE.read_text()).get("notes", []) if BASELINE.exists() else []
        notes = notes + ([args.note] if args.note else [])
        BASELINE.write_text(json.dumps({"first_seed": FIRST_SEED, "notes": notes, "planners": now}, indent=1) + "\n")
        print(json.dumps({"benchmark": "behaviour_baseline", "written": str(BASELINE), "seeds": args.seeds}))
        return 0
    stored = {name: flights[: args.seeds] for name, flights in json.loads(BASELINE.read_text())["planners"].items()}
    diff = differences(now, stored)
    print(json.dumps({"benchmark": "behaviour_baseline", "seeds": args.seeds, "planners": list(PLANNERS),
                      "flights_compared": sum(len(v) for v in now.values()), "differences": diff[:50],
                      "unchanged": not diff, "wall_time_s": round(time.perf_counter() - t0, 2)}, indent=1))
    return 0 if not diff else 1


if __name__ == "__main__":
    sys.exit(main())

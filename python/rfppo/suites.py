"""Named scenario suites (``rfppo-eval --suite NAME``) and their result files.

A suite is a fixed list of scenarios on one openly licensed real DEM, stored in full (every
start, goal, threat, radar, aircraft and field setting: ``Scenario.to_dict``), so that a result
does not depend on this version's scenario generator and other tools can fly the same problems.
Suite files live in ``rfppo/data/suites/`` beside their terrains (``NAME.json.gz``, format
``rfppo-suite/1``); ``tools/make_suites.py`` wrote them. Results are one JSON file per suite and
planner, format ``rfppo-suite-result/1`` (``docs/suites.md`` gives the schema): every run's
metrics, the aggregate, versions and machine, like an OMPL benchmark log.
"""

from __future__ import annotations

import dataclasses
import gzip
import json
import math
import os
import re
from pathlib import Path
from typing import Any, Sequence

from rfppo import safe_io

DATA_DIR = Path(__file__).resolve().parent / "data" / "suites"
SUITE_FORMAT = "rfppo-suite/1"
RESULT_FORMAT = "rfppo-suite-result/1"
# Metrics that measure the machine, not the flight: left out when two runs are compared for equality.
TIMING_KEYS = ("decision_ms_median", "decision_ms_p99")


@dataclasses.dataclass
class Suite:
    name: str
    description: str
    terrain_files: list[str]     # file names beside the suite file or in DATA_DIR (none: the bundled map)
    terrain_note: str            # origin and licence
    scenario_dicts: list[dict]   # Scenario.to_dict of every scenario, in order
    generator: dict[str, Any]    # how tools/make_suites.py drew them (for the record)
    sha256: str                  # of the suite file's uncompressed JSON
    folder: Path = DATA_DIR      # where the suite file is
    allow_outside_paths: bool = False  # terrain files may be paths anywhere (rfppo-eval --allow-outside-paths)

    def terrain_paths(self) -> list[Path]:
        return [_terrain_file(self.folder, f, self.allow_outside_paths) for f in self.terrain_files]

    def terrain(self):
        from rfppo.terrain import Terrain

        return Terrain.load([str(p) for p in self.terrain_paths()]) if self.terrain_files else Terrain.default()

    def scenarios(self, terrain=None) -> list:
        from rfppo.scenario import Scenario

        terrain = terrain if terrain is not None else self.terrain()
        return [Scenario.from_dict(d, terrain) for d in self.scenario_dicts]


def _terrain_file(folder: Path, name: str, allow_outside_paths: bool = False) -> Path:
    """A suite's terrain file: a plain file name beside the suite file or in DATA_DIR; with
    allow_outside_paths also an absolute path, or one relative to the suite file's folder."""
    if not allow_outside_paths:
        safe_io.plain_name(name, "terrain file", folder)
    elif not isinstance(name, str) or not name or "\0" in name:
        raise ValueError(f"'{folder}': terrain file {name!r:.80} is not a path")
    for candidate in (folder / name, DATA_DIR / name):
        if candidate.is_file():
            return candidate
    raise ValueError(f"terrain file {name!r} is neither beside the suite file ({folder}) nor in {DATA_DIR}")


def suite_names() -> list[str]:
    return sorted(p.name[: -len(".json.gz")] for p in DATA_DIR.glob("*.json.gz"))


def _read_json(path: Path) -> tuple[Any, str]:
    """A suite or result file's JSON (.json, or .json.gz decompressed) within safe_io's bounds,
    and the sha256 of its uncompressed bytes."""
    return safe_io.load_json(path)


def _typed(data: dict, key: str, kind: type | tuple, path: Path, where: str = "") -> Any:
    """data[key], refused unless it is of `kind` (bool is not a number here)."""
    if key not in data:
        raise ValueError(f"'{path}' lacks the field '{where}{key}'")
    value = data[key]
    numbers = kind in (int, float, (int, float))
    if not isinstance(value, kind) or (numbers and isinstance(value, bool)):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        raise ValueError(f"'{path}': the field '{where}{key}' must be {names}, got {type(value).__name__}")
    return value


def load_suite(name: str, allow_outside_paths: bool = False) -> Suite:
    """A suite by name (one of suite_names()) or by the path of a suite file. Everything is
    checked here, before anything is flown: the fields and their types, the suite's name (a
    plain file name: it names the result files), its terrain files (plain names beside the suite
    file or in DATA_DIR, unless `allow_outside_paths`) and its scenarios (at least one)."""
    path = Path(name)
    if not (path.suffix in (".gz", ".json") and path.is_file()):
        path = DATA_DIR / f"{name}.json.gz"
        if not (safe_io.is_plain_name(name) and path.is_file()):
            raise ValueError(f"unknown suite {name!r} (one of {', '.join(suite_names()) or 'none'}, or a suite file)")
    data, digest = _read_json(path)
    if not isinstance(data, dict):
        raise ValueError(f"'{path}' is not a {SUITE_FORMAT} file (it holds a JSON {type(data).__name__}, "
                         "not an object)")
    if data.get("format") != SUITE_FORMAT:
        raise ValueError(f"'{path}' is not a {SUITE_FORMAT} file (format {data.get('format')!r:.80})")
    suite_name = safe_io.plain_name(_typed(data, "name", str, path), "the suite name", path)
    terrain = _typed(data, "terrain", dict, path)
    files = _typed(terrain, "files", list, path, "terrain.")
    for k, f in enumerate(files):
        if not isinstance(f, str):
            raise ValueError(f"'{path}': terrain file {k} must be a string, got {type(f).__name__} {f!r:.80}")
        if not allow_outside_paths:
            safe_io.plain_name(f, f"terrain file {k}", path)
    scenarios = _typed(data, "scenarios", list, path)
    if not scenarios:
        raise ValueError(f"'{path}' holds no scenarios")
    for k, item in enumerate(scenarios):
        if not isinstance(item, dict):
            raise ValueError(f"'{path}': scenario {k} is a {type(item).__name__}, not an object")
    suite = Suite(suite_name, _typed(data, "description", str, path), list(files),
                  _typed(terrain, "note", str, path, "terrain."), list(scenarios),
                  dict(_typed(data, "generator", dict, path)) if "generator" in data else {}, digest, path.parent,
                  allow_outside_paths)
    suite.terrain_paths()  # every terrain file there, or a clear error now
    return suite


def write_suite(path: Path, name: str, description: str, terrain_files: Sequence[str], terrain_note: str,
                scenarios: Sequence, generator: dict[str, Any]) -> None:
    """Writes a suite file (gzip'd JSON, deterministic bytes) atomically."""
    data = {"format": SUITE_FORMAT, "name": name, "description": description,
            "terrain": {"files": list(terrain_files), "note": terrain_note}, "generator": generator,
            "scenarios": [s.to_dict() for s in scenarios]}
    raw = json.dumps(data, indent=None, sort_keys=True, allow_nan=False).encode()
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(gzip.compress(raw, mtime=0))
    os.replace(tmp, path)


# ---------------------------------------------------------------------- results


def result_file_name(suite: Suite, planner: str) -> str:
    """NAME.PLANNER.json, the result file of `planner` on `suite` (a plain file name, or ValueError)."""
    return safe_io.plain_name(f"{suite.name}.{planner}.json", "the result file name", suite.folder, 255)


def result_document(suite: Suite, planner: str, rows: list[dict], aggregate: dict, config: dict[str, Any],
                    versions: dict, machine: dict) -> dict[str, Any]:
    return {"format": RESULT_FORMAT, "suite": suite.name, "suite_sha256": suite.sha256, "planner": planner,
            "policy": config.get("policy"), "policy_sha256": config.get("policy_sha256"),
            "aircraft": config.get("aircraft"), "engine": config.get("engine"),
            "wall_time_s": config.get("wall_time_s"), "retried_batches": config.get("retried_batches", 0),
            "created_utc": config.get("created_utc"), "versions": versions, "machine": machine,
            "aggregate": aggregate, "runs": rows}


def load_result(path: str | os.PathLike) -> dict[str, Any]:
    """A suite result file, read within safe_io's bounds and checked (check_result)."""
    data, _ = _read_json(Path(path))
    return check_result(data, path)


_VERSION = re.compile(r"[A-Za-z0-9.+_-]{1,64}\Z")


def check_result(data: Any, path: str | os.PathLike) -> dict[str, Any]:
    """`data` when it is a result document with every field compare_table and same_flights read,
    of the right type; else ValueError naming the file and the field."""
    path = Path(path)
    if not isinstance(data, dict):
        raise ValueError(f"'{path}' is not a {RESULT_FORMAT} file (it holds a JSON {type(data).__name__}, "
                         "not an object)")
    if data.get("format") != RESULT_FORMAT:
        raise ValueError(f"'{path}' is not a {RESULT_FORMAT} file (format {data.get('format')!r:.80})")
    safe_io.plain_name(_typed(data, "suite", str, path), "the suite name", path)
    safe_io.plain_name(_typed(data, "planner", str, path), "the planner", path)
    _typed(data, "suite_sha256", str, path)
    for k, row in enumerate(_typed(data, "runs", list, path)):
        if not isinstance(row, dict):
            raise ValueError(f"'{path}': run {k} is a {type(row).__name__}, not an object")
    agg = _typed(data, "aggregate", dict, path)
    _typed(agg, "success_rate", (int, float), path, "aggregate.")
    for key in ("terrain_collisions", "threat_collisions"):
        _typed(agg, key, int, path, "aggregate.")
    for _, key, stat, _ in COMPARE_COLUMNS:
        if key is None or stat is None:  # the collision counts and success_rate: checked above
            continue
        stats = _typed(agg, key, dict, path, "aggregate.")
        if stats.get(stat, 0) is not None:
            _typed(stats, stat, (int, float), path, f"aggregate.{key}.")
    version = _typed(data, "versions", dict, path).get("rfppo", "?")
    if version != "?" and not (isinstance(version, str) and _VERSION.match(version)):
        raise ValueError(f"'{path}': the field 'versions.rfppo' is not a version: {version!r:.80}")
    return data


COMPARE_COLUMNS = (  # (header, aggregate key, statistic or None, format)
    ("goal", "success_rate", None, "{:.0%}"),
    ("terrain / threat coll.", None, None, None),
    ("in band", "clearance_in_band_frac", "mean", "{:.1%}"),
    ("AGL median (m)", "agl_median_m", "median", "{:.0f}"),
    ("AGL p90 (m)", "agl_p90_m", "median", "{:.0f}"),
    ("exposure", "exposure_frac", "mean", "{:.2f}"),
    ("path median (km)", "path_length_km", "median", "{:.1f}"),
    ("max climb (deg)", "max_climb_deg", "mean", "{:.1f}"),
    ("smoothness", "smoothness", "mean", "{:.4f}"),
)


def compare_table(results: Sequence[dict[str, Any]]) -> str:
    """A markdown table of result files side by side (one row each)."""
    head = ["suite", "planner", "runs"] + [c[0] for c in COMPARE_COLUMNS] + ["rfppo"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in results:
        a = r["aggregate"]
        cells = [r["suite"], r["planner"], str(len(r["runs"]))]
        for _, key, stat, fmt in COMPARE_COLUMNS:
            if key is None:
                cells.append(f"{a['terrain_collisions']} / {a['threat_collisions']}")
                continue
            v = a[key] if stat is None else a[key][stat]
            cells.append("–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt.format(v))
        cells.append(r["versions"].get("rfppo", "?"))
        lines.append("| " + " | ".join(cells) + " |")
    suites = {(r["suite"], r["suite_sha256"]) for r in results}
    if len({s for s, _ in suites}) < len(suites):
        lines.append("")
        lines.append("note: results of the same suite name come from different suite files (sha256 differ)")
    return "\n".join(lines)


def same_flights(a: list[dict], b: list[dict]) -> list[str]:
    """Differences between two runs' rows, flight by flight (timing metrics left out)."""
    out = []
    if len(a) != len(b):
        return [f"{len(a)} runs against {len(b)}"]
    for x, y in zip(a, b):
        for key in sorted(set(x) | set(y)):
            if key in TIMING_KEYS:
                continue
            if x.get(key) != y.get(key):
                out.append(f"run {x.get('index')}: {key} {x.get(key)!r} != {y.get(key)!r}")
    return out

"""rfppo-eval's report: report.json's document (config, provenance, per planner its rows and
their aggregate) and report.md (the paper's Table I, outcomes, terrain following, JSBSim's
verdicts, RFPPO against IFDS)."""

from __future__ import annotations

from typing import Any

from rfppo.evaluation.flying import aggregate
from rfppo.evaluation.jsbsim_verdicts import judge_aggregate
from rfppo.evaluation.provenance import machine, versions
from rfppo.planner_registry import LABELS

# The paper's Table I (its own numbers, its own terrain and scenario; smoothness there is the sum
# of squared segment angles over the number of segments of *its* path discretisation).
PAPER_TABLE_I = {
    "rfppo": {"path_length_km": 108.0, "max_climb_deg": 15.19, "smoothness": 0.1297},
    "ifds": {"path_length_km": 131.0, "max_climb_deg": 25.0, "smoothness": 0.3498},
    "rrt": {"path_length_km": 129.0, "max_climb_deg": 15.58, "smoothness": 0.2917},
}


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
        lines.append(f"| {LABELS[name]} | {100 * j['flyable_frac']:.0f} % of {j['flights']} | "
                     f"{_fmt(j['cross_track_p95_m']['median'], 0)} / {_fmt(j['cross_track_max_m']['median'], 0)} | "
                     f"{_fmt(j['cross_track_max_m']['max'], 0)} | "
                     f"{_fmt(j['altitude_error_p95_m']['median'], 0)} / {_fmt(j['altitude_error_max_m']['median'], 0)} | "
                     f"{_fmt(j['altitude_error_max_m']['max'], 0)} | {_fmt(j['min_height_above_terrain_m']['min'], 0)} | "
                     f"{j['stall_flights']} | {j['overspeed_flights']} |")
    return lines


def _table_i(planners: dict[str, Any]) -> list[str]:
    """Ours, then the paper's own."""
    lines = ["", "## Table I (ours)", "",
             "| planner | path length (km) | max climb angle (°) | smoothness (rad²/step) |",
             "|---|---|---|---|"]
    for name, p in planners.items():
        a = p["aggregate"]
        lines.append(f"| {LABELS[name]} | {_fmt(a['path_length_km']['mean'], 1)} | "
                     f"{_fmt(a['max_climb_deg']['mean'], 2)} | {_fmt(a['smoothness']['mean'], 5)} |")
    lines += ["", "The paper's own Table I (its terrain, its scenario, its path discretisation — "
              "not comparable number for number; its smoothness is per path segment, ours per 1 s step):", "",
              "| planner (paper) | path length (km) | max climb angle (°) | smoothness |", "|---|---|---|---|"]
    for name in (n for n in planners if n in PAPER_TABLE_I):
        t = PAPER_TABLE_I[name]
        lines.append(f"| {LABELS[name]} (paper) | {t['path_length_km']:.0f} | {t['max_climb_deg']:.2f} | "
                     f"{t['smoothness']:.4f} |")
    return lines


def _outcomes(planners: dict[str, Any]) -> list[str]:
    lines = ["", "## Outcomes and more", "",
             "| planner | success | terrain coll. | threat coll. | min threat dist. (m, median) | "
             "clearance in band | decision time (ms, median) | decision p99 (ms, median) | filtered steps |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, p in planners.items():
        a = p["aggregate"]
        lines.append(f"| {LABELS[name]} | {100 * a['success_rate']:.0f} % | {a['terrain_collisions']} | "
                     f"{a['threat_collisions']} | {_fmt(a['min_threat_distance_m']['median'], 0)} | "
                     f"{_fmt(a['clearance_in_band_frac']['mean'], 3)} | {_fmt(a['decision_ms_median']['median'], 4)} | "
                     f"{_fmt(a['decision_ms_p99']['median'], 4)} | "
                     f"{int(round(a['safety_filter_steps']['mean'] * a['scenarios']))} |")
    return lines


def _terrain_following(planners: dict[str, Any]) -> list[str]:
    lines = ["", "## Terrain following and masking", "",
             "In band: fraction of steps in the clearance band; height above ground: medians over flights of "
             "each flight's median and 90th percentile; exposure: fraction of steps some radar sees the aircraft "
             "(range and line of sight, docs/model.md 2.1); climb and descent angles: means over flights of "
             "each flight's maximum and 99th percentile.", "",
             "| planner | in band | AGL median (m) | AGL p90 (m) | exposure | exposure (s) | max climb (°) | "
             "climb p99 (°) | max descent (°) | descent p99 (°) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, p in planners.items():
        a = p["aggregate"]
        lines.append(f"| {LABELS[name]} | {_fmt(a['clearance_in_band_frac']['mean'], 3)} | "
                     f"{_fmt(a['agl_median_m']['median'], 0)} | {_fmt(a['agl_p90_m']['median'], 0)} | "
                     f"{_fmt(a['exposure_frac']['mean'], 3)} | {_fmt(a['exposure_s']['mean'], 0)} | "
                     f"{_fmt(a['max_climb_deg']['mean'], 1)} | {_fmt(a['climb_p99_deg']['mean'], 1)} | "
                     f"{_fmt(a['max_dive_deg']['mean'], 1)} | {_fmt(a['dive_p99_deg']['mean'], 1)} |")
    return lines


def _against_ifds(planners: dict[str, Any]) -> list[str]:
    """The paper's claims checked: RFPPO against IFDS (nothing unless both flew)."""
    if not ("rfppo" in planners and "ifds" in planners):
        return []
    lines = ["", "## RFPPO against IFDS", ""]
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
    lines += _table_i(planners) + _outcomes(planners) + _terrain_following(planners)
    lines += _jsbsim_table(planners, cfg)
    lines += _against_ifds(planners)
    lines += ["", f"rfppo {report['versions']['rfppo']}, {report['machine']['cpu']} ({report['machine']['cpu_count']} cores).", ""]
    return "\n".join(lines)

"""The performance presets against JSBSim's models of the same aircraft: sustained climb rate at
full throttle (speed held) and level-turn radius at the preset's bank limit, at two speeds and two
altitudes each (the figures tests/python/test_aircraft.py checks within 15 %). Prints JSON.

    python tools/bench/bench_aircraft.py
"""
from __future__ import annotations

import json
import math
import os
import platform

import rfppo
from rfppo import jsbsim_judge

SPEEDS = {"large-transport": (150.0, 200.0), "medium-transport": (100.0, 120.0)}


def main() -> None:
    rows = []
    for name, speeds in SPEEDS.items():
        a = rfppo.Aircraft.preset(name)
        model = jsbsim_judge.JSBSIM_MODELS[name]
        for speed in speeds:
            for altitude in (500.0, 3000.0):
                climb = jsbsim_judge.measure_sustained_climb(model, speed, altitude).climb_rate_m_s
                radius = jsbsim_judge.measure_turn_radius(model, speed, altitude, math.radians(a.max_bank_deg))
                ours_climb, ours_radius = a.sustained_climb_rate(altitude, speed), a.turn_radius(speed, a.max_bank_deg)
                rows.append({"preset": name, "model": model, "speed_m_s": speed, "altitude_m": altitude,
                             "climb_rate_jsbsim_m_s": climb, "climb_rate_rfppo_m_s": ours_climb,
                             "climb_error_frac": (ours_climb - climb) / climb,
                             "planned_climb_deg_rfppo": a.climb_limit_deg(altitude) if speed == a.cruise_speed else None,
                             "turn_radius_jsbsim_m": radius, "turn_radius_rfppo_m": ours_radius,
                             "turn_radius_error_frac": (ours_radius - radius) / radius, "bank_deg": a.max_bank_deg})
    worst = max(max(abs(r["climb_error_frac"]), abs(r["turn_radius_error_frac"])) for r in rows)
    print(json.dumps({"benchmark": "aircraft_presets_vs_jsbsim", "rows": rows, "worst_error_frac": worst,
                      "target_frac": 0.15, "meets_target": worst <= 0.15,
                      "machine": {"cpu_count": os.cpu_count(), "python": platform.python_version(),
                                  "rfppo": rfppo.__version__}}, indent=1))


if __name__ == "__main__":
    main()

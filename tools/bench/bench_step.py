"""One decision step (Eq 1-7 field with 10 threats in range + Eq 8-9 kinematic correction):
timed in C++, through the Python API, and as a straightforward numpy implementation of the
same equations (tests/python/field_reference.py), in the same run. Prints one JSON object.

    python tools/bench/bench_step.py
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import platform
import sys
import time

import numpy as np

import rfppo
from rfppo import _core

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "python"))
import field_reference as ref  # noqa: E402


def median_time(fn, samples=31, repeats=50):
    fn()
    out = []
    for _ in range(samples):
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        out.append((time.perf_counter() - t0) / repeats)
    return float(np.median(out))


def main() -> None:
    terrain = rfppo.Terrain.default()
    x0, y0 = terrain.to_xy(1.45, 42.55)
    p = np.array([x0, y0, terrain.height(x0, y0) + 500.0])
    goal = p + np.array([10_000.0, 90_000.0, 0.0])
    rng = np.random.default_rng(0)
    motions = [rfppo.Motion.sine([1, 0], 2000, 200, 10), rfppo.Motion.circular([x0, y0], 6000, 0.004),
               rfppo.Motion.tangent([0, 1], 1500, 180, 8), rfppo.Motion.straight([15, -10, 0])]
    threats = []
    for k in range(10):  # all within R_conf = 20 km
        c = p + np.array([*rng.uniform(-12000, 12000, 2), rng.uniform(-300, 800)])
        threats.append(rfppo.Threat(c, [4000.0] * 3, r_obs=2000.0, r_threat=2000.0, motion=motions[k % 4]))
    assert all(np.linalg.norm(np.asarray(t.center_at(30.0)) - p) < 20000 for t in threats)
    ac, field, dt, t = rfppo.Aircraft(), rfppo.FieldConfig(), 1.0, 30.0
    action = rfppo.flight.PAPER_IFDS
    track, climb = math.radians(80.0), 0.0

    # Same work as the numpy peer: threat motion, Eq 1-7, Eq 8-9 (no ground-safety look-ahead).
    cpp_s = _core.time_field_step(p, track, climb, goal, threats, t, terrain.native, *action, ac, field, dt,
                                  ground_safety=False)
    # The full step as the simulator runs it, with the ground-safety rule's look-ahead.
    cpp_full_s = _core.time_field_step(p, track, climb, goal, threats, t, terrain.native, *action, ac, field, dt,
                                       ground_safety=True)

    # The same full step under the performance presets (ISA, thrust, drag, lift limits).
    preset_s = {name: _core.time_field_step(p, track, climb, goal, threats, t, terrain.native, *action,
                                            rfppo.Aircraft.preset(name), field, dt, ground_safety=True)
                for name in ("large-transport", "medium-transport")}

    def python_step():
        u = _core.field_velocity(p, goal, threats, t, terrain.native, *action, ac.cruise_speed, field)
        return _core.kinematic_correction(p, track, climb, p + np.asarray(u) * dt, dt, ac, None)

    python_s = median_time(python_step)

    turn_rate = math.radians(ac.max_turn_rate_deg_s)
    lo, hi = -math.radians(ac.max_dive_deg), math.radians(ac.max_climb_deg)
    down, up = (math.radians(v) for v in ac.max_climb_rate_deg_s(0.0))

    def numpy_step():
        spec = [(np.asarray(th.center_at(t)), np.asarray(th.velocity_at(t)), np.asarray(th.semi_axes),
                 np.asarray(th.exponents)) for th in threats]
        u = ref.field_velocity(p, goal, spec, t, terrain.height(p[0], p[1]), terrain.normal(p[0], p[1]),
                               *action, ac.cruise_speed)
        return ref.kinematic_step(p, track, climb, p + u * dt, dt, ac.cruise_speed, turn_rate, lo, hi, up, down)

    numpy_s = median_time(numpy_step, samples=15, repeats=20)
    # Same answer.
    cpp_next = np.asarray(python_step()["position"])
    np_next = numpy_step()[0]
    assert np.max(np.abs(cpp_next - np_next)) < 1e-6, (cpp_next, np_next)

    print(json.dumps({
        "benchmark": "field_kinematics_step",
        "threats_in_range": len(threats),
        "cpp_step_us_median": cpp_s * 1e6,
        "cpp_step_with_ground_safety_us_median": cpp_full_s * 1e6,
        "cpp_step_with_ground_safety_us_median_by_preset": {"paper": cpp_full_s * 1e6,
                                                             **{k: v * 1e6 for k, v in preset_s.items()}},
        "python_api_step_us_median": python_s * 1e6,
        "numpy_step_us_median": numpy_s * 1e6,
        "ratio_numpy_vs_cpp": numpy_s / cpp_s,
        "ratio_numpy_vs_python_api": numpy_s / python_s,
        "targets": {"cpp_step_us_max": 2.0, "min_ratio_numpy_vs_cpp": 300.0},
        "meets_targets": bool(max(cpp_full_s, *preset_s.values()) * 1e6 <= 2.0 and numpy_s / cpp_s >= 300.0),
        "note": "ratios compare equal work (no ground-safety look-ahead, which the numpy peer lacks); "
                "the 2 us target is checked on the full step with it",
        "machine": {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                    "python": platform.python_version(), "numpy": np.__version__, "rfppo": rfppo.__version__},
    }, indent=2))


if __name__ == "__main__":
    main()

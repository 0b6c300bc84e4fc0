"""Fit the performance presets to JSBSim's models (prints JSON; numbers go to aircraft_presets.cpp).

For each model, over a grid of speeds and altitudes: the drag in trimmed level flight (the trim
thrust) and the full-throttle thrust in a sustained climb (jsbsim_judge.measure_sustained_climb);
then least squares for the drag polar D = q S CD0 + K W^2 / (q S) and the thrust lapse
T = sigma^m (T0 + T1 M) (sigma = rho / rho_0 of the ISA, M the Mach number).

    python tools/calibrate_aircraft.py B747 130,150,180,210,240 0,1000,2500,4000
"""
from __future__ import annotations

import json
import math
import sys

import numpy as np

from rfppo import jsbsim_judge as judge


def isa(altitude_m: float) -> tuple[float, float]:
    """ISA troposphere: density (kg/m^3) and speed of sound (m/s)."""
    temperature = 288.15 - 0.0065 * altitude_m
    density = 1.225 * (temperature / 288.15) ** 4.255876
    return density, math.sqrt(1.4 * 287.05287 * temperature)


def main() -> None:
    model = sys.argv[1]
    speeds = [float(v) for v in sys.argv[2].split(",")]
    altitudes = [float(h) for h in sys.argv[3].split(",")]
    wing_area = None
    rows = []
    for v in speeds:
        for h in altitudes:
            try:
                m = judge.measure_sustained_climb(model, v, h)
            except (ValueError, RuntimeError) as error:
                print(f"skip {v} m/s {h} m: {error}", file=sys.stderr)
                continue
            fdm = judge.start_trimmed(model, h, v)
            wing_area = fdm["metrics/Sw-sqft"] * judge.FOOT_M ** 2
            rows.append((v, h, m.thrust_n, m.level_drag_n, m.weight_n, m.climb_rate_m_s))
    data = np.array(rows)
    v, h, thrust, drag, weight = data[:, 0], data[:, 1], data[:, 2], data[:, 3], data[:, 4]
    density = np.array([isa(x)[0] for x in h])
    mach = v / np.array([isa(x)[1] for x in h])
    q_s = 0.5 * density * v ** 2 * wing_area
    polar, *_ = np.linalg.lstsq(np.c_[q_s, weight ** 2 / q_s], drag, rcond=None)
    best = None
    for exponent in np.linspace(0.3, 1.5, 121):
        sigma_m = (density / 1.225) ** exponent
        lapse, *_ = np.linalg.lstsq(np.c_[sigma_m, sigma_m * mach], thrust, rcond=None)
        error = np.abs(np.c_[sigma_m, sigma_m * mach] @ lapse - thrust).max()
        if best is None or error < best[0]:
            best = (error, exponent, lapse)
    _, exponent, lapse = best
    model_thrust = (density / 1.225) ** exponent * (lapse[0] + lapse[1] * mach)
    model_drag = q_s * polar[0] + polar[1] * weight ** 2 / q_s
    model_climb = (model_thrust - model_drag) / weight * v
    print(json.dumps({
        "model": model, "mass_kg": float(weight[0] / judge.GRAVITY), "wing_area_m2": wing_area,
        "zero_lift_drag": float(polar[0]), "induced_drag_factor": float(polar[1]),
        "thrust_density_exponent": float(exponent), "thrust_sea_level_n": float(lapse[0]),
        "thrust_mach_slope_n": float(lapse[1]),
        "worst_climb_error_frac": float(np.max(np.abs(model_climb - data[:, 5]) / data[:, 5])),
        "points": [dict(speed=r[0], altitude=r[1], climb_jsbsim=r[5], climb_model=float(c))
                   for r, c in zip(rows, model_climb)],
    }, indent=1))


if __name__ == "__main__":
    main()

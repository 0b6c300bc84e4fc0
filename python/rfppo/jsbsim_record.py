"""What a judged JSBSim flight measures, step by step, and its verdict (rfppo.jsbsim_judge.fly_route)."""

from __future__ import annotations

import numpy as np


class FlightRecord:
    """What a judged flight measures, step by step, and its verdict."""

    def __init__(self, terrain, origin: np.ndarray):
        self.terrain, self.origin = terrain, origin
        self.bounds = terrain.bounds if terrain is not None else None
        self.cross, self.height_error, self.agl = [], [], []
        self.stall_s = self.overspeed_s = self.max_alpha = 0.0

    def add(self, pilot, x: float, y: float, h: float, reference, limits) -> None:
        """One step of `pilot` (a jsbsim_judge.Autopilot) against the route's `reference` under `limits` (JudgeLimits)."""
        distance, point = reference
        self.cross.append(distance)
        self.height_error.append(abs(h - point[2]))
        wx, wy = x + self.origin[0], y + self.origin[1]
        b = self.bounds
        if b is not None and b[0] <= wx <= b[1] and b[2] <= wy <= b[3]:  # off the map: nothing below to hit
            self.agl.append(h - self.terrain.height(wx, wy))
        alpha = pilot.fdm["aero/alpha-deg"]
        self.max_alpha = max(self.max_alpha, alpha)
        self.stall_s += pilot.dt * (alpha > limits.stall_alpha_deg)
        self.overspeed_s += pilot.dt * (pilot.airspeed() > limits.overspeed_factor * pilot.speed)

    def verdict(self, model: str, flight_time_s: float, reached_end: bool, limits) -> dict:
        cross, height = np.asarray(self.cross or [0.0]), np.asarray(self.height_error or [0.0])
        result = {
            "model": model, "reached_end": reached_end,
            "cross_track_p95_m": float(np.percentile(cross, 95)), "cross_track_max_m": float(cross.max()),
            "altitude_error_p95_m": float(np.percentile(height, 95)), "altitude_error_max_m": float(height.max()),
            "min_height_above_terrain_m": float(min(self.agl)) if self.agl else None,
            "max_alpha_deg": float(self.max_alpha), "stall_s": float(self.stall_s),
            "overspeed_s": float(self.overspeed_s), "flight_time_s": float(flight_time_s),
        }
        lowest = result["min_height_above_terrain_m"]
        result["flyable"] = bool(
            reached_end and result["cross_track_max_m"] <= limits.cross_track_m
            and result["altitude_error_max_m"] <= limits.altitude_m and self.stall_s == 0.0 and self.overspeed_s == 0.0
            and (lowest is None or lowest > limits.min_height_above_terrain_m))
        return result

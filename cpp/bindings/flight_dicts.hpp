#pragma once
// A flight's record and metrics as Python dicts of numpy arrays (rfppo.Flight reads them).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <vector>

#include "rfppo/flight.hpp"

namespace rfppo::bindings {

namespace py = pybind11;

template <typename T>
py::array_t<double> toArray(const std::vector<T>& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

inline py::dict metricsDict(const FlightMetrics& m) {
  py::dict d;
  auto finiteOrNone = [](double v) -> py::object {
    return std::isfinite(v) ? py::object(py::float_(v)) : py::object(py::none());
  };
  d["reached_goal"] = m.reached_goal;
  d["terrain_collision"] = m.terrain_collision;
  d["threat_collision"] = m.threat_collision;
  d["left_map"] = m.left_map;
  d["path_length_km"] = m.path_length_km;
  d["max_climb_deg"] = m.max_climb_deg;
  d["smoothness"] = m.smoothness_rad2;
  d["min_threat_distance_m"] = finiteOrNone(m.min_threat_distance_m);
  d["clearance_in_band_frac"] = m.clearance_in_band_frac;
  d["min_clearance_m"] = finiteOrNone(m.min_clearance_m);
  d["steps"] = m.steps;
  d["flight_time_s"] = m.flight_time_s;
  d["decision_ms_median"] = m.decision_ms_median;
  d["decision_ms_p99"] = m.decision_ms_p99;
  d["max_turn_rate_deg_s"] = m.max_turn_rate_deg_s;
  d["max_climb_rate_deg_s"] = m.max_climb_rate_deg_s;
  d["safety_filter_steps"] = m.safety_filter_steps;
  d["agl_median_m"] = m.agl_median_m;
  d["agl_p90_m"] = m.agl_p90_m;
  d["exposure_frac"] = m.exposure_frac;
  d["exposure_s"] = m.exposure_s;
  d["max_dive_deg"] = m.max_dive_deg;
  d["climb_p99_deg"] = m.climb_p99_deg;
  d["dive_p99_deg"] = m.dive_p99_deg;
  return d;
}

inline py::dict flightArrays(const Flight& f) {

  const auto n = static_cast<py::ssize_t>(f.positions.size());
  py::array_t<double> pos({n, py::ssize_t{3}});
  for (py::ssize_t k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) pos.mutable_at(k, a) = f.positions[static_cast<std::size_t>(k)][a];
  const auto steps = static_cast<py::ssize_t>(f.actions.size());
  py::array_t<double> actions({steps, py::ssize_t{4}});
  for (py::ssize_t k = 0; k < steps; ++k) {
    const FieldAction& a = f.actions[static_cast<std::size_t>(k)];
    actions.mutable_at(k, 0) = a.beta;
    actions.mutable_at(k, 1) = a.rho;
    actions.mutable_at(k, 2) = a.sigma;
    actions.mutable_at(k, 3) = a.theta;
  }
  const auto K = static_cast<py::ssize_t>(f.threat_count);
  py::array_t<double> dist({n, K});
  std::copy(f.threat_distances.begin(), f.threat_distances.end(), dist.mutable_data());
  py::dict d;
  d["positions"] = pos;
  d["times"] = toArray(f.times);
  d["heights_above_ground"] = toArray(f.heights_above_ground);
  d["climb_angles"] = toArray(f.climb_angles);
  d["track_angles"] = toArray(f.track_angles);
  d["actions"] = actions;
  d["threat_distances"] = dist;
  d["decision_times"] = toArray(f.decision_times_s);
  d["step_clearances"] = toArray(f.min_step_clearances);
  d["detections"] = toArray(f.detections);
  d["status"] = statusName(f.status);
  d["hit_threat"] = f.hit_threat;
  d["turn_limited_steps"] = f.turn_limited_steps;
  d["climb_limited_steps"] = f.climb_limited_steps;
  d["ground_safety_steps"] = f.ground_safety_steps;
  d["obstacle_guard_steps"] = f.obstacle_guard_steps;
  d["safety_filter_steps"] = f.safety_filter_steps;
  return d;
}

}  // namespace rfppo::bindings

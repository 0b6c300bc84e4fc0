#include "rfppo/step_timing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace rfppo {

double timeDecisionStep(const AircraftState& state, const Eigen::Vector3d& goal, const std::vector<Threat>& threats,
                        double t_s, const Terrain& terrain, const FieldAction& action, const AircraftConfig& aircraft,
                        const FluidFieldConfig& field, double dt, bool ground_safety, int samples, int repeats) {
  if (samples < 1 || repeats < 1) throw std::invalid_argument("samples and repeats must be >= 1");
  action.validate();
  std::vector<double> times;
  std::vector<ThreatSample> seen;
  Eigen::Vector3d sink = Eigen::Vector3d::Zero();  // keeps the work from being optimised away
  const Eigen::Vector3d& p = state.position;
  for (int s = 0; s < samples; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) {
      seen.clear();
      for (const Threat& th : threats) seen.push_back(sampleThreat(th, t_s));
      const Eigen::Vector3d u = fieldVelocity(p, goal, seen, terrain, action, aircraft, field);
      sink += kinematicCorrection(state, p + u * dt, dt, aircraft, ground_safety ? &terrain : nullptr).next.position;
    }
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats);
  }
  if (!sink.allFinite()) throw std::runtime_error("non-finite step result");
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

double timePolicyStep(PolicyPilot& pilot, const FlightSimulator& sim, int samples, int repeats) {
  if (samples < 1 || repeats < 1) throw std::invalid_argument("samples and repeats must be >= 1");
  std::vector<double> times;
  double sink = 0.0;
  for (int s = 0; s < samples; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) sink += pilot.act(sim).rho;
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats);
  }
  if (!std::isfinite(sink)) throw std::runtime_error("non-finite policy action");
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

}  // namespace rfppo
